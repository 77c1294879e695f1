"""Tests for fmi_shim (status/logging shim around pythonfmu's FMU binary).

Builds tests/fmus/probe_slave/status_probe_slave.py with pythonfmu, installs
the compiled shim into the FMU and drives it through fmpy and ecospy.
"""
from __future__ import annotations

import shutil
import sys
import zipfile
from ctypes import byref
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from fmi_shim.install import INNER_NAME, compile_shim, install_shim  # noqa: E402

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    printLogMessage,
)
from fmpy.logging import addLoggerProxy  # noqa: E402

PROBE_SCRIPT = Path(__file__).resolve().parent / "probe_slave" / "status_probe_slave.py"
MODEL_ID = "StatusProbe"
OK, WARNING, DISCARD, ERROR, FATAL = range(5)

# --------------------------------------------------------------------------
# Host logger.  fmpy's ctypes logger cannot see the C varargs, so it must be
# wrapped in fmpy's native proxy (addLoggerProxy), which vsnprintf's the
# format + args.  The proxy keeps ONE process-wide Python target, so the
# fixture below restores fmpy's default logger afterwards.
# --------------------------------------------------------------------------
MESSAGES: list[tuple[str, int, str, str]] = []


def _record(env, instance_name, status, category, message):
    MESSAGES.append((
        (instance_name or b"").decode("utf-8", "replace"),
        int(status),
        (category or b"").decode("utf-8", "replace"),
        (message or b"").decode("utf-8", "replace"),
    ))


_LOGGER = fmi2CallbackLoggerTYPE(_record)
_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = _LOGGER
# hosts may leave the memory callbacks NULL; the shim gives the inner its own
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE()

_RESTORE_LOGGER = fmi2CallbackLoggerTYPE(printLogMessage)
_RESTORE = fmi2CallbackFunctions()
_RESTORE.logger = _RESTORE_LOGGER


def messages(instance=None, status=None):
    return [m for m in MESSAGES
            if (instance is None or m[0] == instance) and (status is None or m[1] == status)]


@pytest.fixture(scope="module")
def shimmed_fmu(tmp_path_factory):
    addLoggerProxy(byref(_CALLBACKS))
    work = tmp_path_factory.mktemp("status_shim")
    from pythonfmu.builder import FmuBuilder

    fmu = FmuBuilder.build_FMU(PROBE_SCRIPT, dest=work, canGetAndSetFMUstate=True,
                               canSerializeFMUstate=True)
    shim = compile_shim(work / "shim" / "status_shim.so")
    assert install_shim(fmu, shim) == MODEL_ID
    yield Path(fmu)
    addLoggerProxy(byref(_RESTORE))  # give fmpy its default logger back


@pytest.fixture(scope="module")
def unzipped(shimmed_fmu):
    md = fmpy.read_model_description(str(shimmed_fmu))
    directory = fmpy.extract(str(shimmed_fmu))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    yield md, directory, vrs
    shutil.rmtree(directory, ignore_errors=True)


def make_slave(unzipped, name, logging_on=False, init=True):
    md, directory, _ = unzipped
    slave = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                      modelIdentifier=MODEL_ID, instanceName=name)
    slave.instantiate(callbacks=_CALLBACKS, loggingOn=logging_on)
    if init:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
    return slave


def call_status(fn, *args):
    """Return the FMI status of an fmpy call (0 if it did not raise)."""
    try:
        fn(*args)
    except FMICallException as e:
        return e.status
    return OK


# --------------------------------------------------------------------------

def test_fmu_layout(shimmed_fmu, tmp_path):
    with zipfile.ZipFile(shimmed_fmu) as z:
        names = set(z.namelist())
        shim_bytes = z.read(f"binaries/linux64/{MODEL_ID}.so")
    assert f"binaries/linux64/{INNER_NAME}" in names
    assert f"binaries/linux64/{MODEL_ID}.so" in names
    # re-installing is idempotent: the inner is kept, only the shim replaced
    copy = tmp_path / "again.fmu"
    shutil.copy(shimmed_fmu, copy)
    install_shim(copy, compile_shim(tmp_path / "s.so"))
    with zipfile.ZipFile(copy) as z:
        assert sorted(z.namelist()) == sorted(names)
        assert z.read(f"binaries/linux64/{INNER_NAME}") != z.read(f"binaries/linux64/{MODEL_ID}.so")
        assert len(z.read(f"binaries/linux64/{MODEL_ID}.so")) == len(shim_bytes)


@pytest.mark.parametrize("logging_on", [False, True])
def test_invalid_parameter_gives_error_with_literal_percent(unzipped, logging_on):
    _, _, vr = unzipped
    name = f"param_{int(logging_on)}"
    s = make_slave(unzipped, name, logging_on=logging_on)
    try:
        assert call_status(s.setReal, [vr["k"]], [-1.0]) == ERROR
        assert s.getReal([vr["k"]]) == [1.0]  # value not applied
        errs = messages(name, ERROR)
        assert len(errs) == 1, MESSAGES
        _, _, category, text = errs[0]
        assert category == "logStatusError"
        assert "k" in text and "-1.0" in text
        assert "100% of negative" in text and "%%" not in text
        # a valid value afterwards is fine again
        assert call_status(s.setReal, [vr["k"]], [2.5]) == OK
        assert s.getReal([vr["k"]]) == [2.5]
        s.terminate()
    finally:
        s.freeInstance()


