"""The Python side of the status shim's fast path (fmi_shim/status_shim.c, "Fast path").

pythonfmu 0.7.0's C++ layer costs about 4.7 us per FMI call (issue 13: it builds a
Python list of the value references, looks the slave's method up by name, builds a list
of the results and walks the log queue). For fmi2GetReal/GetInteger/SetReal/SetInteger
and fmi2DoStep the shim calls the prepared callables below directly through the CPython
C API instead, with the host's arrays converted to and from tuples in C. pythonfmu still
builds, instantiates, resets, frees and serves every other call.

Every rule of the glue holds on the fast path because the fast path goes through it:

* the FMI state machine: each callable checks ``states.ALLOWED`` for its call; in any
  state where the glue would do more than read or write (refuse and log, compute the
  initial outputs, set a fixed parameter) the callable returns None / False and the shim
  calls pythonfmu's path, i.e. the glue method itself (``_get`` / ``_put``);
* values are set by the glue's own ``_put_one`` and ``_after_put`` (the body of ``_put``:
  coercion, range, fixed, validation, logging of a refusal, refreshed outputs);
* fmi2DoStep calls the slave's ``do_step`` (the glue's: state, stop time, fault
  injection, warnings, no exception leaves it);
* log messages: the shim drains the slave's ``log_queue`` after each fast call exactly as
  pythonfmu does and passes them to its logger (status mapping included).

For the commonest calls the shim does in C what these callables would do, and only when
none of the glue's checks has anything to say (fmi_shim/README.md, "Fast path"): reads in
stepComplete (``Port.outputs``: the names), inputs that are finite and within their
declared range in stepComplete (``Port.inputs``: names and ranges, then the model's
``refresh_outputs``), and the step of an already checked size from the FMU's time, below
the stop limit, with no fault armed (the model's ``advance``). Anything else goes to the
callables above; an exception from the model goes to ``refresh_failed`` / ``step_failed``,
which log it as the glue does.

How the shim finds a slave: ``announce`` (called by the glue's ``attach``, i.e. inside
pythonfmu's fmi2Instantiate / fmi2Reset) leaves a weak reference to the slave's Port in a
registry keyed by the thread; right after the inner fmi2Instantiate / fmi2Reset returns,
the shim (same thread, GIL held) takes it. The registry lives in ``sys.modules`` under
one fixed name because every FMU bundles ``components`` under its own name
(fmi-pitfalls item 1); it holds plain data only (thread id -> weakref), no code.
"""
from __future__ import annotations

import math
import operator
import sys
import threading
import types
import weakref

from . import states

PROTOCOL = 2  # what the shim checks (port.protocol) before it uses a port (2: inputs, outputs, step_failed)
REGISTRY = "_nfad_fmi_fastpath"


def _pending() -> dict:
    module = sys.modules.get(REGISTRY)
    if module is None:
        module = types.ModuleType(REGISTRY, "thread id -> weakref to the Port of the slave that "
                                            "thread instantiated last (components/fmi/fast.py)")
        module.pending = {}
        sys.modules[REGISTRY] = module
    return module.pending


def announce(slave) -> None:
    """Called from the glue's ``attach``: make the slave's Port findable by the shim."""
    port = Port(slave)
    slave._fast_port = port  # the shim holds its own reference once it has taken it
    _pending()[threading.get_ident()] = weakref.ref(port)


_SETTABLE = ("parameter", "input")


