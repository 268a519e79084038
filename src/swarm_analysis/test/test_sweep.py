"""`uavswarm sweep`: the same three short cases on a local process pool and on a dask cluster the
test starts (loopback, worker processes) give the same table; the failing case's saved scenario
file replays to the same numbers; seeds vary the gust field and nothing else is random; the
roster size is an axis; bad keys and values stop the sweep before any case runs; an interrupted
sweep leaves no table.

The three cases fly the default scenario (four aircraft on a 500 m orbit, no collision avoidance)
for 1 s at safety distances r = 10, 300 and 2000 m. Without an avoidance section r only measures,
so all three fly the same paths. The aircraft sit on slots 90° apart, 40 m outside the orbit:
every pair is at least the chord 2·500·sin 45° = 707 m apart and none more than the diameter of
the 540 m circle, 1080 m. So 10 and 300 m are kept and r = 2000 m is broken by all six pairs.
"""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm_analysis.cli import main
from swarm_analysis.results import run_stats
from swarm_analysis.sweep import Case, parse_grid, plan, run_case, outcome_of, split_values, sweep_axes
from uav_sim_node.scenario import ScenarioError, resolve

REPO = Path(__file__).resolve().parents[3]
DEFAULT = REPO / "ros_ws" / "config" / "default.yaml"
PAPER000 = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
GRID = ["--grid", "duration_s=1", "--grid", "safety_distance_m=10,300,2000"]
LIGHT_GUSTS = {"type": "wind", "turbulence": {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7,
                                              "vertical_length_m": 50.0}}
"""Beard & McLain Table 4.1, light turbulence at 50 m."""


