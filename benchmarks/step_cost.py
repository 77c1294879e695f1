#!/usr/bin/env python3
"""Where a co-simulation step's time goes: course_change at 0.1 s, our master and FMUs.

The run is timed in parts (the CPU time of this thread around each part, so that other
processes' load on a shared machine is left out; the total is a little slower than
benchmarks/course_change.py measures):

* model compute: the pure models' own methods (advance, refresh_outputs, initialize)
  running inside the FMUs; pythonfmu FMUs run in this interpreter, so their model
  classes can be wrapped with timers here, after the FMUs have been instantiated;
* FMI calls: fmi2DoStep / fmi2Get* / fmi2Set* from the master, minus the model compute
  that happens inside them: ctypes, pythonfmu's C++ layer, the slave glue
  (components/fmi/slave.py: value checks, names);
* logging: reading the logged values and writing the CSV row;
* master: everything else (events, triggers, scheduling, bookkeeping).

A benchmark, not a test: figures depend on the machine. Usage:
    python benchmarks/step_cost.py [--stop 1000] [--fmus fmus] [--calls-only] [--before OTHER_FMUS]
"""
from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from collections import defaultdict
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if "--tree" in sys.argv[:-1]:  # the checkout whose cosim runs (before any import of it)
    ROOT = Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()
sys.path.insert(0, str(ROOT))

TOTALS: dict = defaultdict(float)
COUNTS: dict = defaultdict(int)
_depth = [0]  # model methods nest (advance -> refresh_outputs): count the outermost only


def _timed(part: str, function, nested: bool = False):
    def wrapper(*args, **kwargs):
        if nested:
            _depth[0] += 1
            if _depth[0] > 1:
                try:
                    return function(*args, **kwargs)
                finally:
                    _depth[0] -= 1
        start = time.thread_time()
        try:
            return function(*args, **kwargs)
        finally:
            TOTALS[part] += time.thread_time() - start
            COUNTS[part] += 1
            if nested:
                _depth[0] -= 1
    wrapper.__wrapped__ = function
    return wrapper


def _no_model_run(sc, fmus: Path, log: bool) -> float:
    """us per step of the master and the FMI path with every model a no-op (NO_MODEL),
    the CPU time of this thread, least of 3 runs."""
    from cosim.core import simulation
    if not log:
        sc = sc.model_copy(update={"logging": sc.logging.model_copy(update={
            "variables": ["ship.heading"], "decimation": sc.ticks}), "metrics": {}})
    best = math.inf
    for _ in range(3):
        with tempfile.TemporaryDirectory() as out:
            sim = simulation.Simulation(sc, fmus=fmus, out=out)
            sim.initialize()
            exec(NO_MODEL, {})
            start = time.thread_time()
            sim.run()
            best = min(best, (time.thread_time() - start) / sc.ticks)
    return best * 1e6


def _wrap_models() -> list[str]:
    """Wrap the model classes that the FMUs imported (modules nfad_<fmu>_<hash>.models.*)."""
    wrapped = []
    for name, module in list(sys.modules.items()):
        if not (name.startswith("nfad_") and ".models." in name):
            continue
        for cls in vars(module).values():
            if isinstance(cls, type) and cls.__module__ == name and hasattr(cls, "VARIABLES"):
                for method in ("advance", "refresh_outputs"):
                    if method in vars(cls):
                        setattr(cls, method, _timed("model compute", vars(cls)[method], nested=True))
                wrapped.append(f"{name.split('.')[0]}.{cls.__name__}")
    return wrapped


def _round_trip(sim, n: int = 5000) -> float:
    """Seconds per fmi2GetReal of one value on the ship, the raw C function with
    preallocated arrays: the least any master pays per FMI call into a pythonfmu FMU."""
    import ctypes
    ship = sim.instances["ship"]
    function = ship.slave._functions["fmi2GetReal"]
    vr, out = (ctypes.c_uint * 1)(sim.system.interfaces["ship"].variable("heading", "ship").value_reference), \
        (ctypes.c_double * 1)()
    start = time.thread_time()
    for _ in range(n):
        function(ship.slave.component, vr, 1, out)
    return (time.thread_time() - start) / n


