"""Study (not a test): the collision-cone filter against the paper's APF-CBF filter and against the
two barriers it was chosen over, filter only (each aircraft flies its corrected reference
perfectly), on the same cases.

    .venv/bin/python bench/safety_cone_study.py [--quick] [--out bench/results/safety_cone_study.json]

(a) Paper 001's obstacle, (6000, 50, 80) m, radius 15 m, r̲_ik = 49.5 m, on the four second-stage
    paths of ros_ws/config/paper001_formation.yaml (30/104/130/164 m from its centre) at 200 m/s,
    the audit's filter-only check: APF-CBF with the scenario's settings (velocity filter, 40 m/s²
    box, 190-260 m/s, k_r = 0.5) against the cone filter, C3BF (Tayal) and the braking barrier
    (Wang-Ames-Egerstedt), all three in `ConeReferenceCorrection` with paper 001's point mass
    (200 kg, 6 kN, S·C_D = 0.05 m², 6 g, 80°): infeasible steps (fallbacks), solves, clearance,
    largest deviation of the reference from p_d.
(b) Pairs at 200 m/s (r̲_ij = 9 m): head-on (exact, 3 m apart, 3 m apart in 3-D), crossing at 90°
    and at 45° climbing, overtaking at 100 m/s: the three barriers, the same numbers.
(c) Random traffic: the property test's generator (`test_cone_safety_property.traffic`, its
    cases inside the stated envelope) at dt = 0.02 s instead of 0.05 s, and dense crossings (4-8
    aircraft through a 60 m region within ±1 s, 0-2 obstacles: outside the envelope by design,
    several encounters at once): cases, cases with a violation of r̲ (pairs or obstacles), cases
    with a fallback, smallest margins. The same dense crossings with the
    APF-CBF filter (paper-001 settings, v_min 140 m/s) give the paper filter's violation fraction.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "collision_avoidance" / "test"))

from collision_avoidance import (BarrierSettings, ReferenceLimits, ReferenceCorrection, SafetyFilter,  # noqa: E402
                                 SafetyMargins, Spheres)
from collision_avoidance.collision_cone import CollisionCone, ConeSettings  # noqa: E402
from collision_avoidance.compared_barriers import BrakingBarrier, TayalCone  # noqa: E402
from collision_avoidance.cone_correction import ConeReferenceCorrection, MovingSpheres, SafetyEnvelope  # noqa: E402
from collision_avoidance.envelope import AccelerationEnvelope  # noqa: E402

RADIUS_M = 1.5
EPS_MIN = 3.0
SAFETY = SafetyEnvelope(EPS_MIN, EPS_MIN, min_airspeed_mps=60.0, max_airspeed_mps=300.0)
BARRIERS = {
    "cone": lambda: CollisionCone(ConeSettings()),
    "c3bf": lambda: TayalCone(1.0, CollisionCone(ConeSettings())),
    "braking": lambda: BrakingBarrier(1.0),
}


@dataclass(frozen=True)
class Desired:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


def envelope_at(velocity_mps, mass_kg: float = 200.0) -> AccelerationEnvelope:
    speed = float(np.linalg.norm(velocity_mps))
    return AccelerationEnvelope.point_mass(mass_kg, 0.5 * 1.225 * speed ** 2 * 0.05, 6000.0, 6.0, math.radians(80.0),
                                           math.asin(max(-1.0, min(1.0, velocity_mps[2] / speed))))


def desired_at(start, velocity, t_s: float) -> Desired:
    return Desired(np.asarray(start, float) + np.asarray(velocity, float) * t_s, np.asarray(velocity, float), np.zeros(3))


def fly_cone(starts, velocities, obstacles: Spheres, barrier, dt_s: float, duration_s: float,
             safety: SafetyEnvelope = SAFETY) -> dict:
    """Every aircraft runs `ConeReferenceCorrection` on the others' references at t_k and flies its own."""
    starts, velocities = np.asarray(starts, float), np.asarray(velocities, float)
    n = len(starts)
    filters = [ConeReferenceCorrection(RADIUS_M, safety, dt_s, n - 1 + len(obstacles), barrier=barrier())
               for _ in range(n)]
    positions, speeds = starts.copy(), velocities.copy()
    closest_pair, closest_obstacle, deviation = np.inf, np.inf, 0.0
    obstacle_minimum = EPS_MIN * (RADIUS_M + obstacles.radii_m)
    for k in range(int(round(duration_s / dt_s))):
        outs = []
        for i, correction in enumerate(filters):
            others = np.arange(n) != i
            desired = desired_at(starts[i], velocities[i], k * dt_s)
            outs.append(correction.correct(desired, envelope_at(speeds[i]),
                                           MovingSpheres(positions[others], speeds[others], np.full(n - 1, RADIUS_M)),
                                           obstacles))
            deviation = max(deviation, float(np.linalg.norm(outs[-1].position_m - desired.position_m)))
        now = np.array([o.position_m for o in outs])
        for a, b in itertools.combinations(range(n), 2):
            closest_pair = min(closest_pair, float(np.linalg.norm(now[a] - now[b])))
        for centre, minimum in zip(obstacles.centres_m, obstacle_minimum):
            closest_obstacle = min(closest_obstacle, float(np.min(np.linalg.norm(now - centre, axis=1) - minimum)))
        accelerations = np.array([o.acceleration_mps2 for o in outs])
        positions = now + np.array([o.velocity_mps for o in outs]) * dt_s + 0.5 * accelerations * dt_s ** 2
        speeds = np.array([o.velocity_mps for o in outs]) + accelerations * dt_s
    return {"fallbacks": sum(f.status.fallbacks for f in filters), "solves": sum(f.status.solves for f in filters),
            "closest_pair_m": closest_pair, "obstacle_margin_m": closest_obstacle, "max_deviation_m": deviation}


