"""The connected system: a scenario checked against the FMUs' modelDescriptions before
anything runs. Every problem is collected and reported at once, naming the file, the
component, the variable and what was expected."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from ..errors import FmuError, ScenarioError
from . import model_description, units
from .metric_kinds import METRIC_QUANTITY, METRIC_UNITS
from .model_description import FmuInterface, Variable
from .scenario import Quantity, Scenario, fmu_path

_TYPE_OF = {"Real": float, "Integer": int, "Boolean": bool, "String": str}


@dataclass(frozen=True)
class Endpoint:
    component: str
    variable: Variable

    @property
    def label(self) -> str:
        unit = f" [{self.variable.unit}]" if self.variable.unit else ""
        return f"{self.component}.{self.variable.name}{unit}"


@dataclass(frozen=True)
class Link:
    """One output into one input: target = convert(source). A summing connection is
    ``terms`` links to the same target (its position in the scenario: ``connection``),
    whose converted values are added; each ``convert`` holds the unit conversion, the
    connection's gain and (on the first term) its offset."""
    source: Endpoint
    target: Endpoint
    convert: units.Conversion
    connection: int = 0
    terms: int = 1


@dataclass(frozen=True)
class Setting:
    """A value to set: (component, variable, value already in the variable's unit)."""
    target: Endpoint
    value: object


@dataclass(frozen=True)
class Trigger:
    """A conditional event: when ``watched`` is above/below ``threshold`` (its unit)."""
    watched: Endpoint
    direction: str
    threshold: float
    settings: list
    index: int  # position in the scenario's events

    def holds(self, value: float) -> bool:
        return value >= self.threshold if self.direction == "above" else value <= self.threshold


@dataclass
class System:
    scenario: Scenario
    interfaces: dict  # component -> FmuInterface
    links: list
    parameters: list  # Settings applied in initialization mode
    events: list  # (tick, [Settings]) sorted by tick
    logged: list  # Endpoints
    steering: Optional[Setting] = None
    order: list = field(default_factory=list)
    multiples: dict = field(default_factory=dict)  # component -> its step in base steps
    triggers: list = field(default_factory=list)  # conditional events, in sequence
    columns: list = field(default_factory=list)  # (column name, Conversion) per logged endpoint
    column_units: dict = field(default_factory=dict)  # column -> its unit (None: undeclared); time: s
    unit_definitions: dict = field(default_factory=dict)  # unit name -> the FMU's UnitDefinition
    ticks: int = 0  # base steps from start to stop time (scenario.ticks, computed once)
    single_rate: bool = False  # every component steps at the base step

    def __post_init__(self):
        self.ticks = self.scenario.ticks
        self.single_rate = all(m == 1 for m in self.multiples.values())


def checked_value(component: str, var: Variable, raw, interface: FmuInterface, where: str):
    """Check and convert one parameter/start/event value for ``var``: its type, then its
    declared min/max (in the variable's unit)."""
    value = _typed_value(component, var, raw, interface, where)
    shown = f"{raw.value:g} {raw.unit} = {value:g} {var.unit or ''}".rstrip() if isinstance(raw, Quantity) \
        else repr(value)
    unit = f" {var.unit}" if var.unit else ""
    if var.type in ("Real", "Integer"):
        if var.min is not None and value < var.min:
            raise ScenarioError(f"{where}: {component}.{var.name} = {shown} is below its declared minimum "
                                f"{var.min:g}{unit} ({interface.path.name})")
        if var.max is not None and value > var.max:
            raise ScenarioError(f"{where}: {component}.{var.name} = {shown} is above its declared maximum "
                                f"{var.max:g}{unit} ({interface.path.name})")
    return value


def _typed_value(component: str, var: Variable, raw, interface: FmuInterface, where: str):
    if isinstance(raw, Quantity):
        if var.type != "Real":
            raise ScenarioError(f"{where}: {component}.{var.name} is {var.type}; a value with a unit "
                                f"needs a Real variable")
        convert = units.conversion(raw.unit, {}, var.unit, interface.units, f"{where} ({component}.{var.name})")
        return convert(raw.value)
    expected = _TYPE_OF.get(var.type)
    if expected is float and isinstance(raw, (int, float)) and not isinstance(raw, bool):
        try:
            value = float(raw)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: {component}.{var.name} = {raw!r} is not a finite Real")
        return value
    if expected is int and isinstance(raw, int) and not isinstance(raw, bool):
        if not -2 ** 31 <= raw < 2 ** 31:
            raise ScenarioError(f"{where}: {component}.{var.name} = {raw} does not fit an FMI Integer (32 bit)")
        return raw
    if expected is bool and isinstance(raw, bool):
        return raw
    if expected is str and isinstance(raw, str):
        if "\x00" in raw:  # an fmi2String is a NUL-terminated char*: the FMU would get only what precedes it
            raise ScenarioError(f"{where}: {component}.{var.name} = {raw!r} holds a NUL character (\\u0000); an FMI "
                                f"String ends at the first one, so the FMU would get {raw.split(chr(0))[0]!r}")
        return raw
    raise ScenarioError(f"{where}: {component}.{var.name} is {var.type}, got {raw!r} "
                        f"({type(raw).__name__})")


