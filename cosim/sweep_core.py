"""The sweep machinery behind :mod:`cosim.sweep` (file format, checks, running on Dask,
the table). Import it through ``cosim.sweep``: ``from cosim import sweep; sweep.load(...)``."""
from __future__ import annotations

import json
import math
import os
import re
import sys
import time
import uuid
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any, Optional

from pydantic import Field, ValidationError, field_validator

from . import scenario as scenario_mod
from .errors import SweepError
from .scenario import Scenario, ScenarioError, Value, _explain, _Strict

SPECIAL_AXES = ("steering_step", "variant")
RESOURCE = "nfad_case"  # a worker with this resource (= 1) runs one case at a time
STOP_FILE = ".nfad-sweep-stop"
MAX_CASES = 100_000
MAX_AXIS_VALUES = 10_000
TABLE_FORMATS = ("csv", "parquet")
ISOLATIONS = ("worker", "subprocess")
DEFAULT_FINALS = ("autopilot.energy_J", "autopilot.steering_operations", "autopilot.rudder_travel")
DEFAULT_PLOT_METRICS = ("J_deg2", "heading_rms_deg", "steering_operations", "rudder_travel_rad")




# ----------------------------------------------------------------------------- file format
class PlotSpec(_Strict):
    metric: str  # a column of the table
    x: str  # an axis
    lines: Optional[str] = None  # an axis: one line per value (default: the other axes)


class SweepFile(_Strict):
    name: str
    description: str = ""
    base: str
    variant: Optional[str] = None
    stop_time: Optional[float] = Field(None, gt=0.0)
    steering_step: Optional[float] = Field(None, ge=0.0)
    case_timeout: Optional[float] = Field(None, gt=0.0)
    parameters: dict[str, Value] = {}
    axes: dict[str, Any]
    final_values: Optional[list[str]] = None
    plots: Optional[list[PlotSpec]] = None

    @field_validator("name")
    @classmethod
    def _file_name(cls, v):
        if not re.fullmatch(r"[A-Za-z0-9_.-]{1,80}", v) or v in (".", ".."):
            raise ValueError(f"name {v!r} names the results: use 1-80 letters, digits, '_', '-', '.'")
        return v

    @field_validator("parameters")
    @classmethod
    def _dotted(cls, v):
        for name in v:
            scenario_mod._dotted(name, "a parameter")
        return v

    @field_validator("axes")
    @classmethod
    def _some(cls, v):
        if not v:
            raise ValueError("at least one axis is needed")
        return v


@dataclass
class Axis:
    name: str
    values: list  # as set in the scenario (numbers, strings, booleans, {value, unit})
    shown: list  # as shown in the table (scalars)
    kind: str  # values | range | monte_carlo
    unit: Optional[str] = None

    @property
    def is_seed(self) -> bool:
        """Monte Carlo axes (and lists of seeds) are averaged over in the plots."""
        return self.kind == "monte_carlo" or "seed" in self.name.rpartition(".")[2].lower()

    @property
    def numeric(self) -> bool:
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.shown)


@dataclass
class Case:
    index: int
    label: str
    values: dict  # axis -> shown value
    data: dict  # the case's scenario


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _bad(source, key, text) -> SweepError:
    return SweepError(f"{source}: key '{key}': {text}")


def _axis_key(name: str) -> str:
    return f'axes."{name}"' if "." in name else f"axes.{name}"


def _scalar(value, source, key):
    """One axis value: a number, string, boolean or { value, unit }."""
    if isinstance(value, bool) or isinstance(value, str):
        return value, value
    if _is_number(value):
        if isinstance(value, float) and not math.isfinite(value):
            raise _bad(source, key, f"{value!r} is not a finite number")
        return value, value
    if isinstance(value, dict):
        if set(value) != {"value", "unit"} or not _is_number(value["value"]) or not isinstance(value["unit"], str):
            raise _bad(source, key, f"expected a number, a string, a boolean or {{ value = N, unit = \"...\" }}, "
                                    f"got {value!r}")
        if not math.isfinite(value["value"]):
            raise _bad(source, key, f"{value['value']!r} is not a finite number")
        return {"value": value["value"], "unit": value["unit"]}, value["value"]
    raise _bad(source, key, f"expected a number, a string, a boolean or {{ value = N, unit = \"...\" }}, got "
                            f"{value!r} ({type(value).__name__})")


