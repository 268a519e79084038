"""The fault table: paper 001's scenario and swap-sides crossings of 4 and 8 aircraft, with each
collision avoidance (apf_cbf, cone_cbf), under lost and late broadcasts and a killed aircraft.

    .venv/bin/python bench/faults.py [--quick]     # writes bench/results/faults.json, prints the README table

Rows (per scenario and method): no faults; independent loss of 10, 30, 50 % of the broadcasts at
each receiver; a fixed delay of 50 and 200 ms; one aircraft killed mid-run. Every receiver treats a
neighbour silent for more than STALE_AFTER_S as stale (`communication.stale`; the longest
fault-free inter-event time is recorded beside it). Most rows run in the in-process runner (the
same per-aircraft step, faults decided there from the seed); the DDS_ROWS run as lockstep
processes through `swarm.sh`, where the kill is a real SIGKILL and the clock declares the aircraft
lost. Columns: pairs that came within r̲_ij (collisions), the smallest separation, the closest
obstacle approach over r̲_ik, tracking error |p − p_d| (RMS and max over the surviving aircraft),
the largest lag |p − p_ref| behind the corrected reference, broadcasts recorded against sent,
broadcasts lost to the fault at the receivers, and for DDS rows whether every surviving process
exited cleanly. Then the claimed tolerance of the collision-cone filter, derived from its
parameters (`cone_tolerance`), beside what the rows measured.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results" / "faults.json"
PAPER001 = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
CROSSING = REPO / "ros_ws" / "config" / "crossing_swap.yaml"
METHODS = ("apf_cbf", "cone_cbf")
STALE_AFTER_S = 2.0
PAPER001_DURATION_S = 40.0  # both formation changes' transients and the obstacle pass (t ≈ 30 s)
SEED = 12
FAULT_ROWS = {
    "none": "",
    "drop 10 %": "drop.model=independent,drop.probability=0.1",
    "drop 30 %": "drop.model=independent,drop.probability=0.3",
    "drop 50 %": "drop.model=independent,drop.probability=0.5",
    "delay 50 ms": "delay.fixed_s=0.05",
    "delay 200 ms": "delay.fixed_s=0.2",
    "kill": "kill",
}
DDS_ROWS = (("paper001 4", "apf_cbf", "drop 30 %"), ("paper001 4", "cone_cbf", "drop 30 %"),
            ("paper001 4", "apf_cbf", "kill"), ("paper001 4", "cone_cbf", "kill"))


# ----------------------------------------------------------------------------- cases

def crossing_case(n: int):
    """n aircraft line abreast, 50 m apart, each sent to its mirror slot at 5 s (τ = 5 s as in
    crossing_swap.yaml); with 4 aircraft an obstacle on one new lane 10 m above it, at x = 5 km."""
    from swarm_analysis.crossings import SwapCase

    ys = [50.0 * (i - (n - 1) / 2.0) for i in range(n)]
    slots = tuple((y, 0.0) for y in reversed(ys))
    obstacle = (n // 2 - 1, 0.0, 10.0, 5000.0) if n == 4 else None
    return SwapCase(slots, tuple(reversed(range(n))), 5.0, 5.0, 30.0 if n == 4 else 20.0, obstacle)


def scenario_texts() -> dict[str, tuple[str, float]]:
    """name → (scenario YAML with stale neighbours on, kill time of its killed aircraft)."""
    def with_stale(raw: dict) -> str:
        raw = dict(raw)
        raw["communication"] = {**raw["communication"], "stale": {"after_s": STALE_AFTER_S}}
        return yaml.safe_dump(raw, sort_keys=False)

    paper = yaml.safe_load(PAPER001.read_text())
    paper["duration_s"] = PAPER001_DURATION_S
    crossing = yaml.safe_load(CROSSING.read_text())
    return {"paper001 4": (with_stale(paper), 20.0),
            "crossing 4": (with_stale(crossing_case(4).scenario(crossing)), 6.0),
            "crossing 8": (with_stale(crossing_case(8).scenario(crossing)), 6.0)}


def faults_override(row: str, kill_s: float, killed: str) -> str:
    spec = FAULT_ROWS[row]
    if spec == "kill":
        spec = f"kill=[{{aircraft: {killed}, at_s: {kill_s}}}]"
    return ",".join(s for s in (f"seed={SEED}", spec) if s)


KILLED = "uav3"
LAG_FROM_S = {"paper001 4": 20.0}
"""From when the lag behind the corrected reference is measured: paper 001's aircraft start off
their slots and converge during the first formation change (the envelope's e is claimed after it)."""


# ----------------------------------------------------------------------------- measurements

class Measure:
    """Step hook of the in-process runner: pair and obstacle approaches (continuous between
    samples, `crossings.Approaches`; a killed aircraft's pairs only up to its kill, as the runner
    no longer moves it), tracking error against p_d and lag against p_ref of the aircraft alive at
    each step, and the longest interval between an aircraft's broadcasts."""

    def __init__(self, scenario, lag_from_s: float = 0.0):
        from swarm_analysis.crossings import Approaches

        self.scenario = scenario
        self.lag_from_s = lag_from_s
        self.approaches = Approaches(scenario)
        self.squared_errors: list[float] = []
        self.max_error_m = 0.0
        self.max_lag_m = 0.0
        self.last_broadcast_s: dict[str, float] = {}
        self.longest_silence_s = 0.0
        self.previous_positions: dict[str, np.ndarray] = {}  # p(t_{k−1}), against p_ref(t_{k−1}) decided then

    def advanced(self, k: int, swarm) -> None:
        alive = {s.id for s in swarm.alive(k)}
        dead = np.array([not ({self.scenario.ids[i], self.scenario.ids[j]} <= alive) for i, j in self.approaches.pairs], dtype=bool)
        frozen = self.approaches.pair_m[dead].copy()
        self.approaches.advanced(k, swarm)
        self.approaches.pair_m[dead] = frozen
        t = k * self.scenario.step_s
        for stack in swarm.stacks:
            sent = stack.agent.gate.last_sent
            if sent is not None and stack.id in alive:
                previous = self.last_broadcast_s.get(stack.id, 0.0)
                self.longest_silence_s = max(self.longest_silence_s, sent.stamp_s - previous)
                self.last_broadcast_s[stack.id] = sent.stamp_s
        for stack in swarm.stacks:
            if stack.id not in alive:
                continue
            agent = stack.agent
            p = agent.kinematics().position_m
            error = float(np.linalg.norm(p - self.scenario.desired_trajectory(agent.id).sample(t).position_m))
            self.squared_errors.append(error * error)
            self.max_error_m = max(self.max_error_m, error)
            reference = getattr(agent.guidance, "last_reference", None)
            if reference is not None and agent.id in self.previous_positions and t - self.scenario.step_s >= self.lag_from_s:
                self.max_lag_m = max(self.max_lag_m, float(np.linalg.norm(self.previous_positions[agent.id] - reference.position_m)))
            self.previous_positions[agent.id] = p.copy()

    def published(self, k, t_ns, messages) -> None:
        pass


def inprocess_row(args) -> dict:
    name, method, row, text, kill_s = args
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    scenario = resolve(text, avoidance=method, faults=faults_override(row, kill_s, KILLED))
    swarm = InProcessSwarm(scenario)
    measure = Measure(scenario, LAG_FROM_S.get(name, 0.0))
    wall_s = swarm.run([measure])
    return {"scenario": name, "method": method, "faults": row, "runner": "in-process", **summarise(scenario, swarm, measure),
            "wall_s": wall_s}


def summarise(scenario, swarm, measure: Measure) -> dict:
    avoidance = scenario.avoidance
    approaches = measure.approaches
    pair_min = avoidance.pair_minimum_m
    separation = float(approaches.pair_m.min())
    obstacle = [float(approaches.obstacle_m[:, o].min() / avoidance.obstacle_minimum_m(ob.radius_m)) for o, ob in enumerate(scenario.obstacles)]
    stacks = swarm.stacks
    dropped = sum(s.delivery.dropped for s in stacks)
    received = sum(sum(s.received.values()) for s in stacks)
    return {"collisions": int((approaches.pair_m < pair_min).sum()), "min_separation_m": separation, "pair_minimum_m": pair_min,
            "closest_pair": approaches.closest_pair()[1],
            "obstacle_over_minimum": min(obstacle, default=None),
            "tracking_rms_m": math.sqrt(float(np.mean(measure.squared_errors))), "tracking_max_m": measure.max_error_m,
            "max_reference_lag_m": measure.max_lag_m,
            "broadcasts_sent": sum(s.agent.gate.counters.events for s in stacks), "broadcasts_recorded": None,
            "received_at_neighbours": received, "lost_to_faults": dropped,
            "stale_events": sum(s.agent.neighbours.stale_events for s in stacks),
            "qp_fallbacks": sum(s.agent.guidance.correction.status.fallbacks for s in stacks),
            "clean_exits": None, "longest_silence_s": measure.longest_silence_s,
            "max_broadcasts_per_aircraft": max(s.agent.gate.counters.events for s in stacks)}


# ----------------------------------------------------------------------------- lockstep rows

def dds_row(name: str, method: str, row: str, text: str, kill_s: float) -> dict:
    """One lockstep run through swarm.sh on a domain of its own; measured from its recording."""
    from swarm_analysis.results import run_stats
    from uav_sim_node.domain import claim, release

    work = Path(tempfile.mkdtemp(prefix="faults_"))
    scenario_file = work / "scenario.yaml"
    scenario_file.write_text(text)
    domain = claim(os.getpid())
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain), UAVSWARM_PYTHON=sys.executable)
    start = time.perf_counter()
    try:
        result = subprocess.run(["bash", REPO / "ros_ws" / "launch" / "swarm.sh", "--scenario", scenario_file, "--mode", "lockstep",
                                 "--avoidance", method, "--faults", faults_override(row, kill_s, KILLED), "--out", work / "runs"],
                                env=env, capture_output=True, text=True, timeout=900)
    finally:
        release(domain)
    wall_s = time.perf_counter() - start
    (run,) = [p for p in (work / "runs").iterdir() if p.is_dir()]
    stats = run_stats(run)
    logs = run / "logs"
    survivors = [a for a in stats.aircraft if not (row == "kill" and a == KILLED)]
    clean = all("finished:" in (logs / f"{a}.log").read_text() for a in survivors) and result.returncode == 0
    clock_log = (logs / "clock.log").read_text()
    # a killed aircraft's own count is its last diagnostics' (every 1 s): compared for the survivors
    recorded = sum(stats.aircraft[a].broadcasts for a in survivors)
    sent = sum(stats.aircraft[a].broadcasts_sent or 0 for a in survivors)
    samples = {a: s.states for a, s in stats.aircraft.items()}
    pooled = math.sqrt(sum(samples[a] * (s.tracking_rms_m or 0.0) ** 2 for a, s in stats.aircraft.items()) / sum(samples.values()))
    return {"scenario": name, "method": method, "faults": row, "runner": "lockstep DDS", "collisions": stats.collisions,
            "min_separation_m": stats.min_separation_m, "broadcasts_sent": sent, "broadcasts_recorded": recorded,
            "killed_broadcasts_recorded": None if row != "kill" else stats.aircraft[KILLED].broadcasts,
            "clean_exits": clean, "launcher_exit": result.returncode, "declared_lost": "lost: no acknowledgement" in clock_log,
            "tracking_rms_m": pooled, "run": run.name, "wall_s": wall_s}


