#!/usr/bin/env python3
"""Where a co-simulation step's time goes: course_change at 0.1 s, our master and FMUs.

The run is timed in parts (perf_counter around each part, so the total is a little
slower than benchmarks/course_change.py measures):

* model compute: the pure models' own methods (advance, refresh_outputs, initialize)
  running inside the FMUs; pythonfmu FMUs run in this interpreter, so their model
  classes can be wrapped with timers here, after the FMUs have been instantiated;
* FMI calls: fmi2DoStep / fmi2Get* / fmi2Set* from the master, minus the model compute
  that happens inside them: ctypes, pythonfmu's C++ layer, the slave glue
  (components/fmi/slave.py: value checks, names);
* logging: reading the logged values and writing the CSV row;
* master: everything else (events, triggers, scheduling, bookkeeping).

A benchmark, not a test: figures depend on the machine. Usage:
    python benchmarks/step_cost.py [--stop 1000] [--fmus fmus]
"""
from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from collections import defaultdict
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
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
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            TOTALS[part] += time.perf_counter() - start
            COUNTS[part] += 1
            if nested:
                _depth[0] -= 1
    return wrapper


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
    start = time.perf_counter()
    for _ in range(n):
        function(ship.slave.component, vr, 1, out)
    return (time.perf_counter() - start) / n


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop", type=float, default=1000.0)
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus")
    args = parser.parse_args(argv)
    from cosim.core import instance, scenario, simulation

    sc = scenario.load(ROOT / "scenarios" / "course_change.toml").model_copy(update={"stop_time": args.stop})
    with tempfile.TemporaryDirectory() as out:
        sim = simulation.Simulation(sc, fmus=args.fmus.resolve(), out=out)
        sim.initialize()
        round_trip = _round_trip(sim)
        models = _wrap_models()
        if not models:
            print("error: no model classes found to time (are these our FMUs?)", file=sys.stderr)
            return 2
        inst = instance.Instance
        inst.do_step = _timed("fmi calls", inst.do_step)
        coupling = sim.coupling
        coupling.refresh = _timed("fmi calls", coupling.refresh)
        coupling.transfer = _timed("fmi calls", coupling.transfer)
        sim._record = _timed("logging", sim._record)
        start = time.perf_counter()
        sim.run()
        total = time.perf_counter() - start
    steps = sc.ticks
    model = TOTALS["model compute"]
    fmi = TOTALS["fmi calls"] - model
    logging_ = TOTALS["logging"]
    master = total - TOTALS["fmi calls"] - logging_
    print(f"course_change, {args.stop:g} s at 0.1 s ({steps} steps, 3 FMUs); {platform.machine()}, "
          f"Python {platform.python_version()}, {date.today()}")
    print(f"  timed models: {', '.join(models)}")
    for label, value in (("model compute", model), ("FMI calls (without the model)", fmi),
                         ("logging (read + CSV row)", logging_), ("master bookkeeping", master),
                         ("total", total)):
        print(f"  {label:32s} {value / steps * 1e6:7.1f} us/step  {100 * value / total:5.1f} %")
    # single-rate: per step each component gets one doStep, one batched get per type it is
    # observed in, one batched set per type it receives
    calls = sum(1 + len(coupling._reads[c]) + len(coupling._writes[c]) for c in sim.instances)
    print(f"  FMI calls per step (doStep, batched fmi2Get*/fmi2Set*): {calls}; "
          f"{fmi / steps / calls * 1e6:.1f} us each on average without the model")
    print(f"  least cost of one FMI call into a pythonfmu FMU (fmi2GetReal of one value, raw C "
          f"call): {round_trip * 1e6:.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
