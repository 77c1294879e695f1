"""Scenario files: TOML data, validated into typed objects.

Errors name the file, the key and what was expected (pydantic does the checking; its
messages are re-worded here). A scenario in Python is built with the same classes.

Layout of a scenario file::

    name = "course_change"
    description = "..."
    stop_time = 1000.0          # s
    step = 0.1                  # base communication step, s
    algorithm = "jacobi"        # or "gauss_seidel" (then `order` lists the components)

    [steering]                  # optional: the autopilot's steering step
    step = 8.0
    component = "autopilot"
    parameter = "steering_step" # set to `step` (omit to only document it)

    [components.ship]
    fmu = "{fmus}/ShipPlant.fmu"   # {fmus}: the FMU folder given to the runner
    step = 0.1                     # optional, s: an integer multiple of the base step
    [components.ship.parameters]
    nonlinear_term = "listing"
    rudder_limit = { value = 35, unit = "deg" }

    [[connections]]
    from = "autopilot.rudder_order"
    to = "ship.rudder_order"
    # assume_unit = "deg"       # what an end without a declared unit means
    # gain = 1.0, offset = 0.0  # to = gain * from + offset (offset in the input's unit)

    [[connections]]             # a sum: each output converted to the input's unit, then added
    from = ["ship.heading", "disturbances.heading_disturbance"]
    to = "autopilot.heading_measured"

    [[events]]
    time = 0.0
    set = { "autopilot.heading_setpoint" = { value = 50, unit = "deg" } }

    [[events]]                  # conditional: fires once, when first true (in sequence)
    when = { variable = "ship.heading", above = { value = 10, unit = "deg" } }
    set = { "ship.rudder_order" = { value = -10, unit = "deg" } }

    [logging]
    variables = ["ship.heading", "autopilot.rudder_order"]
    decimation = 1

    [metrics]                   # optional: what to evaluate after the run
    course_keeping = { heading = "ship.heading", rudder = "autopilot.rudder_order", setpoint_deg = 50 }

    [plots]                     # optional: what the PNGs show (docs/figures.md)
    rudder_angle = "ship.rudder_angle"   # the actual rudder, drawn with the order
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import ScenarioError
from .metric_kinds import METRIC_KEYS, METRIC_SIGNALS


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False)


class Quantity(Strict):
    value: float
    unit: str


Value = Union[float, int, bool, str, Quantity]




def check_metric(kind: str, spec: dict) -> None:
    if kind not in METRIC_KEYS:
        raise ValueError(f"metrics.{kind}: unknown metric kind (known: {', '.join(METRIC_KEYS)})")
    required, optional = METRIC_KEYS[kind]
    missing = required - spec.keys()
    if missing:
        raise ValueError(f"metrics.{kind}: missing key(s) {', '.join(sorted(missing))}")
    unknown = spec.keys() - required - optional
    if unknown:
        raise ValueError(f"metrics.{kind}: unknown key(s) {', '.join(sorted(unknown))} "
                         f"(allowed: {', '.join(sorted(required | optional))})")
    for key, value in spec.items():
        if key in METRIC_SIGNALS and not isinstance(value, str):
            raise ValueError(f"metrics.{kind}.{key}: expected the name of a logged column, got {value!r}")
        if key not in METRIC_SIGNALS and not (isinstance(value, (int, float)) and not isinstance(value, bool)):
            raise ValueError(f"metrics.{kind}.{key}: expected a number, got {value!r}")


def dotted(name: str, what: str) -> str:
    if name.count(".") < 1 or name.startswith(".") or name.endswith("."):
        raise ValueError(f"{what} must be 'component.variable', got {name!r}")
    return name


class Component(Strict):
    fmu: str
    step: Optional[float] = Field(None, gt=0.0)  # s; an integer multiple of the base step
    parameters: dict[str, Value] = {}


class Connection(Strict):
    """An output to an input, or a signal block: ``from`` a list of outputs feeds their
    sum, and ``gain`` and ``offset`` transform it: to = gain * sum(from) + offset, each
    output converted to the input's unit first, ``offset`` in the input's unit (SSP's and
    OSP-IS's LinearTransformation; OSP-IS's Sum). ``assume_unit``: what an end without a
    declared unit means."""
    source: Union[str, list[str]] = Field(alias="from")
    target: str = Field(alias="to")
    assume_unit: Optional[str] = None
    gain: float = 1.0
    offset: float = 0.0

    @field_validator("source", "target")
    @classmethod
    def _endpoints(cls, v, info):
        if isinstance(v, list):
            if len(v) < 2:
                raise ValueError("a summing connection lists at least two outputs in 'from' "
                                 "(a single output is a plain string)")
            if len(set(v)) != len(v):
                raise ValueError(f"'from' lists an output twice: {v} (use 'gain' to scale it)")
            return [dotted(x, info.field_name) for x in v]
        return dotted(v, info.field_name)

    @property
    def sources(self) -> list[str]:
        return self.source if isinstance(self.source, list) else [self.source]

    @property
    def is_block(self) -> bool:
        """A sum, gain or offset (more than copying a value, with a unit conversion)."""
        return isinstance(self.source, list) or self.gain != 1.0 or self.offset != 0.0


class Condition(Strict):
    """``variable`` crosses a threshold: above (>=) or below (<=) a value."""
    variable: str
    above: Optional[Union[float, Quantity]] = None
    below: Optional[Union[float, Quantity]] = None

    @model_validator(mode="after")
    def _one(self):
        dotted(self.variable, "a condition variable")
        if (self.above is None) == (self.below is None):
            raise ValueError("a condition needs exactly one of 'above' and 'below'")
        return self


class Event(Strict):
    """Set values at a time, or when a condition first holds. Conditional events form
    a sequence in file order: each is armed once the previous conditional one fired
    (a zig-zag: rudder to port when the heading is 10 deg to starboard, then ...)."""
    time: Optional[float] = Field(None, ge=0.0)
    when: Optional[Condition] = None
    set: dict[str, Value]

    @field_validator("set")
    @classmethod
    def _targets(cls, v):
        for name in v:
            dotted(name, "an event target")
        if not v:
            raise ValueError("an event must set at least one variable")
        return v

    @model_validator(mode="after")
    def _time_or_condition(self):
        if (self.time is None) == (self.when is None):
            raise ValueError("an event needs exactly one of 'time' and 'when'")
        return self


class Steering(Strict):
    step: float = Field(ge=0.0)
    component: Optional[str] = None
    parameter: Optional[str] = None


class Logged(Strict):
    variable: str
    unit: Optional[str] = None  # log in this unit (converted from the variable's)


class Logging(Strict):
    """``variables``: a list of 'component.variable' (the column is the name), or a table
    column -> 'component.variable' or column -> { variable, unit } (columns with the same
    meaning across FMUs with other names or units, e.g. for a swapped component)."""
    variables: Union[list[str], dict[str, Union[str, Logged]]] = []
    decimation: int = Field(1, ge=1)

    @field_validator("variables")
    @classmethod
    def _names(cls, v):
        items = v.values() if isinstance(v, dict) else v
        for item in items:
            dotted(item.variable if isinstance(item, Logged) else item, "a logged variable")
        return v

    @field_validator("variables")
    @classmethod
    def _columns(cls, v):
        names = list(v) if isinstance(v, dict) else list(v)
        if "time" in names:
            raise ValueError("'time' is the first column of every result: choose another column name")
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ValueError(f"logged twice: {', '.join(duplicated)}")
        return v

    def columns(self) -> list[tuple[str, str, Optional[str]]]:
        """(column, 'component.variable', unit or None) for every logged signal."""
        if isinstance(self.variables, list):
            return [(name, name, None) for name in self.variables]
        return [(column, item.variable, item.unit) if isinstance(item, Logged) else (column, item, None)
                for column, item in self.variables.items()]


class Compare(Strict):
    """Tube comparison of every variant's logged columns with one variant's."""
    reference: str  # a variant label
    signals: list[str]  # logged columns
    abs_tol: float = Field(gt=0.0)
    rel_tol: float = Field(0.0, ge=0.0)
    time_tol: float = Field(0.0, ge=0.0)


class PlotsAgainst(Strict):
    """A study's metrics against a parameter its variants set (e.g. the sea state)."""
    parameter: str  # "component.variable", set by every variant's parameters
    label: str = ""  # the axis label (default: the variable's name in words)
    metrics: list[str] = []  # result keys (default: the headline metrics that were computed)


