"""cosim.core.system.build: the scenario checked against the FMUs' modelDescriptions; every
problem is reported at once, naming the file, the component, the variable and what
was expected."""
from __future__ import annotations

import math

import pytest

from cosim.core import simulation, system
from cosim.core.scenario import ScenarioError
from tests.support.scenarios import build_scenario, loop_dict, read_columns, ship_alone_dict


@pytest.fixture
def check(fmus_dir, tmp_path):
    """check(data) -> the ScenarioError text of system.build (the scenario 'from' a file)."""
    path = tmp_path / "checked.toml"

    def _check(data: dict) -> str:
        sc = build_scenario(data, str(path), path)
        with pytest.raises(ScenarioError) as info:
            system.build(sc, fmus_dir)
        text = str(info.value)
        assert str(path) in text, text
        return text
    return _check


def test_the_loop_builds(fmus_dir):
    s = system.build(build_scenario(loop_dict()), fmus_dir)
    assert set(s.interfaces) == {"ship", "disturbances", "autopilot"}
    assert len(s.links) == 6 and all(link.convert.identity for link in s.links)
    assert s.multiples == {"ship": 1, "disturbances": 1, "autopilot": 1}
    (tick, settings), = s.events
    assert tick == 0 and settings[0].value == pytest.approx(math.radians(50.0), abs=1e-15)
    assert s.steering.value == 8.0 and s.steering.target.variable.name == "steering_step"


def test_missing_fmu_file(check):
    data = loop_dict()
    data["components"]["ship"]["fmu"] = "{fmus}/NoSuchShip.fmu"
    text = check(data)
    assert "components.ship.fmu" in text and "NoSuchShip.fmu" in text


def test_unknown_component(check):
    data = loop_dict()
    data["connections"][0]["from"] = "pilot.rudder_order"
    text = check(data)
    assert "connections[0]" in text and "no component 'pilot'" in text
    assert "autopilot, disturbances, ship" in text


def test_unknown_variable_suggests_names_that_contain_it(check):
    data = loop_dict()
    data["connections"][0]["from"] = "autopilot.rudder"
    text = check(data)
    assert "autopilot has no variable 'rudder'" in text
    assert "did you mean" in text and "rudder_order" in text


def test_unknown_variable_with_a_typo_suggests_the_close_name(check):
    data = loop_dict()
    data["connections"][0]["from"] = "autopilot.rudder_ordr"
    text = check(data)
    assert "no variable 'rudder_ordr'" in text
    assert "did you mean" in text and "rudder_order" in text


def test_output_to_output_is_refused_naming_both_ends(check):
    data = loop_dict()
    data["connections"].append({"from": "ship.heading", "to": "autopilot.rudder_order"})
    text = check(data)
    line = next(l for l in text.splitlines() if "connections[6]" in l)
    assert "ship.heading" in line and "autopilot.rudder_order" in line
    assert "causality output" in line and "ends at an input" in line


def test_input_to_input_is_refused_naming_both_ends(check):
    data = loop_dict()
    data["connections"].append({"from": "autopilot.heading_setpoint", "to": "disturbances.heading"})
    text = check(data)
    line = next(l for l in text.splitlines() if "connections[6]" in l)
    assert "autopilot.heading_setpoint" in line and "disturbances.heading" in line
    assert "causality input" in line and "starts at an output" in line


def test_type_mismatch(check):
    data = loop_dict()
    data["connections"].append({"from": "autopilot.steering_operations", "to": "ship.current_velocity_north"})
    text = check(data)
    assert "type Integer (autopilot.steering_operations)" in text
    assert "Real (ship.current_velocity_north [m/s])" in text


def test_an_input_fed_twice(check):
    data = loop_dict()
    data["connections"].append({"from": "ship.yaw_rate", "to": "ship.rudder_order"})
    text = check(data)
    assert "ship.rudder_order [rad] is already fed by autopilot.rudder_order [rad]" in text


def test_all_problems_at_once(check):
    data = loop_dict()
    data["connections"][0]["from"] = "pilot.rudder_order"
    data["connections"][1]["to"] = "ship.no_such_input"
    data["components"]["autopilot"]["step"] = 0.25
    text = check(data)
    assert len(text.splitlines()) == 3


def test_different_quantities_are_refused_naming_both_ends(check):
    data = loop_dict()
    data["connections"].append({"from": "ship.position_north", "to": "ship.current_velocity_north"})
    text = check(data)
    assert "ship.position_north [m] -> ship.current_velocity_north [m/s]" in text
    assert "'m' (in m) and 'm/s' (in m.s-1) are different quantities" in text


def test_a_parameter_in_an_unknown_unit(check):
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"rudder_limit": {"value": 35, "unit": "grad"}}
    text = check(data)
    assert "components.ship.parameters.rudder_limit" in text and "'grad'" in text


def test_parameter_of_the_wrong_type(check):
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"nonlinear_term": 3, "K": True}
    text = check(data)
    assert "ship.nonlinear_term is String, got 3 (int)" in text
    assert "ship.K is Real, got True (bool)" in text


def test_a_parameter_that_is_an_output(check):
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"heading": 0.1}
    assert "ship.heading [rad] has causality output" in check(data)


