#!/usr/bin/env python3
"""Rewrite the README's generated blocks from real runs: the text between
``<!-- readme_figures:NAME -->`` and ``<!-- /readme_figures:NAME -->`` is replaced by what
``BLOCKS[NAME]`` makes of fresh ``nfad run`` results (nothing in a block is typed by hand).

    python tools/readme_figures.py                 # every block (runs every scenario: minutes)
    python tools/readme_figures.py --only run_times --fmus fmus
    python tools/readme_figures.py --check         # the markers parse; nothing is run

Blocks:

* ``run_times``: each scenario of the README's table run by ``nfad run NAME --no-plots -q`` in
  a subprocess (what a user waits for, start-up included): wall time, rows written, and the
  date, machine and Python it was measured on.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SCENARIOS = ("steering_step", "course_change", "controller_comparison", "turning_circle", "zigzag", "pullout",
             "sea_states", "swap")
OPEN = re.compile(r"<!-- readme_figures:([A-Za-z0-9_]+) -->")
CLOSE = re.compile(r"<!-- /readme_figures:([A-Za-z0-9_]+) -->")


def blocks(text: str) -> dict:
    """NAME -> (start, end) of each block's body; ValueError naming a marker without its pair,
    a nested or repeated block."""
    found, at = {}, 0
    opens = list(OPEN.finditer(text))
    closes = {m.group(1): m for m in CLOSE.finditer(text)}
    if len(closes) != len(CLOSE.findall(text)):
        raise ValueError("a readme_figures block is closed twice")
    for m in opens:
        name = m.group(1)
        if name in found:
            raise ValueError(f"readme_figures:{name} opens twice")
        close = closes.get(name)
        if close is None or close.start() < m.end():
            raise ValueError(f"readme_figures:{name} has no closing <!-- /readme_figures:{name} --> after it")
        if m.start() < at:
            raise ValueError(f"readme_figures:{name} opens inside another block")
        inner = OPEN.search(text, m.end(), close.start())
        if inner:
            raise ValueError(f"readme_figures:{inner.group(1)} opens inside readme_figures:{name}")
        found[name] = (m.end(), close.start())
        at = close.end()
    stray = set(closes) - set(found)
    if stray:
        raise ValueError(f"closing marker without an opening one: {', '.join(sorted(stray))}")
    return found


def replace(text: str, name: str, body: str) -> str:
    """``text`` with block ``name``'s body replaced by ``body`` (framed by newlines)."""
    start, end = blocks(text)[name]
    return text[:start] + "\n" + body.strip("\n") + "\n" + text[end:]


def run_scenario(name: str, fmus: Path | None, out: Path, scenarios: Path | None = None) -> dict:
    """``nfad run NAME --no-plots -q`` in a subprocess: {scenario, wall_s, rows, exit}."""
    args = [sys.executable, "-m", "cosim.cli", "run", str(name), "--out", str(out), "--no-plots", "-q"]
    if fmus is not None:
        args += ["--fmus", str(Path(fmus).resolve())]
    if scenarios is not None:
        args += ["--scenarios", str(scenarios)]
    started = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True, cwd=out.parent)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise RuntimeError(f"nfad run {name} exited {done.returncode}: {done.stderr.strip()}")
    rows = sum(json.loads(p.read_text()).get("rows", 0) for p in out.glob("**/*.metadata.json"))
    return {"scenario": str(name), "wall_s": wall, "rows": rows, "exit": done.returncode}


def machine() -> str:
    return (f"{os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
            f"{datetime.date.today().isoformat()}")


def run_times_block(runs: list, measured_on: str) -> str:
    lines = ["| scenario | `nfad run NAME --no-plots` | rows written |", "|---|---|---|"]
    lines += [f"| `{r['scenario']}` | {r['wall_s']:.1f} s | {r['rows']} |" for r in runs]
    lines += ["", f"Measured by `python tools/readme_figures.py` on {measured_on}, one run each, start-up "
                  f"included, plots not drawn."]
    return "\n".join(lines)


def make_run_times(fmus: Path | None, names=SCENARIOS) -> str:
    with tempfile.TemporaryDirectory(prefix="readme_figures_") as work:
        runs = [run_scenario(name, fmus, Path(work) / name) for name in names]
    return run_times_block(runs, machine())


BLOCKS = {"run_times": make_run_times}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", action="append", choices=list(BLOCKS), help="only this block (repeat)")
    p.add_argument("--fmus", type=Path, default=None, help="the FMU folder (default: nfad's)")
    p.add_argument("--readme", type=Path, default=README)
    p.add_argument("--check", action="store_true", help="only check that the markers parse")
    args = p.parse_args(argv)
    text = args.readme.read_text()
    try:
        found = blocks(text)
    except ValueError as error:
        print(f"{args.readme}: {error}", file=sys.stderr)
        return 1
    missing = [name for name in BLOCKS if name not in found]
    if missing:
        print(f"{args.readme}: no block {', '.join(missing)}", file=sys.stderr)
        return 1
    if args.check:
        return 0
    for name in args.only or BLOCKS:
        text = replace(text, name, BLOCKS[name](args.fmus))
        print(f"{args.readme}: block {name} rewritten")
    args.readme.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
