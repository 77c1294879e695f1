"""A scenario's ``[metrics]`` evaluated on a run's result columns, and written as
``<name>.metrics.json``: the one place that does it (after a run, in a study, in a sweep
case). Nothing here knows about FMI.

Metric kinds and their keys are in :mod:`cosim.core.metric_kinds`; ``EVALUATORS`` has one
entry per kind (a test checks that the two agree). Variable names are 'component.variable':

* ``course_keeping``: heading, rudder (the held order), setpoint_deg (else the set point
  the scenario's events give, :func:`setpoint`); the steering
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


def setpoint(scenario, spec: dict, t) -> tuple[object, object]:
    """course_keeping's set point [rad] (a scalar or one value per row) and change time:
    ``setpoint_deg`` if given (and ``change_time``); else the scenario's timed events on
    the set-point input (``Scenario.setpoint_schedule``): at each row the value of the
    last event at or before it (the first event's value before it), the change time the
    first event's (the step response is of that change, up to the next). Without either,
    0 (an autopilot's set point left at its start value, taken to be 0)."""
    if "setpoint_deg" in spec:
        return math.radians(spec["setpoint_deg"]), spec.get("change_time")
    _, schedule = scenario.setpoint_schedule()
    if not schedule:
        return 0.0, spec.get("change_time")
    t = np.asarray(t, dtype=float)
    times = np.array([p[0] for p in schedule])
    values = np.array([p[1] for p in schedule])
    tol = 1e-9 * max(1.0, float(t[-1] - t[0]))
    k = np.searchsorted(times, t + tol, side="right") - 1
    sp = values[np.clip(k, 0, None)]
    return sp, spec.get("change_time", float(times[0]))


def setpoint_notes(scenario) -> list[str]:
    """What a reader of the course_keeping metrics should know about their set point (a
    change during the run: the step response and the heading RMS are of the first
    change's segment only)."""
    spec = scenario.metrics.get("course_keeping")
    if spec is None:
        return []
    if "setpoint_deg" in spec:
        try:
            target, schedule = scenario.setpoint_schedule()
        except ValueError:
            return []
        other = [(tm, v) for tm, v in schedule if abs(math.degrees(v) - spec["setpoint_deg"]) > 1e-9]
        return [f"note: course_keeping: setpoint_deg = {spec['setpoint_deg']:g} is used, but the events set "
                f"{target} to {', '.join(f'{math.degrees(v):g} deg at {tm:g} s' for tm, v in other)} (leave "
                f"setpoint_deg out to take the set point from the events)"] if other else []
    target, schedule = scenario.setpoint_schedule()
    if not schedule:
        return ["note: course_keeping: no event sets the set point: it is taken to be 0 (set "
                "metrics.course_keeping.setpoint_deg if the autopilot's start value is another)"]
    changes = [(tm, v) for (tm, v), (_, prev) in zip(schedule[1:], schedule) if v != prev]
    if not changes:
        return []
    first, end = schedule[0][0], changes[0][0]
    return [f"note: course_keeping: {target} changes at "
            f"{', '.join(f'{tm:g} s (to {math.degrees(v):g} deg)' for tm, v in changes)}: the step response "
            f"and heading RMS are of the change at {first:g} s to {math.degrees(schedule[0][1]):g} deg, "
            f"over [{first:g}, {end:g}) s; J, the steering operations and the rudder integral over the whole run"]


def _course_keeping(scenario, t, col, spec):
    steering = scenario.steering.step if scenario.steering and scenario.steering.step > 0 else None
    updates = col("updates") if "updates" in spec else None
    sp, change_time = setpoint(scenario, spec, t)
    return metrics.course_keeping(t, col("heading"), col("rudder"), sp,
                                  steering_step=None if updates is not None else steering,
                                  change_time=change_time, updates=updates)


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
    lines += setpoint_notes(scenario)
    if plots:
        lines += [f"plot: {p}" for p in run_plots(scenario, columns, sim.out, results=results)]
    return lines