def rows_of(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    assert main(["sweep", "--scenario", str(DEFAULT), *GRID, "--workers", "2", "--out", str(out)]) == 1  # one case fails
    return out


def test_the_table_holds_each_case_with_the_outcome_the_geometry_gives(local_sweep):
    rows = rows_of(local_sweep / "results.csv")
    assert [r["case"] for r in rows] == ["case_0000", "case_0001", "case_0002"]
    assert [float(r["safety_distance_m"]) for r in rows] == [10.0, 300.0, 2000.0]
    assert [r["status"] for r in rows] == ["ok", "ok", "collision"]
    assert [int(r["collisions"]) for r in rows] == [0, 0, math.comb(4, 2)]
    separations = {float(r["min_separation_m"]) for r in rows}
    assert len(separations) == 1, "the safety distance only measures here: every case flies the same paths"
    assert 2 * 500.0 * math.sin(math.pi / 4) <= separations.pop() <= 2 * 540.0
    assert {int(r["broadcasts_total"]) for r in rows} == {4 * 50}  # periodic: every aircraft every step of 1 s at 50 Hz
    facts = json.loads((local_sweep / "sweep.json").read_text())
    assert facts["failed"] == ["case_0002"] and facts["axes"] == {"duration_s": [1], "safety_distance_m": [10, 300, 2000]}
    assert sorted(p.name for p in (local_sweep / "failures").iterdir()) == ["case_0002.yaml"]
    assert not list(local_sweep.rglob("*.partial"))


def test_a_dask_cluster_gives_the_same_table(local_sweep, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
                      scheduler_port=0) as cluster:
        address = cluster.scheduler_address.removeprefix("tcp://")
        assert address.startswith("127.0.0.1:")
        assert main(["sweep", "--scenario", str(DEFAULT), *GRID, "--executor", f"dask://{address}", "--out", str(tmp_path)]) == 1
    assert (tmp_path / "results.csv").read_bytes() == (local_sweep / "results.csv").read_bytes()
    assert (tmp_path / "failures" / "case_0002.yaml").read_text() == (local_sweep / "failures" / "case_0002.yaml").read_text()
    assert "dask cluster at tcp://127.0.0.1" in json.loads((tmp_path / "sweep.json").read_text())["executed_on"]


def test_the_failing_case_file_replays_to_the_same_result(local_sweep, tmp_path):
    saved = local_sweep / "failures" / "case_0002.yaml"
    assert main(["sim", "--scenario", str(saved), "--out", str(tmp_path), "--name", "replay"]) == 0
    replayed = outcome_of(run_stats(tmp_path / "replay"))
    row = rows_of(local_sweep / "results.csv")[2]
    assert replayed["status"] == "collision" and replayed["failure"] == row["failure"]
    for key in ("collisions", "broadcasts_total"):
        assert replayed[key] == int(row[key])
    for key in ("min_separation_m", "min_separation_t_s", "tracking_rms_max_m", "safety_distance_m"):
        assert replayed[key] == float(row[key]), key  # repr in the CSV: the same double


def test_seeds_draw_the_gust_field_and_change_the_flight():
    axes = sweep_axes([("disturbance", [LIGHT_GUSTS]), ("duration_s", [1.0])], 2)
    cases = plan(PAPER000.read_text(), axes, seeds=2)
    assert [dict(c.values)["disturbance.seed"] for c in cases] == [0, 1]
    assert "seed" not in LIGHT_GUSTS and all(dict(c.values)["disturbance"] == LIGHT_GUSTS for c in cases)  # values set, not edited
    fields = [resolve(c.text).disturbance.wind_field for c in cases]
    point = np.array([100.0, -50.0, 100.0])
    assert not np.allclose(fields[0].gust_enu(point, 3.0), fields[1].gust_enu(point, 3.0))
    first, second, again = run_case(cases[0]), run_case(cases[1]), run_case(cases[0])
    assert first.outcome["status"] == second.outcome["status"] == "ok"
    assert first.outcome["tracking_rms_max_m"] != second.outcome["tracking_rms_max_m"]
    assert again == first, "a case is deterministic: the seed is its only draw"


def test_seeds_on_a_scenario_without_gusts_are_refused(tmp_path, capsys):
    assert main(["sweep", "--scenario", str(DEFAULT), "--seeds", "3", "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "--seeds = 3" in error and "nothing is" in error and "--grid" in error
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("grid, named", [
    ("communication.trigger.polcy=periodic", "communication.trigger.polcy"),
    ("communication.trigger.policy=periodic,sometimes", "communication.trigger.policy"),
    ("collision_avoidance.method=apf_cbf", "collision_avoidance.method"),  # the file has no such section
    ("aircraft[7].mass_kg=200", "aircraft[7].mass_kg"),
    ("duration_s", "--grid"),
    ("disturbance.seed=1,2 --seeds 2", "disturbance.seed = None: expected one axis per key"),
    ("aircraft=4,0", "--aircraft = 0: expected an integer ≥ 1"),
])
def test_a_bad_key_or_value_stops_the_sweep_before_any_case_runs(tmp_path, capsys, grid, named):
    out = tmp_path / "out"
    grid, *more = grid.split(" ")
    assert main(["sweep", "--scenario", str(DEFAULT), "--grid", grid, *more, "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("invalid scenario: ") and named in error, error
    assert not out.exists()


@pytest.mark.parametrize("executor, named", [
    (["--executor", "dask:127.0.0.1:8786"], "--executor = 'dask:127.0.0.1:8786': expected local or dask://HOST:PORT"),
    (["--executor", "dask://127.0.0.1:8786", "--workers", "2"], "--workers = 2: expected no value with a dask executor"),
    (["--workers", "0"], "--workers = 0: expected an integer ≥ 1"),
])
def test_a_bad_executor_is_refused_before_any_case_runs(tmp_path, capsys, executor, named):
    out = tmp_path / "out"
    assert main(["sweep", "--scenario", str(DEFAULT), "--grid", "duration_s=1", *executor, "--out", str(out)]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists()


def test_the_roster_size_is_an_axis_and_its_failing_case_replays_with_it(tmp_path):
    """`--grid aircraft=2,5`: N aircraft fly (periodic broadcasts: N · 50 per second at 50 Hz);
    at r = 2000 m every pair of the 5 collides (the geometry of the module docstring: all
    within the 1080 m diameter), and the saved case replays with the `--aircraft 5` it names."""
    out = tmp_path / "out"
    grid = ["--grid", "aircraft=2,5", "--grid", "duration_s=0.2", "--grid", "safety_distance_m=2000"]
    assert main(["sweep", "--scenario", str(DEFAULT), *grid, "--workers", "1", "--out", str(out)]) == 1
    rows = rows_of(out / "results.csv")
    assert [int(r["aircraft"]) for r in rows] == [2, 5]
    assert [int(r["broadcasts_total"]) for r in rows] == [2 * 10, 5 * 10]
    assert [int(r["collisions"]) for r in rows] == [math.comb(2, 2), math.comb(5, 2)]
    saved = out / "failures" / "case_0001.yaml"
    assert "# replay: uavswarm sim --scenario case_0001.yaml --aircraft 5\n" in saved.read_text()
    assert main(["sim", "--scenario", str(saved), "--aircraft", "5", "--out", str(tmp_path), "--name", "replay"]) == 0
    replayed = outcome_of(run_stats(tmp_path / "replay"))
    assert replayed["min_separation_m"] == float(rows[1]["min_separation_m"])
    assert replayed["collisions"] == int(rows[1]["collisions"])


def test_grid_values_parse_as_json_then_yaml():
    assert split_values("1,[2, 3],{a: 4, b: 5}") == ["1", "[2, 3]", "{a: 4, b: 5}"]
    assert parse_grid("k=1e-3,true,periodic,[1, 2],{a: 4}") == ("k", [1e-3, True, "periodic", [1, 2], {"a": 4}])


def test_a_case_that_raises_is_a_failing_case_with_its_error():
    result = run_case(Case("case_x", (), "name: broken\n"))
    assert result.failed and result.outcome["status"] == "error"
    assert result.outcome["failure"].startswith("ScenarioError: ") and "duration_s" in result.outcome["failure"]


def test_an_interrupted_sweep_leaves_no_table(tmp_path):
    """SIGINT to the sweep's process group (Ctrl-C) once the first case is in: exit 130, no results."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "swarm_analysis.cli", "sweep", "--scenario", str(DEFAULT), "--grid", "duration_s=1",
                             "--grid", f"safety_distance_m={','.join(str(10 + k) for k in range(40))}", "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        for line in proc.stderr:
            if "1/40 cases" in line:
                break
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    assert not (out / "results.csv").exists() and not list(out.rglob("*.partial"))


def test_with_pyarrow_the_table_is_also_parquet_with_the_same_values(tmp_path):
    parquet = pytest.importorskip("pyarrow.parquet")
    from swarm_analysis.sweep import write_tables

    rows = [{"case": "case_0000", "k": 1, "x": 0.1, "status": "ok", "none": None},
            {"case": "case_0001", "k": "periodic", "x": 1e-300, "status": "collision", "none": None}]
    assert [p.name for p in write_tables(tmp_path, rows)] == ["results.csv", "results.parquet"]
    table = parquet.read_table(tmp_path / "results.parquet").to_pylist()
    assert [r["x"] for r in table] == [0.1, 1e-300] and [r["k"] for r in table] == ["1", '"periodic"']  # mixed: JSON text
    assert [r["status"] for r in table] == ["ok", "collision"] and not list(tmp_path.glob("*.partial"))
