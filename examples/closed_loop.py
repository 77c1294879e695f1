#!/usr/bin/env python3
"""One closed course-keeping loop of the three FMUs, stepped through fmpy.

An interim main job until the scenario master lands: ShipPlant + Disturbances +
NfadAutopilot, a course change of 50 deg at t = 0 (the paper's chapter-5 setup),
Jacobi coupling at a fixed communication step. Writes a CSV, a PNG of heading and
rudder, and prints the paper's metrics. Only FMI is used here (fmpy's FMU2Slave).

Usage: python examples/closed_loop.py [--fmus fmus] [--out results/closed_loop]
       [--steering-step 8] [--stop 1000] [--step 0.1] [--mode nfad]
"""
from __future__ import annotations

import argparse
import csv
import math
import shutil
import sys
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

CONNECTIONS = [  # (from FMU, output) -> (to FMU, input)
    (("autopilot", "rudder_order"), ("ship", "rudder_order")),
    (("disturbances", "disturbance_rudder"), ("ship", "disturbance_rudder")),
    (("disturbances", "heading_disturbance"), ("ship", "heading_disturbance")),
    (("disturbances", "current_velocity_north"), ("ship", "current_velocity_north")),
    (("disturbances", "current_velocity_east"), ("ship", "current_velocity_east")),
    (("ship", "heading_measured"), ("autopilot", "heading_measured")),
    (("ship", "yaw_rate"), ("autopilot", "yaw_rate")),
    (("ship", "heading"), ("disturbances", "heading")),
]
LOGGED = [("ship", "heading"), ("ship", "heading_measured"), ("ship", "rudder_angle"),
          ("autopilot", "rudder_order"), ("ship", "position_north"), ("ship", "position_east"),
          ("disturbances", "disturbance_rudder"), ("disturbances", "heading_disturbance")]


LAST_RUN: dict = {}  # what the latest main() computed (for tests and scripts)


class Unit:
    def __init__(self, path: Path, name: str):
        self.md = fmpy.read_model_description(str(path))
        self.dir = fmpy.extract(str(path))
        self.vr = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()

    def set(self, name, value):
        v = self.vr[name]
        if v.type == "Real":
            self.slave.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "String":
            self.slave.setString([v.valueReference], [str(value)])

    def get(self, name):
        v = self.vr[name]
        if v.type == "Integer":
            return self.slave.getInteger([v.valueReference])[0]
        return self.slave.getReal([v.valueReference])[0]

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmus", type=Path, default=Path("fmus"))
    parser.add_argument("--out", type=Path, default=Path("results/closed_loop"))
    parser.add_argument("--steering-step", type=float, default=8.0)
    parser.add_argument("--stop", type=float, default=1000.0)
    parser.add_argument("--step", type=float, default=0.1)
    parser.add_argument("--mode", default="nfad")
    parser.add_argument("--course", type=float, default=50.0, help="ordered course, degrees")
    parser.add_argument("--set", action="append", default=[], metavar="FMU.VARIABLE=VALUE",
                        help="set a start value, e.g. --set autopilot.gain_source=direct "
                             "(FMU is ship, disturbances or autopilot)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    units = {"ship": Unit(args.fmus / "ShipPlant.fmu", "ship"),
             "disturbances": Unit(args.fmus / "Disturbances.fmu", "disturbances"),
             "autopilot": Unit(args.fmus / "NfadAutopilot.fmu", "autopilot")}
    parameters = {"autopilot": {"steering_step": args.steering_step, "mode": args.mode,
                                "heading_setpoint": math.radians(args.course)}}
    for item in args.set:
        target, _, text = item.partition("=")
        unit_name, _, variable = target.partition(".")
        if unit_name not in units or variable not in units[unit_name].vr or not text:
            parser.error(f"--set {item!r}: expected FMU.VARIABLE=VALUE with FMU one of {list(units)} "
                         f"and VARIABLE one of its variables")
        try:
            value = float(text)
        except ValueError:
            value = text
        parameters.setdefault(unit_name, {})[variable] = value
    rows = []
    try:
        for name, unit in units.items():
            unit.slave.setupExperiment(startTime=0.0)
            unit.slave.enterInitializationMode()
            for key, value in parameters.get(name, {}).items():
                unit.set(key, value)
        for _ in range(2):  # propagate initial outputs to inputs
            for (src, out), (dst, inp) in CONNECTIONS:
                units[dst].set(inp, units[src].get(out))
        for unit in units.values():
            unit.slave.exitInitializationMode()
        n = round(args.stop / args.step)
        for k in range(n + 1):
            t = k * args.step
            for (src, out), (dst, inp) in CONNECTIONS:
                units[dst].set(inp, units[src].get(out))
            rows.append([t] + [units[u].get(v) for u, v in LOGGED])
            if k == n:
                break
            for unit in units.values():  # Jacobi: all step from the same exchanged values
                unit.slave.doStep(currentCommunicationPoint=t, communicationStepSize=args.step)
        metrics = {name: units["autopilot"].get(name) for name in
                   ("energy_J", "steering_operations", "rudder_order_changes", "rudder_travel",
                    "rudder_order_integral_sq")}
    finally:
        csv_path = args.out / "closed_loop.csv"
        with csv_path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["time"] + [f"{u}.{v}" for u, v in LOGGED])
            writer.writerows(rows)
        for unit in units.values():
            unit.close()
    print(f"results: {csv_path}")
    for key, value in metrics.items():
        print(f"{key:>26}: {value:.6g}")
    LAST_RUN.clear()
    LAST_RUN.update(metrics=metrics, rows=rows, csv=csv_path)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        t = [r[0] for r in rows]
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        a1.plot(t, [math.degrees(r[1]) for r in rows], label="heading")
        a1.axhline(args.course, ls="--", c="k", lw=0.8, label="ordered course")
        a1.set_ylabel("heading [deg]")
        a1.legend()
        a2.plot(t, [math.degrees(r[4]) for r in rows], label="rudder order")
        a2.plot(t, [math.degrees(r[3]) for r in rows], label="rudder angle")
        a2.set_ylabel("rudder [deg]")
        a2.set_xlabel("time [s]")
        a2.legend()
        fig.suptitle(f"{args.mode}, steering every {args.steering_step:g} s")
        png = args.out / "closed_loop.png"
        fig.savefig(png, dpi=110)
        print(f"plot: {png}")
    except ImportError:
        print("matplotlib not installed: no plot")
    return 0


if __name__ == "__main__":
    sys.exit(main())
