"""Benchmark (not a test): the per-aircraft APF-CBF safety QP, warm and cold, against the closed
form for one row and against the centralised barrier-certificate QP over the whole swarm.

    .venv/bin/python bench/safety_qp.py [--quick] [--out bench/results/safety_qp.json]

Per-aircraft QP: one aircraft flies 10 m/s (with a slow weave) down a 50 m stretch of a tunnel of
m = 1, 4, 16, 64 neighbours, every one of them inside its potential band all along (r̲ = 3 m,
r̄ = 100 m), so each step has m barrier rows plus the 3 box rows. The rows of every step where v_d
violates one (the steps that need a solve) are recorded once and replayed to `VelocityQP` set up
warm-started and cold-started; a time is one `solve` call (rows written, OSQP update and solve,
the Python around it). The closed form replays the 1-row problems. `SafetyFilter.correct` is timed
too: the whole per-aircraft step, from positions to v_ref.

Centralised: N = 5, 20, 50 aircraft at least 15 m apart in a 45 m ball, all pairs within each
other's band, each wanting 10 m/s towards the centre. One QP over all 3N velocities with one row
per pair, a·v_i − a·v_j ≥ −γ h_ij with a = ∇_{p_i}h_ij (the whole pair condition: the solver
controls both), as the Robotarium's `create_single_integrator_barrier_certificate` builds it
(there with the barrier ||Δp||² − r², here with the same h_ij as the per-aircraft filter). It is
solved with cvxopt as the Robotarium does (P sparse, G dense, its options reltol = feastol = 1e-2,
maxiters = 50; and with cvxopt's defaults) and with OSQP (set up once, warm-started, with the
per-aircraft settings `VelocityQP.SETTINGS`; and with OSQP's defaults). The swarm moves along the
OSQP solution for the steps timed. Centralised times are the solver call only (building the rows
and cvxopt's matrix conversion, reported apart, are left out); the per-aircraft time is one
aircraft's whole step, from its neighbours' positions to v_ref (aircraft run in their own
processes, in parallel), so the ratio is conservative for the per-aircraft side. The sum over all
N aircraft is reported as well.

Collision-cone filter (`cone_correction.ConeReferenceCorrection`, the acceleration-level filter):
the same two measurements. Per aircraft: one aircraft east at 200 m/s wants 3 m/s² to its right,
into m = 1, 4, 16, 64 neighbours flying west at 150 m/s, 450-750 m ahead, 0.5-8 m to its right and
±3 m in height (a new such encounter every second): every row is active (time to go below
τ_on), recovers and points left, so the QP is feasible and binds. The problems (m barrier rows,
2 bank rows and the wind-axis box) of the steps that need a solve are recorded once and replayed
to `AccelerationQP` warm and cold; `correct` is timed over the flight. Centralised: N = 5, 20, 50 point masses in a 2 km ball, at least 200 m
apart, converging at 200 m/s on points within 100 m of the centre; one QP over all 3N wind-axis
accelerations with every aircraft's box and bank rows and one row per pair, q̂ᵀ(R_i x_i − R_j x_j)
≥ b_ij (the whole pair, s = 1, with both escape accelerations), rows of pairs outside their
activation region left open; OSQP with `AccelerationQP.SETTINGS` (set up once, warm) and cvxopt
(Robotarium options). The swarm flies the OSQP solution; every aircraft's own `correct` on the
same states is timed beside it.
"""
from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import time
from pathlib import Path

import cvxopt
import numpy as np
import osqp
from scipy import sparse

from collision_avoidance import (BarrierSettings, ReferenceLimits, SafetyFilter, SafetyMargins, Spheres, VelocityQP,
                                 closed_form_single_row, pair_barriers)
from collision_avoidance.cone_correction import AccelerationQP
from qp_timing import (CVXOPT_DEFAULTS, ROBOTARIUM_CVXOPT, centralised_against_per_aircraft, cvxopt_matrices, cvxopt_solve,
                       summary_us, timed, warm_and_cold)
from safety_qp_cone import cone_centralised_point, cone_per_aircraft_point

REPO = Path(__file__).resolve().parents[1]
DT_S = 0.02
RADIUS_M = 1.0
MARGINS = SafetyMargins(eps_min=1.5, eps_max=50.0)  # r̲ = 3 m, r̄ = 100 m for two 1 m aircraft
SETTINGS = BarrierSettings(MARGINS, delta=0.1, decay_rate_per_s=0.5)
LIMITS = ReferenceLimits(max_speed_mps=30.0, min_airspeed_mps=0.0, max_accel_mps2=np.inf, step_s=DT_S)
NO_OBSTACLES = Spheres.none()


# --- per-aircraft QP -----------------------------------------------------------------------------