def monte_carlo_seeds(count: int, seed: int) -> list[int]:
    """``count`` distinct seeds in [0, 2**31 - 2], drawn reproducibly from ``seed``
    (numpy SeedSequence), no two adjacent (the Disturbances FMU uses seed + 1 for its
    wave stream, so adjacent master seeds would share a stream)."""
    import numpy as np
    seq = np.random.SeedSequence(seed)
    chosen: list[int] = []
    taken: set = set()
    while len(chosen) < count:
        for raw in seq.spawn(1)[0].generate_state(count - len(chosen) + 4, dtype=np.uint32):
            value = int(raw) % (2 ** 31 - 1)
            if value in taken or value - 1 in taken or value + 1 in taken:
                continue
            taken.add(value)
            chosen.append(value)
            if len(chosen) == count:
                break
    return chosen


def parse_axis(name: str, raw, source: str) -> Axis:
    key = _axis_key(name)
    if name not in SPECIAL_AXES:
        try:
            scenario_mod._dotted(name, "an axis")
        except ValueError as error:
            raise _bad(source, key, f"{error} (or one of {', '.join(SPECIAL_AXES)})") from None
    forms = ("a list of values, { values = [...], unit = \"...\" }, { start, stop, step [, unit] } "
             "or { monte_carlo = N, seed = S }")
    kind, unit = "values", None
    if isinstance(raw, list):
        items = raw
    elif isinstance(raw, dict):
        keys = set(raw)
        if "values" in keys:
            extra = keys - {"values", "unit"}
            if extra:
                raise _bad(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            items, unit = raw["values"], raw.get("unit")
            if not isinstance(items, list):
                raise _bad(source, f"{key}.values", f"expected a list, got {items!r}")
        elif "monte_carlo" in keys:
            extra = keys - {"monte_carlo", "seed"}
            if extra:
                raise _bad(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            count, seed = raw["monte_carlo"], raw.get("seed", 0)
            if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= MAX_AXIS_VALUES:
                raise _bad(source, f"{key}.monte_carlo", f"expected a number of cases 1..{MAX_AXIS_VALUES}, "
                                                         f"got {count!r}")
            if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
                raise _bad(source, f"{key}.seed", f"expected an integer >= 0, got {seed!r}")
            seeds = monte_carlo_seeds(count, seed)
            return Axis(name, list(seeds), list(seeds), "monte_carlo")
        elif {"start", "stop", "step"} <= keys:
            extra = keys - {"start", "stop", "step", "unit"}
            if extra:
                raise _bad(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            start, stop, step = raw["start"], raw["stop"], raw["step"]
            for k, v in (("start", start), ("stop", stop), ("step", step)):
                if not _is_number(v) or not math.isfinite(v):
                    raise _bad(source, f"{key}.{k}", f"expected a finite number, got {v!r}")
            if step <= 0:
                raise _bad(source, f"{key}.step", f"must be > 0, got {step!r}")
            if stop < start:
                raise _bad(source, f"{key}.stop", f"{stop!r} is before start {start!r}")
            n = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
            if n > MAX_AXIS_VALUES:
                raise _bad(source, key, f"{n} values (at most {MAX_AXIS_VALUES})")
            exact = all(isinstance(v, int) for v in (start, stop, step))
            items = [start + k * step if exact else float(f"{start + k * step:.12g}") for k in range(n)]
            kind, unit = "range", raw.get("unit")
        else:
            raise _bad(source, key, f"expected {forms}, got {raw!r}")
        if unit is not None and not isinstance(unit, str):
            raise _bad(source, f"{key}.unit", f"expected a unit name, got {unit!r}")
    else:
        raise _bad(source, key, f"expected {forms}, got {raw!r}")
    if not items:
        raise _bad(source, key, "no values")
    if len(items) > MAX_AXIS_VALUES:
        raise _bad(source, key, f"{len(items)} values (at most {MAX_AXIS_VALUES})")
    values, shown = [], []
    for i, item in enumerate(items):
        if unit is not None:
            if not _is_number(item):
                raise _bad(source, f"{key}[{i}]", f"with a unit every value must be a number, got {item!r}")
            item = {"value": item, "unit": unit}
        value, show = _scalar(item, source, f"{key}[{i}]")
        values.append(value)
        shown.append(show)
    if all(_is_number(s) for s in shown) and any(isinstance(s, float) for s in shown):
        shown = [float(s) for s in shown]
    seen: dict = {}
    for i, s in enumerate(shown):
        token = (type(s).__name__ if not _is_number(s) else "number", s)
        if token in seen:
            raise _bad(source, f"{key}[{i}]", f"{s!r} is already value [{seen[token]}] (cases would repeat)")
        seen[token] = i
    if name == "steering_step":
        for i, v in enumerate(values):
            if not _is_number(v) or v < 0:
                raise _bad(source, f"{key}[{i}]", f"a steering step is a number of seconds >= 0, got {v!r}")
    if name == "variant":
        for i, v in enumerate(values):
            if not isinstance(v, str):
                raise _bad(source, f"{key}[{i}]", f"a variant is named by its label (a string), got {v!r}")
    return Axis(name, values, shown, kind, unit)


# ----------------------------------------------------------------------------- a loaded sweep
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
        from . import system as system_mod
        from . import units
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
                key = _axis_key(axis.name)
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
                        system_mod._value(component, var, raw, interface, where)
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


def _resolve_base(text: str, path: Optional[Path], scenarios: Optional[Path]) -> Path:
    folder = path.parent if path is not None else Path.cwd()
    candidate = Path(text)
    if not candidate.is_absolute():
        candidate = folder / candidate
    if candidate.is_file():
        return candidate.resolve()
    looked = [candidate]
    if not text.endswith(".toml") and "/" not in text:
        for where in (folder, folder.parent, scenarios):
            if where is not None:
                named = Path(where) / f"{text}.toml"
                looked.append(named)
                if named.is_file():
                    return named.resolve()
    raise SweepError(f"{path or '<sweep>'}: key 'base': no scenario {text!r} (looked for "
                     f"{', '.join(str(p) for p in dict.fromkeys(looked))})")


def from_dict(data: dict, source: str = "<sweep>", path: Optional[Path] = None,
              scenarios: Optional[Path] = None) -> Sweep:
    try:
        spec = SweepFile.model_validate(data)
    except ValidationError as error:
        raise SweepError(_explain(error, source)) from None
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
                raise _bad(source, "axes.variant", "the sweep already starts from 'variant'; use one of the two")
            for i, label in enumerate(axis.values):
                if label not in labels:
                    raise _bad(source, f"axes.variant[{i}]", f"the base scenario {base_path} has no variant "
                                                            f"{label!r} (variants: {labels})")
        if axis.name == "steering_step" and base.steering is None:
            raise _bad(source, "axes.steering_step", f"the base scenario {base_path} has no [steering] section")
        if axis.name in spec.parameters:
            raise _bad(source, _axis_key(axis.name), "is also set in [parameters]; use one of the two")
    if spec.steering_step is not None and base.steering is None:
        raise _bad(source, "steering_step", f"the base scenario {base_path} has no [steering] section")
    n = math.prod(len(a.values) for a in axes)
    if n > MAX_CASES:
        raise _bad(source, "axes", f"{n} cases (at most {MAX_CASES})")
    names = [a.name for a in axes]
    for i, plot in enumerate(spec.plots or []):
        for what in ("x", "lines"):
            value = getattr(plot, what)
            if value is not None and value not in names:
                raise _bad(source, f"plots[{i}].{what}", f"{value!r} is not an axis (axes: {names})")
    from .postprocess import HEADLINE
    known = ({k for kind in base.metrics for k in HEADLINE.get(kind, [])}
             | {f"{c}_final" for c in spec.final_values or []} | {"wall_time_s", "time_reached_s"})
    for i, plot in enumerate(spec.plots or []):
        if plot.metric not in known:
            raise _bad(source, f"plots[{i}].metric", f"{plot.metric!r} is not a column of the table "
                                                     f"(metrics: {', '.join(sorted(known))})")
    sweep = Sweep(spec=spec, path=path, base=base, axes=axes)
    for column in spec.final_values or []:
        logged = [c for c, _, _ in base.logging.columns()]
        if column not in logged:
            raise _bad(source, "final_values", f"{column!r} is not a logged column of the base scenario "
                                               f"(logging.variables: {', '.join(logged)})")
    return sweep


def load(path, scenarios: Optional[Path] = None) -> Sweep:
    """Read and validate a sweep file (raises SweepError naming the file and the key).
    The FMUs are checked by :meth:`Sweep.check` (``run`` calls it)."""
    path = Path(path)
    return from_dict(scenario_mod.read_toml(path, "sweep", SweepError), str(path), path.resolve(), scenarios)


# ----------------------------------------------------------------------------- running
@dataclass
class SweepResult:
    rows: list
    table: Optional[Path]
    plots: list
    summary: Path
    interrupted: bool
    timings: dict

    @property
    def failed(self) -> list:
        return [r for r in self.rows if r["status"] == "failed"]

    @property
    def counts(self) -> dict:
        counts: dict = {}
        for r in self.rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return counts


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


class Cluster:
    """A Dask client for the sweep: a LocalCluster of ``workers`` processes with one
    thread each (default), or the scheduler at ``scheduler``. On the LocalCluster a worker
    that dies (an FMU crash) fails its case at once (``allowed-failures`` 0), and each
    worker has the resource ``nfad_case = 1`` (never two cases at once in one
    interpreter); :func:`run` keeps one case in flight per worker, so that a dead worker
    loses only the case it was running. ``start_s`` is the start-up time (the cluster,
    and the worker plugin importing the master's modules)."""

    def __init__(self, workers: Optional[int] = None, scheduler: Optional[str] = None, verbose: bool = False):
        import logging
        import signal
        import threading

        from distributed import Client, LocalCluster
        import dask
        started = time.perf_counter()
        self.cluster = None
        self.scheduler = scheduler
        # the sweep reports failed cases itself: Dask's own messages (a worker restarted
        # after a crash, ...) only with --verbose
        self._logger = logging.getLogger("distributed")
        self._level = self._logger.level
        self._logger.setLevel(logging.INFO if verbose else logging.CRITICAL)
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="30s")
            except (OSError, TimeoutError, ValueError) as error:
                raise SweepError(f"--scheduler {scheduler}: cannot connect: {type(error).__name__}: "
                                 f"{error}") from None
        else:
            n = workers or default_workers()
            main = threading.current_thread() is threading.main_thread()
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
            try:
                with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                                      "distributed.scheduler.worker-saturation": 1.0}):
                    self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                dashboard_address=None, resources={RESOURCE: 1},
                                                # no dashboard; its HTTP server on a free port
                                                scheduler_kwargs={"dashboard": False,
                                                                  "dashboard_address": "127.0.0.1:0"},
                                                silence_logs=logging.INFO if verbose else logging.CRITICAL)
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
            self.client = Client(self.cluster)
        from .sweep_worker import CaseWorker
        try:
            self.client.register_plugin(CaseWorker(ignore_sigint=self.cluster is not None))
        except Exception as error:  # noqa: BLE001 - e.g. a remote worker without this project
            self.close()
            raise SweepError(f"the Dask workers cannot run sweep cases (is this project installed in their "
                             f"Python environment?): {type(error).__name__}: {error}") from None
        self.start_s = time.perf_counter() - started

    def workers(self) -> dict:
        if "n_workers" in _parameters(self.client.scheduler_info):
            return self.client.scheduler_info(n_workers=-1)["workers"]  # newer distributed: 5 by default
        return self.client.scheduler_info()["workers"]

    def describe(self) -> dict:
        workers = self.workers()
        info = {"scheduler": self.client.scheduler.address, "local": self.cluster is not None,
                "workers": len(workers), "threads": sum(w.get("nthreads", 1) for w in workers.values())}
        try:
            info["allowed_failures"] = self.client.run_on_scheduler(
                lambda dask_scheduler: dask_scheduler.allowed_failures)
        except Exception:  # noqa: BLE001 - informative only
            info["allowed_failures"] = None
        return info

    def close(self) -> None:
        if self.cluster is None:  # a cluster we did not start: leave its workers as they were
            try:
                from .sweep_worker import CaseWorker
                self.client.unregister_worker_plugin(CaseWorker.name)
            except Exception:  # noqa: BLE001
                pass
        try:
            self.client.close(timeout=10)
        except Exception:  # noqa: BLE001
            pass
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=10)
            except Exception:  # noqa: BLE001
                pass
            self.cluster = None
        self._logger.setLevel(self._level)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _parameters(function) -> set:
    import inspect
    try:
        return set(inspect.signature(function).parameters)
    except (TypeError, ValueError):
        return set()


