"""Run one scenario (default course_change) in our master and in other co-simulation
engines, and print, for each engine, the largest absolute deviation from our master on
every logged variable, plus wall times.

    .venv/bin/python tools/cross_engine_report.py [--stop-time 3000] [--scenario course_change]
                                                  [--fmus DIR] [--work DIR]

Engines (one function each, registered in ENGINES): ecos from our SSP 1.0 export,
libcosim from our OSP configuration (OSP-IS 0.1) and from our SSP export. An engine
function takes (scenario, fmus folder, work folder) and returns the signals it ran:
{"time": array, "component.variable": array, ...} sampled at t0 and after every base
step. Adding an engine (e.g. a container FMU run) is one more function and one line in
ENGINES.
"""
from __future__ import annotations

import argparse
import ctypes
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from cosim.analysis.results import read_csv  # noqa: E402
from cosim.core import scenario as scenario_mod  # noqa: E402
from cosim.core import simulation, system  # noqa: E402
from cosim.interop import osp, ssp  # noqa: E402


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

def _libcosim_samples(execution, scenario, fmus) -> dict:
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


def _quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)  # libcosim logs every FMI call at its default level


def run_libcosim_osp(scenario, fmus, work: Path) -> dict:
    """libcosim from our OSP configuration (OspSystemStructure.xml folder)."""
    from libcosimpy.CosimExecution import CosimExecution
    _quiet_libcosim()
    structure, _ = osp.export(scenario, fmus, work / f"{scenario.name}_osp")
    return _libcosim_samples(CosimExecution.from_osp_config_file(str(structure.parent)), scenario, fmus)


def run_libcosim_ssp(scenario, fmus, work: Path) -> dict:
    """libcosim from our SSP export (its first parameter set is applied by default)."""
    from libcosimpy.CosimExecution import CosimExecution
    _quiet_libcosim()
    archive, _ = ssp.export(scenario, fmus, work / f"{scenario.name}.ssp")
    return _libcosim_samples(CosimExecution.from_ssp_file(str(archive)), scenario, fmus)


# ------------------------------------------------------------------ container FMU

def run_container_fmpy(scenario, fmus, work: Path) -> dict:
    """The loop as one container FMU (cosim.container, fmpy's container runtime), run by fmpy."""
    from cosim.interop import container
    return container.run_scenario(scenario, fmus, engine="fmpy", fmu=work / f"{scenario.name}_container.fmu")


def run_container_ecos(scenario, fmus, work: Path) -> dict:
    """The same container FMU run by ecos."""
    from cosim.interop import container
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


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "course_change.toml"))
    p.add_argument("--stop-time", type=float, default=3000.0)
    p.add_argument("--fmus", type=Path, default=None,
                   help="FMU folder (default: a fresh build_fmus.py build in the work folder)")
    p.add_argument("--work", type=Path, default=None, help="where exports and results go (default: a temp dir)")
    args = p.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="cross_engine_"))
    work.mkdir(parents=True, exist_ok=True)
    fmus = args.fmus
    if fmus is None:
        import build_fmus
        fmus = work / "fmus"
        if build_fmus.main(["--out", str(fmus)]) != 0:
            print("error: build_fmus.py failed", file=sys.stderr)
            return 2
    sc = scenario_mod.load(args.scenario)
    sc = sc.model_copy(update={"stop_time": args.stop_time})
    table, walls = compare(sc, fmus.resolve(), work)
    names = list(table)
    columns = list(next(iter(table.values())))
    width = max(len(c) for c in columns)
    print(f"\n{sc.name}, {args.stop_time:g} s, step {sc.step:g} s: largest |engine - ours| per logged variable\n")
    print(f"| {'variable':{width}s} | " + " | ".join(f"{n:>14s}" for n in names) + " |")
    print(f"|{'-' * (width + 2)}|" + "|".join("-" * 16 for _ in names) + "|")
    for column in columns:
        print(f"| {column:{width}s} | " + " | ".join(f"{table[n][column]:14.3g}" for n in names) + " |")
    print("\nwall time (s, including export and FMU loading): " +
          ", ".join(f"{n} {w:.1f}" for n, w in walls.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
