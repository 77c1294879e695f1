#!/usr/bin/env python3
"""Real-time pacing accuracy: course_change cut to --stop s, paced at --factor, --repeats times.

Prints, per repeat and as mean and spread, the wall time of the run itself (from the first
step to the end of the last step's wait, not FMU loading or closing) against the target
stop/factor, their ratio, and the pacer's overruns and worst lag. A benchmark, not a test:
figures depend on the machine and its load. Usage:
    python benchmarks/pacing.py [--stop 20] [--factor 10] [--repeats 5] [--fmus fmus]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.core import scenario as scenario_mod  # noqa: E402
from cosim.core import simulation  # noqa: E402


def one(scenario, fmus: Path, factor: float, out: Path):
    sim = simulation.Simulation(scenario, fmus=fmus, out=out, pacing=factor)
    sim.initialize()
    ended = []
    started = time.monotonic()
    sim.run(progress=lambda tick, total: ended.append(time.monotonic()) if tick == total else None)
    return ended[0] - started, sim.metadata["real_time"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stop", type=float, default=20.0)
    p.add_argument("--factor", type=float, default=10.0)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--fmus", type=Path, default=ROOT / "fmus")
    args = p.parse_args(argv)
    base = scenario_mod.load(ROOT / "scenarios" / "course_change.toml")
    data = base.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["stop_time"] = args.stop
    scenario = scenario_mod.from_dict(data, f"course_change (stop {args.stop:g} s)", base.source)
    target = args.stop / args.factor
    walls = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            wall, meta = one(scenario, args.fmus.resolve(), args.factor, Path(tmp) / str(i))
            walls.append(wall)
            print(f"repeat {i + 1}: {wall:.4f} s (target {target:g} s, ratio {wall / target:.4f}), "
                  f"overruns {meta['overruns']}/{meta['steps']}, worst lag {meta['worst_lag_s'] * 1e3:.1f} ms")
    spread = statistics.stdev(walls) if len(walls) > 1 else 0.0
    print(f"mean {statistics.mean(walls):.4f} s, sd {spread:.4f} s, min {min(walls):.4f}, max {max(walls):.4f}; "
          f"mean ratio {statistics.mean(walls) / target:.4f} (the test's bound: within 5 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
