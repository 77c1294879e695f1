"""Spectral wave model of section 2.3.3 (eq. 26-36, table 2.1).

Spectra (one-sided, elevation, [m^2 s]):

* ITTC single-parameter: ``S(w) = A / w^5 * exp(-B / w^4)`` with ``A = 8.10e-3 g^2``
  and ``B = 3.11 / H13^2``. Closed forms used here: the cumulative energy
  ``F(w) = A/(4B) exp(-B/w^4)``, hence ``m0 = A/(4B)`` and
  ``4 sqrt(m0) = 1.0013 H13``.
* China coastal (eq. 32): ``S(w) = 0.74 / w^5 * exp(-g^2 / (V_T^2 w^2))`` with
  ``V_T`` the wind speed [m/s]. With ``C = g^2/V_T^2`` and ``u = C/w^2``:
  ``F(w) = 0.74/(2 C^2) (1 + u) e^{-u}``, ``m0 = 0.74 V_T^4 / (2 g^4)``.

Sea state (table 2.1) -> H13: the class *midpoint* of the table's H13 range
(class 0: 0 m; class 9, "8.33-more": **10.0 m**, a stated round value about 20 %
above the class's lower bound). An explicit H13 overrides the table.

Components (eq. 33-34): the spectrum is split into ``N`` bands of equal energy
``m0/N`` (band edges from the closed-form inverse of ``F``); each component has
amplitude ``sqrt(2 m0 / N)`` (so ``sum a_i^2 / 2 = m0``, eq. 31) and the frequency
of the band's **energy centroid** ``int w S dw / int S dw`` (closed form through the
regularised incomplete gamma function; the option ``"median"`` uses the frequency
that halves the band's energy instead). Phases are uniform on ``[0, 2 pi)`` from
``numpy.random.Generator(PCG64(seed))``.

Elevation at the ship (eq. 26/34 at x = 0):
``zeta(t) = sum a_i cos(theta_i(t))``, ``theta_i = w_e,i t + eps_i`` with the
encounter frequency ``w_e = w - w^2 U cos(gamma) / g`` (option; ``w_e = w`` reproduces
the text's fixed-point formula). ``gamma`` is the wave propagation direction
relative to the ship's heading: 0 = following seas, pi = head seas, pi/2 = waves
running from port to starboard.

Yaw moment (eq. 35). The OCR garbled the formula; it is read here as the standard
long-crested strip form it comes from, per component ``i`` with wave number
``k = w^2/g`` and draft ``d`` (the text's "T_w" is read as the draft, not the wave
period: ``1 - exp(-k d)`` is the depth attenuation over the draft)::

    a = rho g (1 - exp(-k d)) / k^2
    b = (k L / 2) cos(gamma)
    c = (k B / 2) sin(gamma)
    N_i = a k zeta_i [ B^2 sin(b) (c cos c - sin c)/c^2
                       - L^2 sin(c) (b cos b - sin b)/b^2 ] sin(w_e t + eps_i)

``(x cos x - sin x)/x^2`` is replaced by its series ``-x/3 + x^3/30 - x^5/840`` for
``|x| < 1e-3``, so ``N`` is finite (and zero) at ``gamma = 0`` and ``gamma = pi/2``.

Equivalent rudder (eq. 36): ``N_r = 2 k A_r V^2 delta`` so
``delta_eq = N / (2 k A_r V^2)``. The paper does not give ``k``; the default
``k = 0.375 rho L`` makes ``2 k A_r V^2`` equal to Clarke's rudder moment derivative
``|N_delta| = 1.5 A_r/L^2 * 0.5 rho L^3 V^2`` (the same ``N'_delta`` the Nomoto
constants of chapter 2 come from); see :func:`rudder_moment_derivative`.

Magnitudes (L 189 m, B 27.8 m, d 11 m, 17.5 kn, A_r 38 m^2, 50 ITTC components): the
std of the wave-moment equivalent rudder is 1.7 deg at sea state 3 / 5.3 deg at sea
state 4 / 37 deg at sea state 6 for gamma = 45 deg, and up to 7.7 / 23 / 69 deg near
beam seas (gamma = 100 deg; exactly 0 at 90 deg by fore-aft symmetry). These are
first-order moments at the wave (encounter) frequency, which the slow yaw dynamics
(Nomoto T ~ 39 s) filters strongly; add them *after* any rudder limiter in a plant.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import gamma as gamma_fn
from scipy.special import gammainc, lambertw

G = 9.81

#: Table 2.1: sea state class -> H13 range (m). Class 9's upper bound is open.
SEA_STATE_TABLE = {
    0: (0.00, 0.00),
    1: (0.00, 0.19),
    2: (0.19, 0.57),
    3: (0.57, 0.95),
    4: (0.95, 1.52),
    5: (1.52, 2.65),
    6: (2.65, 4.55),
    7: (4.55, 6.44),
    8: (6.44, 8.33),
    9: (8.33, math.inf),
}
#: Representative H13 for class 9 ("8.33-more"), a stated choice.
SEA_STATE_9_H13 = 10.0

SPECTRA = ("ittc", "china_coastal")
FREQUENCY_RULES = ("centroid", "median")


def significant_wave_height(sea_state: int, override: float | None = None) -> float:
    """H13 [m] for a sea state class (table 2.1, class midpoint), or ``override`` if >= 0."""
    if override is not None and override >= 0.0:
        return float(override)
    s = int(sea_state)
    if s not in SEA_STATE_TABLE:
        raise ValueError(f"sea state must be 0..9, got {sea_state!r}")
    lo, hi = SEA_STATE_TABLE[s]
    if s == 9:
        return SEA_STATE_9_H13
    return 0.5 * (lo + hi)


def sea_state_of(h13: float) -> int:
    """Sea state class of a given H13 (upper bounds inclusive of the lower class)."""
    if h13 <= 0.0:
        return 0
    for s in range(1, 9):
        if h13 <= SEA_STATE_TABLE[s][1]:
            return s
    return 9


# ----------------------------------------------------------------------------- spectra
def ittc_spectrum(w, h13: float, g: float = G):
    """ITTC single-parameter spectrum S(w) [m^2 s]."""
    w = np.asarray(w, dtype=float)
    A = 8.10e-3 * g ** 2
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        B = 3.11 / h13 ** 2 if h13 > 0 else math.inf
        s = A / w ** 5 * np.exp(-B / w ** 4)
    return np.where(w > 0, np.nan_to_num(s, nan=0.0), 0.0)


def china_coastal_spectrum(w, wind_speed: float, g: float = G):
    """China coastal spectrum (eq. 32) S(w) [m^2 s], ``wind_speed`` V_T in m/s."""
    w = np.asarray(w, dtype=float)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        C = g ** 2 / wind_speed ** 2 if wind_speed > 0 else math.inf
        s = 0.74 / w ** 5 * np.exp(-C / w ** 2)
    return np.where(w > 0, np.nan_to_num(s, nan=0.0), 0.0)


class _Spectrum:
    """Closed-form m0, cumulative F(w), its inverse and band first moments."""

    def __init__(self, kind: str, h13: float = 0.0, wind_speed: float = 0.0, g: float = G):
        if kind not in SPECTRA:
            raise ValueError(f"spectrum must be one of {SPECTRA}, got {kind!r}")
        self.kind, self.g = kind, g
        if kind == "ittc":
            self.A = 8.10e-3 * g ** 2
            self.B = 3.11 / h13 ** 2 if h13 > 0 else math.inf
            self.m0 = self.A / (4.0 * self.B) if h13 > 0 else 0.0
        else:
            self.A = 0.74
            self.C = g ** 2 / wind_speed ** 2 if wind_speed > 0 else math.inf
            self.m0 = self.A / (2.0 * self.C ** 2) if wind_speed > 0 else 0.0

    def density(self, w):
        if self.kind == "ittc":
            return ittc_spectrum(w, math.sqrt(3.11 / self.B) if self.m0 > 0 else 0.0, self.g)
        return china_coastal_spectrum(w, self.g / math.sqrt(self.C) if self.m0 > 0 else 0.0,
                                      self.g)

    # u is the substitution variable: ITTC u = B/w^4, China u = C/w^2 (u decreases with w)
    def _u(self, w: float) -> float:
        if w <= 0:
            return math.inf
        if math.isinf(w):
            return 0.0
        return self.B / w ** 4 if self.kind == "ittc" else self.C / w ** 2

    def _w(self, u: float) -> float:
        if u <= 0:
            return math.inf
        if math.isinf(u):
            return 0.0
        return (self.B / u) ** 0.25 if self.kind == "ittc" else math.sqrt(self.C / u)

    def cumulative(self, w: float) -> float:
        u = self._u(w)
        if self.kind == "ittc":
            return self.m0 * math.exp(-u)
        return self.m0 * (1.0 + u) * math.exp(-u)

    def inverse_cumulative(self, p: float) -> float:
        """Frequency where ``F(w) = p m0`` (0 < p < 1; p = 0 -> 0, p = 1 -> inf)."""
        if p <= 0:
            return 0.0
        if p >= 1:
            return math.inf
        if self.kind == "ittc":
            u = -math.log(p)
        else:  # (1 + u) e^-u = p  ->  u = -1 - W_{-1}(-p/e)
            u = float(-1.0 - lambertw(-p / math.e, -1).real)
        return self._w(u)

    def first_moment(self, w_lo: float, w_hi: float) -> float:
        """``int_{w_lo}^{w_hi} w S(w) dw`` in closed form."""
        u_hi, u_lo = self._u(w_lo), self._u(w_hi)  # u_lo <= u_hi
        if self.kind == "ittc":
            # (A/4) B^{-3/4} Gamma(3/4) [P(3/4, u_hi) - P(3/4, u_lo)]
            c, s = 0.25 * self.A * self.B ** -0.75 * gamma_fn(0.75), 0.75
        else:
            # A / (2 C^{3/2}) Gamma(3/2) [P(3/2, u_hi) - P(3/2, u_lo)]
            c, s = 0.5 * self.A * self.C ** -1.5 * gamma_fn(1.5), 1.5
        return c * (float(gammainc(s, u_hi)) - float(gammainc(s, u_lo)))


def spectrum_m0(kind: str, h13: float = 0.0, wind_speed: float = 0.0, g: float = G) -> float:
    """Zeroth moment (elevation variance) of the spectrum, closed form."""
    return _Spectrum(kind, h13, wind_speed, g).m0


def equal_energy_components(kind: str, n: int, h13: float = 0.0, wind_speed: float = 0.0,
                            rule: str = "centroid", g: float = G):
    """Eq. 33-34: ``(frequencies, amplitudes, band_edges)`` of ``n`` equal-energy bands.

    Each band holds ``m0/n``; amplitude ``sqrt(2 m0/n)``; frequency = band energy
    centroid (``rule="centroid"``) or the band's energy median (``"median"``).
    """
    if rule not in FREQUENCY_RULES:
        raise ValueError(f"rule must be one of {FREQUENCY_RULES}, got {rule!r}")
    n = int(n)
    if n < 1:
        raise ValueError(f"need at least one component, got {n}")
    sp = _Spectrum(kind, h13, wind_speed, g)
    edges = np.array([sp.inverse_cumulative(j / n) for j in range(n + 1)]) if sp.m0 > 0 \
        else np.zeros(n + 1)
    if sp.m0 <= 0:
        return np.ones(n), np.zeros(n), edges
    if rule == "centroid":
        band = sp.m0 / n
        w = np.array([sp.first_moment(edges[j], edges[j + 1]) / band for j in range(n)])
    else:
        w = np.array([sp.inverse_cumulative((j + 0.5) / n) for j in range(n)])
    a = np.full(n, math.sqrt(2.0 * sp.m0 / n))
    return w, a, edges


# ----------------------------------------------------------------------------- moment
def _f(x):
    """``(x cos x - sin x) / x^2`` with its series near 0 (odd, -> -x/3)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    exact = (xs * np.cos(xs) - np.sin(xs)) / xs ** 2
    series = -x / 3.0 + x ** 3 / 30.0 - x ** 5 / 840.0
    return np.where(small, series, exact)