class Port:
    """What the shim calls for one slave instance (attributes read once, at take time)."""

    protocol = PROTOCOL

    def __init__(self, slave):
        self.slave = slave
        self.instance_name = slave.instance_name
        self.log_queue = slave.log_queue  # pythonfmu's list of LogMsg (status, category, msg)
        self.step = slave.do_step  # the slave's do_step: the glue's, with all its checks
        # what the shim's checks in C read (status_shim.c "Fast path"): the model object is
        # made once, in attach; the phase strings are the constants of states.py, which
        # the shim compares by identity (any other object: the Python path decides)
        self.model = slave.model
        self.step_complete = states.STEP_COMPLETE

    def inputs(self, kind: str, vrs: tuple):
        """For ``vrs`` all Real or all Integer inputs that declare no choices, what the shim
        needs to check and set them in C (the common case of a master's transfers):
        ``(fallback, names, lows, highs)``, the attribute names and each input's declared
        range as floats (-inf/inf where none; only exact ones, else None), and the writer
        the shim calls whenever a value fails a check, the phase is not stepComplete or an
        attribute cannot be set: ``writer(kind, vrs)``, the glue's own path, which refuses
        and logs. None: no such plan, the shim uses ``writer``."""
        specs = self.slave._by_vr.get(kind)
        if kind not in ("real", "integer") or not vrs or specs is None:
            return None
        chosen = tuple(specs.get(vr) for vr in vrs)
        if any(spec is None or spec.kind != "input" or spec.choices for spec in chosen):
            return None
        bounds = [(-math.inf if spec.min is None else spec.min, math.inf if spec.max is None else spec.max)
                  for spec in chosen]
        if any(float(b) != b for pair in bounds for b in pair):  # a bound no double holds exactly
            return None
        fallback = self.writer(kind, vrs)
        if fallback is None:
            return None
        return (fallback, tuple(sys.intern(spec.name) for spec in chosen),
                tuple(float(lo) for lo, _ in bounds), tuple(float(hi) for _, hi in bounds))

    def refresh_failed(self, kind: str, error: BaseException) -> None:
        """The model's refresh_outputs, called by the shim after it set inputs, raised
        ``error``: logged as the glue's ``_after_put`` logs it (a BaseException that is
        not an Exception goes on, as it leaves ``_after_put``)."""
        if not isinstance(error, Exception):
            raise error
        self.slave._log_failure("refresh outputs after set" + kind.capitalize(), error, error.__traceback__)

    def step_failed(self, current_time: float, error: BaseException) -> bool:
        """The model's advance, called by the shim's fast stepper, raised ``error``: what
        the glue's ``do_step`` does then (False: fmi2Discard, the error logged)."""
        if not isinstance(error, Exception):
            raise error
        return self.slave._step_failed(current_time, error, error.__traceback__)

    def reader(self, kind: str, vrs: tuple):
        """A callable returning the values of ``vrs`` (a tuple, or the value itself for
        one reference), or None where the glue's ``_get`` must answer (a state that
        refuses or must first compute the initial outputs). None if a reference is not a
        ``kind`` variable (the glue then logs the error)."""
        slave = self.slave
        specs = slave._by_vr.get(kind)
        if not vrs or specs is None or any(vr not in specs for vr in vrs):
            return None
        get = operator.attrgetter(*(specs[vr].name for vr in vrs))
        allowed = states.ALLOWED["fmi2Get" + kind.capitalize()]
        initialization = states.INITIALIZATION

        def read():
            phase = slave._phase
            if phase in allowed and (phase != initialization or slave._initial_outputs):
                return get(slave.model)
            return None
        return read

    def outputs(self, kind: str, vrs: tuple):
        """For ``vrs`` all ``kind`` variables, what the shim needs to read them in C while
        the slave is in stepComplete (the common case): ``(reader, names)``, the attribute
        names and ``reader(kind, vrs)``, which the shim calls in any other phase (and
        whenever an attribute cannot be read as a number). None where ``reader`` is."""
        fallback = self.reader(kind, vrs)
        if fallback is None or kind not in ("real", "integer"):
            return None
        specs = self.slave._by_vr[kind]
        return fallback, tuple(sys.intern(specs[vr].name) for vr in vrs)

    def writer(self, kind: str, vrs: tuple):
        """A callable applying values to ``vrs`` through the glue's ``_put_one``; it returns
        False, having changed nothing, outside stepComplete (the glue's ``_put`` then
        answers: refusals, fixed parameters, initial outputs). None if a reference is
        not a settable ``kind`` variable (the glue then logs the error)."""
        slave = self.slave
        specs = slave._by_vr.get(kind)
        if not vrs or specs is None:
            return None
        chosen = tuple(specs.get(vr) for vr in vrs)
        if any(spec is None or spec.kind not in _SETTABLE for spec in chosen):
            return None
        step_complete = states.STEP_COMPLETE
        put_one, after_put = slave._put_one, slave._after_put

        def write(values):
            if slave._phase != step_complete:
                return False
            for spec, value in zip(chosen, values):
                put_one(kind, spec, value)
            after_put(kind)
            return True
        if kind not in ("real", "integer") or any(spec.kind != "input" for spec in chosen):
            return write
        return _input_writer(slave, kind, chosen, write)


def _input_writer(slave, kind: str, chosen: tuple, write):
    """The writer of inputs only (the hot path: a master's transfers), with the checks of
    ``VariableSpec.check`` done for all values at once: finiteness of Reals in one sum
    (non-finite, or finite values whose sum overflows, go to ``write``), the range and
    choices only where a variable declares them. An input has no fixed-parameter rule
    and no validation, so when every value passes, setting them is the glue's ``_set``
    (the shim passes floats for fmi2Real and ints for fmi2Integer, which ``coerce``
    leaves as they are); otherwise ``write`` (the glue's own path) sets them and logs
    each refusal."""
    names = tuple(spec.name for spec in chosen)
    checked = tuple((i, spec.check) for i, spec in enumerate(chosen)
                    if spec.min is not None or spec.max is not None or spec.choices)
    real = kind == "real"
    step_complete = states.STEP_COMPLETE
    after_put = slave._after_put

    def write_inputs(values):
        if slave._phase != step_complete:
            return False
        if real:
            total = sum(values)
            if total - total != 0.0:  # inf - inf and nan - nan are nan
                return write(values)
        for i, check in checked:
            if check(values[i]) is not None:
                return write(values)
        model = slave.model
        try:
            for name, value in zip(names, values):
                setattr(model, name, value)
            refused = False
        except Exception:  # noqa: BLE001 - the glue's path sets them again, reporting what raised
            refused = True
        if refused:  # outside the except: its traceback then has no "during handling" part
            return write(values)
        slave._inputs_changed = True
        after_put(kind)
        return True
    return write_inputs