class Plots(Strict):
    """``[plots]``: what the PNGs show (cosim.analysis.plots, docs/figures.md)."""
    rudder_angle: Optional[str] = None  # logged column: the actual rudder angle
    rudder_order: Optional[str] = None  # logged column: the rudder order (default: course_keeping.rudder)
    band_deg: float = Field(2.0, ge=0.0)  # heading band drawn around the set point
    zoom_deg: float = Field(5.0, ge=0.0)  # the zoom shows the set point +- this (0: no zoom)
    heading_figure: Optional[str] = None  # title of a study's heading figure ("Fig. 5.2: ...")
    rudder_figure: Optional[str] = None  # title of a study's rudder figure ("Fig. 5.3: ...")
    against: Optional[PlotsAgainst] = None


class Variant(Strict):
    """One case of a study: the scenario with these changes."""
    label: str
    algorithm: Optional[Literal["jacobi", "gauss_seidel"]] = None  # replaces the scenario's
    order: Optional[list[str]] = None  # replaces the scenario's order
    steering_step: Optional[float] = Field(None, ge=0.0)
    parameters: dict[str, Value] = {}  # "component.variable" -> start value
    events: Optional[list[Event]] = None  # replaces the scenario's events
    components: dict[str, Component] = {}  # replaces whole components (another FMU)
    connections: Optional[list[Connection]] = None  # replaces the scenario's connections
    steering: Optional[Steering] = None  # replaces the scenario's steering (another parameter name)
    logging: Optional[Logging] = None  # replaces the scenario's logging
    metrics: Optional[dict[str, dict[str, Any]]] = None  # replaces the scenario's metrics

    @field_validator("parameters")
    @classmethod
    def _names(cls, v):
        for name in v:
            dotted(name, "a variant parameter")
        return v


