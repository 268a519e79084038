"""Benchmark (not a test): paper 000's overtaking case on four Zagi-like kinematic aircraft, APFfCM
against the standard rotational APF, our numbers beside the paper's Table 1, and plots.

    .venv/bin/python bench/paper000_kinematic.py [--placements N] [--out bench/results/paper000_kinematic.json]

1. The overtaking case (src/formation_guidance/test/circular_sim.py: orbit ρ = 150 m clockwise,
   d_o = 100 m, T_tresh = 5·10³ m², uav1 45° behind uav2 and required 90° ahead), for APFfCM with
   speed rule (6) and (5), the standard APF with the path-following speed and with (6), and no
   avoidance: the metrics of swarm_analysis.paper000 for the pair (uav1, uav2) over the
   manoeuvre window (from the first avoiding sample to the first from which both stay within
   1 m of the orbit and 5° of its tangent course), the smallest separation of any pair, the
   largest course deviation, the time to re-form (every aircraft within 1 m and 2° of its slot),
   and the separation floor of collision_avoidance.apffcm.
2. Sensitivity to k_r/η (the course depends on the ratio only): APFfCM (6) and standard APF.
3. Random placements on the orbit (every pair ≥ d_o apart at the start): the smallest separation
   with APFfCM against the floor.
4. PNG plots into bench/results/: trajectories (paper Fig. 5 and Fig. 1), the pair's distance
   against d_o (Fig. 6), T_prod over time (Fig. 7), course and airspeed commands against the
   flown values.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for package in ("formation_guidance", "collision_avoidance", "swarm_analysis"):
    sys.path.insert(0, str(REPO / "src" / package))
sys.path.insert(0, str(REPO / "src" / "formation_guidance" / "test"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from circular_sim import (DANGER_RADIUS_M, IDS, ORBIT, OVERTAKE_THRESHOLD_M2, OVERTAKING_START_PHASES_RAD, PATH_WEIGHT,  # noqa: E402
                          REPULSION_GAIN_M4PS, TARGET_PHASES_RAD, avoidance_params, fly)
from collision_avoidance.apffcm import dominance_distance_m, ordering_product, separation_floor_m  # noqa: E402
from formation_guidance.phase_spacing import phase_angle_rad  # noqa: E402
from kinematic_zagi import COURSE_TIME_CONSTANT_S  # noqa: E402
from swarm_analysis import paper000  # noqa: E402

DURATION_S, STEP_S = 150.0, 0.05
VARIANTS = {
    "apffcm (6)": ("apffcm", "switched"),
    "apffcm (5)": ("apffcm", "field_modulus"),
    "standard_apf": ("standard_apf", "path_following"),
    "standard_apf (6)": ("standard_apf", "switched"),
    "none": ("none", "switched"),
}


def radii_m(flight) -> np.ndarray:
    return np.hypot(flight.positions_m[..., 0] - ORBIT.centre_m[0], flight.positions_m[..., 1] - ORBIT.centre_m[1])


def deviations_rad(flight) -> np.ndarray:
    return np.stack([paper000.course_deviation_rad(flight.courses_rad[:, k], flight.positions_m[:, k], ORBIT.centre_m,
                                                   ORBIT.direction) for k in range(len(flight.ids))], axis=1)


def slot_errors_rad(flight) -> np.ndarray:
    """(n, 4): each aircraft's phase relative to uav2's, minus the target's, wrapped."""
    phases = np.array([[phase_angle_rad(p, ORBIT.centre_m, ORBIT.direction) for p in sample] for sample in flight.positions_m])
    targets = np.array([TARGET_PHASES_RAD[a] for a in flight.ids])
    reference = flight.index("uav2")
    error = (phases - phases[:, [reference]]) - (targets - targets[reference])
    return (error + math.pi) % (2.0 * math.pi) - math.pi


def pair_ordering_m2(flight) -> np.ndarray:
    i, j = flight.index("uav1"), flight.index("uav2")
    return np.array([ordering_product(p[i], p[j], ORBIT.centre_m, ORBIT.direction) for p in flight.positions_m])


