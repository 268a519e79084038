"""The papers' own result tables, to print ours beside them.

Paper 000 Table 1 (6-DOF Zagi models, d_o = 100 m, T_tresh = 5·10³, the overtaking pair over its
manoeuvre): APFfCM I_course 62.38 rad·s, I_path 798.1 m·s, U 43.76, χ_sum 4.69 rad; standard
APF 107.42, 966.1, –, 7.76. Ours are the overtaking pairs (`circular.Paper000Stats.overtaking_pairs`)
of every circular-formation run with either method, with the paper's claims checked on them: APFfCM
lower on I_course, I_path and χ_sum, and no turn-around (max |χ| < π) with APFfCM while the
standard APF turns round.

Paper 001 Table 3 (trigger counts in 100 s, aircraft 1-4): without ETM every 0.1 s sample, 1000
each; SETM 738, 562, 683, 681; DETM 502, 298, 321, 302. It is compared only with runs of the
scenario set up like the paper's (`paper001_table3`): sampling, minimum interval, controller on
event-sampled errors; other scenarios sample every step and would not be like for like.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from . import paper000
from .report import AVOIDANCE_NAMES, pair_metric_columns
from .results import RunStats
from .tables import Column, fmt, render

PAPER001_TABLE3 = {"periodic": (1000, 1000, 1000, 1000), "static": (738, 562, 683, 681), "dynamic": (502, 298, 321, 302)}
TABLE3_SCENARIOS = ("paper001_table3",)
TRIGGER_NAMES = {"periodic": "without ETM", "static": "SETM", "dynamic": "DETM"}


@dataclass(frozen=True)
class Table3Row:
    trigger: str
    aircraft: str
    ours: int
    paper: int
    ours_reduction_pct: Optional[float]  # against our run without ETM
    paper_reduction_pct: float  # against the paper's 1000


def table3_rows(runs: list[RunStats]) -> list[Table3Row]:
    """Our counts beside paper 001 Table 3, for the runs of a Table 3 scenario (the first run of
    each trigger); empty when there are none."""
    first = {}
    for s in runs:
        if s.scenario in TABLE3_SCENARIOS:
            first.setdefault(s.trigger, s)
    baseline = first.get("periodic")
    rows = []
    for trigger in ("periodic", "static", "dynamic"):
        if trigger not in first:
            continue
        for i, (aircraft, a) in enumerate(first[trigger].aircraft.items()):
            if i >= len(PAPER001_TABLE3[trigger]):
                break
            base = baseline.aircraft[aircraft].broadcasts if baseline is not None else None
            paper = PAPER001_TABLE3[trigger][i]
            rows.append(Table3Row(trigger, aircraft, a.broadcasts, paper,
                                  None if not base else 100.0 * (1.0 - a.broadcasts / base), 100.0 * (1.0 - paper / 1000.0)))
    return rows


TABLE3_COLUMNS = (
    Column("trigger", lambda r: TRIGGER_NAMES[r.trigger], width=13, left=True),
    Column("aircraft", lambda r: r.aircraft, width=9, left=True),
    Column("ours", lambda r: r.ours, "d", 7),
    Column("paper", lambda r: r.paper, "d", 7),
    Column("ours reduct %", lambda r: r.ours_reduction_pct, ".1f", 15),
    Column("paper reduct %", lambda r: r.paper_reduction_pct, ".1f", 16),
)


def format_table3(rows: list[Table3Row]) -> list[str]:
    return ["paper 001 Table 3, ours beside the paper's (broadcasts in 100 s; reduction against without ETM)",
            *render(TABLE3_COLUMNS, rows)]


TABLE1_METHODS = ("apffcm", "standard_apf")


@dataclass(frozen=True)
class Table1Line:
    method: str
    source: str  # "paper" or the run
    pair: Optional[str]
    integral_course_rad_s: Optional[float]
    integral_path_m_s: Optional[float]
    control_effort: Optional[float]
    chi_sum_rad: Optional[float]
    max_course_deviation_rad: Optional[float] = None
    min_distance_m: Optional[float] = None
    time_to_reform_s: Optional[float] = None
    max_command_deviation_rad: Optional[float] = None  # the turn the guidance asked for (an autopilot may fly less)


def table1_lines(runs: list[RunStats]) -> list[Table1Line]:
    """Paper 000 Table 1 beside our overtaking pairs, method by method; empty without a
    circular-formation run of either method."""
    ours = {m: [s for s in runs if s.paper000 is not None and s.avoidance == m] for m in TABLE1_METHODS}
    if not any(ours.values()):
        return []
    lines = []
    for method in TABLE1_METHODS:
        paper = paper000.PAPER_TABLE_1[method]
        lines.append(Table1Line(method, "paper", None, paper.integral_course_rad_s, paper.integral_path_m_s, paper.control_effort,
                                paper.chi_sum_rad))
        for s in ours[method]:
            for pair in s.paper000.overtaking_pairs:
                lines.append(Table1Line(method, s.run, pair.name, pair.integral_course_rad_s, pair.integral_path_m_s, pair.control_effort,
                                        pair.chi_sum_rad, pair.max_course_deviation_rad, pair.min_distance_m, s.paper000.time_to_reform_s,
                                        pair.max_command_deviation_rad))
    return lines


@dataclass(frozen=True)
class Table1Claim:
    claim: str
    paper: Optional[bool]  # None: the paper gives no number for it
    ours: Optional[bool]  # None: a run is missing
    numbers: str


TABLE1_LOWER = (("I_course", "integral_course_rad_s"), ("I_path", "integral_path_m_s"), ("chi_sum", "chi_sum_rad"))


def table1_claims(lines: list[Table1Line]) -> list[Table1Claim]:
    """The paper's claims on the first run of each method: APFfCM lower on I_course, I_path and
    χ_sum; APFfCM no turn-around (max |χ| < π), the standard APF a turn-around (≥ π)."""
    first = {m: next((x for x in lines if x.method == m and x.source != "paper"), None) for m in TABLE1_METHODS}
    paper = {m: next(x for x in lines if x.method == m and x.source == "paper") for m in TABLE1_METHODS}
    a, b = first["apffcm"], first["standard_apf"]
    claims = []
    for name, key in TABLE1_LOWER:
        ours_a, ours_b = (None, None) if a is None or b is None else (getattr(a, key), getattr(b, key))
        holds = None if ours_a is None or ours_b is None else ours_a < ours_b
        claims.append(Table1Claim(f"APFfCM lower {name}", getattr(paper["apffcm"], key) < getattr(paper["standard_apf"], key), holds,
                                  f"ours {fmt(ours_a, '.2f')} vs {fmt(ours_b, '.2f')}"))
    for method, line, wants_turn in (("APFfCM", a, False), ("standard APF", b, True)):
        deviation = None if line is None else line.max_course_deviation_rad
        holds = None if deviation is None else (deviation >= math.pi) == wants_turn
        claims.append(Table1Claim(f"{method} {'turns round' if wants_turn else 'does not turn round'} (max |chi| "
                                  f"{'>=' if wants_turn else '<'} pi)", True, holds, f"ours max |chi| {fmt(deviation, '.2f')} rad"))
    return claims


TABLE1_COLUMNS = (
    Column("method", lambda x: AVOIDANCE_NAMES.get(x.method, x.method), width=14, left=True),
    Column("source", lambda x: "paper" if x.source == "paper" else "ours", width=8, left=True),
    Column("pair", lambda x: x.pair, width=11, left=True),
    *pair_metric_columns("U", 9),
    Column("re-form s", lambda x: x.time_to_reform_s, ".2f", 11),
)


def _verdict(value: Optional[bool]) -> str:
    return "-" if value is None else ("holds" if value else "does not hold")


def format_table1(lines: list[Table1Line]) -> list[str]:
    out = ["paper 000 Table 1, ours beside the paper's (the overtaking pair over its manoeuvre window; "
           "U: the paper's units are garbled, ours rad*s^2)", *render(TABLE1_COLUMNS, lines), ""]
    for claim in table1_claims(lines):
        out.append(f"  {claim.claim:<44} paper: {_verdict(claim.paper):<14} ours: {_verdict(claim.ours):<14} ({claim.numbers})")
    return out
