"""Yaw dynamics of the ship: the (nonlinear) first-order Nomoto response model of
chapter 3 and the 2-DOF linear state-space model of chapter 2.

Sign convention: a positive rudder angle turns the ship to starboard, i.e. gives a
positive yaw rate; heading is measured clockwise from north.

Nonlinear term, two readings (docs/paper-choices.md):

``"listing"`` (default)
    Simulink listing, Fcn2 = (alpha - 1/K) u + beta u*u added (+) into the plant input:
    T r' + r = K (delta + delta_d + (alpha - 1/K) r + beta r^2).
``"text"``
    eq. 39-42: r' + (K/T) H(r) = (K/T) delta with H(r) = alpha r + beta r^3, i.e.
    T r' + r = K (delta + delta_d - delta_f), delta_f = (alpha - 1/K) r + beta r^3.
``"linear"``
    eq. 37 / 41: T r' + r = K (delta + delta_d) (alpha = 1/K, beta = 0 in eq. 39).
"""
from __future__ import annotations

NONLINEAR_TERMS = ("listing", "text", "linear")


def nomoto_yaw_acceleration(r: float, delta_total: float, K: float, T: float,
                            alpha: float, beta: float, nonlinear_term: str) -> float:
    """r' of the first-order Nomoto response model (eq. 37-42)."""
    if nonlinear_term == "listing":
        feedback = (alpha - 1.0 / K) * r + beta * r * r  # listing Fcn2, added
        return (K * (delta_total + feedback) - r) / T
    if nonlinear_term == "text":
        delta_f = (alpha - 1.0 / K) * r + beta * r ** 3  # eq. 40 / 42
        return (K * (delta_total - delta_f) - r) / T  # eq. 39
    return (K * delta_total - r) / T  # eq. 37 / 41


def nomoto_steady_yaw_rate(delta_total: float, K: float, alpha: float, beta: float,
                           nonlinear_term: str) -> float:
    """Steady turning rate r for a constant rudder (root of r' = 0 nearest K*delta)."""
    if nonlinear_term == "linear":
        return K * delta_total
    r = K * delta_total
    for _ in range(100):  # Newton on g(r) = r' * T / 1
        if nonlinear_term == "listing":
            g = K * (delta_total + (alpha - 1.0 / K) * r + beta * r * r) - r
            dg = K * ((alpha - 1.0 / K) + 2.0 * beta * r) - 1.0
        else:
            g = K * (delta_total - (alpha - 1.0 / K) * r - beta * r ** 3) - r
            dg = -K * ((alpha - 1.0 / K) + 3.0 * beta * r * r) - 1.0
        step = g / dg
        r -= step
        if abs(step) < 1e-15:
            break
    return r


def nomoto_yaw_acceleration_function(K: float, T: float, alpha: float, beta: float, nonlinear_term: str):
    """``f(r, delta_total) -> r'``: :func:`nomoto_yaw_acceleration` with the parameters bound
    (eq. 37-42), for an integrator that evaluates it many times with the same parameters.

    The same operations in the same order, so the same result to the bit
    (tests/models/test_ship.py); only ``alpha - 1/K`` is computed once instead of per call.
    """
    if nonlinear_term in ("listing", "text"):
        linear_part = alpha - 1.0 / K  # the factor of r in both readings of the nonlinear term
    if nonlinear_term == "listing":
        def listing(r: float, delta_total: float) -> float:
            return (K * (delta_total + (linear_part * r + beta * r * r)) - r) / T  # listing Fcn2, added
        return listing
    if nonlinear_term == "text":
        def text(r: float, delta_total: float) -> float:
            return (K * (delta_total - (linear_part * r + beta * r ** 3)) - r) / T  # eq. 39, delta_f eq. 40 / 42
        return text

    def linear(r: float, delta_total: float) -> float:
        return (K * delta_total - r) / T  # eq. 37 / 41
    return linear
