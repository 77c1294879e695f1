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


# ------------------------------------------------------------------ the checks the shim makes in C
# Each test runs the same calls on the fast path (inputs checked and set in C, the common
# fmi2DoStep in C) and on pythonfmu's path (the glue's own methods) and asserts that both
# give the same statuses, values and log messages, to the character.
def _twins(monkeypatch, logs, run):
    """``run()`` (which returns what it observed) on the fast path, then on pythonfmu's
    path: [(observed, messages)] for both."""
    out = []
    for no_fast_path in ("", "1"):
        monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", no_fast_path)
        logs.clear()
        observed = run()
        out.append((observed, [(status, m) for who, status, m in logs if who == "twin"]))
    return out


def _model_classes(built_fmus, name="ShipPlant"):
    """The model classes ``name`` of the FMUs' bundled packages in this interpreter (one
    instantiation imports them; pythonfmu FMUs run in the host's interpreter)."""
    host.Instance(built_fmus["ShipPlant"], "importer").close()
    host.Instance(built_fmus["NfadAutopilot"], "importer").close()
    found = [getattr(m, name) for n, m in list(sys.modules.items())
             if n.startswith("nfad_") and ".models." in n and isinstance(getattr(m, name, None), type)
             and getattr(m, name).__module__ == n]
    assert found, f"no bundled model class {name}"
    return found


def _statuses(calls):
    return [host.status_of(fn, *args) for fn, *args in calls]


def _stepped(built_fmus, stop=None, start_values=None):
    ship = host.Instance(built_fmus["ShipPlant"], "twin")
    ship.slave.setupExperiment(startTime=0.0, stopTime=stop)
    ship.slave.enterInitializationMode()
    for name, value in (start_values or {}).items():
        ship.set(name, value)
    ship.slave.exitInitializationMode()
    ship.slave.doStep(0.0, 0.1)  # the glue checks this step size: the next ones may be done in C
    ship.slave.doStep(0.1, 0.1)
    return ship