class Scenario(Strict):
    name: str
    description: str = ""
    stop_time: float = Field(gt=0.0)
    step: float = Field(gt=0.0)
    start_time: float = 0.0
    algorithm: Literal["jacobi", "gauss_seidel"] = "jacobi"
    # when a component with a longer step shows its new outputs: at its communication
    # point (default; OSP's libcosim too), or as soon as it has stepped (ecos)
    output_visibility: Literal["communication_point", "after_step"] = "communication_point"
    order: list[str] = []
    steering: Optional[Steering] = None
    components: dict[str, Component]
    connections: list[Connection] = []
    events: list[Event] = []
    logging: Logging = Logging()
    metrics: dict[str, dict[str, Any]] = {}
    variants: list[Variant] = []
    references: dict[str, dict[str, float]] = {}  # variant label -> metric -> published value
    compare: Optional[Compare] = None
    plots: Plots = Plots()
    source: Optional[Path] = Field(None, exclude=True)

    @field_validator("name")
    @classmethod
    def _file_name(cls, v):
        import re
        if not re.fullmatch(r"[A-Za-z0-9_.-]{1,100}", v) or v in (".", ".."):
            raise ValueError(f"name {v!r} names the results files: use 1-100 letters, digits, '_', '-', '.'")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if not self.components:
            raise ValueError("at least one component is needed")
        for name in self.components:
            if "." in name or not name:
                raise ValueError(f"component name {name!r} must be non-empty without '.'")
        if self.algorithm == "gauss_seidel" and not self.order:
            raise ValueError(f"algorithm 'gauss_seidel' needs 'order' to list every component once "
                             f"({sorted(self.components)})")
        if self.order and sorted(self.order) != sorted(self.components):
            raise ValueError(f"'order' (algorithm '{self.algorithm}', and the initialization order) must "
                             f"list every component exactly once ({sorted(self.components)}), got {self.order}")
        for kind, spec in self.metrics.items():
            check_metric(kind, spec)
        if not self.stop_time > self.start_time:
            raise ValueError(f"stop_time {self.stop_time} must be after start_time {self.start_time}")
        ticks = (self.stop_time - self.start_time) / self.step
        if not math.isfinite(ticks) or ticks > 1e12:
            raise ValueError(f"(stop_time - start_time) / step = {ticks} steps is not a usable number of steps")
        if abs(ticks - round(ticks)) > 1e-9 * max(1.0, ticks):
            raise ValueError(f"stop_time - start_time = {self.stop_time - self.start_time} is not a whole "
                             f"number of steps of {self.step}")
        if self.compare is not None and self.compare.reference not in [v.label for v in self.variants]:
            raise ValueError(f"compare.reference {self.compare.reference!r} is not a variant label "
                             f"({[v.label for v in self.variants]})")
        if self.compare is not None:
            self._check_compare_signals()
        if "course_keeping" in self.metrics and self.logging.decimation > 1:
            self._check_decimated_steering()
        if "course_keeping" in self.metrics and "setpoint_deg" not in self.metrics["course_keeping"]:
            self.setpoint_schedule()  # a set point the metrics cannot read from the events: refused now
        if self.steering is not None and self.steering.component is not None:
            if self.steering.component not in self.components:
                raise ValueError(f"steering.component {self.steering.component!r} is not a component "
                                 f"({sorted(self.components)})")
        for event in self.events:
            if event.time is not None and not self.start_time <= event.time < self.stop_time:
                raise ValueError(f"event at time {event.time} is before start_time or at/after stop_time "
                                 f"([{self.start_time}, {self.stop_time})): it would never be applied")
        return self

    def setpoint_schedule(self) -> tuple[Optional[str], list[tuple[float, float]]]:
        """The heading set point the scenario's events give: ('component.variable',
        [(time [s], value [rad]), ...] in time order) from the timed events setting a
        variable whose name contains 'setpoint' (our autopilot's ``heading_setpoint``, a
        third party's ``psi_setpoint_deg``); (None, []) when no event sets one. Refused
        (ValueError naming the event) when it cannot be read: several such variables, a
        conditional event setting one (its time is known only during the run), or a
        plain number (it is in the variable's own unit, which only the FMU knows)."""
        from ..errors import UnitError
        from . import units
        targets = {d for ev in self.events for d in ev.set if "setpoint" in d.partition(".")[2].lower()}
        fix = "; or set metrics.course_keeping.setpoint_deg"
        if len(targets) > 1:
            raise ValueError(f"metrics.course_keeping: the events set {len(targets)} set points "
                             f"({', '.join(sorted(targets))}): which one the heading follows is unclear{fix}")
        if not targets:
            return None, []
        target, = targets
        schedule = []
        for i, ev in enumerate(self.events):
            if target not in ev.set:
                continue
            value = ev.set[target]
            where = f"events[{i}].set.{target}"
            if ev.time is None:
                raise ValueError(f"metrics.course_keeping: {where} is set by a conditional event, so the set "
                                 f"point's time is not known before the run{fix}")
            if not isinstance(value, Quantity):
                raise ValueError(f"metrics.course_keeping: {where} = {value!r} is a plain number, in the "
                                 f"variable's own unit, which the metrics cannot know: give it with a unit "
                                 f"({{ value = {value!r}, unit = \"deg\" }}){fix}")
            try:
                rad = units.conversion(value.unit, {}, "rad", {}, where)(value.value)
            except UnitError as error:
                raise ValueError(f"metrics.course_keeping: {error}") from None
            schedule.append((float(ev.time), float(rad)))
        return target, sorted(schedule, key=lambda p: p[0])

    def _check_decimated_steering(self) -> None:
        """course_keeping's J (eq. 40, the held order at each steering instant) and its
        rudder integral (held between rows) are exact only when the logged rows include
        every steering instant t0 + k * steering.step: with ``logging.decimation`` > 1
        the steering step must be a whole number of logged intervals (decimation *
        step). Measured on course_change with decimation 100 (10 s rows, 8 s steering):
        J 4228 instead of 4246 deg^2, the integral +22 %."""
        d, step = self.logging.decimation, self.step
        steering = self.steering.step if self.steering is not None else 0.0
        per_row = d * step
        ratio = steering / per_row if steering > 0.0 else 0.0
        if steering > 0.0 and abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1:
            return
        steps = round(steering / step) if steering > 0.0 else 0
        divisors = [k for k in range(1, steps + 1) if steps % k == 0] if 0 < steps <= 100000 else []
        shown = ", ".join(map(str, divisors[:12])) + (", ..." if len(divisors) > 12 else "")
        raise ValueError(
            f"logging.decimation = {d}: the logged rows (every {per_row:g} s) do not include every "
            + (f"steering instant (steering.step = {steering:g} s)" if steering > 0.0 else
               "steering instant (no [steering] step: the instants are the rudder's changes)")
            + ", so metrics.course_keeping (J, steering operations, the rudder integral) would be "
            "wrong; use logging.decimation = 1"
            + (f" or one that divides steering.step / step = {steps} ({shown})" if divisors else ""))

    def _check_compare_signals(self) -> None:
        """Every ``compare.signals`` entry is a column every variant logs (checked before
        anything runs: a misspelt column would otherwise fail after all the runs)."""
        from .model_description import close_names
        for i, signal in enumerate(self.compare.signals):
            for variant in self.variants:
                logged = [c for c, _, _ in (variant.logging or self.logging).columns()]
                if signal not in logged:
                    close = close_names(signal, logged)
                    hint = (f"; did you mean {' or '.join(map(repr, close))}?" if close else
                            f" (logged: {', '.join(logged) or 'only time'})")
                    raise ValueError(f"compare.signals[{i}]: {signal!r} is not a column logged by the variant "
                                     f"{variant.label!r}{hint}")

    def with_variant(self, variant: "Variant") -> "Scenario":
        """This scenario with one variant's changes applied (validated again)."""
        data = self.model_dump(mode="python", by_alias=True,
                               exclude={"source", "variants", "references", "compare"})
        data["name"] = f"{self.name}_{slug(variant.label)}"[:100]
        if variant.algorithm is not None:
            data["algorithm"] = variant.algorithm
        if variant.order is not None:
            data["order"] = list(variant.order)
        if variant.steering is not None:
            data["steering"] = variant.steering.model_dump(mode="python", by_alias=True)
        if variant.steering_step is not None:
            if data.get("steering") is None:
                raise ScenarioError(f"{self.source or self.name}: variant {variant.label!r} sets a "
                                    f"steering_step but the scenario has no [steering]")
            data["steering"]["step"] = variant.steering_step
        for name, component in variant.components.items():  # whole components first ...
            data["components"][name] = component.model_dump(mode="python", by_alias=True)
        for dotted, value in variant.parameters.items():  # ... then the parameter changes
            component, _, variable = dotted.partition(".")
            if component not in data["components"]:
                raise ScenarioError(f"{self.source or self.name}: variant {variant.label!r}: no component "
                                    f"{component!r}")
            data["components"][component].setdefault("parameters", {})[variable] = value
        if variant.events is not None:
            data["events"] = [e.model_dump(mode="python", by_alias=True) for e in variant.events]
        if variant.connections is not None:
            data["connections"] = [c.model_dump(mode="python", by_alias=True) for c in variant.connections]
        if variant.logging is not None:
            data["logging"] = variant.logging.model_dump(mode="python", by_alias=True)
        if variant.metrics is not None:
            data["metrics"] = variant.metrics
        return from_dict(data, f"{self.source or self.name} (variant {variant.label!r})", self.source)

    @property
    def ticks(self) -> int:
        return round((self.stop_time - self.start_time) / self.step)

    def folder(self) -> Path:
        return self.source.parent if self.source is not None else Path.cwd()


