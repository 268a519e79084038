"""Check (not a test): the rewritten pieces of the per-aircraft step against an older checkout's, on
random inputs, bit for bit (numbers) and verdict for verdict (validations).

    .venv/bin/python bench/step_exactness.py --before SRC_ROOT [--cases 20000]
                                              [--out bench/results/step_exactness.json]

Issue 13 asks the cheaper step to keep every recorded float; these are the rewrites that change how
a number or a verdict is computed (not merely how often): the point-mass derivative and RK4 step on
Python floats, the kinematic plant's limits by min/max, the FWNN basis sharing its membership
offsets, the observer's weight law without np.outer and its step sharing sign(p̃) and |tanh p̃|
between its two powers, the finite checks of spheres and filter vectors, and report validation.
Each runs in this tree and in SRC_ROOT's (imported afresh), on the same random draws, including
non-finite and out-of-range values for the limits and the validations.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

import numpy as np

from provenance import revision

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("event_comm", "collision_avoidance", "formation_guidance", "uav_sim_node")


def load_tree(root: Path) -> dict:
    """The step's modules of the checkout at `root`, imported fresh (each tree its own copies)."""
    for name in [m for m in sys.modules if m.split(".")[0] in PACKAGES]:
        del sys.modules[name]
    sys.path[:0] = [str(root / "src" / p) for p in PACKAGES]
    try:
        return {name: importlib.import_module(name) for name in ("uav_sim_node.plants", "formation_guidance.observer",
                                                                 "collision_avoidance", "collision_avoidance.safety_qp",
                                                                 "event_comm.reports")}
    finally:
        del sys.path[:len(PACKAGES)]


def outcome(call):
    """What a call gives: its result's bytes, or the type and message of what it raised."""
    try:
        result = call()
    except (ValueError, ZeroDivisionError) as error:
        return (type(error).__name__, str(error))
    return np.asarray(result, float).tobytes() if not isinstance(result, (bool, type(None))) else result


def awkward(rng, shape) -> np.ndarray:
    """Mostly ordinary numbers, now and then a NaN, an infinity or a zero."""
    values = rng.normal(0.0, 100.0, shape)
    specials = rng.random(shape) < 0.02
    values[specials] = rng.choice([np.nan, np.inf, -np.inf, 0.0, -0.0], specials.sum())
    return values


def plant_cases(tree, rng, cases: int):
    p = tree["uav_sim_node.plants"]
    amplitude, frequency = np.array([3.0, 4.0, 5.0]), np.array([0.3, 0.4, 0.5])
    limits = p.PointMassLimits(400.0, 4.0, 1.0, 15.0)
    plants = [p.PointMassPlant(20.0, limits, drag_error_fraction=eps, **kw) for eps in (0.0, 0.2)
              for kw in ({}, {"disturbance": lambda t: amplitude * np.sin(frequency * t + 0.5)})]
    for k in range(cases):
        plant = plants[k % len(plants)]
        state = np.concatenate((rng.uniform(0.0, 120.0, 1), rng.uniform(-1.5, 1.5, 1), rng.uniform(-7.0, 7.0, 1), rng.normal(0, 1e3, 3)))
        command, t = rng.normal(0.0, 800.0, 3), float(rng.uniform(0.0, 200.0))
        yield outcome(lambda: plant.derivative(t, state, command))
        if k % 10 == 0:
            yield outcome(lambda: plant.step(state, command, t, 0.02))
    kinematic = p.KinematicPlant(1.0, 2.0, 3.0, 0.5, p.KinematicPlantLimits(15.0, 45.0, 0.5, 5.0))
    for _ in range(cases):
        state = np.concatenate((rng.normal(0.0, 1e3, 3), rng.uniform(-7.0, 7.0, 1), rng.uniform(10.0, 50.0, 1), rng.normal(0.0, 4.0, 1)))
        command = np.concatenate((awkward(rng, 1), rng.uniform(0.0, 60.0, 1), awkward(rng, 1) * 10.0))
        yield outcome(lambda: kinematic.derivative(0.0, state, command))


def observer_cases(tree, rng, cases: int):
    o = tree["formation_guidance.observer"]
    network = o.FuzzyWaveletNetwork.on_grid([-60.0, -60.0, -20.0], [60.0, 60.0, 20.0])
    for _ in range(cases):
        velocity = rng.normal(0.0, 40.0, 3)
        yield outcome(lambda: network.basis(velocity))
        network.weights = rng.normal(0.0, 1.0, network.weights.shape)
        basis, error = rng.random(network.weights.shape[0]), rng.normal(0.0, 1.0, 3)
        network.adapt(basis, error, 0.5, 0.01, 0.02)
        yield network.weights.tobytes()
    gains = o.ObserverGains(2.0, 3.0, 0.7, 0.5, 0.01)
    observer = o.FiniteTimeDisturbanceObserver(gains, o.FuzzyWaveletNetwork.on_grid([-60.0, -60.0, -20.0], [60.0, 60.0, 20.0]),
                                               np.zeros(3), np.array([40.0, 0.0, 0.0]))
    for _ in range(cases):
        estimate = observer.step(rng.normal(0.0, 5.0, 3), rng.normal(0.0, 3.0, 3), 0.02)
        yield b"".join(a.tobytes() for a in (estimate.position_m, estimate.velocity_mps, estimate.disturbance_mps2))


def validation_cases(tree, rng, cases: int):
    c, qp, r = tree["collision_avoidance"], tree["collision_avoidance.safety_qp"], tree["event_comm.reports"]
    for _ in range(cases):
        k = int(rng.integers(0, 4))
        centres, radii, velocities = awkward(rng, (k, 3)), np.abs(awkward(rng, k)) * rng.choice([1.0, -1.0], k, p=[0.95, 0.05]), awkward(rng, (k, 3))
        yield outcome(lambda: c.Spheres(centres, radii).centres_m)
        yield outcome(lambda: c.MovingSpheres(centres, velocities, radii).velocities_mps)
        yield outcome(lambda: qp.finite_vector(awkward(rng, 3), "v"))
        vectors = [awkward(rng, 3) for _ in range(5)]
        vectors[1] *= rng.choice([1.0, 20.0])  # now and then beyond the plausible speed
        report = r.BroadcastReport("uav1", int(rng.integers(-1, 3)), float(awkward(rng, 1)[0]), vectors[0], vectors[1],
                                   r.Correction(*vectors[2:]))
        yield outcome(lambda: r.validate_report(report) is report)


CHECKS = {"point_mass_and_kinematic_plants": plant_cases, "fwnn_basis_weight_law_and_observer_step": observer_cases,
          "finite_checks_and_report_validation": validation_cases}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True, help="root of a checkout of the older code")
    parser.add_argument("--cases", type=int, default=20000)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "step_exactness.json")
    args = parser.parse_args()
    trees = {"after": load_tree(REPO), "before": load_tree(args.before.resolve())}
    results = {}
    for name, check in CHECKS.items():
        outcomes = {tree: list(check(modules, np.random.default_rng(13), args.cases)) for tree, modules in trees.items()}
        differing = sum(a != b for a, b in zip(outcomes["after"], outcomes["before"]))
        rejected = sum(isinstance(o, tuple) for o in outcomes["after"])
        results[name] = {"outcomes": len(outcomes["after"]), "differing": differing, "rejections_among_them": rejected}
        print(f"{name:<38} {len(outcomes['after']):7d} outcomes, {differing} differing ({rejected} rejections)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"before": revision(args.before), "after": revision(REPO), "cases": args.cases, "checks": results}, indent=2) + "\n")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
