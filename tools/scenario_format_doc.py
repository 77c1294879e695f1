#!/usr/bin/env python3
"""Write docs/scenario-format.md: every key of a scenario file with its type and default (read
from the scenario models, cosim.core.scenario), what it means and an example (the tables below),
and the metric kinds' keys (cosim.core.metric_kinds). --check: exit 1 if the file is out of date
or a key of the models has no entry here (or an entry names no key any more).

A key added to a scenario model must get a line in ``KEYS`` (tests/tools/test_scenario_format_doc.py
fails until it does)."""
from __future__ import annotations

import sys
import typing
from pathlib import Path

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cosim.core import scenario as sc  # noqa: E402
from cosim.core.metric_kinds import METRIC_KINDS, METRIC_SIGNALS  # noqa: E402

OUT = ROOT / "docs" / "scenario-format.md"

# the sections of the document: (title, model, where the table sits in a file)
SECTIONS = [
    ("Top level", sc.Scenario, ""),
    ("[components.NAME]", sc.Component, "components.NAME"),
    ("[[connections]]", sc.Connection, "connections"),
    ("[[events]]", sc.Event, "events"),
    ("events.when", sc.Condition, "events.when"),
    ("[steering]", sc.Steering, "steering"),
    ("[logging]", sc.Logging, "logging"),
    ("logging.variables.COLUMN as a table", sc.Logged, "logging.variables.COLUMN"),
    ("[[variants]]", sc.Variant, "variants"),
    ("[compare]", sc.Compare, "compare"),
    ("[plots]", sc.Plots, "plots"),
    ("[plots.against]", sc.PlotsAgainst, "plots.against"),
    ("A quantity: { value, unit }", sc.Quantity, ""),
]

