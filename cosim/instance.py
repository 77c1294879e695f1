"""One running FMU: fmpy's FMU2Slave with name-free batched access, log routing and the
FMI rules about what may still be called after an error.

After an FMU returns fmi2Error only fmi2FreeInstance (and getters) may follow; after a
Discard from fmi2DoStep (a failed step for this master) also fmi2Terminate; after
fmi2Fatal nothing at all (FMI 2.0, 2.1.3). Every call goes through ``_call``, which enforces that
and raises ``FmuCallError`` naming the instance, the call and the time.
"""
from __future__ import annotations

import logging
import shutil
from ctypes import byref
from pathlib import Path

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from .model_description import FmuInterface

STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
_LEVEL = {0: logging.INFO, 1: logging.WARNING, 2: logging.WARNING, 3: logging.ERROR, 4: logging.CRITICAL}
LOG = logging.getLogger("cosim.fmu")


class FmuCallError(RuntimeError):
    def __init__(self, instance: str, call: str, time: float, status: int, detail: str = ""):
        self.instance, self.call, self.time, self.status = instance, call, time, status
        text = f"FMU instance '{instance}': {call} at t = {time:g} s returned {STATUS.get(status, status)}"
        super().__init__(text + (f": {detail}" if detail else ""))


# fmpy's logger proxy (which formats the FMU's printf-style messages) has ONE
# process-wide Python target: register one dispatcher, once.
_CALLBACKS = None
_LAST_MESSAGE: dict = {}  # instance name -> last error text (for error reports)


def _dispatch(env, instance_name, status, category, message):
    name = (instance_name or b"").decode("utf-8", "replace")
    text = (message or b"").decode("utf-8", "replace")
    if status >= 3:
        _LAST_MESSAGE[name] = text
    LOG.log(_LEVEL.get(status, logging.ERROR), "[%s] %s", name, text)


def _callbacks():
    global _CALLBACKS
    if _CALLBACKS is None:
        from fmpy.logging import addLoggerProxy
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(_dispatch)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE()
        addLoggerProxy(byref(callbacks))
        _CALLBACKS = callbacks
    return _CALLBACKS


class Instance:
    """One FMU instance. ``state``: instantiated, initializing, stepping, error, fatal, closed."""

    def __init__(self, name: str, interface: FmuInterface, work_dir: Path, logging_on: bool = False):
        self.name = name
        self.interface = interface
        self.time = 0.0
        self.state = "new"
        self.dir = Path(work_dir) / name
        if self.dir.exists():
            shutil.rmtree(self.dir)
        fmpy.extract(str(interface.path), str(self.dir))
        self.slave = FMU2Slave(guid=interface.guid, unzipDirectory=str(self.dir),
                               modelIdentifier=interface.model_identifier, instanceName=name)
        try:
            self.slave.instantiate(callbacks=_callbacks(), loggingOn=logging_on)
        except Exception as error:
            self.state = "closed"
            detail = _LAST_MESSAGE.get(name, "")
            raise FmuCallError(name, "fmi2Instantiate", 0.0, 3, detail or str(error)) from None
        self.state = "instantiated"
        self._setters = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                         "Boolean": self.slave.setBoolean, "String": self.slave.setString}
        self._getters = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                         "Boolean": self.slave.getBoolean, "String": self.slave.getString}

    # ------------------------------------------------------------------ calls
    def _call(self, call: str, function, *args, getter: bool = False):
        if self.state == "fatal" or self.state == "closed":
            raise FmuCallError(self.name, call, self.time, 4 if self.state == "fatal" else 3,
                               f"refused: the instance is {self.state}")
        if self.state in ("error", "discarded") and not getter:
            raise FmuCallError(self.name, call, self.time, 3, "refused: the instance reported an error")
        try:
            return function(*args)
        except FMICallException as error:
            status = int(error.status)
            # FMI 2.0 2.1.3: after Error only FreeInstance (and getters); after a Discard from
            # DoStep also Terminate; after Fatal nothing
            self.state = "fatal" if status >= 4 else "error" if status == 3 else "discarded"
            raise FmuCallError(self.name, call, self.time, status, _LAST_MESSAGE.get(self.name, "")) from None

    def setup(self, start_time: float, stop_time: float):
        self.time = start_time
        self._call("fmi2SetupExperiment", lambda: self.slave.setupExperiment(
            startTime=start_time, stopTime=stop_time))
        self._call("fmi2EnterInitializationMode", self.slave.enterInitializationMode)
        self.state = "initializing"

    def exit_initialization(self):
        self._call("fmi2ExitInitializationMode", self.slave.exitInitializationMode)
        self.state = "stepping"

    def do_step(self, time: float, step: float):
        self.time = time
        self._call("fmi2DoStep", lambda: self.slave.doStep(currentCommunicationPoint=time,
                                                           communicationStepSize=step))
        self.time = time + step

    def set(self, vtype: str, refs: list, values: list):
        if refs:
            self._call(f"fmi2Set{vtype}", self._setters[vtype], refs, values)

    def get(self, vtype: str, refs: list) -> list:
        if not refs:
            return []
        values = self._call(f"fmi2Get{vtype}", self._getters[vtype], refs, getter=True)
        if vtype == "String":
            return [v.decode() if isinstance(v, bytes) else v for v in values]
        return list(values)

    def close(self):
        """Terminate and free as far as FMI allows; after fmi2Fatal nothing is called."""
        if self.state == "fatal":
            LOG.warning("[%s] left as is after fmi2Fatal: no further call into it", self.name)
            self.state = "closed"
            return
        if self.state in ("initializing", "stepping", "discarded"):
            try:
                self.slave.terminate()
            except FMICallException:
                pass
        if self.state != "closed":
            try:
                self.slave.freeInstance()
            except Exception:  # noqa: BLE001 - closing must not hide the first error
                pass
        self.state = "closed"
        shutil.rmtree(self.dir, ignore_errors=True)
