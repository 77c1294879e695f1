"""Coefficients of the 3-DOF MMG maneuvering model, from the ship's particulars.

Every coefficient here is non-dimensional in the MMG standard's way (Yasukawa &
Yoshimura 2015, J. Mar. Sci. Technol. 20:37-52, "YY2015" below): forces by
0.5 rho L d U^2, moments by 0.5 rho L^2 d U^2, masses by 0.5 rho L^2 d, the yaw inertia
by 0.5 rho L^4 d, with v' = v/U and r' = r L/U.

* Linear hull derivatives and added masses: Clarke et al. (1982) regressions, the
  paper's eq. 9 (``clarke.hydrodynamic_derivatives`` keeps the paper's own
  non-dimensionalisation by 0.5 rho L^2 U etc.; multiplying by L/d converts them). The
  paper's eq. 10 corrections stand for the rudder and propeller; the MMG model has an
  explicit rudder, so by default they are left out (``linear_derivatives = "hull"``);
  ``"corrected"`` keeps them (the paper's reading, which then counts the rudder's
  side-force derivatives twice: named so it can be compared).
* Nonlinear hull derivatives: Kijima, Katsuno, Nakiri & Furukawa (1990), "On the
  manoeuvring performance of a ship with the parameter of loading condition",
  J. Soc. Nav. Arch. Japan 168, 141-148, with their v|v|, r|r|, v^2 r, v r^2 terms. The
  paper is not available here: the yaw-moment terms N'_r|r|, N'_vvr, N'_vrr were checked
  against two independent public transcriptions of the regressions (see
  ``hull_coefficients``), not against the original; the sway-force terms were not.
* Surge hull terms X'_vv, X'_vr, X'_rr, X'_vvvv, the propeller open-water curve and the
  hull-propeller-rudder interaction coefficients: the values YY2015 (Table 3 and 4)
  give for its benchmark ship KVLCC2; the paper gives none for the Yupeng. These are
  reference values, not regressions on the particulars, and are named so.
* Straight-course resistance R'_0: ITTC-1957 friction line with a form factor (1 + k)
  and the correlation allowance C_A on the wetted surface S = L (1.7 d + Cb B)
  (Mumford's formula), unless given.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import clarke

RHO = 1025.0  # kg/m^3, as clarke.py
NU = 1.1883e-6  # m^2/s, sea water at 15 degC (ITTC 7.5-02-01-03)

LINEAR_DERIVATIVES = ("hull", "corrected")

# YY2015 Table 3/4: KVLCC2 (full scale) reference values used for the Yupeng.
KVLCC2 = dict(
    X_vv=-0.040, X_vr=0.002, X_rr=0.011, X_vvvv=0.771,  # surge hull terms
    m_x=0.022,  # surge added mass m'_x (Clarke gives none for surge)
    t_P=0.220, w_P0=0.40, x_P=-0.48, C1=2.0, C2_plus=1.6, C2_minus=1.1,  # propeller
    k0=0.2931, k1=-0.2753, k2=-0.1385,  # K_T(J) = k0 + k1 J + k2 J^2
    t_R=0.387, a_H=0.312, x_H=-0.464, epsilon=1.09, kappa=0.50, l_R=-0.710,  # rudder
    gamma_R_minus=0.395, gamma_R_plus=0.640, x_R=-0.5,
)


@dataclass(frozen=True)
class HullCoefficients:
    """Non-dimensional (YY2015 style) hull coefficients."""

    m: float  # m' = m / (0.5 rho L^2 d)
    I_zG: float  # I'_zG = m' (0.25)^2 (Izz = m L^2 / 16, paper eq. 14)
    x_G: float  # x_G / L
    m_x: float
    m_y: float  # -Y'_v. (Clarke)
    J_z: float  # -N'_r. (Clarke)
    Y_rdot: float  # Clarke Y'_r. (cross added mass, paper eq. 6)
    N_vdot: float  # Clarke N'_v.
    R_0: float
    X_vv: float
    X_vr: float
    X_rr: float
    X_vvvv: float
    Y_v: float
    Y_r: float
    N_v: float
    N_r: float
    Y_vav: float  # Y'_v|v|  (Kijima 1990)
    Y_rar: float  # Y'_r|r|
    Y_vvr: float
    Y_vrr: float
    N_rar: float  # N'_r|r|
    N_vvr: float
    N_vrr: float


def resistance_coefficient(p: clarke.ShipParticulars, form_factor: float = 1.2,
                           correlation_allowance: float = 0.0004) -> float:
    """R'_0 = R_0 / (0.5 rho L d U^2) at the approach speed, ITTC-1957 friction."""
    Re = p.speed * p.length / NU
    C_F = 0.075 / (math.log10(Re) - 2.0) ** 2
    S = p.length * (1.7 * p.draft + p.block_coefficient * p.breadth)
    C_T = form_factor * C_F + correlation_allowance
    return C_T * S / (p.length * p.draft)


