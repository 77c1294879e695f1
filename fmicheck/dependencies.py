"""Declared versus measured dependencies of a co-simulation FMU's InitialUnknowns (FMI 2.0
section 2.2.8, ModelStructure): in initialization mode, perturb one known (a parameter or
an input) at a time and see which initial unknowns (outputs, calculated parameters) change.

A dependency measured but not declared misleads a host (it may order the initialization
wrongly); one declared but never measured is not exact. A perturbation only shows what
changes around one configuration: ``bases`` lets the caller measure around several (for
example each choice of a mode parameter) and the union is compared.

In-process (fmpy); run it in a child process for a stranger's FMU.
"""
from __future__ import annotations

import math
import shutil

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave


def declared_initial(md) -> dict:
    """{unknown name: set of known names} as ModelStructure/InitialUnknowns declares them;
    None for an unknown whose dependencies are not declared (= depends on all knowns)."""
    out = {}
    for unknown in md.initialUnknowns:
        deps = unknown.dependencies
        out[unknown.variable.name] = None if deps is None else {d.name for d in deps}
    return out


def knowns(md) -> list:
    return [v for v in md.modelVariables if v.causality in ("parameter", "input")]


def _value(v, text):
    if v.type == "Real":
        return float(text)
    if v.type in ("Integer", "Enumeration"):
        return int(text)
    if v.type == "Boolean":
        return str(text).lower() in ("true", "1")
    return "" if text is None else str(text)


def candidates(v, alternatives=None) -> list:
    """Values to try for a known: its alternatives if given, else small moves inside
    its min/max."""
    if alternatives and v.name in alternatives:
        return list(alternatives[v.name])
    start = _value(v, v.start)
    if v.type == "Real":
        step = max(abs(start) * 0.1, 1e-3)
        values = [start + step, start - step]
        low = float(v.min) if v.min is not None else -math.inf
        high = float(v.max) if v.max is not None else math.inf
        return [x for x in values if low <= x <= high]
    if v.type == "Integer":
        return [start + 1, start - 1]
    if v.type == "Boolean":
        return [not start]
    return []


class _Session:
    def __init__(self, fmu_path, instance="dependencies"):
        self.md = fmpy.read_model_description(str(fmu_path))
        self.dir = fmpy.extract(str(fmu_path))
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance)
        self.slave.instantiate()
        self.unknowns = [u.variable for u in self.md.initialUnknowns]

    def set(self, v, value) -> bool:
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                  "Boolean": self.slave.setBoolean, "String": self.slave.setString}[v.type]
        try:
            setter([v.valueReference], [value])
            return True
        except FMICallException:
            return False

    def get(self, v):
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        value = getter([v.valueReference])[0]
        return value.decode() if isinstance(value, bytes) else value

    def read(self) -> dict:
        return {v.name: self.get(v) for v in self.unknowns}

    def close(self):
        try:
            self.slave.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def measured_initial(fmu_path, alternatives=None, bases=({},)) -> dict:
    """{unknown: set of knowns whose perturbation changed it}, the union over ``bases``
    (each a dict of start values set before the perturbations). ``alternatives``:
    {known: [values]} for knowns that have no natural small move (strings, modes)."""
    found = {}
    for base in bases:
        session = _Session(fmu_path)
        try:
            session.slave.setupExperiment(startTime=0.0)
            session.slave.enterInitializationMode()
            by_name = {v.name: v for v in session.md.modelVariables}
            for name, value in base.items():
                if not session.set(by_name[name], value):
                    raise ValueError(f"{fmu_path}: base value {name} = {value!r} refused")
            reference = session.read()
            for v in knowns(session.md):
                # the value the FMU holds (a start value in the XML may be rounded)
                original = session.get(v)
                for value in candidates(v, alternatives):
                    if _same(value, original) or not session.set(v, value):
                        continue
                    changed = session.read()
                    for unknown, x in changed.items():
                        if not _same(x, reference[unknown]):
                            found.setdefault(unknown, set()).add(v.name)
                    if not session.set(v, original):
                        raise RuntimeError(f"{fmu_path}: could not set {v.name} back to {original!r}")
            for unknown in reference:
                found.setdefault(unknown, set())
        finally:
            session.close()
    return found
