"""K and T indices and the 2-DOF (v, r) state-space model from ship particulars.

Clarke's (1982) regressions for the linear hydrodynamic derivatives, paper eq. 9-10,
the 2-DOF state-space model eq. 11-14 and the Nomoto indices eq. 19-21, as in the
paper's appendix code (``OnShipKT``).

Readings of the paper (see docs/paper-choices.md):

* eq. 9 lost its dots in the OCR: of the two groups of four derivatives, the first
  group (with 0.16 Cb B/T, 0.67 B/L, 1.1 B/L, 1/12) are the *acceleration*
  derivatives Y'v., Y'r., N'v., N'r. (Clarke's published grouping), the second the
  velocity derivatives Y'v, Y'r, N'v, N'r. Eq. 10 corrects the velocity derivatives.
* the appendix code has sign typos in b11/b21 against eq. 14; eq. 14 is used.
* the displacement of Table 3.1 is given in tonnes and is taken as the mass
  (m = displacement * 1000 kg); m' = m / (0.5 rho L^3) with rho = 1025 kg/m^3 and
  I'zz = m'/16 (Izz = m L^2 / 16, eq. 14).

With the Yupeng full-load particulars this gives T = 39.09 s and K = -0.0773 1/s
(Table/text: K = 0.08, T = 39.09). The sign of K follows Clarke's convention
N'delta < 0 (a positive rudder angle gives a negative yaw rate); the ship plant uses
|K| with the convention "positive rudder -> positive (starboard) yaw rate".
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .errors import ParameterError

KNOT = 1852.0 / 3600.0  # m/s per knot


@dataclass(frozen=True)
class ShipParticulars:
    """The eight particulars of paper section 2.2.3 (SI units)."""

    length: float  # L, length between perpendiculars [m]
    breadth: float  # B [m]
    draft: float  # d (T in the paper's eq. 9) [m]
    block_coefficient: float  # Cb [-]
    displacement: float  # mass [t]
    xc: float  # longitudinal centre of gravity from midships [m]
    rudder_area: float  # A_delta [m^2]
    speed: float  # V [m/s]

    def validate(self, prefix: str = "") -> None:
        for name, value in asdict(self).items():
            if not math.isfinite(value):
                raise ParameterError(prefix + name, value, "must be a finite number")
            if name != "xc" and value <= 0.0:
                raise ParameterError(prefix + name, value, "must be > 0")
        if not self.block_coefficient < 1.0:
            raise ParameterError(prefix + "block_coefficient", self.block_coefficient, "must be < 1")


# Table 3.1, Yupeng (Yu Peng) training ship of Dalian Maritime University.
YUPENG_FULL_LOAD = ShipParticulars(
    length=189.0, breadth=27.8, draft=11.0, block_coefficient=0.72,
    displacement=30000.0, xc=-1.8, rudder_area=38.0, speed=17.5 * KNOT)
YUPENG_BALLAST = ShipParticulars(
    length=189.0, breadth=27.8, draft=6.32, block_coefficient=0.661,
    displacement=22587.6, xc=-4.043, rudder_area=31.67, speed=17.26 * KNOT)

PRESETS = {"yupeng_full_load": YUPENG_FULL_LOAD, "yupeng_ballast": YUPENG_BALLAST}


@dataclass(frozen=True)
class HydrodynamicDerivatives:
    """Non-dimensional linear derivatives (primes), after the eq. 10 corrections."""

    Yv: float
    Yr: float
    Nv: float
    Nr: float
    Yv_dot: float
    Yr_dot: float
    Nv_dot: float
    Nr_dot: float
    Y_delta: float
    N_delta: float


def hydrodynamic_derivatives(p: ShipParticulars) -> HydrodynamicDerivatives:
    """Clarke's regressions, eq. 9, with the corrections of eq. 10."""
    L, B, d, Cb = p.length, p.breadth, p.draft, p.block_coefficient
    f = math.pi * (d / L) ** 2
    # eq. 9, acceleration derivatives (first group of four)
    Yv_dot = -(1.0 + 0.16 * Cb * B / d - 5.1 * (B / L) ** 2) * f
    Yr_dot = -(0.67 * B / L - 0.0033 * (B / d) ** 2) * f
    Nv_dot = -(1.1 * B / L - 0.041 * B / d) * f
    Nr_dot = -(1.0 / 12.0 + 0.017 * Cb * B / d - 0.33 * B / L) * f
    # eq. 9, velocity derivatives (second group of four)
    Yv = -(1.0 + 0.40 * Cb * B / d) * f
    Yr = -(-0.5 + 2.2 * B / L - 0.080 * B / d) * f
    Nv = -(0.5 + 2.4 * d / L) * f
    Nr = -(0.25 + 0.039 * B / d - 0.56 * B / L) * f
    # eq. 9, rudder derivatives
    Y_delta = 3.0 * p.rudder_area / L ** 2
    N_delta = -0.5 * Y_delta
    # eq. 10, corrections for the propeller and rudder
    dYv = -0.30 * Y_delta
    dYr = -0.5 * dYv
    dNv = -0.5 * dYv
    dNr = 0.25 * dYv
    return HydrodynamicDerivatives(
        Yv=Yv + dYv, Yr=Yr + dYr, Nv=Nv + dNv, Nr=Nr + dNr,
        Yv_dot=Yv_dot, Yr_dot=Yr_dot, Nv_dot=Nv_dot, Nr_dot=Nr_dot,
        Y_delta=Y_delta, N_delta=N_delta)


