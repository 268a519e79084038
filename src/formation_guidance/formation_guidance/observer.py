"""Finite-time disturbance observer with a fuzzy-wavelet neural network (paper 001 §3.1).

Plant (paper 001 eq. 3-4), one aircraft, ENU world frame, SI units:

    p' = v
    v' = a + w,        a = B u − E   the known acceleration (m/s²): commanded forces over mass,
                                     minus the modelled drag and gravity
                       w             the unknown acceleration (m/s²): disturbance d plus model error

The observer measures the position p only and estimates p̂, v̂ and ŵ (eq. 20):

    p̂' = v̂ − κ₁ tanh^ξ₁(p̃)
    v̂' = a + ŵ − κ₂ tanh^ξ₂(p̃),       p̃ = p̂ − p,   ŵ = Ψ̂ᵀ ϑ(y)

with the network weights adapted by (eq. 19)

    Ψ̂' = −υ ϑ(y) tanh^ξ₁(p̃)ᵀ − η ‖tanh^ξ₁(p̃)‖ Ψ̂.

Interpretations of the OCR text (the symbols lost are minus signs, norms and sums):

* Measurement, eq. 20: the corrections are driven by the position error p̃ alone, so the observer
  takes the measured position and estimates the velocity; Theorem 2's ξ₂ = 2ξ₁ − 1 and the matrix
  A below belong to this second-order structure. (A velocity-only observer would be first order.)

* Signs, eq. 19-20: the corrections enter with a minus sign. Only then is the matrix of the
  error dynamics, A = [[−κ₁ξ₁ I, ξ₁ I], [−κ₂ I, 0]], Hurwitz with the characteristic polynomial
  the proof of Theorem 2 states, λ² + κ₁ξ₁ λ + κ₂ξ₁; the weight law descends the gradient of the
  position error (a too-large ŵ drives p̃ positive, which must lower ŵ).
* Leakage, eq. 19: the second term is an e-modification, η ‖tanh^ξ₁(p̃)‖ Ψ̂; the proof bounds it
  with a factor ‖H‖ times ‖Ψ̃‖², which needs the norm of the error signal.
* tanh^ξ(x), eq. 19-20 and Lemma 2: the signed power sign(x)|tanh x|^ξ, element by element. A
  plain power of a negative number with a fractional exponent is not real. Near zero it is the
  finite-time term sign(x)|x|^ξ; far from zero it saturates at ±1, so κ₁ is the largest velocity
  correction (m/s) and κ₂ the largest acceleration correction (m/s²). p̃ enters tanh in metres.
* Network input y, eq. 18-20: the paper feeds y = [p̂, v̂]. Position grows without bound along a
  flight, so Gaussian memberships over it would each fire once on the way; the unknown part
  (drag-model error, wind) depends on the velocity, so the input here is y = v̂ (m/s).
* What is estimated: the paper lumps −E into w (eq. 17); here the modelled E is part of the known
  acceleration a, so w is what the model does not know, d plus the error of the E model.
* Theorem 2's constraints: κ₁, κ₂ > 0, 0.5 < ξ₁ < 1 and ξ₂ = 2ξ₁ − 1 (ξ₂ is derived, so it always
  holds); υ, η > 0 ("sufficiently large" in the proof, so that Ξ is positive definite). Lemma 2's
  0 < κ₂ < κ₁ < 1 concerns the constants of the Lyapunov inequality, not the observer gains.
* Discretisation: one step per call from the measurement at t_k, with the right-hand sides of
  eq. 19-20 held over [t_k, t_k + dt] (the way a guidance loop at a fixed rate runs). The
  double integrator p̂, v̂ is integrated exactly under that hold (p̂ gains ½dt² v̂'), so a known
  acceleration, a turn's say, leaves no discretisation residue for ŵ to absorb; the weights take an
  Euler step.

Errors, as the paper names them in Fig. 10 (one aircraft; the swarm figures sum over aircraft):
Γ_x = ‖p̂ − p‖ position estimation error, Γ_v = ‖v̂ − v‖ velocity estimation error,
Γ_w = ‖ŵ − w‖ disturbance (unknown acceleration) estimation error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

AXES = 3


def tanh_power(x: np.ndarray, exponent: float) -> np.ndarray:
    """tanh^ξ(x) of eq. 19-20: sign(x)|tanh x|^ξ, element by element."""
    return tanh_powers(x, exponent)[0]


def tanh_powers(x: np.ndarray, *exponents: float) -> tuple[np.ndarray, ...]:
    """tanh^ξ(x) for each ξ of `exponents`, with sign(x) and |tanh x| worked out once."""
    sign, magnitude = np.sign(x), np.abs(np.tanh(x))
    return tuple(sign * magnitude ** exponent for exponent in exponents)


def mexican_hat(z: np.ndarray) -> np.ndarray:
    """The mother wavelet of eq. 14, G(z) = (1 − z²) exp(−z²/2), of the dilated input z = (x − c)/s.

    Eq. 14 carries the L²-normalisation 1/√|s|. With dilations in physical units it only rescales
    the learning rate υ by 1/|s|, so it is folded into υ and the basis stays dimensionless.
    """
    z2 = z * z
    return (1.0 - z2) * np.exp(-0.5 * z2)


def _grid(lower, upper, rules_per_input: int) -> tuple[np.ndarray, np.ndarray]:
    """Centres on a regular grid over the box [lower, upper] and widths equal to the spacing."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    if lower.shape != upper.shape or lower.ndim != 1 or not np.all(upper > lower):
        raise ValueError("lower and upper must be vectors of one length with upper > lower")
    if rules_per_input < 2:
        raise ValueError(f"rules_per_input must be at least 2, got {rules_per_input}")
    axes = [np.linspace(lo, hi, rules_per_input) for lo, hi in zip(lower, upper)]
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, lower.size)
    spacing = (upper - lower) / (rules_per_input - 1)
    return centres, np.tile(spacing, (centres.shape[0], 1))