def apf_cbf_filter(max_rows: int, velocity, min_airspeed_mps: float = 190.0) -> SafetyFilter:
    """paper001_formation.yaml's APF-CBF filter."""
    return SafetyFilter(RADIUS_M, ReferenceLimits(260.0, min_airspeed_mps, 40.0, 0.02),
                        BarrierSettings(SafetyMargins(3.0, 5.0), delta=0.3, decay_rate_per_s=1.0,
                                        obstacle_margins=SafetyMargins(3.0, 30.0), obstacle_delta=0.1),
                        max_rows=max_rows, initial_velocity_mps=velocity)


def fly_apf_cbf(starts, velocities, obstacles: Spheres, duration_s: float, min_airspeed_mps: float = 190.0) -> dict:
    starts, velocities = np.asarray(starts, float), np.asarray(velocities, float)
    n = len(starts)
    filters = [apf_cbf_filter(n - 1 + len(obstacles), velocities[i], min_airspeed_mps) for i in range(n)]
    corrections = [ReferenceCorrection(f, 0.02, 0.5) for f in filters]
    positions = starts.copy()
    closest_pair, closest_obstacle, deviation = np.inf, np.inf, 0.0
    obstacle_minimum = EPS_MIN * (RADIUS_M + obstacles.radii_m)
    for k in range(int(round(duration_s / 0.02))):
        outs = []
        for i, correction in enumerate(corrections):
            others = np.arange(n) != i
            desired = desired_at(starts[i], velocities[i], k * 0.02)
            outs.append(correction.correct(positions[i], desired, Spheres(positions[others], np.full(n - 1, RADIUS_M)),
                                           obstacles))
            deviation = max(deviation, float(np.linalg.norm(outs[-1].position_m - desired.position_m)))
        now = np.array([o.position_m for o in outs])
        for a, b in itertools.combinations(range(n), 2):
            closest_pair = min(closest_pair, float(np.linalg.norm(now[a] - now[b])))
        for centre, minimum in zip(obstacles.centres_m, obstacle_minimum):
            closest_obstacle = min(closest_obstacle, float(np.min(np.linalg.norm(now - centre, axis=1) - minimum)))
        positions = now + np.array([o.velocity_mps for o in outs]) * 0.02  # the reference's own integration
    return {"fallbacks": sum(f.status.fallbacks for f in filters), "solves": sum(f.status.solves for f in filters),
            "closest_pair_m": closest_pair, "obstacle_margin_m": closest_obstacle, "max_deviation_m": deviation}


