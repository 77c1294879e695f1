#!/usr/bin/env python3
"""course_change over 3000 s at a 0.1 s step (the paper's stop time), three ways:

1. our master (cosim) running the three FMUs;
2. the same three pure models stepped in-process without FMI (the Python floor);
3. ecos (ecospy) running the same FMUs with the same connections.

Prints wall times, the ratios ours/floor and ours/ecos, and the final heading of each
(they should agree closely; ecos initializes differently, so not to the last bit).
A benchmark, not a test: figures depend on the machine. Usage:
    python benchmarks/course_change.py [--stop 3000] [--fmus fmus]
"""
from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run_master(stop: float, fmus: Path) -> tuple[float, float]:
    from cosim import scenario, simulation
    sc = scenario.load(ROOT / "scenarios" / "course_change.toml")
    sc = sc.model_copy(update={"stop_time": stop})
    with tempfile.TemporaryDirectory() as out:
        sim = simulation.Simulation(sc, fmus=fmus, out=out)
        start = time.perf_counter()
        sim.run()
        wall = time.perf_counter() - start
        from cosim.postprocess import read_csv
        heading = read_csv(sim.result_csv)["ship.heading"][-1]
    return wall, heading


def run_floor(stop: float, h: float = 0.1) -> tuple[float, float]:
    """The same loop, Jacobi, with the pure models and no FMI."""
    from components.models.autopilot import NfadAutopilot
    from components.models.disturbances import Disturbances
    from components.models.ship import ShipPlant
    ship, dist, ap = ShipPlant(), Disturbances(), NfadAutopilot(mode="nfad", steering_step=8.0)
    ap.heading_setpoint = math.radians(50.0)
    start = time.perf_counter()
    dist.initialize(0.0)
    ship.disturbance_rudder, ship.heading_disturbance = dist.disturbance_rudder, dist.heading_disturbance
    ship.initialize(0.0)
    ap.heading_measured, ap.yaw_rate = ship.heading_measured, ship.yaw_rate
    ap.initialize(0.0)
    for k in range(round(stop / h)):
        t = k * h
        ship.rudder_order = ap.rudder_order
        ship.disturbance_rudder, ship.heading_disturbance = dist.disturbance_rudder, dist.heading_disturbance
        ship.current_velocity_north, ship.current_velocity_east = (dist.current_velocity_north,
                                                                   dist.current_velocity_east)
        ship.refresh_outputs()
        ap.heading_measured, ap.yaw_rate = ship.heading_measured, ship.yaw_rate
        dist.heading = ship.heading
        dist.advance(t, h)
        ship.advance(t, h)
        ap.advance(t, h)
    return time.perf_counter() - start, ship.heading


def run_ecos(stop: float, fmus: Path, h: float = 0.1) -> tuple[float, float]:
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
        start = time.perf_counter()
        sim.step(round(stop / h))
        wall = time.perf_counter() - start
        heading = sim.get_real("ship::heading")
    finally:
        sim.terminate()
        sim.free()
    return wall, heading


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop", type=float, default=3000.0)
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus")
    args = parser.parse_args(argv)
    fmus = args.fmus.resolve()
    print(f"course_change, {args.stop:g} s at 0.1 s; {platform.machine()}, Python "
          f"{platform.python_version()}, {date.today()}")
    ours, h_ours = run_master(args.stop, fmus)
    floor, h_floor = run_floor(args.stop)
    ecos, h_ecos = run_ecos(args.stop, fmus)
    n = round(args.stop / 0.1)
    print(f"  ours (cosim + FMUs): {ours:7.2f} s  ({ours / n * 1e6:6.0f} us/step)  heading {math.degrees(h_ours):.6f} deg")
    print(f"  floor (pure models): {floor:7.2f} s  ({floor / n * 1e6:6.0f} us/step)  heading {math.degrees(h_floor):.6f} deg")
    print(f"  ecos (ecospy + FMUs):{ecos:7.2f} s  ({ecos / n * 1e6:6.0f} us/step)  heading {math.degrees(h_ecos):.6f} deg")
    print(f"  ours/floor = {ours / floor:.2f} (target <= 1.3), ours/ecos = {ours / ecos:.2f} (target <= 1.2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
