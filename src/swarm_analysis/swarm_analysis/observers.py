"""Paper 001 Fig. 10: how well the disturbance observers estimate position, velocity and the unknown
acceleration, FWNN (the paper's FTFWNBO) against the plain neural network (FTNBO).

No DDS and no recording: the scenario runs in the in-process runner's loop
(`uav_sim_node.runner.InProcessSwarm`), and a hook reads every aircraft's observer against the
truth once all plants are at t_k and before anyone decides step k. The errors need the truth,
which only the simulation has: the true position and velocity of the plant and its disturbance
w (the point-mass plant's `unknown_acceleration`: the scenario's disturbance d(t) and, with a
`drag_model_error`, the drag the model does not know of).

Index convention: `decide(k)` steps the observer from the measurement at t_k to its estimate for
t_{k+1}. So after the plants advanced to t_k and before step k's decisions the observer holds its
estimate for t_k: that is where the errors are taken, for every k = 0..K (at k = 0 the observer's
initial estimate p̂ = p, v̂ = v, ŵ = 0). A series has K + 1 samples.

Swarm errors as the paper sums them: Γ_x(t) = Σ_i ‖p̂_i − p_i‖ (m), Γ_v = Σ_i ‖v̂_i − v_i‖ (m/s),
Γ_w = Σ_i ‖ŵ_i − w_i‖ (m/s²).

Settled means, as a settling band in control engineering, within SETTLED_FRACTION of the error's
own scale: for Γ_w 10 % of its initial value Σ_i |d_i(0)| (ŵ starts at 0: 90 % of the disturbance
learnt), for Γ_x and Γ_v, which start at 0 and rise in the transients, 10 % of the larger of the two
observers' peaks. The paper's Fig. 10 gives no numbers (the text keeps only its caption), so the
band is a definition, the same for both observers, not a figure of either run.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import Scenario, load

from .tables import Column, render

OBSERVER_LABELS = {"fwnn": "FWNN (FTFWNBO)", "neural": "plain NN (FTNBO)"}
SETTLED_FRACTION = 0.1
ERRORS = ("position_m", "velocity_mps", "disturbance_mps2")
STEADY_WINDOW_S = 20.0
HOLD_S = 5.0


@dataclass
class ObserverSeries:
    """Γ_x, Γ_v, Γ_w of one observer type at t_k, k = 0..K, summed over the aircraft, and per aircraft."""

    observer: str
    t_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    disturbance_mps2: np.ndarray
    per_aircraft: dict = field(default_factory=dict)  # id -> (K+1, 3) array of Γ_x, Γ_v, Γ_w

    def errors(self, name: str) -> np.ndarray:
        return getattr(self, name)


class ObserverErrors:
    """The step hook that reads each aircraft's observer errors at t_k (see the module docstring)."""

    def __init__(self, scenario: Scenario):
        self.errors = np.zeros((len(scenario.ids), scenario.final_step + 1, 3))

    def advanced(self, k: int, swarm: InProcessSwarm) -> None:
        for i, agent in enumerate(swarm.agents):
            kin = agent.kinematics()
            e = agent.guidance.observer.estimation_errors(kin.position_m, kin.velocity_mps,
                                                          agent.plant.unknown_acceleration(agent.state, agent.time_of(k)))
            self.errors[i, k] = (e.position_m, e.velocity_mps, e.disturbance_mps2)

    def published(self, k: int, t_ns: int, messages) -> None:
        pass


def observer_series(scenario: Scenario) -> ObserverSeries:
    """Run the scenario in one loop and return the observer errors at every step (see module doc)."""
    swarm = InProcessSwarm(scenario)
    for agent in swarm.agents:
        if getattr(agent.guidance, "observer", None) is None:
            raise ValueError(f"{agent.id}: the scenario's guidance has no disturbance observer (guidance.observer.type: none)")
    hook = ObserverErrors(scenario)
    swarm.run([hook])
    total = hook.errors.sum(axis=0)
    return ObserverSeries(scenario.observer_type, np.arange(scenario.final_step + 1) * scenario.step_s,
                          total[:, 0], total[:, 1], total[:, 2], {a: hook.errors[i] for i, a in enumerate(scenario.ids)})


def settling_bands(series: list[ObserverSeries]) -> dict[str, float]:
    """The settling band of each error, common to the series compared (see the module docstring)."""
    bands = {name: SETTLED_FRACTION * max(float(s.errors(name).max()) for s in series) for name in ("position_m", "velocity_mps")}
    bands["disturbance_mps2"] = SETTLED_FRACTION * float(series[0].disturbance_mps2[0])
    return bands


def settling_time(t_s: np.ndarray, values: np.ndarray, bound: float) -> float | None:
    """The first time after which `values` stay below `bound` to the end; None if the last sample is not below."""
    above = np.nonzero(~(np.asarray(values) < bound))[0]
    if above.size == 0:
        return float(t_s[0])
    if above[-1] == len(values) - 1:
        return None
    return float(t_s[above[-1] + 1])


