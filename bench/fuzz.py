"""Scenario fuzzing counts: the generators of tests/test_scenario_fuzz.py run for many more cases.

    .venv/bin/python bench/fuzz.py [cases]     # default 300; writes bench/results/fuzz.json

Counts accepted-and-flown and cleanly rejected files (mutated shipped scenarios and random
documents), and the rejection keys by top-level section. Any other exception ends the run with
its traceback: that is a loader defect.
"""
from __future__ import annotations

import json
import sys
import time
from collections import Counter
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results" / "fuzz.json"
sys.path.insert(0, str(REPO / "tests"))

import test_scenario_fuzz as fuzz  # noqa: E402  (the generators live with the test)
from uav_sim_node.scenario import ScenarioError, resolve  # noqa: E402


def main(cases: int) -> None:
    outcomes: dict[str, Counter] = {"mutated": Counter(), "random": Counter()}
    sections: Counter = Counter()

    def record(kind: str, text: str) -> None:
        outcome = fuzz.check(text)
        outcomes[kind][outcome] += 1
        if outcome == "rejected":
            try:
                resolve(text)
            except ScenarioError as err:
                sections[err.key.split(".")[0].split("[")[0]] += 1

    @settings(max_examples=cases, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    @given(case=fuzz.mutated())
    def mutated(case):
        record("mutated", yaml.safe_dump(case[1], allow_unicode=True))

    @settings(max_examples=cases, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    @given(doc=fuzz.values)
    def random(doc):
        record("random", yaml.safe_dump(doc, allow_unicode=True))

    start = time.perf_counter()
    mutated()
    random()
    result = {"cases_per_kind": cases, "outcomes": {k: dict(v) for k, v in outcomes.items()},
              "rejected_by_section": dict(sections.most_common()), "wall_s": time.perf_counter() - start}
    RESULTS.write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 300)
