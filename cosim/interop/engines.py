"""Our scenarios run in other co-simulation engines, sampled like this master's result
CSV, and the deviations from our master.

Engines (one function each, registered in ENGINES): ecos from our SSP 1.0 export,
libcosim from our OSP configuration (OSP-IS 0.1) and from our SSP export, and the loop as
one container FMU run by fmpy or by ecos. An engine function takes (scenario, fmus
folder, work folder) and returns the signals it ran: {"time": array,
"component.variable": array, ...} sampled at t0 and after every base step. Adding an
engine is one more function and one line in ENGINES. ``tools/cross_engine_report.py``
prints the table; ``docs/engines.md`` has the measured numbers.
"""
from __future__ import annotations

import ctypes
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..core import simulation, system
from ..core.recorder import read_csv
from . import container, osp, ssp


def logged(scenario) -> list[tuple[str, str, str]]:
    """(column, component, variable) of every logged column."""
    return [(column, *dotted.split(".", 1)) for column, dotted, _ in scenario.logging.columns()]


def variable_types(scenario, fmus) -> dict:
    built = system.build(scenario, fmus)
    return {(c, v): built.interfaces[c].variables[v].type for _, c, v in logged(scenario)}


def run_ours(scenario, fmus, work: Path) -> dict:
    sim = simulation.run(scenario, fmus=fmus, out=work / "ours")
    return read_csv(sim.result_csv)


# ------------------------------------------------------------------ ecos (ecospy)

def run_ecos_ssp(scenario, fmus, work: Path) -> dict:
    """ecos (C++, ecospy) from our SSP export: the parameter set 'initial' holds the
    parameters, the steering step and the t0 events. ecos has no OSP-IS loader."""
    import ecospy
    archive, _ = ssp.export(scenario, fmus, work / f"{scenario.name}.ssp")
    types = variable_types(scenario, fmus)
    sim = ecospy.EcosSimulation(step_size=scenario.step, ssp_path=str(archive))
    rows = []
    getters = [(sim.get_integer if types[c, v] == "Integer" else sim.get_real, f"{c}::{v}")
               for _, c, v in logged(scenario)]
    try:
        sim.init(parameter_set=ssp.PARAMETER_SET)
        for k in range(scenario.ticks + 1):
            rows.append([get(name) for get, name in getters])
            if k < scenario.ticks:
                sim.step()
    finally:
        sim.terminate()
        sim.free()
    data = np.array(rows, dtype=float)
    result = {"time": scenario.start_time + np.arange(scenario.ticks + 1) * scenario.step}
    result.update({column: data[:, i] for i, (column, _, _) in enumerate(logged(scenario))})
    return result


# ------------------------------------------------------------------ libcosim (libcosimpy)

def libcosim_samples(execution, scenario, fmus) -> dict:
    """Observe the logged variables with a time-series observer, simulate to the stop time,
    read every sample (t0 included) through libcosimc directly: libcosimpy's
    time_series_real_samples trims as many samples as there are step numbers equal to 0,
    which drops the t0 sample (step 0) from the count."""
    from libcosimpy._internal import libcosimc
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    n = scenario.ticks + 1
    observer = CosimObserver.create_time_series(buffer_size=n)  # the default buffer keeps 10000 samples
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {}
    for component, i in index.items():
        for v in execution.slave_variables(i):
            refs[component, v.name.decode()] = (v.reference, v.type)
    for _, c, v in logged(scenario):
        reference, vtype = refs[c, v]
        if not observer.start_time_series(index[c], reference, CosimVariableType(vtype)):
            raise RuntimeError(f"libcosim: cannot observe {c}.{v}")
    start_ns = round(scenario.start_time * 1e9)
    if not execution.simulate_until(start_ns + scenario.ticks * round(scenario.step * 1e9)):
        from libcosimpy._internal import get_last_error_message
        raise RuntimeError(f"libcosim: simulation failed: {get_last_error_message()}")
    lib = libcosimc()
    result = {}
    for column, c, v in logged(scenario):
        reference, vtype = refs[c, v]
        real = vtype == CosimVariableType.REAL.value
        function = lib.cosim_observer_slave_get_real_samples if real else lib.cosim_observer_slave_get_integer_samples
        function.restype = ctypes.c_int64
        values = ((ctypes.c_double if real else ctypes.c_int) * n)()
        steps, times = (ctypes.c_int64 * n)(), (ctypes.c_int64 * n)()
        function.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                             ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        got = function(observer._CosimObserver__ptr, index[c], reference, 0, n, values, steps, times)
        # a slower simulator is sampled only at the steps where it completes its own step:
        # hold its values in between (what a connection sees), on the base-step grid
        at = np.array(steps[:got], dtype=np.int64)
        if got < 1 or at[0] != 0 or at[-1] != n - 1 or np.any(np.diff(at) <= 0):
            raise RuntimeError(f"libcosim: samples of {c}.{v} at steps {at[:3]}...{at[-3:]}, expected 0..{n - 1}")
        held = np.searchsorted(at, np.arange(n), side="right") - 1
        result[column] = np.array(values[:got], dtype=float)[held]
    result["time"] = scenario.start_time + np.arange(n) * scenario.step
    return result


def quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)  # libcosim logs every FMI call at its default level


def run_libcosim_osp(scenario, fmus, work: Path) -> dict:
    """libcosim from our OSP configuration (OspSystemStructure.xml folder)."""
    from libcosimpy.CosimExecution import CosimExecution
    quiet_libcosim()
    structure, _ = osp.export(scenario, fmus, work / f"{scenario.name}_osp")
    return libcosim_samples(CosimExecution.from_osp_config_file(str(structure.parent)), scenario, fmus)


def run_libcosim_ssp(scenario, fmus, work: Path) -> dict:
    """libcosim from our SSP export (its first parameter set is applied by default)."""
    from libcosimpy.CosimExecution import CosimExecution
    quiet_libcosim()
    archive, _ = ssp.export(scenario, fmus, work / f"{scenario.name}.ssp")
    return libcosim_samples(CosimExecution.from_ssp_file(str(archive)), scenario, fmus)


# ------------------------------------------------------------------ container FMU

def run_container_fmpy(scenario, fmus, work: Path) -> dict:
    """The loop as one container FMU (cosim.interop.container, fmpy's container runtime), run by fmpy."""
    return container.run_scenario(scenario, fmus, engine="fmpy", fmu=work / f"{scenario.name}_container.fmu")


def run_container_ecos(scenario, fmus, work: Path) -> dict:
    """The same container FMU run by ecos."""
    return container.run_scenario(scenario, fmus, engine="ecos", fmu=work / f"{scenario.name}_container.fmu")


ENGINES: dict[str, Callable] = {
    "ecos (SSP)": run_ecos_ssp,
    "libcosim (OSP)": run_libcosim_osp,
    "libcosim (SSP)": run_libcosim_ssp,
    "container in fmpy": run_container_fmpy,
    "container in ecos": run_container_ecos,
}


def deviations(ours: dict, theirs: dict, columns) -> dict:
    """column -> largest |theirs - ours| over the run (both sampled at the same instants)."""
    out = {}
    for column in columns:
        a, b = ours[column], theirs[column]
        if a.shape != b.shape:
            raise ValueError(f"{column}: {b.shape[0]} samples, ours {a.shape[0]}")
        out[column] = float(np.max(np.abs(a - b)))
    return out


def compare(scenario, fmus, work: Path, engines=None) -> tuple[dict, dict]:
    """Run our master and each engine; ({engine: {column: deviation}}, {engine: wall s})."""
    columns = [c for c, _, _ in logged(scenario)]
    walls = {}
    t = time.perf_counter()
    ours = run_ours(scenario, fmus, work)
    walls["ours (cosim)"] = time.perf_counter() - t
    table = {}
    for name, engine in (engines or ENGINES).items():
        t = time.perf_counter()
        theirs = engine(scenario, fmus, work)
        walls[name] = time.perf_counter() - t
        if not np.allclose(theirs["time"], ours["time"], rtol=0, atol=1e-9):
            raise ValueError(f"{name}: sampled at other instants than our master")
        table[name] = deviations(ours, theirs, columns)
    return table, walls
