"""Several runs as one table (the paper-001 Table 3 comparison).

The baseline is the first run with the periodic trigger (else the first run): every other run's
broadcast count is reported as a reduction against it, aircraft by aircraft.

With obstacles or a reference correction in the runs, a second table carries the avoidance and
path numbers of `stats` (obstacle clearance, deviation in the avoidance window, curvature, jerk,
QP fallbacks), and when the runs differ in avoidance method a verdict compares the methods metric
by metric, from the numbers alone (the first run of each method; APF-CBF first when present).
The figures are in `plots`.
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Optional

from .paper_tables import format_table1, format_table3, table1_claims, table1_lines, table3_rows
from .report import AVOIDANCE_NAMES, avoidance_columns, wants_avoidance_table
from .results import AircraftStats, RunStats, finite_or_none, run_stats
from .tables import Column, render


@dataclass
class ComparisonRow:
    """One aircraft of one run, against the baseline run's same aircraft."""

    run: str
    trigger: str
    mode: str
    avoidance: str
    observer: str
    aircraft: str
    reduction_pct: Optional[float]  # broadcasts fewer than the baseline's, %
    min_separation_m: float
    collisions: int
    delivery_ratio: Optional[float]
    obstacle_violations: Optional[int]
    stats: AircraftStats


@dataclass
class MetricVerdict:
    metric: str
    unit: str
    aggregate: str  # over the aircraft: min, max, mean, sum; run: a swarm number
    larger_is_better: bool
    reference_value: Optional[float]
    other_value: Optional[float]
    better: Optional[str]  # a method, "equal", or None when a value is missing
    difference: Optional[float]
    relative_pct: Optional[float]
    ratio: Optional[float]
    note: str = ""


@dataclass
class Verdict:
    reference: str
    other: str
    reference_run: str
    other_run: str
    metrics: list[MetricVerdict]


@dataclass
class Comparison:
    baseline: str
    rows: list[ComparisonRow]
    verdicts: list[Verdict]
    runs: list[RunStats] = field(repr=False)

    def to_jsonable(self) -> dict:
        rows = [{**{k: v for k, v in dataclasses.asdict(r).items() if k != "stats"}, **dataclasses.asdict(r.stats)} for r in self.rows]
        table1 = table1_lines(self.runs)
        return finite_or_none({"baseline": self.baseline, "rows": rows, "verdict": [dataclasses.asdict(v) for v in self.verdicts],
                               "paper001_table3": [dataclasses.asdict(r) for r in table3_rows(self.runs)],
                               "paper000_table1": [dataclasses.asdict(x) for x in table1],
                               "paper000_claims": [dataclasses.asdict(x) for x in table1_claims(table1)] if table1 else []})

    def to_json(self) -> str:
        return json.dumps(self.to_jsonable(), indent=2, allow_nan=False)


def compare(runs: list) -> Comparison:
    stats = [run_stats(r) for r in runs]
    baseline = next((s for s in stats if s.trigger == "periodic"), stats[0])
    rows = []
    for s in stats:
        for aircraft, a in s.aircraft.items():
            base = baseline.aircraft[aircraft].broadcasts if aircraft in baseline.aircraft else None
            rows.append(ComparisonRow(s.run, s.trigger, s.mode, s.avoidance, s.observer, aircraft,
                                      None if not base else 100.0 * (1.0 - a.broadcasts / base), s.min_separation_m, s.collisions,
                                      s.delivery_ratio, s.obstacle_violations, a))
    return Comparison(baseline.run, rows, verdicts(stats), stats)


# (label, unit, aggregate over the aircraft, larger is better, per-aircraft attribute or a run-level one)
VERDICT_METRICS = (
    ("min obstacle clearance", "m", "min", True, "obstacle_clearance_m"),
    ("obstacle violations", "", "run", False, "obstacle_violations"),
    ("min separation", "m", "run", True, "min_separation_m"),
    ("max avoidance deviation", "m", "max", False, "avoidance_deviation_max_m"),
    ("avoidance deviation rms", "m", "mean", False, "avoidance_deviation_rms_m"),
    ("max curvature", "1/m", "max", False, "max_curvature_per_m"),
    ("max curvature in window", "1/m", "max", False, "avoidance_max_curvature_per_m"),
    ("jerk integral", "m^2/s^5", "sum", False, "jerk_integral_m2ps5"),
    ("jerk integral in window", "m^2/s^5", "sum", False, "avoidance_jerk_integral_m2ps5"),
    ("QP fallbacks", "", "sum", False, "qp_fallbacks"),
    ("tracking rms", "m", "mean", False, "tracking_rms_m"),
)
AGGREGATE_NAMES = {"min": "lowest aircraft", "max": "highest aircraft", "mean": "mean over aircraft", "sum": "sum over aircraft", "run": "swarm"}
AGGREGATES = {"min": min, "max": max, "sum": sum, "mean": lambda v: sum(v) / len(v)}


def aggregate(s: RunStats, how: str, key: str):
    if how == "run":
        return getattr(s, key)
    values = [v for v in (getattr(a, key) for a in s.aircraft.values()) if v is not None]
    return AGGREGATES[how](values) if values else None


