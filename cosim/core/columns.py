"""A run's logged columns with their units: what metrics and plots read.

``Columns`` is a dict column -> float array (as ``recorder.read_csv`` always gave) that
also knows each column's unit: the ``unit`` of its ``[logging.variables]`` entry, else the
unit its FMU declares for the variable (``None``: undeclared). The units are written to
the run's metadata (``column_units``, plus ``unit_definitions`` for units an FMU defines
that ``cosim.core.units.KNOWN`` does not hold), so a CSV read back knows them too.

    columns = read_csv(sim.result_csv)          # units from the metadata beside the CSV
    heading_deg = columns.in_unit("heading", "deg")
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import UnitError
from . import units
from .model_description import BASE_UNITS, UnitDefinition


class Columns(dict):
    """Logged columns (name -> numpy array) and their units (name -> unit or None)."""

    def __init__(self, data=(), column_units: Optional[dict] = None, definitions: Optional[dict] = None):
        super().__init__(data)
        self.units: dict = dict(column_units or {})
        self.definitions: dict = dict(definitions or {})  # unit name -> UnitDefinition (the FMUs')

    def unit(self, name: str) -> Optional[str]:
        """The column's unit; None if undeclared or unknown (a CSV without metadata)."""
        if name not in self:
            raise KeyError(f"column {name!r} is not logged (logged: {', '.join(self)})")
        return self.units.get(name)

    def conversion(self, name: str, wanted: str, assume: Optional[str] = None) -> units.Conversion:
        """The conversion of column ``name`` to ``wanted``; ``assume``: the unit taken for
        a column whose unit is not known (else UnitError naming the column)."""
        unit = self.unit(name)
        if unit is None:
            if assume is None:
                raise UnitError(f"column {name!r} has no known unit; cannot give it in {wanted!r}")
            unit = assume
        return units.conversion(unit, self.definitions, wanted, {}, f"column {name!r}")

    def in_unit(self, name: str, wanted: str, assume: Optional[str] = None) -> np.ndarray:
        """Column ``name`` converted to unit ``wanted`` (e.g. "deg", "rad/s", "m")."""
        convert = self.conversion(name, wanted, assume)
        values = np.asarray(self[name], dtype=float)
        return values if convert.identity else convert.factor * values + convert.offset


def definitions_to_json(definitions: dict) -> dict:
    """The units of ``definitions`` that ``units.KNOWN`` does not hold, as JSON data."""
    return {name: {"exponents": list(d.exponents), "factor": d.factor, "offset": d.offset}
            for name, d in definitions.items()
            if d is not None and d.exponents is not None and name not in units.KNOWN}


def definitions_from_json(data: dict) -> dict:
    out = {}
    for name, d in (data or {}).items():
        exponents = tuple(int(x) for x in d["exponents"])
        if len(exponents) == len(BASE_UNITS):
            out[name] = UnitDefinition(name, exponents, float(d["factor"]), float(d["offset"]))
    return out