def tunnel(rows: int, rng) -> Spheres:
    """`rows` neighbours 15-40 m off the x axis, x in [−40, 60] m (the single one ahead at 15 m)."""
    if rows == 1:
        return Spheres([[20.0, 15.0, 0.0]], [RADIUS_M])
    angle = rng.uniform(0.0, 2 * np.pi, rows)
    offset_m = rng.uniform(15.0, 40.0, rows)
    centres = np.column_stack((rng.uniform(-40.0, 60.0, rows), offset_m * np.cos(angle), offset_m * np.sin(angle)))
    return Spheres(centres, np.full(rows, RADIUS_M))


def flight(steps: int):
    """(position, v_d) along the tunnel: 50 m along the axis over the steps, v_d weaving around 10 m/s."""
    for k in range(steps):
        yield (np.array([-25.0 + 50.0 * k / steps, 0.0, 0.0]),
               np.array([10.0, 3.0 * np.sin(0.05 * k), 2.0 * np.cos(0.03 * k)]))


def barrier_rows(position: np.ndarray, bodies: Spheres) -> tuple[np.ndarray, np.ndarray]:
    """The filter's rows for neighbours (s = ½), scaled to unit normals: n·v ≥ −γ s h/||∇h||."""
    inner, outer = MARGINS.shells(RADIUS_M, bodies.radii_m)
    h, gradients = pair_barriers(position, bodies.centres_m, inner, outer, SETTINGS.delta)
    norms = np.linalg.norm(gradients, axis=1)
    return gradients / norms[:, None], -SETTINGS.decay_rate_per_s * SETTINGS.neighbour_share * h / norms


def recorded_problems(bodies: Spheres, steps: int) -> list[tuple]:
    lo, hi = np.full(3, -LIMITS.max_speed_mps), np.full(3, LIMITS.max_speed_mps)
    problems = []
    for position, v_d in flight(steps):
        normals, bounds = barrier_rows(position, bodies)
        if np.any(normals @ v_d < bounds):
            problems.append((v_d, lo, hi, normals, bounds))
    return problems


def per_aircraft_point(rows: int, steps: int, repeats: int, rng) -> dict:
    bodies = tunnel(rows, rng)
    problems = recorded_problems(bodies, steps)
    point = {"rows": rows, "problems": len(problems)}
    point |= warm_and_cold(lambda warm: VelocityQP(rows, warm_start=warm), problems, repeats)
    if rows == 1:
        point["closed_form"] = summary_us([timed(closed_form_single_row, v_d, normals[0], bounds[0])[0]
                                           for _ in range(repeats) for v_d, _, _, normals, bounds in problems])
    safety = SafetyFilter(RADIUS_M, LIMITS, SETTINGS, max_rows=rows, initial_velocity_mps=[10.0, 0.0, 0.0])
    point["filter_call"] = summary_us([timed(safety.correct, position, v_d, bodies, NO_OBSTACLES)[0]
                                       for _ in range(repeats) for position, v_d in flight(steps)])
    point["filter_status"] = vars(safety.status)
    return point


# --- centralised barrier certificate -------------------------------------------------------------

def swarm(n: int, rng) -> np.ndarray:
    positions = []
    while len(positions) < n:
        candidate = rng.uniform(-45.0, 45.0, 3)
        if np.linalg.norm(candidate) <= 45.0 and all(np.linalg.norm(candidate - p) >= 15.0 for p in positions):
            positions.append(candidate)
    return np.array(positions)


def towards_centre(positions: np.ndarray) -> np.ndarray:
    return -10.0 * positions / np.linalg.norm(positions, axis=1, keepdims=True)


