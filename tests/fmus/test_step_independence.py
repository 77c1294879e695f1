"""Results must not depend on the host's communication step (issue: steps 0.05, 0.1,
0.5 and 1.0 s). Inputs change only at multiples of every step, so any difference is
the FMU's own doing. Stated tolerances:

* ShipPlant: 1e-9 rad on heading, 1e-9 rad/s on yaw rate, 1e-6 m on position (the
  internal RK4 grid is the same 0.05 s for all four steps: rounding only);
* Disturbances: 1e-12 (exact ZOH solution, noise on its own clock);
* NfadAutopilot: identical rudder orders, J and operation counts.
"""
from __future__ import annotations

import math

import pytest

from tests.support.step_independence import DEG, STEPS, STOP, largest_differences, simulate  # noqa: F401


def test_ship_plant(built_fmus):
    def schedule(t):  # +-15 deg rudder, switching every 10 s
        return {"rudder_order": 15 * DEG * (1 if int(t // 10) % 2 == 0 else -1)}
    worst = largest_differences(built_fmus["ShipPlant"], {}, schedule,
                                ["heading", "yaw_rate", "rudder_angle", "position_north", "position_east"])
    print("ShipPlant largest differences over steps", STEPS, worst)
    assert worst["heading"] < 1e-9 and worst["yaw_rate"] < 1e-9 and worst["rudder_angle"] < 1e-9
    assert worst["position_north"] < 1e-6 and worst["position_east"] < 1e-6


@pytest.mark.parametrize("wave_model,wind_model", [("filter", "equivalent_rudder"),
                                                   ("spectral", "force_model")])
def test_disturbances(built_fmus, wave_model, wind_model):
    """The heading input changes every 10 s; with the force model and spectral waves the
    outputs depend on it."""
    def schedule(t):
        return {"heading": (50 + 10 * (int(t // 10) % 3)) * DEG}
    worst = largest_differences(built_fmus["Disturbances"],
                                {"wave_model": wave_model, "wind_model": wind_model}, schedule,
                                ["disturbance_rudder", "heading_disturbance", "wave_elevation",
                                 "wind_yaw_moment", "relative_wind_angle"])
    print("Disturbances", wave_model, wind_model, "largest differences", worst)
    scale = {"wind_yaw_moment": 1e8}  # N m: relative tolerance 1e-12 on ~1e7 N m
    assert all(v < 1e-12 * scale.get(k, 1.0) for k, v in worst.items()), worst


@pytest.mark.parametrize("steering_step", [6.0, 8.0])
def test_autopilot(built_fmus, steering_step):
    def schedule(t):  # measured heading held on 2 s intervals (a multiple of every step)
        j = math.floor(t / 2.0 + 1e-9)
        return {"heading_measured": 0.5 * math.sin(0.05 * 2 * j)}
    worst = largest_differences(built_fmus["NfadAutopilot"],
                                {"heading_setpoint": 50 * DEG, "steering_step": steering_step}, schedule,
                                ["rudder_order", "energy_J", "steering_operations", "rudder_order_changes"])
    print("NfadAutopilot", steering_step, "largest differences", worst)
    assert max(worst.values()) == 0.0
