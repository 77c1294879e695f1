"""Many base steps in one call into compiled code (cosim/core/native_batch.c).

Each base step of the Python path (cosim/core/algorithms.py) is a handful of FMI calls,
each through a Python closure and ctypes: about 0.7-1 us of Python per call on top of
the FMU's own work (benchmarks/step_cost.py), ~20 us a step for course_change's 10
calls and 13 logged columns. The same calls, with the same C function pointers, arrays
and buffers (made by cosim/core/instance.py), the same order and the same arithmetic,
are run here from C, up to ``BATCH`` base steps per call; Python takes over again
between batches for events, conditional events, pacing, progress, Ctrl-C, the CSV rows
(the logged values of each recorded tick are copied into a row buffer) and every error.

A run takes this path when the extension is built (``pip install`` compiles it; without
a C compiler it is left out and every run takes the Python path) and everything of the
run is plain data: Real/Integer/Boolean values (no String observed or transferred), no
unit conversion or gain on an Integer or Boolean connection, every FMI function a C
function. Otherwise, or with ``NFAD_PYTHON_STEPS=1`` in the environment, the Python
path runs; both give the same results to the bit (tests/cosim/core/test_batch.py runs
every scenario both ways and compares the CSVs byte for byte). A run's metadata says
which path it took ("stepping").
"""
from __future__ import annotations

import ctypes
import os
from typing import Optional

try:
    from . import native_batch as _native
except ImportError:  # not compiled (no C compiler at install time): the Python path runs
    _native = None
AVAILABLE = _native is not None

# base steps per call: the rows of a batch reach the CSV when it returns (a killed
# process loses at most these on top of the recorder's own flushing), Ctrl-C and a
# progress callback (a sweep's time limit) are seen between batches: 64 steps of
# course_change take about 3 ms
BATCH = 64
ENV_PYTHON = "NFAD_PYTHON_STEPS"

_KINDS = {"Real": 0, "Integer": 1, "Boolean": 2}
_CALLS = {("write", "Real"): "fmi2SetReal", ("write", "Integer"): "fmi2SetInteger",
          ("write", "Boolean"): "fmi2SetBoolean", ("read", "Real"): "fmi2GetReal",
          ("read", "Integer"): "fmi2GetInteger", ("read", "Boolean"): "fmi2GetBoolean", ("step", None): "fmi2DoStep"}


def _address(obj) -> int:
    return ctypes.cast(obj, ctypes.c_void_p).value or 0


class Batch:
    """A run's base steps in compiled code (``run``); an FMI call's failure is raised as
    the Python path raises it (``FmuCallError`` of the Instance that made the call)."""

    def __init__(self, plan, ops: list, instances: list, columns: list, rows, row_ticks):
        self._plan = plan  # it keeps alive every array whose address it holds
        self._ops = ops  # (call name, Instance) per operation, for errors
        self._instances = instances
        self._n_columns = len(columns)
        self._integer_columns = [i for i, (_, store) in enumerate(columns) if store]
        self._rows, self._row_ticks = rows, row_ticks

    def ready(self) -> bool:
        """Every instance stepping: otherwise (an instance that failed, a closed run) the
        Python path makes the call, i.e. refuses it as FMI 2.0 2.1.3 requires."""
        return all(instance.state == "stepping" for instance in self._instances)

    def run(self, tick: int, n: int):
        """Advance up to ``n`` base steps from ``tick``: returns the tick reached, the rows
        of the ticks recorded on the way ([(tick, values)]) and None, or a function that
        raises the failure of the call that stopped the batch (call it after recording
        the rows: nothing computed is lost)."""
        done, rows, failed, status, failed_time = self._plan.run(tick, n)
        for instance, time in zip(self._instances, self._plan.stepped()):
            if time is not None:
                instance.time = time
        width, buffer, ticks = self._n_columns, self._rows, self._row_ticks
        recorded = []
        for r in range(rows):
            values = buffer[r * width:(r + 1) * width]
            for i in self._integer_columns:
                values[i] = int(values[i])
            recorded.append((ticks[r], values))
        failure = None
        if failed >= 0:
            call, instance = self._ops[failed]

            def failure():
                if call == "fmi2DoStep":  # as Instance.do_step: the time it was asked to step from
                    instance.time = failed_time  # (a failed get or set: the instance's own time, as above)
                instance.report_failure(call, status)  # raises FmuCallError
        return tick + done, recorded, failure