# "Model.key" -> (what it means, an example in TOML)
KEYS = {
    "Scenario.name": ("names the results files (results/NAME/NAME.csv); 1-100 letters, digits, `_`, `-`, `.`",
                      'name = "course_change"'),
    "Scenario.description": ("one line shown by `nfad list`", 'description = "50 deg course change"'),
    "Scenario.stop_time": ("end of the run, s", "stop_time = 1000.0"),
    "Scenario.step": ("the base communication step, s; every component step is a whole multiple of it",
                      "step = 0.1"),
    "Scenario.start_time": ("start of the run, s", "start_time = 0.0"),
    "Scenario.algorithm": ("the master algorithm: `jacobi` (every component steps from the same outputs) or "
                           "`gauss_seidel` (in `order`, each sees the outputs of those before it)",
                           'algorithm = "gauss_seidel"'),
    "Scenario.output_visibility": ("when a component with a longer step shows its new outputs: at its "
                                   "communication point (libcosim too) or as soon as it has stepped (ecos)",
                                   'output_visibility = "after_step"'),
    "Scenario.order": ("the components in stepping order (Gauss-Seidel) and initialization order; every "
                       "component once", 'order = ["disturbances", "ship", "autopilot"]'),
    "Scenario.steering": ("the autopilot's steering step (see [steering])", "[steering]\nstep = 8.0"),
    "Scenario.components": ("the FMUs, one table per component name (see [components.NAME])",
                            '[components.ship]\nfmu = "{fmus}/ShipPlant.fmu"'),
    "Scenario.connections": ("output -> input links (see [[connections]])",
                             '[[connections]]\nfrom = "autopilot.rudder_order"\nto = "ship.rudder_order"'),
    "Scenario.events": ("values set at a time or when a condition first holds (see [[events]])",
                        '[[events]]\ntime = 0.0\nset = { "autopilot.heading_setpoint" = { value = 50, unit = "deg" } }'),
    "Scenario.logging": ("what the results CSV holds (see [logging])",
                         '[logging]\nvariables = ["ship.heading", "autopilot.rudder_order"]'),
    "Scenario.metrics": ("what to evaluate after the run: one table per metric kind (see Metrics below)",
                         '[metrics.course_keeping]\nheading = "ship.heading"\nrudder = "autopilot.rudder_order"\n'
                         "setpoint_deg = 50"),
    "Scenario.variants": ("a study: the scenario run once per variant, each with its changes (see [[variants]])",
                          '[[variants]]\nlabel = "6 s"\nsteering_step = 6.0'),
    "Scenario.references": ("published values to print beside a study's metrics: variant label -> metric -> value",
                            '[references."8 s"]\nJ_deg2 = 2.3'),
    "Scenario.plots": ("what the figures show (see [plots] and docs/figures.md)",
                       '[plots]\nrudder_angle = "ship.rudder_angle"'),
    "Plots.rudder_angle": ("logged column of the actual rudder angle, drawn beside the order",
                           'rudder_angle = "ship.rudder_angle"'),
    "Plots.rudder_order": ("logged column of the rudder order (default: metrics.course_keeping.rudder)",
                           'rudder_order = "autopilot.rudder_order"'),
    "Plots.band_deg": ("half-width of the heading band drawn around the set point, deg", "band_deg = 2.0"),
    "Plots.zoom_deg": ("the zoom inset shows the set point +- this, deg (0: no zoom)", "zoom_deg = 5.0"),
    "Plots.heading_figure": ("title of a study's heading figure (a title starting 'Fig. X.Y' also names the file)",
                             'heading_figure = "Fig. 5.2: heading, 6 s and 8 s steering"'),
    "Plots.rudder_figure": ("title of a study's rudder figure", 'rudder_figure = "Fig. 5.3: rudder angle"'),
    "Plots.against": ("a study's metrics drawn against a parameter its variants set (see [plots.against])",
                      '[plots.against]\nparameter = "disturbances.sea_state"'),
    "PlotsAgainst.parameter": ("the `component.variable` every variant sets", 'parameter = "disturbances.sea_state"'),
    "PlotsAgainst.label": ("the axis label (default: the variable's name in words)", 'label = "sea state"'),
    "PlotsAgainst.metrics": ("result keys to draw (default: the headline metrics computed)",
                             'metrics = ["J_deg2", "heading_rms_deg"]'),
    "Scenario.compare": ("tube comparison of every variant's columns with one variant's (see [compare])",
                         '[compare]\nreference = "ours"\nsignals = ["heading"]\nabs_tol = 1e-6'),
    "Component.fmu": ("the FMU file: `{fmus}` is the FMU folder (--fmus, $NFAD_FMUS, else fmus/ beside the "
                      "scenarios); a relative path is relative to the scenario file", 'fmu = "{fmus}/ShipPlant.fmu"'),
    "Component.step": ("this component's communication step, s (a whole multiple of the base step); "
                       "default the base step", "step = 0.5"),
    "Component.parameters": ("start values of parameters and inputs: a number, string, boolean or "
                             "{ value, unit } (converted to the variable's unit)",
                             '[components.ship.parameters]\nrudder_limit = { value = 35, unit = "deg" }'),
    "Connection.from": ("the output, `component.variable`; a list of outputs is summed", 'from = "ship.heading"'),
    "Connection.to": ("the input, `component.variable`; units are converted", 'to = "autopilot.heading_measured"'),
    "Connection.gain": ("a factor on the (converted, summed) outputs before they reach the input: "
                        "to = gain * sum(from) + offset (exported as an SSP/OSP LinearTransformation)", "gain = -1.0"),
    "Connection.offset": ("added once after the gain, in the input's unit", "offset = 0.0"),
    "Connection.assume_unit": ("what an end that declares no unit means (a stranger's FMU)", 'assume_unit = "deg"'),
    "Event.time": ("when to set the values, s (a multiple of the step); or give `when`", "time = 0.0"),
    "Event.when": ("a condition: fire once, when first true; conditional events fire in sequence (see events.when)",
                   'when = { variable = "ship.heading", above = { value = 10, unit = "deg" } }'),
    "Event.set": ("`component.variable` -> value (inputs and tunable parameters during a run)",
                  'set = { "ship.rudder_order" = { value = -10, unit = "deg" } }'),
    "Condition.variable": ("the watched `component.variable`", 'variable = "ship.heading"'),
    "Condition.above": ("fire when the variable is >= this (a number in its unit, or { value, unit })",
                        'above = { value = 10, unit = "deg" }'),
    "Condition.below": ("fire when the variable is <= this", "below = -0.1"),
    "Steering.step": ("the autopilot's steering step, s (the order changes only every step; 0: every host step)",
                      "step = 8.0"),
    "Steering.component": ("the component that takes it", 'component = "autopilot"'),
    "Steering.parameter": ("its parameter set to `step` (omit to only document the step for the metrics)",
                           'parameter = "steering_step"'),
    "Logging.variables": ("a list of `component.variable` (the column is the name), or a table column -> "
                          "`component.variable` or column -> { variable, unit }",
                          'variables = { heading = { variable = "ship.psi", unit = "rad" } }'),
    "Logging.decimation": ("write every n-th step", "decimation = 10"),
    "Logged.variable": ("the logged `component.variable`", 'variable = "ship.heading"'),
    "Logged.unit": ("log it in this unit (converted from the variable's)", 'unit = "deg"'),
    "Variant.algorithm": ("this case's master algorithm (`jacobi` or `gauss_seidel`)", 'algorithm = "gauss_seidel"'),
    "Variant.order": ("this case's stepping order (Gauss-Seidel)", 'order = ["autopilot", "ship", "disturbances"]'),
    "Variant.label": ("names the variant (its results folder and its row in the tables)", 'label = "6 s"'),
    "Variant.steering_step": ("the variant's steering step, s (needs [steering])", "steering_step = 6.0"),
    "Variant.parameters": ("`component.variable` -> start value", 'parameters = { "autopilot.mode" = "pid" }'),
    "Variant.events": ("replaces the scenario's events", "[[variants.events]]\ntime = 0.0\n"
                       'set = { "autopilot.heading_setpoint" = 0.5 }'),
    "Variant.components": ("replaces whole components (another FMU)",
                           '[variants.components.ship]\nfmu = "{fmus}/thirdparty/LinearNomotoShip.fmu"'),
    "Variant.connections": ("replaces the scenario's connections", "[[variants.connections]]\n"
                            'from = "ship.psi"\nto = "autopilot.heading_measured"'),
    "Variant.steering": ("replaces the scenario's [steering] (another parameter name)",
                         '[variants.steering]\nstep = 8.0\ncomponent = "autopilot"\nparameter = "Ts"'),
    "Variant.logging": ("replaces the scenario's [logging]", '[variants.logging]\nvariables = ["ship.psi"]'),
    "Variant.metrics": ("replaces the scenario's [metrics]",
                        '[variants.metrics.course_keeping]\nheading = "heading"\nrudder = "rudder"'),
    "Compare.reference": ("the variant label compared against", 'reference = "ours"'),
    "Compare.signals": ("the logged columns compared", 'signals = ["heading", "rudder"]'),
    "Compare.abs_tol": ("absolute tolerance, in each column's unit", "abs_tol = 1e-6"),
    "Compare.rel_tol": ("tolerance relative to |reference|", "rel_tol = 1e-3"),
    "Compare.time_tol": ("allowed shift in time, s", "time_tol = 0.1"),
    "Quantity.value": ("the number", "value = 35"),
    "Quantity.unit": ("its unit (the FMU's unit definitions, or a common unit: deg, rad, s, min, kn, m/s, ...)",
                      'unit = "deg"'),
}

