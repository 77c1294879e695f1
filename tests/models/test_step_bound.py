"""Each model bounds the work of one step (components/models/protocol.py MAX_STEP_WORK):
step_refusal(h) names h, the internal step and the limit once a step needs more than
MAX_STEP_WORK internal steps, steering instants or noise samples, and not below; advance
refuses such a step with ParameterError before changing anything."""
from __future__ import annotations

import pytest

from components.models.autopilot import NfadAutopilot
from components.models.disturbances import Disturbances
from components.models.errors import ParameterError
from components.models.maneuvering import ShipManeuvering
from components.models.protocol import MAX_STEP_WORK
from components.models.ship import ShipPlant

# model, what one unit of work is, how long it lasts at the start values (s)
CASES = {"ShipPlant": (ShipPlant, {}, "internal steps", 0.05),
         "ShipPlant with a rudder hold of 0.2 s": (ShipPlant, {"rudder_hold_interval": 0.2},
                                                   "internal steps", 1 / (1 / 0.05 + 1 / 0.2)),
         "ShipManeuvering": (ShipManeuvering, {}, "internal steps", 0.05),
         "NfadAutopilot": (NfadAutopilot, {}, "steering instants", 8.0),
         "Disturbances": (Disturbances, {}, "noise samples", 0.5)}


def made(case):
    cls, values, _, _ = CASES[case]
    model = cls()
    for name, value in values.items():
        setattr(model, name, value)
    model.initialize(0.0)
    return model


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_step_over_the_work_limit_is_refused_with_h_the_internal_step_and_the_limit(case):
    model = made(case)
    _, _, what, per = CASES[case]
    longest = MAX_STEP_WORK * per
    assert model.step_refusal(0.999 * longest) is None
    for h in (1.001 * longest, 1e6, 1e9, 1e300, float("inf")):
        reason = model.step_refusal(h)
        assert reason is not None, h
        assert f"h = {h:g} s" in reason and f"{what} of {per:g} s" in reason and str(MAX_STEP_WORK) in reason


@pytest.mark.parametrize("case", [c for c in sorted(CASES) if c != "Disturbances"])
def test_advance_refuses_a_step_over_the_work_limit_before_changing_anything(case):
    model = made(case)
    state = model.get_state()
    with pytest.raises(ParameterError, match=f"needs .* more than the {MAX_STEP_WORK}"):
        model.advance(0.0, 1e9)
    assert model.get_state() == state
    model.advance(0.0, 0.1)  # and it steps on