def test_ok_messages_follow_host_logging_flag(unzipped):
    _, _, vr = unzipped
    quiet = make_slave(unzipped, "quiet", logging_on=False)
    loud = make_slave(unzipped, "loud", logging_on=True)
    try:
        quiet.doStep(0.0, 0.1)
        loud.doStep(0.0, 0.1)
        assert messages("quiet", OK) == []
        ok = messages("loud", OK)
        assert ok and ok[-1][3] == "step to t=0.1 done (100% ok)"
        loud.setDebugLogging(False, [])
        n = len(messages("loud", OK))
        loud.doStep(0.1, 0.1)
        assert len(messages("loud", OK)) == n  # suppressed now
        # errors are still reported with logging off
        assert call_status(loud.setReal, [vr["k"]], [-3.0]) == ERROR
        assert messages("loud", ERROR)
        quiet.setDebugLogging(True, [])
        quiet.doStep(0.1, 0.1)
        assert messages("quiet", OK)
    finally:
        quiet.freeInstance()
        loud.freeInstance()


def test_do_step_status_mapping(unzipped):
    _, _, vr = unzipped
    s = make_slave(unzipped, "steps")
    try:
        s.doStep(0.0, 0.1)
        assert s.getReal([vr["y"]]) == pytest.approx([0.1])
        s.setReal([vr["mode"]], [1.0])
        assert call_status(s.doStep, 0.1, 0.1) == ERROR  # logged error + False
        assert "50% progress" in messages("steps", ERROR)[-1][3]
        s.setReal([vr["mode"]], [2.0])
        n_err = len(messages("steps", ERROR))
        assert call_status(s.doStep, 0.1, 0.1) == DISCARD  # silent False
        assert len(messages("steps", ERROR)) == n_err
        s.setReal([vr["mode"]], [0.0])
        s.doStep(0.1, 0.1)
        assert s.getReal([vr["y"]]) == pytest.approx([0.2])
        s.terminate()
    finally:
        s.freeInstance()


def test_fmu_state_roundtrip(unzipped):
    _, _, vr = unzipped
    s = make_slave(unzipped, "state")
    try:
        s.doStep(0.0, 0.1)
        state = s.getFMUstate()
        blob = s.serializeFMUstate(state)
        s.doStep(0.1, 0.1)
        assert s.getReal([vr["y"]]) == pytest.approx([0.2])
        s.setFMUstate(state)
        assert s.getReal([vr["y"]]) == pytest.approx([0.1])
        s.freeFMUstate(state)
        state2 = s.deSerializeFMUstate(blob)
        s.setFMUstate(state2)
        assert s.getReal([vr["y"]]) == pytest.approx([0.1])
        s.freeFMUstate(state2)
        s.terminate()
    finally:
        s.freeInstance()


def test_fatal_with_printf_conversions_then_dead(unzipped):
    _, _, vr = unzipped
    s = make_slave(unzipped, "fatal")
    s.setReal([vr["mode"]], [3.0])
    assert call_status(s.doStep, 0.0, 0.1) == FATAL
    fatal = messages("fatal", FATAL)
    # pythonfmu's own, unescaped message arrives literally (no printf)
    assert any("probe failure %s %s %n %d" in m[3] for m in fatal), MESSAGES
    n = len(messages("fatal", ERROR))
    assert call_status(s.getReal, [vr["y"]]) == ERROR
    assert call_status(s.doStep, 0.1, 0.1) == ERROR
    assert call_status(s.setReal, [vr["k"]], [1.0]) == ERROR
    assert call_status(s.terminate) == ERROR
    dead = messages("fatal", ERROR)[n:]
    assert len(dead) == 4
    assert all("instance is dead after an earlier fatal error; no further calls "
               "are made into it" in m[3] for m in dead)
    s.freeInstance()  # must not call into the freed Python objects


def test_instantiate_failure_reaches_host(unzipped):
    md, directory, _ = unzipped
    s = FMU2Slave(guid=md.guid, unzipDirectory=directory, modelIdentifier=MODEL_ID,
                  instanceName="explode")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=_CALLBACKS, loggingOn=False)
    got = [m for m in messages("explode") if m[1] >= ERROR]
    assert any("probe cannot import %s %n" in m[3] for m in got), MESSAGES
    s.freeLibrary()


def test_two_instances_are_independent(unzipped):
    _, _, vr = unzipped
    a = make_slave(unzipped, "inst_a")
    b = make_slave(unzipped, "inst_b")
    try:
        a.setReal([vr["k"]], [2.0])
        b.setReal([vr["k"]], [3.0])
        a.doStep(0.0, 0.5)
        b.doStep(0.0, 0.5)
        assert a.getReal([vr["y"]]) == pytest.approx([1.0])
        assert b.getReal([vr["y"]]) == pytest.approx([1.5])
        # an error in a does not leak into b's next call
        assert call_status(a.setReal, [vr["k"]], [-1.0]) == ERROR
        assert call_status(b.setReal, [vr["k"]], [4.0]) == OK
        assert all(m[0] == "inst_a" for m in messages(status=ERROR) if "inst_" in m[0])
        # a dies, b keeps working
        a.setReal([vr["mode"]], [3.0])
        assert call_status(a.doStep, 0.5, 0.5) == FATAL
        assert call_status(b.doStep, 0.5, 0.5) == OK
        assert b.getReal([vr["y"]]) == pytest.approx([3.5])
        assert call_status(a.getReal, [vr["y"]]) == ERROR
        b.terminate()
    finally:
        a.freeInstance()
        b.freeInstance()


def test_ecospy_host_steps_shimmed_fmu(shimmed_fmu):
    ecospy = pytest.importorskip("ecospy")
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("probe", str(shimmed_fmu), 0.1)
    sim = ecospy.EcosSimulation(structure=structure, step_size=0.1)
    try:
        sim.init()
        sim.step(3)
        assert sim.get_real("probe::y") == pytest.approx(0.3)
        sim.terminate()
    finally:
        sim.free()
