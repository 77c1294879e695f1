"""The PNGs of a run and of a study (Fig. 5.2 / 5.3 of the paper redrawn). matplotlib is
imported when a plot is drawn (Agg backend, no display)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.scenario import Scenario


def run_plots(scenario: Scenario, columns: dict, out: Path) -> list[Path]:
    """The heading and rudder of every metric with a heading, and the track; the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    t = columns["time"]
    for kind, spec in scenario.metrics.items():
        if {"heading"} <= spec.keys():
            fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
            axes[0].plot(t, np.degrees(columns[spec["heading"]]), label=spec["heading"])
            if "setpoint_deg" in spec:
                axes[0].axhline(spec["setpoint_deg"], ls="--", c="k", lw=0.8, label="ordered course")
            axes[0].set_ylabel("heading [deg]")
            axes[0].legend(loc="best")
            rudder = spec.get("rudder")
            if rudder:
                axes[1].plot(t, np.degrees(columns[rudder]), label=rudder)
                axes[1].set_ylabel("rudder [deg]")
                axes[1].legend(loc="best")
            axes[1].set_xlabel("time [s]")
            fig.suptitle(f"{scenario.name}: {scenario.description}", fontsize=9)
            path = out / f"{scenario.name}_{kind}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
        if {"north", "east"} <= spec.keys():
            fig, ax = plt.subplots(figsize=(6, 6))
            ax.plot(columns[spec["east"]], columns[spec["north"]])
            ax.set_xlabel("east [m]")
            ax.set_ylabel("north [m]")
            ax.set_aspect("equal")
            ax.grid(True)
            ax.set_title(f"{scenario.name}: track", fontsize=9)
            path = out / f"{scenario.name}_track.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written




def overlay_plots(scenario: Scenario, runs: list, out: Path) -> list[Path]:
    """Heading and rudder of every variant on one figure each (Fig. 5.2 / 5.3 style)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    spec = next((s for s in scenario.metrics.values() if "heading" in s), None)
    if spec is None:
        return written
    for key, label, name in (("heading", "heading [deg]", "heading"), ("rudder", "rudder [deg]", "rudder")):
        if key not in spec:
            continue
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for variant, columns in runs:
            ax.plot(columns["time"], np.degrees(columns[spec[key]]), label=variant.label, lw=1.0)
        if key == "heading" and "setpoint_deg" in spec:
            ax.axhline(spec["setpoint_deg"], ls="--", c="k", lw=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"{scenario.name}: {name} ({spec[key]})", fontsize=9)
        path = out / f"{scenario.name}_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
