"""Steering gear: rudder limit and rate limit (paper 3.2.1 and the Simulink listing).

The listing's servo is  delta' = sat(delta_c - delta, +-5 deg/s)  (Saturation1 then
Integrator3): a first-order servo with time constant 1 s whose speed is limited to
5 deg/s. The text only states the rate, 5 deg/s, and the range, +-35 deg. Both are
covered by ``servo_time_constant`` (1 s: listing; 0: an ideal rate limiter that moves
at full rate until it reaches the order).

The solution is computed exactly for a held order, so the rudder trajectory does not
depend on any integration step.
"""
from __future__ import annotations

import math


def rudder_after(delta0: float, order: float, dt: float, rate_limit: float, time_constant: float) -> float:
    """Rudder angle after ``dt`` seconds, starting at ``delta0`` with a held ``order``.

    delta' = clip((order - delta) / time_constant, -rate_limit, rate_limit), or, with
    time_constant == 0, delta' = rate_limit * sign(order - delta) until delta == order.
    """
    error = order - delta0
    if error == 0.0 or dt <= 0.0:
        return delta0
    direction = 1.0 if error > 0.0 else -1.0
    magnitude = abs(error)
    if rate_limit <= 0.0:
        return delta0
    # while |error| > rate_limit * time_constant the gear runs at full rate
    linear_band = rate_limit * time_constant
    t_saturated = (magnitude - linear_band) / rate_limit if magnitude > linear_band else 0.0
    if dt <= t_saturated:
        return delta0 + direction * rate_limit * dt
    remaining = min(magnitude, linear_band) if magnitude > linear_band else magnitude
    if time_constant <= 0.0:
        return order
    remaining *= math.exp(-(dt - t_saturated) / time_constant)
    return order - direction * remaining


def rudder_rate(delta: float, order: float, rate_limit: float, time_constant: float) -> float:
    """delta' for the current rudder angle and order (for outputs and tests)."""
    error = order - delta
    if time_constant <= 0.0:
        if error == 0.0:
            return 0.0
        return math.copysign(rate_limit, error)
    return max(-rate_limit, min(rate_limit, error / time_constant))
