"""Second-order wave filter of chapter 5 (eq. 54-55), integrated exactly.

    y(s) = h(s) w(s)                                          (eq. 54)
    h(s) = 0.4198 s / (s^2 + 0.3638 s + 0.3675)               (eq. 55, text)
    h(s) = 0.4198   / (s^2 + 0.3638 s + 0.3675)               (listing, "Transfer Fcn3")

i.e. ``h(s) = b s^m / (s^2 + a1 s + a0)`` with ``b = Kw = 0.4198``,
``a1 = 2 zeta w0 = 0.3638``, ``a0 = w0^2 = 0.3675`` (w0 = 0.606 rad/s, zeta = 0.300) and
``m = 1`` (``numerator = "s"``, default) or ``m = 0`` (``numerator = "constant"``).
The driving noise ``w`` is the listing's band-limited white noise (Cov 1e-5, Ts 0.5).

State space (controllable canonical form)::

    x1' = x2,   x2' = -a0 x1 - a1 x2 + u,   y = b x2 ("s")  or  y = b x1 ("constant")

Because the input is piecewise constant on the noise clock, the solution is exact
(ZOH discretisation via ``expm`` of the augmented matrix ``[[A, B], [0, 0]]``).
The filter keeps the state at the last noise-sample boundary and computes the output
at any time ``t`` as ``x(t) = Phi(tau) x_k + Gamma(tau) u_k`` with
``tau = t - t_k``; boundary states are only ever propagated by whole samples
``Phi(Ts)``. The realisation at a given time is therefore the same whatever the host
step (up to the rounding of ``tau``).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from .noise import BandLimitedWhiteNoise, sample_index

#: Paper numbers (eq. 55 / listing "Transfer Fcn3").
PAPER_GAIN = 0.4198
PAPER_DAMPING_COEFFICIENT = 0.3638   # s^1 coefficient of the denominator (2 zeta w0)
PAPER_STIFFNESS_COEFFICIENT = 0.3675  # s^0 coefficient of the denominator (w0^2)
#: Listing "Band-Limited White Noise1".
PAPER_NOISE_COVARIANCE = 1e-5
PAPER_SAMPLE_TIME = 0.5
PAPER_SEED = 23341

NUMERATORS = ("s", "constant")
#: A time within this fraction of Ts after a noise boundary is taken as on it
#: (the same tolerance as the noise clock: hosts that accumulate time drift).
BOUNDARY_EPS = 1e-6


#: ITTC spectrum ``B = ITTC_B / H13^2`` (waves.py, section 2.3.3): its peak is at
#: ``w0^4 = 4 B / 5``, so ``H13 = sqrt(0.8 ITTC_B) / w0^2``.
ITTC_B = 3.11


def ittc_peak_h13(w0: float) -> float:
    """The H13 [m] whose ITTC spectrum peaks at ``w0`` [rad/s]."""
    return math.sqrt(0.8 * ITTC_B) / w0 ** 2


def sea_state_coefficients(h13: float, gain: float, a1: float, a0: float) -> tuple[float, float, float]:
    """``(Kw, a1, a0)`` of the filter at significant wave height ``h13`` (module docstring):
    the given ``(gain, a1, a0)`` hold at ``ittc_peak_h13(sqrt(a0))``; ``w0 ~ H13^(-1/2)``,
    ``Kw ~ H13^(3/4)``, damping ratio kept. ``h13 = 0`` (sea state 0): ``Kw = 0`` (no waves)
    with the reference dynamics."""
    w_ref = math.sqrt(a0)
    zeta = a1 / (2.0 * w_ref)
    h_ref = ittc_peak_h13(w_ref)
    if h13 <= 0.0:
        return 0.0, a1, a0
    w0 = w_ref * math.sqrt(h_ref / h13)
    return gain * (h13 / h_ref) ** 0.75, 2.0 * zeta * w0, w0 * w0


def continuous_variance(intensity: float, gain: float, a1: float, a0: float,
                        numerator: str = "s") -> float:
    """Stationary output variance for continuous white noise of two-sided intensity q.

    ``b s / (s^2 + a1 s + a0)``: ``q b^2 / (2 a1)``;
    ``b / (s^2 + a1 s + a0)``:   ``q b^2 / (2 a1 a0)``.
    (Simulink's "noise power" Cov is this q.)
    """
    if numerator == "s":
        return intensity * gain ** 2 / (2.0 * a1)
    if numerator == "constant":
        return intensity * gain ** 2 / (2.0 * a1 * a0)
    raise ValueError(f"numerator must be one of {NUMERATORS}, got {numerator!r}")


def state_space(gain: float, a1: float, a0: float, numerator: str = "s"):
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([0.0, 1.0])
    if numerator == "s":
        C = np.array([0.0, gain])
    elif numerator == "constant":
        C = np.array([gain, 0.0])
    else:
        raise ValueError(f"numerator must be one of {NUMERATORS}, got {numerator!r}")
    return A, B, C


def zoh(A: np.ndarray, B: np.ndarray, tau: float):
    """Exact ZOH transition (Phi, Gamma) over ``tau`` from the augmented matrix."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = B
    E = expm(M * tau)
    return E[:n, :n].copy(), E[:n, n].copy()


#: ``zoh()`` of the filter with coefficients (a1, a0) over tau, Gamma as two floats: shared by
#: every filter of the process (a run on a k h grid needs a handful; a sweep or a benchmark
#: runs many). Each expm solves with LAPACK, which wakes scipy's OpenBLAS worker thread, and
#: that thread then spins for ~0.07 s of CPU (measured on the 2-core machine, scipy 1.17.1: with
#: a filter's own cache it cost 0.04-0.05 s per course_change run, 1-4 us per 0.1 s step of a
#: 1000-3000 s run, in process CPU time).
_TRANSITIONS: dict[tuple[float, float, float], tuple[np.ndarray, tuple[float, float]]] = {}
_TRANSITIONS_LIMIT = 4096


def _shared_transition(a1: float, a0: float, tau: float) -> tuple[np.ndarray, tuple[float, float]]:
    key = (a1, a0, tau)
    hit = _TRANSITIONS.get(key)
    if hit is None:
        if len(_TRANSITIONS) >= _TRANSITIONS_LIMIT:
            _TRANSITIONS.clear()
        A, B, _ = state_space(1.0, a1, a0)  # A and B do not depend on the gain or the numerator
        Phi, Gamma = zoh(A, B, tau)
        Phi.flags.writeable = False  # shared: never changed in place
        hit = _TRANSITIONS[key] = Phi, tuple(Gamma.tolist())
    return hit


def discrete_variance(covariance: float, sample_time: float, gain: float, a1: float,
                      a0: float, numerator: str = "s", time_averaged: bool = False,
                      n_quad: int = 16) -> float:
    """Exact stationary output variance for the ZOH-sampled (band-limited) noise.

    The boundary states obey ``x_{k+1} = Phi x_k + Gamma u_k`` with
    ``var(u_k) = covariance / sample_time``; ``P`` solves the discrete Lyapunov
    equation ``P = Phi P Phi^T + Gamma Gamma^T var(u)``. At the sample instants the
    output variance is ``C P C^T`` (what a run sampled at the noise boundaries should
    match). With ``time_averaged=True`` it is averaged over the position ``tau`` in
    the sample interval (Gauss-Legendre, ``n_quad`` nodes): what a run sampled at
    times unrelated to the noise clock should match.
    """
    A, B, C = state_space(gain, a1, a0, numerator)
    Phi, Gam = zoh(A, B, sample_time)
    qu = covariance / sample_time
    P = solve_discrete_lyapunov(Phi, np.outer(Gam, Gam) * qu)
    if not time_averaged:
        return float(C @ P @ C)
    nodes, weights = np.polynomial.legendre.leggauss(n_quad)
    total = 0.0
    for xi, wi in zip(nodes, weights):
        tau = 0.5 * sample_time * (xi + 1.0)
        Ph, Ga = zoh(A, B, tau)
        Pt = Ph @ P @ Ph.T + np.outer(Ga, Ga) * qu
        total += 0.5 * wi * float(C @ Pt @ C)
    return total


class WaveFilter:
    """``h(s)`` driven by :class:`BandLimitedWhiteNoise`, exact for the held input."""

    _CACHE_LIMIT = 512

    def __init__(self, gain: float = PAPER_GAIN,
                 damping_coefficient: float = PAPER_DAMPING_COEFFICIENT,
                 stiffness_coefficient: float = PAPER_STIFFNESS_COEFFICIENT,
                 numerator: str = "s",
                 noise_covariance: float = PAPER_NOISE_COVARIANCE,
                 sample_time: float = PAPER_SAMPLE_TIME,
                 seed: int = PAPER_SEED, t0: float = 0.0):
        self.gain = float(gain)
        self.a1 = float(damping_coefficient)
        self.a0 = float(stiffness_coefficient)
        self.numerator = numerator
        self.A, self.B, self.C = state_space(self.gain, self.a1, self.a0, numerator)
        self.noise = BandLimitedWhiteNoise(noise_covariance, sample_time, seed, t0)
        self.sample_time = self.noise.sample_time
        self._by_tau: dict[float, tuple[np.ndarray, tuple[float, float]]] = {}
        self._set_coefficients(self.gain, self.a1, self.a0)
        self.reset(t0)

    # -- helpers ------------------------------------------------------------------
    def _set_coefficients(self, gain: float, a1: float, a0: float) -> None:
        self.gain, self.a1, self.a0 = float(gain), float(a1), float(a0)
        self.A, self.B, self.C = state_space(self.gain, self.a1, self.a0, self.numerator)
        self._by_tau.clear()
        self.Phi_Ts, self.Gamma_Ts = _shared_transition(self.a1, self.a0, self.sample_time)
        self._c = tuple(self.C.tolist())

    def _transition(self, tau: float):
        """(Phi, Gamma) over ``tau`` rounded to 12 decimals, Gamma as two floats; memoised by
        tau itself too (round() is a third of a step's cost, and a run on a k h grid meets a
        few dozen distinct tau: 41 in 3000 s at 0.1 s)."""
        hit = self._by_tau.get(tau)
        if hit is None:
            hit = _shared_transition(self.a1, self.a0, round(tau, 12))
            if len(self._by_tau) >= self._CACHE_LIMIT:
                self._by_tau.clear()
            self._by_tau[tau] = hit
        return hit

    @staticmethod
    def _propagate(Phi: np.ndarray, Gamma: tuple, x: np.ndarray, u: float) -> tuple[float, float]:
        """``Phi x + Gamma u`` as two floats: ``Phi x`` by numpy's matrix-vector product (the
        BLAS dgemv of ``Phi @ x``, 3x faster through ``ndarray.dot``; kept because it rounds
        otherwise than the plain sum of products: numpy 2.4.6 with OpenBLAS 0.3.31's Haswell
        kernel gives fma(p00, x0, p01 x1), different in 20 % of random cases), the input term
        per component, which is what numpy's elementwise ``Gamma * u`` and ``+`` compute.
        tests/models/test_wave_filter.py checks the bits against the numpy expression."""
        m0, m1 = Phi.dot(x).tolist()
        return m0 + Gamma[0] * u, m1 + Gamma[1] * u

    def _set_output(self, state: tuple) -> float:
        """y = C x (eq. 54) at the state ``state``; ``0.0 +`` gives the sign of a zero output
        that numpy's dot product ``C @ x`` gives (it sums from +0.0)."""
        self.state_now = state
        c0, c1 = self._c
        self.output = 0.0 + c0 * state[0] + c1 * state[1]
        return self.output

    def reset(self, t0: float = 0.0) -> None:
        """Zero state at ``t0`` (Simulink's transfer functions start at rest)."""
        self.noise.reset(t0)
        self.x_k = np.zeros(2)     # state at the start of noise sample k
        self.output = 0.0
        self.state_now = (0.0, 0.0)  # state at the latest output_at time
        self._anchor = None        # (time, state) of a retune inside noise sample k

    def retune(self, t: float, gain: float, damping_coefficient: float, stiffness_coefficient: float) -> None:
        """New coefficients from time ``t`` on (the end of the last step): the state at ``t``
        (computed with the old ones) and the noise stream are kept; nothing is re-drawn."""
        self.output_at(t)
        self._set_coefficients(gain, damping_coefficient, stiffness_coefficient)
        self._anchor = (float(t), np.array(self.state_now))
        self._set_output(self.state_now)

    def continuous_variance(self) -> float:
        return continuous_variance(self.noise.covariance, self.gain, self.a1, self.a0,
                                   self.numerator)

    def discrete_variance(self, time_averaged: bool = False) -> float:
        return discrete_variance(self.noise.covariance, self.sample_time, self.gain,
                                 self.a1, self.a0, self.numerator, time_averaged)

    # -- evaluation ---------------------------------------------------------------
    def output_at(self, t: float) -> float:
        """Output at time ``t`` (must not be earlier than the current noise sample)."""
        noise = self.noise
        k_target = sample_index(t, noise.t0, noise.sample_time)  # noise.index_at(t)
        if k_target < noise.k:
            raise ValueError(f"time {t} is before the current noise sample "
                             f"(k = {noise.k}); restore a saved state instead")
        x = self.x_k
        if self._anchor is not None:  # retuned inside sample k: propagate from the retune
            t_a, x_a = self._anchor
            if k_target == noise.k:
                if t - t_a > BOUNDARY_EPS * self.sample_time:
                    return self._set_output(self._propagate(*self._transition(t - t_a), x_a, noise.value))
                return self._set_output(tuple(x_a.tolist()))
            x = np.array(self._propagate(*self._transition(noise.sample_start(noise.k + 1) - t_a), x_a,
                                         noise.value))
            noise.step()
            self._anchor = None
        Phi, Gam = self.Phi_Ts, self.Gamma_Ts
        while noise.k < k_target:
            x = np.array(self._propagate(Phi, Gam, x, noise.value))   # whole sample with u_k held
            noise.step()
        self.x_k = x
        tau = t - noise.sample_start()
        if tau <= BOUNDARY_EPS * self.sample_time:
            return self._set_output(tuple(x.tolist()))
        return self._set_output(self._propagate(*self._transition(tau), x, noise.value))

    # -- state --------------------------------------------------------------------
    def get_state(self) -> dict:
        return {"x_k": [float(v) for v in self.x_k], "output": self.output,
                "state_now": [float(v) for v in self.state_now],
                "noise": self.noise.get_state(),
                "coefficients": [self.gain, self.a1, self.a0],
                "anchor": None if self._anchor is None else [self._anchor[0], [float(v) for v in self._anchor[1]]]}

    def set_state(self, state: dict) -> None:
        coefficients = state.get("coefficients")
        if coefficients is not None and tuple(coefficients) != (self.gain, self.a1, self.a0):
            self._set_coefficients(*coefficients)
        self.x_k = np.array(state["x_k"], dtype=float)
        self.output = float(state["output"])
        self.state_now = tuple(float(v) for v in state["state_now"])
        self.noise.set_state(state["noise"])
        anchor = state.get("anchor")
        self._anchor = None if anchor is None else (float(anchor[0]), np.array(anchor[1], dtype=float))

