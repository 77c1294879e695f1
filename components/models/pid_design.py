"""PID initial gains by closed-loop gain shaping (paper eq. 45-46).

For the first-order Nomoto ship G(s) = K / (s (T s + 1)) the closed-loop gain shaping
design gives the linear PID (eq. 45)

    C(s) = 1/(3K) + epsilon/(3K) * 1/s + T/(3K) * s

and, for ships with a large time constant, a positive constant rho added to the
proportional gain (eq. 46):

    Kp = 1/(3K) + rho,   Ki = epsilon/(3K),   Kd = T/(3K).

Defaults: K = 0.08 1/s and T = 39.09 s (the paper's full-load ship, from Clarke's
regression), rho = 2 (chapter 5: "rho is equal to 2 when simulation happens") and
epsilon = 0.001. The paper gives no number for epsilon; 0.001 is the I/P ratio of the
Simulink listing's PID block (I = 0.001/(0.31*3), P = 1/(0.31*3)), i.e. the listing is
eq. 45 with epsilon = 0.001.

The listing's block ("PID Controller3": P = 1/(0.31*3), I = 0.001/(0.31*3),
D = 64.53/(0.31*3)) is eq. 45 designed for K = 0.31, T = 64.53 and without rho: it is
kept as the named preset :data:`LISTING_GAINS`.

Units: with the rudder and heading in radians, Kp is rad/rad, Ki 1/s, Kd s.
"""
import math
from typing import NamedTuple

DEFAULT_K = 0.08  # 1/s, Nomoto gain of the paper's ship
DEFAULT_T = 39.09  # s, Nomoto time constant of the paper's ship
DEFAULT_RHO = 2.0  # chapter 5
DEFAULT_EPSILON = 0.001  # the listing's I/P ratio (the text gives no value)


class PidGains(NamedTuple):
    kp: float  # 1 (rad/rad)
    ki: float  # 1/s
    kd: float  # s


def gain_shaping(K=DEFAULT_K, T=DEFAULT_T, rho=DEFAULT_RHO, epsilon=DEFAULT_EPSILON):
    """PID gains of eq. 46 (eq. 45 when rho = 0)."""
    K = float(K)
    T = float(T)
    if not math.isfinite(K) or K == 0.0:
        raise ValueError(f"K must be finite and non-zero, got {K!r}")
    if not math.isfinite(T) or T <= 0.0:
        raise ValueError(f"T must be finite and > 0, got {T!r}")
    return PidGains(kp=1.0 / (3.0 * K) + rho,  # eq. 46: 1/(3K) + rho
                    ki=epsilon / (3.0 * K),  # eq. 45-46: epsilon/(3K)
                    kd=T / (3.0 * K))  # eq. 45-46: T/(3K)


# The Simulink listing's "PID Controller3" block: eq. 45 for K = 0.31, T = 64.53, no rho
LISTING_DESIGN = {"K": 0.31, "T": 64.53, "rho": 0.0, "epsilon": 0.001}
LISTING_GAINS = PidGains(kp=1.0 / (0.31 * 3), ki=0.001 / (0.31 * 3), kd=64.53 / (0.31 * 3))

PRESETS = {
    "paper": gain_shaping(),  # eq. 46 with K = 0.08, T = 39.09, rho = 2, epsilon = 0.001
    "listing": LISTING_GAINS,
}