def yaw_moment_amplitudes(w, amplitudes, gamma: float, length: float, breadth: float,
                          draft: float, rho: float = 1025.0, g: float = G):
    """Eq. 35 per component: ``N_i = M_i sin(theta_i)``; returns ``M_i`` [N m]."""
    w = np.asarray(w, dtype=float)
    k = w ** 2 / g
    a = rho * g * (1.0 - np.exp(-k * draft)) / k ** 2
    b = -0.5 * k * length * math.cos(gamma)  # eq. 35: b = -(k L / 2) cos(gamma)
    c = 0.5 * k * breadth * math.sin(gamma)
    bracket = breadth ** 2 * np.sin(b) * _f(c) - length ** 2 * np.sin(c) * _f(b)
    return a * k * np.asarray(amplitudes, dtype=float) * bracket


def encounter_frequency(w, ship_speed: float, gamma: float, g: float = G):
    """``w_e = w - w^2 U cos(gamma) / g`` (gamma = 0: following seas)."""
    w = np.asarray(w, dtype=float)
    return w - w ** 2 * ship_speed * math.cos(gamma) / g


def rudder_moment_derivative(rho: float, length: float, rudder_area: float,
                             speed: float) -> float:
    """Clarke: ``|N_delta| = 1.5 A_r / L^2 * 0.5 rho L^3 V^2`` [N m / rad] (= 2 k A_r V^2)."""
    return 1.5 * rudder_area / length ** 2 * 0.5 * rho * length ** 3 * speed ** 2


