#!/usr/bin/env python3
"""course_change over 3000 s at a 0.1 s step (the paper's stop time), three ways:

1. our master (cosim) running the three FMUs;
2. the same three pure models stepped in-process without FMI (the Python floor);
3. ecos (ecospy) running the same FMUs with the same connections.

Prints wall and CPU times, the ratios ours/floor and ours/ecos, and the final heading of each:
the floor does the same computation as the master (Jacobi, inputs from the outputs at
t_k, the ship's outputs refreshed after its inputs are set) and ends on the same
heading to the last bit; ecos too, here. Both ratios are given with the CSV logging
and without it (the floor then writes the same CSV columns: logging is not FMI cost).
Each run is repeated (``--repeat``, round robin over the kinds so that a change in the
machine's load touches all of them alike); the figures are the mean, the standard
deviation and the least of the repeats, the ratios those of the means. ``--tree`` runs
another checkout's master and models (e.g. the commit before a change, see
benchmarks/before_after.py) with this script; ``--json`` writes every figure.

A benchmark, not a test: figures depend on the machine. Usage:
    python benchmarks/course_change.py [--stop 3000] [--fmus fmus] [--repeat 3] [--no-ecos]
        [--only ours,floor,ours_quiet,floor_quiet,ecos] [--tree CHECKOUT] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if "--tree" in sys.argv[:-1]:  # the checkout whose cosim and models run (before any import of them)
    ROOT = Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()
sys.path.insert(0, str(ROOT))


def run_master(stop: float, fmus: Path, log: bool = True) -> tuple[float, float, float]:
    from cosim.core import scenario, simulation
    sc = scenario.load(ROOT / "scenarios" / "course_change.toml")
    update = {"stop_time": stop}
    if not log:  # only the final heading (the CSV keeps t0 and the last row)
        update["logging"] = sc.logging.model_copy(update={"variables": ["ship.heading"],
                                                          "decimation": round(stop / sc.step)})
        update["metrics"] = {}
    sc = sc.model_copy(update=update)
    with tempfile.TemporaryDirectory() as out:
        sim = simulation.Simulation(sc, fmus=fmus, out=out)
        start, cpu = time.perf_counter(), time.process_time()
        sim.run()
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        from cosim.core.recorder import read_csv
        heading = read_csv(sim.result_csv)["ship.heading"][-1]
    return wall, cpu, heading


LOGGED = [("ship", "heading"), ("ship", "heading_measured"), ("ship", "yaw_rate"), ("ship", "rudder_angle"),
          ("autopilot", "rudder_order"), ("ship", "position_north"), ("ship", "position_east"),
          ("disturbances", "disturbance_rudder"), ("disturbances", "heading_disturbance"),
          ("autopilot", "energy_J"), ("autopilot", "steering_operations"),
          ("autopilot", "rudder_order_integral_sq"), ("autopilot", "rudder_travel")]  # as the scenario logs


def run_floor(stop: float, h: float = 0.1, log: bool = True) -> tuple[float, float, float]:
    """The same loop, Jacobi, with the pure models and no FMI; with ``log`` it writes
    the same CSV columns every step as the scenario does (logging is not FMI cost)."""
    import csv

    from components.models.autopilot import NfadAutopilot
    from components.models.disturbances import Disturbances
    from components.models.ship import ShipPlant
    ship, dist, ap = ShipPlant(), Disturbances(), NfadAutopilot(mode="nfad", steering_step=8.0)
    ap.heading_setpoint = math.radians(50.0)
    start, cpu = time.perf_counter(), time.process_time()
    dist.initialize(0.0)
    ship.disturbance_rudder, ship.heading_disturbance = dist.disturbance_rudder, dist.heading_disturbance
    ship.initialize(0.0)
    ap.heading_measured, ap.yaw_rate = ship.heading_measured, ship.yaw_rate
    ap.initialize(0.0)
    models = {"ship": ship, "disturbances": dist, "autopilot": ap}
    logged = [(models[c], v) for c, v in LOGGED]
    out = tempfile.NamedTemporaryFile("w", newline="", suffix=".csv")
    writer = csv.writer(out)
    writer.writerow(["time"] + [f"{c}.{v}" for c, v in LOGGED])
    if log:
        writer.writerow([0.0, *[getattr(m, v) for m, v in logged]])
    for k in range(round(stop / h)):
        t = k * h
        # Jacobi as the master does it: every input from the outputs as they were at t_k
        rudder_order, yaw_rate, heading_measured, heading = (ap.rudder_order, ship.yaw_rate,
                                                             ship.heading_measured, ship.heading)
        ship.rudder_order = rudder_order
        ship.disturbance_rudder, ship.heading_disturbance = dist.disturbance_rudder, dist.heading_disturbance
        ship.current_velocity_north, ship.current_velocity_east = (dist.current_velocity_north,
                                                                   dist.current_velocity_east)
        ship.refresh_outputs()  # as the FMU does after its inputs are set (direct feedthrough)
        ap.heading_measured, ap.yaw_rate = heading_measured, yaw_rate
        dist.heading = heading
        dist.advance(t, h)
        ship.advance(t, h)
        ap.advance(t, h)
        if log:
            writer.writerow([(k + 1) * h, *[getattr(m, v) for m, v in logged]])
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    out.close()
    return wall, cpu, ship.heading


def run_ecos(stop: float, fmus: Path, h: float = 0.1) -> tuple[float, float, float]:
    import ecospy
    s = ecospy.EcosSimulationStructure()
    for name, fmu in (("disturbances", "Disturbances"), ("ship", "ShipPlant"), ("autopilot", "NfadAutopilot")):
        s.add_model(name, fmus / f"{fmu}.fmu", h)
    for a, b in [("autopilot::rudder_order", "ship::rudder_order"),
                 ("disturbances::disturbance_rudder", "ship::disturbance_rudder"),
                 ("disturbances::heading_disturbance", "ship::heading_disturbance"),
                 ("disturbances::current_velocity_north", "ship::current_velocity_north"),
                 ("disturbances::current_velocity_east", "ship::current_velocity_east"),
                 ("ship::heading_measured", "autopilot::heading_measured"),
                 ("ship::yaw_rate", "autopilot::yaw_rate"), ("ship::heading", "disturbances::heading")]:
        s.make_real_connection(a, b)
    s.add_parameter_set("p", {"autopilot::steering_step": 8.0, "autopilot::mode": "nfad",
                              "autopilot::heading_setpoint": math.radians(50.0)})
    sim = ecospy.EcosSimulation(structure=s, step_size=h)
    try:
        sim.init(parameter_set="p")
        start, cpu = time.perf_counter(), time.process_time()
        sim.step(round(stop / h))
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        heading = sim.get_real("ship::heading")
    finally:
        sim.terminate()
        sim.free()
    return wall, cpu, heading


KINDS = {"ours": "ours (cosim + FMUs), 13 columns logged", "floor": "floor (pure models), same CSV",
         "ours_quiet": "ours, no logging", "floor_quiet": "floor, no logging",
         "ecos": "ecos (ecospy + FMUs), no logging"}


def _stats(values: list) -> dict:
    return {"mean": statistics.fmean(values), "sd": statistics.stdev(values) if len(values) > 1 else 0.0,
            "min": min(values), "runs": values}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop", type=float, default=3000.0)
    parser.add_argument("--fmus", type=Path, default=None, help="default: fmus/ of the checkout")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each kind (default 3)")
    parser.add_argument("--no-ecos", action="store_true", help="skip the ecos runs")
    parser.add_argument("--only", default=",".join(KINDS), help="the kinds to run, comma separated")
    parser.add_argument("--tree", type=Path, default=None, help="the checkout to run (default this one)")
    parser.add_argument("--json", type=Path, default=None, help="write the figures there too")
    args = parser.parse_args(argv)
    fmus = (args.fmus or ROOT / "fmus").resolve()
    kinds = [k for k in args.only.split(",") if k in KINDS and not (k == "ecos" and args.no_ecos)]
    n = round(args.stop / 0.1)
    print(f"course_change, {args.stop:g} s at 0.1 s; {platform.machine()}, Python "
          f"{platform.python_version()}, {date.today()}; {ROOT}; load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}; {args.repeat} runs of each")
    # warm-up, not timed: the process imports what the FMUs' Python needs (numpy, scipy,
    # skfuzzy) once, as the floor's imports happen before its timing starts; every timed
    # run of ours still extracts, instantiates and initializes its three FMUs
    run_master(10.0, fmus, log=False)
    runs = {"ours": lambda: run_master(args.stop, fmus), "floor": lambda: run_floor(args.stop),
            "ours_quiet": lambda: run_master(args.stop, fmus, log=False),
            "floor_quiet": lambda: run_floor(args.stop, log=False), "ecos": lambda: run_ecos(args.stop, fmus)}
    measured: dict = {k: {"wall": [], "cpu": [], "heading_deg": []} for k in kinds}
    for _ in range(args.repeat):
        for kind in kinds:
            wall, cpu, heading = runs[kind]()
            measured[kind]["wall"].append(wall / n * 1e6)
            measured[kind]["cpu"].append(cpu / n * 1e6)
            measured[kind]["heading_deg"].append(math.degrees(heading))
    figures: dict = {"stop": args.stop, "steps": n, "tree": str(ROOT), "date": str(date.today()),
                     "machine": platform.machine(), "python": platform.python_version(),
                     "load_average": os.getloadavg(), "repeat": args.repeat, "us_per_step": {}}
    print("  us per step: mean +- sd [least] of the runs, wall time and CPU time of this process")
    for kind in kinds:
        wall, cpu = _stats(measured[kind]["wall"]), _stats(measured[kind]["cpu"])
        headings = sorted(set(measured[kind]["heading_deg"]))
        figures["us_per_step"][kind] = {"wall": wall, "cpu": cpu, "heading_deg": headings}
        print(f"  {KINDS[kind]:40s} wall {wall['mean']:6.1f} +- {wall['sd']:5.1f} [{wall['min']:6.1f}]   "
              f"CPU {cpu['mean']:6.1f} +- {cpu['sd']:5.1f} [{cpu['min']:6.1f}]   heading "
              + ", ".join(f"{h:.6f}" for h in headings) + " deg")
    # on a shared machine the wall time also counts the time other processes held the
    # cores; both are printed, the ratios of each (of the means)
    ratios: dict = {}
    for clock in ("wall", "cpu"):
        mean = {k: figures["us_per_step"][k][clock]["mean"] for k in kinds}
        r = ratios[clock] = {}
        if "ours" in mean and "floor" in mean:
            r["ours/floor logged"] = mean["ours"] / mean["floor"]
        if "ours_quiet" in mean and "floor_quiet" in mean:
            r["ours/floor not logged"] = mean["ours_quiet"] / mean["floor_quiet"]
        if "ours_quiet" in mean and "ecos" in mean:
            r["ours/ecos not logged"] = mean["ours_quiet"] / mean["ecos"]
        if r:
            print(f"  {clock:4s}: " + "; ".join(f"{name} = {value:.2f}" for name, value in r.items())
                  + " (targets: ours/floor <= 1.5, ours/ecos <= 1.0)")
    figures["ratios"] = ratios
    # issue 13's figures, measured on main when it was filed (same machine, CPU): 155 us per
    # step logged, 115 us not logged; the target is 2x better
    issue = {"ours": 155.0, "ours_quiet": 115.0}
    against = {k: issue[k] / figures["us_per_step"][k]["cpu"]["mean"] for k in issue if k in figures["us_per_step"]}
    if against:
        figures["against_issue_13"] = against
        print("  CPU against issue 13's figures (155 us logged, 115 us not logged per step): "
              + "; ".join(f"{'logged' if k == 'ours' else 'not logged'} {v:.2f}x" for k, v in against.items())
              + " faster (target 2x)")
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
