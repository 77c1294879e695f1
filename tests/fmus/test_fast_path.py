"""The status shim's fast path (fmi_shim/status_shim.c "Fast path", components/fmi/fast.py):
fmi2GetReal/GetInteger/SetReal/SetInteger/DoStep reach the slave's Python without
pythonfmu's C++ layer, and every guarantee of the FMUs holds on it. The rest of
tests/fmus and tests/chost run on the fast path too; these tests compare it with
pythonfmu's path (NFAD_FMU_NO_FAST_PATH=1, read by the shim at fmi2Instantiate)."""
from __future__ import annotations

import ctypes
import math
import sys
import threading

import pytest

from cosim.core import scenario, simulation
from cosim.core.recorder import read_csv
from tests.fmus import host

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def _pending():
    registry = sys.modules.get("_nfad_fmi_fastpath")
    return {} if registry is None else registry.pending


def _ship(built_fmus, name, stop=None):
    ship = host.Instance(built_fmus["ShipPlant"], name)
    ship.slave.setupExperiment(startTime=0.0, stopTime=stop)
    ship.slave.enterInitializationMode()
    ship.slave.exitInitializationMode()
    return ship


def test_the_shim_takes_each_instance_slave_on_the_fast_path_and_leaves_it_with_the_fast_path_off(
        built_fmus, monkeypatch):
    ship = host.Instance(built_fmus["ShipPlant"], "taken")
    assert threading.get_ident() not in _pending()  # the shim took the Port the slave announced
    ship.close()
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", "1")
    control = host.Instance(built_fmus["ShipPlant"], "left")
    assert _pending()[threading.get_ident()]().instance_name == "left"
    control.close()


def test_course_change_is_the_same_to_the_last_bit_on_the_fast_path_and_on_pythonfmus_path(
        built_fmus, tmp_path, monkeypatch):
    sc = scenario.load(ROOT / "scenarios" / "course_change.toml").model_copy(update={"stop_time": 60.0})
    fmus = built_fmus["ShipPlant"].parent
    fast = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "fast").result_csv)
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", "1")
    slow = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "slow").result_csv)
    assert len(fast["time"]) == len(slow["time"]) == 601
    assert fast.keys() == slow.keys()
    for column in fast:
        assert list(fast[column]) == list(slow[column]), column


@pytest.mark.parametrize("no_fast_path", ["", "1"])
def test_a_refused_value_while_stepping_is_fmi2Error_naming_the_variable_and_is_not_applied(
        built_fmus, logs, monkeypatch, no_fast_path):
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", no_fast_path)
    ship = _ship(built_fmus, "refuse")
    ship.slave.doStep(0.0, 0.1)
    ship.set("rudder_order", 0.1)
    assert host.status_of(ship.set, "rudder_order", math.nan) == 3
    assert ship.get("rudder_order") == 0.1
    assert any("refused rudder_order = nan" in m for _, status, m in logs if status == 3)
    ship.close()


@pytest.mark.parametrize("no_fast_path", ["", "1"])
def test_reads_and_steps_refused_by_the_state_table_are_fmi2Error_with_the_glues_message(
        built_fmus, logs, monkeypatch, no_fast_path):
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", no_fast_path)
    ship = host.Instance(built_fmus["ShipPlant"], "states")
    assert host.status_of(ship.get, "heading") == 3  # instantiated: no reads (FMI 2.0 4.2.4)
    assert host.status_of(ship.slave.doStep, 0.0, 0.1) == 3
    ship.slave.setupExperiment(startTime=0.0, stopTime=0.2)
    ship.slave.enterInitializationMode()
    ship.set("initial_heading", 0.3)
    assert ship.get("heading") == pytest.approx(0.3)  # initial outputs computed by the glue
    ship.slave.exitInitializationMode()
    assert host.status_of(ship.slave.doStep, 0.0, 0.1) == 0
    assert host.status_of(ship.slave.doStep, 0.1, 0.2) == 3  # past stopTime
    texts = [m for _, status, m in logs if status == 3]
    assert any("fmi2GetReal is not allowed in state instantiated" in m for m in texts)
    assert any("fmi2DoStep is not allowed in state instantiated" in m for m in texts)
    assert any("past the stopTime" in m for m in texts)
    ship.close()


