"""A model's ``VARIABLES`` table, normalised into FMI variable specifications.

Each entry of a model's table is a dict with at least ``name``, ``kind``
(parameter | input | output | calculated), ``description`` and ``start``; optional
``type`` (real | integer | string | boolean, inferred from ``start`` if absent),
``unit``, ``display_unit``, ``variability`` (fixed | tunable for parameters),
``choices`` (allowed strings), ``min``/``max``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

from .units import DEFAULT_DISPLAY, UNITS

KINDS = ("parameter", "input", "output", "calculated")
TYPES = ("real", "integer", "string", "boolean")


class SpecError(ValueError):
    """A model's variable table is malformed (a build-time error)."""


@dataclass(frozen=True)
class VariableSpec:
    name: str
    kind: str
    type: str
    description: str
    start: Any
    unit: Optional[str] = None
    display_unit: Optional[str] = None
    variability: str = "tunable"
    choices: tuple = field(default=())
    min: Optional[float] = None
    max: Optional[float] = None

    @property
    def causality(self) -> str:
        return {"calculated": "calculatedParameter"}.get(self.kind, self.kind)

    @property
    def fmi_variability(self) -> str:
        if self.kind in ("parameter", "calculated"):
            return self.variability
        if self.type == "real":
            return "continuous"
        return "discrete"

    def coerce(self, value):
        """The value as the model stores it (refuses what the type cannot hold)."""
        if self.type == "real":
            return float(value)
        if self.type == "integer":
            return int(value)
        if self.type == "boolean":
            return bool(value)
        return str(value)

    def check(self, value) -> Optional[str]:
        """None if ``value`` is acceptable by type, range and choices, else the reason."""
        if self.type == "real":
            if not math.isfinite(value):
                return "must be a finite number"
        if self.min is not None and value < self.min:
            return f"must be >= {self.min}"
        if self.max is not None and value > self.max:
            return f"must be <= {self.max}"
        if self.choices and value not in self.choices:
            return "must be one of " + ", ".join(repr(c) for c in self.choices)
        return None


def _infer_type(start) -> str:
    if isinstance(start, bool):
        return "boolean"
    if isinstance(start, int):
        return "integer"
    if isinstance(start, str):
        return "string"
    return "real"


def normalise(table: list[dict], owner: str) -> list[VariableSpec]:
    """Check a model's table and turn it into specs (raises SpecError naming the entry)."""
    specs, seen = [], set()
    for entry in table:
        name = entry.get("name")
        where = f"{owner}.VARIABLES[{name!r}]"
        if not name or name in seen:
            raise SpecError(f"{where}: missing or duplicate name")
        seen.add(name)
        kind = entry.get("kind")
        if kind not in KINDS:
            raise SpecError(f"{where}: kind {kind!r} is not one of {KINDS}")
        vtype = entry.get("type") or _infer_type(entry.get("start"))
        if vtype not in TYPES:
            raise SpecError(f"{where}: type {vtype!r} is not one of {TYPES}")
        if not entry.get("description"):
            raise SpecError(f"{where}: every variable needs a description")
        unit = entry.get("unit") or None  # "" = no unit
        if unit is not None and vtype != "real":
            unit = None  # FMI 2.0 units belong to Real variables only
        if unit is not None and unit not in UNITS:
            raise SpecError(f"{where}: unit {unit!r} is not in components/fmi/units.py")
        display = entry.get("display_unit", DEFAULT_DISPLAY.get(unit))
        variability = entry.get("variability", "fixed" if kind == "calculated" else "tunable")
        if kind in ("parameter", "calculated") and variability not in ("fixed", "tunable"):
            raise SpecError(f"{where}: variability {variability!r} must be fixed or tunable")
        start = entry.get("start")
        spec = VariableSpec(name=name, kind=kind, type=vtype, description=entry["description"],
                            start=start, unit=unit, display_unit=display, variability=variability,
                            choices=tuple(entry.get("choices", ())), min=entry.get("min"),
                            max=entry.get("max"))
        specs.append(spec)
    return specs
