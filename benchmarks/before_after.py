#!/usr/bin/env python3
"""course_change.py on an earlier commit and on this checkout, in one session, runs
interleaved: the before/after figures of a speed change under the same load.

The earlier commit is unpacked (``git archive``) into a temporary folder and its FMUs are
built there with its own build_fmus.py (the glue, the models and the status shim travel
inside the FMUs, so each side runs its own); then, ``--repeat`` times, one run of each
kind on each side (this checkout's benchmarks/course_change.py with ``--tree``, so both
sides are measured by the same code). Prints each side's mean +- sd [least] per step,
wall and CPU, the ratios ours/floor, and after/before per kind. Usage:
    python benchmarks/before_after.py [--base main] [--repeat 3] [--stop 3000] [--no-ecos]
        [--keep DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks" / "course_change.py"


def unpack(base: str, where: Path) -> Path:
    tree = where / "base"
    tree.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", base], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    print(f"building the FMUs of {base} in {tree} ...", flush=True)
    subprocess.run([sys.executable, "build_fmus.py"], cwd=tree, check=True, stdout=subprocess.DEVNULL)
    return tree


def one_run(tree: Path, stop: float, kinds: str, out: Path) -> dict:
    subprocess.run([sys.executable, str(BENCH), "--tree", str(tree), "--stop", str(stop), "--repeat", "1",
                    "--only", kinds, "--json", str(out)], check=True, stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())["us_per_step"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", default="main", help="the earlier commit (default main)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--stop", type=float, default=3000.0)
    parser.add_argument("--no-ecos", action="store_true")
    parser.add_argument("--keep", type=Path, default=None, help="unpack and build the base there, and keep it")
    args = parser.parse_args(argv)
    base_rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.base], check=True,
                              capture_output=True, text=True).stdout.strip()
    head_rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    work = Path(tempfile.mkdtemp(prefix="before_after_")) if args.keep is None else args.keep
    kinds = "ours,floor,ours_quiet,floor_quiet" + ("" if args.no_ecos else ",ecos")
    try:
        base = work / "base" if (work / "base" / "fmus" / "ShipPlant.fmu").is_file() else unpack(args.base, work)
        sides = {f"before ({base_rev})": base, f"after ({head_rev}{'+' if _dirty() else ''})": ROOT}
        runs: dict = {side: {} for side in sides}
        for i in range(args.repeat):
            for side, tree in sides.items():
                print(f"run {i + 1}/{args.repeat}: {side}; load average "
                      f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
                for kind, fig in one_run(tree, args.stop, kinds, work / "run.json").items():
                    for clock in ("wall", "cpu"):
                        runs[side].setdefault(kind, {}).setdefault(clock, []).extend(fig[clock]["runs"])
                    runs[side][kind].setdefault("heading", set()).update(fig["heading_deg"])
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    print(f"course_change {args.stop:g} s at 0.1 s, us per step, mean +- sd [least] of {args.repeat} runs")
    for clock in ("cpu", "wall"):
        print(f"  {clock} time:")
        means: dict = {}
        for side, kinds_run in runs.items():
            means[side] = {}
            for kind, fig in kinds_run.items():
                v = fig[clock]
                means[side][kind] = statistics.fmean(v)
                sd = statistics.stdev(v) if len(v) > 1 else 0.0
                print(f"    {side:22s} {kind:12s} {means[side][kind]:7.1f} +- {sd:5.1f} [{min(v):7.1f}]"
                      f"  heading {', '.join(f'{h:.6f}' for h in sorted(fig['heading']))} deg")
            m = means[side]
            print(f"    {side:22s} ours/floor = {m['ours'] / m['floor']:.2f} logged, "
                  f"{m['ours_quiet'] / m['floor_quiet']:.2f} not logged"
                  + (f"; ours/ecos = {m['ours_quiet'] / m['ecos']:.2f}" if "ecos" in m else ""))
        before, after = means.values()
        print("    after/before per step: " + ", ".join(f"{k} {after[k] / before[k]:.2f}" for k in before))
    return 0


def _dirty() -> bool:
    return bool(subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    sys.exit(main())