def build(scenario: Scenario, fmus_folder: Optional[Path] = None) -> System:
    """Read every FMU and check the scenario against them; raise one ScenarioError
    listing every problem."""
    source = str(scenario.source or scenario.name)
    problems: list[str] = []
    interfaces: dict[str, FmuInterface] = {}
    for name in scenario.components:
        try:
            interfaces[name] = model_description.read(fmu_path(scenario, name, fmus_folder))
        except (FmuError, ScenarioError) as error:
            problems.append(f"components.{name}.fmu: {error}")
    if problems:
        raise ScenarioError(problems, source)

    def endpoint(dotted: str, where: str) -> Optional[Endpoint]:
        component, _, variable = dotted.partition(".")
        if component not in interfaces:
            problems.append(f"{where}: no component {component!r} "
                            f"(components: {', '.join(sorted(interfaces))})")
            return None
        try:
            # "did you mean" offers outputs for a connection's from, inputs for its to
            wanted = "output" if where.endswith(".from") else "input" if where.endswith(".to") else None
            return Endpoint(component, interfaces[component].variable(variable, component, wanted))
        except KeyError as error:
            problems.append(f"{where}: {error.args[0]}")
            return None

    links, connected = [], {}
    for i, c in enumerate(scenario.connections):
        shown = " + ".join(c.sources)
        where = f"connections[{i}] ({shown if c.gain == 1.0 else f'{c.gain:g} * ({shown})'}" \
                f"{f' + {c.offset:g}' if c.offset else ''} -> {c.target})"
        b = endpoint(c.target, where + ".to")
        ends = [endpoint(dotted_source, where + ".from") for dotted_source in c.sources]
        if b is None or None in ends:
            continue
        for a in ends:
            if a.variable.causality != "output":
                problems.append(f"{where}: {a.label} has causality {a.variable.causality}; "
                                f"a connection starts at an output")
        if b.variable.causality != "input":
            problems.append(f"{where}: {b.label} has causality {b.variable.causality}; "
                            f"a connection ends at an input")
        mismatched = [a for a in ends if a.variable.type != b.variable.type]
        for a in mismatched:
            problems.append(f"{where}: type {a.variable.type} ({a.label}) does not match "
                            f"{b.variable.type} ({b.label})")
        if mismatched:
            continue
        if (b.component, b.variable.name) in connected:
            problems.append(f"{where}: {b.label} is already fed by {connected[b.component, b.variable.name]} "
                            f"(to add several outputs into one input, list them in one connection: "
                            f"from = [...])")
        connected[b.component, b.variable.name] = " + ".join(a.label for a in ends)
        if c.is_block and b.variable.type != "Real":
            problems.append(f"{where}: {b.label} is {b.variable.type}; a sum, gain or offset needs Real variables")
            continue
        terms = []
        for a in ends:
            convert = units.IDENTITY
            if a.variable.type == "Real":
                from_unit = a.variable.unit or c.assume_unit
                to_unit = b.variable.unit or c.assume_unit
                try:
                    convert = units.conversion(from_unit, interfaces[a.component].units, to_unit,
                                               interfaces[b.component].units, f"{where}: {a.label} -> {b.label}")
                except units.UnitError as error:
                    problems.append(str(error))
                    continue
            terms.append((a, convert))
        if len(terms) != len(ends):
            continue
        for k, (a, convert) in enumerate(terms):
            if c.is_block:  # to = gain * sum_k convert_k(from_k) + offset: the offset once, on the first term
                convert = units.Conversion(c.gain * convert.factor,
                                           c.gain * convert.offset + (c.offset if k == 0 else 0.0))
            links.append(Link(a, b, convert, connection=i, terms=len(terms)))

    def setting(component: str, name: str, raw, where: str, allowed: tuple) -> Optional[Setting]:
        target = endpoint(f"{component}.{name}", where)
        if target is None:
            return None
        if target.variable.causality not in allowed:
            problems.append(f"{where}: {target.label} has causality {target.variable.causality}; "
                            f"expected one of {', '.join(allowed)}")
            return None
        try:
            return Setting(target, checked_value(component, target.variable, raw, interfaces[component], where))
        except (ScenarioError, units.UnitError) as error:
            problems.append(str(error))
            return None

    parameters = []
    for name, comp in scenario.components.items():
        for variable, raw in comp.parameters.items():
            s = setting(name, variable, raw, f"components.{name}.parameters.{variable}",
                        ("parameter", "input"))
            if s is not None:
                parameters.append(s)

    steering = None
    if scenario.steering is not None and scenario.steering.parameter is not None:
        if scenario.steering.component is None:
            problems.append("steering.parameter needs steering.component")
        else:
            # steering.step is in s: converted to the parameter's declared unit (ms, min, ...);
            # a parameter in another quantity (deg, ...) is refused; one without a unit gets s
            target = interfaces.get(scenario.steering.component)
            variable = target.variables.get(scenario.steering.parameter) if target is not None else None
            raw = scenario.steering.step
            if variable is not None and variable.type == "Real" and variable.unit is not None:
                raw = Quantity(value=raw, unit="s")
            steering = setting(scenario.steering.component, scenario.steering.parameter,
                               raw, "steering.parameter", ("parameter",))

    fed = dict(connected)

    def not_fed(s: Optional[Setting], where: str) -> Optional[Setting]:
        if s is not None and (s.target.component, s.target.variable.name) in fed:
            what = "a start value" if where.startswith("components.") else "an event"
            problems.append(f"{where}: {s.target.label} is fed by the connection from "
                            f"{fed[s.target.component, s.target.variable.name]}; {what} cannot set it "
                            f"(the connection would overwrite it at the next exchange)")
            return None
        return s

    at_start = {dotted: i for i, ev in enumerate(scenario.events)
                if ev.when is None and ev.time == scenario.start_time for dotted in ev.set}
    steered = None if steering is None else f"{steering.target.component}.{steering.target.variable.name}"

    def not_steered(s: Setting, where: str) -> None:
        """The [steering] target set to another value elsewhere: one of the two would be
        silently lost (a sweep axis or a start value over the steering target ran at
        steering.step), so the conflict is refused."""
        if steered is not None and f"{s.target.component}.{s.target.variable.name}" == steered \
                and s.value != steering.value:
            problems.append(f"{where}: sets {steered} = {s.value!r}, but steering.step sets it to "
                            f"{steering.value!r} ([steering] parameter = {steering.target.variable.name!r}); "
                            f"set the steering step in one place: steering.step (in a study: a variant's "
                            f"steering_step; in a sweep: use the steering_step axis)")

    for s in parameters:
        dotted = f"{s.target.component}.{s.target.variable.name}"
        where = f"components.{s.target.component}.parameters.{s.target.variable.name}"
        not_steered(s, where)
        if s.target.variable.causality == "input":  # a connection would overwrite the start value
            not_fed(s, where)
        if dotted in at_start:  # both would be applied at t0, the event last: say so instead
            problems.append(f"{where}: {dotted} is also set at t0 by events[{at_start[dotted]}], "
                            f"which would win; set it in one place")

    events, conditional = {}, []
    for i, ev in enumerate(scenario.events):
        if ev.when is not None:
            watched = endpoint(ev.when.variable, f"events[{i}].when.variable")
            settings = [not_fed(setting(*dotted.split(".", 1), raw, f"events[{i}].set.{dotted}",
                                        ("parameter", "input")), f"events[{i}].set.{dotted}")
                        for dotted, raw in ev.set.items()]
            if watched is None or None in settings:
                continue
            fixed = [x.target.label for x in settings
                     if x.target.variable.causality == "parameter" and x.target.variable.variability != "tunable"]
            if fixed:
                problems.append(f"events[{i}]: {', '.join(fixed)}: a conditional event fires during "
                                f"the run, and only tunable parameters and inputs can change then")
                continue
            if watched.variable.type not in ("Real", "Integer"):
                problems.append(f"events[{i}].when: {watched.label} is {watched.variable.type}; "
                                f"a condition needs a number")
                continue
            raw = ev.when.above if ev.when.above is not None else ev.when.below
            try:
                threshold = checked_value(watched.component, watched.variable, raw,
                                   interfaces[watched.component], f"events[{i}].when")
            except (ScenarioError, units.UnitError) as error:
                problems.append(str(error))
                continue
            conditional.append(Trigger(watched, "above" if ev.when.above is not None else "below",
                                       float(threshold), settings, i))
            continue
        tick = (ev.time - scenario.start_time) / scenario.step
        if abs(tick - round(tick)) > 1e-9 * max(1.0, tick):
            problems.append(f"events[{i}].time {ev.time} is not a multiple of step {scenario.step}")
            continue
        for dotted, raw in ev.set.items():
            component, _, variable = dotted.partition(".")
            s = not_fed(setting(component, variable, raw, f"events[{i}].set.{dotted}", ("parameter", "input")),
                        f"events[{i}].set.{dotted}")
            if s is None:
                continue
            var = s.target.variable
            if var.causality == "parameter" and var.variability != "tunable" and round(tick) > 0:
                problems.append(f"events[{i}]: {s.target.label} is a {var.variability} parameter; "
                                f"only tunable parameters and inputs can change during a run")
                continue
            if round(tick) == 0:
                not_steered(s, f"events[{i}].set.{dotted}")
            events.setdefault(round(tick), []).append(s)

    order = scenario.order or list(scenario.components)
    logged, columns = [], []
    column_units, unit_definitions = {"time": "s"}, {}
    for column, dotted, unit in scenario.logging.columns():
        e = endpoint(dotted, f"logging.variables.{column}")
        if e is None:
            continue
        convert = units.IDENTITY
        if unit is not None:
            try:
                convert = units.conversion(e.variable.unit, interfaces[e.component].units, unit, {},
                                           f"logging.variables.{column} ({e.label} -> {unit})")
            except units.UnitError as error:
                problems.append(str(error))
                continue
        logged.append(e)
        columns.append((column, convert))
        column_units[column] = unit if unit is not None else e.variable.unit
        if unit is None and e.variable.unit in interfaces[e.component].units:
            unit_definitions[e.variable.unit] = interfaces[e.component].units[e.variable.unit]

    multiples = {}
    for name, comp in scenario.components.items():
        step = comp.step if comp.step is not None else scenario.step
        multiple = step / scenario.step
        if not math.isfinite(multiple) or multiple > 1e12 or \
                abs(multiple - round(multiple)) > 1e-9 * max(1.0, multiple) or round(multiple) < 1:
            problems.append(f"components.{name}.step {step} is not an integer multiple of the "
                            f"base step {scenario.step}")
            continue
        multiples[name] = round(multiple)
        if scenario.ticks % multiples[name]:
            problems.append(f"components.{name}.step {step} does not divide the run of "
                            f"{scenario.stop_time} s")
    problems += metric_column_problems(scenario.metrics, column_units, unit_definitions,
                                       {column for column, _ in columns}, "metrics")
    logged_columns = {column for column, _ in columns}
    for key in ("rudder_angle", "rudder_order"):  # drawn in the figures of the metric kinds only
        value = getattr(scenario.plots, key)
        if scenario.metrics and value is not None and value not in logged_columns:
            problems.append(f"plots.{key}: {value!r} is not a logged column "
                            f"(logging.variables: {', '.join(sorted(logged_columns))})")
    if problems:
        raise ScenarioError(problems, source)
    return System(scenario=scenario, interfaces=interfaces, links=links, parameters=parameters,
                  events=sorted(events.items()), logged=logged, steering=steering, order=order,
                  multiples=multiples, triggers=conditional, columns=columns, column_units=column_units,
                  unit_definitions=unit_definitions)


