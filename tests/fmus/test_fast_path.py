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


@pytest.fixture
def logs():
    host.capture_logs()
    host.MESSAGES.clear()
    yield host.MESSAGES
    host.restore_logs()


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
