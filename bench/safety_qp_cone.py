"""The collision-cone filter's half of bench/safety_qp.py (its docstring says what is measured):
one aircraft's acceleration QP among oncoming neighbours, and the centralised QP of a converging
swarm beside every aircraft's own filter."""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

from collision_avoidance import Spheres
from collision_avoidance.cone_correction import AccelerationQP, ConeReferenceCorrection, MovingSpheres, SafetyEnvelope
from collision_avoidance.envelope import AccelerationEnvelope, wind_axes
from qp_timing import (ROBOTARIUM_CVXOPT, centralised_against_per_aircraft, cvxopt_matrices, cvxopt_solve, summary_us, timed,
                       warm_and_cold)

CONE_DT_S = 0.02
CONE_RADIUS_M = 1.5
CONE_SAFETY = SafetyEnvelope(3.0, 3.0, min_airspeed_mps=60.0, max_airspeed_mps=300.0)


@dataclass(frozen=True)
class Desired:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


def point_mass_envelope(velocity_mps) -> AccelerationEnvelope:
    """paper001_formation.yaml's point mass: 200 kg, 6 kN, S·C_D = 0.05 m², 6 g, 80°."""
    speed = float(np.linalg.norm(velocity_mps))
    return AccelerationEnvelope.point_mass(200.0, 0.5 * 1.225 * speed ** 2 * 0.05, 6000.0, 6.0, np.radians(80.0),
                                           float(np.arcsin(np.clip(velocity_mps[2] / speed, -1.0, 1.0))))


def cone_problem(correction: ConeReferenceCorrection, position, velocity, a_des, neighbours: MovingSpheres):
    """The QP `correct` solves at this state: (x_des, lo, hi, normals, bounds) in wind axes."""
    usable = correction.usable_envelope(point_mass_envelope(velocity), velocity)
    rows = correction.rows(position, velocity, usable, neighbours, Spheres.none(), np.full(len(neighbours), 0.5))
    axes = wind_axes(velocity)
    lo, hi = correction.qp_box(usable)
    wedge_normals, wedge_bounds = usable.wedge_rows()
    return (axes.T @ a_des, lo, hi, np.vstack((rows.normals[rows.active] @ axes, wedge_normals)),
            np.concatenate((rows.bounds[rows.active], wedge_bounds)), int(rows.active.sum()))


def oncoming(rows: int, rng) -> MovingSpheres:
    """`rows` neighbours flying west at 150 m/s, 450-750 m ahead of the origin (time to go 1.3-2.1 s
    at 350 m/s closing, inside τ_on = 2.4 s), 0.5-8 m to the right (−y) and ±3 m in height: each on
    a course inside its 9.5 m cone, so its row recovers and binds."""
    ahead = rng.uniform(450.0, 750.0, rows)
    return MovingSpheres(np.column_stack((ahead, -rng.uniform(0.5, 8.0, rows), rng.uniform(-3.0, 3.0, rows))),
                         np.tile([-150.0, 0.0, 0.0], (rows, 1)), np.full(rows, CONE_RADIUS_M))


FLIGHT_STEPS = 50
"""Steps of one encounter (1 s, before the nearest neighbour passes); a new one follows."""


