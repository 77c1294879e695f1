"""Messages in the user's words: scenario errors without pydantic's wording, unknown keys and
variable names with a "did you mean" only when a name is close (ranked by causality), unit
mismatches in unit names."""
from __future__ import annotations

import pytest

from cosim.core import model_description, system, units
from cosim.core.scenario import ScenarioError, from_dict, keys_at
from tests.support.scenarios import build_scenario, loop_dict

SOURCE = "scenarios/under_test.toml"


def refused(data: dict) -> str:
    with pytest.raises(ScenarioError) as info:
        from_dict(data, SOURCE)
    return str(info.value)


def test_a_rule_of_the_whole_file_is_said_without_pydantic_wording():
    text = refused(loop_dict(step=0.7))
    assert text.startswith(f"{SOURCE}: stop_time - start_time = 30.0 is not a whole number of steps of 0.7"), text
    assert "Value error" not in text and "(top level)" not in text


def test_an_unknown_key_suggests_the_close_known_key_at_its_place():
    data = loop_dict(stoptime=3)
    assert "unknown key 'stoptime'; did you mean stop_time?" in refused(data)
    data = loop_dict()
    data["components"]["ship"]["paramters"] = {}
    assert "unknown key 'components.ship.paramters'; did you mean parameters?" in refused(data)
    data = loop_dict()
    data["events"][0]["set"]["autopilot.heading_setpoint"]["unt"] = "deg"
    text = refused(data)
    assert "unknown key 'events[0].set.autopilot.heading_setpoint.unt'; did you mean unit?" in text, text


def test_an_unknown_key_far_from_any_lists_the_known_keys_instead():
    text = refused(loop_dict(colour="red"))
    assert "unknown key 'colour' (known keys here: " in text and "stop_time" in text and "did you mean" not in text


def test_a_value_that_fits_no_allowed_kind_gets_one_line_naming_the_kinds():
    data = loop_dict()
    data["components"]["ship"]["parameters"] = {"T": [1, 2]}
    text = refused(data)
    assert text.count("\n") == 0, text
    assert "key 'components.ship.parameters.T': expected a number" in text and "{ value = ..." in text


def test_keys_at_follows_the_scenario_models_through_lists_and_dicts():
    assert "assume_unit" in keys_at(("connections", 0)) and "from" in keys_at(("connections", 0))
    assert keys_at(("components", "ship")) == ["fmu", "parameters", "step"]
    assert keys_at(("components",)) == []  # the component names are the user's


def test_did_you_mean_only_names_close_variables_and_ranks_by_causality(fmus):
    ship = model_description.read(fmus / "ShipPlant.fmu")
    assert model_description.did_you_mean("rudder", ship.variables, "input") == "; did you mean rudder_order?"
    assert "rudder_angle" in model_description.did_you_mean("rudder", ship.variables, "output")
    assert "rudder_order" not in model_description.did_you_mean("rudder", ship.variables, "output")
    assert model_description.did_you_mean("velocity", ship.variables, "input") == ""  # nothing close: no noise
    assert model_description.did_you_mean("U", ship.variables) == ""
    assert model_description.did_you_mean("speeed", ship.variables) == "; did you mean speed?"
    assert model_description.did_you_mean("speeed", ship.variables, "input") == ""  # a parameter is no input


def test_a_connection_to_a_misspelled_input_suggests_the_input(fmus):
    data = loop_dict()
    data["connections"][0]["to"] = "ship.rudder"
    with pytest.raises(ScenarioError) as info:
        system.build(build_scenario(data, SOURCE), fmus)
    text = str(info.value)
    assert "connections[0] (autopilot.rudder_order -> ship.rudder).to: ship has no variable 'rudder'; " \
           "did you mean rudder_order?" in text, text


def test_a_unit_mismatch_is_said_in_unit_names():
    with pytest.raises(units.UnitError) as info:
        units.conversion("deg", {}, "m/s", {}, "connections[0] (a.x -> b.y)")
    text = str(info.value)
    assert "'deg' (in rad) and 'm/s' (in m.s-1) are different quantities" in text and "(0," not in text