def _breakdown(sc, fmus: Path, python: bool):
    """The lines of the breakdown of one run on the compiled path (cosim/core/batch.py:
    the FMI calls and the master's loop are one C loop, timed together) or on the Python
    path (NFAD_PYTHON_STEPS=1: each FMI call and the master's Python timed apart)."""
    import os

    from cosim.core import instance, simulation
    TOTALS.clear()
    COUNTS.clear()
    os.environ["NFAD_PYTHON_STEPS"] = "1" if python else "0"
    try:
        with tempfile.TemporaryDirectory() as out:
            sim = simulation.Simulation(sc, fmus=fmus, out=out)
            sim.initialize()
            round_trip = _round_trip(sim)
            models = _wrap_models()
            if not models:
                print("error: no model classes found to time (are these our FMUs?)", file=sys.stderr)
                return None
            inst = instance.Instance
            coupling = sim.coupling
            if python:
                # the FMI calls the step plan makes: the coupling's read and write functions
                # and every doStep, wrapped, then the plan made again with them
                for table in (coupling._reads, coupling._writes):
                    for name in table:
                        table[name] = [_timed("fmi calls", f) for f in table[name]]
                inst.do_step = _timed("fmi calls", inst.do_step)
                sim._advance = sim._scheme(coupling, sim.system, sim.time_of)
                sim._record = _timed("logging", sim._record)
            else:
                sim._record_row = _timed("logging", sim._record_row)
            start = time.thread_time()
            sim.run()
            total = time.thread_time() - start
            if python:
                inst.do_step = vars(inst)["do_step"].__wrapped__
            stepping = sim.stepping
    finally:
        os.environ.pop("NFAD_PYTHON_STEPS", None)
    steps = sc.ticks
    model = TOTALS["model compute"]
    logging_ = TOTALS["logging"]
    lines = [f"  stepping: {stepping}; timed models: {', '.join(models)}"]
    if python:
        fmi = TOTALS["fmi calls"] - model
        parts = (("model compute", model), ("FMI calls (without the model)", fmi),
                 ("logging (read + CSV row)", logging_), ("master bookkeeping", total - TOTALS["fmi calls"] - logging_))
    else:
        parts = (("model compute", model), ("FMI calls + master loop (C)", total - model - logging_),
                 ("logging (CSV row)", logging_))
    for label, value in parts + (("total", total),):
        lines.append(f"    {label:32s} {value / steps * 1e6:7.1f} us/step  {100 * value / total:5.1f} %")
    # single-rate: per step each component gets one doStep, one batched get per type it is
    # observed in, one batched set per type it receives
    calls = sum(1 + len(coupling._reads[c]) + len(coupling._writes[c]) for c in sim.instances)
    if python:
        lines.append(f"    FMI calls per step (doStep, batched fmi2Get*/fmi2Set*): {calls}; "
                     f"{(TOTALS['fmi calls'] - model) / steps / calls * 1e6:.1f} us each on average without the "
                     f"model (the timers add some)")
    else:
        lines.append(f"    FMI calls per step: {calls}, made from C")
    lines.append(f"    least cost of one FMI call into a pythonfmu FMU (fmi2GetReal of one value, raw ctypes "
                 f"call): {round_trip * 1e6:.2f} us")
    return lines


# --------------------------------------------------------------------------- per-call cost
CALLS = ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2DoStep")
# run in the FMU's interpreter after initialization: the models' advance and
# refresh_outputs become no-ops, so that a call measures the FMI path (host, shim, glue),
# not the model (whose cost is the "model compute" line above)
NO_MODEL = """
import sys
for _m in list(sys.modules.values()):
    if getattr(_m, "__name__", "").startswith("nfad_") and ".models." in _m.__name__:
        for _c in list(vars(_m).values()):
            if isinstance(_c, type) and hasattr(_c, "VARIABLES"):
                _c.advance = lambda self, t, h: None
                _c.refresh_outputs = lambda self: None
"""