# ----------------------------------------------------------------------------- the claim

def cone_tolerance(text: str, measured_lag_m: float) -> dict:
    """The losses and delays under which the collision-cone filter's claim holds, from its model.

    The filter protects the neighbours' corrected references, and a neighbour's reference error
    moves the predicted miss distance m of a pair row by the position error plus the velocity
    error times the time to go, at most τ_on, the activation time (collision_cone: τ_on =
    √(p s r_c/(κ A)), A the escape acceleration of f·P at cruise). Its cone radius carries δ_p
    (and b carries δ_v τ_on) for a prediction within the sharing tolerance, and 2e for both
    aircraft lagging their references; where the measured lag ê is below e, the slack
    s = 2(e − ê) is what a larger prediction error may use.

    Losses: a neighbour broadcasts whenever its correction departs from the return-law
    prediction of its last broadcast by δ_p or δ_v; each forced broadcast lost leaves the
    receiver one more such departure behind, δ_p in position plus δ_v carried through the return
    law (peak position response per unit velocity step, t_v, computed) and δ_v in velocity: per
    loss ε = δ_p + δ_v (t_v + τ_on) of miss distance, and m consecutive losses on a link are
    tolerated while m ε ≤ s. With independent loss p and n broadcasts on a link, a run longer
    than m has probability below n p^(m+1).

    Delay d: the receiver's latest report is d old, and over d the neighbour's reference may
    depart from the prediction at up to Δa = 2 f a_max (its acceleration and the return law's,
    each inside f of the envelope; a_max the lift's reach g √(n_max² − 1)): position error
    δ_v d + ½ Δa d², velocity error Δa d, so δ_v d + ½ Δa d² + Δa d τ_on ≤ s."""
    from collision_avoidance.collision_cone import ConeSettings
    from uav_sim_node.agent import build_agent
    from uav_sim_node.scenario import resolve

    scenario = resolve(text, avoidance="cone_cbf")
    avoidance = scenario.avoidance
    p = avoidance.cone_cbf
    model = scenario.aircraft[0].model
    a_max = 9.80665 * math.sqrt(model.max_load_factor**2 - 1.0)
    delta_a = 2.0 * p.reference_fraction * a_max
    agent = build_agent(scenario, scenario.ids[0])
    escape = agent.plant.acceleration_envelope(agent.state).scaled(p.reference_fraction).escape_mps2()
    cone = ConeSettings(keep_rate_per_s=p.keep_rate_per_s)
    cone_radius = avoidance.pair_minimum_m + 2.0 * p.lag_allowance_m + p.sampling_allowance_m + p.share_tolerance_m
    tau_on = math.sqrt(cone.recovery_exponent * 0.5 * cone_radius / (cone.demand_fraction * escape))
    kp, kv = p.return_position_per_s2, p.return_velocity_per_s
    t = np.linspace(0.0, 60.0, 60001)
    roots = np.roots([1.0, kv, kp])
    if abs(roots[0] - roots[1]) < 1e-9:
        response = t * np.exp(roots[0].real * t)
    else:
        response = ((np.exp(roots[0] * t) - np.exp(roots[1] * t)) / (roots[0] - roots[1])).real
    t_v = float(response.max())  # position per unit velocity step (s)
    slack = max(0.0, 2.0 * (p.lag_allowance_m - measured_lag_m))
    per_loss = p.share_tolerance_m + p.share_tolerance_mps * (t_v + tau_on)
    max_run = math.floor(slack / per_loss)
    # ½ Δa d² + (δ_v + Δa τ_on) d − s = 0
    linear = p.share_tolerance_mps + delta_a * tau_on
    max_delay = (-linear + math.sqrt(linear**2 + 2.0 * delta_a * slack)) / delta_a
    return {"lag_allowance_m": p.lag_allowance_m, "measured_lag_m": measured_lag_m, "slack_m": slack,
            "share_tolerance_m": p.share_tolerance_m, "share_tolerance_mps": p.share_tolerance_mps, "velocity_to_position_s": t_v,
            "escape_acceleration_mps2": escape, "activation_time_s": tau_on, "cone_radius_m": cone_radius,
            "per_lost_broadcast_m": per_loss, "max_consecutive_losses": max_run, "lateral_acceleration_mps2": a_max,
            "delta_acceleration_mps2": delta_a, "max_delay_s": max_delay}