class CentralisedRows:
    """One row per pair i < j over v = (v_1, ..., v_N): ∇_{p_i}h_ij · (v_i − v_j) ≥ −γ h_ij, unit normals."""

    def __init__(self, n: int):
        self.pairs = np.array(list(itertools.combinations(range(n), 2)))
        self.n = n

    def __call__(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i, j = self.pairs.T
        inner, outer = MARGINS.shells(RADIUS_M, np.full(len(i), RADIUS_M))
        # ∇_{p_i}h_ij depends on p_i − p_j only: the barrier of each offset seen from the origin
        offsets = positions[i] - positions[j]
        h, gradients = pair_barriers(offsets, np.zeros((len(i), 3)), inner, outer, SETTINGS.delta)
        norms = np.linalg.norm(gradients, axis=1)
        return gradients / norms[:, None], -SETTINGS.decay_rate_per_s * h / norms

    def dense(self, normals: np.ndarray) -> np.ndarray:
        matrix = np.zeros((len(self.pairs), 3 * self.n))
        rows = np.arange(len(self.pairs))
        for axis in range(3):
            matrix[rows, 3 * self.pairs[:, 0] + axis] = normals[:, axis]
            matrix[rows, 3 * self.pairs[:, 1] + axis] = -normals[:, axis]
        return matrix


class CentralisedOsqp:
    """The centralised QP in OSQP: set up once on the all-pairs pattern, updated and warm-started."""

    def __init__(self, rows: CentralisedRows, settings: dict):
        count = len(rows.pairs)
        row_index = np.repeat(np.arange(count), 6)
        columns = (3 * rows.pairs[:, [0, 0, 0, 1, 1, 1]] + np.array([0, 1, 2, 0, 1, 2])).ravel()
        order = sparse.coo_matrix((np.arange(1.0, 6 * count + 1), (row_index, columns)),
                                  shape=(count, 3 * rows.n)).tocsc()
        self._order = order.data.astype(int) - 1  # CSC position → position in row-major (row, 6 entries)
        self._solver = osqp.OSQP()
        self._solver.setup(sparse.identity(3 * rows.n, format="csc"), np.zeros(3 * rows.n), order,
                           np.full(count, -np.inf), np.full(count, np.inf), **settings)

    def solve(self, v_d: np.ndarray, normals: np.ndarray, bounds: np.ndarray):
        entries = np.hstack((normals, -normals)).ravel()
        self._solver.update(q=-v_d.ravel(), Ax=entries[self._order], l=bounds)
        result = self._solver.solve(raise_error=False)
        return result.x.reshape(-1, 3), result.info.status


def neighbour_step(safety: SafetyFilter, positions: np.ndarray, i: int, v_d: np.ndarray) -> np.ndarray:
    """One aircraft's step: its neighbours as the `Spheres` it would build from their broadcasts, then v_ref."""
    others = positions[np.arange(len(positions)) != i]
    return safety.correct(positions[i], v_d, Spheres(others, np.full(len(others), RADIUS_M)), NO_OBSTACLES)


def centralised_point(n: int, steps: int, rng) -> dict:
    positions = swarm(n, rng)
    rows = CentralisedRows(n)
    ours = CentralisedOsqp(rows, VelocityQP.SETTINGS)
    defaults = CentralisedOsqp(rows, dict(verbose=False))
    filters = [SafetyFilter(RADIUS_M, LIMITS, SETTINGS, max_rows=n - 1, initial_velocity_mps=v)
               for v in towards_centre(positions)]
    times = {name: [] for name in ("osqp_ours", "osqp_defaults", "cvxopt_robotarium", "cvxopt_defaults",
                                   "cvxopt_conversion", "per_aircraft_call", "per_aircraft_sum")}
    statuses = {name: set() for name in ("osqp_ours", "osqp_defaults", "cvxopt_robotarium", "cvxopt_defaults")}
    for _ in range(steps):
        v_d = towards_centre(positions)
        normals, bounds = rows(positions)
        elapsed, (velocities, status) = timed(ours.solve, v_d, normals, bounds)
        times["osqp_ours"].append(elapsed)
        statuses["osqp_ours"].add(status)
        elapsed, (_, status) = timed(defaults.solve, v_d, normals, bounds)
        times["osqp_defaults"].append(elapsed)
        statuses["osqp_defaults"].add(status)
        elapsed, matrices = timed(cvxopt_matrices, v_d, -rows.dense(normals), -bounds)
        times["cvxopt_conversion"].append(elapsed)
        for name, options in (("cvxopt_robotarium", ROBOTARIUM_CVXOPT), ("cvxopt_defaults", CVXOPT_DEFAULTS)):
            elapsed, status = timed(cvxopt_solve, matrices, options)
            times[name].append(elapsed)
            statuses[name].add(status)
        calls = [timed(neighbour_step, f, positions, i, v_d[i])[0] for i, f in enumerate(filters)]
        times["per_aircraft_call"].extend(calls)
        times["per_aircraft_sum"].append(sum(calls))
        positions = positions + DT_S * velocities
    point = {"aircraft": n, "pair_rows": len(rows.pairs), "steps": steps}
    return point | centralised_against_per_aircraft(times, statuses, filters)


# --- report --------------------------------------------------------------------------------------

LABELS = {"warm": "OSQP warm", "cold": "OSQP cold", "closed_form": "closed form", "filter_call": "SafetyFilter.correct"}
CENTRALISED = ("osqp_ours", "osqp_defaults", "cvxopt_robotarium", "cvxopt_defaults")


def print_tables(results: dict) -> None:
    print("per-aircraft QP, µs                    median       p99")
    for point in results["per_aircraft"]:
        for mode in (m for m in LABELS if m in point):
            times = point[mode]
            print(f"  {point['rows']:>2} rows  {LABELS[mode]:<22} {times['median_us']:9.1f} {times['p99_us']:9.1f}")
    print("centralised QP (solver call) vs one aircraft's step, medians in µs; ratio = centralised / per-aircraft")
    print("     N  pairs " + "".join(f"{name:>18}" for name in CENTRALISED) + "   per-aircraft  sum of N")
    for p in results["centralised"]:
        central = "".join(f"{p[name]['median_us']:10.0f} ({p['ratio_to_per_aircraft_call'][name]:4.0f}×)"
                          for name in CENTRALISED)
        print(f"  {p['aircraft']:>4} {p['pair_rows']:>6} {central} {p['per_aircraft_call']['median_us']:13.1f}"
              f" {p['per_aircraft_sum']['median_us']:9.0f}")
    print("collision-cone filter: per-aircraft acceleration QP, µs       median       p99")
    for point in results["cone_per_aircraft"]:
        for mode in ("warm", "cold", "filter_call"):
            label = {"warm": "OSQP warm", "cold": "OSQP cold", "filter_call": "ConeReferenceCorrection.correct"}[mode]
            print(f"  {point['rows']:>2} rows  {label:<33} {point[mode]['median_us']:9.1f} {point[mode]['p99_us']:9.1f}"
                  + (f"   ({point['problems']} problems)" if mode == "warm" else ""))
    print("collision-cone filter: centralised QP (solver call) vs one aircraft's step, medians in µs")
    print("     N  pairs  active     osqp_ours (ratio)  cvxopt_robotarium (ratio)  per-aircraft  sum of N")
    for p in results["cone_centralised"]:
        r = p["ratio_to_per_aircraft_call"]
        print(f"  {p['aircraft']:>4} {p['pair_rows']:>6} {p['active_pair_rows_mean']:7.1f} {p['osqp_ours']['median_us']:13.0f} "
              f"({r['osqp_ours']:5.1f}×) {p['cvxopt_robotarium']['median_us']:17.0f} ({r['cvxopt_robotarium']:5.1f}×)"
              f" {p['per_aircraft_call']['median_us']:13.1f} {p['per_aircraft_sum']['median_us']:9.0f}")
    for name, aim in results["aims"].items():
        print(f"aim {name}: {json.dumps(aim)}")


def aims(results: dict) -> dict:
    four_rows_us = next(p for p in results["per_aircraft"] if p["rows"] == 4)["warm"]["median_us"]
    ratios = next(p for p in results["centralised"] if p["aircraft"] == 50)["ratio_to_per_aircraft_call"]
    cone_four_rows_us = next(p for p in results["cone_per_aircraft"] if p["rows"] == 4)["warm"]["median_us"]
    cone_ratios = next(p for p in results["cone_centralised"] if p["aircraft"] == 50)["ratio_to_per_aircraft_call"]
    return {
        "median_4_rows_warm_le_50us": {"measured_us": round(four_rows_us, 1), "met": four_rows_us <= 50.0},
        "cone_median_4_rows_warm_le_60us": {"measured_us": round(cone_four_rows_us, 1), "met": cone_four_rows_us <= 60.0},
        "cone_centralised_over_per_aircraft_at_50": {name: round(r, 1) for name, r in cone_ratios.items()},
        "per_aircraft_100x_below_centralised_at_50": {
            "ratios": {name: round(r, 1) for name, r in ratios.items()},
            "met_against": sorted(name for name, r in ratios.items() if r >= 100.0)},
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke run)")
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "safety_qp.json"))
    args = parser.parse_args()
    rng = np.random.default_rng(2025)
    steps, repeats = (100, 1) if args.quick else (500, 4)
    results = {"date": time.strftime("%Y-%m-%d %H:%M:%S"),
               "machine": {"cores": os.cpu_count(), "python": platform.python_version(),
                           "platform": platform.platform(), "osqp": osqp.__version__, "cvxopt": cvxopt.__version__,
                           "numpy": np.__version__},
               "osqp_settings": VelocityQP.SETTINGS, "cvxopt_robotarium_options": ROBOTARIUM_CVXOPT}
    results["per_aircraft"] = [per_aircraft_point(rows, steps, repeats, rng) for rows in (1, 4, 16, 64)]
    central_steps = {5: 300, 20: 150, 50: 100} if not args.quick else {5: 10, 20: 5, 50: 3}
    results["centralised"] = [centralised_point(n, central_steps[n], rng) for n in (5, 20, 50)]
    results["cone_osqp_settings"] = AccelerationQP.SETTINGS
    results["cone_per_aircraft"] = [cone_per_aircraft_point(rows, 150 if args.quick else 300, repeats, rng)
                                    for rows in (1, 4, 16, 64)]
    results["cone_centralised"] = [cone_centralised_point(n, central_steps[n], rng) for n in (5, 20, 50)]
    results["aims"] = aims(results)
    print_tables(results)
    Path(args.out).write_text(json.dumps(results, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
