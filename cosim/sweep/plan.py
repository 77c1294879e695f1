"""A loaded sweep: the base scenario, the axes and the cases, checked against the FMUs
before any case runs; ``load`` reads a sweep file."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Optional

from pydantic import ValidationError

from ..core import scenario as scenario_mod
from ..core.scenario import Scenario, explain
from ..errors import ScenarioError, SweepError
from .spec import MAX_CASES, SPECIAL_AXES, Case, SweepFile, axis_key, bad_key, parse_axis


@dataclass
class Sweep:
    spec: SweepFile
    path: Optional[Path]
    base: Scenario
    axes: list
    _variants: dict = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def source(self) -> str:
        return str(self.path) if self.path is not None else self.spec.name

    @property
    def n_cases(self) -> int:
        return math.prod(len(a.values) for a in self.axes)

    def _context(self, label: Optional[str]) -> Scenario:
        """The base scenario, or one of its variants."""
        label = label if label is not None else self.spec.variant
        if label is None:
            return self.base
        if label not in self._variants:
            variant = next(v for v in self.base.variants if v.label == label)
            self._variants[label] = self.base.with_variant(variant)
        return self._variants[label]

    def scenario_data(self, name: str, settings: dict, where: str) -> dict:
        """The data of a case's scenario: the base (or variant) with the sweep's overrides
        and ``settings`` (axis -> value as set)."""
        context = self._context(settings.get("variant"))
        data = context.model_dump(mode="json", by_alias=True, exclude={"source", "variants", "references",
                                                                        "compare"})
        data["name"] = name
        if self.spec.stop_time is not None:
            data["stop_time"] = self.spec.stop_time
        steering = dict(settings)
        if self.spec.steering_step is not None:
            steering.setdefault("steering_step", self.spec.steering_step)
        if "steering_step" in steering:
            if data.get("steering") is None:
                raise SweepError(f"{self.source}: {where}: the base scenario {self.base.source} has no "
                                 f"[steering] section to set a steering step in")
            data["steering"]["step"] = steering["steering_step"]
        params = dict(self.spec.parameters)
        params.update({k: v for k, v in settings.items() if k not in SPECIAL_AXES})
        start = data.get("start_time", 0.0)
        for event in data.get("events") or []:  # a value the base sets at t0: the case's replaces it
            if event.get("when") is None and event.get("time") == start:
                for dotted in [d for d in event["set"] if d in params]:
                    event["set"][dotted] = params.pop(dotted)
        data["events"] = [e for e in data.get("events") or [] if e.get("set")]
        for dotted, value in params.items():
            component, _, variable = dotted.partition(".")
            if component not in data["components"]:
                raise SweepError(f"{self.source}: {where}: no component {component!r} in the base scenario "
                                 f"(components: {', '.join(sorted(data['components']))})")
            comp = data["components"][component]
            comp["parameters"] = dict(comp.get("parameters") or {})
            comp["parameters"][variable] = value
        return data

    def case_scenario(self, case: Case) -> Scenario:
        return scenario_mod.from_dict(case.data, f"{self.source} (case {case.label})", self.base.source)

    def cases(self) -> list:
        width = max(3, len(str(self.n_cases - 1)))
        out = []
        for index, combo in enumerate(product(*(range(len(a.values)) for a in self.axes))):
            values = {a.name: a.shown[i] for a, i in zip(self.axes, combo)}
            settings = {a.name: a.values[i] for a, i in zip(self.axes, combo)}
            parts = [f"{a.name.rpartition('.')[2]}{_token(a.shown[i])}" for a, i in zip(self.axes, combo)]
            label = f"c{index:0{width}d}_" + "_".join(parts)
            label = re.sub(r"[^A-Za-z0-9_.-]", "_", label)[:100]
            data = self.scenario_data(label, settings, f"case {label}")
            out.append(Case(index, label, values, data))
        return out

    def check(self, fmus) -> None:
        """Check the sweep against the FMUs before anything runs: the base with the
        overrides, each axis's component and variable, and each axis value. Raises one
        SweepError listing every problem."""
        from ..core import system as system_mod
        from ..core import units
        problems: list[str] = []
        contexts = [None]
        variant_axis = next((a for a in self.axes if a.name == "variant"), None)
        if variant_axis is not None:
            contexts = list(variant_axis.values)

        def build(settings: dict, where: str):
            try:
                data = self.scenario_data(self.name, settings, where)
                case = scenario_mod.from_dict(data, f"{self.source} ({where})", self.base.source)
                return system_mod.build(case, fmus)
            except ScenarioError as error:
                # the base's problems are restated as the sweep's (the sweep file is at fault)
                base = str(self.base.source or self.base.name)
                found = error.problems if error.source == base else [str(error)]
                for line in (line for problem in found for line in problem.splitlines()):
                    problems.append(line if line.startswith(self.source) else f"{self.source}: {where}: {line}")
                return None

        for context in contexts:
            settings = {} if context is None else {"variant": context}
            where = "base scenario with the sweep's overrides" + (f" (variant {context!r})" if context else "")
            system = build(settings, where)
            if system is None:
                continue
            for axis in self.axes:
                key = axis_key(axis.name)
                if axis.name == "variant":
                    continue
                if axis.name == "steering_step":
                    steering = system.scenario.steering
                    if steering is None or steering.parameter is None or steering.component is None:
                        continue
                    component, variable = steering.component, steering.parameter
                else:
                    component, _, variable = axis.name.partition(".")
                if component not in system.interfaces:
                    problems.append(f"{self.source}: key '{key}': no component {component!r} in the base scenario "
                                    f"(components: {', '.join(sorted(system.interfaces))})")
                    continue
                interface = system.interfaces[component]
                try:
                    var = interface.variable(variable, component)
                except KeyError as error:
                    problems.append(f"{self.source}: key '{key}': {error.args[0]}")
                    continue
                if var.causality not in ("parameter", "input"):
                    problems.append(f"{self.source}: key '{key}': {component}.{variable} has causality "
                                    f"{var.causality}; an axis sets a parameter or an input")
                    continue
                for i, value in enumerate(axis.values):  # the checks system.build makes of a parameter
                    where = f"{self.source}: key '{key}[{i}]' = {axis.shown[i]!r}"
                    raw = scenario_mod.Quantity(**value) if isinstance(value, dict) else value
                    try:
                        system_mod.checked_value(component, var, raw, interface, where)
                    except (ScenarioError, units.UnitError) as error:
                        text = str(error)
                        problems.append(text if text.startswith(self.source) else f"{where}: {text}")
            if not problems:  # a whole case too: what only the scenario's other parts can refuse
                first = dict(settings)
                first.update({a.name: a.values[0] for a in self.axes if a.name != "variant"})
                build(first, "first case")
        if problems:
            raise SweepError(list(dict.fromkeys(problems)))


def _token(value) -> str:
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return re.sub(r"[^A-Za-z0-9.-]", "_", text)


def _resolve_base(text: str, path: Optional[Path], scenarios) -> Path:
    folder = path.parent if path is not None else Path.cwd()
    candidate = Path(text)
    if not candidate.is_absolute():
        candidate = folder / candidate
    if candidate.is_file():
        return candidate.resolve()
    looked = [candidate]
    if not text.endswith(".toml") and "/" not in text:
        if scenarios is None:
            scenarios = []
        elif isinstance(scenarios, (str, Path)):
            scenarios = [scenarios]
        for where in (folder, folder.parent, *scenarios):
            if where is not None:
                named = Path(where) / f"{text}.toml"
                looked.append(named)
                if named.is_file():
                    return named.resolve()
    raise SweepError(f"{path or '<sweep>'}: key 'base': no scenario {text!r} (looked for "
                     f"{', '.join(str(p) for p in dict.fromkeys(looked))})")


def from_dict(data: dict, source: str = "<sweep>", path: Optional[Path] = None,
              scenarios=None) -> Sweep:
    """``scenarios``: a folder or a list of folders searched for a named base scenario after the
    sweep file's own folder and its parent."""
    try:
        spec = SweepFile.model_validate(data)
    except ValidationError as error:
        raise SweepError(explain(error, source)) from None
    base_path = _resolve_base(spec.base, path, scenarios)
    try:
        base = scenario_mod.load(base_path)
    except ScenarioError as error:
        raise SweepError(f"{source}: key 'base': the base scenario is not valid:\n{error}") from None
    labels = [v.label for v in base.variants]
    if spec.variant is not None and spec.variant not in labels:
        raise SweepError(f"{source}: key 'variant': the base scenario {base_path} has no variant "
                         f"{spec.variant!r} (variants: {labels})")
    axes = [parse_axis(name, raw, source) for name, raw in spec.axes.items()]
    for axis in axes:
        if axis.name == "variant":
            if spec.variant is not None:
                raise bad_key(source, "axes.variant", "the sweep already starts from 'variant'; use one of the two")
            for i, label in enumerate(axis.values):
                if label not in labels:
                    raise bad_key(source, f"axes.variant[{i}]", f"the base scenario {base_path} has no variant "
                                                            f"{label!r} (variants: {labels})")
        if axis.name == "steering_step" and base.steering is None:
            raise bad_key(source, "axes.steering_step", f"the base scenario {base_path} has no [steering] section")
        if axis.name in spec.parameters:
            raise bad_key(source, axis_key(axis.name), "is also set in [parameters]; use one of the two")
    if spec.steering_step is not None and base.steering is None:
        raise bad_key(source, "steering_step", f"the base scenario {base_path} has no [steering] section")
    n = math.prod(len(a.values) for a in axes)
    if n > MAX_CASES:
        raise bad_key(source, "axes", f"{n} cases (at most {MAX_CASES})")
    names = [a.name for a in axes]
    for i, plot in enumerate(spec.plots or []):
        for what in ("x", "lines"):
            value = getattr(plot, what)
            if value is not None and value not in names:
                raise bad_key(source, f"plots[{i}].{what}", f"{value!r} is not an axis (axes: {names})")
    from ..core.metric_kinds import HEADLINE
    known = ({k for kind in base.metrics for k in HEADLINE.get(kind, [])}
             | {f"{c}_final" for c in spec.final_values or []} | {"wall_time_s", "cpu_time_s", "time_reached_s"})
    for i, plot in enumerate(spec.plots or []):
        if plot.metric not in known:
            raise bad_key(source, f"plots[{i}].metric", f"{plot.metric!r} is not a column of the table "
                                                     f"(metrics: {', '.join(sorted(known))})")
    sweep = Sweep(spec=spec, path=path, base=base, axes=axes)
    for column in spec.final_values or []:
        logged = [c for c, _, _ in base.logging.columns()]
        if column not in logged:
            raise bad_key(source, "final_values", f"{column!r} is not a logged column of the base scenario "
                                               f"(logging.variables: {', '.join(logged)})")
    return sweep


def load(path, scenarios=None) -> Sweep:
    """Read and validate a sweep file (raises SweepError naming the file and the key).
    The FMUs are checked by :meth:`Sweep.check` (``run`` calls it)."""
    path = Path(path)
    return from_dict(scenario_mod.read_toml(path, "sweep", SweepError), str(path), path.resolve(), scenarios)