def cone_per_aircraft_point(rows: int, steps: int, repeats: int, rng) -> dict:
    correction = ConeReferenceCorrection(CONE_RADIUS_M, CONE_SAFETY, CONE_DT_S, rows)
    velocity, turn = np.array([200.0, 0.0, 0.0]), np.array([0.0, -3.0, 0.0])
    problems, calls, state = [], [], None
    for k in range(steps):
        if k % FLIGHT_STEPS == 0:
            neighbours, start, state = oncoming(rows, rng), np.zeros(3), None
            start_s = k * CONE_DT_S
        t = k * CONE_DT_S - start_s
        desired = Desired(start + velocity * t + 0.5 * turn * t * t, velocity + turn * t, turn)
        moved = MovingSpheres(neighbours.centres_m + neighbours.velocities_mps * t, neighbours.velocities_mps,
                              neighbours.radii_m)
        p, v = (desired.position_m, desired.velocity_mps) if state is None else state
        a_des = turn + correction.gains.velocity_per_s * (desired.velocity_mps - v) + \
            correction.gains.position_per_s2 * (desired.position_m - p)
        *problem, active = cone_problem(correction, p, v, a_des, moved)
        x_des, lo, hi, normals, bounds = problem
        if active == rows and not (np.all((lo <= x_des) & (x_des <= hi)) and np.all(normals @ x_des >= bounds)):
            problems.append(tuple(problem))
        elapsed, out = timed(correction.correct, desired, point_mass_envelope(v), moved, Spheres.none())
        calls.append(elapsed)
        state = (out.position_m + out.velocity_mps * CONE_DT_S + 0.5 * out.acceleration_mps2 * CONE_DT_S ** 2,
                 out.velocity_mps + out.acceleration_mps2 * CONE_DT_S) if out.corrected else None
    point = {"rows": rows, "problems": len(problems)}
    point |= warm_and_cold(lambda warm: AccelerationQP(rows + 2, warm_start=warm), problems, repeats)
    point["filter_call"] = summary_us(calls)
    point["filter_status"] = vars(correction.status)
    return point