@pytest.mark.parametrize("no_fast_path", ["", "1"])
def test_an_injected_discard_is_fmi2Discard_and_the_last_successful_time_is_the_failed_steps_start(
        built_fmus, logs, monkeypatch, no_fast_path):
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", no_fast_path)
    ship = host.Instance(built_fmus["ShipPlant"], "discard")
    ship.initialize({"fault_time": 0.2, "fault_kind": "discard"})
    assert host.status_of(ship.slave.doStep, 0.0, 0.1) == 0 == host.status_of(ship.slave.doStep, 0.1, 0.1)
    assert host.status_of(ship.slave.doStep, 0.2, 0.1) == 2
    when = ctypes.c_double(-1.0)
    status = ship.slave._functions["fmi2GetRealStatus"](ship.slave.component, 2, ctypes.byref(when))
    assert status == 0 and when.value == pytest.approx(0.2)
    assert host.status_of(ship.slave.doStep, 0.2, 0.1) == 3  # stepFailed: no further step
    assert any("fmi2DoStep is not allowed in state stepFailed" in m for _, _, m in logs)
    ship.close()


def test_the_fast_path_serves_the_new_slave_after_fmi2Reset(built_fmus):
    ship = _ship(built_fmus, "reset")
    ship.set("rudder_order", 0.2)
    for k in range(20):
        ship.slave.doStep(k * 0.1, 0.1)
    moved = ship.get("heading")
    ship.slave.reset()
    assert threading.get_ident() not in _pending()  # the new slave was taken
    ship.slave.setupExperiment(startTime=0.0)
    ship.slave.enterInitializationMode()
    ship.slave.exitInitializationMode()
    assert ship.get("heading") == 0.0 and ship.get("rudder_order") == 0.0
    ship.set("rudder_order", 0.2)
    for k in range(20):
        ship.slave.doStep(k * 0.1, 0.1)
    assert ship.get("heading") == moved
    ship.close()


@pytest.mark.parametrize("no_fast_path", ["", "1"])
def test_a_batch_of_inputs_with_one_refused_value_is_fmi2Error_and_the_other_values_are_applied(
        built_fmus, logs, monkeypatch, no_fast_path):
    monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", no_fast_path)
    ship = _ship(built_fmus, "batch")
    ship.slave.doStep(0.0, 0.1)
    refs = [ship.vars[n].valueReference for n in ("rudder_order", "disturbance_rudder", "heading_disturbance")]
    ship.slave.setReal(refs, [0.05, 0.01, 0.02])
    assert host.status_of(ship.slave.setReal, refs, [0.1, math.inf, 0.03]) == 3
    assert ship.get_many(["rudder_order", "disturbance_rudder", "heading_disturbance"]) == [0.1, 0.01, 0.03]
    assert ship.get("heading_measured") == ship.get("heading") + 0.03  # the outputs follow the inputs set
    assert [m for _, status, m in logs if status == 3] == ["batch: refused disturbance_rudder = inf: "
                                                           "must be a finite number"]
    ship.close()


# ------------------------------------------------------------------ the glue's side, in Python
class RangedModel:
    """Inputs with and without a declared range, an Integer input, a tunable parameter
    that the step warning depends on."""
    VARIABLES = [
        dict(name="limit", kind="parameter", unit="s", start=2.0, description="longest quiet step"),
        dict(name="u", kind="input", unit="rad", start=0.0, min=-1.0, max=1.0, description="ranged input"),
        dict(name="v", kind="input", unit="rad", start=0.0, description="free input"),
        dict(name="n", kind="input", type="integer", start=0, min=0, max=10, description="ranged count"),
        dict(name="y", kind="output", unit="rad", start=0.0, description="u + v + n"),
    ]

    def __init__(self):
        self.limit, self.u, self.v, self.n, self.y = 2.0, 0.0, 0.0, 0, 0.0
        self.refreshed = 0

    def validate(self):
        pass

    def initialize(self, t0):
        self.y = self.u + self.v + self.n

    def advance(self, t, h):
        self.y = self.u + self.v + self.n

    def refresh_outputs(self):
        self.refreshed += 1
        self.y = self.u + self.v + self.n

    def step_warning(self, h):
        return f"step {h:g} s is longer than {self.limit:g} s" if h > self.limit else None

    def get_state(self):
        return {}

    def set_state(self, state):
        pass