# --- (a) paper 001's obstacle ---------------------------------------------------------------------

PAPER001_OBSTACLE = Spheres([[6000.0, 50.0, 80.0]], [15.0])
PATHS = {"uav2": (50.0, 50.0), "uav3": (-50.0, 50.0), "uav1": (50.0, -50.0), "uav4": (-50.0, -50.0)}


def obstacle_study() -> list[dict]:
    rows = []
    for aircraft, (y, z) in PATHS.items():
        start, velocity = [[0.0, y, z]], [[200.0, 0.0, 0.0]]
        row = {"aircraft": aircraft, "offset_m": round(math.hypot(y - 50.0, z - 80.0), 1),
               "apf_cbf": fly_apf_cbf(start, velocity, PAPER001_OBSTACLE, 40.0)}
        for name, barrier in BARRIERS.items():
            row[name] = fly_cone(start, velocity, PAPER001_OBSTACLE, barrier, 0.02, 40.0)
        rows.append(row)
    return rows


# --- (b) pairs ------------------------------------------------------------------------------------

PAIRS = {
    "head-on, exact": ([[-3000, 0, 0], [3000, 0, 0]], [[200, 0, 0], [-200, 0, 0]]),
    "head-on, 3 m apart": ([[-3000, 0, 0], [3000, 3, 0]], [[200, 0, 0], [-200, 0, 0]]),
    "head-on, 3 m apart in 3-D": ([[-3000, 0, 0], [3000, 2, 2]], [[200, 0, 0], [-200, 0, 0]]),
    "crossing at 90°": ([[-3000, 0, 0], [0, -3000, 0]], [[200, 0, 0], [0, 200, 0]]),
    "crossing at 45°, climbing": ([[-3000, 0, 0], [-2121.3, -2121.3, -100]], [[200, 0, 0], [141.42, 141.42, 6.67]]),
    "overtaking at 100 m/s": ([[-1000, 0, 0], [0, 0, 0]], [[250, 0, 0], [150, 0, 0]]),
}


def pair_study() -> list[dict]:
    rows = []
    for case, (starts, velocities) in PAIRS.items():
        row = {"case": case}
        for name, barrier in BARRIERS.items():
            row[name] = fly_cone(starts, velocities, Spheres.none(), barrier, 0.02, 30.0)
        rows.append(row)
    return rows


# --- (c) random traffic ---------------------------------------------------------------------------

def dense_crossing(rng) -> tuple[np.ndarray, np.ndarray, Spheres]:
    """4-8 aircraft at 150-250 m/s through a 60 m region at 15 ± 1 s, from any direction within ±9°
    of the horizontal, and 0-2 obstacles (10-30 m) up to 20 m off a path 6-12 s out."""
    n = int(rng.integers(4, 9))
    speeds = rng.uniform(150.0, 250.0, n)
    azimuth, elevation = rng.uniform(0.0, 2 * math.pi, n), rng.uniform(-0.15, 0.15, n)
    headings = np.column_stack((np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)))
    velocities = speeds[:, None] * headings
    starts = rng.uniform(-30.0, 30.0, (n, 3)) - velocities * rng.uniform(14.0, 16.0, n)[:, None]
    targets = rng.integers(0, n, int(rng.integers(0, 3)))
    centres = [starts[i] + velocities[i] * rng.uniform(6.0, 12.0) + rng.uniform(-20.0, 20.0, 3) for i in targets]
    return starts, velocities, Spheres(np.array(centres).reshape(-1, 3), rng.uniform(10.0, 30.0, len(centres)))


def starts_clear(starts, velocities, obstacles) -> bool:
    """No aircraft starts within 2 km of another or inside an obstacle's activation reach."""
    return all(np.linalg.norm(a - b) > 2000.0 for a, b in itertools.combinations(starts, 2)) and \
        all(np.linalg.norm(s - c) > 1500.0 for s in starts for c in obstacles.centres_m)