def test_inputs_set_in_C_give_the_values_outputs_and_status_of_the_glues_own_path(built_fmus, logs, monkeypatch):
    names = ["rudder_order", "disturbance_rudder", "heading_disturbance"]

    def run():
        ship = _stepped(built_fmus)
        refs = [ship.vars[n].valueReference for n in names]
        seen = []
        for values in ([0.05, 0.01, 0.02], [-0.3, 0.0, 1e-300], [0.2, -0.01, -0.02]):
            seen.append(host.status_of(ship.slave.setReal, refs, values))
            seen.append(ship.get_many(names + ["heading_measured", "heading"]))
            seen.append(host.status_of(ship.slave.doStep, 0.2 + 0.1 * (len(seen) // 3), 0.1))
        seen.append(ship.get_many(names + ["heading_measured", "heading", "yaw_rate"]))
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said == []
    assert fast[1][3] == fast[1][4] + 0.02  # the outputs follow the inputs set (refresh_outputs)


@pytest.mark.parametrize("value", [0.7, -0.61, math.nan, -math.inf, 0.6, -0.6])
def test_an_inputs_declared_range_is_checked_in_C_with_the_glues_refusal_and_message(
        built_fmus, logs, monkeypatch, value):
    for cls in _model_classes(built_fmus):  # rudder_order declares -0.6 <= rudder_order <= 0.6
        monkeypatch.setattr(cls, "VARIABLES", [dict(v, min=-0.6, max=0.6) if v["name"] == "rudder_order" else v
                                               for v in cls.VARIABLES])

    def run():
        ship = _stepped(built_fmus)
        ship.set("rudder_order", 0.1)
        seen = [host.status_of(ship.set, "rudder_order", value), ship.get("rudder_order")]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    if -0.6 <= value <= 0.6:
        assert fast == [0, value] and fast_said == []
    else:
        assert fast == [3, 0.1]
        assert [m for _, m in fast_said] == [f"twin: refused rudder_order = {value!r}: " + (
            "must be a finite number" if not math.isfinite(value) else
            "must be <= 0.6" if value > 0 else "must be >= -0.6")]


def test_an_input_whose_attribute_refuses_the_value_is_left_to_the_glue_which_logs_the_traceback(
        built_fmus, logs, monkeypatch):
    def store(model, value):
        if value == 0.5:
            raise ValueError("no 50% disturbance here")
        model.__dict__["heading_disturbance"] = value
    for cls in _model_classes(built_fmus):
        monkeypatch.setattr(cls, "heading_disturbance",
                            property(lambda model: model.__dict__.get("heading_disturbance", 0.0), store),
                            raising=False)

    def run():
        ship = _stepped(built_fmus)
        refs = [ship.vars[n].valueReference for n in ("rudder_order", "heading_disturbance")]
        seen = [host.status_of(ship.slave.setReal, refs, [0.1, 0.25]),
                host.status_of(ship.slave.setReal, refs, [0.2, 0.5]),
                ship.get_many(["rudder_order", "heading_disturbance", "heading_measured"])]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    assert fast[:2] == [0, 3] and fast[2][:2] == [0.2, 0.25]
    (status, text), = fast_said
    assert status == 3 and text.startswith("twin: setReal heading_disturbance failed:\nTraceback")
    assert text.endswith("ValueError: no 50% disturbance here\n")


def test_a_refresh_of_the_outputs_that_raises_after_inputs_set_in_C_is_the_glues_error(
        built_fmus, logs, monkeypatch):
    def broken(model):
        raise RuntimeError("refresh broke at 100%")

    classes = _model_classes(built_fmus)

    def run():
        ship = _stepped(built_fmus)
        with monkeypatch.context() as patch:
            for cls in classes:
                patch.setattr(cls, "refresh_outputs", broken)
            seen = [host.status_of(ship.set, "rudder_order", 0.1)]
        seen += [host.status_of(ship.slave.doStep, 0.2, 0.1), ship.get("rudder_order")]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [3, 3, 0.1] and fast_said == slow_said
    texts = [m for _, m in fast_said]
    assert texts[0].startswith("twin: refresh outputs after setReal failed:\nTraceback (most recent call last):\n")
    assert "in broken" in texts[0] and texts[0].endswith("RuntimeError: refresh broke at 100%\n")
    assert "fmi2DoStep is not allowed in state error" in texts[1]


def test_inputs_of_a_model_without_refresh_outputs_are_set_in_C_as_the_glue_sets_them(
        built_fmus, logs, monkeypatch):
    def run():
        pilot = host.Instance(built_fmus["NfadAutopilot"], "twin").initialize()
        seen = []
        for k, (setpoint, heading) in enumerate([(0.1, 0.0), (0.1, 0.02), (-0.2, 0.05)]):
            seen.append(host.status_of(pilot.slave.setReal, [pilot.vars["heading_setpoint"].valueReference,
                                                             pilot.vars["heading_measured"].valueReference],
                                       [setpoint, heading]))
            seen.append(pilot.get_many(["heading_setpoint", "heading_measured", "rudder_order"]))
            seen.append(host.status_of(pilot.slave.doStep, 0.1 * k, 0.1))
        pilot.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    assert fast[-2][:2] == [-0.2, 0.05]


def test_inputs_after_a_restored_serialized_state_agree_on_both_paths(built_fmus, logs, monkeypatch):
    # the restored phase is read from JSON and mapped back to states.STEP_COMPLETE itself
    # (the shim's fast path tests it by identity): same statuses and values as the glue's path
    def run():
        ship = _stepped(built_fmus)
        state = ship.slave.getFMUstate()
        blob = ship.slave.serializeFMUstate(state)
        ship.slave.freeFMUstate(state)
        restored = ship.slave.deSerializeFMUstate(blob)
        ship.slave.doStep(0.2, 0.1)
        ship.slave.setFMUstate(restored)
        ship.slave.freeFMUstate(restored)
        seen = [host.status_of(ship.set, "rudder_order", 0.3), host.status_of(ship.set, "rudder_order", math.nan)]
        seen += [host.status_of(ship.slave.doStep, 0.2, 0.1), host.status_of(ship.slave.doStep, 0.3, 0.1)]
        seen += [ship.get_many(["rudder_order", "heading", "yaw_rate"])]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    assert fast[:4] == [0, 3, 0, 0] and fast[4][0] == 0.3


def test_steps_done_in_C_give_the_glues_values_and_last_successful_time(built_fmus, logs, monkeypatch):
    def run():
        ship = _stepped(built_fmus)
        ship.set("rudder_order", 0.2)
        seen = []
        for k in range(2, 40):
            seen.append(host.status_of(ship.slave.doStep, k * 0.1, 0.1))
            seen.append(ship.get_many(["heading", "yaw_rate", "rudder_angle"]))
        when = ctypes.c_double(-1.0)
        seen.append(ship.slave._functions["fmi2GetRealStatus"](ship.slave.component, 2, ctypes.byref(when)))
        seen.append(when.value)
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said == []
    assert fast[-2:] == [0, 0.1 * 39 + 0.1] and fast[-3][0] != 0.0


def test_a_step_from_the_wrong_time_is_refused_with_the_glues_message_and_changes_nothing(
        built_fmus, logs, monkeypatch):
    def run():
        ship = _stepped(built_fmus)
        before = ship.get_many(["heading", "yaw_rate"])
        seen = _statuses([(ship.slave.doStep, 0.5, 0.1), (ship.slave.doStep, 0.2 + 1e-6, 0.1)])
        seen += [ship.get_many(["heading", "yaw_rate"]) == before]
        seen += _statuses([(ship.slave.doStep, 0.2 + 1e-9, 0.1), (ship.slave.doStep, 0.3 + 1e-9, 0.1)])
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [3, 3, True, 0, 0] and fast_said == slow_said
    assert len(fast_said) == 2 and all("currentCommunicationPoint" in m for _, m in fast_said)


def test_a_step_of_the_checked_size_past_the_stop_time_is_refused_as_the_glue_refuses_it(
        built_fmus, logs, monkeypatch):
    def run():
        ship = _stepped(built_fmus, stop=0.35)
        seen = _statuses([(ship.slave.doStep, 0.2, 0.1), (ship.slave.doStep, 0.3, 0.1),
                          (ship.slave.doStep, 0.3, 0.05)])
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [0, 3, 0] and fast_said == slow_said
    assert [m for _, m in fast_said] == ["twin: fmi2DoStep refused: the step from t = 0.3 s by "
                                         "0.1 s ends past the stopTime 0.35 s given to fmi2SetupExperiment "
                                         "(FMI 2.0 section 2.1.6); nothing changed"]


@pytest.mark.parametrize("t, h", [(0.2, math.nan), (math.nan, 0.1), (0.2, math.inf), (0.2, -0.1), (0.2, 0.0)])
def test_a_non_finite_or_non_positive_step_is_refused_by_the_glue_on_both_paths(
        built_fmus, logs, monkeypatch, t, h):
    def run():
        ship = _stepped(built_fmus)
        seen = _statuses([(ship.slave.doStep, t, h), (ship.slave.doStep, 0.2, 0.1)])
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [3, 0] and fast_said == slow_said
    assert len(fast_said) == 1 and "must be finite and > 0" in fast_said[0][1]


def test_a_new_step_size_or_a_parameter_set_sends_the_step_to_the_glue_which_checks_it_again(
        built_fmus, logs, monkeypatch):
    def run():
        ship = _stepped(built_fmus)
        t, seen = 0.2, []
        for h in (0.1, 0.3, 0.3, 2000.0, 0.1):
            seen.append(host.status_of(ship.slave.doStep, t, h))
            t += h if seen[-1] == 0 else 0.0
        seen.append(host.status_of(ship.set, "K", 0.1))
        seen += [host.status_of(ship.slave.doStep, t, 0.1), ship.get_many(["heading", "yaw_rate", "nomoto_K"])]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said


def test_a_fault_armed_for_later_sends_every_step_to_the_glue_and_strikes_on_time(built_fmus, logs, monkeypatch):
    def run():
        ship = _stepped(built_fmus, start_values={"fault_time": 0.5, "fault_kind": "error"})
        seen = _statuses([(ship.slave.doStep, 0.1 * k, 0.1) for k in range(2, 7)])
        seen += [ship.get("heading")]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast[:5] == [0, 0, 0, 3, 3] and fast_said == slow_said
    assert "injected fault (error) at t = 0.5 s" in fast_said[0][1]


@pytest.mark.parametrize("error", ["ParameterError", "RuntimeError"])
def test_a_model_advance_that_raises_in_a_step_done_in_C_is_the_glues_error_with_its_message(
        built_fmus, logs, monkeypatch, error):
    classes = _model_classes(built_fmus)

    def run():
        ship = _stepped(built_fmus)
        with monkeypatch.context() as patch:
            for cls in classes:
                errors = sys.modules[cls.__module__.rsplit(".", 1)[0] + ".errors"]  # the FMU's own

                def advance(model, t, h, errors=errors):
                    if error == "ParameterError":
                        raise errors.ParameterError("sea", t, "boiled over (100%)")
                    raise RuntimeError(f"the sea boiled over at {t!r} s (100%)")
                patch.setattr(cls, "advance", advance)
            seen = _statuses([(ship.slave.doStep, 0.2, 0.1)])
        seen += _statuses([(ship.slave.doStep, 0.2, 0.1)])
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [3, 3] and fast_said == slow_said
    text = fast_said[0][1]
    if error == "ParameterError":
        assert text == "twin: do_step at t = 0.2: sea = 0.2: boiled over (100%)"
    else:
        assert text.startswith("twin: do_step at t = 0.2 failed:\nTraceback (most recent call last):\n")
        assert "in advance" in text and "in do_step" not in text
        assert text.endswith("RuntimeError: the sea boiled over at 0.2 s (100%)\n")
    assert "fmi2DoStep is not allowed in state error" in fast_said[1][1]


def test_values_read_in_C_are_the_glues_in_every_phase_a_host_may_read_them(built_fmus, logs, monkeypatch):
    names = ["heading", "yaw_rate", "heading_measured", "rudder_angle"]

    def run():
        ship = host.Instance(built_fmus["ShipPlant"], "twin")
        seen = [host.status_of(ship.get, "heading")]  # instantiated: refused
        ship.slave.setupExperiment(startTime=0.0)
        ship.slave.enterInitializationMode()
        ship.set("initial_heading", 0.3)
        seen += [ship.get_many(names)]  # initialization mode: the glue computes the outputs first
        ship.slave.exitInitializationMode()
        ship.set("rudder_order", 0.2)
        for k in range(5):
            ship.slave.doStep(0.1 * k, 0.1)
            seen += [ship.slave.getReal([ship.vars[n].valueReference for n in names]),
                     ship.get("rudder_hold_samples"), ship.get("heading")]
        ship.slave.terminate()
        seen += [ship.get_many(names), ship.get("rudder_hold_samples")]  # terminated: still readable
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    assert fast[0] == 3 and fast[1][0] == pytest.approx(0.3)
    assert [m.split(" (")[0] for _, m in fast_said] == ["twin: fmi2GetReal is not allowed in state instantiated",
                                                       "twin: fmi2Terminate is not allowed in state terminated"]


def test_a_value_that_is_not_a_number_is_left_to_the_glue_which_logs_the_error(built_fmus, logs, monkeypatch):
    classes = _model_classes(built_fmus)

    def run():
        ship = _stepped(built_fmus)
        with monkeypatch.context() as patch:
            for cls in classes:
                patch.setattr(cls, "heading_measured", property(lambda model: "north", lambda model, value: None),
                              raising=False)
            seen = [host.status_of(ship.slave.getReal, [ship.vars[n].valueReference
                                                        for n in ("heading", "heading_measured")])]
        seen += [ship.get("heading_measured") == ship.get("heading")]
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow == [3, True] and fast_said == slow_said
    assert fast_said[0][1].startswith("twin: getReal failed:\nTraceback")
    assert fast_said[0][1].endswith("ValueError: could not convert string to float: 'north'\n")


def test_a_refused_step_leaves_the_last_successful_time_at_the_last_step_that_succeeded(built_fmus, logs,
                                                                                        monkeypatch):
    # the glue refuses a step from another time than the FMU's by logging an error (fmi2Error,
    # the instance goes on from its own time); pythonfmu records fmi2LastSuccessfulTime from
    # do_step's return, which took the refused step for a successful one (0.6 s here)
    def run():
        ship = _stepped(built_fmus)  # steps to 0.2 s
        seen = [host.status_of(ship.slave.doStep, 0.5, 0.1)]
        when = ctypes.c_double(-1.0)
        seen.append(ship.slave._functions["fmi2GetRealStatus"](ship.slave.component, 2, ctypes.byref(when)))
        seen.append(when.value)
        seen.append(host.status_of(ship.slave.doStep, 0.2, 0.1))
        seen.append(ship.slave._functions["fmi2GetRealStatus"](ship.slave.component, 2, ctypes.byref(when)))
        seen.append(when.value)
        ship.close()
        return seen
    (fast, fast_said), (slow, slow_said) = _twins(monkeypatch, logs, run)
    assert fast == slow and fast_said == slow_said
    assert fast == [3, 0, pytest.approx(0.2), 0, 0, pytest.approx(0.3)]