class AdaptiveBasisNetwork:
    """A linear-in-the-weights approximator ŵ = Ψ̂ᵀ ϑ(y), one output per axis, with eq. 19's weights.

    Subclasses give the basis ϑ(y); the weights Ψ̂ (basis size × 3) start at zero.
    """

    def __init__(self, basis_size: int):
        self.weights = np.zeros((basis_size, AXES))

    def basis(self, inputs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def output(self, inputs: np.ndarray) -> np.ndarray:
        """ŵ = Ψ̂ᵀ ϑ(y) (eq. 18), one value per axis."""
        return self.weights.T @ self.basis(inputs)

    def adapt(self, basis: np.ndarray, error_signal: np.ndarray, learning_rate: float, leakage: float,
              dt: float) -> None:
        """One Euler step of eq. 19, Ψ̂' = −υ ϑ(y) sᵀ − η ‖s‖ Ψ̂, with the basis values ϑ(y) and the
        error signal s = tanh^ξ₁(p̃)."""
        rate = (-learning_rate * (basis[:, None] * error_signal)  # ϑ sᵀ, as np.outer forms it, without its wrapper
                - leakage * np.linalg.norm(error_signal) * self.weights)
        self.weights = self.weights + dt * rate


class FuzzyWaveletNetwork(AdaptiveBasisNetwork):
    """Fuzzy-wavelet neural network (paper 001 eq. 10-14), m rules over n inputs.

    Rule i fires with the Gaussian membership product μ_i(y) = Π_j exp(−(y_j − b_ij)²/σ_ij²)
    (eq. 12-13); its consequent is a wavelet layer ψ_i = Σ_j Ψ_ij G((y_j − c_ij)/s_ij) (eq. 11,
    the sum of Abiyev and Kaynak's FWNN, the paper's ref. [22]: Ψ_ij links rule i to input j);
    the output is the firing-weighted mean Σ_i μ_i ψ_i / Σ_i μ_i (eq. 10). So the basis has m·n
    entries ϑ_ij = μ̄_i G_ij with the normalised firing strengths μ̄_i = μ_i / Σ_k μ_k.
    """

    def __init__(self, centres, widths, translations=None, dilations=None):
        """centres b and widths σ of the memberships; translations c and dilations s of the
        wavelets, each (m, n) in the input's units; c defaults to b and s to σ."""
        self.centres = np.asarray(centres, float)
        self.widths = np.asarray(widths, float)
        self.translations = self.centres if translations is None else np.asarray(translations, float)
        self.dilations = self.widths if dilations is None else np.asarray(dilations, float)
        for name in ("widths", "translations", "dilations"):
            if getattr(self, name).shape != self.centres.shape:
                raise ValueError(f"{name} must have the shape of centres, {self.centres.shape}")
        for name in ("widths", "dilations"):
            if not np.all(getattr(self, name) > 0.0):
                raise ValueError(f"{name} must all be positive")
        super().__init__(self.centres.size)

    @classmethod
    def on_grid(cls, lower, upper, rules_per_input: int = 3) -> FuzzyWaveletNetwork:
        """Rules on a regular grid over the input box, widths and dilations equal to the spacing."""
        centres, widths = _grid(lower, upper, rules_per_input)
        return cls(centres, widths)

    def firing_strengths(self, inputs: np.ndarray) -> np.ndarray:
        """Normalised firing strengths μ̄_i (eq. 10, 12-13), summing to one for every input.

        Computed from log μ_i so that an input far from every centre still gets the nearest rules
        rather than 0/0.
        """
        return self._normalised_firing((inputs - self.centres) / self.widths)

    @staticmethod
    def _normalised_firing(scaled_inputs: np.ndarray) -> np.ndarray:
        """μ̄_i from the inputs' offsets from the centres in widths, (y_j − b_ij)/σ_ij."""
        log_memberships = -(scaled_inputs ** 2).sum(axis=1)
        strengths = np.exp(log_memberships - log_memberships.max())
        return strengths / strengths.sum()

    def wavelets(self, inputs: np.ndarray) -> np.ndarray:
        """G((y_j − c_ij)/s_ij) of every rule i and input j, shape (m, n) (eq. 14)."""
        return mexican_hat((inputs - self.translations) / self.dilations)

    def basis(self, inputs: np.ndarray) -> np.ndarray:
        scaled = (inputs - self.centres) / self.widths
        # with the default wavelets (c = b, s = σ) their dilated inputs are these very offsets
        shared = self.translations is self.centres and self.dilations is self.widths
        wavelets = mexican_hat(scaled) if shared else self.wavelets(inputs)
        return (self._normalised_firing(scaled)[:, None] * wavelets).ravel()


class RadialBasisNetwork(AdaptiveBasisNetwork):
    """The plain network of the FTNBO baseline: Gaussian radial basis functions, no fuzzy
    normalisation and no wavelet layer, ϑ_i(y) = exp(−Σ_j (y_j − b_ij)²/σ_ij²), m entries."""

    def __init__(self, centres, widths):
        self.centres = np.asarray(centres, float)
        self.widths = np.asarray(widths, float)
        if self.widths.shape != self.centres.shape:
            raise ValueError(f"widths must have the shape of centres, {self.centres.shape}")
        if not np.all(self.widths > 0.0):
            raise ValueError("widths must all be positive")
        super().__init__(self.centres.shape[0])

    @classmethod
    def on_grid(cls, lower, upper, rules_per_input: int = 3) -> RadialBasisNetwork:
        """Centres on a regular grid over the input box, widths equal to the spacing."""
        return cls(*_grid(lower, upper, rules_per_input))

    def basis(self, inputs: np.ndarray) -> np.ndarray:
        return np.exp(-np.sum(((inputs - self.centres) / self.widths) ** 2, axis=1))


@dataclass(frozen=True)
class ObserverGains:
    """Gains of eq. 19-20, checked against the constraints of Theorem 2.

    position_gain_mps        κ₁ > 0, largest velocity correction of p̂' (m/s)
    velocity_gain_mps2       κ₂ > 0, largest acceleration correction of v̂' (m/s²)
    exponent                 ξ₁ in (0.5, 1); ξ₂ = 2ξ₁ − 1 follows (`velocity_exponent`)
    learning_rate            υ > 0 of the weight law
    leakage_per_s            η > 0, the e-modification of the weight law (1/s)

    Tuning: υ‖ϑ(y)‖² (m/s³) is the adaptation gain. For ξ₁ → 1 the error loop is
    s³ + κ₁s² + κ₂s + υ‖ϑ‖², stable for υ‖ϑ‖² < κ₁κ₂; the residual the network leaves is about
    κ₂ tanh^ξ₂(p̃), so a small κ₂ against υ‖ϑ‖² tracks a changing disturbance more closely. Start
    v̂ from a measured velocity: an initial velocity error makes ŵ peak (about 4 m/s² per m/s of
    error with the gains of the tests).
    """

    position_gain_mps: float
    velocity_gain_mps2: float
    exponent: float
    learning_rate: float
    leakage_per_s: float

    def __post_init__(self):
        for name in ("position_gain_mps", "velocity_gain_mps2", "learning_rate", "leakage_per_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite (Theorem 2), got {value}")
        if not 0.5 < self.exponent < 1.0:
            raise ValueError(f"exponent ξ₁ must lie in (0.5, 1) (Theorem 2), got {self.exponent}")

    @property
    def velocity_exponent(self) -> float:
        """ξ₂ = 2ξ₁ − 1 (Theorem 2)."""
        return 2.0 * self.exponent - 1.0


@dataclass(frozen=True)
class ObserverEstimate:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    disturbance_mps2: np.ndarray


@dataclass(frozen=True)
class ObserverErrors:
    """Γ_x (m), Γ_v (m/s), Γ_w (m/s²) of Fig. 10 for one aircraft: Euclidean norms."""

    position_m: float
    velocity_mps: float
    disturbance_mps2: float


def _vector(name: str, value) -> np.ndarray:
    vector = np.asarray(value, float)
    if vector.shape != (AXES,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return vector


class _FiniteTimeObserver:
    """Eq. 19-20 for one aircraft around a network of the subclass's `network_class`."""

    network_class: type[AdaptiveBasisNetwork]

    def __init__(self, gains: ObserverGains, network: AdaptiveBasisNetwork, position_m, velocity_mps):
        """Starts from the estimates p̂(0) = position_m, v̂(0) = velocity_mps and the network's weights."""
        if not isinstance(network, self.network_class):
            raise TypeError(f"{type(self).__name__} needs a {self.network_class.__name__}, "
                            f"got {type(network).__name__}")
        self.gains = gains
        self.network = network
        self._position_m = _vector("position_m", position_m)
        self._velocity_mps = _vector("velocity_mps", velocity_mps)
        self._current: tuple[tuple, np.ndarray, ObserverEstimate] | None = None

    @property
    def estimate(self) -> ObserverEstimate:
        """p̂, v̂ and ŵ = Ψ̂ᵀ ϑ(v̂) now, as read-only copies."""
        return self._basis_and_estimate()[1]

    def _basis_and_estimate(self) -> tuple[np.ndarray, ObserverEstimate]:
        """ϑ(v̂) and the estimate, worked out once per state: the guidance, the diagnostics and
        the next step all read them. The state's arrays are replaced, never changed in place, so
        the same arrays mean the same values."""
        state = (self._position_m, self._velocity_mps, self.network.weights)
        current = self._current
        if current is None or current[0][0] is not state[0] or current[0][1] is not state[1] or current[0][2] is not state[2]:
            basis = self.network.basis(self._velocity_mps)
            values = (self._position_m.copy(), self._velocity_mps.copy(), self.network.weights.T @ basis)  # output(v̂), eq. 18
            for array in (basis, *values):
                array.flags.writeable = False
            self._current = (state, basis, ObserverEstimate(*values))
        return self._current[1], self._current[2]

    def step(self, position_m, known_acceleration_mps2, dt: float) -> ObserverEstimate:
        """Advance by dt from the position measured at t_k and the known acceleration B u − E
        (m/s²) held over [t_k, t_k + dt]; returns the estimates at t_k + dt. A non-finite or
        misshapen argument raises ValueError and leaves the observer as it was."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt}")
        position_error = self._position_m - _vector("position_m", position_m)
        known_acceleration = _vector("known_acceleration_mps2", known_acceleration_mps2)
        g = self.gains
        error_signal, velocity_signal = tanh_powers(position_error, g.exponent, g.velocity_exponent)
        basis, estimate = self._basis_and_estimate()
        acceleration = (known_acceleration + estimate.disturbance_mps2
                        - g.velocity_gain_mps2 * velocity_signal)
        self._position_m = (self._position_m + dt * (self._velocity_mps - g.position_gain_mps * error_signal)
                            + 0.5 * dt * dt * acceleration)
        self._velocity_mps = self._velocity_mps + dt * acceleration
        self.network.adapt(basis, error_signal, g.learning_rate, g.leakage_per_s, dt)
        return self.estimate

    def estimation_errors(self, position_m, velocity_mps, disturbance_mps2) -> ObserverErrors:
        """Γ_x, Γ_v, Γ_w against the true state and unknown acceleration (known in simulation)."""
        estimate = self.estimate
        return ObserverErrors(
            float(np.linalg.norm(estimate.position_m - _vector("position_m", position_m))),
            float(np.linalg.norm(estimate.velocity_mps - _vector("velocity_mps", velocity_mps))),
            float(np.linalg.norm(estimate.disturbance_mps2 - _vector("disturbance_mps2", disturbance_mps2))))


class FiniteTimeDisturbanceObserver(_FiniteTimeObserver):
    """The paper's FTFWNBO: the finite-time observer of eq. 20 with a fuzzy-wavelet network."""

    network_class = FuzzyWaveletNetwork


class NeuralNetworkObserver(_FiniteTimeObserver):
    """The FTNBO baseline of Fig. 10: the same observer and weight law (eq. 19-20) with a plain
    Gaussian radial-basis network in place of the fuzzy-wavelet one."""

    network_class = RadialBasisNetwork