def summarise(results: list[dict]) -> dict:
    return {"cases": len(results),
            "violations": sum(r["closest_pair_m"] < 2 * EPS_MIN * RADIUS_M or r["obstacle_margin_m"] < 0.0 for r in results),
            "with_fallbacks": sum(r["fallbacks"] > 0 for r in results),
            "fallbacks": sum(r["fallbacks"] for r in results),
            "closest_pair_m": min(r["closest_pair_m"] for r in results),
            "smallest_obstacle_margin_m": min(r["obstacle_margin_m"] for r in results)}


def traffic_study(cases: int, seed: int) -> dict:
    import test_cone_safety_property as prop
    from hypothesis import HealthCheck, given, settings

    inside = []

    @settings(max_examples=cases, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(prop.traffic())
    def collect(t):
        if prop.inside_the_envelope(t):
            inside.append(t)

    collect()
    result = {"inside_the_envelope": summarise([fly_cone(t.starts_m, t.velocities_mps, t.obstacles, BARRIERS["cone"],
                                                         0.02, prop.END_S) for t in inside])}
    rng = np.random.default_rng(seed)
    dense = []
    while len(dense) < max(1, cases // 2):
        case = dense_crossing(rng)
        if starts_clear(*case):
            dense.append(case)
    result["dense_crossings_cone"] = summarise([fly_cone(*case, BARRIERS["cone"], 0.02, 30.0) for case in dense])
    result["dense_crossings_apf_cbf"] = summarise([fly_apf_cbf(*case, 30.0, min_airspeed_mps=140.0) for case in dense])
    return result


# --- report ---------------------------------------------------------------------------------------

def print_tables(results: dict) -> None:
    print("(a) paper 001's obstacle, filter only: infeasible steps (fallbacks) / solves, clearance (m), max deviation (m)")
    print(f"  {'path':<14}" + "".join(f"{name:>26}" for name in ("apf_cbf", *BARRIERS)))
    for row in results["obstacle"]:
        cells = "".join(f"{r['fallbacks']:>5}/{r['solves']:<5} {r['obstacle_margin_m'] + 49.5:7.1f} {r['max_deviation_m']:6.1f}"
                        for r in (row[name] for name in ("apf_cbf", *BARRIERS)))
        print(f"  {row['aircraft']} {row['offset_m']:>5} m  {cells}")
    print("(b) pairs, filter only: fallbacks / solves, closest approach (m, r̲ = 9), max deviation (m)")
    print(f"  {'case':<28}" + "".join(f"{name:>26}" for name in BARRIERS))
    for row in results["pairs"]:
        cells = "".join(f"{r['fallbacks']:>5}/{r['solves']:<5} {r['closest_pair_m']:7.2f} {r['max_deviation_m']:6.1f}"
                        for r in (row[name] for name in BARRIERS))
        print(f"  {row['case']:<28}{cells}")
    print("(c) random traffic, filter only, dt = 0.02 s")
    for label, s in results["traffic"].items():
        print(f"  {label:<24} cases {s['cases']:4d}  with a violation {s['violations']:4d}  with fallbacks "
              f"{s['with_fallbacks']:4d} ({s['fallbacks']} steps)  closest pair {s['closest_pair_m']:7.2f} m  "
              f"obstacle margin {s['smallest_obstacle_margin_m']:7.2f} m")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="(a) and (b) only, 10 traffic cases")
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "safety_cone_study.json"))
    args = parser.parse_args()
    start = time.time()
    results = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "cone_settings": vars(ConeSettings()),
               "safety_envelope": {k: v for k, v in vars(SAFETY).items()}}
    results["obstacle"] = obstacle_study()
    results["pairs"] = pair_study()
    results["traffic"] = traffic_study(10 if args.quick else 200, seed=2026)
    results["wall_s"] = round(time.time() - start, 1)
    print_tables(results)
    Path(args.out).write_text(json.dumps(results, indent=2, default=float))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
