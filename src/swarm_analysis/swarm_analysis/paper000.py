"""Paper 000's comparison metrics (Muslimov 2025, §3 and Table 1) as pure functions of sampled
arrays (ENU positions in m, courses from north clockwise in rad, times in s).

For a pair (i, i+1) over the manoeuvre window [t_0, T]:

    I_course = ∫ (|χ_i| + |χ_{i+1}|) dt                    (rad·s)
    I_path   = ∫ (|e_i| + |e_{i+1}|) dt                    (m·s)
    U        = (1/α_χ) ∫ (|χ_c^i − χ^i| + |χ_c^{i+1} − χ^{i+1}|) dt
    χ_sum    = max χ_i⁺ + max |χ_i⁻| + max χ_{i+1}⁺ + max |χ_{i+1}⁻|   (rad)

Interpretations:
- χ in I_course and χ_sum is the deviation of the course from the orbit's tangent course at the
  aircraft's position (the paper's "course angle", which on a circle only means something
  relative to the orbit; its χ_sum is "the maximum total angle of deviation from the initial
  course"). It is unwrapped in time from its value in [−π, π) at the window's start, so a full
  turn-around reaches ±2π instead of folding back to 0: "max |χ| ≥ π" is the turn-around test.
- e is the signed distance to the orbit, |q − c|_h − ρ.
- U: the OCR prints 1/(α α); read 1/α_χ, α_χ the rate of the course loop χ̇ = α_χ (χ_c − χ)
  (1/τ_χ for the first-order course hold of the kinematic model). χ_c − χ is wrapped into
  [−π, π). Units rad·s² (Table 1's header is garbled; it prints "rad/s").
- Integrals are trapezoidal over the samples given (pass the window's samples only).
- The window: t_0 the first sample at which either aircraft avoids, T the first sample after
  the last avoiding one at which both are back within tolerances of the orbit and its tangent
  course (`manoeuvre_window`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class Table1Row:
    """One row of paper 000's Table 1 (None where the paper gives no number)."""

    integral_course_rad_s: float
    integral_path_m_s: float
    control_effort: Optional[float]
    chi_sum_rad: float


PAPER_TABLE_1 = {
    "apffcm": Table1Row(62.38, 798.1, 43.76, 4.69),
    "standard_apf": Table1Row(107.42, 966.1, None, 7.76),
}
"""Paper 000, Table 1 (6-DOF Zagi models, d_o = 100 m, T_tresh = 5·10³), for printing beside ours."""


def _wrap(angles_rad) -> np.ndarray:
    return (np.asarray(angles_rad, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def orbit_tangent_course_rad(positions_m, centre_m, direction: int) -> np.ndarray:
    """Course of the orbit's tangent at each position's polar angle: φ − s·π/2, with φ the course
    from the centre to the position and s = `direction` (+1 counter-clockwise). Shape (n,)."""
    p = np.asarray(positions_m, dtype=float)
    radial = np.arctan2(p[..., 0] - centre_m[0], p[..., 1] - centre_m[1])
    return _wrap(radial - direction * math.pi / 2.0)


def course_deviation_rad(courses_rad, positions_m, centre_m, direction: int) -> np.ndarray:
    """χ − χ_tangent, unwrapped in time from [−π, π) at the first sample (module docstring)."""
    return np.unwrap(_wrap(np.asarray(courses_rad, dtype=float) - orbit_tangent_course_rad(positions_m, centre_m, direction)))


def path_error_m(positions_m, centre_m, radius_m: float) -> np.ndarray:
    """e = |q − c|_h − ρ (m), positive outside the orbit."""
    p = np.asarray(positions_m, dtype=float)
    return np.hypot(p[..., 0] - centre_m[0], p[..., 1] - centre_m[1]) - radius_m


def _pair_integral(times_s, a, b) -> float:
    return float(np.trapezoid(np.abs(a) + np.abs(b), times_s))


def integral_course(times_s, deviation_i_rad, deviation_next_rad) -> float:
    """I_course = ∫(|χ_i| + |χ_{i+1}|) dt (rad·s), χ the deviations of `course_deviation_rad`."""
    return _pair_integral(times_s, deviation_i_rad, deviation_next_rad)


def integral_path(times_s, error_i_m, error_next_m) -> float:
    """I_path = ∫(|e_i| + |e_{i+1}|) dt (m·s), e of `path_error_m`."""
    return _pair_integral(times_s, error_i_m, error_next_m)


def control_effort(times_s, course_cmd_i_rad, course_i_rad, course_cmd_next_rad, course_next_rad,
                   course_loop_rate_per_s: float) -> float:
    """U = (1/α_χ) ∫(|χ_c^i − χ^i| + |χ_c^{i+1} − χ^{i+1}|) dt, errors wrapped into [−π, π)."""
    if not course_loop_rate_per_s > 0.0:
        raise ValueError(f"course_loop_rate_per_s = {course_loop_rate_per_s}: expected α_χ > 0 (1/s)")
    error_i = _wrap(np.asarray(course_cmd_i_rad) - np.asarray(course_i_rad))
    error_next = _wrap(np.asarray(course_cmd_next_rad) - np.asarray(course_next_rad))
    return _pair_integral(times_s, error_i, error_next) / course_loop_rate_per_s


def one_sided_extent_rad(deviation_rad) -> float:
    """max χ⁺ + max |χ⁻| of one aircraft (each 0 when χ never has that sign)."""
    d = np.asarray(deviation_rad, dtype=float)
    return float(max(d.max(), 0.0) + max(-d.min(), 0.0))


def chi_sum(deviation_i_rad, deviation_next_rad) -> float:
    """χ_sum (rad): the one-sided extents of both aircraft added."""
    return one_sided_extent_rad(deviation_i_rad) + one_sided_extent_rad(deviation_next_rad)


def max_course_deviation_rad(deviation_rad) -> float:
    """max |χ| (rad); ≥ π means the aircraft turned round (flew against the orbit)."""
    return float(np.max(np.abs(deviation_rad)))


def separation_m(positions_i_m, positions_next_m) -> np.ndarray:
    """Horizontal distance between two aircraft at each sample (m)."""
    a, b = np.asarray(positions_i_m, dtype=float), np.asarray(positions_next_m, dtype=float)
    return np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])


