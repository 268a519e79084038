"""What bench/safety_qp.py and bench/safety_qp_cone.py time with: a call's wall time, medians and
p99 in µs, recorded QP problems replayed warm and cold, and the Robotarium's way of calling cvxopt."""
from __future__ import annotations

import time

import cvxopt
import numpy as np
from cvxopt import solvers

ROBOTARIUM_CVXOPT = dict(show_progress=False, reltol=1e-2, feastol=1e-2, maxiters=50)
CVXOPT_DEFAULTS = dict(show_progress=False)


def summary_us(times_s) -> dict:
    times_us = 1e6 * np.asarray(times_s)
    return {"median_us": float(np.median(times_us)), "p99_us": float(np.percentile(times_us, 99)),
            "calls": int(len(times_us))}


def timed(call, *args):
    start = time.perf_counter()
    result = call(*args)
    return time.perf_counter() - start, result


def cvxopt_matrices(v_d: np.ndarray, g_matrix: np.ndarray, h_vector: np.ndarray) -> tuple:
    """The Robotarium's arguments: P = sparse 2I, q = −2 v_d, G dense, h, for G v ≤ h."""
    n = v_d.size
    return (cvxopt.spmatrix(2.0, range(n), range(n)), cvxopt.matrix(-2.0 * v_d.ravel()), cvxopt.matrix(g_matrix),
            cvxopt.matrix(h_vector))


def cvxopt_solve(matrices: tuple, options: dict) -> str:
    solvers.options.clear()
    solvers.options.update(options)
    return solvers.qp(*matrices)["status"]


def warm_and_cold(make_qp, problems: list[tuple], repeats: int) -> dict:
    """Every recorded problem solved `repeats` times by `make_qp(True)` (warm-started) and by
    `make_qp(False)` (cold): {"warm"|"cold": summary_us of the solve calls, with their outcomes}."""
    point = {}
    for mode, warm in (("warm", True), ("cold", False)):
        qp = make_qp(warm)
        times, outcomes = [], set()
        for _ in range(repeats):
            for problem in problems:
                elapsed, (_, outcome) = timed(qp.solve, *problem)
                times.append(elapsed)
                outcomes.add(outcome)
        point[mode] = summary_us(times) | {"outcomes": sorted(outcomes)}
    return point


def centralised_against_per_aircraft(times: dict, statuses: dict, filters) -> dict:
    """A centralised point's timings (summary_us of each series), the solvers' statuses, the
    per-aircraft filters' solves and fallbacks, and each centralised solver's median over the median
    of one aircraft's call (`times["per_aircraft_call"]`)."""
    point = {name: summary_us(t) for name, t in times.items()}
    point["statuses"] = {name: sorted(s) for name, s in statuses.items()}
    point["per_aircraft_solves"] = sum(f.status.solves for f in filters)
    point["per_aircraft_fallbacks"] = sum(f.status.fallbacks for f in filters)
    per_aircraft = point["per_aircraft_call"]["median_us"]
    point["ratio_to_per_aircraft_call"] = {name: point[name]["median_us"] / per_aircraft for name in statuses}
    return point
