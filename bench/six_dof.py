"""Benchmark (not a test): the 6-DOF Zagi under its autopilot (uav_sim_node.six_dof) — aircraft-steps
per second in-process, the measured trims, the designed gains and the step responses.

    .venv/bin/python bench/six_dof.py [--quick] [--out bench/results/six_dof.json]

Throughput: N = 1, 4, 16 aircraft, each its own state, stepped one after the other through
`FlyingWingPlant.step(state, command, t, dt)` — exactly what the in-process runner does — for 20 s
of simulated flight (10 s and one repeat with --quick; else the median of three), at dt = 10 ms (one autopilot update and one RK4 step per
call: an aircraft-step) and at dt = 20 ms (a 50 Hz guidance step sub-stepped twice: two
aircraft-steps per call). Every aircraft turns (its course command advances 0.1 rad/s) at 13 m/s;
in still air and in Table 4.1 light turbulence (one shared frozen field, a numpy evaluation of
128 Fourier modes per aircraft-step). The aim: ≥ 20,000 aircraft-steps/s, i.e. 16 aircraft at
100 Hz at ≥ 10× real time. The machine's load average is recorded beside each figure: the two
cores are shared, so a busy neighbour slows every number here.

The whole stack in-process: the paper-000 scenario (ros_ws/config/paper000_circular.yaml, four
6-DOF Zagis, circular formation with APFfCM, broadcasts every 50 ms through CDR) in the in-process
runner, and the same with 16 generated aircraft on a 400 m orbit (slots 157 m apart), still air and
light turbulence: plant aircraft-steps per second (each 50 ms guidance step is 5 plant steps of
10 ms) with the guidance, the gates and the neighbour tables in the same loop, and the share of the
wall time the plants take.

Behaviour: the Zagi's wings-level trims 9-17 m/s and 30°-bank turn trims, the autopilot's gains and
natural frequencies, and the responses to a 60° course step (against the reduced model of the
test suite), an altitude step, airspeed steps to V_max and to the floor, and a 120 s hold in light
turbulence; PNG figures beside the JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np
import yaml

from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve
from uav_sim_node.six_dof import FlyingWingPlant
from uav_sim_node.trim import TrimCondition, TrimError, trim
from uav_sim_node.wind import LIGHT_LOW_ALTITUDE, WindField

REPO = Path(__file__).resolve().parents[1]

AIM_STEPS_PER_S = 20_000


def throughput(plant: FlyingWingPlant, aircraft: int, seconds: float, dt: float, repeats: int) -> dict:
    """Median and best of `repeats` timed runs (the cores are shared: the median is the figure)."""
    walls, loads = [], []
    steps = round(seconds / dt)
    for _ in range(repeats):
        states = [plant.initial_state([60.0 * i, 0.0, 100.0], 13.0, 0.5 * i) for i in range(aircraft)]
        courses = [float(s[-3]) for s in states]
        loads.append(round(os.getloadavg()[0], 2))
        start = time.perf_counter()
        for k in range(steps):
            t = k * dt
            for i in range(aircraft):
                states[i] = plant.step(states[i], np.array([courses[i] + 0.1 * t, 13.0, 100.0]), t, dt)
        walls.append(time.perf_counter() - start)
    substeps = math.ceil(dt / plant.integration_step_s - 1e-9)
    aircraft_steps = aircraft * steps * substeps
    wall = float(np.median(walls))
    return {"aircraft": aircraft, "dt_s": dt, "simulated_s": seconds, "repeats": repeats, "median_wall_s": round(wall, 3),
            "aircraft_steps_per_s": round(aircraft_steps / wall), "best_aircraft_steps_per_s": round(aircraft_steps / min(walls)),
            "us_per_aircraft_step": round(1e6 * wall / aircraft_steps, 1), "real_time_factor": round(seconds / wall, 2),
            "load_average_1min": loads}


PAPER000 = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
LIGHT = {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7, "vertical_length_m": 50.0}


def stack_scenario(aircraft: int, gusts: bool, seconds: float):
    """The paper-000 file; beyond its four aircraft the roster rule on a 400 m orbit."""
    raw = yaml.safe_load(PAPER000.read_text())
    raw["duration_s"] = seconds
    if aircraft != len(raw["aircraft"]):
        raw["formation"].pop("slots_deg")
        raw["formation"]["radius_m"] = 400.0
        raw["aircraft"] = [{"id": "uav1", "model": "zagi"}]
    if gusts:
        raw["disturbance"] = {"type": "wind", "turbulence": LIGHT, "seed": 1}
    return resolve(yaml.safe_dump(raw, sort_keys=False), aircraft=aircraft)


class PlantClock:
    """Step hook that times the plants: the runner advances every plant before calling `advanced`,
    so the time from the last `published` to `advanced` is the plants' (and the runner's bookkeeping)."""

    def __init__(self):
        self.plant_s, self._since = 0.0, None

    def advanced(self, k, swarm):
        if self._since is not None:
            self.plant_s += time.perf_counter() - self._since

    def published(self, k, t_ns, messages):
        self._since = time.perf_counter()


def stack_throughput(aircraft: int, gusts: bool, seconds: float) -> dict:
    scenario = stack_scenario(aircraft, gusts, seconds)
    swarm = InProcessSwarm(scenario)
    clock = PlantClock()
    load = round(os.getloadavg()[0], 2)
    wall = swarm.run([clock])
    plant = swarm.agents[0].plant
    substeps = math.ceil(scenario.step_s / plant.integration_step_s - 1e-9)
    plant_steps = aircraft * scenario.final_step * substeps
    return {"aircraft": aircraft, "air": "light_turbulence" if gusts else "still", "simulated_s": seconds, "step_s": scenario.step_s,
            "wall_s": round(wall, 3), "real_time_factor": round(seconds / wall, 2),
            "plant_aircraft_steps_per_s": round(plant_steps / wall), "guidance_aircraft_steps_per_s": round(aircraft * scenario.final_step / wall),
            "plant_share_of_wall": round(clock.plant_s / wall, 3), "load_average_1min": load}


def trims(plant: FlyingWingPlant) -> dict:
    level, turns = [], []
    for airspeed in np.arange(8.0, 18.01, 1.0):
        try:
            t = trim(plant.aircraft, TrimCondition(float(airspeed)))
            level.append({"airspeed_mps": float(airspeed), "alpha_rad": round(t.alpha_rad, 5), "elevator_rad": round(t.controls[0], 5),
                          "throttle": round(t.controls[2], 4)})
        except TrimError as error:
            level.append({"airspeed_mps": float(airspeed), "no_trim": str(error)})
    bank = math.radians(30.0)
    for airspeed in (10.0, 13.0, 15.0):
        radius = airspeed**2 / (plant.aircraft.parameters.gravity * math.tan(bank))
        t = trim(plant.aircraft, TrimCondition(airspeed, 0.0, radius))
        turns.append({"airspeed_mps": airspeed, "radius_m": round(radius, 2), "roll_rad": round(t.roll_rad, 5),
                      "beta_rad": round(t.beta_rad, 5), "alpha_rad": round(t.alpha_rad, 5),
                      "elevator_rad": round(t.controls[0], 5), "aileron_rad": round(t.controls[1], 5), "throttle": round(t.controls[2], 4)})
    return {"wings_level": level, "turns_30deg_bank": turns}


def fly(plant: FlyingWingPlant, state, command, seconds, dt=0.01):
    data = [plant.flight_data(state)]
    for k in range(round(seconds / dt)):
        state = plant.step(state, np.asarray(command, float), k * dt, dt)
        data.append(plant.flight_data(state))
    return np.arange(len(data)) * dt, data


def metrics(times, values, target, start):
    step = target - start
    outside = np.nonzero(np.abs(np.asarray(values) - target) > 0.02 * abs(step))[0]
    peak = max(values) if step > 0 else min(values)
    return {"overshoot": round((peak - target) / step, 4), "settling_2pct_s": round(float(times[outside[-1]]) + 0.01, 2)
            if len(outside) else 0.0}


def responses(plant: FlyingWingPlant, figures: Path | None) -> dict:
    cruise = plant.initial_state([0.0, 0.0, 100.0], 13.0, math.pi / 2)
    course0 = float(cruise[-3])
    out = {}
    cases = {
        "course_60deg": (cruise, (course0 + math.radians(60.0), 13.0, 100.0), 40.0),
        "altitude_plus_20m": (cruise, (course0, 13.0, 120.0), 60.0),
        "airspeed_to_max": (cruise, (course0, 15.0, 100.0), 60.0),
        "airspeed_to_floor": (cruise, (course0, 0.0, 100.0), 60.0),
    }
    traces = {}
    for name, (state, command, seconds) in cases.items():
        t, data = fly(plant, state, command, seconds)
        traces[name] = (t, data, command)
        course = np.array([d.course_rad for d in data])
        airspeed = np.array([d.airspeed_mps for d in data])
        altitude = np.array([d.altitude_m for d in data])
        entry = {"min_airspeed_mps": round(float(airspeed.min()), 3), "max_abs_roll_rad": round(float(max(abs(d.roll_rad) for d in data)), 4),
                 "max_abs_beta_rad": round(float(max(abs(d.beta_rad) for d in data)), 4),
                 "altitude_range_m": [round(float(altitude.min()), 2), round(float(altitude.max()), 2)]}
        if name.startswith("course"):
            entry.update(metrics(t, course, command[0], course0))
        elif name.startswith("altitude"):
            entry.update(metrics(t, altitude, command[2], 100.0))
        else:
            entry.update(metrics(t, airspeed, data[-1].airspeed_cmd_mps, 13.0))
        out[name] = entry
    gusty = FlyingWingPlant.zagi(design=plant.autopilot.design, wind=WindField(turbulence=LIGHT_LOW_ALTITUDE, seed=5))
    start = gusty.initial_state([0.0, 0.0, 100.0], 13.0, math.pi / 2)
    t, data = fly(gusty, start, start[-3:], 120.0)
    traces["hold_light_turbulence"] = (t, data, tuple(start[-3:]))
    altitude = np.array([d.altitude_m - 100.0 for d in data])
    airspeed = np.array([d.airspeed_mps - 13.0 for d in data])
    course = np.array([d.course_rad - start[-3] for d in data])
    out["hold_light_turbulence"] = {"altitude_rms_m": round(float(np.sqrt(np.mean(altitude**2))), 3),
                                    "altitude_max_abs_m": round(float(np.abs(altitude).max()), 3),
                                    "airspeed_rms_mps": round(float(np.sqrt(np.mean(airspeed**2))), 3),
                                    "airspeed_min_mps": round(float(airspeed.min() + 13.0), 3),
                                    "course_rms_rad": round(float(np.sqrt(np.mean(course**2))), 4)}
    if figures is not None:
        plot(traces, figures)
    return out


def plot(traces: dict, directory: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("course", "course_rad", "course_cmd_rad", "deg", math.degrees), ("airspeed", "airspeed_mps", "airspeed_cmd_mps", "m/s", float),
              ("altitude", "altitude_m", "altitude_cmd_m", "m", float), ("roll", "roll_rad", "roll_cmd_rad", "deg", math.degrees),
              ("pitch", "pitch_rad", "pitch_cmd_rad", "deg", math.degrees), ("sideslip", "beta_rad", None, "deg", math.degrees)]
    for name, (t, data, _) in traces.items():
        fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
        for ax, (label, flown, commanded, unit, convert) in zip(axes.flat, panels):
            ax.plot(t, [convert(getattr(d, flown)) for d in data], label="flown")
            if commanded:
                ax.plot(t, [convert(getattr(d, commanded)) for d in data], "--", label="commanded")
            ax.set_ylabel(f"{label} ({unit})")
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend()
        for ax in axes[-1]:
            ax.set_xlabel("t (s)")
        fig.suptitle(f"6-DOF Zagi under the successive-loop-closure autopilot: {name.replace('_', ' ')}")
        fig.tight_layout()
        fig.savefig(directory / f"six_dof_{name}.png", dpi=90)
        plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "six_dof.json")
    parser.add_argument("--no-figures", action="store_true")
    args = parser.parse_args()
    seconds = 10.0 if args.quick else 20.0
    still = FlyingWingPlant.zagi()
    gusty = FlyingWingPlant.zagi(wind=WindField(turbulence=LIGHT_LOW_ALTITUDE, seed=1))
    runs = []
    for air, plant in (("still", still), ("light_turbulence", gusty)):
        for dt in (0.01, 0.02):
            for aircraft in (1, 4, 16):
                run = throughput(plant, aircraft, seconds, dt, 1 if args.quick else 3)
                run["air"] = air
                runs.append(run)
                print(f"{air:17s} dt={dt:.2f} N={aircraft:2d}: {run['aircraft_steps_per_s']:7d} aircraft-steps/s "
                      f"(best {run['best_aircraft_steps_per_s']}), real time ×{run['real_time_factor']} "
                      f"(load {run['load_average_1min']})")
    stack = []
    for gusts in (False, True):
        for aircraft in (4, 16):
            run = stack_throughput(aircraft, gusts, 30.0 if args.quick else 60.0)
            stack.append(run)
            print(f"stack {run['air']:17s} N={aircraft:2d}: {run['plant_aircraft_steps_per_s']:7d} plant aircraft-steps/s, "
                  f"real time ×{run['real_time_factor']}, plants {100 * run['plant_share_of_wall']:.0f} % of the wall time "
                  f"(load {run['load_average_1min']})")
    sixteen = [r for r in runs if r["aircraft"] == 16 and r["dt_s"] == 0.01]
    gains = still.autopilot.gains
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": {"cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
                    "numpy": np.__version__},
        "throughput": runs,
        "in_process_stack": stack,
        "aims": {"aircraft_steps_per_s_ge_20000_at_16_aircraft_100hz": {
            air["air"]: {"measured": air["aircraft_steps_per_s"], "met": air["aircraft_steps_per_s"] >= AIM_STEPS_PER_S}
            for air in sixteen}},
        "trims": trims(still),
        "autopilot": {"design": still.autopilot.design.__dict__, "gains": gains._asdict(),
                      "airspeed_floor_mps": still.autopilot.airspeed_floor_mps},
        "responses": responses(still, None if args.no_figures else args.out.parent),
    }
    args.out.write_text(json.dumps(result, indent=2, default=float) + "\n")
    print(json.dumps(result["aims"], indent=2))
    print(json.dumps(result["responses"], indent=2))


if __name__ == "__main__":
    main()
