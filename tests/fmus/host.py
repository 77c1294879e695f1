"""A tiny fmpy host for the FMU tests: instantiate, read/write by name, capture logs."""
from __future__ import annotations

import shutil
from ctypes import byref

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    printLogMessage,
)
from fmpy.logging import addLoggerProxy

MESSAGES: list[tuple[str, int, str]] = []  # (instance, status, message)


def _record(env, instance_name, status, category, message):
    MESSAGES.append(((instance_name or b"").decode(), int(status), (message or b"").decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_record)
_DEFAULT_LOGGER = fmi2CallbackLoggerTYPE(printLogMessage)
_KEEP_ALIVE = []  # every callbacks struct an instance may still point to


def _callbacks(logger):
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = logger
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE()
    _KEEP_ALIVE.append(callbacks)
    return callbacks


CALLBACKS = _callbacks(_LOGGER)


def capture_logs():
    """fmpy's logger proxy has one process-wide Python target, and registering a struct
    twice chains the proxy to itself: register a fresh struct each time and use it."""
    global CALLBACKS
    CALLBACKS = _callbacks(_LOGGER)
    addLoggerProxy(byref(CALLBACKS))


def restore_logs():
    addLoggerProxy(byref(_callbacks(_DEFAULT_LOGGER)))


def messages(instance=None, status=None):
    return [m for m in MESSAGES if (instance is None or m[0] == instance)
            and (status is None or m[1] == status)]


def status_of(fn, *args) -> int:
    try:
        fn(*args)
    except FMICallException as error:
        return error.status
    return 0


class Instance:
    """One FMU instance addressed by variable names."""

    def __init__(self, fmu_path, name, logging_on=False, unzip_dir=None):
        self.md = fmpy.read_model_description(str(fmu_path))
        self._own_dir = unzip_dir is None
        self.dir = unzip_dir or fmpy.extract(str(fmu_path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.name = name
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(callbacks=CALLBACKS, loggingOn=logging_on)  # the current struct

    def initialize(self, start_values=None, t0=0.0):
        self.slave.setupExperiment(startTime=t0)
        self.slave.enterInitializationMode()
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.slave.exitInitializationMode()
        return self

    def set(self, name, value):
        v = self.vars[name]
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                  "Boolean": self.slave.setBoolean, "String": self.slave.setString}[v.type]
        setter([v.valueReference], [value])

    def get(self, name):
        v = self.vars[name]
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        value = getter([v.valueReference])[0]
        return value.decode() if isinstance(value, bytes) else value

    def get_many(self, names):
        return [self.get(n) for n in names]

    def close(self):
        try:
            self.slave.terminate()
        except FMICallException:
            pass
        self.slave.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)
