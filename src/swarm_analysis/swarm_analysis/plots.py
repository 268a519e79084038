"""The PNG figures: paper 001 Fig. 8/9 (trigger events), the flown trajectories around the obstacle
(Fig. 12/13's view of the avoidance), Fig. 11 (tracking-error norm) and Fig. 10 (observer errors);
paper 000 Fig. 5 (trajectories on the orbit), Fig. 6 (pair distance against d_o), Fig. 7 (T_prod)
and the course and airspeed commands against the flown values.

matplotlib with the Agg backend (no display needed), imported only when a figure is drawn. Inputs
are the `RunStats` of `results.run_stats` (with their flown paths and broadcast stamps) and what
`observers.compare_observers` returns.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .metrics import tracking_error_norm
from .report import AVOIDANCE_NAMES, OBSERVER_NAMES
from .results import RunStats


def pyplot():
    """matplotlib.pyplot on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def output_dir(out_dir) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir


def save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return path


def run_labels(runs: list[RunStats]) -> list[str]:
    """A short label per run from what tells the runs apart (avoidance, observer, trigger, mode),
    else the recording's name; unique."""
    describe = {"avoidance": lambda v: AVOIDANCE_NAMES.get(v, v), "observer": lambda v: OBSERVER_NAMES.get(v, v),
                "trigger": lambda v: f"{v} trigger", "mode": str}
    varying = [k for k in describe if len({str(getattr(s, k)) for s in runs}) > 1]
    labels = [", ".join(describe[k](getattr(s, k)) for k in varying) if varying else Path(s.run).stem for s in runs]
    seen: dict[str, int] = {}
    out = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        out.append(label if seen[label] == 1 and labels.count(label) == 1 else f"{label} #{seen[label]}")
    return out


def plot_triggers(runs: list[RunStats], out_dir: Path) -> list[Path]:
    """Fig. 8: cumulative broadcasts over time, one panel per aircraft, a line per run.
    Fig. 9: inter-event interval distributions, a panel per run."""
    plt = pyplot()
    out_dir = output_dir(out_dir)
    aircraft = list(runs[0].aircraft)
    label = [f"{s.trigger} ({s.mode})" for s in runs]

    cols = min(4, len(aircraft))
    rows = (len(aircraft) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False, sharex=True)
    for ax, a in zip(axes.flat, aircraft):
        for s, name in zip(runs, label):
            stamps = s.events.get(a, [])
            counts = np.arange(1, len(stamps) + 1)
            ax.step([*stamps, s.duration_s], [*counts, len(stamps)], where="post", label=name)
        ax.set_yscale("log")  # periodic sending would flatten the event triggers' curves
        ax.set_title(a)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("broadcasts")
    for ax in list(axes.flat)[len(aircraft):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small")
    fig.suptitle("Cumulative broadcasts per aircraft (paper 001 Fig. 8)")
    fig.tight_layout()
    cumulative = out_dir / "trigger_counts.png"
    fig.savefig(cumulative, dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(runs), figsize=(4 * len(runs), 3), squeeze=False)
    for ax, s, name in zip(axes.flat, runs, label):
        gaps = np.concatenate([np.diff(s.events[a]) for a in aircraft if len(s.events.get(a, [])) > 1] or [np.zeros(0)])
        if gaps.size:
            ax.hist(gaps, bins=np.linspace(0.0, max(1.05 * gaps.max(), 0.1), 41))
            ax.set_yscale("log")
        ax.set_title(name)
        ax.set_xlabel("inter-event interval (s)")
        ax.set_ylabel("count")
    fig.suptitle("Inter-event intervals, all aircraft (paper 001 Fig. 9)")
    fig.tight_layout()
    intervals = out_dir / "inter_event_intervals.png"
    fig.savefig(intervals, dpi=100)
    plt.close(fig)
    return [cumulative, intervals]


def wants_paper001_plots(runs: list[RunStats]) -> bool:
    """Trajectory and tracking-error figures: for formation-change scenarios or ones with obstacles."""
    return any(s.formation == "formation_change" or s.obstacles for s in runs)


def _circle(ax, centre, radius, **style):
    from matplotlib.patches import Circle

    ax.add_patch(Circle(centre, radius, **style))


def _sphere(ax, centre, radius, **style):
    u, v = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 24), np.linspace(0.0, np.pi, 12))
    ax.plot_wireframe(centre[0] + radius * np.cos(u) * np.sin(v), centre[1] + radius * np.sin(u) * np.sin(v),
                      centre[2] + radius * np.cos(v), **style)


