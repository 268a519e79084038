"""The papers' own result tables, to print ours beside them.

Paper 001 Table 3 (trigger counts in 100 s, aircraft 1-4): without ETM every 0.1 s sample, 1000
each; SETM 738, 562, 683, 681; DETM 502, 298, 321, 302. It is compared only with runs of the
scenario set up like the paper's (`paper001_table3`): sampling, minimum interval, controller on
event-sampled errors; other scenarios sample every step and would not be like for like.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .results import RunStats
from .tables import Column, render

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
