#!/usr/bin/env python3
"""Throughput of ``nfad sweep``: the same sweep (8 cases of course_change by default:
2 steering steps x 4 Monte Carlo seeds, 300 s each) run

1. serially in this process (cosim.core.simulation, one case after the other: the floor);
2. on a LocalCluster of 1 worker process, then of 2 (cases run in the worker process);
3. optionally (``--subprocess``) on 2 workers with a fresh subprocess per case.

For each: cluster start-up (LocalCluster + workers ready), the sweep's wall time from
the first submission to the last row, cases/min without and with the start-up, the mean
case wall time, and the first case of each worker process against the later ones (the
worker's interpreter imports cosim and the FMUs' Python on its first case: the process
start-up cost, paid once per worker in the worker mode and once per case in the
subprocess mode). The speedup 2 workers / 1 worker is printed both ways. Every case's
metrics must agree bit for bit across the runs (checked).

A benchmark, not a test: figures depend on the machine and its load (printed).
Usage:
    python benchmarks/sweep_throughput.py [--cases 8] [--stop 300] [--fmus DIR] [--subprocess]
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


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


def serial(s, fmus: Path, out: Path) -> tuple[float, list]:
    from cosim.sweep import case as sweep_case
    rows = []
    t0 = time.perf_counter()
    for case in s.cases():
        spec = {"index": case.index, "label": case.label, "values": case.values, "scenario": case.data,
                "source": str(s.base.source), "fmus": str(fmus), "out": str(out / case.label),
                "final_values": ["autopilot.energy_J"], "timeout": None, "stop_file": None}
        rows.append(sweep_case.run_case(spec))
    return time.perf_counter() - t0, rows


def on_dask(s, fmus: Path, out: Path, workers: int, isolation: str) -> dict:
    from cosim import sweep
    t0 = time.perf_counter()
    cluster = sweep.Cluster(workers=workers)
    start = time.perf_counter() - t0
    try:
        t1 = time.perf_counter()
        result = sweep.run(s, fmus=fmus, out=out, cluster=cluster, isolation=isolation, progress=False,
                           plots=False)
        run_s = time.perf_counter() - t1
    finally:
        cluster.close()
    rows = result.rows
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["status"] != "ok"]
    firsts, later, seen = [], [], set()
    for r in sorted(rows, key=lambda r: r["index"]):
        (later if r["worker"] in seen else firsts).append(r["wall_time_s"])
        seen.add(r["worker"])
    return {"start_s": start, "run_s": run_s, "rows": rows, "firsts": firsts, "later": later}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=8, help="number of cases (even; default 8)")
    p.add_argument("--stop", type=float, default=300.0, help="stop time of each case, s (default 300)")
    p.add_argument("--fmus", type=Path, default=None, help="FMU folder (default: build into a temp folder)")
    p.add_argument("--subprocess", action="store_true", help="also 2 workers with a subprocess per case")
    args = p.parse_args(argv)
    from cosim import sweep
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
        s = sweep.load(path)
        n = s.n_cases
        print(f"{platform.node()}: {os.cpu_count()} CPUs, Python {platform.python_version()}; "
              f"load average before: {load_avg()}")
        print(f"sweep: {n} cases of course_change over {args.stop:g} s (0.1 s step)\n")
        ser_s, ser_rows = serial(s, fmus, tmp / "serial")
        print(f"serial, this process      : {ser_s:6.1f} s  {60 * n / ser_s:6.1f} cases/min  "
              f"(first case {ser_rows[0]['wall_time_s']:.2f} s, later mean "
              f"{statistics.mean(r['wall_time_s'] for r in ser_rows[1:]):.2f} s)")
        runs = {}
        plans = [(1, "worker"), (2, "worker")] + ([(2, "subprocess")] if args.subprocess else [])
        for workers, isolation in plans:
            r = runs[workers, isolation] = on_dask(s, fmus, tmp / f"{isolation}{workers}", workers, isolation)
            total = r["start_s"] + r["run_s"]
            mean = statistics.mean(x["wall_time_s"] for x in r["rows"])
            if isolation == "worker":
                detail = (f"first case per worker {statistics.mean(r['firsts']):.2f} s vs later "
                          f"{statistics.mean(r['later']) if r['later'] else float('nan'):.2f} s")
            else:
                detail = (f"case process incl. its start-up "
                          f"{statistics.mean(x.get('case_process_s', x['wall_time_s']) for x in r['rows']):.2f} s")
            print(f"{workers} worker{'s' if workers > 1 else ' '} ({isolation:10s}): cluster start-up "
                  f"{r['start_s']:4.1f} s, sweep {r['run_s']:6.1f} s: {60 * n / r['run_s']:6.1f} cases/min "
                  f"({60 * n / total:6.1f} with start-up); case wall mean {mean:.2f} s, {detail}")
        one, two = runs[1, "worker"], runs[2, "worker"]
        print(f"\nspeedup 2 workers / 1 worker: {one['run_s'] / two['run_s']:.2f}x (sweep only), "
              f"{(one['start_s'] + one['run_s']) / (two['start_s'] + two['run_s']):.2f}x (with cluster "
              f"start-up); 2 workers / serial: {ser_s / two['run_s']:.2f}x")
        if (2, "subprocess") in runs:
            sub = runs[2, "subprocess"]
            print(f"worker vs subprocess per case (2 workers): {sub['run_s'] / two['run_s']:.2f}x slower "
                  f"in subprocesses")
        keys = ("J_deg2", "heading_rms_deg", "rudder_travel_rad", "autopilot.energy_J_final")
        reference = {r["case"]: tuple(r.get(k) for k in keys) for r in ser_rows}
        for label, r in runs.items():
            for row in r["rows"]:
                assert tuple(row.get(k) for k in keys) == reference[row["case"]], (label, row["case"])
        print(f"metrics identical across all runs; load average after: {load_avg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