def default_rudder_constant(rho: float, length: float) -> float:
    """Eq. 36 constant ``k = 0.375 rho L`` (so that ``2 k A_r V^2 = |N_delta|``)."""
    return 0.375 * rho * length


def equivalent_rudder(moment, rudder_area: float, speed: float, k: float):
    """Eq. 36: ``delta_eq = N / (2 k A_r V^2)`` [rad]."""
    return np.asarray(moment) / (2.0 * k * rudder_area * speed ** 2)


class SpectralWaves:
    """Sum of ``N`` regular components: elevation and yaw moment at the ship.

    Phases are integrated: ``theta_i(t) = theta_i(t_ref) + w_e,i (t - t_ref)``, re-anchored
    only when the encounter frequencies change (a new heading or speed), so with
    constant inputs the result does not depend on the host step.
    """

    def __init__(self, spectrum: str = "ittc", h13: float = 1.0, wind_speed: float = 0.0,
                 n_components: int = 50, seed: int = 0, rule: str = "centroid",
                 encounter: bool = True, g: float = G):
        self.g = g
        self.encounter = encounter
        self.spectrum, self.n_components, self.rule = spectrum, int(n_components), rule
        self.w, self.amp, self.edges = equal_energy_components(
            spectrum, n_components, h13, wind_speed, rule, g)
        self.m0 = spectrum_m0(spectrum, h13, wind_speed, g)
        rng = np.random.Generator(np.random.PCG64(int(seed)))
        self.eps = rng.uniform(0.0, 2.0 * math.pi, len(self.w))
        self.t_ref = 0.0
        self.theta_ref = self.eps.copy()
        self.we = self.w.copy()

    def reset(self, t0: float) -> None:
        # eq. 26 phase w t + eps referred to t = 0
        self.t_ref = float(t0)
        self.theta_ref = self.eps + self.w * t0
        self.we = self.w.copy()
        self._key = None

    def retune(self, t: float, h13: float, wind_speed: float) -> None:
        """A new sea (H13, or the wind speed of the China coastal spectrum) from time ``t`` on.

        Re-derived (eq. 33-34): the band edges, the frequencies ``w_i`` and the amplitudes
        ``a_i = sqrt(2 m0 / N)`` of the same ``N`` bands; the encounter frequencies follow
        at the next :meth:`set_conditions`. Kept: the random phases ``eps_i`` (drawn once,
        at construction, from the seed: nothing is re-drawn) and each component's phase
        ``theta_i(t)`` at the change, from which it runs on at its new frequency (the
        elevation changes in amplitude at ``t``, without a jump in phase)."""
        theta = self.phases(t)
        self.w, self.amp, self.edges = equal_energy_components(
            self.spectrum, self.n_components, h13, wind_speed, self.rule, self.g)
        self.m0 = spectrum_m0(self.spectrum, h13, wind_speed, self.g)
        self.theta_ref, self.t_ref = theta, float(t)
        self._key = None

    def set_conditions(self, t: float, gamma: float, ship_speed: float) -> None:
        key = (float(gamma), float(ship_speed))
        if getattr(self, "_key", None) == key:
            return
        we = encounter_frequency(self.w, ship_speed, gamma, self.g) if self.encounter \
            else self.w.copy()
        self.theta_ref = self.theta_ref + self.we * (t - self.t_ref)
        self.t_ref = float(t)
        self.we = we
        self._key = key

    def phases(self, t: float):
        return self.theta_ref + self.we * (t - self.t_ref)

    def elevation(self, t: float) -> float:
        return float(np.sum(self.amp * np.cos(self.phases(t))))

    def yaw_moment(self, t: float, gamma: float, length: float, breadth: float,
                   draft: float, rho: float = 1025.0) -> float:
        M = yaw_moment_amplitudes(self.w, self.amp, gamma, length, breadth, draft, rho,
                                  self.g)
        return float(np.sum(M * np.sin(self.phases(t))))

    def get_state(self) -> dict:
        return {"t_ref": self.t_ref, "theta_ref": [float(v) for v in self.theta_ref],
                "we": [float(v) for v in self.we],
                "key": None if getattr(self, "_key", None) is None else list(self._key),
                "w": [float(v) for v in self.w], "amp": [float(v) for v in self.amp], "m0": self.m0}

    def set_state(self, state: dict) -> None:
        if "w" in state:  # the components of a retuned sea
            self.w = np.array(state["w"], dtype=float)
            self.amp = np.array(state["amp"], dtype=float)
            self.m0 = float(state["m0"])
        self.t_ref = float(state["t_ref"])
        self.theta_ref = np.array(state["theta_ref"], dtype=float)
        self.we = np.array(state["we"], dtype=float)
        self._key = None if state["key"] is None else tuple(float(v) for v in state["key"])
