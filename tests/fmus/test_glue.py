"""The shared FMI glue (components/fmi/slave.py) driven directly in Python, with a
deliberately faulty model: no exception may leave a slave method (pythonfmu would turn
it into fmi2Fatal), every failure is logged as an error naming what failed, and '%'
is escaped. (That a logged error becomes fmi2Error is tested in test_status_shim.py.)"""
from __future__ import annotations

import math

import pytest
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from components.fmi import slave as glue
from components.models.errors import ParameterError


class FaultyModel:
    VARIABLES = [
        dict(name="gain", kind="parameter", unit="1", start=1.0, description="must be > 0"),
        dict(name="fail_at", kind="parameter", unit="s", start=1e9, variability="fixed",
             description="advance raises once t reaches this"),
        dict(name="u", kind="input", unit="rad", start=0.0, description="input"),
        dict(name="y", kind="output", unit="rad", start=0.0, description="output"),
    ]

    def __init__(self):
        self.gain, self.fail_at, self.u, self.y = 1.0, 1e9, 0.0, 0.0
        self.t = 0.0

    def validate(self):
        if not self.gain > 0:
            raise ParameterError("gain", self.gain, "must be > 0")

    def initialize(self, t0):
        self.validate()
        self.t = t0
        self.y = self.gain * self.u

    def advance(self, t, h):
        if t + h >= self.fail_at:
            raise ZeroDivisionError("100% broken %s")
        self.t = t + h
        self.y += self.gain * self.u * h

    def get_state(self):
        return {"t": self.t, "y": self.y}

    def set_state(self, state):
        self.t, self.y = state["t"], state["y"]


class FaultySlave(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        glue.attach(self, FaultyModel)

    def do_step(self, current_time, step_size):
        return glue.do_step(self, current_time, step_size)


glue.install(FaultySlave)


def errors(slave):
    return [m.msg for m in slave.log_queue if m.status == Fmi2Status.error]


def vr(slave, name):
    return next(v.value_reference for v in slave.vars.values() if v.name == name)


def started(**parameters):
    s = FaultySlave(instance_name="faulty")
    s.setup_experiment(0.0)
    s.enter_initialization_mode()
    for name, value in parameters.items():
        s.set_real([vr(s, name)], [value])
    s.exit_initialization_mode()
    return s


def test_exception_in_the_model_is_logged_not_raised():
    s = started(fail_at=1.0)
    assert s.do_step(0.0, 0.5) is True
    assert s.do_step(0.5, 0.5) is False  # raised inside the model
    [message] = errors(s)
    assert "do_step at t = 0.5 failed" in message and "ZeroDivisionError" in message
    assert "100%% broken %%s" in message  # escaped for pythonfmu's printf-style logger
    # FMI 2.0 4.2.4: after the failed step the slave is in state "error": no more stepping
    # (refused with an error logged, which the status shim turns into fmi2Error)
    s.do_step(1.0, 0.5)
    assert "fmi2DoStep is not allowed in state error" in errors(s)[-1]


def test_bad_values_are_refused_and_not_applied():
    s = FaultySlave(instance_name="faulty")
    s.enter_initialization_mode()
    for value in (0.0, -1.0, math.nan, math.inf):
        s.set_real([vr(s, "gain")], [value])
        assert s.get_real([vr(s, "gain")]) == [1.0]
    assert len(errors(s)) == 4 and all("gain" in e for e in errors(s))
    s.set_real([vr(s, "y")], [3.0])  # an output
    assert "cannot be set" in errors(s)[-1] and s.get_real([vr(s, "y")]) == [0.0]
    s.set_real([999], [1.0])  # an unknown value reference
    assert "unknown value reference 999" in errors(s)[-1]


def test_wrong_type_access_does_not_raise():
    s = started()
    assert s.get_integer([vr(s, "gain")]) == [0]  # gain is a Real
    assert "getInteger" in errors(s)[-1]
    s.set_string([vr(s, "u")], ["x"])
    assert "setString" in errors(s)[-1]


def test_fixed_parameter_refused_after_initialization_tunable_accepted():
    s = started()
    s.set_real([vr(s, "fail_at")], [5.0])
    assert "fixed parameter" in errors(s)[-1]
    s.set_real([vr(s, "gain")], [2.0])
    assert s.get_real([vr(s, "gain")]) == [2.0]


def test_initialization_error_is_logged():
    s = FaultySlave(instance_name="faulty")
    s.enter_initialization_mode()
    s.model.gain = -1.0  # bypassing the setter: exit_initialization_mode must catch it
    s.exit_initialization_mode()
    assert "exit_initialization_mode" in errors(s)[-1] and "gain" in errors(s)[-1]
    s.do_step(0.0, 0.1)  # still in initialization mode: refused
    assert "fmi2DoStep is not allowed in state initializationMode" in errors(s)[-1]


def test_state_holds_values_and_model_state():
    s = started(gain=2.0)
    s.set_real([vr(s, "u")], [1.0])
    s.do_step(0.0, 1.0)
    state = s._fmu_state_from_bytes(s._fmu_state_to_bytes(s._get_fmu_state()))
    s.set_real([vr(s, "u")], [5.0])
    s.do_step(1.0, 1.0)
    after = s.get_real([vr(s, "y")])
    s._set_fmu_state(state)
    assert s.get_real([vr(s, "u")]) == [1.0]
    s.set_real([vr(s, "u")], [5.0])
    s.do_step(1.0, 1.0)
    assert s.get_real([vr(s, "y")]) == after


def test_non_positive_step_is_refused_with_an_error_and_changes_nothing():
    s = started(gain=2.0)
    s.set_real([vr(s, "u")], [1.0])
    before = s.get_real([vr(s, "y")])
    for step in (0.0, -0.1, float("nan")):
        count = len(errors(s))
        s.do_step(0.0, step)  # True: see the do_step comment on fmi2Terminated
        assert len(errors(s)) == count + 1 and "communication step" in errors(s)[-1]
    assert s.get_real([vr(s, "y")]) == before
    s.do_step(0.0, 1.0)  # the instance still steps