def verdicts(stats: list[RunStats]) -> list[Verdict]:
    """Per pair of avoidance methods (the reference against each other one): per metric both values,
    which is better and by how much (difference, and relative to the other's value). Empty when the
    runs share one method. Circular-formation runs are compared by paper 000's Table 1 instead."""
    first_of: dict[str, RunStats] = {}
    for s in stats:
        if s.paper000 is None:
            first_of.setdefault(s.avoidance, s)
    if len(first_of) < 2:
        return []
    reference = "apf_cbf" if "apf_cbf" in first_of else next(iter(first_of))
    return [Verdict(reference, other, first_of[reference].run, first_of[other].run,
                    [_metric_verdict(first_of[reference], first_of[other], reference, other, metric) for metric in VERDICT_METRICS])
            for other in first_of if other != reference]


def _metric_verdict(a: RunStats, b: RunStats, reference: str, other: str, metric) -> MetricVerdict:
    label, unit, how, larger_better, key = metric
    va, vb = aggregate(a, how, key), aggregate(b, how, key)
    better = difference = relative = ratio = None
    if va is not None and vb is not None:
        difference = va - vb
        relative = 100.0 * difference / abs(vb) if vb else None
        ratio = va / vb if vb else None
        if abs(difference) <= 1e-9 * max(abs(va), abs(vb), 1e-300):
            better = "equal"
        else:
            better = reference if (difference > 0) == larger_better else other
    note = ""
    if key == "qp_fallbacks":
        for run, method in ((b, other), (a, reference)):
            if run.total("qp_solves") == 0:
                note = f"{AVOIDANCE_NAMES.get(method, method)} solved no QP"
    return MetricVerdict(label, unit, how, larger_better, va, vb, better, difference, relative, ratio, note)


# ----------------------------------------------------------------------------- text

TRIGGER_COLUMNS = (
    Column("trigger", lambda r: r.trigger, width=10, left=True),
    Column("avoid", lambda r: r.avoidance, width=14, left=True),
    Column("mode", lambda r: r.mode, width=10, left=True),
    Column("aircraft", lambda r: r.aircraft, width=9, left=True),
    Column("bcasts", lambda r: r.stats.broadcasts, "d", 8),
    Column("lost", lambda r: r.stats.broadcasts_lost, "d", 6),
    Column("reduct %", lambda r: r.reduction_pct, ".1f", 10),
    Column("iet min s", lambda r: r.stats.inter_event_min_s, ".3f", 11),
    Column("iet med s", lambda r: r.stats.inter_event_median_s, ".3f", 11),
    Column("track rms m", lambda r: r.stats.tracking_rms_m, ".2f", 13),
    Column("min sep m", lambda r: r.min_separation_m, ".2f", 11),
    Column("delivery %", lambda r: r.delivery_ratio and 100 * r.delivery_ratio, ".2f", 12),
)
AVOIDANCE_COLUMNS = avoidance_columns((Column("avoid", lambda r: r[0].avoidance, width=9, left=True),
                                       Column("observer", lambda r: r[0].observer, width=9, left=True),
                                       Column("aircraft", lambda r: r[0].aircraft, width=9, left=True)), with_times=False)


def format_comparison(c: Comparison) -> str:
    lines = [f"baseline: {c.baseline}", "", *render(TRIGGER_COLUMNS, c.rows)]
    if any(wants_avoidance_table(s) for s in c.runs):
        lines += ["", "avoidance and path smoothness (window: within the potential's reach of an obstacle or another aircraft; "
                      "dev = |p - p_d| there; kappa = |v x a|/|v|^3 in 1/m; jerk = integral of |j|^2 dt in m^2/s^5)",
                  *render(AVOIDANCE_COLUMNS, [(r, r.stats) for r in c.rows])]
    for v in c.verdicts:
        lines += ["", *format_verdict(v)]
    table3 = table3_rows(c.runs)
    if table3:
        lines += ["", *format_table3(table3)]
    table1 = table1_lines(c.runs)
    if table1:
        lines += ["", *format_table1(table1)]
    return "\n".join(lines)


def _value(value, unit: str) -> str:
    if value is None:
        return "-"
    if isinstance(value, int):
        return f"{value}"
    text = f"{value:.3e}" if value != 0 and (abs(value) < 1e-2 or abs(value) >= 1e5) else f"{value:.2f}"
    return f"{text} {unit}".rstrip()


def format_verdict(v: Verdict) -> list[str]:
    name_ref, name_other = AVOIDANCE_NAMES.get(v.reference, v.reference), AVOIDANCE_NAMES.get(v.other, v.other)
    lines = [f"{name_ref} vs {name_other} (runs {v.reference_run} and {v.other_run}; from the numbers alone)"]
    for m in v.metrics:
        head = f"  {m.metric:<25}{name_ref} {_value(m.reference_value, m.unit):<20}{name_other} {_value(m.other_value, m.unit):<20}"
        if m.better is None:
            tail = "not comparable (a value is missing)"
        elif m.better == "equal":
            tail = "equal"
        else:
            winner = AVOIDANCE_NAMES.get(m.better, m.better)
            relative = "" if m.ratio is None else f" ({name_ref}/{name_other} = {m.ratio:.3g})"
            tail = f"{winner} better by {_value(abs(m.difference), m.unit)}{relative}"
        note = f"; {m.note}" if m.note else ""
        lines.append(f"{head}{tail}{note}   [{AGGREGATE_NAMES[m.aggregate]}, {'larger' if m.larger_is_better else 'smaller'} is better]")
    return lines

