"""Unit conversion between the two ends of a connection.

A unit is resolved from the FMU's own UnitDefinitions (base-unit exponents, factor,
offset) or, if the FMU does not define it, from the table of common units below.
Two units convert when their base-unit exponents are equal:
value_to = (factor_from * value + offset_from - offset_to) / factor_to.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import UnitError
from .model_description import BASE_UNITS, UnitDefinition


def _u(name, factor=1.0, offset=0.0, **exponents):
    return UnitDefinition(name, tuple(int(exponents.get(b, 0)) for b in BASE_UNITS), factor, offset)


RAD_PER_DEG = math.pi / 180.0
KNOWN = {u.name: u for u in [
    _u("1"), _u("-"), _u("rad", rad=1), _u("deg", RAD_PER_DEG, rad=1),
    _u("rad/s", rad=1, s=-1), _u("deg/s", RAD_PER_DEG, rad=1, s=-1),
    _u("rad/s2", rad=1, s=-2), _u("deg/s2", RAD_PER_DEG, rad=1, s=-2),
    _u("m", m=1), _u("km", 1000.0, m=1), _u("nmi", 1852.0, m=1),
    _u("m/s", m=1, s=-1), _u("kn", 1852.0 / 3600.0, m=1, s=-1), _u("knot", 1852.0 / 3600.0, m=1, s=-1),
    _u("km/h", 1000.0 / 3600.0, m=1, s=-1),
    _u("s", s=1), _u("ms", 1e-3, s=1), _u("min", 60.0, s=1), _u("h", 3600.0, s=1), _u("1/s", s=-1),
    _u("kg", kg=1), _u("t", 1000.0, kg=1),
    _u("N", kg=1, m=1, s=-2), _u("kN", 1000.0, kg=1, m=1, s=-2),
    _u("N.m", kg=1, m=2, s=-2), _u("kN.m", 1000.0, kg=1, m=2, s=-2),
    _u("K", K=1), _u("degC", 1.0, 273.15, K=1),
]}


@dataclass(frozen=True)
class Conversion:
    factor: float = 1.0
    offset: float = 0.0

    @property
    def identity(self) -> bool:
        return self.factor == 1.0 and self.offset == 0.0

    def __call__(self, value: float) -> float:
        return self.factor * value + self.offset


IDENTITY = Conversion()


def resolve(unit: str, definitions: dict) -> UnitDefinition | None:
    """The FMU's definition if it gives base units, else the table's, else None."""
    defined = definitions.get(unit)
    if defined is not None and defined.exponents is not None:
        return defined
    return KNOWN.get(unit)


def in_base_units(unit: UnitDefinition) -> str:
    """A unit's quantity in base unit names ("rad/s", "m.s-2", "1"), for messages."""
    parts = [b if e == 1 else f"{b}{e}" for b, e in zip(BASE_UNITS, unit.exponents) if e]
    return "in " + ".".join(parts) if parts else "dimensionless"


def conversion(from_unit, from_definitions, to_unit, to_definitions, what: str) -> Conversion:
    """The conversion from one end's unit to the other's; UnitError names both ends."""
    if from_unit == to_unit:
        return IDENTITY
    if from_unit is None or to_unit is None:
        raise UnitError(f"{what}: one end declares no unit ({from_unit!r} -> {to_unit!r}); declare "
                        f"what the undeclared end means with 'assume_unit' on the connection")
    a, b = resolve(from_unit, from_definitions), resolve(to_unit, to_definitions)
    if a is None or b is None:
        unknown = from_unit if a is None else to_unit
        raise UnitError(f"{what}: unit {unknown!r} is not defined by its FMU and is not a known unit; "
                        f"cannot convert {from_unit!r} -> {to_unit!r}")
    if a.exponents != b.exponents:
        raise UnitError(f"{what}: {from_unit!r} ({in_base_units(a)}) and {to_unit!r} ({in_base_units(b)}) "
                        f"are different quantities: they do not convert")
    return Conversion(a.factor / b.factor, (a.offset - b.offset) / b.factor)