def unsupported(sim) -> Optional[str]:
    """Why ``sim`` (initialized) cannot take the compiled path, or None."""
    if _native is None:
        return "the compiled stepping (cosim.core.native_batch) is not built"
    if os.environ.get(ENV_PYTHON, "") not in ("", "0"):
        return f"{ENV_PYTHON} is set"
    coupling = sim.coupling
    if "String" in coupling.stores:
        return "a String value is observed or transferred"
    for name in sim.system.order:
        instance = coupling.instances[name]
        if instance.c_step is None:
            return f"{name}: fmi2DoStep is not a C function"
        for write in coupling.writes(name):
            if getattr(write, "c_call", None) is None:
                return f"{name}: an fmi2Set* is not a C function"
            vtype = write.c_call[0]
            if vtype != "Real" and any(convert is not None for _, convert in write.sources):
                return f"{name}: an {vtype} connection has a conversion"
        for read in coupling.reads(name):
            if getattr(read, "c_call", None) is None:
                return f"{name}: an fmi2Get* is not a C function"
    return None


def build(sim, schedule: list) -> Batch:
    """The compiled plan of ``sim`` (initialized, ``unsupported(sim)`` None): ``schedule``
    is algorithms.schedule's list of the calls of a base step."""
    coupling, system = sim.coupling, sim.system
    names = list(system.order)
    position = {name: i for i, name in enumerate(names)}
    ops, gathers, terms, errors = [], [], [], []
    for what, m, r, name, function in schedule:
        instance = coupling.instances[name]
        if what == "step":
            step_function, component = instance.c_step
            ops.append((_native.STEP, m, r, position[name], _address(step_function), component, 0, 0, 0, 0, 0))
            errors.append((_CALLS[("step", None)], instance))
            continue
        vtype, c_function, component, vr, n, data = function.c_call
        if what == "read":
            kind = _native.GET_REAL if vtype == "Real" else _native.GET_INT
            ops.append((kind, m, r, position[name], _address(c_function), component, ctypes.addressof(vr), n,
                        ctypes.addressof(data), 0, 0))
        else:
            kind = _native.SET_REAL if vtype == "Real" else _native.SET_INT
            ops.append((kind, m, r, position[name], _address(c_function), component, ctypes.addressof(vr), n,
                        ctypes.addressof(data), len(gathers), _KINDS[vtype]))
            for index, convert in function.sources:
                gathers.append(_gather(index, convert, terms))
        errors.append((_CALLS[(what, vtype)], instance))
    logged = [coupling.location(e) for e in system.logged]
    columns = [(index, _KINDS[vtype]) for vtype, index in logged]
    rows = (ctypes.c_double * max(1, len(columns) * BATCH))()
    row_ticks = (ctypes.c_longlong * BATCH)()
    stores = tuple(ctypes.addressof(coupling.stores[vtype]) if vtype in coupling.stores else 0
                   for vtype in ("Real", "Integer", "Boolean"))
    sc = sim.scenario
    times = (float(sc.start_time), float(sc.step), float(sc.stop_time), int(system.ticks),
             int(sc.logging.decimation), len(names))
    # the coupling owns the stores and, through its read and write functions, the value
    # references and buffers the operations point at
    plan = _native.Plan(ops, gathers, terms, columns, stores, (ctypes.addressof(rows), ctypes.addressof(row_ticks),
                                                              BATCH), times, (rows, row_ticks, coupling))
    return Batch(plan, errors, [coupling.instances[name] for name in names], columns, rows, row_ticks)


def _gather(index, convert, terms: list) -> tuple:
    """One target value: (kind, index, count, factor, offset) of native_batch.c's Gather."""
    if index is not None:
        if convert is None:
            return (_native.COPY, index, 0, 1.0, 0.0)
        return (_native.CONVERT, index, 0, float(convert.factor), float(convert.offset))
    first = len(terms)  # a summed connection: convert is its _Sum with the terms
    for term_index, term_convert in convert.terms:
        if term_convert is None:
            terms.append((term_index, 0, 1.0, 0.0))
        else:
            terms.append((term_index, 1, float(term_convert.factor), float(term_convert.offset)))
    return (_native.SUM, first, len(convert.terms), 0.0, 0.0)
