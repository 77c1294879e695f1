#!/usr/bin/env python3
"""Soak: course_change for 10^6 steps (10^5 s at 0.1 s) with our master and FMUs, the
process's memory (resident set size) measured as it goes.

The baseline is taken after a warm-up (1 % of the steps: imports, arenas and caches
settled); the run fails (exit 1) if the resident set at the end exceeds the baseline by
more than --max-growth percent (default 10). The CSV is decimated (one row per
--decimation steps) so that the disk does not dominate. Prints a table of samples.
A benchmark, not a test: about 5 min on this machine. Usage:
    python benchmarks/soak.py [--steps 1000000] [--fmus fmus] [--max-growth 10]
"""
from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def rss_mib() -> float:
    return psutil.Process().memory_info().rss / 2 ** 20


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus")
    parser.add_argument("--max-growth", type=float, default=10.0, help="percent")
    parser.add_argument("--decimation", type=int, default=1000)
    parser.add_argument("--samples", type=int, default=10)
    args = parser.parse_args(argv)
    from cosim.core import scenario, simulation

    sc = scenario.load(ROOT / "scenarios" / "course_change.toml")
    sc = sc.model_copy(update={"stop_time": args.steps * sc.step,
                               "logging": sc.logging.model_copy(update={"decimation": args.decimation})})
    print(f"soak: course_change, {args.steps} steps at {sc.step:g} s; {platform.machine()}, "
          f"Python {platform.python_version()}, {date.today()}")
    warmup = max(1, args.steps // 100)
    every = max(1, args.steps // args.samples)
    with tempfile.TemporaryDirectory() as out:
        sim = simulation.Simulation(sc, fmus=args.fmus.resolve(), out=out)
        start_rss = rss_mib()
        sim.initialize()
        started = time.perf_counter()
        baseline = None
        print(f"  {'step':>9s} {'sim time (s)':>12s} {'wall (s)':>9s} {'RSS (MiB)':>10s}")
        print(f"  {0:9d} {0.0:12.0f} {0.0:9.1f} {rss_mib():10.1f}  (after initialization; "
              f"{start_rss:.1f} MiB before)")
        try:
            while not sim.finished:
                sim.step()
                if sim.tick == warmup:
                    baseline = rss_mib()
                    print(f"  {sim.tick:9d} {sim.time:12.0f} {time.perf_counter() - started:9.1f} "
                          f"{baseline:10.1f}  (baseline, after warm-up)")
                elif sim.tick % every == 0:
                    print(f"  {sim.tick:9d} {sim.time:12.0f} {time.perf_counter() - started:9.1f} "
                          f"{rss_mib():10.1f}", flush=True)
        finally:
            end = rss_mib()
            sim.close()
        wall = time.perf_counter() - started
    growth = 100.0 * (end - baseline) / baseline
    print(f"  {args.steps} steps in {wall:.1f} s ({wall / args.steps * 1e6:.0f} us/step); RSS "
          f"{baseline:.1f} -> {end:.1f} MiB: {growth:+.2f} % (limit {args.max_growth:g} %)")
    if growth > args.max_growth:
        print("FAIL: memory grew more than the limit", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