def _obstacle_distance(path, centre) -> np.ndarray:
    return np.linalg.norm(path.positions_m - np.asarray(centre, float), axis=1)


def plot_trajectories(runs: list[RunStats], out_dir: Path) -> Path:
    """trajectories.png: every run's aircraft paths (a colour per run) and the desired trajectories
    p_d (black, dashed) in 3-D, from above (x-y) and from the side (x-z); with obstacles also both
    views zoomed on each obstacle's pass and the distance to the nearest obstacle over time. An
    obstacle is drawn as its radius r_o (filled) and its minimum safe distance r_min (red, dashed);
    the views are not to scale (x spans kilometres, y and z hundreds of metres), so circles show as
    ellipses in the data's own metres."""
    plt = pyplot()
    out_dir = output_dir(out_dir)
    labels = run_labels(runs)
    obstacles = runs[0].obstacles
    colours = [f"C{i % 10}" for i in range(len(runs))]
    desired = runs[0].paths
    rows = 2 if obstacles else 1
    fig = plt.figure(figsize=(18, 5.5 * rows))
    ax3 = fig.add_subplot(rows, 3, 1, projection="3d")
    top = fig.add_subplot(rows, 3, 2)
    side = fig.add_subplot(rows, 3, 3)
    zoom_top = fig.add_subplot(rows, 3, 4) if obstacles else None
    zoom_side = fig.add_subplot(rows, 3, 5) if obstacles else None
    distance_ax = fig.add_subplot(rows, 3, 6) if obstacles else None

    for a, path in desired.items():
        d = path.desired_m
        style = dict(color="k", linestyle="--", linewidth=0.8)
        ax3.plot(d[:, 0], d[:, 1], d[:, 2], **style)
        for ax, (i, j) in ((top, (0, 1)), (side, (0, 2)), (zoom_top, (0, 1)), (zoom_side, (0, 2))):
            if ax is not None:
                ax.plot(d[:, i], d[:, j], **style, label="desired p_d" if a == next(iter(desired)) else None)
        top.annotate(a, (d[0, 0], d[0, 1]), xytext=(2, 3), textcoords="offset points", fontsize="x-small")
    for s, label, colour in zip(runs, labels, colours):
        for n, (a, path) in enumerate(s.paths.items()):
            p = path.positions_m
            name = label if n == 0 else None
            ax3.plot(p[:, 0], p[:, 1], p[:, 2], color=colour, linewidth=1.0, label=name)
            for ax, (i, j) in ((top, (0, 1)), (side, (0, 2)), (zoom_top, (0, 1)), (zoom_side, (0, 2))):
                if ax is not None:
                    ax.plot(p[:, i], p[:, j], color=colour, linewidth=1.0, label=name)
            if distance_ax is not None:
                nearest = np.min([_obstacle_distance(path, o.center_m) for o in obstacles], axis=0)
                distance_ax.plot(path.stamps_s, nearest, color=colour, linewidth=1.0, label=name)
    for o in obstacles:
        c, r, safe = o.center_m, o.radius_m, o.min_safe_m
        _sphere(ax3, c, r, color="0.3", linewidth=0.5)
        if safe is not None:
            _sphere(ax3, c, safe, color="r", linewidth=0.3, alpha=0.4)
        for ax, (i, j) in ((top, (0, 1)), (side, (0, 2)), (zoom_top, (0, 1)), (zoom_side, (0, 2))):
            _circle(ax, (c[i], c[j]), r, color="0.3", alpha=0.8, label="obstacle r_o" if ax in (zoom_top,) else None)
            if safe is not None:
                _circle(ax, (c[i], c[j]), safe, fill=False, color="r", linestyle="--",
                        label="r_min" if ax in (zoom_top,) else None)
    if obstacles:
        o = obstacles[0]
        c, reach = o.center_m, o.potential_from_m or 10.0 * o.radius_m
        span = max(2.0 * reach, 600.0)
        for ax, j, name in ((zoom_top, 1, "y"), (zoom_side, 2, "z")):
            ax.set_xlim(c[0] - span, c[0] + span)
            inside = [path.positions_m[np.abs(path.positions_m[:, 0] - c[0]) < span, j] for s in runs for path in s.paths.values()]
            values = np.concatenate([v for v in inside if v.size] + [np.array([c[j] - (o.min_safe_m or o.radius_m),
                                                                               c[j] + (o.min_safe_m or o.radius_m)])])
            pad = 0.1 * (values.max() - values.min()) + 5.0
            ax.set_ylim(values.min() - pad, values.max() + pad)
            ax.set_xlabel("x east (m)")
            ax.set_ylabel(f"{name} {'north' if name == 'y' else 'up'} (m)")
            ax.set_title(f"{'top' if name == 'y' else 'side'} view near the obstacle at x = {c[0]:g} m")
        zoom_top.legend(fontsize="x-small", loc="best")
        for o in obstacles:
            if o.min_safe_m is not None:
                distance_ax.axhline(o.min_safe_m, color="r", linestyle="--", linewidth=0.8, label="r_min")
            distance_ax.axhline(o.radius_m, color="0.3", linewidth=0.8, label="r_o")
        close = np.concatenate([path.stamps_s[np.min([_obstacle_distance(path, q.center_m) for q in obstacles], axis=0) < 1.5 * reach]
                                for s in runs for path in s.paths.values()])
        if close.size:
            distance_ax.set_xlim(close.min(), close.max())
            distance_ax.set_ylim(0.0, 1.5 * reach)
        distance_ax.set_xlabel("t (s)")
        distance_ax.set_ylabel("distance to nearest obstacle centre (m)")
        distance_ax.set_title("obstacle distance, every aircraft")
        distance_ax.legend(fontsize="x-small", loc="upper right")
    ax3.set_xlabel("x east (m)")
    ax3.set_ylabel("y north (m)")
    ax3.set_zlabel("z up (m)")
    ax3.set_title("3-D")
    ax3.legend(fontsize="x-small", loc="upper left")
    for ax, name in ((top, "y north"), (side, "z up")):
        ax.set_xlabel("x east (m)")
        ax.set_ylabel(f"{name} (m)")
        ax.legend(fontsize="x-small", loc="best")
    top.set_title("top view (x-y)")
    side.set_title("side view (x-z)")
    fig.suptitle(f"Flown trajectories and desired p_d ({runs[0].scenario})")
    fig.tight_layout()
    return save(fig, out_dir / "trajectories.png")


