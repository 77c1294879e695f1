"""Wind disturbance: the paper's chapter-5 model and the force model of eq. 23-24.

(1) Chapter 5 / listing: the mean wind is an equivalent rudder angle (text: 0.95 deg
    for Beaufort 6, wind from 100 deg, course 50 deg; listing "stationary wind1":
    ``3*3.14/180`` rad) plus gusts as band-limited white noise (listing "random
    wind1": Cov 1e-4, Ts 0.5, seed 23341) added at the plant's rudder input.

(2) Eq. 23 with the *relative* wind (air velocity relative to the moving ship)::

        X = 0.5 rho_a A_x V_r^2 C_X(phi)                        (eq. 23)
        Y = 0.5 rho_a A_y V_r^2 C_Y(phi)
        N = 0.5 rho_a A_y L V_r^2 C_N(phi)

    ``phi`` = relative wind angle: the direction the apparent wind comes FROM,
    measured clockwise from the bow (0 = head wind, pi/2 = from starboard).
    Coefficient curves (the paper gives none): the one-term shapes of Fossen,
    *Handbook of Marine Craft Hydrodynamics and Motion Control* (2011), sec. 8.1,
    ``C_X = -c_x cos(gamma_rw)``, ``C_Y = c_y sin(gamma_rw)``, ``C_N = c_n sin(2 gamma_rw)``
    with his angle of attack ``gamma_rw = -phi`` and mid-range values
    ``c_x = 0.7`` (0.50-0.90), ``c_y = 0.9`` (0.70-0.95), ``c_n = 0.1`` (0.05-0.20)::

        C_X(phi) = -0.7 cos(phi)    head wind pushes aft
        C_Y(phi) = -0.9 sin(phi)    wind from starboard pushes to port (y is starboard)
        C_N(phi) = -0.1 sin(2 phi)  wind on the starboard bow turns the bow to port

    They are chosen because they have the right signs, zeros and magnitudes for a
    merchant ship and need no hull-specific data; Isherwood's regression would need
    superstructure particulars the paper does not give.

    Gusts (eq. 24): the yaw moment fluctuation is white noise of standard deviation
    ``sigma_N = rho_a V_r S_w L sigma |C_N|`` with ``sigma = 0.2 V_T``. The text says
    "variance" but the expression has the units of a moment, and it is the
    first-order perturbation of eq. 23 (``dN/dV_r * sigma_V``) for a speed
    fluctuation of standard deviation ``0.2 V_T``: it is read as a standard deviation.

The equivalent rudder of a moment uses the same convention as the waves (eq. 36):
``delta_eq = N / |N_delta|``, ``|N_delta| = 1.5 A_r / L^2 * 0.5 rho L^3 V^2`` (Clarke),
positive yaw moment (to starboard) <-> positive rudder in the plant's sign convention
(``T r' + r = K delta`` with ``K > 0``).
"""
from __future__ import annotations

import math

import numpy as np

#: WMO Beaufort scale, mean wind speed range at 10 m [m/s] (force 12: >= 32.7).
BEAUFORT_RANGES = {
    0: (0.0, 0.2), 1: (0.3, 1.5), 2: (1.6, 3.3), 3: (3.4, 5.4), 4: (5.5, 7.9),
    5: (8.0, 10.7), 6: (10.8, 13.8), 7: (13.9, 17.1), 8: (17.2, 20.7),
    9: (20.8, 24.4), 10: (24.5, 28.4), 11: (28.5, 32.6), 12: (32.7, math.inf),
}
#: Representative speed for force 12 (open class): its lower bound.
BEAUFORT_12_SPEED = 32.7

#: Listing values.
PAPER_EQUIVALENT_RUDDER_TEXT = math.radians(0.95)
PAPER_EQUIVALENT_RUDDER_LISTING = 3 * 3.14 / 180
PAPER_GUST_COVARIANCE = 1e-4
PAPER_GUST_SAMPLE_TIME = 0.5

C_X_AMPLITUDE = 0.7
C_Y_AMPLITUDE = 0.9
C_N_AMPLITUDE = 0.1


def beaufort_wind_speed(force: int) -> float:
    """Mean wind speed [m/s] of a Beaufort force: midpoint of the WMO range."""
    f = int(force)
    if f not in BEAUFORT_RANGES:
        raise ValueError(f"Beaufort force must be 0..12, got {force!r}")
    if f == 12:
        return BEAUFORT_12_SPEED
    lo, hi = BEAUFORT_RANGES[f]
    return 0.5 * (lo + hi)


def wind_velocity_ned(speed: float, direction_from: float):
    """(north, east) air velocity [m/s] of a wind blowing FROM ``direction_from``."""
    return -speed * math.cos(direction_from), -speed * math.sin(direction_from)


def relative_wind(wind_speed: float, wind_direction: float, heading: float,
                  ship_speed: float):
    """Apparent wind ``(V_r, phi)``: speed and angle it comes from, clockwise from the bow.

    The ship moves at ``ship_speed`` along ``heading`` (no drift).
    """
    wn, we = wind_velocity_ned(wind_speed, wind_direction)
    c, s = math.cos(heading), math.sin(heading)
    rn = wn - ship_speed * c
    re = we - ship_speed * s
    # to body axes (x forward, y starboard)
    u = c * rn + s * re
    v = -s * rn + c * re
    vr = math.hypot(u, v)
    phi = math.atan2(-v, -u) if vr > 0 else 0.0
    return vr, phi


def coefficients(phi: float):
    """``(C_X, C_Y, C_N)`` at relative wind angle ``phi`` (see module docstring)."""
    return (-C_X_AMPLITUDE * math.cos(phi), -C_Y_AMPLITUDE * math.sin(phi),
            -C_N_AMPLITUDE * math.sin(2.0 * phi))


def wind_loads(vr: float, phi: float, rho_air: float, frontal_area: float,
               lateral_area: float, length: float):
    """Eq. 23: ``(X, Y, N)`` [N, N, N m]."""
    cx, cy, cn = coefficients(phi)
    q = 0.5 * rho_air * vr ** 2
    return q * frontal_area * cx, q * lateral_area * cy, q * lateral_area * length * cn


def gust_moment_std(vr: float, phi: float, wind_speed: float, rho_air: float,
                    lateral_area: float, length: float) -> float:
    """Eq. 24: ``sigma_N = rho_a V_r S_w L sigma |C_N|``, ``sigma = 0.2 V_T`` [N m]."""
    sigma = 0.2 * wind_speed
    return rho_air * vr * lateral_area * length * sigma * abs(coefficients(phi)[2])


def rudder_moment_derivative(rho: float, length: float, rudder_area: float,
                             speed: float) -> float:
    """Clarke's ``|N_delta| = 1.5 A_r/L^2 * 0.5 rho L^3 V^2`` [N m/rad]."""
    return 1.5 * rudder_area / length ** 2 * 0.5 * rho * length ** 3 * speed ** 2


def equivalent_rudder(moment, n_delta: float):
    """``delta_eq = N / |N_delta|`` [rad]."""
    return np.asarray(moment) / n_delta
