"""Values checked against the modelDescription before anything runs: declared min/max (in
the variable's unit, after converting a value given with a unit) and the steering step
converted to its parameter's unit (s, ms, min; another quantity refused)."""
from __future__ import annotations

import dataclasses

import pytest

from cosim.core import model_description, simulation, system
from cosim.errors import ScenarioError
from tests.support.scenarios import build_scenario


def pid_alone(c_fmus, **parameters) -> dict:
    return {"name": "pid_alone", "stop_time": 1.0, "step": 0.1,
            "components": {"pid": {"fmu": str(c_fmus["PlainPidAutopilot"]), "parameters": parameters}},
            "logging": {"variables": ["pid.rudder_cmd_deg"]}}


@pytest.mark.parametrize("value, shown", [(-1.0, "-1.0"), ({"value": -0.01, "unit": "rad"}, "-0.01 rad = -0.572958 deg")])
def test_a_value_below_the_declared_minimum_is_refused_before_anything_runs(c_fmus, tmp_path, value, shown):
    out = tmp_path / "out"
    with pytest.raises(ScenarioError) as info:
        simulation.Simulation(build_scenario(pid_alone(c_fmus, limit_deg=value)), out=out)
    text = str(info.value)
    assert "components.pid.parameters.limit_deg" in text and shown in text, text
    assert "below its declared minimum 0 deg (PlainPidAutopilot.fmu)" in text, text
    assert text.count("\n") == 0 and not out.exists()


def test_a_value_inside_the_declared_range_is_accepted(c_fmus):
    s = system.build(build_scenario(pid_alone(c_fmus, limit_deg=0.0, sample_period=2.0)))
    assert {p.target.variable.name: p.value for p in s.parameters} == {"limit_deg": 0.0, "sample_period": 2.0}


def steering(c_fmus, parameter: str, step: float = 8.0) -> dict:
    data = pid_alone(c_fmus)
    data["steering"] = {"step": step, "component": "pid", "parameter": parameter}
    return data


def with_unit(monkeypatch, variable: str, unit: str):
    """The FMUs read as if ``variable`` declared ``unit``."""
    read = model_description.read

    def patched(path):
        interface = read(path)
        if variable in interface.variables:
            interface.variables[variable] = dataclasses.replace(interface.variables[variable], unit=unit)
        return interface
    monkeypatch.setattr(model_description, "read", patched)


@pytest.mark.parametrize("unit, expected", [("s", 8.0), ("ms", 8000.0), ("min", 8.0 / 60.0)])
def test_the_steering_step_is_converted_to_its_parameters_unit(c_fmus, monkeypatch, unit, expected):
    with_unit(monkeypatch, "sample_period", unit)
    s = system.build(build_scenario(steering(c_fmus, "sample_period")))
    assert s.steering.value == pytest.approx(expected, rel=1e-15)


def test_a_steering_parameter_of_another_quantity_is_refused(c_fmus):
    with pytest.raises(ScenarioError, match=r"steering.parameter.*'s' .*and 'deg' .*are different quantities"):
        system.build(build_scenario(steering(c_fmus, "limit_deg")))


def test_a_steering_step_of_zero_meets_a_declared_minimum_of_zero_in_any_unit(c_fmus, monkeypatch):
    with_unit(monkeypatch, "sample_period", "ms")
    data = steering(c_fmus, "sample_period", step=0.0)
    assert system.build(build_scenario(data)).steering.value == 0.0  # min = 0: allowed
