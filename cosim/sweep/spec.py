"""The sweep file format: its keys (pydantic), and an axis parsed into its values."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Optional

from pydantic import Field, field_validator

from ..core import scenario as scenario_mod
from ..core.scenario import Strict, Value
from ..errors import SweepError

SPECIAL_AXES = ("steering_step", "variant")
MAX_CASES = 100_000
MAX_AXIS_VALUES = 10_000
DEFAULT_FINALS = ("autopilot.energy_J", "autopilot.steering_operations", "autopilot.rudder_travel")
DEFAULT_PLOT_METRICS = ("J_deg2", "heading_rms_deg", "steering_operations", "rudder_travel_rad")


class PlotSpec(Strict):
    metric: str  # a column of the table
    x: str  # an axis
    lines: Optional[str] = None  # an axis: one line per value (default: the other axes)


class SweepFile(Strict):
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
    def _parameters_are_dotted(cls, v):
        for name in v:
            scenario_mod.dotted(name, "a parameter")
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


def bad_key(source, key, text) -> SweepError:
    return SweepError(f"{source}: key '{key}': {text}")


def axis_key(name: str) -> str:
    return f'axes."{name}"' if "." in name else f"axes.{name}"


def _scalar(value, source, key):
    """One axis value: a number, string, boolean or { value, unit }."""
    if isinstance(value, bool) or isinstance(value, str):
        return value, value
    if _is_number(value):
        if isinstance(value, float) and not math.isfinite(value):
            raise bad_key(source, key, f"{value!r} is not a finite number")
        return value, value
    if isinstance(value, dict):
        if set(value) != {"value", "unit"} or not _is_number(value["value"]) or not isinstance(value["unit"], str):
            raise bad_key(source, key, f"expected a number, a string, a boolean or {{ value = N, unit = \"...\" }}, "
                                    f"got {value!r}")
        if not math.isfinite(value["value"]):
            raise bad_key(source, key, f"{value['value']!r} is not a finite number")
        return {"value": value["value"], "unit": value["unit"]}, value["value"]
    raise bad_key(source, key, f"expected a number, a string, a boolean or {{ value = N, unit = \"...\" }}, got "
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
    key = axis_key(name)
    if name not in SPECIAL_AXES:
        try:
            scenario_mod.dotted(name, "an axis")
        except ValueError as error:
            raise bad_key(source, key, f"{error} (or one of {', '.join(SPECIAL_AXES)})") from None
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
                raise bad_key(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            items, unit = raw["values"], raw.get("unit")
            if not isinstance(items, list):
                raise bad_key(source, f"{key}.values", f"expected a list, got {items!r}")
        elif "monte_carlo" in keys:
            extra = keys - {"monte_carlo", "seed"}
            if extra:
                raise bad_key(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            count, seed = raw["monte_carlo"], raw.get("seed", 0)
            if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= MAX_AXIS_VALUES:
                raise bad_key(source, f"{key}.monte_carlo", f"expected a number of cases 1..{MAX_AXIS_VALUES}, "
                                                         f"got {count!r}")
            if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
                raise bad_key(source, f"{key}.seed", f"expected an integer >= 0, got {seed!r}")
            seeds = monte_carlo_seeds(count, seed)
            return Axis(name, list(seeds), list(seeds), "monte_carlo")
        elif {"start", "stop", "step"} <= keys:
            extra = keys - {"start", "stop", "step", "unit"}
            if extra:
                raise bad_key(source, f"{key}.{sorted(extra)[0]}", f"unknown key (expected {forms})")
            start, stop, step = raw["start"], raw["stop"], raw["step"]
            for k, v in (("start", start), ("stop", stop), ("step", step)):
                if not _is_number(v) or not math.isfinite(v):
                    raise bad_key(source, f"{key}.{k}", f"expected a finite number, got {v!r}")
            if step <= 0:
                raise bad_key(source, f"{key}.step", f"must be > 0, got {step!r}")
            if stop < start:
                raise bad_key(source, f"{key}.stop", f"{stop!r} is before start {start!r}")
            n = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
            if n > MAX_AXIS_VALUES:
                raise bad_key(source, key, f"{n} values (at most {MAX_AXIS_VALUES})")
            exact = all(isinstance(v, int) for v in (start, stop, step))
            items = [start + k * step if exact else float(f"{start + k * step:.12g}") for k in range(n)]
            kind, unit = "range", raw.get("unit")
        else:
            raise bad_key(source, key, f"expected {forms}, got {raw!r}")
        if unit is not None and not isinstance(unit, str):
            raise bad_key(source, f"{key}.unit", f"expected a unit name, got {unit!r}")
    else:
        raise bad_key(source, key, f"expected {forms}, got {raw!r}")
    if not items:
        raise bad_key(source, key, "no values")
    if len(items) > MAX_AXIS_VALUES:
        raise bad_key(source, key, f"{len(items)} values (at most {MAX_AXIS_VALUES})")
    values, shown = [], []
    for i, item in enumerate(items):
        if unit is not None:
            if not _is_number(item):
                raise bad_key(source, f"{key}[{i}]", f"with a unit every value must be a number, got {item!r}")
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
            raise bad_key(source, f"{key}[{i}]", f"{s!r} is already value [{seen[token]}] (cases would repeat)")
        seen[token] = i
    if name == "steering_step":
        for i, v in enumerate(values):
            if not _is_number(v) or v < 0:
                raise bad_key(source, f"{key}[{i}]", f"a steering step is a number of seconds >= 0, got {v!r}")
    if name == "variant":
        for i, v in enumerate(values):
            if not isinstance(v, str):
                raise bad_key(source, f"{key}[{i}]", f"a variant is named by its label (a string), got {v!r}")
    return Axis(name, values, shown, kind, unit)