def _died_row(spec: dict, text: str) -> dict:
    """The row of a case whose process died (its metadata, left 'running', says so too)."""
    from .sweep_case import died_row
    return died_row(spec, text)


def run(sweep: Sweep, fmus=None, out=None, *, workers: Optional[int] = None, scheduler: Optional[str] = None,
        cluster: Optional[Cluster] = None, table_format: str = "csv", isolation: str = "worker",
        plots: bool = True, progress: bool = True, runner: Optional[str] = None, verbose: bool = False,
        grace: float = 20.0) -> SweepResult:
    """Run every case of ``sweep`` on Dask (see :class:`Cluster`; ``cluster`` reuses one);
    write the table, the plots and the summary JSON. A failed case is a row, the others
    go on; Ctrl-C (KeyboardInterrupt) stops the running cases, closes the cluster and
    returns the rows gathered so far (``interrupted`` True). ``runner`` ("module:function")
    replaces :func:`cosim.sweep_case.run_case` (tests inject failures with it)."""
    from . import sweep_case
    if table_format not in TABLE_FORMATS:
        raise SweepError(f"table format {table_format!r}: expected one of {', '.join(TABLE_FORMATS)}")
    if isolation not in ISOLATIONS:
        raise SweepError(f"isolation {isolation!r}: expected one of {', '.join(ISOLATIONS)}")
    fmus = Path(fmus).resolve() if fmus is not None else (sweep.base.folder().parent / "fmus").resolve()
    out = Path(out if out is not None else Path("results") / sweep.name).resolve()
    sweep.check(fmus)
    cases = sweep.cases()
    out.mkdir(parents=True, exist_ok=True)
    stop_file = out / STOP_FILE
    stop_file.unlink(missing_ok=True)
    finals = sweep.spec.final_values
    if finals is None:
        logged = {c for c, _, _ in sweep.base.logging.columns()}
        finals = [c for c in DEFAULT_FINALS if c in logged]
    specs = [{"index": c.index, "label": c.label, "values": c.values, "scenario": c.data,
              "source": str(sweep.base.source) if sweep.base.source else None, "fmus": str(fmus),
              "out": str(out / c.label), "final_values": finals, "timeout": sweep.spec.case_timeout,
              "stop_file": str(stop_file), "runner": runner} for c in cases]
    for spec in specs:  # results of an earlier sweep into the same folder would mislead
        folder, name = Path(spec["out"]), spec["scenario"]["name"]
        for suffix in (".csv", ".metadata.json", ".metrics.json"):
            (folder / f"{name}{suffix}").unlink(missing_ok=True)
        (folder / f"{spec['label']}{sweep_case.ROW_SUFFIX}").unlink(missing_ok=True)
    rows: list = [None] * len(specs)
    timings = {"started": time.time()}
    t0 = time.perf_counter()
    interrupted = False
    own = cluster is None
    info: dict = {}
    bar = None
    try:
        if own:
            cluster = Cluster(workers=workers, scheduler=scheduler, verbose=verbose)
        timings["cluster_start_s"] = cluster.start_s if own else 0.0
        info = cluster.describe()
        if isolation == "worker" and (info.get("allowed_failures") or 0) > 0:
            print(f"note: the scheduler's allowed-failures is {info['allowed_failures']}: a case that crashes "
                  f"its worker is retried on up to {info['allowed_failures']} more workers before it is reported "
                  f"failed (start the scheduler with DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0)",
                  file=sys.stderr)
        bar = _bar(len(specs), sweep.name, progress)
        t1 = time.perf_counter()
        try:
            _execute(cluster, specs, rows, isolation, bar, timings["started"])
        finally:
            timings["cases_s"] = time.perf_counter() - t1  # first submission to last row
    except KeyboardInterrupt:
        interrupted = True
        if bar is not None:
            bar.write("interrupted: stopping the running cases (Ctrl-C again to stop at once) ...",
                      file=sys.stderr)
        stop_file.touch()
        if cluster is not None:
            _drain(cluster, rows, grace)
    finally:
        if bar is not None:
            bar.close()
        if own and cluster is not None:
            cluster.close()
        stop_file.unlink(missing_ok=True)
    timings["run_s"] = time.perf_counter() - t0
    for spec in specs:
        i = spec["index"]
        if rows[i] is None:
            rows[i] = sweep_case.base_row(spec)
            rows[i]["status"] = "not_run"
            rows[i]["error"] = "the sweep was interrupted before this case ran" if interrupted else None
    table = write_table(rows, sweep, out, table_format)
    written = []
    if plots:
        from . import sweep_plots
        written = sweep_plots.plot_all(sweep, rows, out)
    summary = out / f"{sweep.name}.sweep.json"
    result = SweepResult(rows=rows, table=table, plots=written, summary=summary, interrupted=interrupted,
                         timings=timings)
    summary.write_text(json.dumps({
        "sweep": sweep.name, "sweep_file": str(sweep.path) if sweep.path else None,
        "base_scenario": str(sweep.base.source), "status": "interrupted" if interrupted else "completed",
        "counts": result.counts, "cases": len(rows), "axes": {a.name: a.shown for a in sweep.axes},
        "fmus": str(fmus), "isolation": isolation, "cluster": info, "table": str(table),
        "plots": [str(p) for p in written], "timings": timings,
        "sweep_definition": sweep.spec.model_dump(mode="json"),
    }, indent=2, default=str) + "\n")
    return result