def plot_tracking_error(runs: list[RunStats], out_dir: Path) -> Path:
    """tracking_error.png (paper 001 Fig. 11): sqrt(Σ_i |p_i − p_d,i|²) over time, a line per run."""
    plt = pyplot()
    out_dir = output_dir(out_dir)
    fig, ax = plt.subplots(figsize=(9, 4))
    for s, label in zip(runs, run_labels(runs)):
        ax.plot(*tracking_error_norm(s.paths), linewidth=1.0, label=label)
    for s in runs[:1]:
        for o in s.obstacles:
            paths = s.paths.values()
            times = [path.stamps_s[np.argmin(_obstacle_distance(path, o.center_m))] for path in paths]
            if times:
                ax.axvline(min(times), color="0.5", linestyle=":", linewidth=0.8, label="obstacle pass")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tracking-error norm (m)")
    ax.set_title("Norm of the tracking error, sqrt(sum_i |p_i - p_d,i|^2) (paper 001 Fig. 11)")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save(fig, out_dir / "tracking_error.png")


def plot_paper001(runs: list[RunStats], out_dir: Path) -> list[Path]:
    """The trajectory and tracking-error figures when the runs call for them (`wants_paper001_plots`)."""
    if not wants_paper001_plots(runs):
        return []
    return [plot_trajectories(runs, out_dir), plot_tracking_error(runs, out_dir)]