def state_space(p: ShipParticulars, rho: float = 1025.0) -> tuple[np.ndarray, np.ndarray]:
    """A(2), B(2) of the 2-DOF linear model x' = A x + B delta, x = [v, r] (eq. 12-14)."""
    h = hydrodynamic_derivatives(p)
    L, V = p.length, p.speed
    m = p.displacement * 1000.0
    mp = m / (0.5 * rho * L ** 3)  # eq. 14
    xcp = p.xc / L
    Izp = mp / 16.0  # eq. 14: I'zz = m / (8 rho L^3)
    S1 = ((Izp - h.Nr_dot) * (mp - h.Yv_dot) - (mp * xcp - h.Nv_dot) * (mp * xcp - h.Yr_dot)) * L
    a11 = ((Izp - h.Nr_dot) * h.Yv - (mp * xcp - h.Yr_dot) * h.Nv) * V / S1
    a12 = ((Izp - h.Nr_dot) * (h.Yr - mp) - (mp * xcp - h.Yr_dot) * (h.Nr - mp * xcp)) * L * V / S1
    a21 = (-(mp * xcp - h.Nv_dot) * h.Yv + (mp - h.Yv_dot) * h.Nv) * V / L / S1
    a22 = (-(mp * xcp - h.Nv_dot) * (h.Yr - mp) + (mp - h.Yv_dot) * (h.Nr - mp * xcp)) * V / S1
    b11 = ((Izp - h.Nr_dot) * h.Y_delta - (mp * xcp - h.Yr_dot) * h.N_delta) * V ** 2 / S1
    b21 = (-(mp * xcp - h.Nv_dot) * h.Y_delta + (mp - h.Yv_dot) * h.N_delta) * V ** 2 / L / S1
    return np.array([[a11, a12], [a21, a22]]), np.array([b11, b21])


@dataclass(frozen=True)
class NomotoIndices:
    K: float  # gain [1/s] (Clarke sign convention: negative)
    T: float  # time constant [s]
    K_prime: float  # K L / V
    T_prime: float  # T V / L
    T1: float  # eq. 19 poles of the 3rd-order model [s]
    T2: float
    T3: float  # zero [s]


def nomoto_indices(p: ShipParticulars, rho: float = 1025.0) -> NomotoIndices:
    """K0, T0 of the Nomoto model (eq. 21) and T1, T2, T3 of eq. 18-19."""
    p.validate()
    A, Bv = state_space(p, rho)
    (a11, a12), (a21, a22) = A
    b11, b21 = Bv
    det = a11 * a22 - a12 * a21
    zero_term = b11 * a21 - b21 * a11
    K = zero_term / det  # eq. 21
    T = -(a11 + a22) / det - b21 / zero_term  # eq. 21
    # eq. 19: 1/(T1 T2) = det, (T1 + T2)/(T1 T2) = -(a11 + a22), 1/T3 = zero_term / b21
    s = -(a11 + a22) / det  # T1 + T2
    q = 1.0 / det  # T1 T2
    disc = math.sqrt(max(s * s - 4.0 * q, 0.0))
    T1, T2 = (s + disc) / 2.0, (s - disc) / 2.0
    T3 = b21 / zero_term
    L, V = p.length, p.speed
    return NomotoIndices(K=K, T=T, K_prime=K * L / V, T_prime=T * V / L, T1=T1, T2=T2, T3=T3)