def with_algorithm(scenario: Scenario, algorithm: str) -> Scenario:
    """The scenario (and its variants) run with ``algorithm`` ("jacobi", "gauss_seidel");
    Gauss-Seidel steps in ``order``, or the file order of the components if none is given."""
    data = scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["algorithm"] = algorithm
    if algorithm == "gauss_seidel" and not data.get("order"):
        data["order"] = list(data["components"])
    for variant in data.get("variants") or []:
        variant["algorithm"] = None
    return from_dict(data, f"{scenario.source or scenario.name} (--algorithm {algorithm})", scenario.source)


def slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_").lower() or "case"


_TYPE_TAGS = {"float", "int", "bool", "str", "Quantity", "Logged", "list", "dict"}  # pydantic's union branch names
_EXPECTED = {"float": "a number", "int": "a whole number", "bool": "true or false", "str": "a string",
             "Quantity": "{ value = ..., unit = \"...\" }", "Logged": "{ variable = ..., unit = ... }"}


def _is_tag(part) -> bool:
    return isinstance(part, str) and (part in _TYPE_TAGS or "[" in part)


def _where(location: tuple) -> str:
    """A pydantic location as the user writes the key: ``connections[0].to``."""
    text = ""
    for part in location:
        if _is_tag(part):
            continue
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _models_in(annotation) -> tuple:
    """(the pydantic model classes an annotation can hold, whether they sit under a dict's
    user-named keys), looking through Optional, Union, list and dict."""
    import typing
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation], False
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is None:
        return [], False
    under_dict = origin is dict
    models = []
    for a in (args[1:] if under_dict else args):
        found, nested = _models_in(a)
        models += found
        under_dict |= nested
    return models, under_dict


