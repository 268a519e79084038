"""Several runs as one table (the paper-001 Table 3 comparison), and the trigger plots of its
Fig. 8 (cumulative events over time) and Fig. 9 (inter-event intervals).

The baseline is the first run with the periodic trigger (else the first run): every other run's
broadcast count is reported as a reduction against it, aircraft by aircraft.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .stats import finite_or_none, run_stats


def compare(runs: list) -> dict:
    stats = [run_stats(r, with_events=True) for r in runs]
    baseline = next((s for s in stats if s["trigger"] == "periodic"), stats[0])
    rows = []
    for s in stats:
        for aircraft, a in s["aircraft"].items():
            base = baseline["aircraft"].get(aircraft, {}).get("broadcasts")
            rows.append({
                "run": s["run"], "trigger": s["trigger"], "mode": s["mode"], "aircraft": aircraft,
                "broadcasts": a["broadcasts"], "broadcasts_lost": a["broadcasts_lost"],
                "reduction_pct": None if not base else 100.0 * (1.0 - a["broadcasts"] / base),
                "inter_event_min_s": a["inter_event_min_s"], "inter_event_median_s": a["inter_event_median_s"],
                "tracking_rms_m": a.get("tracking_rms_m"), "min_separation_m": s["min_separation_m"],
                "collisions": s["collisions"], "delivery_ratio": s["delivery_ratio"],
            })
    return {"baseline": baseline["run"], "rows": rows, "runs": stats}


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_table(result: dict) -> str:
    lines = [f"baseline: {result['baseline']}", "",
             f"{'trigger':<10}{'mode':<10}{'aircraft':<9}{'bcasts':>8}{'lost':>6}{'reduct %':>10}{'iet min s':>11}"
             f"{'iet med s':>11}{'track rms m':>13}{'min sep m':>11}{'delivery %':>12}"]
    for r in result["rows"]:
        lines.append(f"{r['trigger']:<10}{r['mode']:<10}{r['aircraft']:<9}{r['broadcasts']:>8}{_fmt(r['broadcasts_lost'], 'd'):>6}"
                     f"{_fmt(r['reduction_pct'], '.1f'):>10}{_fmt(r['inter_event_min_s'], '.3f'):>11}"
                     f"{_fmt(r['inter_event_median_s'], '.3f'):>11}{_fmt(r['tracking_rms_m'], '.2f'):>13}"
                     f"{r['min_separation_m']:>11.2f}{_fmt(r['delivery_ratio'] and 100 * r['delivery_ratio'], '.2f'):>12}")
    return "\n".join(lines)


def to_json(result: dict) -> str:
    rows_only = {"baseline": result["baseline"], "rows": result["rows"]}
    return json.dumps(finite_or_none(rows_only), indent=2, allow_nan=False)


def plot_triggers(result: dict, out_dir: Path) -> list[Path]:
    """Fig. 8: cumulative broadcasts over time, one panel per aircraft, a line per run.
    Fig. 9: inter-event interval distributions, a panel per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = result["runs"]
    aircraft = list(runs[0]["aircraft"])
    label = [f"{s['trigger']} ({s['mode']})" for s in runs]

    cols = min(4, len(aircraft))
    rows = (len(aircraft) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False, sharex=True)
    for ax, a in zip(axes.flat, aircraft):
        for s, name in zip(runs, label):
            stamps = s["events"].get(a, [])
            counts = np.arange(1, len(stamps) + 1)
            ax.step([*stamps, s["duration_s"]], [*counts, len(stamps)], where="post", label=name)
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
        gaps = np.concatenate([np.diff(s["events"][a]) for a in aircraft if len(s["events"].get(a, [])) > 1] or [np.zeros(0)])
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