def _ship(fmus: Path):
    """The ShipPlant FMU extracted, its GUID and the value references the calls use:
    heading (GetReal), rudder_order (SetReal), rudder_hold_samples (GetInteger)."""
    import fmpy
    md = fmpy.read_model_description(str(fmus / "ShipPlant.fmu"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    where = Path(tempfile.mkdtemp(prefix="step_cost_"))
    fmpy.extract(str(fmus / "ShipPlant.fmu"), str(where))
    return where, md.guid, (vr["heading"], vr["rudder_order"], vr["rudder_hold_samples"])


def _fast_env(fast: bool):
    """The shim reads NFAD_FMU_NO_FAST_PATH at fmi2Instantiate."""
    import os
    if fast:
        os.environ.pop("NFAD_FMU_NO_FAST_PATH", None)
    else:
        os.environ["NFAD_FMU_NO_FAST_PATH"] = "1"


def per_call_fmpy(fmus: Path, fast: bool, n: int, repeats: int) -> dict:
    """ns per call (least batch mean) of the raw fmpy/ctypes functions with preallocated
    arrays, one value each, on ShipPlant in stepComplete."""
    import ctypes
    import shutil

    from fmpy.fmi2 import FMU2Slave
    where, guid, (get_vr, set_vr, int_vr) = _ship(fmus)
    _fast_env(fast)
    slave = FMU2Slave(guid=guid, unzipDirectory=str(where), modelIdentifier="ShipPlant", instanceName="calls")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    exec(NO_MODEL, {})
    c, f = slave.component, slave._functions
    one_r, one_i = (ctypes.c_double * 1)(), (ctypes.c_int * 1)()
    vrs = [(ctypes.c_uint * 1)(v) for v in (get_vr, set_vr, int_vr)]
    t = [0.0]

    def step():
        t[0] += 0.1
        return f["fmi2DoStep"](c, t[0] - 0.1, 0.1, 1)
    calls = {"fmi2GetReal": lambda: f["fmi2GetReal"](c, vrs[0], 1, one_r),
             "fmi2SetReal": lambda: f["fmi2SetReal"](c, vrs[1], 1, one_r),
             "fmi2GetInteger": lambda: f["fmi2GetInteger"](c, vrs[2], 1, one_i),
             "fmi2DoStep": step}
    out = {}
    for name in CALLS:
        call, best = calls[name], math.inf
        for _ in range(repeats):
            start = time.thread_time()
            for _ in range(n):
                if call() > 1:
                    raise RuntimeError(f"{name} failed in fmpy")
            best = min(best, (time.thread_time() - start) / n)
        out[name] = best * 1e9
    # the lambda's own cost is part of any Python host's loop; measured for reference
    noop, best = (lambda: 0), math.inf
    for _ in range(repeats):
        start = time.thread_time()
        for _ in range(n):
            noop()
        best = min(best, (time.thread_time() - start) / n)
    out["python loop + lambda"] = best * 1e9
    slave.terminate()
    slave.freeInstance()
    shutil.rmtree(where, ignore_errors=True)
    _fast_env(True)
    return out


def per_call_c_fmu(fmus: Path, n: int, repeats: int) -> dict:
    """The same raw fmpy calls into a C FMU (tests/thirdparty LinearNomotoShip, its
    compute a few multiplications) and into a library whose FMI functions do nothing
    (compiled here, given the argtypes and restype fmpy gave the C FMU's functions):
    the second is what fmpy's ctypes call itself costs any FMU, the floor; the first
    minus the floor is LinearNomotoShip's own work."""
    import ctypes
    import shutil
    import subprocess

    import fmpy
    from fmpy.fmi2 import FMU2Slave
    path = fmus / "thirdparty" / "LinearNomotoShip.fmu"
    if not path.is_file():
        return {}
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    where = Path(tempfile.mkdtemp(prefix="step_cost_c_"))
    fmpy.extract(str(path), str(where))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(where), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="c_calls")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    (where / "null.c").write_text(NULL_FMU)
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-o", str(where / "null.so"), str(where / "null.c")], check=True)
    null = ctypes.CDLL(str(where / "null.so"))
    for name in CALLS:  # fmpy's own prototypes for each function
        getattr(null, name).argtypes = slave._functions[name].argtypes
        getattr(null, name).restype = slave._functions[name].restype
    one_r, one_i = (ctypes.c_double * 1)(), (ctypes.c_int * 1)()
    get_vr, set_vr = (ctypes.c_uint * 1)(vr["psi_deg"]), (ctypes.c_uint * 1)(vr["delta_cmd_deg"])
    out = {}
    for label, c, f in (("C FMU", slave.component, slave._functions),
                        ("no-op", None, {name: getattr(null, name) for name in CALLS})):
        t = [0.0]

        def step(f=f, c=c, t=t):
            t[0] += 0.1
            return f["fmi2DoStep"](c, t[0] - 0.1, 0.1, 1)
        calls = {"fmi2GetReal": lambda f=f, c=c: f["fmi2GetReal"](c, get_vr, 1, one_r),
                 "fmi2SetReal": lambda f=f, c=c: f["fmi2SetReal"](c, set_vr, 1, one_r),
                 "fmi2GetInteger": lambda f=f, c=c: f["fmi2GetInteger"](c, get_vr, 1, one_i),
                 "fmi2DoStep": step}
        for name, call in calls.items():
            if label == "C FMU" and name == "fmi2GetInteger":
                continue  # LinearNomotoShip has no Integer variable
            best = math.inf
            for _ in range(repeats):
                start = time.thread_time()
                for _ in range(n):
                    call()
                best = min(best, (time.thread_time() - start) / n)
            out[f"{label} {name}"] = best * 1e9
    slave.terminate()
    slave.freeInstance()
    shutil.rmtree(where, ignore_errors=True)
    return out


NULL_FMU = """
#include <stddef.h>
int fmi2GetReal(void *c, const unsigned *vr, size_t n, double *v) { (void)c; (void)vr; (void)n; (void)v; return 0; }
int fmi2SetReal(void *c, const unsigned *vr, size_t n, const double *v) { (void)c; (void)vr; (void)n; (void)v; return 0; }
int fmi2GetInteger(void *c, const unsigned *vr, size_t n, int *v) { (void)c; (void)vr; (void)n; (void)v; return 0; }
int fmi2DoStep(void *c, double t, double h, int b) { (void)c; (void)t; (void)h; (void)b; return 0; }
"""


_EXE: list = []


def _chost_exe() -> Path:
    """benchmarks/chost_calls.c, compiled once per run."""
    import subprocess
    if not _EXE:
        exe = Path(tempfile.mkdtemp(prefix="step_cost_exe_")) / "chost_calls"
        subprocess.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(exe),
                        str(ROOT / "benchmarks" / "chost_calls.c"), "-ldl"], check=True)
        _EXE.append(exe)
    return _EXE[0]


