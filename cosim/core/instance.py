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
from ctypes import CFUNCTYPE, _CFuncPtr, byref, c_double, c_int, c_size_t, c_void_p, cast, sizeof
from pathlib import Path
from typing import Callable, Optional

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
C_TYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}
_C_TYPE = C_TYPES
_LEVEL = {0: logging.INFO, 1: logging.WARNING, 2: logging.WARNING, 3: logging.ERROR, 4: logging.CRITICAL}
LOG = logging.getLogger("cosim.fmu")


def _raw(function):
    """An FMI function of fmpy's without its ctypes ``argtypes``, to be called with ctypes
    arguments made once (the component as c_void_p, arrays, c_size_t counts): ctypes
    then converts nothing per call. Measured (fmpy 0.3.32, CPython 3.11, this 2-core
    machine): fmi2GetReal of one value 1.44 us through fmpy's function, 0.78 us so.
    Something else in fmpy's table (a wrapper a test put there) is called as it is."""
    if not isinstance(function, _CFuncPtr):
        return function
    return CFUNCTYPE(c_int)(cast(function, c_void_p).value)


def _c_call(vtype: str, function, component, vr, n: int, data):
    """What cosim/core/batch.py needs to make a call itself: the type, the C function,
    the component's address, the value references, their number and the values' array;
    None if ``function`` is not a C function (then only the Python path can call it)."""
    if not isinstance(function, _CFuncPtr):
        return None
    return (vtype, function, component.value, vr, n, data)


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
        self._component = c_void_p(self.slave.component)
        self._do_step = _raw(self.slave._functions["fmi2DoStep"])
        # for cosim/core/batch.py: fmi2DoStep's C function and the component (None if not C)
        self.c_step = (self._do_step, self._component.value) if isinstance(self._do_step, _CFuncPtr) else None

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
        status = self._do_step(self._component, c_double(time), c_double(step), fmi2True)
        if status > 1:
            self._failed("fmi2DoStep", status)
        self.time = time + step

    def report_failure(self, call: str, status: int):
        """Raise the FmuCallError of ``call`` having returned ``status`` (above Warning) at
        ``self.time``, as a call made here would (cosim/core/batch.py's calls)."""
        self._failed(call, status)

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
        """A getter for fixed value references returning a list, with its C arrays
        allocated once (fmpy's getReal builds two arrays per call; fmi-pitfalls item 12)."""
        if vtype == "String":
            def read_strings():
                values = self._call("fmi2GetString", self.slave.getString, list(refs), getter=True)
                return [v.decode() if isinstance(v, bytes) else v for v in values]
            return read_strings
        out = (_C_TYPE[vtype] * len(refs))()
        fill = self.filler(vtype, refs, out)

        def read():
            fill()
            return out[:]
        return read

    def filler(self, vtype: str, refs: list, store, offset: int = 0) -> Callable[[], None]:
        """A getter for fixed value references that writes their values into ``store``
        from ``offset`` on: a ctypes array of the type's C type, which fmi2Get* fills in
        place (no copy), or a list for String."""
        n = len(refs)
        if vtype == "String":
            read_strings = self.reader(vtype, refs)

            def fill_strings():
                store[offset:offset + n] = read_strings()
            return fill_strings
        call, c_type = f"fmi2Get{vtype}", _C_TYPE[vtype]
        if store._type_ is not c_type:
            raise TypeError(f"{self.name}: {call} fills an array of {c_type.__name__}, not {store._type_.__name__}")
        if offset < 0 or offset + n > len(store):
            raise ValueError(f"{self.name}: {call} of {n} values does not fit at {offset} in {len(store)}")
        function, component = _raw(self.slave._functions[call]), self._component
        vr, count = (fmi2ValueReference * n)(*refs), c_size_t(n)
        out = (c_type * n).from_buffer(store, offset * sizeof(c_type))  # a view into store

        def fill():
            if self.state != "stepping":
                self._usable(call, getter=True)
            status = function(component, vr, count, out)
            if status > 1:
                self._failed(call, status)
        fill.c_call = _c_call(vtype, function, component, vr, n, out)
        return fill

    def writer(self, vtype: str, refs: list, gather: Optional[Callable] = None, store=None) -> Callable:
        """A setter for fixed value references, with its C arrays allocated once: the
        returned function takes the values, or, with ``gather``, takes nothing and sets
        ``gather(store)`` (a sequence of the values, e.g. an ``operator.itemgetter`` over
        the master's stored outputs)."""
        if vtype == "String":
            def write_strings(values=None):
                values = gather(store) if gather is not None else values
                self._call("fmi2SetString", self.slave.setString, list(refs), list(values))
            return write_strings
        call, n = f"fmi2Set{vtype}", len(refs)
        function, component = _raw(self.slave._functions[call]), self._component
        vr, count, buffer = (fmi2ValueReference * n)(*refs), c_size_t(n), (_C_TYPE[vtype] * n)()

        def write(values):
            if self.state != "stepping":
                self._usable(call, getter=False)
            buffer[:] = values
            status = function(component, vr, count, buffer)
            if status > 1:
                self._failed(call, status)
        if gather is None:
            return write

        def write_gathered():
            if self.state != "stepping":
                self._usable(call, getter=False)
            buffer[:] = gather(store)
            status = function(component, vr, count, buffer)
            if status > 1:
                self._failed(call, status)
        write_gathered.c_call = _c_call(vtype, function, component, vr, n, buffer)
        return write_gathered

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
