"""Current disturbance (section 2.3.2, eq. 25) and current velocity components.

    X_C = 0.5 rho A_FW V_C^2 C_X(beta)                          (eq. 25)
    Y_C = 0.5 rho A_SW V_C^2 C_Y(beta)
    N_C = 0.5 rho A_SW L V_C^2 C_N(beta)

Read literally: ``V_C`` is the current speed and ``beta`` the angle the current comes
FROM relative to the bow (clockwise, 0 = current against the bow, pi/2 = from
starboard). Areas: ``A_FW = B d`` (frontal underwater), ``A_SW = L d`` (lateral
underwater). The paper gives no coefficient curves; the one-term shapes below have
the signs of the wind curves (same angle convention) and magnitudes typical of a
full-form hull in deep water (OCIMF-style current coefficients, referred to
``L d`` / ``B d``): longitudinal friction-dominated, lateral cross-flow drag, and a
destabilising (Munk-type) yaw moment that turns the bow across the flow::

    C_X(beta) = -0.05 cos(beta)
    C_Y(beta) = -0.60 sin(beta)
    C_N(beta) = -0.07 sin(2 beta)

They are order-of-magnitude curves for a disturbance model, not hull data.
Kinematic models that move the ship with the current should use the velocity
components instead (:func:`current_velocity_ned`); adding both the current moment and
the current kinematics is a modelling choice the user makes.
"""
from __future__ import annotations

import math

C_X_AMPLITUDE = 0.05
C_Y_AMPLITUDE = 0.60
C_N_AMPLITUDE = 0.07


def current_velocity_ned(speed: float, direction_towards: float):
    """(north, east) current velocity [m/s] of a current flowing TOWARDS ``direction``."""
    return speed * math.cos(direction_towards), speed * math.sin(direction_towards)


def current_angle(direction_towards: float, heading: float) -> float:
    """``beta``: angle the current comes from, clockwise from the bow, in (-pi, pi]."""
    beta = direction_towards + math.pi - heading
    return math.atan2(math.sin(beta), math.cos(beta))


def coefficients(beta: float):
    return (-C_X_AMPLITUDE * math.cos(beta), -C_Y_AMPLITUDE * math.sin(beta),
            -C_N_AMPLITUDE * math.sin(2.0 * beta))


def current_loads(speed: float, direction_towards: float, heading: float, rho: float,
                  length: float, breadth: float, draft: float):
    """Eq. 25: ``(X_C, Y_C, N_C)`` [N, N, N m]."""
    beta = current_angle(direction_towards, heading)
    cx, cy, cn = coefficients(beta)
    q = 0.5 * rho * speed ** 2
    a_fw, a_sw = breadth * draft, length * draft
    return q * a_fw * cx, q * a_sw * cy, q * a_sw * length * cn