def per_call_chost(fmus: Path, fast: bool, n: int, repeats: int) -> dict:
    """ns per call (least batch mean) in benchmarks/chost_calls.c, a plain C host."""
    import os
    import shutil
    import subprocess
    where, guid, vrs = _ship(fmus)
    exe = _chost_exe()
    env = dict(os.environ)
    env.pop("NFAD_FMU_NO_FAST_PATH", None)
    if not fast:
        env["NFAD_FMU_NO_FAST_PATH"] = "1"
    run = subprocess.run([str(exe), str(where), "ShipPlant", guid, str(n), str(repeats), *map(str, vrs), NO_MODEL],
                         capture_output=True, text=True, env=env, timeout=600)
    shutil.rmtree(where, ignore_errors=True)
    if run.returncode != 0:
        raise RuntimeError(f"chost_calls failed ({run.returncode}): {run.stderr}")
    return {line.split()[0]: min(map(float, line.split()[1:])) for line in run.stdout.splitlines()}


def per_step_ecos(fmus: Path, fast: bool, n: int, repeats: int, fmu: Path | None = None) -> dict:
    """us per ecos step of ShipPlant alone (its fmi2DoStep and the reads ecos makes each
    step), least batch mean; ``fmu``: another FMU instead (the C FMU, for ecos's own cost)."""
    import ecospy
    _fast_env(fast)
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("ship", fmu or fmus / "ShipPlant.fmu", 0.1)
    sim = ecospy.EcosSimulation(structure=structure, step_size=0.1)
    try:
        sim.init()
        exec(NO_MODEL, {})
        sim.step(n // 10)
        best = math.inf
        for _ in range(repeats):
            start = time.thread_time()
            sim.step(n)
            best = min(best, (time.thread_time() - start) / n)
    finally:
        sim.terminate()
        sim.free()
        _fast_env(True)
    return {"ecos step (1 FMU)": best * 1e9}


MEASURES = {"fmpy": per_call_fmpy, "chost": per_call_chost, "ecos": per_step_ecos}


def _in_process(key: str):
    """The measurement ``key`` in a fresh interpreter: two builds of one FMU cannot share
    one (pythonfmu caches the slave script's module by its file name, fmi-pitfalls item 1:
    the second build's FMU would run the first one's glue)."""
    import json
    import subprocess

    def measure(fmus: Path, fast: bool, n: int, repeats: int) -> dict:
        cmd = [sys.executable, str(Path(__file__).resolve()), "--measure", key, "--fmus", str(fmus),
               "--n", str(n), "--repeats", str(repeats)] + ([] if fast else ["--slow"])
        if "--tree" in sys.argv[:-1]:
            cmd += ["--tree", str(ROOT)]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
        if run.returncode != 0:
            raise RuntimeError(f"{key} measurement failed ({run.returncode}): {run.stderr}")
        return json.loads(run.stdout.splitlines()[-1])
    return measure


HOSTS = (("fmpy (ctypes)", _in_process("fmpy")), ("C host", per_call_chost), ("ecos (ecospy)", _in_process("ecos")))
TARGET_US = 1.5  # issue 13: each FMI call <= 1.5 us in fmpy, ecos and a C host


def per_call_report(fmus: Path, n: int = 2000, repeats: int = 15, before: Path | None = None,
                    rounds: int = 5) -> None:
    """Per-call costs in the three hosts. With ``before`` (the FMUs of another build, e.g.
    main's): both builds measured in turn, ``rounds`` times (the same load for both),
    mean and spread (min-max) of the rounds' figures."""
    print(f"  per call, ShipPlant, the model's advance/refresh_outputs made no-ops; CPU time of the "
          f"calling thread (other processes' load excluded), least mean of {repeats} batches of {n}; "
          f"fast path | pythonfmu's path (NFAD_FMU_NO_FAST_PATH=1):")
    builds = [("after", fmus)] if before is None else [("before", before.resolve()), ("after", fmus)]
    figures: dict = defaultdict(list)  # (build, host, call) -> [ns per round]
    for _ in range(rounds if before is not None else 1):
        for build, where in builds:
            for host, measure in HOSTS:
                for call, ns in measure(where, True, n, repeats).items():
                    figures[build, host, call].append(ns)
    for host, measure in HOSTS:
        slow = measure(fmus, False, n, repeats)
        parts = []
        for call in slow:
            after = figures["after", host, call]
            text = f"{call} {_spread(after)} | {slow[call] / 1e3:.2f} us"
            if before is not None:
                was = figures["before", host, call]
                text += f" (before {_spread(was)}; before/after {sum(was) / sum(after):.2f})"
            parts.append(text)
        print(f"    {host}: " + "; ".join(parts))
    reference = per_call_c_fmu(fmus, n, repeats)
    if reference:
        floor = {k.split()[1]: v for k, v in reference.items() if k.startswith("no-op")}
        c_fmu = {k.split()[2]: v for k, v in reference.items() if k.startswith("C FMU")}
        print("    fmpy (ctypes) into a library whose FMI functions do nothing (fmpy's argtypes): "
              + "; ".join(f"{k} {v / 1e3:.2f} us" for k, v in floor.items())
              + ": fmpy's own cost per call, the floor no FMU goes below")
        print("    fmpy (ctypes) into a C FMU (thirdparty LinearNomotoShip): "
              + "; ".join(f"{k} {v / 1e3:.2f} us (its own work {(v - floor[k]) / 1e3:+.2f})"
                          for k, v in c_fmu.items()))
        ecos_c = per_step_ecos(fmus, True, n, repeats, fmu=fmus / "thirdparty" / "LinearNomotoShip.fmu")
        print(f"    ecos, one step of the C FMU LinearNomotoShip alone: "
              f"{ecos_c['ecos step (1 FMU)'] / 1e3:.2f} us (ecos's own cost per step and its reads)")
    worst = {host: max(_mean(figures["after", host, call]) for call in
                       {c for b, h, c in figures if h == host}) for host, _ in HOSTS}
    print(f"  target each call <= {TARGET_US} us, fast path: " + "; ".join(
        f"{host} worst {value / 1e3:.2f} us ({'met' if value / 1e3 <= TARGET_US else 'missed'})"
        for host, value in worst.items()))


def _mean(values) -> float:
    return sum(values) / len(values)


def _spread(values) -> str:
    if len(values) == 1:
        return f"{values[0] / 1e3:.2f}"
    return f"{_mean(values) / 1e3:.2f} [{min(values) / 1e3:.2f}-{max(values) / 1e3:.2f}]"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop", type=float, default=1000.0)
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus")
    parser.add_argument("--no-calls", action="store_true", help="skip the per-call costs per host")
    parser.add_argument("--calls-only", action="store_true", help="only the per-call costs per host")
    parser.add_argument("--before", type=Path, default=None,
                        help="the FMUs of another build (e.g. main's): per-call costs of both, interleaved")
    parser.add_argument("--rounds", type=int, default=5, help="with --before: rounds of both builds")
    parser.add_argument("--measure", choices=sorted(MEASURES), help=argparse.SUPPRESS)  # one host, JSON
    parser.add_argument("--n", type=int, default=2000, help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=15, help=argparse.SUPPRESS)
    parser.add_argument("--slow", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--overhead-only", action="store_true",
                        help="only the master and the FMI path with the models made no-ops")
    parser.add_argument("--tree", type=Path, default=None,
                        help="the checkout whose master runs (default this one; with --overhead-only)")
    args = parser.parse_args(argv)
    from cosim.core import scenario

    if args.measure:
        import json
        print(json.dumps(MEASURES[args.measure](args.fmus.resolve(), not args.slow, args.n, args.repeats)))
        return 0
    if args.calls_only:
        per_call_report(args.fmus.resolve(), before=args.before, rounds=args.rounds)
        return 0
    sc = scenario.load(ROOT / "scenarios" / "course_change.toml").model_copy(update={"stop_time": args.stop})
    if args.overhead_only:
        overhead = {log: _no_model_run(sc, args.fmus.resolve(), log) for log in (True, False)}
        print(f"course_change, {args.stop:g} s at 0.1 s; {ROOT}; the master and the FMI path alone (every "
              f"model's advance and refresh_outputs a no-op), CPU time, least of 3 runs: "
              f"{overhead[True]:.1f} us/step with the 13 columns logged, {overhead[False]:.1f} us/step without")
        return 0
    print(f"course_change, {args.stop:g} s at 0.1 s ({sc.ticks} steps, 3 FMUs); {platform.machine()}, "
          f"Python {platform.python_version()}, {date.today()}")
    for python in (False, True):
        report = _breakdown(sc, args.fmus.resolve(), python)
        if report is None:
            return 2
        for line in report:
            print(line)
    overhead = {log: _no_model_run(sc, args.fmus.resolve(), log) for log in (True, False)}
    print(f"  the master and the FMI path alone (every model's advance and refresh_outputs a no-op, no "
          f"timers), least of 3 runs: {overhead[True]:.1f} us/step with the 13 columns logged, "
          f"{overhead[False]:.1f} us/step without")
    if not args.no_calls:
        per_call_report(args.fmus.resolve(), before=args.before, rounds=args.rounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
