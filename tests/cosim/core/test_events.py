"""Timed events: values set at t take effect for the step that starts at t (the row
logged at t still shows the state before them)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.core import simulation, system
from cosim.core.scenario import ScenarioError
from tests.support.scenarios import build_scenario, loop_dict, pid_ship, read_columns, run, ship_alone_dict


def cols(data, fmus_dir, out):
    return {k: np.array(v) for k, v in read_columns(run(data, fmus_dir, out).result_csv).items()}


def test_rudder_order_step_at_10s(fmus_dir, tmp_path):
    data = ship_alone_dict(20.0)
    data["events"] = [{"time": 10.0, "set": {"ship.rudder_order": {"value": 10.0, "unit": "deg"}}}]
    data["logging"]["variables"].append("ship.rudder_order")
    c = cols(data, fmus_dir, tmp_path)
    t = c["time"]
    before, after = t <= 10.0 + 1e-9, t > 10.0 + 1e-9
    assert before.sum() == 101
    for name in ("ship.heading", "ship.yaw_rate", "ship.rudder_angle", "ship.rudder_order"):
        assert np.all(c[name][before] == 0.0), name
    assert np.all(c["ship.rudder_order"][after] == pytest.approx(math.radians(10.0), rel=1e-15))
    # first step after the event: the gear runs at its 5 deg/s limit for 0.1 s
    assert c["ship.rudder_angle"][101] == pytest.approx(math.radians(0.5), rel=1e-12)
    assert np.all(c["ship.yaw_rate"][after] > 0.0) and np.all(np.diff(c["ship.heading"][after]) > 0.0)


def test_a_tunable_parameter_changes_mid_run(fmus_dir, tmp_path):
    base = ship_alone_dict(20.0)
    base["events"] = [{"time": 0.0, "set": {"ship.rudder_order": {"value": 10.0, "unit": "deg"}}}]
    ref = cols(base, fmus_dir, tmp_path / "ref")
    changed = ship_alone_dict(20.0)
    changed["events"] = base["events"] + [{"time": 10.0, "set": {"ship.K": 0.16}}]
    c = cols(changed, fmus_dir, tmp_path / "K")
    upto = c["time"] <= 10.0 + 1e-9
    assert np.array_equal(c["ship.yaw_rate"][upto], ref["ship.yaw_rate"][upto])
    assert np.all(c["ship.yaw_rate"][~upto] > ref["ship.yaw_rate"][~upto])


def test_events_at_t0_are_initial_values(fmus_dir, tmp_path):
    data = ship_alone_dict(1.0)
    data["events"] = [{"time": 0.0, "set": {"ship.initial_heading": {"value": 90.0, "unit": "deg"}}},
                      {"time": 0.0, "set": {"ship.initial_yaw_rate": 0.001}}]
    c = cols(data, fmus_dir, tmp_path)
    assert c["ship.heading"][0] == pytest.approx(math.pi / 2, rel=1e-15)
    assert c["ship.yaw_rate"][0] == 0.001


def test_two_events_at_the_same_time_both_apply(fmus_dir):
    data = ship_alone_dict(20.0)
    data["events"] = [{"time": 5.0, "set": {"ship.rudder_order": 0.1}},
                      {"time": 5.0, "set": {"ship.K": 0.1, "ship.T": 20.0}}]
    s = system.build(build_scenario(data), fmus_dir)
    (tick, settings), = s.events
    assert tick == 50 and sorted(x.target.variable.name for x in settings) == ["K", "T", "rudder_order"]


def test_an_event_on_a_connected_input_is_refused_or_takes_effect(fmus_dir, c_fmus, tmp_path):
    plain = pid_ship(c_fmus)
    ref = cols(plain, fmus_dir, tmp_path / "ref")
    data = pid_ship(c_fmus)
    data["events"].append({"time": 5.0, "set": {"ship.rudder_order": {"value": -20.0, "unit": "deg"}}})
    try:
        c = cols(data, fmus_dir, tmp_path / "ev")
    except (ScenarioError, simulation.SimulationError):
        return  # refused: fine
    assert not np.array_equal(c["ship.heading"], ref["ship.heading"]), "the event had no effect"


def test_conditional_events_may_not_change_fixed_parameters(fmus_dir):
    data = loop_dict()
    data["events"].append({"when": {"variable": "ship.heading", "above": 0.01},
                           "set": {"disturbances.gust_covariance": 0.0}})
    with pytest.raises(ScenarioError, match="gust_covariance.*only tunable parameters and inputs"):
        system.build(build_scenario(data), fmus_dir)