def converging_swarm(n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    positions = []
    while len(positions) < n:
        candidate = rng.uniform(-2000.0, 2000.0, 3) * np.array([1.0, 1.0, 0.1])
        if np.linalg.norm(candidate) <= 2000.0 and all(np.linalg.norm(candidate - p) >= 200.0 for p in positions):
            positions.append(candidate)
    positions = np.array(positions)
    aims_at = rng.uniform(-100.0, 100.0, (n, 3))
    headings = (aims_at - positions) / np.linalg.norm(aims_at - positions, axis=1, keepdims=True)
    return positions, 200.0 * headings


class CentralisedCone:
    """The whole swarm's acceleration QP in OSQP: set up once on the all-pairs pattern, warm-started."""

    def __init__(self, n: int, settings: dict):
        self.n = n
        self.pairs = np.array(list(itertools.combinations(range(n), 2)))
        count = len(self.pairs)
        pair_rows = np.repeat(np.arange(count), 6)
        pair_columns = (3 * self.pairs[:, [0, 0, 0, 1, 1, 1]] + np.array([0, 1, 2, 0, 1, 2])).ravel()
        wedge_rows = 3 * n + count + np.repeat(np.arange(2 * n), 2)
        wedge_columns = (3 * np.repeat(np.arange(n), 2)[:, None] + np.array([1, 2])).ravel()
        rows = np.concatenate((np.arange(3 * n), 3 * n + pair_rows, wedge_rows))
        columns = np.concatenate((np.arange(3 * n), pair_columns, wedge_columns))
        order = sparse.coo_matrix((np.arange(1.0, len(rows) + 1), (rows, columns)),
                                  shape=(3 * n + count + 2 * n, 3 * n)).tocsc()
        self._order = order.data.astype(int) - 1
        self._rows, self._columns, self._shape = rows, columns, order.shape
        self._solver = osqp.OSQP()
        self._solver.setup(sparse.identity(3 * n, format="csc"), np.zeros(3 * n), order,
                           np.full(order.shape[0], -np.inf), np.full(order.shape[0], np.inf), **settings)

    def matrices(self, positions, velocities, correction: ConeReferenceCorrection):
        """Entries (in the setup's order), lower and upper bounds, and the dense rows for cvxopt."""
        n, (i, j) = self.n, self.pairs.T
        axes = np.array([wind_axes(v) for v in velocities])
        usable = [correction.usable_envelope(point_mass_envelope(v), v) for v in velocities]
        boxes = [correction.qp_box(u) for u in usable]
        escape = np.array([u.escape_mps2() for u in usable])
        rows = correction.barrier.rows(positions[i] - positions[j], velocities[i] - velocities[j],
                                       np.full(len(i), CONE_SAFETY.cone_radii_m(CONE_RADIUS_M, [CONE_RADIUS_M], [])[0]),
                                       np.ones(len(i)), escape[i] + escape[j])
        wedge_normals, wedge_bounds = usable[0].wedge_rows()
        own = np.einsum("kd,kdc->kc", rows.normals, axes[i])
        theirs = -np.einsum("kd,kdc->kc", rows.normals, axes[j])
        entries = np.concatenate((np.ones(3 * n), np.hstack((own, theirs)).ravel(), np.tile(wedge_normals[:, 1:].ravel(), n)))
        lower = np.concatenate([b[0] for b in boxes] + [np.where(rows.active, rows.bounds, -np.inf), np.tile(wedge_bounds, n)])
        upper = np.concatenate([b[1] for b in boxes] + [np.full(len(i) + 2 * n, np.inf)])
        return entries, lower, upper, axes

    def solve(self, x_des, entries, lower, upper):
        self._solver.update(q=-x_des, Ax=entries[self._order], l=lower, u=upper)
        result = self._solver.solve(raise_error=False)
        return result.x, result.info.status

    def cvxopt_matrices(self, x_des, entries, lower, upper) -> tuple:
        """The Robotarium's arguments for the same problem: P = 2I, q = −2 x_des, and G x ≤ h from
        every finite bound of every row (G dense)."""
        matrix = sparse.coo_matrix((entries, (self._rows, self._columns)), shape=self._shape).toarray()
        low, high = np.isfinite(lower), np.isfinite(upper)
        return cvxopt_matrices(x_des, np.vstack((-matrix[low], matrix[high])), np.concatenate((-lower[low], upper[high])))


def cone_centralised_point(n: int, steps: int, rng) -> dict:
    positions, velocities = converging_swarm(n, rng)
    starts, desired_velocities = positions.copy(), velocities.copy()
    correction = ConeReferenceCorrection(CONE_RADIUS_M, CONE_SAFETY, CONE_DT_S, n - 1)
    central = CentralisedCone(n, AccelerationQP.SETTINGS)
    filters = [ConeReferenceCorrection(CONE_RADIUS_M, CONE_SAFETY, CONE_DT_S, n - 1) for _ in range(n)]
    times = {name: [] for name in ("osqp_ours", "cvxopt_robotarium", "cvxopt_conversion", "per_aircraft_call",
                                   "per_aircraft_sum")}
    statuses = {name: set() for name in ("osqp_ours", "cvxopt_robotarium")}
    active_pairs = []
    for k in range(steps):
        entries, lower, upper, axes = central.matrices(positions, velocities, correction)
        active_pairs.append(int(np.isfinite(lower[3 * n:3 * n + len(central.pairs)]).sum()))
        elapsed, (x, status) = timed(central.solve, np.zeros(3 * n), entries, lower, upper)
        times["osqp_ours"].append(elapsed)
        statuses["osqp_ours"].add(status)
        elapsed, matrices = timed(central.cvxopt_matrices, np.zeros(3 * n), entries, lower, upper)
        times["cvxopt_conversion"].append(elapsed)
        elapsed, status = timed(cvxopt_solve, matrices, ROBOTARIUM_CVXOPT)
        times["cvxopt_robotarium"].append(elapsed)
        statuses["cvxopt_robotarium"].add(status)
        calls = []
        for i, f in enumerate(filters):
            others = np.arange(n) != i
            desired = Desired(starts[i] + desired_velocities[i] * k * CONE_DT_S, desired_velocities[i], np.zeros(3))
            calls.append(timed(f.correct, desired, point_mass_envelope(velocities[i]),
                               MovingSpheres(positions[others], velocities[others], np.full(n - 1, CONE_RADIUS_M)),
                               Spheres.none())[0])
        times["per_aircraft_call"].extend(calls)
        times["per_aircraft_sum"].append(sum(calls))
        accelerations = np.einsum("kdc,kc->kd", axes, (x if x is not None and np.all(np.isfinite(x))
                                                        else np.zeros(3 * n)).reshape(n, 3))
        positions = positions + velocities * CONE_DT_S + 0.5 * accelerations * CONE_DT_S ** 2
        velocities = velocities + accelerations * CONE_DT_S
    point = {"aircraft": n, "pair_rows": len(central.pairs), "active_pair_rows_mean": float(np.mean(active_pairs)),
             "steps": steps}
    return point | centralised_against_per_aircraft(times, statuses, filters)
