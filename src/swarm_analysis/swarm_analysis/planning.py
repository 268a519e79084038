"""`uavswarm plan`: paper 002's planner on a scenario, as text, JSON and a map.

Per aircraft its ranked routes, least suppressed first (ties: shorter first), with length, largest
curvature, total suppression probability 1 − Π(1 − p_k), and clearance from the obstacles and the
air-defence zones; the one the aircraft flies is marked, and when deconfliction re-planned it
through an intermediate point, the flown route follows as its own row.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from planner import Plan, RankedRoute, draw_plan

from .results import finite_or_none
from .tables import Column, render

ROUTE_COLUMNS = (
    Column("aircraft", lambda r: r[0], width=10, left=True),
    Column("rank", lambda r: r[1], width=7, left=True),
    Column("length m", lambda r: r[2].length_m, ".1f", 11),
    Column("kappa max 1/m", lambda r: r[2].max_curvature_per_m, ".4e", 15),
    Column("suppression", lambda r: r[2].suppression_probability, ".4f", 13),
    Column("clearance m", lambda r: r[2].clearance_m, ".1f", 13),
    Column("AD clearance m", lambda r: r[2].air_defence_clearance_m, ".1f", 16),
    Column("", lambda r: "", width=2),
    Column("legs", lambda r: r[2].route.word, left=True),
)


def _rows(plan: Plan) -> list[tuple[str, str, RankedRoute]]:
    rows = []
    for aircraft in plan.aircraft:
        for rank, ranked in enumerate(aircraft.ranked, start=1):
            taken = rank == aircraft.flown_rank
            rows.append((aircraft.task.aircraft_id, f"{rank}{'*' if taken and aircraft.flown is ranked else ''}", ranked))
        if aircraft.flown is not aircraft.ranked[aircraft.flown_rank - 1]:
            rows.append((aircraft.task.aircraft_id, "flown", aircraft.flown))
    return rows


def format_plan(plan: Plan) -> str:
    """The plan as text: the zone model, then the ranked routes (see the module docstring)."""
    classes = plan.clusters.classes
    counts = {c: sum(1 for k in classes if k == c) for c in ("no-fly", "impaired", "free")}
    rows, columns = plan.grid.shape
    settings = plan.problem.settings
    lines = [f"zones         {rows * columns} cells of {plan.problem.area.cell_m:g} m, clusters: {counts['no-fly']} no-fly, "
             f"{counts['impaired']} impaired control, {counts['free']} free; route graph: {plan.graph.number_of_nodes()} cells, "
             f"{plan.components_n} strongly connected component(s)",
             f"routes keep   {settings.safety_radius_m:g} m from obstacles, {settings.zone_margin_m:g} m from air-defence zones, "
             f"{settings.separation_m:g} m between aircraft at equal times; closest approach of the flown routes, timed at "
             f"their airspeeds, {plan.min_separation_m:.1f} m",
             ""]
    lines += render(ROUTE_COLUMNS, _rows(plan))
    lines.append("")
    for aircraft in plan.aircraft:
        how = {"none": "no conflict", "delay": f"departs {aircraft.delay_s:g} s late",
               "intermediate point": "re-planned through an intermediate point (row 'flown')"}[aircraft.resolution]
        closest = "" if math.isinf(aircraft.closest_m) else f", {aircraft.closest_m:.1f} m from the aircraft before it"
        lines.append(f"{aircraft.task.aircraft_id}: flies rank {aircraft.flown_rank} ({how}{closest}); "
                     f"turn radius {aircraft.task.turn_radius_m:.1f} m at {aircraft.task.airspeed_mps:g} m/s")
    lines.append("* the route flown as ranked")
    return "\n".join(lines)


def _route_figures(ranked: RankedRoute) -> dict:
    return {"length_m": ranked.length_m, "max_curvature_per_m": ranked.max_curvature_per_m,
            "suppression_probability": ranked.suppression_probability, "clearance_m": ranked.clearance_m,
            "air_defence_clearance_m": ranked.air_defence_clearance_m, "legs": ranked.route.word}


def plan_data(plan: Plan) -> dict:
    return finite_or_none({
        "components": plan.components_n, "min_separation_m": plan.min_separation_m,
        "aircraft": {a.task.aircraft_id: {"ranked": [_route_figures(r) for r in a.ranked], "flown_rank": a.flown_rank,
                                          "resolution": a.resolution, "delay_s": a.delay_s, "closest_m": a.closest_m,
                                          "flown": _route_figures(a.flown)} for a in plan.aircraft}})


def plan_json(plan: Plan) -> str:
    return json.dumps(plan_data(plan), indent=2, allow_nan=False)


def write_plan(plan: Plan, out: Path, name: str) -> list[Path]:
    """`out/plan.png` (the map) and `out/plan.json`, each written whole or not at all."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for target, write in ((out / "plan.png", lambda p: draw_plan(plan, p, title=f"{name}: {_title(plan)}")),
                          (out / "plan.json", lambda p: p.write_text(plan_json(plan) + "\n"))):
        partial = target.with_name(f"{target.stem}.partial{target.suffix}")
        write(partial)
        partial.replace(target)
        written.append(target)
    return written


def _title(plan: Plan) -> str:
    return (f"{len(plan.aircraft)} aircraft, {plan.components_n} strongly connected component(s), "
            f"closest approach {plan.min_separation_m:.0f} m")
