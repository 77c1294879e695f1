"""Static checks of an FMU's modelDescription (no FMI call): fmpy's validation, units on
the interface variables, a DefaultExperiment."""
from __future__ import annotations

import fmpy
from fmpy.validation import validate_fmu

from . import report
from .report import RECOMMENDED, REQUIRED


def validation(fmu, quick=False):
    problems = validate_fmu(str(fmu.path))
    section = "FMI 2.0 2.2 (modelDescription.xml: schema and rules), as fmpy.validation reads them"
    if problems:
        return [report.row("fmpy validation", "fail", REQUIRED, f"{len(problems)} problems: "
                           + "; ".join(str(p) for p in problems[:5]), section, family="static")]
    return [report.row("fmpy validation", "pass", REQUIRED, "no problem found", section, family="static")]


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def units(fmu, quick=False):
    section = "FMI 2.0 2.2.2 (UnitDefinitions), 2.2.7 (Real unit attribute)"
    interface = [v for v in fmu.md.modelVariables if v.causality in ("input", "output") and v.type == "Real"]
    missing = [v.name for v in interface if not _unit(v)]
    if not interface:
        return [report.row("units on interface variables", "n/a", RECOMMENDED, "no Real input or output", section,
                           family="static")]
    if missing:
        return [report.row("units on interface variables", "fail", RECOMMENDED,
                           f"{len(missing)} of {len(interface)} Real inputs/outputs declare no unit: "
                           + ", ".join(missing[:8]), section, family="static")]
    return [report.row("units on interface variables", "pass", RECOMMENDED,
                       f"all {len(interface)} Real inputs/outputs declare a unit", section, family="static")]


def default_experiment(fmu, quick=False):
    section = "FMI 2.0 2.2.5 (DefaultExperiment)"
    de = fmu.md.defaultExperiment
    if de is None:
        return [report.row("DefaultExperiment", "fail", RECOMMENDED,
                           "none: the checks step at 0.1 s from t = 0", section, family="static")]
    given = {k: getattr(de, k) for k in ("startTime", "stopTime", "stepSize", "tolerance")}
    missing = [k for k in ("stopTime", "stepSize") if given[k] is None]
    text = ", ".join(f"{k} {v}" for k, v in given.items() if v is not None)
    return [report.row("DefaultExperiment", "fail" if missing else "pass", RECOMMENDED,
                       text + (f"; no {' or '.join(missing)}" if missing else ""), section, family="static")]


def loadable(path):
    """The modelDescription, or a ValueError naming what is wrong (the FMU cannot be checked)."""
    try:
        md = fmpy.read_model_description(str(path))
    except Exception as error:  # noqa: BLE001 - any reason it cannot be read is the user's answer
        raise ValueError(f"{path}: cannot read the modelDescription: {type(error).__name__}: {error}") from None
    if md.fmiVersion != "2.0":
        raise ValueError(f"{path}: FMI {md.fmiVersion}, not 2.0")
    if md.coSimulation is None:
        raise ValueError(f"{path}: not a co-simulation FMU (no CoSimulation element)")
    return md


CHECKS = {"fmpy validation": validation, "units": units, "DefaultExperiment": default_experiment}
