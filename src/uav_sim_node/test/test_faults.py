"""Fault injection at the receiver (`uav_sim_node.faults`), message validation and stale neighbours
in the shared per-aircraft step (`OnboardStack`), and the in-process runner under faults.

Bounds are the models' own: loss rates within 5 binomial standard deviations of p (or of the
Gilbert-Elliott chain's stationary loss), mean burst length 1/P(bad → good), delays in whole
steps ceil(d/dt), an uncertainty radius v_u (a − a_stale)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from event_comm import BroadcastReport, Correction, NeighbourEstimate, NeighbourTable
from uav_sim_node import wire
from uav_sim_node.agent import build_agent
from uav_sim_node.faults import FaultsConfig, FaultyDelivery, LinkFaults, link_rng
from uav_sim_node.onboard import OnboardStack
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import ScenarioError, load

REPO = Path(__file__).resolve().parents[3]
DEFAULT = REPO / "ros_ws" / "config" / "default.yaml"
DT = 0.02


def link(seed=0, receiver=1, sender=2, **section) -> LinkFaults:
    return LinkFaults(FaultsConfig.model_validate(section), DT, link_rng(seed, receiver, sender))


def five_sigma(p: float, n: int) -> float:
    return 5.0 * math.sqrt(p * (1.0 - p) / n)


def test_links_are_deterministic_and_independent():
    section = {"drop": {"model": "independent", "probability": 0.3}, "delay": {"fixed_s": 0.0, "jitter_s": 0.1}}
    a, b, other = link(7, **section), link(7, **section), link(7, receiver=3, **section)
    da, db, do = ([l.delivery_steps(j) for j in range(2000)] for l in (a, b, other))
    assert da == db
    assert da != do


@pytest.mark.parametrize("p", [0.1, 0.3, 0.5])
def test_independent_drop_rate(p):
    n = 20000
    faults = link(3, drop={"model": "independent", "probability": p})
    lost = sum(not faults.delivery_steps(j) for j in range(n))
    assert abs(lost / n - p) < five_sigma(p, n)


def test_a_silenced_radio_loses_every_broadcast_of_its_window_and_draws_as_before():
    """uav2 silent from 1.0 s for 0.5 s (steps 50..74): those broadcasts are lost at the receiver,
    every other one arrives as on the same link without the silence (the stream is drawn alike)."""
    section = {"delay": {"fixed_s": 0.04, "jitter_s": 0.02}}
    silent = FaultsConfig.model_validate({**section, "silence": [{"aircraft": "uav2", "at_s": 1.0, "for_s": 0.5}]})
    faults = LinkFaults(silent, DT, link_rng(0, 1, 2), silent.silent_steps("uav2", DT))
    plain = link(0, **section)
    for j in range(200):
        steps, unsilenced = faults.delivery_steps(j), plain.delivery_steps(j)
        assert steps == ([] if 50 <= j <= 74 else unsilenced), j
    assert silent.silent_steps("uav1", DT) == ()
    assert FaultsConfig.model_validate({"silence": [{"aircraft": "uav3", "at_s": 2.0}]}).silent_steps("uav3", DT) == ((100, math.inf),)


def test_gilbert_elliott_stationary_loss_and_burst_length():
    g2b, b2g = 0.05, 0.25
    faults = link(11, drop={"model": "gilbert_elliott", "good_to_bad": g2b, "bad_to_good": b2g, "loss_good": 0.0, "loss_bad": 1.0})
    lost = np.array([not faults.delivery_steps(j) for j in range(50000)])
    stationary = g2b / (g2b + b2g)
    assert faults.config.drop.mean_loss == pytest.approx(stationary)
    # the chain's samples are correlated: allow the burst-inflated variance, (1 + ρ)/(1 − ρ), ρ = 1 − g2b − b2g
    rho = 1.0 - g2b - b2g
    assert abs(lost.mean() - stationary) < five_sigma(stationary, lost.size) * math.sqrt((1 + rho) / (1 - rho))
    edges = np.flatnonzero(np.diff(np.r_[0, lost.astype(int), 0]))
    bursts = edges[1::2] - edges[::2]
    assert abs(bursts.mean() - 1.0 / b2g) < 5.0 * math.sqrt((1 - b2g) / b2g**2 / bursts.size)  # geometric burst lengths


@pytest.mark.parametrize("delay_s, steps", [(0.0, 1), (0.01, 1), (0.02, 1), (0.05, 3), (0.2, 10)])
def test_fixed_delay_in_whole_steps(delay_s, steps):
    faults = link(delay={"fixed_s": delay_s})
    assert [faults.delivery_steps(j) for j in (0, 5)] == [[steps], [5 + steps]]
    assert steps == max(1, math.ceil(round(delay_s / DT, 9)))


def test_jitter_stays_within_its_interval():
    faults = link(delay={"fixed_s": 0.05, "jitter_s": 0.1})
    delays = {faults.delivery_steps(0)[0] for _ in range(2000)}
    assert delays <= set(range(3, 9)) and len(delays) > 3  # ceil(0.05/dt) .. ceil(0.15/dt)


def test_duplicates_come_one_step_after_the_first_copy():
    faults = link(duplicate={"probability": 0.25})
    out = [faults.delivery_steps(j) for j in range(8000)]
    doubled = [d for d in out if len(d) == 2]
    assert all(d[1] == d[0] + 1 for d in doubled)
    assert abs(len(doubled) / len(out) - 0.25) < five_sigma(0.25, len(out))


def test_reordered_broadcasts_are_overtaken():
    delivery = FaultyDelivery({"uav2": link(reorder={"probability": 0.3, "extra_s": 0.1})}, DT)
    for j in range(200):
        delivery.push("uav2", j, j)
    order = [item for k in range(220) for item in delivery.due(k)]
    assert sorted(order) == list(range(200))
    assert any(a > b for a, b in zip(order, order[1:]))


# ----------------------------------------------------------------------------- the shared step

def stack(faults: str | None = None, token: int = 0) -> OnboardStack:
    scenario = load(DEFAULT, duration_s=2.0, faults=faults)
    return OnboardStack(build_agent(scenario, "uav2"), scenario.final_step, scenario.faults, token)


def broadcast(sender="uav1", seq=1, t=0.0, position=(500.0, 0.0, 150.0), velocity=(0.0, 40.0, 0.0), token=0):
    """A broadcast as an rclpy message (a writer's), to be altered and then `heard`."""
    report = BroadcastReport(sender, seq, t, np.array(position, float), np.array(velocity, float), Correction.none())
    return wire.broadcast_message(report, None, token)


def heard(msg: wire.Odometry) -> wire.HeardBroadcast:
    """What a receiver reads of `msg`: rclpy's bytes, read by the codec."""
    return wire.received_broadcast(wire.serialize_message(msg))


def malformed(token: int) -> dict[str, bytes]:
    """One message's bytes per rejection reason, in the order `broadcast_rejection` checks them."""
    nan, wrong_frame, far_future, zero_q = broadcast(token=token), broadcast(token=token), broadcast(t=1e6, token=token), broadcast(token=token)
    nan.pose.pose.position.x = float("nan")
    wrong_frame.child_frame_id = "uav3/base_link"
    zero_q.pose.pose.orientation.w = zero_q.pose.pose.orientation.x = zero_q.pose.pose.orientation.y = zero_q.pose.pose.orientation.z = 0.0
    messages = {"sender_mismatch": wrong_frame, "non_finite": nan, "foreign": broadcast(token=99),
                "implausible_speed": broadcast(velocity=(0.0, 2000.0, 0.0), token=token),
                "implausible_position": broadcast(position=(2e6, 0.0, 0.0), token=token),
                "implausible_orientation": zero_q, "future_stamp": far_future}
    truncated = wire.serialize_message(broadcast(token=token))[:-8]  # ends inside the twist covariance
    return {"malformed": truncated, **{reason: wire.serialize_message(msg) for reason, msg in messages.items()}}


def test_every_rejection_reason_is_counted_and_nothing_reaches_the_table():
    s = stack(token=5)
    s.advance(0)
    for reason, data in malformed(5).items():
        msg = s.read_broadcast(data)
        if reason == "malformed":
            assert msg is None  # not an Odometry: dropped before anything reads it
            continue
        if reason == "foreign":
            assert not s.of_this_run("uav1", msg)  # lockstep: dropped before the inbox counts it
        assert not s.on_broadcast("uav1", msg), reason
    assert {r: s.rejected[r] for r in wire.BROADCAST_REJECTIONS} == {**{r: 1 for r in wire.BROADCAST_REJECTIONS}, "foreign": 2}
    assert s.delivery.due(10**6) == [] and s.agent.neighbours.latest == {}
    assert s.on_broadcast("uav1", heard(broadcast(token=5)))
    status = s.diagnostics(0, None)["uav2/event_comm"]
    assert all(status[f"rejected_{r}"] == s.rejected[r] for r in wire.BROADCAST_REJECTIONS)


def test_duplicated_and_overtaken_broadcasts_are_rejected_by_sequence():
    s = stack()
    s.advance(0)
    for seq in (1, 3, 3, 2):
        s.on_broadcast("uav1", heard(broadcast(seq=seq, t=0.0)))
    for report in s.delivery.due(1):
        s.agent.neighbours.receive(report)
    assert s.agent.neighbours.latest["uav1"].seq == 3
    assert s.agent.neighbours.rejected["stale"] == 2


def test_no_nan_reaches_the_guidance_whatever_arrives():
    rng = np.random.default_rng(4)
    s = stack()
    s.step(0)
    for k in range(1, 60):
        msg = broadcast(seq=k, t=(k - 1) * DT, position=rng.normal(0, 3e5, 3), velocity=rng.normal(0, 300, 3))
        if k % 2:  # every other message is corrupted, the rest plausible and taken
            values = [msg.pose.pose.position, msg.twist.twist.linear, msg.pose.pose.orientation]
            setattr(values[k % 3], "xyz"[k % 3], [float("nan"), float("inf"), -float("inf"), 1e300][k % 4])
        s.on_broadcast("uav1", heard(msg))
        s.advance(k)
        s.decide(k)
        assert np.all(np.isfinite(s.agent.command))
        assert all(np.all(np.isfinite(e.position_m)) for e in s.agent.neighbours.estimates(k * DT))
    assert s.agent.neighbours.latest["uav1"].seq >= 58 and sum(s.rejected.values()) >= 25


def test_stale_neighbour_uncertainty_grows_at_its_speed_and_recovers():
    table = NeighbourTable(["uav1"], stale_after_s=0.5, uncertainty_growth_mps=40.0)
    table.receive(BroadcastReport("uav1", 1, 0.0, np.zeros(3), np.array([40.0, 0, 0])))
    assert table.estimates(0.5)[0].uncertainty_m == 0.0 and not table.stale
    for t in (0.6, 1.0, 3.0):
        assert table.estimates(t)[0].uncertainty_m == pytest.approx(40.0 * (t - 0.5))
    assert table.stale == {"uav1"} and table.stale_events == 1
    table.receive(BroadcastReport("uav1", 2, 3.0, np.zeros(3), np.array([40.0, 0, 0])))
    assert table.estimates(3.02)[0].uncertainty_m == 0.0
    assert table.status()["stale_recoveries"] == 1 and table.status()["stale_neighbours"] == ""


def test_stale_neighbour_grows_the_filter_sphere():
    """The paper-001 guidance keeps a stale neighbour's sphere bigger by the uncertainty radius."""
    scenario = load(REPO / "ros_ws" / "config" / "paper001_formation.yaml", duration_s=1.0)
    guidance = build_agent(scenario, "uav2").guidance
    fresh = NeighbourEstimate("uav1", np.zeros(3), np.zeros(3), 0.0, Correction.none())
    stale = NeighbourEstimate("uav1", np.zeros(3), np.zeros(3), 3.0, Correction.none(), uncertainty_m=12.5)
    radii = [guidance._bodies(0.0, [n]).radii_m[0] for n in (fresh, stale)]
    assert radii[1] - radii[0] == pytest.approx(12.5)


# ----------------------------------------------------------------------------- runs and the section

def states_of(swarm: InProcessSwarm, steps: int) -> dict[str, list[np.ndarray]]:
    out = {a.id: [] for a in swarm.agents}
    for k in range(steps):
        swarm.step(k)
        for stack_ in swarm.alive(k):
            out[stack_.id].append(stack_.agent.kinematics().position_m.copy())
    return out


FAULTS = ("drop.model=gilbert_elliott,drop.good_to_bad=0.1,drop.bad_to_good=0.3,delay.fixed_s=0.05,delay.jitter_s=0.04,"
          "duplicate.probability=0.1,reorder.probability=0.1,reorder.extra_s=0.06,seed=5")


def test_faulty_runs_are_reproducible_and_differ_from_fault_free():
    runs = [states_of(InProcessSwarm(load(DEFAULT, duration_s=3.0, faults=f)), 150) for f in (FAULTS, FAULTS, None)]
    assert all(np.array_equal(runs[0][a], runs[1][a]) for a in runs[0])
    assert any(not np.array_equal(runs[0][a], runs[2][a]) for a in runs[0])
    swarm = InProcessSwarm(load(DEFAULT, duration_s=3.0, faults=FAULTS))
    states_of(swarm, 150)
    delivery = swarm.by_id["uav2"].delivery
    assert delivery.dropped > 0 and delivery.duplicated > 0 and delivery.delayed > 0


def test_a_killed_aircraft_takes_no_step_after_its_time_and_the_others_go_on():
    scenario = load(DEFAULT, duration_s=2.0, faults="kill=[{aircraft: uav3, at_s: 1.0}]")
    out = states_of(InProcessSwarm(scenario), scenario.final_step + 1)
    assert len(out["uav3"]) == 50 and all(len(out[a]) == 101 for a in ("uav1", "uav2", "uav4"))


@pytest.mark.parametrize("faults, key", [
    ("drop.model=independent,drop.probability=1.5", "faults.drop.probability"),
    ("drop.model=bursty", "faults.drop.model"),
    ("delay.fixed_s=-0.1", "faults.delay.fixed_s"),
    ("kill=[{aircraft: uav9, at_s: 1.0}]", "faults.kill[0].aircraft"),
    ("kill=[{aircraft: uav1, at_s: 500.0}]", "faults.kill[0].at_s"),
    ("freeze=[{aircraft: uav1, at_s: 1.0}]", "faults.freeze[0].for_s"),
    ("drop", "--faults"),
    ("delay.typo_s=1", "faults.delay.typo_s"),
    ("silence=[{aircraft: uav9, at_s: 1.0}]", "faults.silence[0].aircraft"),
    ("silence=[{aircraft: uav1, at_s: 500.0}]", "faults.silence[0].at_s"),
])
def test_invalid_faults_name_the_key(faults, key):
    with pytest.raises(ScenarioError) as err:
        load(DEFAULT, faults=faults)
    assert err.value.key == key, str(err.value)
