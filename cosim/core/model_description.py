"""What an FMU offers, read once from its modelDescription into small typed objects
(the master never reads the XML again)."""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import fmpy

from ..errors import FmuError, ScenarioError

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")




@dataclass(frozen=True)
class UnitDefinition:
    name: str
    exponents: Optional[tuple]  # exponents of BASE_UNITS; None: the FMU declares only the name
    factor: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Variable:
    name: str
    value_reference: int
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    variability: str
    unit: Optional[str]
    start: object
    description: str
    min: Optional[float] = None  # declared on the variable or its declared type
    max: Optional[float] = None


@dataclass(frozen=True)
class FmuInterface:
    path: Path
    sha256: str
    guid: str
    model_name: str
    model_identifier: str
    generation_tool: str
    fmi_version: str
    can_get_and_set_state: bool
    default_step: Optional[float]
    variables: dict = field(repr=False)  # name -> Variable
    units: dict = field(repr=False)  # name -> UnitDefinition

    def variable(self, name: str, owner: str = "", causality: Optional[str] = None) -> Variable:
        """The variable ``name``; a KeyError with the close names (of ``causality`` only, if given:
        inputs for a connection's ``to``) if there is none."""
        try:
            return self.variables[name]
        except KeyError:
            hint = did_you_mean(name, self.variables, causality)
            raise KeyError(f"{owner or self.path.name} has no variable {name!r}{hint}") from None


def close_names(name: str, candidates, limit: int = 3) -> list:
    """The candidates close to ``name`` (difflib ratio >= 0.75, or one contains the other
    and is at least half as long), closest first; empty when nothing is close."""
    import difflib
    low = name.lower()
    scored = []
    for c in candidates:
        ratio = difflib.SequenceMatcher(None, low, c.lower()).ratio()
        contains = len(low) >= 3 and (low in c.lower() or c.lower() in low) \
            and min(len(low), len(c)) * 2 >= max(len(low), len(c))
        if ratio >= 0.75 or contains:
            scored.append((-(ratio + contains), c))
    return [c for _, c in sorted(scored)[:limit]]


def did_you_mean(name: str, variables: dict, causality: Optional[str] = None) -> str:
    """"; did you mean X?" for the close names of ``variables`` (name -> Variable), only among
    those of ``causality`` if given (a connection's ``to`` is an input); "" when none is close."""
    close = close_names(name, [n for n, v in variables.items() if causality is None or v.causality == causality])
    return f"; did you mean {' or '.join(close)}?" if close else ""


def _bound(variable, which: str) -> Optional[float]:
    """A declared min or max (the variable's own, else its declared type's), as a number."""
    value = getattr(variable, which, None)
    if value is None and variable.declaredType is not None:
        value = getattr(variable.declaredType, which, None)
    if value is None or value == "":
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read(path) -> FmuInterface:
    """Read and check an FMU's modelDescription (raises FmuError naming the file)."""
    path = Path(path)
    if not path.is_file():
        raise FmuError(f"{path}: no such FMU file")
    import zipfile

    from . import archive as archives
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            archives.check(archive, str(path))  # a zip bomb is refused here, before a run unpacks it
    except (zipfile.BadZipFile, OSError) as error:
        raise FmuError(f"{path}: not an FMU (zip) archive: {error}") from None
    except ScenarioError as error:
        raise FmuError(str(error)) from None
    try:
        md = fmpy.read_model_description(str(path), validate=True)
    except Exception as error:  # noqa: BLE001 - fmpy raises many kinds for broken archives / XML
        raise FmuError(f"{path}: not a readable FMU: {error}") from None
    if not md.fmiVersion.startswith("2."):
        raise FmuError(f"{path}: FMI {md.fmiVersion}; this master runs FMI 2.0 co-simulation FMUs")
    if md.coSimulation is None:
        raise FmuError(f"{path}: has no CoSimulation interface (model exchange only)")
    units = {}
    for u in md.unitDefinitions:
        base = u.baseUnit
        if base is None:
            units[u.name] = UnitDefinition(u.name, None)  # a name only: no base units declared
        else:
            units[u.name] = UnitDefinition(
                u.name, tuple(int(getattr(base, b) or 0) for b in BASE_UNITS),
                float(base.factor if base.factor is not None else 1.0),
                float(base.offset if base.offset is not None else 0.0))
    variables = {}
    for v in md.modelVariables:
        unit = v.unit
        if unit is None and v.declaredType is not None:
            unit = getattr(v.declaredType, "unit", None)
        variables[v.name] = Variable(
            name=v.name, value_reference=int(v.valueReference), type=v.type,
            causality=v.causality, variability=v.variability, unit=unit or None, start=v.start,
            description=v.description or "", min=_bound(v, "min"), max=_bound(v, "max"))
    binary = f"binaries/linux64/{md.coSimulation.modelIdentifier}.so"
    import platform
    if platform.system() == "Linux" and binary not in names:
        raise FmuError(f"{path}: has no {binary} (modelIdentifier {md.coSimulation.modelIdentifier!r}): "
                       f"it cannot run on this platform")
    experiment = md.defaultExperiment
    step = float(experiment.stepSize) if experiment is not None and experiment.stepSize else None
    return FmuInterface(
        path=path.resolve(), sha256=sha256_of(path), guid=md.guid, model_name=md.modelName,
        model_identifier=md.coSimulation.modelIdentifier, generation_tool=md.generationTool or "",
        fmi_version=md.fmiVersion, can_get_and_set_state=bool(md.coSimulation.canGetAndSetFMUstate),
        default_step=step, variables=variables, units=units)