def hull_coefficients(p: clarke.ShipParticulars, linear_derivatives: str = "hull",
                      R_0: float | None = None, rho: float = RHO) -> HullCoefficients:
    L, B, d, Cb = p.length, p.breadth, p.draft, p.block_coefficient
    c = clarke.hydrodynamic_derivatives(p)  # eq. 9-10, primes on 0.5 rho L^2 U etc.
    to_Ld = L / d  # Clarke's L^2 basis -> MMG's L d basis (and L^3 -> L^2 d, ...)
    Y_delta = c.Y_delta
    dYv = -0.30 * Y_delta  # eq. 10, undone for "hull"
    corrections = dict(Yv=dYv, Yr=-0.5 * dYv, Nv=-0.5 * dYv, Nr=0.25 * dYv)
    if linear_derivatives == "hull":
        Yv, Yr = c.Yv - corrections["Yv"], c.Yr - corrections["Yr"]
        Nv, Nr = c.Nv - corrections["Nv"], c.Nr - corrections["Nr"]
    else:
        Yv, Yr, Nv, Nr = c.Yv, c.Yr, c.Nv, c.Nr
    m = p.displacement * 1000.0 / (0.5 * rho * L * L * d)
    cbl = Cb * B / L
    # Kijima et al. (1990) nonlinear derivatives (v|v|, r|r|, v^2 r, v r^2 forms). The
    # original paper is not available here; N'_r|r|, N'_vvr and N'_vrr were checked against
    # two independent public transcriptions of these regressions (ship-maneuvering code):
    #   N'_r|r| = -0.0805 + 8.6092 (Cb B/L)^2 - 36.9816 (Cb B/L)^3   (both copies agree;
    #             Yupeng ballast -0.0331, full load -0.0279)
    #   N'_vvr  = -6.0856 + 137.4735 (Cb B/L) - 1029.514 (Cb B/L)^2 + 2480.6082 (Cb B/L)^3
    #             (one copy writes 1039.514; 1029.514 is the other's and kept)
    #   N'_vrr  = -0.0635 + 0.04414 (Cb d/B)
    # The Y' terms are not checked against a second source.
    Y_vav = 2.5 * d * (1.0 - Cb) / B - 0.5
    Y_rar = 0.343 * d * Cb / B - 0.07
    Y_vvr = 5.95 * d * (1.0 - Cb) / B
    Y_vrr = 1.5 * d * Cb / B - 0.65
    N_rar = -0.0805 + 8.6092 * cbl ** 2 - 36.9816 * cbl ** 3
    N_vvr = -6.0856 + 137.4735 * cbl - 1029.514 * cbl ** 2 + 2480.6082 * cbl ** 3
    N_vrr = -0.0635 + 0.04414 * Cb * d / B
    return HullCoefficients(
        m=m, I_zG=m / 16.0, x_G=p.xc / L, m_x=KVLCC2["m_x"],
        m_y=-c.Yv_dot * to_Ld, J_z=-c.Nr_dot * to_Ld, Y_rdot=c.Yr_dot * to_Ld, N_vdot=c.Nv_dot * to_Ld,
        R_0=resistance_coefficient(p) if R_0 is None else R_0,
        X_vv=KVLCC2["X_vv"], X_vr=KVLCC2["X_vr"], X_rr=KVLCC2["X_rr"], X_vvvv=KVLCC2["X_vvvv"],
        Y_v=Yv * to_Ld, Y_r=Yr * to_Ld, N_v=Nv * to_Ld, N_r=Nr * to_Ld,
        Y_vav=Y_vav, Y_rar=Y_rar, Y_vvr=Y_vvr, Y_vrr=Y_vrr, N_rar=N_rar, N_vvr=N_vvr, N_vrr=N_vrr)
