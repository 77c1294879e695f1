"""The metric kinds a scenario's ``[metrics.KIND]`` may name: the one table of their keys
(required, optional) and of the headline metrics that tables and the CLI show.
``cosim.analysis.evaluate.EVALUATORS`` computes each kind (a test checks both name the same
kinds); the metrics themselves are in ``cosim.analysis.metrics``."""
from __future__ import annotations

from typing import NamedTuple


class MetricKind(NamedTuple):
    required: frozenset  # keys a [metrics.KIND] table must have
    optional: frozenset  # keys it may have
    headline: tuple      # result keys shown in tables, in this order


METRIC_KINDS = {
    "course_keeping": MetricKind(
        frozenset({"heading", "rudder"}), frozenset({"setpoint_deg", "change_time", "updates"}),
        ("J_deg2", "steering_operations", "rudder_changes", "integral_delta_sq_rad2s", "rudder_travel_rad",
         "overshoot_deg", "rise_time_s", "settling_time_s", "heading_rms_deg")),
    "turning_circle": MetricKind(
        frozenset({"heading", "north", "east", "length"}), frozenset({"execute_time"}),
        ("advance_m", "transfer_m", "tactical_diameter_m", "steady_turning_diameter_m", "advance_L",
         "transfer_L", "tactical_diameter_L", "time_to_90deg_s", "time_to_180deg_s", "time_to_360deg_s")),
    "zigzag": MetricKind(
        frozenset({"heading", "rudder", "angle_deg"}), frozenset({"north", "east"}),
        ("first_overshoot_deg", "second_overshoot_deg", "initial_turning_time_s", "time_to_check_yaw_s",
         "period_s")),
    "pullout": MetricKind(
        frozenset({"heading", "yaw_rate", "release_time"}), frozenset({"north", "east"}),
        ("residual_yaw_rate_deg_s", "time_constant_s", "yaw_rate_at_release_deg_s")),
}
METRIC_SIGNALS = {"heading", "rudder", "north", "east", "yaw_rate", "updates"}  # keys naming logged columns
# the unit the metrics compute in, for each signal key; a column in another unit of the
# same quantity (deg, deg/s, km, ...) is converted; "updates" (a counter) takes any unit
METRIC_UNITS = {"heading": "rad", "rudder": "rad", "north": "m", "east": "m", "yaw_rate": "rad/s"}
METRIC_QUANTITY = {"rad": "an angle", "m": "a length", "rad/s": "an angular rate"}

# views of METRIC_KINDS
METRIC_KEYS = {kind: (set(k.required), set(k.optional)) for kind, k in METRIC_KINDS.items()}
HEADLINE = {kind: list(k.headline) for kind, k in METRIC_KINDS.items()}