def metric_column_problems(metric_specs: dict, column_units: dict, definitions: dict, logged: set,
                           where: str) -> list[str]:
    """What keeps the logged columns from serving the metrics: a column not logged, or
    one whose unit is not the quantity the metric needs (metric_kinds.METRIC_UNITS)."""
    problems = []
    for kind, spec in metric_specs.items():
        for key, value in spec.items():
            if not isinstance(value, str):
                continue
            if value not in logged:
                problems.append(f"{where}.{kind}.{key}: {value!r} is not a logged column "
                                f"(logging.variables: {', '.join(sorted(logged))})")
                continue
            wanted = METRIC_UNITS.get(key)
            if wanted is None:
                continue
            unit = column_units.get(value)
            if unit is None:
                problems.append(f"{where}.{kind}.{key}: column {value!r} has no unit (its FMU declares "
                                f"none), and {key} must be in {wanted!r} or a unit convertible to it: "
                                f"log it with a unit, e.g. {value} = {{ variable = ..., unit = \"{wanted}\" }} "
                                f"if the FMU's value is in {wanted}")
                continue
            try:
                units.conversion(unit, definitions, wanted, {}, f"{where}.{kind}.{key} (column {value!r})")
            except units.UnitError:
                problems.append(f"{where}.{kind}.{key}: column {value!r} is in {unit!r}, which cannot "
                                f"serve as {key} (needs {METRIC_QUANTITY[wanted]}, e.g. {wanted!r})")
    return problems
