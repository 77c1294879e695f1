"""The scenario the live-run tests use (tests/cosim/live)."""
from __future__ import annotations

from .scenarios import loop_dict

SETPOINT = "autopilot.heading_setpoint"


def live_loop(stop_time=30.0, **top):
    """The course_change loop, logging what the live page plots, with its course-keeping metrics
    (whose setpoint_deg is how the heading set point is found)."""
    data = loop_dict(stop_time=stop_time, name="live_loop", **top)
    data["logging"]["variables"] += ["ship.rudder_angle", "ship.position_north", "ship.position_east"]
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order",
                                          "setpoint_deg": 50.0}}
    return data
