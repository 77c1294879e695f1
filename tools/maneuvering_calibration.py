"""Fit of the MMG ship's two free factors to the starboard turning trial (Table 3.2).

What is fitted: ``yaw_damping_factor`` (on Kijima's nonlinear yaw damping N'_r|r|)
and ``rudder_lift_factor`` (on the rudder normal force F_N): the two coefficients that
set the steady turn and the least certain for this ship (Kijima's regression is over
even-keel hulls, the trial had 3.6 m trim by the stern; the rudder's inflow, aspect
ratio and the interaction coefficients are estimates or KVLCC2 values). The linear
derivatives are not fitted, so the straight-course stability stays Clarke's: a fit of
the linear N'_r instead was tried and made the ship directionally unstable (factor
0.50, real eigenvalue +0.0026 1/s), which a ballast trial with stern trim does not
support. How: scipy's ``least_squares`` on the logarithms of the two factors,
minimising the relative errors of the seven starboard trial numbers of Table 3.2 that
the brief names (advance, transfer, tactical diameter, times to 90/180/270/360 deg),
equally weighted. The port trial (2.90 L) and the speeds are not used: they are the
independent checks.

Run ``python -m tools.maneuvering_calibration`` to repeat the fit (about
a minute); it prints the factors to copy into ``maneuvering.FITTED``.

The turning-circle metrics are ``cosim.analysis.metrics.turning_circle``'s (ITTC / IMO
definitions), imported only when a trial is run: this is a tool (tools/), no FMU bundles it.
"""
from __future__ import annotations

import numpy as np

from components.models.maneuvering import DEG, ShipManeuvering

# Table 3.2 (trial, ballast, 35 deg starboard)
TRIAL = dict(advance_m=686.48, transfer_m=398.36, tactical_diameter_m=633.36,
             time_to_90deg_s=126.0, time_to_180deg_s=228.0, time_to_270deg_s=345.0, time_to_360deg_s=472.0)
TRIAL_SPEEDS_KN = {90: 11.42, 180: 9.59, 270: 8.29, 360: 7.71}
PORT_TACTICAL_DIAMETER_L = 2.90  # text 3.2.2, ballast, port, Beaufort 7


def turning_trial(rudder_deg: float = 35.0, execute_time: float = 10.0, stop_time: float = 900.0,
                  step: float = 0.5, **parameters) -> dict:
    """Run a turning circle and return the Table 3.2 quantities (and the time series)."""
    ship = ShipManeuvering()
    for name, value in parameters.items():
        setattr(ship, name, value)
    ship.initialize(0.0)
    t, rows = 0.0, [(0.0, ship.heading, ship.position_north, ship.position_east, ship.speed)]
    n = int(round(stop_time / step))
    for k in range(n):
        t = k * step
        if t >= execute_time - 1e-9:
            ship.rudder_order = rudder_deg * DEG
        ship.advance(t, step)
        rows.append(((k + 1) * step, ship.heading, ship.position_north, ship.position_east, ship.speed))
    from cosim.analysis.metrics import turning_circle  # imported when a trial is run

    T, psi, N, E, U = (np.array(c) for c in zip(*rows))
    return turning_circle(T, psi, N, E, ship.length, execute_time, angles_deg=(90.0, 180.0, 270.0, 360.0, 540.0))


DIAMETER_READINGS = {"steady": "steady_turning_diameter_m", "tactical": "tactical_diameter_m"}


def residuals(log_factors, diameter_reading="steady", **parameters) -> np.ndarray:
    yaw, lift = np.exp(log_factors)
    m = turning_trial(yaw_damping_factor=float(yaw), rudder_lift_factor=float(lift), **parameters)
    m["tactical_diameter_m"] = m[DIAMETER_READINGS[diameter_reading]]
    r = np.array([(m[k] - v) / v for k, v in TRIAL.items()])
    return np.where(np.isfinite(r), r, 10.0)


def fit(diameter_reading="steady", **parameters) -> dict:
    from scipy.optimize import least_squares

    parameters["diameter_reading"] = diameter_reading
    sol = least_squares(residuals, x0=[0.0, 0.0], kwargs=parameters, diff_step=1e-3, xtol=1e-6)
    yaw, lift = (float(f) for f in np.exp(sol.x))
    return dict(yaw_damping_factor=yaw, rudder_lift_factor=lift, residuals=sol.fun.tolist(),
                rms=float(np.sqrt(np.mean(sol.fun ** 2))), evaluations=int(sol.nfev))


if __name__ == "__main__":  # pragma: no cover - a tool
    import sys

    result = fit(*sys.argv[1:2])
    print("fitted:", {k: round(v, 4) for k, v in result.items() if k.endswith("factor")})
    print("relative residuals:", dict(zip(TRIAL, (round(r, 4) for r in result["residuals"]))))
    print("rms", round(result["rms"], 4), "evaluations", result["evaluations"])