def plot_observer_errors(result: dict, out_dir: Path) -> Path:
    """observer_errors.png (paper 001 Fig. 10): Γ_x, Γ_v, Γ_w (summed over the aircraft) over time,
    a line per observer type, the bounds dotted; log scale (Γ_x and Γ_v start at 0: drawn from the
    first positive sample)."""
    from .observers import ERROR_NAMES, OBSERVER_LABELS

    plt = pyplot()
    out_dir = output_dir(out_dir)
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for ax, name in zip(axes, ERROR_NAMES):
        symbol, unit = ERROR_NAMES[name]
        for kind, series in result["series"].items():
            values = np.asarray(series.errors(name), float)
            ax.plot(series.t_s, np.where(values > 0.0, values, np.nan), linewidth=1.0, label=OBSERVER_LABELS.get(kind, kind))
        ax.axhline(result["bounds"][name], color="0.4", linestyle=":", linewidth=1.0, label="bound")
        ax.set_yscale("log")
        ax.set_ylabel(f"{symbol} = sum |error| ({unit})")
        ax.legend(fontsize="small", loc="upper right")
    axes[0].set_title(f"Observer estimation errors, {result['aircraft_count']} aircraft summed (paper 001 Fig. 10)")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return save(fig, out_dir / "observer_errors.png")


def _circular_runs(runs: list[RunStats]) -> list[tuple[RunStats, str]]:
    return [(s, label) for s, label in zip(runs, run_labels(runs)) if s.paper000 is not None]


def _overtaking_pair(s: RunStats):
    """The pair the figures follow: the first overtaking pair, else the first pair that avoided."""
    pairs = s.paper000.overtaking_pairs or [p for p in s.paper000.pairs if p.window_s is not None] or s.paper000.pairs
    return pairs[0] if pairs else None


def plot_paper000(runs: list[RunStats], out_dir: Path) -> list[Path]:
    """The four paper-000 figures for the circular-formation runs among `runs` (none without one)."""
    circular = _circular_runs(runs)
    if not circular:
        return []
    out_dir = output_dir(out_dir)
    return [_paper000_trajectories(circular, out_dir), _paper000_pair_distance(circular, out_dir),
            _paper000_ordering(circular, out_dir), _paper000_commands(circular, out_dir)]


def _paper000_trajectories(circular, out_dir: Path) -> Path:
    """paper000_trajectories.png (Fig. 5; Fig. 1 for the standard APF): every aircraft's path from
    above, a panel per run, the orbit dashed, starts as circles, ends as squares."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(circular), figsize=(6 * len(circular), 6), squeeze=False)
    for ax, (s, label) in zip(axes.flat, circular):
        f = s.circular_flight
        centre, radius, _ = _orbit_of(s)
        _circle(ax, centre[:2], radius, fill=False, color="0.5", linestyle="--", linewidth=0.8, label="orbit")
        for k, a in enumerate(f.ids):
            p = f.positions_m[:, k]
            line, = ax.plot(p[:, 0], p[:, 1], linewidth=1.0, label=a)
            ax.plot(*p[0, :2], "o", color=line.get_color())
            ax.plot(*p[-1, :2], "s", color=line.get_color())
        ax.set_aspect("equal")
        ax.set_title(f"{label}: max |chi| {max(s.paper000.max_course_deviation_rad.values()):.2f} rad")
        ax.set_xlabel("x east (m)")
        ax.set_ylabel("y north (m)")
        ax.legend(fontsize="small", loc="upper right")
    fig.suptitle("Trajectories on the orbit, from above (paper 000 Fig. 5; Fig. 1 for the standard APF)")
    fig.tight_layout()
    return save(fig, out_dir / "paper000_trajectories.png")


def _orbit_of(s: RunStats):
    """(centre, radius, direction) of the run's orbit."""
    p = s.paper000
    return p.orbit_center_m, p.orbit_radius_m, p.orbit_direction


def _pair_series(s: RunStats):
    """(times, distance, oriented T_prod) of the followed pair, and the pair."""
    from .circular import oriented_ordering_m2

    f, pair = s.circular_flight, _overtaking_pair(s)
    i, j = f.index(pair.ahead), f.index(pair.behind)
    centre, _, direction = _orbit_of(s)
    distance = np.hypot(*(f.positions_m[:, i, :2] - f.positions_m[:, j, :2]).T)
    return f.times_s, distance, oriented_ordering_m2(f.positions_m[:, i], f.positions_m[:, j], centre, direction), pair


