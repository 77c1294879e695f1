"""fmi2DoStep's currentCommunicationPoint must be where the FMU's time stands (FMI 2.0
section 4.2.2: the start time, then the end of the last step; going back needs
fmi2SetFMUstate). A jump forward or back is refused with fmi2Error and a message naming
both times, nothing changes, and the instance steps on from its own time; a host that sums
its step sizes (drift far below the tolerance) is accepted, and an FMU state restores the
time it was taken at. Before this rule ShipPlant and NfadAutopilot stepped from any time
and Disturbances, sent back in time, raised inside the model and stayed in the error state."""
from __future__ import annotations

import pytest

from tests.fmus.host import Instance, capture_logs, messages, restore_logs, status_of

NAMES = ["ShipPlant", "ShipManeuvering", "NfadAutopilot", "Disturbances"]


@pytest.fixture(scope="module", autouse=True)
def logs():
    capture_logs()
    yield
    restore_logs()


def outputs(inst):
    return inst.get_many([v.name for v in inst.md.modelVariables if v.causality == "output" and v.type == "Real"])


@pytest.mark.parametrize("name", NAMES)
def test_a_step_from_another_time_is_refused_and_the_instance_steps_on_from_its_own(built_fmus, name):
    inst = Instance(built_fmus[name], f"jump_{name}").initialize()
    try:
        assert status_of(inst.slave.doStep, 0.0, 0.1) == 0
        before = outputs(inst)
        for wrong in (5.0, 0.0, -3.0):
            n = len(messages(f"jump_{name}"))
            assert status_of(inst.slave.doStep, wrong, 0.1) == 3, wrong
            said = " ".join(m[2] for m in messages(f"jump_{name}")[n:])
            assert f"currentCommunicationPoint {wrong!r} s" in said and "the FMU's time is 0.1 s" in said, said
            assert outputs(inst) == before
        assert status_of(inst.slave.doStep, 0.1, 0.1) == 0
        t = 0.2
        for _ in range(50):  # a host that sums its steps: t drifts from k * h by rounding only
            assert status_of(inst.slave.doStep, t, 0.1) == 0
            t += 0.1
        assert abs(t - 5.2) > 0.0  # the summed time is not exactly 5.2, and was accepted
    finally:
        inst.close()


@pytest.mark.parametrize("name", ["ShipPlant", "Disturbances"])
def test_an_fmu_state_brings_back_the_time_it_was_taken_at(built_fmus, name):
    inst = Instance(built_fmus[name], f"state_{name}").initialize()
    try:
        assert status_of(inst.slave.doStep, 0.0, 0.1) == 0
        state = inst.slave.getFMUState()
        for t in (0.1, 0.2, 0.3):
            assert status_of(inst.slave.doStep, t, 0.1) == 0
        after_three = outputs(inst)
        inst.slave.setFMUState(state)
        assert status_of(inst.slave.doStep, 0.4, 0.1) == 3  # back at 0.1 s
        for t in (0.1, 0.2, 0.3):
            assert status_of(inst.slave.doStep, t, 0.1) == 0
        assert outputs(inst) == after_three
        inst.slave.freeFMUState(state)
    finally:
        inst.close()
