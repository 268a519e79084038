"""`uavswarm plan --scenario FILE [--out DIR]` (swarm_analysis.planning) as a user runs it: the
ranked routes of every aircraft sorted by suppression probability with their figures, the map
and the JSON written, the same numbers as the planner's own; a bad file or one without a route
is a clear error naming its key, and nothing is written. `uavswarm describe` tells the launcher
whether to start the planner node."""
from __future__ import annotations

import json
import subprocess

import pytest
import yaml

from conftest import BIN, DEFAULT_SCENARIO, PAPER002_SCENARIO
from uav_sim_node.scenario import load


def uavswarm(*args) -> subprocess.CompletedProcess:
    return subprocess.run([BIN / "uavswarm", *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "maps"
    result = uavswarm("plan", "--scenario", PAPER002_SCENARIO, "--out", out)
    assert result.returncode == 0, result.stderr
    return result, out


def table_rows(stdout: str) -> list[list[str]]:
    lines = stdout.splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("aircraft"))
    rows = []
    for line in lines[header + 1:]:
        if not line.strip():
            break
        rows.append(line.split())
    return rows


def test_the_ranked_routes_are_printed_sorted_by_suppression(planned):
    result, _out = planned
    rows = table_rows(result.stdout)
    plan = load(PAPER002_SCENARIO).plan
    for aircraft in plan.aircraft:
        ranked = [r for r in rows if r[0] == aircraft.task.aircraft_id and r[1] != "flown"]
        assert [r[1].rstrip("*") for r in ranked] == [str(k) for k in range(1, len(aircraft.ranked) + 1)]
        printed = [float(r[4]) for r in ranked]
        assert printed == sorted(printed)
        for row, route in zip(ranked, aircraft.ranked):  # length, curvature, suppression, clearances as planned
            assert [float(v) for v in row[2:7]] == pytest.approx(
                [route.length_m, route.max_curvature_per_m, route.suppression_probability, route.clearance_m,
                 route.air_defence_clearance_m], abs=0.06)
    # uav2 was re-planned through an intermediate point: its flown route is its own row.
    assert [r[1] for r in rows if r[0] == "uav2"][-1] == "flown"
    assert "uav2: flies rank 2 (re-planned through an intermediate point" in result.stdout


def test_the_map_and_the_table_are_written(planned):
    _result, out = planned
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "plan.png"]
    png = (out / "plan.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    data = json.loads((out / "plan.json").read_text())
    assert set(data["aircraft"]) == {"uav1", "uav2"}
    assert data["aircraft"]["uav2"]["resolution"] == "intermediate point"
    for entry in data["aircraft"].values():
        suppression = [r["suppression_probability"] for r in entry["ranked"]]
        assert suppression == sorted(suppression)


def test_a_bad_file_names_its_key_and_writes_nothing(tmp_path):
    raw = yaml.safe_load(PAPER002_SCENARIO.read_text())
    raw["planner"]["area"]["cell_m"] = -100.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    out = tmp_path / "out"
    result = uavswarm("plan", "--scenario", bad, "--out", out)
    assert result.returncode == 2
    assert "planner.area.cell_m = -100.0: expected a number > 0" in result.stderr
    assert not out.exists() and result.stdout == ""


def test_a_problem_without_a_route_says_why_and_writes_nothing(tmp_path):
    raw = yaml.safe_load(PAPER002_SCENARIO.read_text())
    raw["planner"]["air_defence"].append({"name": "SAM gap", "center_m": [1500.0, 500.0], "radius_m": 200.0})
    raw["planner"]["air_defence"].append({"name": "SAM top", "center_m": [1500.0, 1650.0], "radius_m": 400.0})
    closed = tmp_path / "closed.yaml"
    closed.write_text(yaml.safe_dump(raw))
    out = tmp_path / "out"
    result = uavswarm("plan", "--scenario", closed, "--out", out)
    assert result.returncode == 2
    assert result.stderr.startswith("invalid scenario: planner = '(no route)': expected") and "strongly connected" in result.stderr
    assert not out.exists()
    described = uavswarm("describe", closed)  # the launcher's first step: nothing would start
    assert described.returncode == 2 and "strongly connected" in described.stderr


def test_a_file_without_a_planner_is_named(tmp_path):
    result = uavswarm("plan", "--scenario", DEFAULT_SCENARIO, "--out", tmp_path / "out")
    assert result.returncode == 2 and "planner = None: expected a planner section" in result.stderr


def test_describe_tells_the_launcher_whether_a_planner_runs():
    assert "planner=true" in uavswarm("describe", PAPER002_SCENARIO).stdout.splitlines()
    assert "planner=false" in uavswarm("describe", DEFAULT_SCENARIO).stdout.splitlines()