def keys_at(location: tuple, model=None) -> list:
    """The keys a scenario file may use at ``location`` (a pydantic location without its last
    part): field names (by alias), or [] where the keys are the user's own (component names)."""
    models, user_keys = [model or Scenario], False
    for part in location:
        if _is_tag(part):
            models = [m for m in models if m.__name__ == part] or models
        elif isinstance(part, int):
            continue
        elif user_keys:  # a component's name, a parameter's name ...: the models stay the dict's values
            user_keys = False
        else:
            fields = [f for m in models for n, f in m.model_fields.items() if (f.alias or n) == part]
            found = [_models_in(f.annotation) for f in fields]
            models = [m for ms, _ in found for m in ms]
            user_keys = any(d for _, d in found)
            if not models:
                return []
    if user_keys:
        return []
    return sorted({f.alias or n for m in models for n, f in m.model_fields.items() if not f.exclude})


def _message(problem: dict) -> str:
    """pydantic's text without its wording ("Value error, ", "Input should be")."""
    text = problem["msg"]
    for prefix in ("Value error, ", "Assertion failed, "):
        if text.startswith(prefix):
            text = text[len(prefix):]
    text = text.replace("Input should be a valid", "expected a valid").replace("Input should be", "must be")
    return text.replace(", unable to parse string as a number", "")