def metrics(flight, params) -> dict:
    """Paper 000's metrics for (uav1, uav2) and the swarm-wide figures."""
    i, j = flight.index("uav1"), flight.index("uav2")
    deviation, error = deviations_rad(flight), radii_m(flight) - ORBIT.radius_m
    out = {"min_separation_m": flight.min_separation_m(),
           "separation_floor_m": separation_floor_m(params, COURSE_TIME_CONSTANT_S, float(radii_m(flight).max())),
           "max_course_deviation_rad": {a: paper000.max_course_deviation_rad(deviation[:, k]) for k, a in enumerate(flight.ids)},
           "max_path_error_m": float(np.abs(error).max()),
           "time_to_reform_s": paper000.time_to_reform_s(flight.times_s, error, slot_errors_rad(flight), 1.0, math.radians(2.0),
                                                         0.0),
           "overtaken": bool(pair_ordering_m2(flight)[-1] > 0.0)}
    window = paper000.manoeuvre_window(flight.times_s, flight.avoiding[:, i] | flight.avoiding[:, j], error[:, [i, j]],
                                       deviation[:, [i, j]], 1.0, math.radians(5.0))
    if window is None:
        return out
    k = slice(window[0], window[1] + 1)
    t = flight.times_s[k]
    out.update({"window_s": [float(t[0]), float(t[-1])],
                "I_course_rad_s": paper000.integral_course(t, deviation[k, i], deviation[k, j]),
                "I_path_m_s": paper000.integral_path(t, error[k, i], error[k, j]),
                # α_χ = 1/τ_χ of the kinematic course hold; χ_c the plant's command (with its lead)
                "U": paper000.control_effort(t, flight.commands[k, i, 0], flight.courses_rad[k, i], flight.commands[k, j, 0],
                                             flight.courses_rad[k, j], 1.0 / COURSE_TIME_CONSTANT_S),
                "U_guidance_course": paper000.control_effort(t, flight.guidance_courses_rad[k, i], flight.courses_rad[k, i],
                                                             flight.guidance_courses_rad[k, j], flight.courses_rad[k, j],
                                                             1.0 / COURSE_TIME_CONSTANT_S),
                "chi_sum_rad": paper000.chi_sum(deviation[k, i], deviation[k, j])})
    return out


def overtaking_case(out_dir: Path) -> tuple[dict, dict]:
    results, flights = {}, {}
    for name, (method, rule) in VARIANTS.items():
        params = avoidance_params(rule)
        began = time.perf_counter()
        flights[name] = fly(OVERTAKING_START_PHASES_RAD, method, DURATION_S, STEP_S, params)
        elapsed = time.perf_counter() - began
        results[name] = {**metrics(flights[name], params), "wall_time_s": elapsed,
                         "aircraft_steps_per_s": len(IDS) * len(flights[name].times_s) / elapsed}
    plot(flights, out_dir)
    return results, flights


def sensitivity() -> list[dict]:
    rows = []
    for ratio in (4e6, 1e7, 2e7, 4e7):
        for method, rule in (("apffcm", "switched"), ("standard_apf", "path_following")):
            params = avoidance_params(rule, ratio * PATH_WEIGHT, PATH_WEIGHT)
            m = metrics(fly(OVERTAKING_START_PHASES_RAD, method, DURATION_S, STEP_S, params), params)
            rows.append({"ratio_m4ps": ratio, "method": method, "dominance_distance_m": dominance_distance_m(params),
                         **{key: m.get(key) for key in ("I_course_rad_s", "I_path_m_s", "U", "chi_sum_rad", "min_separation_m",
                                                        "separation_floor_m", "time_to_reform_s")},
                         "max_course_deviation_rad": max(m["max_course_deviation_rad"].values())})
    return rows


def random_placements(count: int) -> dict:
    rng = np.random.default_rng(2025)
    params = avoidance_params()
    minima, floors, encounters = [], [], 0
    while len(minima) < count:
        phases = rng.uniform(-math.pi, math.pi, len(IDS))
        chords = [2.0 * ORBIT.radius_m * abs(math.sin((a - b) / 2.0)) for k, a in enumerate(phases) for b in phases[k + 1:]]
        if min(chords) < DANGER_RADIUS_M:
            continue
        flight = fly(dict(zip(IDS, phases)), "apffcm", 100.0, STEP_S, params)
        minima.append(flight.min_separation_m())
        floors.append(separation_floor_m(params, COURSE_TIME_CONSTANT_S, float(radii_m(flight).max())))
        encounters += bool(flight.avoiding.any())
    margins = np.array(minima) - np.array(floors)
    return {"placements": count, "with_an_encounter": encounters, "min_separation_m": float(min(minima)),
            "median_min_separation_m": float(np.median(minima)), "smallest_margin_above_floor_m": float(margins.min()),
            "all_above_floor": bool((margins >= 0.0).all())}


