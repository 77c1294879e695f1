"""Drives one FMI 2.0 co-simulation FMU through raw C calls (ctypes), one abstract action
at a time, and reports each call's status. Any FMU: only its modelDescription is read.

Used inside a child process (``fmicheck.child``): a crash or a hang takes the child down,
never the checker.
"""
from __future__ import annotations

import ctypes
import itertools
import shutil
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_void_p
from pathlib import Path

import fmpy
from fmpy.fmi1 import printLogMessage
from fmpy.fmi2 import (
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2String,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy

FMI2_CO_SIMULATION = 1
FMI2_TERMINATED = 3  # fmi2StatusKind fmi2Terminated
FMI2_LAST_SUCCESSFUL_TIME = 2
STOP_STEPS = 5  # a defined stopTime lies this many communication steps after the start
GARBAGE = b"\x00\x01 not a serialized FMU state {"

# fmpy's logger proxy (fmpy 0.3.32 logging.so: addLoggerProxy stores the struct's logger in
# ONE process-wide static, s_logger, and replaces it by the proxy) calls the logger
# registered last for every FMU in the process, fmpy's own default callbacks included.
# A logger owned by a Driver was freed with it while s_logger still pointed to it: the
# next message of any fmpy instance in the process called a freed ctypes callback
# (segfault in logMessage -> _CallPythonObject, 5 of 5 runs of a Driver freed then an
# FMU2Slave logging an error; in pytest: test_model_structure after a Driver test).
# So the Driver's logger is one module-level callback, alive as long as the process,
# that routes by componentEnvironment to the live Driver's message list; a message for
# no live Driver (fmpy's default callbacks) goes where fmpy's default sends it.
_SINKS: dict[int, list] = {}  # componentEnvironment -> that Driver's messages
_KEYS = itertools.count(1)
_KEEP: list = []  # every callbacks struct an instance may point to (never freed)


def _route(env, instance, status, category, message):
    sink = _SINKS.get(env or 0)
    if sink is None:
        printLogMessage(env, instance or b"", status, category, message or b"")
    else:
        sink.append((int(status), (message or b"").decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_route)


def _callbacks(key: int) -> fmi2CallbackFunctions:
    """A fresh struct (fmpy's proxy chains a struct registered twice to itself), routed
    to ``key``, registered with the proxy and kept for the process's life."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE()
    callbacks.componentEnvironment = key
    addLoggerProxy(byref(callbacks))
    _KEEP.append(callbacks)
    return callbacks


_C = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean, "String": fmi2String}


def _cast(vtype: str, text):
    if vtype == "Real":
        return float(text)
    if vtype == "Integer":
        return int(text)
    if vtype == "Boolean":
        return 1 if str(text).lower() in ("true", "1") else 0
    return ("" if text is None else str(text)).encode("utf-8")


def resource_location(folder: Path, form):
    """The URI of ``folder`` in one of the forms FMI 2.0 (2.1.5) and RFC 8089 allow."""
    if form is None:
        return None
    uri = folder.resolve().as_uri()  # file:///abs/path, non-ASCII percent-encoded as UTF-8
    path = uri[len("file://"):]
    forms = {"file:///": uri, "file:/": "file:" + path, "file://localhost/": "file://localhost" + path}
    if form not in forms:
        raise ValueError(f"unknown resource location form {form!r}: one of {', '.join(forms)}")
    return forms[form]


class Variables:
    """The variables of a modelDescription that the actions use, grouped by role."""

    def __init__(self, md):
        self.by_name = {v.name: v for v in md.modelVariables}
        settable = [v for v in md.modelVariables if v.start is not None]
        self.inputs = [v for v in settable if v.causality == "input"]
        params = [v for v in settable if v.causality == "parameter"]
        self.tunable = [v for v in params if v.variability == "tunable"][:1]
        self.fixed = [v for v in params if v.variability == "fixed"][:1]
        self.readable = {t: [v for v in md.modelVariables if v.type == t] for t in _C}

    def available(self, action: str) -> bool:
        base = action.split(":")[0]
        if base == "SetInputs":
            return bool(self.inputs)
        if base == "SetTunableParameter":
            return bool(self.tunable)
        if base == "SetFixedParameter":
            return bool(self.fixed)
        if base.startswith("Get") and base[3:] in _C:
            return bool(self.readable[base[3:]])
        return True


class Driver:
    """One instance of one FMU; ``do(action)`` -> a record (dict) of what happened."""

    def __init__(self, fmu_path, start_values=None, logging_on=False, step_size=None, unzip_dir=None,
                 instance_name="fmicheck", resource_form="file:///"):
        """``instance_name`` None passes NULL; ``resource_form`` is how the resources folder
        is written (FMI 2.0 2.1.5, RFC 8089): "file:///" (fmpy's form, percent-encoded),
        "file:/", "file://localhost/", or None for a NULL resourceLocation."""
        self.md = fmpy.read_model_description(str(fmu_path))
        if self.md.coSimulation is None:
            raise ValueError(f"{fmu_path}: not a co-simulation FMU")
        self.cs = self.md.coSimulation
        self.dir = Path(unzip_dir or fmpy.extract(str(fmu_path)))
        self.vars = Variables(self.md)
        library = self.dir / "binaries" / fmpy.platform / (self.cs.modelIdentifier + fmpy.sharedLibraryExtension)
        self.lib = ctypes.CDLL(str(library))
        self._declare()
        self.messages: list[tuple[int, str]] = []
        self._key = next(_KEYS)
        _SINKS[self._key] = self.messages
        self.callbacks = _callbacks(self._key)
        de = self.md.defaultExperiment
        self.h = float(step_size or (de.stepSize if de is not None and de.stepSize else 0.1))
        self.start = 0.0
        self._reset_context()
        self.snapshots: list[tuple[c_void_p, dict]] = []
        self.resource_location = resource_location(self.dir / "resources", resource_form)
        self.c = self.lib.fmi2Instantiate(None if instance_name is None else instance_name.encode(),
                                          FMI2_CO_SIMULATION, self.md.guid.encode(),
                                          None if self.resource_location is None else self.resource_location.encode(),
                                          byref(self.callbacks), 0, 1 if logging_on else 0)
        if not self.c:
            self.c = None
            _SINKS.pop(self._key, None)
            raise RuntimeError(f"{fmu_path}: fmi2Instantiate returned NULL: "
                               + "; ".join(m for _, m in self.messages))
        for name, value in (start_values or {}).items():
            status = self._set([self.vars.by_name[name]], [value])
            if status > 1:
                raise RuntimeError(f"{fmu_path}: setting start value {name} = {value!r} returned "
                                   f"status {status}: " + "; ".join(m for _, m in self.messages))
        self.messages.clear()

    # ------------------------------------------------------------------ plumbing
    def _declare(self):
        lib, comp = self.lib, c_void_p
        sig = {
            "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]),
            "fmi2FreeInstance": (None, [comp]),
            "fmi2SetupExperiment": (c_int, [comp, c_int, c_double, c_double, c_int, c_double]),
            "fmi2EnterInitializationMode": (c_int, [comp]),
            "fmi2ExitInitializationMode": (c_int, [comp]),
            "fmi2Terminate": (c_int, [comp]),
            "fmi2Reset": (c_int, [comp]),
            "fmi2DoStep": (c_int, [comp, c_double, c_double, c_int]),
            "fmi2CancelStep": (c_int, [comp]),
            "fmi2SetDebugLogging": (c_int, [comp, c_int, c_size_t, c_void_p]),
            "fmi2GetTypesPlatform": (c_char_p, []),
            "fmi2GetVersion": (c_char_p, []),
            "fmi2GetFMUstate": (c_int, [comp, POINTER(c_void_p)]),
            "fmi2SetFMUstate": (c_int, [comp, c_void_p]),
            "fmi2FreeFMUstate": (c_int, [comp, POINTER(c_void_p)]),
            "fmi2SerializedFMUstateSize": (c_int, [comp, c_void_p, POINTER(c_size_t)]),
            "fmi2SerializeFMUstate": (c_int, [comp, c_void_p, c_char_p, c_size_t]),
            "fmi2DeSerializeFMUstate": (c_int, [comp, c_char_p, c_size_t, POINTER(c_void_p)]),
            "fmi2GetBooleanStatus": (c_int, [comp, c_int, POINTER(fmi2Boolean)]),
            "fmi2GetRealStatus": (c_int, [comp, c_int, POINTER(fmi2Real)]),
        }
        for vtype, ctype in _C.items():
            for verb in ("Get", "Set"):
                sig[f"fmi2{verb}{vtype}"] = (c_int, [comp, POINTER(fmi2ValueReference), c_size_t, POINTER(ctype)])
        for name, (restype, argtypes) in sig.items():
            function = getattr(lib, name)
            function.restype, function.argtypes = restype, argtypes

    def _reset_context(self):
        self.tick = None  # communication steps since the start (time = start + tick * h)
        self.stop = None

    def _context(self):
        return dict(tick=self.tick, stop=self.stop)

    def _set(self, variables, values) -> int:
        worst = 0
        for vtype in _C:
            chosen = [(v, x) for v, x in zip(variables, values) if v.type == vtype]
            if not chosen:
                continue
            n = len(chosen)
            vr = (fmi2ValueReference * n)(*[v.valueReference for v, _ in chosen])
            buffer = (_C[vtype] * n)(*[_cast(vtype, x) for _, x in chosen])
            worst = max(worst, getattr(self.lib, f"fmi2Set{vtype}")(self.c, vr, n, buffer))
        return worst

    def _get(self, vtype):
        variables = self.vars.readable[vtype]
        n = len(variables)
        vr = (fmi2ValueReference * n)(*[v.valueReference for v in variables])
        out = (_C[vtype] * n)()
        status = getattr(self.lib, f"fmi2Get{vtype}")(self.c, vr, n, out)
        return status

    # ------------------------------------------------------------------ actions
    def do(self, action: str) -> dict:
        """Carry out one action; the record says which call(s), the worst status, and
        anything the judge needs (values, time). status None: not applicable now."""
        self.messages.clear()
        record = dict(action=action, status=None)
        if self.c is None:
            return record
        base = action.split(":")[0]
        method = getattr(self, "_do_" + base, None)
        if method is None:
            raise ValueError(f"unknown action {action!r}")
        method(action, record)
        if record["status"] is not None:
            record["messages"] = [m[:300] for s, m in self.messages if s >= 2][:3]
        return record

    def _do_SetupExperiment(self, action, record):
        stop = action.endswith(":stop")
        stop_time = self.start + STOP_STEPS * self.h if stop else 0.0
        record["status"] = self.lib.fmi2SetupExperiment(self.c, 0, 0.0, self.start, 1 if stop else 0, stop_time)
        if record["status"] <= 1:
            self.stop = stop_time if stop else None

    def _do_EnterInitializationMode(self, action, record):
        record["status"] = self.lib.fmi2EnterInitializationMode(self.c)

    def _do_ExitInitializationMode(self, action, record):
        record["status"] = self.lib.fmi2ExitInitializationMode(self.c)
        if record["status"] <= 1 and self.tick is None:
            self.tick = 0

    def _step(self, record, t, h):
        record.update(time=t, step=h)
        record["status"] = self.lib.fmi2DoStep(self.c, t, h, 1)
        if record["status"] <= 2:
            self.tick = (self.tick or 0) + 1

    def _do_DoStep(self, action, record):
        tick = self.tick or 0
        t, end = self.start + tick * self.h, self.start + (tick + 1) * self.h
        if self.stop is not None and end > self.stop + 1e-9 * max(1.0, abs(self.stop)):
            record["action"] = "DoStepPastStopTime"
        self._step(record, t, self.h)

    def _do_DoStepPastStopTime(self, action, record):
        if self.stop is None:
            return
        tick = self.tick or 0
        t = self.start + tick * self.h
        self._step(record, t, (self.stop - t) + self.h)

    def _do_Terminate(self, action, record):
        record["status"] = self.lib.fmi2Terminate(self.c)

    def _do_Reset(self, action, record):
        record["status"] = self.lib.fmi2Reset(self.c)
        if record["status"] <= 1:
            self._reset_context()

    def _do_FreeInstance(self, action, record):
        self.lib.fmi2FreeInstance(self.c)
        self.c = None
        _SINKS.pop(self._key, None)  # a freed instance logs nothing more
        record["status"] = 0

    def _do_SetDebugLogging(self, action, record):
        record["status"] = self.lib.fmi2SetDebugLogging(self.c, 1, 0, None)

    def _do_GetTypesPlatform(self, action, record):
        record["status"] = 0 if self.lib.fmi2GetTypesPlatform() else 3

    def _do_GetVersion(self, action, record):
        version = self.lib.fmi2GetVersion()
        record["status"] = 0 if version == b"2.0" else 3

    def _do_CancelStep(self, action, record):
        record["status"] = self.lib.fmi2CancelStep(self.c)

    def _get_action(self, action, record):
        vtype = action.split(":")[0][3:]
        if self.vars.readable[vtype]:
            record["status"] = self._get(vtype)

    _do_GetReal = _do_GetInteger = _do_GetBoolean = _do_GetString = _get_action

    def _set_action(self, variables, record):
        if variables:
            record["status"] = self._set(variables, [v.start for v in variables])

    def _do_SetInputs(self, action, record):
        self._set_action(self.vars.inputs, record)

    def _do_SetTunableParameter(self, action, record):
        self._set_action(self.vars.tunable, record)

    def _do_SetFixedParameter(self, action, record):
        self._set_action(self.vars.fixed, record)

    def _do_SetStringNotUtf8(self, action, record):
        strings = [v for v in self.md.modelVariables if v.type == "String" and v.causality in ("parameter", "input")]
        if strings:
            vr = (fmi2ValueReference * 1)(strings[0].valueReference)
            value = (fmi2String * 1)(b"\xc3\x28 not UTF-8 \xff")
            record["status"] = self.lib.fmi2SetString(self.c, vr, 1, value)

    def _do_GetFMUstate(self, action, record):
        if not self.cs.canGetAndSetFMUstate:
            return
        state = c_void_p()
        record["status"] = self.lib.fmi2GetFMUstate(self.c, byref(state))
        if record["status"] <= 1:
            self.snapshots.append((state, self._context()))

    def _do_SetFMUstate(self, action, record):
        if not self.snapshots:
            return
        state, context = self.snapshots[-1]
        record["status"] = self.lib.fmi2SetFMUstate(self.c, state)
        if record["status"] <= 1:
            self.tick, self.stop = context["tick"], context["stop"]

    def _do_FreeFMUstate(self, action, record):
        if not self.snapshots:
            return
        state, _ = self.snapshots.pop()
        record["status"] = self.lib.fmi2FreeFMUstate(self.c, byref(state))
        record["pointer_nulled"] = not state.value  # FMI 2.0 2.1.8: *FMUstate = NULL

    def _do_SerializeRoundTrip(self, action, record):
        if not (self.snapshots and self.cs.canSerializeFMUstate):
            return
        state, context = self.snapshots[-1]
        size = c_size_t()
        status = self.lib.fmi2SerializedFMUstateSize(self.c, state, byref(size))
        if status <= 1:
            buffer = ctypes.create_string_buffer(size.value)
            status = max(status, self.lib.fmi2SerializeFMUstate(self.c, state, buffer, size.value))
            if status <= 1:
                copy = c_void_p()
                status = max(status, self.lib.fmi2DeSerializeFMUstate(self.c, buffer, size.value, byref(copy)))
                if status <= 1:
                    self.snapshots.append((copy, dict(context)))
        record["status"] = status

    def _do_DeSerializeGarbage(self, action, record):
        if not self.cs.canSerializeFMUstate:
            return
        state = c_void_p()
        status = self.lib.fmi2DeSerializeFMUstate(self.c, GARBAGE, len(GARBAGE), byref(state))
        record["deserialize_status"] = status
        if status <= 1:
            status = self.lib.fmi2SetFMUstate(self.c, state)
            record["set_status"] = status
            if status < 4 and state:
                self.lib.fmi2FreeFMUstate(self.c, byref(state))
        record["status"] = status

    def _do_GetBooleanStatusTerminated(self, action, record):
        value = fmi2Boolean()
        record["status"] = self.lib.fmi2GetBooleanStatus(self.c, FMI2_TERMINATED, byref(value))
        record["value"] = bool(value.value)

    def _do_GetRealStatusLastSuccessfulTime(self, action, record):
        value = fmi2Real()
        record["status"] = self.lib.fmi2GetRealStatus(self.c, FMI2_LAST_SUCCESSFUL_TIME, byref(value))
        record["value"] = value.value

    def cleanup(self):
        _SINKS.pop(self._key, None)
        shutil.rmtree(self.dir, ignore_errors=True)
