"""FWNN against the plain radial-basis network (paper 001 Fig. 10) where the difference can show:
an unknown acceleration that depends on the state. The paper-001 scenario with the aircraft's
real drag (1 + ε) times the modelled one (ε = DRAG_ERROR: at 200 m/s an unmodelled deceleration of
ε·D/m ≈ 3 m/s² along the velocity, ∝ V²), with and without the paper's sinusoidal d(t), over a
sweep of the adaptation gain υ‖ϑ(v̂₀)‖², equal for both networks (see `formation_guidance.observer`).

    .venv/bin/python bench/observers.py         # writes bench/results/observers.json, prints the table

Per case: the first time Γ_w stays within its settling band (10 % of Γ_w(0)) for 5 s, and the mean
Γ_w over the last 20 s (m/s², summed over the four aircraft), for each observer.
"""
from __future__ import annotations

import copy
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
RESULTS = REPO / "bench" / "results" / "observers.json"
DRAG_ERROR = 0.5
GAINS_MPS3 = (100.0, 200.0, 400.0, 800.0, 1600.0)
DURATION_S = 60.0


def case(raw: dict, gain: float, with_disturbance: bool) -> dict:
    out = copy.deepcopy(raw)
    out["models"]["point_mass"]["drag_model_error"] = DRAG_ERROR
    out["guidance"]["observer"]["adaptation_gain_mps3"] = gain
    if not with_disturbance:
        out["disturbance"] = {"type": "none"}
    return out


def main() -> int:
    from swarm_analysis.observers import compare_observers

    base = yaml.safe_load(SCENARIO.read_text())
    rows = []
    started = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for with_disturbance in (False, True):
            for gain in GAINS_MPS3:
                path = Path(tmp) / "case.yaml"
                path.write_text(yaml.safe_dump(case(base, gain, with_disturbance)))
                result = compare_observers(path, duration_s=DURATION_S)
                row = {"disturbance": "sinusoidal d(t) and drag error" if with_disturbance else "drag error only",
                       "adaptation_gain_mps3": gain, "band_mps2": result["bounds"]["disturbance_mps2"]}
                for kind in ("fwnn", "neural"):
                    w = result["summary"][kind]["disturbance_mps2"]
                    row[kind] = {"first_settled_s": w["first_settled_s"], "steady_mean_mps2": w["steady_mean"], "peak_mps2": w["peak"]}
                rows.append(row)
                print(f"{row['disturbance']:<32} gain {gain:6.0f}  FWNN settles {row['fwnn']['first_settled_s']} s, steady "
                      f"{row['fwnn']['steady_mean_mps2']:.4f} | plain {row['neural']['first_settled_s']} s, steady "
                      f"{row['neural']['steady_mean_mps2']:.4f} m/s²", flush=True)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"scenario": str(SCENARIO.relative_to(REPO)), "drag_error": DRAG_ERROR, "duration_s": DURATION_S,
                                   "rows": rows, "when": time.strftime("%Y-%m-%d %H:%M:%S"), "bench_wall_s": time.time() - started},
                                  indent=2))
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
