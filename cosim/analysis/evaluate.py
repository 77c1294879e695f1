"""A scenario's ``[metrics]`` evaluated on a run's result columns, and written as
``<name>.metrics.json``: the one place that does it (after a run, in a study, in a sweep
case). Nothing here knows about FMI.

Metric kinds and their keys are in :mod:`cosim.core.metric_kinds`; ``EVALUATORS`` has one
entry per kind (a test checks that the two agree). Variable names are 'component.variable':

* ``course_keeping``: heading, rudder (the held order), setpoint_deg; the steering
  instants are the rows where the ``updates`` column (the autopilot's update counter)
  changed, else they come from the scenario's steering step (our autopilot's semantics:
  t0 + k * step), else from the changes of the rudder order.
  Every signal is converted from its column's unit (``Columns.in_unit``).
* ``turning_circle``: heading, north, east, length (m), execute_time (s).
* ``zigzag``: heading, rudder, angle_deg.
* ``pullout``: heading, yaw_rate, release_time (s).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..core.columns import Columns
from ..core.metric_kinds import HEADLINE, METRIC_UNITS
from ..core.recorder import read_csv
from ..errors import UnitError
from . import metrics
from .plots import run_plots


def _course_keeping(scenario, t, col, spec):
    steering = scenario.steering.step if scenario.steering and scenario.steering.step > 0 else None
    updates = col("updates") if "updates" in spec else None
    return metrics.course_keeping(t, col("heading"), col("rudder"), math.radians(spec.get("setpoint_deg", 0.0)),
                                  steering_step=None if updates is not None else steering,
                                  change_time=spec.get("change_time"), updates=updates)


def _turning_circle(scenario, t, col, spec):
    return metrics.turning_circle(t, col("heading"), col("north"), col("east"), float(spec["length"]),
                                  execute_time=float(spec.get("execute_time", 0.0)))


def _zigzag(scenario, t, col, spec):
    return metrics.zigzag(t, col("heading"), col("rudder"), float(spec["angle_deg"]))


def _pullout(scenario, t, col, spec):
    return metrics.pullout(t, col("heading"), col("yaw_rate"), float(spec["release_time"]))


# metric kind -> f(scenario, time, col(key) -> logged column, spec) -> {metric: value}
EVALUATORS = {"course_keeping": _course_keeping, "turning_circle": _turning_circle, "zigzag": _zigzag,
              "pullout": _pullout}


def evaluate(scenario, columns: dict) -> dict:
    """Compute every metric the scenario declares from the logged columns (strict JSON values).

    Each signal is converted from its column's unit to the unit the metric computes in
    (``METRIC_UNITS``: rad, rad/s, m); ``columns`` is a :class:`Columns` (what
    ``read_csv`` gives); a column of unknown unit (a CSV without its metadata, a plain
    dict) is taken to be in the metric's unit already."""
    results = {}
    table = columns if isinstance(columns, Columns) else Columns(columns)
    for kind, spec in scenario.metrics.items():
        def col(key, kind=kind, spec=spec):
            name = spec[key]
            if name not in table:
                raise KeyError(f"metrics.{kind}.{key}: {name!r} is not logged (add it to logging.variables)")
            wanted = METRIC_UNITS.get(key)
            if wanted is None:
                return np.asarray(table[name], dtype=float)
            try:
                return table.in_unit(name, wanted, assume=wanted)
            except UnitError as error:
                raise UnitError(f"metrics.{kind}.{key}: {error}") from None
        if kind not in EVALUATORS:
            raise KeyError(f"metrics.{kind}: unknown metric kind (known: {', '.join(EVALUATORS)})")
        results[kind] = EVALUATORS[kind](scenario, columns["time"], col, spec)
    return metrics.to_jsonable(results)


def evaluate_run(scenario, columns: dict, out: Path) -> tuple[dict, Path]:
    """``evaluate`` (nothing if the scenario declares no metrics), written to
    ``out/<name>.metrics.json``; (the results, the file)."""
    results = evaluate(scenario, columns) if scenario.metrics else {}
    path = Path(out) / f"{scenario.name}.metrics.json"
    path.write_text(json.dumps(results, indent=2) + "\n")
    return results, path


def headline(results: dict) -> list[tuple[str, str, object]]:
    """(kind, key, value) of the headline metrics (tables, the CLI's summary), in table order."""
    return [(kind, key, values[key]) for kind, values in results.items()
            for key in HEADLINE.get(kind, []) if key in values]


def after_run(sim, plots: bool = True) -> list[str]:
    """Metrics JSON (and plots) for a finished Simulation; lines to print."""
    scenario = sim.scenario
    if not scenario.metrics:
        return []
    columns = read_csv(sim.result_csv)
    results, path = evaluate_run(scenario, columns, sim.out)
    lines = [f"metrics: {path}"]
    lines += [f"  {kind}.{key} = {value:.6g}" for kind, key, value in headline(results)]
    if plots:
        lines += [f"plot: {p}" for p in run_plots(scenario, columns, sim.out, results=results)]
    return lines
