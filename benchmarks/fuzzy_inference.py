#!/usr/bin/env python3
"""Fuzzy gain scheduling: the fast path against scikit-fuzzy's ControlSystemSimulation.

Prints the time per evaluation of each and their largest difference on a grid of
inputs (including points off the membership vertices and outside the universes).
A benchmark, not a test: figures vary with the machine (+-40 % on a shared one).
Usage: python benchmarks/fuzzy_inference.py [--repeat 2000]
"""
import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from components.models.fuzzy_gains import FuzzyGainScheduler, build_control_system, control_system_evaluate


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=2000, help="fast-path evaluations to time")
    parser.add_argument("--resolution", type=int, default=50)
    args = parser.parse_args(argv)

    fast = FuzzyGainScheduler(args.resolution)
    t = time.perf_counter()
    from skfuzzy import control as ctrl
    simulation = ctrl.ControlSystemSimulation(build_control_system(args.resolution))
    build = time.perf_counter() - t

    grid = [(e, ec) for e in np.linspace(-6.5, 6.5, 27) for ec in np.linspace(-1.1, 1.1, 23)]
    worst = np.zeros(3)
    t_cs = 0.0
    for e, ec in grid:
        t = time.perf_counter()
        reference = control_system_evaluate(simulation, e, ec)
        t_cs += time.perf_counter() - t
        worst = np.maximum(worst, np.abs(np.array(fast.evaluate(e, ec)) - np.array(reference)))
    rng = np.random.default_rng(1)
    points = rng.uniform([-6, -1], [6, 1], size=(args.repeat, 2))
    t = time.perf_counter()
    for e, ec in points:
        fast.evaluate(e, ec)
    t_fast = (time.perf_counter() - t) / args.repeat

    print(f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"ControlSystem build:            {build * 1e3:9.1f} ms")
    print(f"ControlSystem compute:          {t_cs / len(grid) * 1e6:9.1f} us per evaluation")
    print(f"fast path:                      {t_fast * 1e6:9.1f} us per evaluation")
    print(f"speed-up:                       {t_cs / len(grid) / t_fast:9.0f} x")
    print(f"largest |fast - ControlSystem| on {len(grid)} points: "
          f"dKp {worst[0]:.2e}, dKi {worst[1]:.2e}, dKd {worst[2]:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
