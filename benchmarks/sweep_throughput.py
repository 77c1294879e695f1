#!/usr/bin/env python3
"""Throughput of ``nfad sweep``, 2 workers against 1: the same sweep (8 cases of
course_change by default: 2 steering steps x 4 Monte Carlo seeds, 300 s each) run as a
user runs it, ``nfad sweep FILE --workers N -q`` in a fresh interpreter (``python -m
cosim.cli``), 1 and 2 workers interleaved (1,2 then 2,1, ...) ``--repeat`` times.

What is timed, per run (wall clock, this process):

- command -> table: from starting the command to its line "table: ..." (the table is
  written: Python start-up, imports, the sweep file and the FMUs checked, the
  LocalCluster started, the warm-ups, every case, the table);
- command -> exit: to the end of the process (the plots drawn, the cluster closed);
- from the sweep's summary JSON (``timings``): start-up (the LocalCluster and its
  workers ready, the worker plugin's imports done), warm-up (every worker loads the
  sweep's FMUs once, all at the same time, before the first case), cases (first case
  submitted to the last row), plots, close (the workers shut down; it overlaps the
  table and the plots);
- CPU: the whole command (its process and the worker processes it reaped), the
  coordinator process alone (``timings.coordinator_cpu_s``: this is what is serial),
  and each case's own CPU (``cpu_time_s`` of its row: the thread that runs it).

First case against later ones: each worker's first case (by case index) against its
others, wall and CPU; with the warm-up the first one should cost what the later ones
cost (the warm-up's own time is printed). The speedup 2 workers / 1 worker is printed
for command -> table, command -> exit and the cases alone, as the mean and spread of the
per-repeat ratios. Every case's metrics must agree bit for bit across all runs, and with
the cases run one after the other in this process (``--serial``, default on: the floor).

A benchmark, not a test: wall figures depend on the machine and its load (printed;
on a shared machine compare the CPU columns). Usage:
    python benchmarks/sweep_throughput.py [--cases 8] [--stop 300] [--repeat 3] [--fmus DIR]
                                          [--base main] [--plots] [--no-serial] [--subprocess]
``--base REV`` also runs that commit's cosim (unpacked with git archive; same FMUs, same
measuring code), interleaved with this checkout's runs, and prints after / before.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
KEYS = ("J_deg2", "heading_rms_deg", "rudder_travel_rad", "autopilot.energy_J_final")


def sweep_text(cases: int, stop: float) -> str:
    seeds = max(1, cases // 2)
    return f"""
