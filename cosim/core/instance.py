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
from typing import Callable

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2True,
    fmi2ValueReference,
)

from ..errors import FmuCallError
from . import archive
from .model_description import FmuInterface

# the C types of the batched accessors (String goes through fmpy's own methods)
_C_TYPE = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}
_LEVEL = {0: logging.INFO, 1: logging.WARNING, 2: logging.WARNING, 3: logging.ERROR, 4: logging.CRITICAL}
LOG = logging.getLogger("cosim.fmu")




# fmpy's logger proxy (which formats the FMU's printf-style messages) has ONE
# process-wide Python target, the one registered last: anything else in the process
# that registers its own (a test host, a script) redirects every FMU's messages. So a
# fresh callbacks struct (registering one struct twice chains it to itself) is
# registered at every instantiation, and kept alive as long as the process.
_STRUCTS: list = []
_LOGGER = None
_LAST_MESSAGE: dict = {}  # instance name -> last error text (for error reports)


def _dispatch(env, instance_name, status, category, message):
    name = (instance_name or b"").decode("utf-8", "replace")
    text = (message or b"").decode("utf-8", "replace")
    if status >= 3:
        # the error is raised with the FmuCallError of the call that failed, which carries this
        # text: logged at INFO (shown with -v), or a CLI user would read the message twice
        _LAST_MESSAGE[name] = text
        LOG.info("[%s] %s", name, text)
        return
    LOG.log(_LEVEL.get(status, logging.ERROR), "[%s] %s", name, text)


def _callbacks():
    global _LOGGER
    from fmpy.logging import addLoggerProxy
    if _LOGGER is None:
        _LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE()
    addLoggerProxy(byref(callbacks))
    _STRUCTS.append(callbacks)
    return callbacks


class Instance:
    """One FMU instance. ``state``: new, instantiated, initializing, stepping, discarded
    (a doStep returned Discard), error, fatal, closed."""

    def __init__(self, name: str, interface: FmuInterface, work_dir: Path, logging_on: bool = False):
        self.name = name
        self.interface = interface
        self.time = 0.0
        self.state = "new"
        self.dir = Path(work_dir) / name
        if self.dir.exists():
            shutil.rmtree(self.dir)
        archive.extract(interface.path, self.dir)  # checked against the zip-bomb limits again
        self.slave = FMU2Slave(guid=interface.guid, unzipDirectory=str(self.dir),
                               modelIdentifier=interface.model_identifier, instanceName=name)
        _LAST_MESSAGE.pop(name, None)  # an earlier instance of that name (another run) said it
        try:
            self.slave.instantiate(callbacks=_callbacks(), loggingOn=logging_on)
        except Exception as error:  # noqa: BLE001 - whatever instantiation raises becomes an FmuCallError
            self.state = "closed"
            detail = _LAST_MESSAGE.pop(name, "")
            try:
                self.slave.freeLibrary()
            except Exception:  # noqa: BLE001 - the first error is the one to report
                pass
            shutil.rmtree(self.dir, ignore_errors=True)
            raise FmuCallError(name, "fmi2Instantiate", 0.0, 3, detail or str(error)) from None
        self.state = "instantiated"
        self._do_step = self.slave._functions["fmi2DoStep"]  # the raw C function (no per-call wrapping)

    # ------------------------------------------------------------------ calls
    def _call(self, call: str, function, *args, getter: bool = False):
        self._usable(call, getter)
        try:
            return function(*args)
        except FMICallException as error:
            self._failed(call, int(error.status))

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
        if self.state != "stepping":
            self._usable("fmi2DoStep", getter=False)
        status = self._do_step(self.slave.component, time, step, fmi2True)
        if status > 1:
            self._failed("fmi2DoStep", status)
        self.time = time + step

    def _failed(self, call: str, status: int):
        """Record what a status above Warning means for later calls, and raise. FMI 2.0
        2.1.3: after Error only FreeInstance (and getters); after a Discard from DoStep
        also Terminate; after Fatal nothing. Pending (5) cannot come from a synchronous
        call: treated as an error."""
        self.state = "fatal" if status == 4 else "error" if status in (3, 5) else "discarded"
        raise FmuCallError(self.name, call, self.time, status, _LAST_MESSAGE.pop(self.name, "")) from None

    def _usable(self, call: str, getter: bool):
        """Raise the refusal of a call that FMI no longer allows in this state."""
        if self.state in ("fatal", "closed"):
            raise FmuCallError(self.name, call, self.time, 4 if self.state == "fatal" else 3,
                               f"refused: the instance is {self.state}")
        if self.state in ("error", "discarded") and not getter:
            raise FmuCallError(self.name, call, self.time, 3, "refused: the instance reported an error")

    def set(self, vtype: str, refs: list, values: list):
        if refs:
            self.writer(vtype, refs)(values)

    def get(self, vtype: str, refs: list) -> list:
        if not refs:
            return []
        return self.reader(vtype, refs)()

    def reader(self, vtype: str, refs: list) -> Callable[[], list]:
        """A getter for fixed value references, with its C arrays allocated once
        (fmpy's getReal builds two arrays per call; fmi-pitfalls item 12)."""
        if vtype == "String":
            def read_strings():
                values = self._call("fmi2GetString", self.slave.getString, list(refs), getter=True)
                return [v.decode() if isinstance(v, bytes) else v for v in values]
            return read_strings
        call, n = f"fmi2Get{vtype}", len(refs)
        function, component = self.slave._functions[call], self.slave.component
        vr, out = (fmi2ValueReference * n)(*refs), (_C_TYPE[vtype] * n)()

        def read():
            if self.state != "stepping":
                self._usable(call, getter=True)
            status = function(component, vr, n, out)
            if status > 1:
                self._failed(call, status)
            return out[:]
        return read

    def writer(self, vtype: str, refs: list) -> Callable[[list], None]:
        """A setter for fixed value references, with its C arrays allocated once."""
        if vtype == "String":
            return lambda values: self._call("fmi2SetString", self.slave.setString, list(refs), list(values))
        call, n = f"fmi2Set{vtype}", len(refs)
        function, component = self.slave._functions[call], self.slave.component
        vr, buffer = (fmi2ValueReference * n)(*refs), (_C_TYPE[vtype] * n)()

        def write(values):
            if self.state != "stepping":
                self._usable(call, getter=False)
            buffer[:] = values
            status = function(component, vr, n, buffer)
            if status > 1:
                self._failed(call, status)
        return write

    def close(self):
        """Terminate and free as far as FMI allows; after fmi2Fatal nothing is called."""
        if self.state == "fatal":
            LOG.warning("[%s] left as is after fmi2Fatal: no further call into it", self.name)
            self.state = "closed"
            return
        if self.state in ("stepping", "discarded"):  # FMI 2.0: not from initialization mode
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