def test_parameter_units_are_converted(fmus_dir):
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"rudder_limit": {"value": 35, "unit": "deg"},
                                                "rudder_rate_limit": {"value": 5.0, "unit": "deg/s"}}
    s = system.build(build_scenario(data), fmus_dir)
    values = {p.target.variable.name: p.value for p in s.parameters}
    assert values["rudder_limit"] == pytest.approx(math.radians(35), rel=1e-15)
    assert values["rudder_rate_limit"] == pytest.approx(math.radians(5), rel=1e-15)


@pytest.mark.parametrize("step", [0.25, 0.05, 0.15])
def test_component_step_not_a_multiple_of_the_base_step(check, step):
    data = loop_dict()
    data["components"]["autopilot"]["step"] = step
    text = check(data)
    assert f"components.autopilot.step {step} is not an integer multiple of the base step 0.1" in text


def test_component_step_that_does_not_divide_the_run(check):
    data = loop_dict(30.0)
    data["components"]["autopilot"]["step"] = 0.7
    assert "components.autopilot.step 0.7 does not divide the run" in check(data)


def test_component_step_3h_is_accepted_despite_rounding(fmus_dir):
    data = loop_dict(30.0)
    data["components"]["autopilot"]["step"] = 0.3  # 0.3 / 0.1 = 2.9999999999999996
    assert system.build(build_scenario(data), fmus_dir).multiples["autopilot"] == 3


def test_event_on_a_fixed_parameter_after_t0(check, fmus_dir):
    data = loop_dict()
    data["events"].append({"time": 5.0, "set": {"ship.initial_heading": 0.1}})
    text = check(data)
    assert "events[1]" in text and "ship.initial_heading" in text and "fixed parameter" in text
    # at t = 0 it is still an initial value: accepted
    data["events"][-1]["time"] = 0.0
    system.build(build_scenario(data), fmus_dir)
    # a tunable one may change during the run
    data["events"][-1] = {"time": 5.0, "set": {"ship.K": 0.1}}
    system.build(build_scenario(data), fmus_dir)


def test_event_time_off_the_grid(check):
    data = loop_dict()
    data["events"].append({"time": 5.05, "set": {"ship.K": 0.1}})
    assert "events[1].time 5.05 is not a multiple of step 0.1" in check(data)


@pytest.mark.parametrize("order", [["disturbances", "ship"], ["disturbances", "ship", "autopilot", "bogus"],
                                   ["ship", "ship", "disturbances", "autopilot"]])
def test_jacobi_order_must_list_every_component_once(fmus_dir, order):
    with pytest.raises(ScenarioError, match="order"):
        system.build(build_scenario(loop_dict(order=order)), fmus_dir)


def test_a_duplicated_order_entry_does_not_change_the_physics(fmus_dir, tmp_path):
    results = {}
    for order in (["ship"], ["ship", "ship"]):
        data = ship_alone_dict(20.0, order=order, events=[
            {"time": 0.0, "set": {"ship.rudder_order": {"value": 10, "unit": "deg"}}}])
        try:
            sim = simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path / str(len(order)))
        except (ScenarioError, simulation.SimulationError):
            continue  # refusing it is a fix too
        results[len(order)] = read_columns(sim.result_csv)["ship.heading"][-1]
    assert len(results) < 2 or results[1] == results[2], results


def test_integer_values_must_fit_32_bits(fmus_dir):
    data = loop_dict()
    data["components"]["disturbances"]["parameters"] = {"wave_components": 2 ** 40}
    with pytest.raises(ScenarioError, match="wave_components.*32 bit"):
        system.build(build_scenario(data), fmus_dir)


def test_a_start_value_on_a_fed_input_is_refused(fmus_dir):
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"heading_disturbance": 0.1}
    with pytest.raises(ScenarioError, match=r"components\.ship\.parameters\.heading_disturbance: .*fed by "
                                            r"the connection from disturbances\.heading_disturbance"):
        system.build(build_scenario(data), fmus_dir)


def test_a_start_value_that_a_t0_event_overrides_is_refused(fmus_dir):
    data = loop_dict()
    data["components"]["autopilot"]["parameters"]["heading_setpoint"] = 0.2
    with pytest.raises(ScenarioError, match=r"autopilot\.heading_setpoint is also set at t0 by events\[0\]"):
        system.build(build_scenario(data), fmus_dir)


def test_a_start_value_of_the_steering_target_other_than_steering_step_is_refused_naming_both_keys(check):
    data = loop_dict()
    data["components"]["autopilot"]["parameters"]["steering_step"] = 2.0
    text = check(data)
    assert "components.autopilot.parameters.steering_step" in text and "steering.step" in text
    assert "= 2.0" in text and "8.0" in text


def test_a_t0_event_setting_the_steering_target_to_another_value_is_refused(check):
    data = loop_dict()
    data["events"][0]["set"]["autopilot.steering_step"] = 2.0
    assert "events[0].set.autopilot.steering_step" in check(data)


def test_the_steering_target_set_to_the_steering_step_elsewhere_is_accepted(fmus_dir):
    data = loop_dict()
    data["components"]["autopilot"]["parameters"]["steering_step"] = 8.0
    assert system.build(build_scenario(data), fmus_dir).steering.value == 8.0