name = "throughput"
base = "{ROOT / 'scenarios' / 'course_change.toml'}"
stop_time = {stop}
[axes]
steering_step = [6.0, 8.0]
"disturbances.seed" = {{ monte_carlo = {seeds}, seed = 1 }}
"""


def load_avg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def serial(path: Path, fmus: Path, out: Path) -> tuple[float, list]:
    """The floor: every case with run_case, one after the other, in this process."""
    from cosim import sweep
    from cosim.sweep import case as sweep_case
    from cosim.sweep.runner import case_specs
    s = sweep.load(path)
    s.check(fmus)
    rows = []
    t0 = time.perf_counter()
    for spec in case_specs(s, fmus, out):
        rows.append(sweep_case.run_case(spec))
    return time.perf_counter() - t0, rows


def unpack(base: str, where: Path) -> Path:
    """The source tree of commit ``base`` (git archive), to run its cosim on the same FMUs."""
    tree = where / "base"
    tree.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", base], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def command(path: Path, fmus: Path, out: Path, workers: int, isolation: str, plots: bool,
            tree: Path | None = None) -> dict:
    """``nfad sweep`` in a fresh interpreter, timed from here; ``tree``: run that source
    tree's cosim (PYTHONPATH, from a folder outside this checkout, so that neither the
    current folder nor the editable install of this checkout comes first; the worker
    processes inherit both)."""
    argv = [sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", str(workers), "--out", str(out),
            "--fmus", str(fmus), "--isolation", isolation, "-q"] + ([] if plots else ["--no-plots"])
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    cpu0 = children_cpu()
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=path.parent,
                            env=env)
    to_table = None
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if to_table is None and line.startswith("table: "):
            to_table = time.perf_counter() - t0
    stderr = proc.stderr.read()
    code = proc.wait()
    to_exit = time.perf_counter() - t0
    if code != 0 or to_table is None:
        raise SystemExit(f"nfad sweep --workers {workers} failed (exit {code}):\n{''.join(lines)}{stderr}")
    summary = json.loads((out / "throughput.sweep.json").read_text())
    with (out / "throughput.table.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    firsts, later, seen = [], [], set()
    for r in sorted(rows, key=lambda r: int(r["index"])):
        (later if r["worker"] in seen else firsts).append((float(r["wall_time_s"]), _number(r.get("cpu_time_s"))))
        seen.add(r["worker"])
    t = summary["timings"]
    warm = [w for w in t.get("warm_up") or [] if w.get("warmed")]
    # what the workers spent on no case nor warm-up while the cases ran (submission and
    # result round trips, the scheduler), per case
    busy = sum(float(r["wall_time_s"]) for r in rows)
    idle = (workers * t["cases_s"] - busy) / len(rows)
    return {"workers": workers, "to_table": to_table, "to_exit": to_exit, "cpu": children_cpu() - cpu0,
            "start": t["cluster_start_s"], "warm": t.get("warm_up_s", 0.0), "cases": t["cases_s"], "plots": t.get("plots_s", 0.0),
            "close": t.get("close_s", 0.0), "coordinator_cpu": t.get("coordinator_cpu_s", float("nan")),
            "case_cpu": sum(_number(r.get("cpu_time_s")) for r in rows), "firsts": firsts, "later": later,
            "warm_wall": [w["wall_time_s"] for w in warm], "idle": idle, "warm_cpu": [w["cpu_time_s"] for w in warm],
            "metrics": {r["case"]: tuple(r.get(k) for k in KEYS) for r in rows}}


def ms(values: list, scale: float = 1.0, digits: int = 2) -> str:
    """mean +- sd [min] of ``values`` (nan: not measured, left out)."""
    values = [v * scale for v in values if v == v]
    if not values:
        return "-"
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.{digits}f} +- {sd:.{digits}f} [{min(values):.{digits}f}]"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=8, help="number of cases (even; default 8)")
    p.add_argument("--stop", type=float, default=300.0, help="stop time of each case, s (default 300)")
    p.add_argument("--repeat", type=int, default=3, help="runs of each worker count, interleaved (default 3)")
    p.add_argument("--fmus", type=Path, default=None, help="FMU folder (default: build into a temp folder)")
    p.add_argument("--base", default=None, help="also run this commit's cosim (e.g. main), interleaved: before/after")
    p.add_argument("--plots", action="store_true", help="let the command draw its plots (default --no-plots)")
    p.add_argument("--no-serial", action="store_true", help="skip the serial floor in this process")
    p.add_argument("--subprocess", action="store_true", help="also 2 workers with a subprocess per case")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = args.fmus
        if fmus is None:
            import build_fmus
            fmus = tmp / "fmus"
            assert build_fmus.main(["--out", str(fmus)]) == 0
        fmus = fmus.resolve()
        path = tmp / "throughput.toml"
        path.write_text(sweep_text(args.cases, args.stop))
        n = 2 * max(1, args.cases // 2)
        sides = {"this checkout": None}
        if args.base:
            rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.base], check=True,
                                 capture_output=True, text=True).stdout.strip()
            sides[f"base {rev}"] = unpack(args.base, tmp)
        print(f"{platform.node()}: {os.cpu_count()} CPUs, Python {platform.python_version()}; "
              f"load average before: {load_avg()}")
        print(f"sweep: {n} cases of course_change over {args.stop:g} s (0.1 s step), `nfad sweep -q"
              f"{'' if args.plots else ' --no-plots'}`, 1 and 2 workers interleaved, {args.repeat} repeats"
              f"{', sides: ' + ', '.join(sides) if len(sides) > 1 else ''}\n")
        reference = None
        if not args.no_serial:
            ser_s, ser_rows = serial(path, fmus, tmp / "serial")
            reference = {r["case"]: tuple(_text(r.get(k)) for k in KEYS) for r in ser_rows}
            print(f"serial floor (run_case one after the other in this process): {ser_s:.2f} s "
                  f"(first case {ser_rows[0]['wall_time_s']:.2f} s, later mean "
                  f"{statistics.mean(r['wall_time_s'] for r in ser_rows[1:]):.2f} s)\n")
        runs: dict = {(side, w): [] for side in sides for w in (1, 2)}
        order = list(runs)
        print(" W  rep  cmd->table  cmd->exit  start-up  cases  plots  close | CPU: command  coordinator  "
              "cases | first case wall/CPU  later wall/CPU  warm-up wall  idle/case  side")
        for rep in range(args.repeat):
            for side, workers in (order if rep % 2 == 0 else order[::-1]):
                r = command(path, fmus, tmp / f"{len(runs[side, workers])}_{workers}_{side.split()[0]}", workers,
                            "worker", args.plots, sides[side])
                runs[side, workers].append(r)
                first_wall = statistics.mean(w for w, _ in r["firsts"])
                first_cpu = statistics.mean(c for _, c in r["firsts"])
                later_wall = statistics.mean(w for w, _ in r["later"]) if r["later"] else float("nan")
                later_cpu = statistics.mean(c for _, c in r["later"]) if r["later"] else float("nan")
                warm = f"{statistics.mean(r['warm_wall']):.2f}" if r["warm_wall"] else "-"
                print(f" {workers}  {rep:3d}  {r['to_table']:9.2f}  {r['to_exit']:9.2f}  {r['start']:8.2f}  "
                      f"{r['cases']:5.2f}  {r['plots']:5.2f}  {r['close']:5.2f} | {r['cpu']:12.2f}  "
                      f"{r['coordinator_cpu']:11.2f}  {r['case_cpu']:5.2f} | {first_wall:9.2f} / {first_cpu:.2f}"
                      f"   {later_wall:8.2f} / {later_cpu:.2f}   {warm:>12s}  {r['idle']:9.3f}  {side}", flush=True)
        for side in sides:
            print(f"\n{side}: mean +- sd [min] over {args.repeat} repeats, s:")
            for workers in (1, 2):
                rs = runs[side, workers]
                print(f"  {workers} worker{'s' if workers > 1 else ' '}: command->table "
                      f"{ms([r['to_table'] for r in rs])}, ->exit {ms([r['to_exit'] for r in rs])}, start-up "
                      f"{ms([r['start'] for r in rs])}, warm-up phase {ms([r['warm'] for r in rs])}, cases "
                      f"{ms([r['cases'] for r in rs])}; CPU command "
                      f"{ms([r['cpu'] for r in rs])}, coordinator {ms([r['coordinator_cpu'] for r in rs])}; "
                      f"workers idle per case {ms([r['idle'] for r in rs], digits=3)}")
                firsts = [x for r in rs for x in r["firsts"]]
                later = [x for r in rs for x in r["later"]]
                print(f"             first case per worker: wall {ms([w for w, _ in firsts])}, CPU "
                      f"{ms([c for _, c in firsts])}; later cases: wall {ms([w for w, _ in later])}, CPU "
                      f"{ms([c for _, c in later])}; warm-up per worker: wall "
                      f"{ms([w for r in rs for w in r['warm_wall']])}, CPU "
                      f"{ms([c for r in rs for c in r['warm_cpu']])}")
            print("  speedup 2 workers / 1 worker (per-repeat ratios, mean +- sd [min]):")
            for key, what in (("to_table", "command -> table"), ("to_exit", "command -> exit"),
                              ("cases", "cases alone (warm workers: first case to last row)")):
                ratios = [a[key] / b[key] for a, b in zip(runs[side, 1], runs[side, 2])]
                print(f"    {what:45s} {ms(ratios)}")
            if not args.no_serial:
                print(f"    {'2 workers cases / serial floor':45s} {ms([ser_s / r['cases'] for r in runs[side, 2]])}")
        if len(sides) > 1:
            (head, _), (base, _) = sides.items()
            print(f"\n{head} / {base} (per-repeat ratios of wall times, below 1 = faster now):")
            for workers in (1, 2):
                for key, what in (("to_table", "command -> table"), ("to_exit", "command -> exit")):
                    ratios = [a[key] / b[key] for a, b in zip(runs[head, workers], runs[base, workers])]
                    print(f"  {workers} worker{'s' if workers > 1 else ' '} {what:20s} {ms(ratios)}")
        if args.subprocess:
            r = command(path, fmus, tmp / "sub2", 2, "subprocess", args.plots)
            print(f"\n2 workers, a subprocess per case: command->table {r['to_table']:.2f} s, cases {r['cases']:.2f} s "
                  f"(worker isolation: {statistics.mean(x['cases'] for x in runs['this checkout', 2]):.2f} s)")
            runs["subprocess", 2] = [r]
        for (side, workers), rs in runs.items():
            for r in rs:
                if reference is None:
                    reference = r["metrics"]
                assert r["metrics"] == reference, f"metrics differ ({side}, {workers} workers)"
        print(f"\nmetrics identical across all runs{' and the serial floor' if not args.no_serial else ''}; "
              f"load average after: {load_avg()}")
    return 0


def _number(text) -> float:
    """A number of the table CSV (nan where the column is missing: an earlier commit's table)."""
    return float(text) if text not in (None, "") else float("nan")


def _text(value) -> str:
    """A metric as the table CSV writes it (repr of a float)."""
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


if __name__ == "__main__":
    sys.exit(main())