def _ranged_slave(name, stop=100.0):
    from pythonfmu import Fmi2Slave

    from components.fmi import slave as glue

    class RangedSlave(Fmi2Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            glue.attach(self, RangedModel)

        def do_step(self, current_time, step_size):
            return glue.do_step(self, current_time, step_size)
    glue.install(RangedSlave)
    s = RangedSlave(instance_name=name)
    s.setup_experiment(0.0, stop)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    return s


def _vr(slave, name):
    return next(v.value_reference for v in slave.vars.values() if v.name == name)


def _said(slave):
    said = [(int(m.status), m.msg) for m in slave.log_queue]
    slave.log_queue.clear()
    return said


@pytest.mark.parametrize("values", [(0.5, 2.0), (math.nan, 2.0), (1.5, -3.0), (-1.0, math.inf),
                                    (1e308, 1e308), (0.25, -0.25)])
def test_the_fast_input_writer_sets_and_refuses_exactly_what_the_glues_own_path_does(values):
    from components.fmi import fast
    quick, glue_path = _ranged_slave("ranged"), _ranged_slave("ranged")
    refs = (_vr(quick, "u"), _vr(quick, "v"))
    write = fast.Port(quick).writer("real", refs)
    assert write.__name__ == "write_inputs"  # the one-pass writer serves inputs
    assert write(values) is True
    glue_path.set_real(list(refs), list(values))
    for name in ("u", "v", "y", "refreshed"):
        assert getattr(quick.model, name) == getattr(glue_path.model, name), name
    assert _said(quick) == _said(glue_path)


@pytest.mark.parametrize("values", [(3,), (11,), (-1,), (0,)])
def test_the_fast_input_writer_checks_an_integer_inputs_declared_range_as_the_glue_does(values):
    from components.fmi import fast
    quick, glue_path = _ranged_slave("count"), _ranged_slave("count")
    refs = (_vr(quick, "n"),)
    assert fast.Port(quick).writer("integer", refs)(values) is True
    glue_path.set_integer(list(refs), list(values))
    assert quick.model.n == glue_path.model.n and quick.model.y == glue_path.model.y
    assert _said(quick) == _said(glue_path)
    assert (quick.model.n == values[0]) == (0 <= values[0] <= 10)


def test_the_fast_input_writer_changes_nothing_outside_step_complete_and_leaves_it_to_the_glue():
    from components.fmi import fast
    s = _ranged_slave("terminated")
    write = fast.Port(s).writer("real", (_vr(s, "u"),))
    s.terminate()
    assert write((0.5,)) is False and s.model.u == 0.0


def test_the_step_warning_is_asked_again_when_the_step_size_or_a_parameter_changes():
    s = _ranged_slave("warned")
    t = 0.0
    for h in (1.0, 1.0, 3.0, 3.0, 1.0):  # limit 2 s: only the 3 s step is long
        assert s.do_step(t, h)
        t += h
    warnings = [m for status, m in _said(s) if status == 1]
    assert warnings == ["warned: step 3 s is longer than 2 s"]
    s.set_real([_vr(s, "limit")], [0.5])  # the 1 s step is long now
    assert s.do_step(t, 1.0) and s.do_step(t + 1.0, 1.0)
    warnings = [m for status, m in _said(s) if status == 1]
    assert warnings == ["warned: step 1 s is longer than 0.5 s"]


def test_a_restored_fmu_state_brings_back_its_stop_time_for_the_steps_that_follow():
    short, other = _ranged_slave("short", stop=0.5), _ranged_slave("long")
    state = short._get_fmu_state()
    assert other.do_step(0.0, 1.0) and _said(other) == []  # stopTime 100 s
    other._set_fmu_state(state)
    assert other.do_step(0.0, 0.4) and _said(other) == []
    other.do_step(0.4, 0.2)
    assert any(status == 3 and "past the stopTime 0.5 s" in m for status, m in _said(other))
    assert other.model.y == 0.0
