"""After a run: the metrics a scenario asks for (``[metrics]``), its plots, and studies
(``[[variants]]``: the same scenario with changes, one run each, one table).

Metric kinds and their keys (variable names are 'component.variable'):

* ``course_keeping``: heading, rudder (the held order), setpoint_deg; the steering
  instants come from the scenario's steering step.
* ``turning_circle``: heading, north, east, length (m), execute_time (s).
* ``zigzag``: heading, rudder, angle_deg.
* ``pullout``: heading, yaw_rate, release_time (s).
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from . import metrics as metric_functions
from .scenario import Scenario

HEADLINE = {  # the keys printed in tables, per metric kind
    "course_keeping": ["J_deg2", "steering_operations", "rudder_changes", "integral_delta_sq_rad2s",
                       "rudder_travel_rad", "overshoot_deg", "rise_time_s", "settling_time_s",
                       "heading_rms_deg"],
    "turning_circle": ["advance_m", "transfer_m", "tactical_diameter_m", "steady_turning_diameter_m",
                       "advance_L", "transfer_L", "tactical_diameter_L", "time_to_90deg_s",
                       "time_to_180deg_s", "time_to_360deg_s"],
    "zigzag": ["first_overshoot_deg", "second_overshoot_deg", "initial_turning_time_s",
               "time_to_check_yaw_s", "period_s"],
    "pullout": ["residual_yaw_rate_deg_s", "time_constant_s", "yaw_rate_at_release_deg_s"],
}


def read_csv(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    data = np.array([[float(x) for x in row] for row in body]) if body else np.zeros((0, len(header)))
    return {name: data[:, i] for i, name in enumerate(header)}


def evaluate(scenario: Scenario, columns: dict) -> dict:
    """Compute every metric the scenario declares from the logged columns."""
    results = {}
    t = columns["time"]

    def col(spec, key):
        name = spec[key]
        if name not in columns:
            raise KeyError(f"metrics.{kind}.{key}: {name!r} is not logged (add it to logging.variables)")
        return columns[name]

    for kind, spec in scenario.metrics.items():
        if kind == "course_keeping":
            steering = scenario.steering.step if scenario.steering and scenario.steering.step > 0 else None
            results[kind] = metric_functions.course_keeping(
                t, col(spec, "heading"), col(spec, "rudder"), math.radians(spec.get("setpoint_deg", 0.0)),
                steering_step=steering, change_time=spec.get("change_time"))
        elif kind == "turning_circle":
            results[kind] = metric_functions.turning_circle(
                t, col(spec, "heading"), col(spec, "north"), col(spec, "east"), float(spec["length"]),
                execute_time=float(spec.get("execute_time", 0.0)))
        elif kind == "zigzag":
            results[kind] = metric_functions.zigzag(t, col(spec, "heading"), col(spec, "rudder"),
                                                    float(spec["angle_deg"]))
        elif kind == "pullout":
            results[kind] = metric_functions.pullout(t, col(spec, "heading"), col(spec, "yaw_rate"),
                                                     float(spec["release_time"]))
        else:
            raise KeyError(f"metrics.{kind}: unknown metric kind (known: {', '.join(HEADLINE)})")
    return metric_functions.to_jsonable(results)


def _plot_run(scenario: Scenario, columns: dict, out: Path) -> list[Path]:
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


def after_run(sim, plots: bool = True) -> list[str]:
    """Metrics JSON (and plots) for a finished Simulation; lines to print."""
    scenario = sim.scenario
    if not scenario.metrics:
        return []
    columns = read_csv(sim.result_csv)
    results = evaluate(scenario, columns)
    path = sim.out / f"{scenario.name}.metrics.json"
    path.write_text(json.dumps(results, indent=2) + "\n")
    lines = [f"metrics: {path}"]
    for kind, values in results.items():
        for key in HEADLINE.get(kind, []):
            if key in values:
                lines.append(f"  {kind}.{key} = {values[key]:.6g}")
    if plots:
        lines += [f"plot: {p}" for p in _plot_run(scenario, columns, sim.out)]
    return lines


def with_steering_step(sim, step: float, args):
    from .scenario import ScenarioError
    from .simulation import Simulation
    from .scenario import from_dict
    if sim.scenario.steering is None:
        raise ScenarioError(f"{sim.scenario.name}: --steering-step needs a [steering] section in the scenario")
    data = sim.scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["steering"]["step"] = step
    changed = from_dict(data, f"{sim.scenario.source} (--steering-step {step})", sim.scenario.source)
    return Simulation(changed, fmus=sim.fmus, out=sim.out, logging_on=sim.logging_on)


def _overlay(scenario: Scenario, runs: list, out: Path) -> list[Path]:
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


def run_study(scenario: Scenario, fmus, out: Path, progress=None, plots: bool = True) -> list[str]:
    """Run every variant of the scenario; write a table (CSV and Markdown) and plots."""
    from .simulation import Simulation
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, runs, lines = [], [], []
    for variant in scenario.variants:
        case = scenario.with_variant(variant)
        sim = Simulation(case, fmus=fmus, out=out / case.name)
        sim.run(progress=progress(variant.label, case.ticks) if progress else None)
        columns = read_csv(sim.result_csv)
        results = evaluate(case, columns)
        (sim.out / f"{case.name}.metrics.json").write_text(json.dumps(results, indent=2) + "\n")
        row = {"case": variant.label, "wall_time_s": round(sim.metadata["wall_time_s"], 2)}
        for kind, values in results.items():
            for key in HEADLINE.get(kind, []):
                if key in values:
                    row[key] = values[key]
        rows.append(row)
        runs.append((variant, columns))
    if scenario.compare is not None:
        lines += _compare_variants(scenario, runs, rows)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    table_csv = out / f"{scenario.name}.table.csv"
    with table_csv.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    table_md = out / f"{scenario.name}.table.md"
    table_md.write_text(markdown_table(rows, keys, scenario.references) + "\n")
    lines.append(f"table: {table_csv}")
    lines.append(table_md.read_text())
    if plots:
        lines += [f"plot: {p}" for p in _overlay(scenario, runs, out)]
        for variant, columns in runs:
            case = scenario.with_variant(variant)
            lines += [f"plot: {p}" for p in _plot_run(case, columns, out / case.name)]
    return lines


def _compare_variants(scenario: Scenario, runs: list, rows: list) -> list[str]:
    """Tube comparison of each variant's signals with the reference variant's."""
    spec = scenario.compare
    reference = dict((v.label, c) for v, c in runs)[spec.reference]
    lines = [f"tube comparison with '{spec.reference}' (abs_tol {spec.abs_tol:g}, rel_tol "
             f"{spec.rel_tol:g}, time_tol {spec.time_tol:g}):"]
    for (variant, columns), row in zip(runs, rows):
        if variant.label == spec.reference:
            continue
        for signal in spec.signals:
            result = metric_functions.tube_compare(reference["time"], reference[signal], columns["time"],
                                                   columns[signal], spec.abs_tol, spec.rel_tol, spec.time_tol)
            row[f"{signal}_max_deviation"] = result["max_deviation"]
            row[f"{signal}_in_tube"] = bool(result["passed"])
            lines.append(f"  {variant.label}: {signal}: {'inside' if result['passed'] else 'OUTSIDE'} the "
                         f"tube, max deviation {result['max_deviation']:.3g}")
    return lines


def _fmt(value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.4g}"
    return str(value)


def markdown_table(rows: list, keys: list, references: dict) -> str:
    """Cases as columns, metrics as rows; reference values (e.g. the paper's) beside."""
    cases = [r["case"] for r in rows]
    header = "| metric | " + " | ".join(cases) + (" | reference |" if references else " |")
    lines = [header, "|" + "---|" * (len(cases) + 1 + (1 if references else 0))]
    for key in keys:
        if key == "case":
            continue
        cells = [_fmt(r.get(key, float("nan"))) for r in rows]
        line = f"| {key} | " + " | ".join(cells) + " |"
        if references:
            ref = [f"{c}: {_fmt(references[c][key])}" for c in cases if key in references.get(c, {})]
            line += f" {'; '.join(ref) or '-'} |"
        lines.append(line)
    return "\n".join(lines)