def min_separation_m(positions_m) -> float:
    """Smallest horizontal distance between any two aircraft over the samples; positions (n, k, 3)."""
    p = np.asarray(positions_m, dtype=float)
    return min(float(separation_m(p[:, i], p[:, j]).min()) for i in range(p.shape[1]) for j in range(i + 1, p.shape[1]))


def settled_from(times_s, within) -> Optional[float]:
    """The first time from which `within` (bool samples) holds to the last sample; None if it
    does not hold at the last sample."""
    ok = np.asarray(within, dtype=bool)
    if ok.size == 0 or not ok[-1]:
        return None
    failing = np.nonzero(~ok)[0]
    return float(np.asarray(times_s)[0 if failing.size == 0 else failing[-1] + 1])


def time_to_reform_s(times_s, path_errors_m, phase_errors_rad, path_tolerance_m: float, phase_tolerance_rad: float,
                     start_s: float) -> Optional[float]:
    """How long after `start_s` every aircraft is, and stays, within `path_tolerance_m` of the
    orbit and `phase_tolerance_rad` of its target phase; arrays (n, k). None if never."""
    within = (np.abs(path_errors_m) <= path_tolerance_m).all(axis=1) & (np.abs(phase_errors_rad) <= phase_tolerance_rad).all(axis=1)
    settled = settled_from(times_s, within)
    return None if settled is None else max(settled, start_s) - start_s


def manoeuvre_window(times_s, avoiding, path_errors_m, deviations_rad, path_tolerance_m: float,
                     course_tolerance_rad: float) -> Optional[tuple[int, int]]:
    """Sample indices [k_0, k_T] of a pair's manoeuvre: k_0 the first sample at which either
    aircraft avoids (`avoiding` (n,) bool), k_T the first sample after the last avoiding one
    from which both stay within the tolerances of the orbit (`path_errors_m` (n, 2)) and of its
    tangent course (`deviations_rad` (n, 2), taken modulo 2π); the last sample if they never
    settle. None when the pair never avoided."""
    active = np.nonzero(np.asarray(avoiding, dtype=bool))[0]
    if active.size == 0:
        return None
    k0, k_last = int(active[0]), int(active[-1])
    back = (np.abs(path_errors_m) <= path_tolerance_m).all(axis=1) & (np.abs(_wrap(deviations_rad)) <= course_tolerance_rad).all(axis=1)
    back[: k_last + 1] = False
    settled = settled_from(np.arange(len(back)), back)
    return k0, len(back) - 1 if settled is None else int(settled)