def explain(error: ValidationError, source: str) -> str:
    """Every problem of a ValidationError, one a line, naming the file and the key in the
    user's words (a union's branches as one "expected" line; an unknown key with the
    close known keys)."""
    from .model_description import close_names
    groups: dict = {}
    problems = error.errors()
    models = {p["loc"][:i + 1] for p in problems for i, part in enumerate(p["loc"]) if part in ("Quantity", "Logged")}
    for problem in problems:
        loc = problem["loc"]
        if loc and _is_tag(loc[-1]) and isinstance(problem.get("input"), dict) \
                and any(m[:-1] == loc[:-1] for m in models):
            continue  # a table given where a number or a table was allowed: the table's problems say it
        groups.setdefault(_where(loc), []).append(problem)
    lines = []
    for key, problems in groups.items():
        given = problems[0].get("input")
        branches = [p["loc"][-1] for p in problems if p["loc"] and _is_tag(p["loc"][-1])]
        if len(branches) > 1:  # one value that matched no branch of a union
            names = [_EXPECTED.get(b, b) for b in dict.fromkeys(branches)]
            shown = ", ".join(names[:-1]) + " or " + names[-1]
            lines.append(f"{source}: key '{key}': expected {shown}, got {given!r}")
            continue
        if isinstance(given, dict) and any(len(p["loc"]) > 1 and _is_tag(p["loc"][-2]) for p in problems):
            problems = [p for p in problems if len(p["loc"]) > 1 and _is_tag(p["loc"][-2])]
        for problem in problems:
            loc, kind = problem["loc"], problem["type"]
            if kind == "extra_forbidden":
                known = keys_at(loc[:-1]) if error.title == "Scenario" else []  # a sweep file has its own keys
                close = close_names(str(loc[-1]), known)
                hint = (f"; did you mean {' or '.join(close)}?" if close else
                        f" (known keys here: {', '.join(known)})" if known else "")
                lines.append(f"{source}: unknown key '{key}'{hint}")
            elif kind == "missing":
                lines.append(f"{source}: missing key '{key}'")
            else:
                text = _message(problem)
                value = problem.get("input")
                shown = "" if isinstance(value, dict) or "got" in text or repr(value) in text else f" (got {value!r})"
                lines.append(f"{source}: {f'key {key!r}: ' if key else ''}{text}{shown}")
    return "\n".join(lines)


def from_dict(data: dict, source: str = "<scenario>", path: Optional[Path] = None) -> Scenario:
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as error:
        raise ScenarioError(explain(error, source)) from None
    scenario.source = path
    return scenario


def read_toml(path: Path, what: str = "scenario", error=ScenarioError) -> dict:
    """The table of a TOML file; ``error`` (naming the file) if it is missing or not TOML."""
    if not path.is_file():
        raise error(f"{path}: no such {what} file")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as problem:
        raise error(f"{path}: not valid TOML: {problem}") from None
    except UnicodeDecodeError as problem:
        raise error(f"{path}: not a text file: {problem}") from None


def load(path) -> Scenario:
    """Read and validate a scenario file (raises ScenarioError naming the file and key)."""
    path = Path(path)
    return from_dict(read_toml(path), str(path), path.resolve())


def fmu_path(scenario: Scenario, component: str, fmus_folder: Optional[Path]) -> Path:
    """The component's FMU: '{fmus}' is the FMU folder given to the runner, and a
    relative path is relative to the scenario file."""
    text = scenario.components[component].fmu
    if "{fmus}" in text:
        if fmus_folder is None:
            raise ScenarioError(f"{scenario.source or scenario.name}: components.{component}.fmu uses "
                                f"{{fmus}} but no FMU folder was given")
        text = text.replace("{fmus}", str(fmus_folder))
    path = Path(text)
    return path if path.is_absolute() else (scenario.folder() / path)
