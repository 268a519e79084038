"""The trigger-rate comparison end to end: compare_triggers.sh runs the default scenario three
times as 4-process lockstep runs over DDS (periodic, static, dynamic) and `uavswarm compare`
tables them. Counts are what the recorder received over the wire, checked against the nodes'
own counters."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from conftest import BIN, DEFAULT_SCENARIO, REPO
from uav_sim_node.scenario import load

pytestmark = pytest.mark.dds
COMPARE_SH = REPO / "ros_ws" / "launch" / "compare_triggers.sh"


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "triggers"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", UAVSWARM_PYTHON=sys.executable)
    env.pop("ROS_DOMAIN_ID", None)  # each run claims a domain of its own
    result = subprocess.run(["bash", COMPARE_SH, "--scenario", DEFAULT_SCENARIO, "--duration", "10", "--out", out],
                            env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr + result.stdout
    table = json.loads(subprocess.run([BIN / "uavswarm", "compare", out / "periodic", out / "static", out / "dynamic", "--json"],
                                      check=True, capture_output=True, text=True).stdout)
    return out, result, table


def by_trigger(table):
    rows = {}
    for r in table["rows"]:
        rows.setdefault(r["trigger"], {})[r["aircraft"]] = r
    return rows


def test_dynamic_sends_fewer_than_static_and_both_fewer_than_periodic(comparison):
    rows = by_trigger(comparison[2])
    for aircraft in ("uav1", "uav2", "uav3", "uav4"):
        periodic, static, dynamic = (rows[t][aircraft]["broadcasts"] for t in ("periodic", "static", "dynamic"))
        assert dynamic < static < periodic, (aircraft, periodic, static, dynamic)
        assert rows["dynamic"][aircraft]["reduction_pct"] >= 50.0


def test_counts_on_the_wire_equal_the_nodes_counters(comparison):
    for r in comparison[2]["rows"]:
        assert r["broadcasts_lost"] == 0, r
        assert r["delivery_ratio"] == 1.0, r


def heard_position_error_bound_m(scenario, max_accel_mps2: float = 3.0 * 9.81) -> float:
    """How far a neighbour's position as heard (the receivers' estimate) may be from where it is.
    Between events T = w_p‖E_p‖² + w_v‖E_v‖² (+ a ŵ term ≥ 0) stays at or below the threshold, so
    ‖E_p‖ ≤ √(threshold/w_p); the static threshold is fixed, the dynamic one never exceeds
    max(u_adp(0), J/ν) (u̇ ≤ J − ν u while T ≥ 0). The minimum inter-event time may hold a fire
    back for that long, over which the constant-velocity estimate drifts by ½ a t² at most (a
    within the 3 g envelope of the default scenario's point mass)."""
    p = scenario.communication.trigger.parameters()
    threshold = p.threshold if hasattr(p, "threshold") else max(p.initial, p.j_gain / p.nu_per_s)
    return (threshold / p.position_weight) ** 0.5 + 0.5 * max_accel_mps2 * p.min_inter_event_s ** 2


def tracking_rms_allowance_m(scenario) -> float:
    """How much an event trigger may add to an aircraft's tracking-error RMS over periodic sending.
    The heard error ε of each neighbour enters the law (formation_guidance.tracking) only through
    the consensus term k_c Σ_j w_ij (δ_i − δ̂_j), so the deviations obey, to first order,
    δ' = −(k_p I + k_c L) δ + k_c W ε. −(k_p I + k_c L) is Metzler with row sums −k_p, so its
    exponential is non-negative with row sums e^{−k_p t}: the peak gain from ε to δ is
    k_c d/k_p (d = Σ_j w_ij = 2 on the default ring), and an RMS difference is at most the peak.
    The inner velocity loops (k_v = 1/s, the autopilot's τ ≤ 2 s) lag this first-order model; a
    second-order lag of damping ζ ≥ 0.33 (here ζ ≥ 1/(2√(τ (k_p + 2 k_c d))) = 0.44) has a peak
    gain (1 + q)/(1 − q) ≤ 2 times its DC gain (q its overshoot), hence the factor 2. About
    0.5 m for the dynamic trigger, against tracking errors of metres."""
    g = scenario.guidance
    in_degree = max(sum(w for _, w in edges) for edges in scenario.communication.in_edges.values())
    return 2.0 * g.consensus_gain_per_s * in_degree * heard_position_error_bound_m(scenario) / g.position_gain_per_s


def test_no_zeno_behaviour_and_no_loss_of_safety_or_tracking(comparison):
    scenario = load(DEFAULT_SCENARIO)
    rows = by_trigger(comparison[2])
    for trigger in ("static", "dynamic"):
        triggered = load(DEFAULT_SCENARIO, trigger=trigger)
        minimum = triggered.communication.trigger.parameters().min_inter_event_s
        allowance_m = tracking_rms_allowance_m(triggered)
        for aircraft, r in rows[trigger].items():
            assert r["inter_event_min_s"] >= minimum - 1e-9 and r["inter_event_min_s"] > 0, r
            assert r["tracking_rms_m"] <= rows["periodic"][aircraft]["tracking_rms_m"] + allowance_m, (r, allowance_m)
            assert r["min_separation_m"] > scenario.safety_distance_m and r["collisions"] == 0, r


def test_table_and_plots_are_written(comparison):
    out, result, _table = comparison
    assert "reduct %" in result.stdout and "dynamic" in result.stdout
    for png in ("trigger_counts.png", "inter_event_intervals.png"):
        data = (out / png).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, png