def first_settled(t_s: np.ndarray, values: np.ndarray, bound: float, hold_s: float = HOLD_S) -> float | None:
    """The first time from which `values` stay below `bound` for at least `hold_s` (or to the end of
    the run, if that comes first); None if never. Unlike `settling_time`, a later excursion above
    the bound (the obstacle pass, say) does not move it."""
    t_s, below = np.asarray(t_s), np.asarray(values) < bound
    start = None
    for i, ok in enumerate(below):
        if not ok:
            start = None
            continue
        if start is None:
            start = i
        if t_s[i] - t_s[start] >= hold_s or i == len(below) - 1:
            return float(t_s[start])
    return None


def summarise(series: ObserverSeries, bounds: dict[str, float], window_s: float = STEADY_WINDOW_S) -> dict:
    """Per error: its bound, the time after which it stays below it to the end, the first time it
    stays below it for HOLD_S, the peak after that, the overall peak, and the mean over the last
    `window_s` seconds (the whole run when shorter)."""
    t = series.t_s
    steady = t >= t[-1] - window_s
    out = {}
    for name in ERRORS:
        values = series.errors(name)
        first = first_settled(t, values, bounds[name])
        out[name] = {"bound": bounds[name], "below_bound_after_s": settling_time(t, values, bounds[name]),
                     "first_settled_s": first,
                     "peak_after_first_settled": None if first is None else float(values[t >= first].max()),
                     "peak": float(values.max()), "steady_mean": float(values[steady].mean()),
                     "final": float(values[-1])}
    return out


def compare_observers(path, duration_s: float | None = None, observers=("fwnn", "neural")) -> dict:
    """Both observer types on one scenario file: {"series": {type: ObserverSeries}, "summary": ..., ...}."""
    series = {}
    aircraft = None
    for kind in observers:
        scenario = load(path, duration_s=duration_s, observer=kind)
        aircraft = len(scenario.ids)
        series[kind] = observer_series(scenario)
    bounds = settling_bands(list(series.values()))
    return {"scenario": str(path), "aircraft_count": aircraft, "duration_s": float(series[observers[0]].t_s[-1]),
            "bounds": bounds, "steady_window_s": STEADY_WINDOW_S,
            "summary": {k: summarise(s, bounds) for k, s in series.items()}, "series": series}


ERROR_NAMES = {"position_m": ("Γ_x", "m"), "velocity_mps": ("Γ_v", "m/s"), "disturbance_mps2": ("Γ_w", "m/s²")}


def format_observers(result: dict) -> str:
    n = result["aircraft_count"]
    lines = [f"scenario      {result['scenario']}  ({n} aircraft, {result['duration_s']:g} s simulated)",
             "errors        summed over the aircraft (paper 001 Fig. 10): Γ_x = Σ|p̂−p|, Γ_v = Σ|v̂−v|, Γ_w = Σ|ŵ−w|",
             f"bounds        {', '.join(f'{ERROR_NAMES[k][0]} < {v:.4g} {ERROR_NAMES[k][1]}' for k, v in result['bounds'].items())} "
             f"({SETTLED_FRACTION:.0%} of Γ_w(0) and of the peaks of Γ_x, Γ_v)",
             f"columns       below from: stays below the bound from then to the end; first settled: first time it stays "
             f"below for {HOLD_S:g} s, peak after: the largest value from then on; steady: mean over the last "
             f"{result['steady_window_s']:g} s",
             "",
             *render(OBSERVER_COLUMNS, [(kind, name, e) for kind, summary in result["summary"].items() for name, e in summary.items()])]
    return "\n".join(lines)


def _settled(value, spec: str) -> str:
    return "never" if value is None else format(value, spec)


OBSERVER_COLUMNS = (
    Column("observer", lambda r: OBSERVER_LABELS.get(r[0], r[0]), width=18, left=True),
    Column("error", lambda r: ERROR_NAMES[r[1]][0], width=7, left=True),
    Column("bound", lambda r: f"{r[2]['bound']:.3g} {ERROR_NAMES[r[1]][1]}", width=10),
    Column("below from s", lambda r: _settled(r[2]["below_bound_after_s"], ".2f"), width=14),
    Column("first settled s", lambda r: _settled(r[2]["first_settled_s"], ".2f"), width=17),
    Column("peak after", lambda r: _settled(r[2]["peak_after_first_settled"], ".4g"), width=12),
    Column("steady", lambda r: r[2]["steady_mean"], ".4g", 10),
    Column("peak", lambda r: r[2]["peak"], ".4g", 10),
)


def to_jsonable(result: dict, with_series: bool = False) -> dict:
    out = {k: v for k, v in result.items() if k != "series"}
    if with_series:
        out["series"] = {k: {"t_s": s.t_s.tolist(), "position_m": s.position_m.tolist(), "velocity_mps": s.velocity_mps.tolist(),
                             "disturbance_mps2": s.disturbance_mps2.tolist()} for k, s in result["series"].items()}
    return out