METRIC_KEY_TEXT = {
    "heading": "logged column of the heading", "rudder": "logged column of the rudder order",
    "north": "logged column of the north position", "east": "logged column of the east position",
    "yaw_rate": "logged column of the yaw rate",
    "setpoint_deg": "heading set point, deg (default: from the timed events on the set-point input, "
                    "docs/master.md)",
    "updates": "logged column of the autopilot's update counter: the steering instants are the rows where "
               "it changed (docs/master.md)",
    "change_time": "time of the course change, s (default: the first set-point event's time)",
    "length": "ship length, m (for lengths in L)",
    "execute_time": "time the rudder is put over, s", "angle_deg": "zig-zag angle, deg",
    "release_time": "time the rudder is released, s",
}


def type_text(annotation) -> str:
    """A type annotation as a scenario author reads it."""
    if annotation is type(None):
        return "nothing"
    if annotation in (float,):
        return "number"
    if annotation is int:
        return "integer"
    if annotation is str:
        return "string"
    if annotation is bool:
        return "boolean"
    if annotation is typing.Any:
        return "any"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "{ value, unit }" if annotation is sc.Quantity else f"table ({annotation.__name__})"
    if isinstance(annotation, type) and issubclass(annotation, Path):
        return "path"
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Literal:
        return " or ".join(f'"{a}"' for a in args)
    if origin is list:
        return f"list of {type_text(args[0])}"
    if origin is dict:
        return f"table of {type_text(args[0])} -> {type_text(args[1])}"
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        parts = [type_text(a) for a in args if a is not type(None)]
        return " or ".join(dict.fromkeys(parts))
    return str(annotation)