def plot(flights: dict, out_dir: Path) -> None:
    shown = ("apffcm (6)", "standard_apf")
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax, name in zip(axes, shown):
        f = flights[name]
        for k, a in enumerate(f.ids):
            ax.plot(f.positions_m[:, k, 0], f.positions_m[:, k, 1], label=a)
            ax.plot(*f.positions_m[0, k, :2], "o", color=ax.lines[-1].get_color())
        ax.set_title(f"{name}: trajectories (paper Fig. {5 if name.startswith('apffcm') else 1})")
        ax.set_xlabel("east (m)"), ax.set_ylabel("north (m)"), ax.axis("equal"), ax.legend()
    fig.tight_layout(), fig.savefig(out_dir / "paper000_trajectories.png", dpi=110), plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for name in shown:
        f = flights[name]
        axes[0].plot(f.times_s, paper000.separation_m(f.positions_m[:, 0], f.positions_m[:, 1]), label=name)
        axes[1].plot(f.times_s, pair_ordering_m2(f), label=name)
    axes[0].axhline(DANGER_RADIUS_M, color="k", ls="--", label="d_o")
    axes[0].set_title("uav1-uav2 distance (paper Fig. 6)"), axes[0].set_xlabel("t (s)"), axes[0].set_ylabel("m"), axes[0].legend()
    axes[1].axhline(OVERTAKE_THRESHOLD_M2, color="k", ls="--", label="T_tresh")
    axes[1].set_title("T_prod of (uav1, uav2), oriented (paper Fig. 7)"), axes[1].set_xlabel("t (s)"), axes[1].set_ylabel("m²")
    axes[1].legend()
    fig.tight_layout(), fig.savefig(out_dir / "paper000_distance_tprod.png", dpi=110), plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for column, name in enumerate(shown):
        f = flights[name]
        for k in (f.index("uav1"), f.index("uav2")):
            flown = paper000.course_deviation_rad(f.courses_rad[:, k], f.positions_m[:, k], ORBIT.centre_m, ORBIT.direction)
            commanded = paper000.course_deviation_rad(f.commands[:, k, 0], f.positions_m[:, k], ORBIT.centre_m, ORBIT.direction)
            axes[0, column].plot(f.times_s, np.degrees(flown), label=f"{f.ids[k]} flown")
            axes[0, column].plot(f.times_s, np.degrees(commanded), ls="--", label=f"{f.ids[k]} command")
            axes[1, column].plot(f.times_s, f.airspeeds_mps[:, k], label=f"{f.ids[k]} flown")
            axes[1, column].plot(f.times_s, f.commands[:, k, 1], ls="--", label=f"{f.ids[k]} command")
        axes[0, column].set_title(f"{name}: course − orbit tangent (deg)")
        axes[1, column].set_title(f"{name}: airspeed (m/s)")
        axes[1, column].set_xlabel("t (s)"), axes[0, column].legend(fontsize=7), axes[1, column].legend(fontsize=7)
    for ax in axes.flat:
        ax.set_xlim(0.0, 60.0)
    fig.tight_layout(), fig.savefig(out_dir / "paper000_commands.png", dpi=110), plt.close(fig)


def table(results: dict) -> str:
    def number(value, digits=2):
        return "–" if value is None else f"{value:.{digits}f}"

    lines = [f"{'':24s} {'I_course rad·s':>15s} {'I_path m·s':>11s} {'U':>8s} {'χ_sum rad':>10s} {'max|χ| rad':>11s} "
             f"{'min sep m':>10s} {'floor m':>8s} {'re-form s':>10s}"]
    for name, paper in (("apffcm", paper000.PAPER_TABLE_1["apffcm"]), ("standard_apf", paper000.PAPER_TABLE_1["standard_apf"])):
        lines.append(f"{'paper ' + name:24s} {paper.integral_course_rad_s:15.2f} {paper.integral_path_m_s:11.1f} "
                     f"{number(paper.control_effort):>8s} {paper.chi_sum_rad:10.2f}")
    for name, r in results.items():
        lines.append(f"{'ours ' + name:24s} {number(r.get('I_course_rad_s')):>15s} {number(r.get('I_path_m_s'), 1):>11s} "
                     f"{number(r.get('U')):>8s} {number(r.get('chi_sum_rad')):>10s} "
                     f"{max(r['max_course_deviation_rad'].values()):11.2f} {r['min_separation_m']:10.1f} "
                     f"{r['separation_floor_m']:8.1f} {number(r['time_to_reform_s'], 1):>10s}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--placements", type=int, default=40, help="random placements for part 3")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "paper000_kinematic.json")
    args = parser.parse_args()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    results, _ = overtaking_case(args.out.parent)
    print(table(results))
    rows = sensitivity()
    placements = random_placements(args.placements)
    print(json.dumps(placements, indent=1))
    report = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
              "settings": {"duration_s": DURATION_S, "step_s": STEP_S, "orbit_radius_m": ORBIT.radius_m,
                           "orbit_direction": ORBIT.direction, "danger_radius_m": DANGER_RADIUS_M,
                           "overtake_threshold_m2": OVERTAKE_THRESHOLD_M2, "repulsion_gain_m4ps": REPULSION_GAIN_M4PS,
                           "path_weight": PATH_WEIGHT, "course_time_constant_s": COURSE_TIME_CONSTANT_S},
              "paper_table_1": {k: vars(v) for k, v in paper000.PAPER_TABLE_1.items()},
              "overtaking_case": results, "sensitivity_to_gain_ratio": rows, "random_placements": placements}
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