def _paper000_pair_figure(circular, out_dir: Path, name: str, series, threshold_of, threshold_label: str,
                          ylabel: str, title: str, zero_line: bool = False) -> Path:
    """One of the followed pair's time series (`series`: 1 distance, 2 oriented T_prod, of
    `_pair_series`), a line per run, the scenario's threshold (`threshold_of` its paper-000 field) dashed."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for s, label in circular:
        values = _pair_series(s)
        ax.plot(values[0], values[series], linewidth=1.0, label=f"{label} ({values[3].name})")
    threshold = next((threshold_of(s.paper000) for s, _ in circular if threshold_of(s.paper000) is not None), None)
    if threshold is not None:
        ax.axhline(threshold, color="k", linestyle="--", linewidth=0.8, label=threshold_label)
    if zero_line:
        ax.axhline(0.0, color="0.5", linewidth=0.6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save(fig, out_dir / name)


def _paper000_pair_distance(circular, out_dir: Path) -> Path:
    """paper000_pair_distance.png (Fig. 6): the followed pair's distance over time, a line per run, d_o dashed."""
    return _paper000_pair_figure(circular, out_dir, "paper000_pair_distance.png", 1, lambda p: p.danger_radius_m, "d_o",
                                 "distance (m)", "Distance between UAV i and UAV i+1 (paper 000 Fig. 6)")


def _paper000_ordering(circular, out_dir: Path) -> Path:
    """paper000_tprod.png (Fig. 7): the followed pair's oriented T_prod (> 0: i ahead), T_tresh dashed."""
    return _paper000_pair_figure(circular, out_dir, "paper000_tprod.png", 2, lambda p: p.overtake_threshold_m2, "T_tresh",
                                 "T_prod, oriented (m^2)",
                                 "Triple product T_prod of (i, i+1); its sign change is the overtaking (paper 000 Fig. 7)",
                                 zero_line=True)


def _paper000_commands(circular, out_dir: Path) -> Path:
    """paper000_commands.png: for the followed pair, the course relative to the orbit's tangent
    flown (solid) and commanded (dashed), and the ground speed flown against the airspeed command,
    a column per run."""
    from . import paper000
    from .circular import command_deviation_rad

    plt = pyplot()
    fig, axes = plt.subplots(2, len(circular), figsize=(6 * len(circular), 7), squeeze=False, sharex=True)
    for column, (s, label) in enumerate(circular):
        f, pair = s.circular_flight, _overtaking_pair(s)
        centre, _, direction = _orbit_of(s)
        for a in (pair.ahead, pair.behind):
            k = f.index(a)
            flown = paper000.course_deviation_rad(f.courses_rad[:, k], f.positions_m[:, k], centre, direction)
            commanded = command_deviation_rad(flown, f.course_cmd_rad[:, k], f.courses_rad[:, k])
            line, = axes[0, column].plot(f.times_s, np.degrees(flown), linewidth=1.0, label=f"{a} flown")
            axes[0, column].plot(f.times_s, np.degrees(commanded), "--", color=line.get_color(), linewidth=0.8, label=f"{a} command")
            axes[1, column].plot(f.times_s, f.speeds_mps[:, k], color=line.get_color(), linewidth=1.0, label=f"{a} flown (ground speed)")
            axes[1, column].plot(f.times_s, f.airspeed_cmd_mps[:, k], "--", color=line.get_color(), linewidth=0.8, label=f"{a} command")
        axes[0, column].set_title(f"{label}: course - orbit tangent (deg)")
        axes[1, column].set_title(f"{label}: airspeed (m/s)")
        axes[1, column].set_xlabel("t (s)")
        axes[0, column].legend(fontsize="x-small")
        axes[1, column].legend(fontsize="x-small")
    fig.suptitle("Commands against the flown values, the overtaking pair")
    fig.tight_layout()
    return save(fig, out_dir / "paper000_commands.png")