def _bar(total: int, name: str, progress: bool):
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc=name, disable=None if progress else True, mininterval=0.5,
                file=sys.stderr)


def _execute(cluster: Cluster, specs: list, rows: list, isolation: str, bar, since: float) -> None:
    """Submit the cases one per worker (a new one whenever one completes) and gather
    the rows as they complete.

    One case in flight per worker process: a worker that dies (an FMU crash) takes only
    the case it was running with it. A case whose worker died before the case had
    started (no metadata written since the sweep began) is submitted once more."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    from . import sweep_case
    function = sweep_case.run_spec if isolation == "worker" else sweep_case.run_in_subprocess
    workers = cluster.workers()
    slots = max(1, len(workers))
    restricted = bool(workers) and all(w.get("resources", {}).get(RESOURCE, 0) >= 1 for w in workers.values())
    if not restricted and any(w.get("nthreads", 1) > 1 for w in workers.values()) and isolation == "worker":
        print(f"warning: workers with several threads and without the resource {RESOURCE}=1: two cases may "
              f"share one interpreter (start workers with --nthreads 1 or --resources {RESOURCE}=1)",
              file=sys.stderr)
    token = uuid.uuid4().hex[:8]
    queue = list(reversed(specs))
    live: dict = {}
    attempts: dict = {}
    completed = as_completed()
    cluster.live = live

    def submit() -> None:
        if not queue:
            return
        spec = queue.pop()
        attempt = attempts[spec["index"]] = attempts.get(spec["index"], 0) + 1
        future = cluster.client.submit(function, spec, key=f"nfad-case-{token}-{spec['index']}-{attempt}",
                                       pure=False, retries=0, resources={RESOURCE: 1} if restricted else None)
        live[future.key] = (future, spec)
        completed.add(future)

    for _ in range(slots):
        submit()
    failed = 0
    for future in completed:
        _, spec = live.pop(future.key)
        try:
            row = future.result()
        except KilledWorker as error:
            if attempts[spec["index"]] == 1 and not _started(spec, since):
                queue.append(spec)  # it never ran: another case's crash took it along
                future.release()
                submit()
                continue
            row = _died_row(spec, "the worker process died while running this case (a crash in an FMU, e.g. a "
                                  f"segmentation fault, or out of memory); Dask: {error}")
        except Exception as error:  # noqa: BLE001 - any other failure is this case's
            row = _died_row(spec, f"{type(error).__name__}: {error}")
        future.release()
        rows[spec["index"]] = row
        failed += row["status"] != "ok"
        bar.update(1)
        if failed:
            bar.set_postfix(failed=failed, refresh=False)
        submit()


def _started(spec: dict, since: float) -> bool:
    """Did the case begin (its metadata written by this sweep)? Unknown (another file
    system): False."""
    path = Path(spec["out"]) / f"{spec['scenario']['name']}.metadata.json"
    try:
        return path.stat().st_mtime >= since - 1.0
    except OSError:
        return False


def _drain(cluster: Cluster, rows: list, grace: float) -> None:
    """After Ctrl-C: the running cases see the stop file and end 'interrupted' within
    about a second; wait for them (``grace`` s at most; a second Ctrl-C stops waiting)."""
    from distributed import wait
    live = getattr(cluster, "live", {})
    futures = [f for f, _ in live.values()]
    try:
        if futures:
            wait(futures, timeout=grace)
    except KeyboardInterrupt:
        pass
    except Exception:  # noqa: BLE001 - timeout
        pass
    for future, spec in live.values():
        if future.status == "finished":
            try:
                rows[spec["index"]] = future.result(timeout=1)
                continue
            except Exception:  # noqa: BLE001
                pass
        try:
            future.cancel()
        except Exception:  # noqa: BLE001
            pass
        if _started(spec, 0.0):
            from .sweep_case import base_row
            rows[spec["index"]] = row = base_row(spec)
            row.update(status="interrupted", error="the sweep was interrupted; the case was stopped with "
                                                   "its worker")


# ----------------------------------------------------------------------------- the table
def table_columns(rows: list, sweep: Sweep) -> list:
    head = ["case", "index", *[a.name for a in sweep.axes], "status", "error"]
    tail = ["time_reached_s", "wall_time_s", "case_process_s", "worker", "csv", "metadata"]
    middle = [k for k in dict.fromkeys(k for r in rows for k in r) if k not in head and k not in tail]
    present = {k for r in rows for k in r}
    return head + middle + [k for k in tail if k in present]


def _column_values(rows: list, column: str) -> list:
    values = [r.get(column) for r in rows]
    kinds = {type(v) for v in values if v is not None}
    if kinds and kinds <= {int, float} and float in kinds:
        return [None if v is None else float(v) for v in values]
    if len(kinds) > 1:
        return [None if v is None else str(v) for v in values]
    return values


def write_table(rows: list, sweep: Sweep, out: Path, table_format: str = "csv") -> Path:
    """One row per case: ``out/<name>.table.csv`` or ``.parquet``."""
    columns = table_columns(rows, sweep)
    data = {c: _column_values(rows, c) for c in columns}
    if table_format == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.table(data)
        table = table.replace_schema_metadata({"nfad_sweep": sweep.name,
                                               "sweep_file": str(sweep.path or ""),
                                               "base_scenario": str(sweep.base.source or "")})
        path = out / f"{sweep.name}.table.parquet"
        pq.write_table(table, path)
        return path
    import csv
    path = out / f"{sweep.name}.table.csv"
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for i in range(len(rows)):
            writer.writerow(["" if data[c][i] is None else repr(data[c][i]) if isinstance(data[c][i], float)
                             else data[c][i] for c in columns])
    return path


def read_table(path) -> list:
    """The rows of a sweep table (CSV or Parquet) as dicts (numbers as numbers, empty
    cells as None)."""
    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pylist()
    import csv
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))

    def parse(text):
        if text == "":
            return None
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return text
    return [{k: (parse(v) if k not in ("case", "error", "status", "worker", "csv", "metadata") else
                 (v if v != "" else None)) for k, v in r.items()} for r in rows]
