"""The plan drawn as a map (PNG): zone clusters, threat zones, obstacles and routes.

matplotlib is imported only when a map is drawn, with the Agg backend (no display needed).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .obstacles import Cylinder
from .planning import Plan

CLASS_COLOURS = {"no-fly": "#d62728", "impaired": "#ff7f0e", "free": "#f4f4f4"}
ROUTE_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf")


def draw_plan(plan: Plan, path, step_m: float = 5.0, title: str | None = None, tracks=None) -> Path:
    """Write the map of `plan` to the PNG `path`: cells shaded by cluster class (no-fly, impaired
    control, free), air-defence zones (solid red) and EW zones (dashed orange, labelled with their
    suppression probability), obstacles (cylinders with their safety radius, dotted), every aircraft's ranked
    routes (thin) and the one it flies (thick), start and goal poses; and `tracks`, if given
    (aircraft id → (n, ≥2) positions flown, m), black dashed over the routes. Returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle, Patch
    from matplotlib.patches import Polygon as PolygonPatch

    problem, grid = plan.problem, plan.grid
    area = problem.area
    figure, axes = plt.subplots(figsize=(10, 10 * (area.y_max_m - area.y_min_m) / (area.x_max_m - area.x_min_m) + 0.6))
    classes = ("no-fly", "impaired", "free")
    class_index = np.array([classes.index(c) for c in plan.clusters.classes])[plan.clusters.labels].reshape(grid.shape)
    rows, columns = grid.shape
    extent = (area.x_min_m, area.x_min_m + columns * area.cell_m, area.y_min_m, area.y_min_m + rows * area.cell_m)
    axes.imshow(class_index, origin="lower", extent=extent, cmap=ListedColormap([CLASS_COLOURS[c] for c in classes]),
                vmin=0, vmax=2, alpha=0.35, interpolation="nearest")
    for zone in problem.air_defence:
        axes.add_patch(Circle(zone.centre_m, zone.radius_m, fill=False, color=CLASS_COLOURS["no-fly"], lw=2))
    for zone in problem.ew_zones:
        axes.add_patch(Circle(zone.centre_m, zone.radius_m, fill=False, color=CLASS_COLOURS["impaired"], lw=1.5, ls="--"))
        unit = "per entry" if zone.model == "per_entry" else "per km"
        axes.annotate(f"p = {zone.suppression_probability:g} {unit}", zone.centre_m, ha="center", fontsize=8)
    safety_m = problem.settings.safety_radius_m
    for obstacle in problem.obstacles:
        if isinstance(obstacle, Cylinder):
            axes.add_patch(Circle(obstacle.centre_m, obstacle.radius_m, color="#444444"))
            axes.add_patch(Circle(obstacle.centre_m, obstacle.radius_m + safety_m, fill=False, color="#444444", ls=":"))
        else:
            axes.add_patch(PolygonPatch(np.asarray(obstacle.vertices_m), closed=True, color="#444444"))
    for k, aircraft in enumerate(plan.aircraft):
        colour = ROUTE_COLOURS[k % len(ROUTE_COLOURS)]
        for ranked in aircraft.ranked:
            poses = ranked.route.sample(step_m)
            axes.plot(poses[:, 0], poses[:, 1], color=colour, lw=0.8, alpha=0.5)
        poses = aircraft.flown.route.sample(step_m)
        label = (f"{aircraft.task.aircraft_id}: {aircraft.flown.length_m:.0f} m, "
                 f"P = {aircraft.flown.suppression_probability:.3f}, {aircraft.resolution}"
                 + (f" {aircraft.delay_s:g} s" if aircraft.delay_s else ""))
        axes.plot(poses[:, 0], poses[:, 1], color=colour, lw=2.2, label=label)
        for pose, marker in ((aircraft.task.start, "o"), (aircraft.task.goal, "s")):
            axes.plot(pose[0], pose[1], marker, color=colour)
            axes.arrow(pose[0], pose[1], 2.0 * area.cell_m * np.cos(pose[2]), 2.0 * area.cell_m * np.sin(pose[2]),
                       color=colour, width=0.05 * area.cell_m)
    for aircraft_id, positions in (tracks or {}).items():
        positions = np.asarray(positions)
        axes.plot(positions[:, 0], positions[:, 1], color="k", lw=0.9, ls="--", label=f"{aircraft_id} flown")
    handles, _ = axes.get_legend_handles_labels()
    handles += [Patch(color=CLASS_COLOURS[c], alpha=0.5, label=f"{c} cluster") for c in classes]
    axes.legend(handles=handles, loc="upper left", fontsize=8)
    axes.set_xlim(area.x_min_m, area.x_max_m)
    axes.set_ylim(area.y_min_m, area.y_max_m)
    axes.set_aspect("equal")
    axes.set_xlabel("x east (m)")
    axes.set_ylabel("y north (m)")
    axes.set_title(title or f"{len(plan.aircraft)} aircraft, {plan.components_n} strongly connected component(s), "
                            f"closest approach {plan.min_separation_m:.0f} m")
    path = Path(path)
    figure.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(figure)
    return path