def default_text(field) -> str:
    if field.is_required():
        return "required"
    default = field.default if field.default is not PydanticUndefined else field.default_factory()
    if default is None:
        return "none"
    if isinstance(default, BaseModel):
        return "(its keys' defaults)"
    if isinstance(default, (list, dict)) and not default:
        return "empty"
    return f"`{default!r}`".replace("'", '"') if isinstance(default, str) else f"`{default!r}`"


def model_keys(model) -> dict:
    """key as written in a file -> field, without the ones a file never holds (``source``)."""
    return {(f.alias or n): f for n, f in model.model_fields.items() if not f.exclude}


def problems() -> list:
    """Keys of the models without an entry in KEYS, and entries of KEYS that name no key."""
    expected = {f"{model.__name__}.{key}" for _, model, _ in SECTIONS for key in model_keys(model)}
    missing = sorted(expected - KEYS.keys())
    stale = sorted(KEYS.keys() - expected)
    metric_keys = {key for k in METRIC_KINDS.values() for key in k.required | k.optional}
    return [f"undocumented key {k} (add it to KEYS in tools/scenario_format_doc.py)" for k in missing] + \
           [f"stale entry {k} in KEYS: the models have no such key" for k in stale] + \
           [f"undocumented metric key {k} (add it to METRIC_KEY_TEXT in tools/scenario_format_doc.py)"
            for k in sorted(metric_keys - METRIC_KEY_TEXT.keys())] + \
           [f"stale entry {k} in METRIC_KEY_TEXT: no metric kind has such a key"
            for k in sorted(METRIC_KEY_TEXT.keys() - metric_keys)]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", "<br>")


def render() -> str:
    lines = ["# The scenario file format", "",
             "<!-- generated by tools/scenario_format_doc.py from cosim/core/scenario.py and "
             "cosim/core/metric_kinds.py: do not edit; run the tool -->", "",
             "A scenario is a TOML file: the FMUs, their parameters, the connections, the events, what to "
             "log and what to evaluate. `nfad run NAME` finds `NAME.toml` in ./scenarios, then in the folders "
             "of $NFAD_SCENARIOS, then in the installed project's scenarios/ (`nfad list` says where it "
             "looked). Values with a unit are written `{ value = 35, unit = \"deg\" }` and converted to the "
             "variable's unit. An unknown key is refused, naming it and the close known keys.", ""]
    for title, model, where in SECTIONS:
        lines += [f"## {title}", ""]
        if where:
            lines += [f"Keys of `{where}`.", ""]
        lines += ["| key | type | default | meaning | example |", "|---|---|---|---|---|"]
        for key, field in model_keys(model).items():
            meaning, example = KEYS.get(f"{model.__name__}.{key}", ("(undocumented)", ""))
            lines.append(f"| `{key}` | {_cell(type_text(field.annotation))} | {default_text(field)} | "
                         f"{_cell(meaning)} | <code>{_cell(example)}</code> |")
        lines.append("")
    lines += ["## Metrics: [metrics.KIND]", "",
              "Each kind takes the keys below; a key that names a signal takes a logged column "
              "(a `logging.variables` entry).", "",
              "| kind | required keys | optional keys | results shown |", "|---|---|---|---|"]
    for kind, k in METRIC_KINDS.items():
        lines.append(f"| `{kind}` | {', '.join(f'`{x}`' for x in sorted(k.required))} | "
                     f"{', '.join(f'`{x}`' for x in sorted(k.optional)) or '-'} | {', '.join(k.headline)} |")
    lines += ["", "| metric key | meaning |", "|---|---|"]
    used = sorted({key for k in METRIC_KINDS.values() for key in k.required | k.optional})
    for key in used:
        kind = "a logged column" if key in METRIC_SIGNALS else "a number"
        lines.append(f"| `{key}` | {METRIC_KEY_TEXT.get(key, '(undocumented)')} ({kind}) |")
    lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    found = problems()
    for problem in found:
        print(problem, file=sys.stderr)
    text = render()
    if "--check" in argv:
        if not OUT.is_file() or OUT.read_text() != text:
            print(f"{OUT} is out of date: run python tools/scenario_format_doc.py", file=sys.stderr)
            return 1
        return 1 if found else 0
    OUT.write_text(text)
    print(f"wrote {OUT}")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
