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
  date, machine, Python and load average it was measured at.
* ``scenarios``: the README's table of the other scenarios, each row's figures read from the
  metrics of the same runs (``SCENARIO_ROWS``: the words around them; the trial values are
  the paper's Table 3.2, quoted).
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
    load = ", load average {:.1f}".format(os.getloadavg()[0]) if hasattr(os, "getloadavg") else ""
    return (f"{os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
            f"{datetime.date.today().isoformat()}{load}")


def case_metrics(name: str, out: Path, scenarios: Path | None = None) -> dict:
    """{variant label (None for a scenario without variants): its metrics.json} of a run into ``out``."""
    from cosim.cli.common import scenario_folders, scenario_path
    from cosim.core.scenario import load
    scenario = load(scenario_path(name, scenario_folders(scenarios)))
    if not scenario.variants:
        return {None: json.loads((out / f"{scenario.name}.metrics.json").read_text())}
    found = {}
    for variant in scenario.variants:
        case = scenario.with_variant(variant).name
        found[variant.label] = json.loads((out / case / f"{case}.metrics.json").read_text())
    return found


def _largest_deviation(out: Path, name: str, signal: str) -> float:
    import csv
    with open(out / f"{name}.table.csv", newline="") as f:
        return max(float(r[f"{signal}_max_deviation"]) for r in csv.DictReader(f) if r.get(f"{signal}_max_deviation"))


def _course_change(m, out):
    r = m[None]["course_keeping"]
    return (f"one run of the paper's setup (NFAD, 8 s): J {r['J_deg2']:.0f} deg², {r['steering_operations']:.0f} "
            f"steering operations, overshoot {r['overshoot_deg']:.1f} deg, inside +-2 deg after "
            f"{r['settling_time_s']:.0f} s; heading and rudder plot")


def _controller_comparison(m, out):
    ck = {label: r["course_keeping"] for label, r in m.items()}
    travel = ", ".join(f"{label} {r['rudder_travel_rad']:.2f}" for label, r in ck.items())
    settle = ", ".join(f"{label} {r['settling_time_s']:.0f}" for label, r in ck.items())
    return (f"pid, fuzzy_pid, nf, nd, nfad on the same disturbance realisation (one seed): rudder travel "
            f"[rad] {travel}; settling into +-2 deg [s] {settle}; over 20 seeds (`nfad sweep "
            f"controller_comparison_mc`): docs/paper-choices.md")


def _turning_circle(m, out):
    sb, port = m["starboard"]["turning_circle"], m["port"]["turning_circle"]
    return (f"35 deg, starboard / port, ballast: tactical diameter {sb['tactical_diameter_L']:.2f} L / "
            f"{port['tactical_diameter_L']:.2f} L, advance {sb['advance_L']:.2f} L, transfer {sb['transfer_L']:.2f} L "
            f"(trial, Table 3.2: 3.35 L, 3.63 L, 2.11 L; the paper's simulation 3.10 L)")


def _zigzag(m, out):
    a, b = m["10/10"]["zigzag"], m["20/20"]["zigzag"]
    return (f"10/10: overshoots {a['first_overshoot_deg']:.1f} / {a['second_overshoot_deg']:.1f} deg; "
            f"20/20: {b['first_overshoot_deg']:.1f} / {b['second_overshoot_deg']:.1f} deg")


def _pullout(m, out):
    rates = [r["pullout"]["residual_yaw_rate_deg_s"] for r in m.values()]
    stable = all(r["pullout"].get("residual_sign") == 0.0 for r in m.values())
    return (f"residual yaw rate {' / '.join(f'{x:+.4f}' for x in rates)} deg/s ({' / '.join(m)}): "
            + ("directionally stable" if stable else "a residual rate of turn: not directionally stable"))


def _sea_states(m, out):
    js = [r["course_keeping"]["J_deg2"] for r in m.values()]
    return f"sea states 0-9 with the spectral wave model: J {js[0]:.0f} deg² (0) to {js[-1]:.0f} deg² (9)"


def _swap(m, out):
    return (f"ship and autopilot replaced by third-party C FMUs (degrees, other names): heading within "
            f"{_largest_deviation(out, 'swap', 'heading'):.1e} rad of our FMUs")


# scenario -> its row's text from {variant label: metrics} and the results folder
SCENARIO_ROWS = {"course_change": _course_change, "controller_comparison": _controller_comparison,
                 "turning_circle": _turning_circle, "zigzag": _zigzag, "pullout": _pullout,
                 "sea_states": _sea_states, "swap": _swap}


def scenarios_block(runs: dict) -> str:
    """The README's scenario table from ``runs`` {name: (run, out folder, metrics)}."""
    lines = ["| scenario | what it shows |", "|---|---|"]
    lines += [f"| `{name}` | {row(runs[name][2], runs[name][1])} |" for name, row in SCENARIO_ROWS.items()]
    return "\n".join(lines)


def run_times_block(runs: list, measured_on: str) -> str:
    lines = ["| scenario | `nfad run NAME --no-plots` | rows written |", "|---|---|---|"]
    lines += [f"| `{r['scenario']}` | {r['wall_s']:.1f} s | {r['rows']} |" for r in runs]
    lines += ["", f"Measured by `python tools/readme_figures.py` on {measured_on}, one run each, start-up "
                  f"included, plots not drawn."]
    return "\n".join(lines)


def make_runs(fmus: Path | None, work: Path, names=SCENARIOS) -> dict:
    """{name: (run, out folder, metrics)}: every scenario run once, for every block."""
    runs = {}
    for name in names:
        out = Path(work) / name
        run = run_scenario(name, fmus, out)
        runs[name] = (run, out, case_metrics(name, out))
    return runs


BLOCKS = {"run_times": lambda runs: run_times_block([r for r, _, _ in runs.values()], machine()),
          "scenarios": scenarios_block}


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
    with tempfile.TemporaryDirectory(prefix="readme_figures_") as work:
        runs = make_runs(args.fmus, Path(work))
        for name in args.only or BLOCKS:
            text = replace(text, name, BLOCKS[name](runs))
            print(f"{args.readme}: block {name} rewritten")
    args.readme.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
