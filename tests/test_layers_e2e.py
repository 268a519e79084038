"""End-to-end: a case of the safety matrix flown as processes over real DDS in lockstep, against the
in-process run: 16 aircraft swapping through one point at 200 m/s with an obstacle on uav1's leg,
the altitude layers (`layered`), every broadcast 200-250 ms late and 30 % of them lost.

Every aircraft process plans every aircraft's reference from the scenario (the layers' committed
references), so the processes must agree with each other and with the in-process runner to the
bit: the recording equals the in-process run to 1e-9 in every state, command and broadcast, and
the states recorded keep every pair ≥ r̲_ij = 9 m (at the samples; between them the property test
of the same family measures continuously).
"""
from __future__ import annotations

import itertools
import subprocess

import numpy as np
import pytest
import yaml

from conftest import BIN, PAPER001_SCENARIO, by_topic, recorded_swarm_run
from swarm_analysis.encounters import EncounterCase

pytestmark = pytest.mark.dds
FAULTS = {"delay": {"fixed_s": 0.2, "jitter_s": 0.05}, "drop": {"model": "independent", "probability": 0.3}}
PAIR_MINIMUM_M = 9.0


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    base = yaml.safe_load(PAPER001_SCENARIO.read_text())
    base["collision_avoidance"]["layered"] = {"lag_allowance_m": 6.0, "vertical_lag_allowance_m": 1.0}
    base["collision_avoidance"]["method"] = "layered"
    raw = EncounterCase("swap", 16, 1, meet_s=10.0, after_s=2.0).scenario(base, FAULTS)  # the layers reached by 8.7 s
    path = tmp_path_factory.mktemp("layers") / "swap16.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory, scenario_file):
    return recorded_swarm_run(tmp_path_factory.mktemp("lockstep"), "--scenario", scenario_file, "--mode", "lockstep", timeout=600)[0]


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory, scenario_file):
    out = tmp_path_factory.mktemp("inprocess")
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", scenario_file, "--out", out, "--name", "ip"], check=True, capture_output=True)
    return out / "ip"


def test_sixteen_aircraft_over_a_late_lossy_link_equal_the_inprocess_run(lockstep_run, inprocess_run):
    distributed, local = by_topic(lockstep_run), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local)
    assert len([t for t in local if t.endswith("/state")]) == 16
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"


def test_the_recorded_states_keep_every_pair_apart(lockstep_run):
    states = by_topic(lockstep_run)
    positions = {topic: np.array([s[1:4] for s in samples]) for topic, samples in states.items() if topic.endswith("/state")}
    closest = min(float(np.linalg.norm(positions[a] - positions[b], axis=1).min()) for a, b in itertools.combinations(positions, 2))
    assert closest >= PAIR_MINIMUM_M
