"""ModelStructure/InitialUnknowns (FMI 2.0 section 2.2.8): every output and calculated
parameter lists exactly the parameters and inputs it depends on at initialization,
confirmed by perturbing each known in initialization mode around several configurations
(each mode choice, with and without excited inputs) against the built FMUs."""
from __future__ import annotations

import itertools

import fmpy
import pytest

from components.fmi import fault
from components.fmi.variables import normalise
from components.models import autopilot, disturbances, ship
from fmicheck.dependencies import declared_initial, measured_initial

MODELS = {"ShipPlant": ship.ShipPlant, "Disturbances": disturbances.Disturbances,
          "NfadAutopilot": autopilot.NfadAutopilot}

# values that make the outputs respond (inputs off zero, sentinels replaced by numbers)
EXCITED = {
    "ShipPlant": [
        {"rudder_order": 0.2, "heading_disturbance": 0.05, "current_velocity_north": 0.3,
         "current_velocity_east": 0.2, "initial_yaw_rate": 0.01, "initial_rudder_angle": 0.05,
         "initial_heading": 0.3, "disturbance_rudder": 0.02},
        {"rudder_order": 0.055, "initial_rudder_angle": 0.05},  # the servo below its rate limit
        {"rudder_order": 0.7, "initial_rudder_angle": 0.6},  # the order beyond the rudder limit
    ],
    "Disturbances": [
        {"current_speed": 0.5, "current_direction": 0.7, "heading": 0.4, "significant_wave_height": 2.5,
         "rudder_moment_constant": 2.0, "wave_direction": 0.3},
        {"current_speed": 0.5, "current_direction": 0.7, "heading": 0.4, "current_moment_in_rudder": True},
    ],
    "NfadAutopilot": [{"heading_setpoint": 0.3, "heading_measured": 0.1, "yaw_rate": 0.01}],
}
# moves for knowns whose start value is a sentinel (-1 = "default")
ALTERNATIVES = {"Disturbances": {"rudder_moment_constant": [3.0], "significant_wave_height": [3.0]}}
# the choices that switch whole models on or off: combined with every other choice
GATES = {"ShipPlant": {"plant_model", "kt_source", "ship_preset", "nonlinear_term"},
         "Disturbances": {"wind_model", "wave_model"}, "NfadAutopilot": {"mode", "gain_source"}}


def configurations(name):
    specs = normalise(fault.table(MODELS[name]), name)
    alternatives = {s.name: list(s.choices) for s in specs if s.choices}
    alternatives.update(ALTERNATIVES.get(name, {}))
    choices = [(s.name, c) for s in specs if s.choices and s.name not in ("fault_kind",)
               for c in s.choices if c != s.start]
    excited = EXCITED[name]
    bases = [{}] + [dict(e) for e in excited]
    bases += [{a: x} for a, x in choices] + [dict(excited[0], **{a: x}) for a, x in choices]
    bases += [dict(excited[0], **{a: x, b: y}) for (a, x), (b, y) in itertools.combinations(choices, 2)
              if a != b and (a in GATES[name] or b in GATES[name])]
    return alternatives, bases


@pytest.fixture(scope="module")
def measured(built_fmus):
    cache = {}

    def get(name):
        if name not in cache:
            alternatives, bases = configurations(name)
            cache[name] = measured_initial(built_fmus[name], alternatives, bases)
        return cache[name]
    return get


@pytest.mark.parametrize("name", list(MODELS))
def test_every_initial_unknown_declares_its_dependencies_with_their_kind(built_fmus, name):
    md = fmpy.read_model_description(str(built_fmus[name]))
    listed = {u.variable.name for u in md.initialUnknowns}
    expected = {v.name for v in md.modelVariables if v.causality in ("output", "calculatedParameter")}
    assert listed == expected
    for unknown in md.initialUnknowns:
        assert unknown.dependencies is not None, unknown.variable.name
        assert unknown.dependenciesKind == ["dependent"] * len(unknown.dependencies)
        assert all(d.causality in ("parameter", "input") for d in unknown.dependencies)
    indices = [md.modelVariables.index(u.variable) for u in md.initialUnknowns]
    assert indices == sorted(indices)  # FMI 2.0 2.2.8: ordered by index


@pytest.mark.parametrize("name", list(MODELS))
def test_no_initial_unknown_depends_on_a_known_it_does_not_declare(built_fmus, measured, name):
    declared = declared_initial(fmpy.read_model_description(str(built_fmus[name])))
    hidden = {u: sorted(found - declared[u]) for u, found in measured(name).items() if found - declared[u]}
    assert hidden == {}


@pytest.mark.parametrize("name", list(MODELS))
def test_every_declared_initial_dependency_is_seen_by_perturbation(built_fmus, measured, name):
    declared = declared_initial(fmpy.read_model_description(str(built_fmus[name])))
    unseen = {u: sorted(deps - measured(name)[u]) for u, deps in declared.items() if deps - measured(name)[u]}
    assert unseen == {}