def max_loss_probability(max_run: int, forced_per_link: float, risk: float = 1e-3) -> float:
    """The largest independent loss p with n p^(m+1) ≤ risk: a run of more than m losses in n forced broadcasts."""
    return (risk / max(forced_per_link, 1.0)) ** (1.0 / (max_run + 1))


# ----------------------------------------------------------------------------- the table

def table(rows: list[dict]) -> str:
    lines = ["| scenario | method | faults | runner | collisions | min sep m (r̲) | obstacle / r̲ | track rms / max m | lag max m | bcasts recorded / sent | lost to faults | clean exits |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        obstacle = "-" if r.get("obstacle_over_minimum") is None else f"{r['obstacle_over_minimum']:.2f}"
        track = f"{r['tracking_rms_m']:.2f}" + (f" / {r['tracking_max_m']:.1f}" if "tracking_max_m" in r else "")
        lag = f"{r['max_reference_lag_m']:.2f}" if r.get("max_reference_lag_m") else "-"
        recorded = "-" if r["broadcasts_recorded"] is None else str(r["broadcasts_recorded"])
        lost = r.get("lost_to_faults", "-")
        clean = "-" if r["clean_exits"] is None else ("yes" if r["clean_exits"] else "**no**")
        sep = f"{r['min_separation_m']:.2f}" + (f" ({r['pair_minimum_m']:g})" if "pair_minimum_m" in r else "")
        collisions = f"**{r['collisions']}**" if r["collisions"] else "0"
        lines.append(f"| {r['scenario']} | {r['method']} | {r['faults']} | {r['runner']} | {collisions} | {sep} | {obstacle} | {track} | {lag} | "
                     f"{recorded} / {r['broadcasts_sent']} | {lost} | {clean} |")
    return "\n".join(lines)


def main(quick: bool) -> None:
    texts = scenario_texts()
    jobs = [(name, method, row, text, kill_s) for (name, (text, kill_s)), method, row in itertools.product(texts.items(), METHODS, FAULT_ROWS)]
    if quick:
        jobs = [j for j in jobs if j[0] == "crossing 4"]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as pool:
        rows = list(pool.map(inprocess_row, jobs))
    dds = [] if quick else [dds_row(name, method, row, texts[name][0], texts[name][1]) for name, method, row in DDS_ROWS]
    print(table(rows + dds), flush=True)
    lag = {name: max(r["max_reference_lag_m"] for r in rows if r["scenario"] == name and r["method"] == "cone_cbf" and r["faults"] == "none")
           for name in texts if any(r["scenario"] == name for r in rows)}
    claims = {name: cone_tolerance(texts[name][0], lag[name]) for name in lag}
    for name, claim in claims.items():
        clean = next(r for r in rows if r["scenario"] == name and r["method"] == "cone_cbf" and r["faults"] == "none")
        claim["broadcasts_per_link"] = clean["max_broadcasts_per_aircraft"]  # bounds the forced ones
        claim["max_independent_loss"] = max_loss_probability(claim["max_consecutive_losses"], clean["max_broadcasts_per_aircraft"])
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"stale_after_s": STALE_AFTER_S, "seed": SEED, "killed": KILLED, "wall_s": time.perf_counter() - start,
                                   "rows": rows + dds, "cone_claims": claims}, indent=1))
    for name, c in claims.items():
        if c["slack_m"] == 0.0:
            print(f"{name}: no claim: the measured lag behind the corrected reference, {c['measured_lag_m']:.2f} m, exceeds "
                  f"the lag allowance e = {c['lag_allowance_m']:g} m (the envelope's premise fails before any fault)")
            continue
        print(f"{name}: cone_cbf holds for ≤ {c['max_consecutive_losses']} consecutive losses per link "
              f"(p ≤ {c['max_independent_loss']:.2f} independent), delays ≤ {1000 * c['max_delay_s']:.0f} ms "
              f"(slack {c['slack_m']:.2f} m, {c['per_lost_broadcast_m']:.3f} m per lost broadcast, Δa {c['delta_acceleration_mps2']:.0f} m/s²)")
    print(f"results in {RESULTS.relative_to(REPO)} ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="only the 4-aircraft crossing, no DDS rows")
    main(parser.parse_args().quick)
