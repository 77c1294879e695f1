"""Completes the modelDescription that pythonfmu writes (fmi-pitfalls items 2-3):
UnitDefinitions, unit/displayUnit/min/max on Real (min/max also on Integer) variables and
ModelStructure/InitialUnknowns. Works on the ElementTree of ``Fmi2Slave.to_xml``.
"""
from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from .units import UNITS
from .variables import SpecError, VariableSpec


def _unit_definitions(used: set[str]) -> Element:
    node = Element("UnitDefinitions")
    for name in sorted(used):
        exponents, factor, displays = UNITS[name]
        unit = SubElement(node, "Unit", {"name": name})
        base = {k: str(v) for k, v in exponents.items()}
        if factor != 1.0:
            base["factor"] = repr(factor)
        SubElement(unit, "BaseUnit", base)
        for display, display_factor in displays.items():
            SubElement(unit, "DisplayUnit", {"name": display, "factor": repr(display_factor)})
    return node


def complete(root: Element, specs: list[VariableSpec], feedthrough=None, initial=None) -> Element:
    """Add units, ranges, output dependencies and InitialUnknowns to a pythonfmu
    modelDescription tree. ``feedthrough``: {output: [inputs it depends on directly]}
    (outputs not named depend on no input); ``initial``: {initial unknown: [parameters and
    inputs it depends on at initialization]} (FMI 2.0 section 2.2.8); None: leave the
    dependencies undeclared (= depends on every known). Every declared dependency has
    dependenciesKind "dependent" (no claim of linearity)."""
    by_name = {s.name: s for s in specs}
    variables = root.find("ModelVariables")
    used_units = set()
    initial_unknowns = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        spec = by_name.get(sv.get("name"))
        if spec is None:
            continue
        if spec.kind in ("output", "calculated"):
            initial_unknowns.append(index)
            if spec.kind == "calculated":
                sv.set("initial", "calculated")
        typed = sv.find("Real")
        if typed is not None:
            if spec.unit:
                typed.set("unit", spec.unit)
                used_units.add(spec.unit)
                if spec.display_unit:
                    typed.set("displayUnit", spec.display_unit)
        typed = typed if typed is not None else sv.find("Integer")
        if typed is not None:  # min/max on Real and Integer variables (FMI 2.0 Table 2.2.7)
            cast = float if typed.tag == "Real" else int
            if spec.min is not None:
                typed.set("min", repr(cast(spec.min)))
            if spec.max is not None:
                typed.set("max", repr(cast(spec.max)))
        if spec.kind == "calculated":
            typed = sv[0]
            typed.attrib.pop("start", None)  # initial="calculated" forbids a start value
    if used_units:
        children = list(root)
        position = children.index(root.find("CoSimulation")) + 1
        root.insert(position, _unit_definitions(used_units))
    structure = root.find("ModelStructure")
    if feedthrough is not None:
        index_of = {sv.get("name"): i for i, sv in enumerate(variables.findall("ScalarVariable"), start=1)}
        names = {i: n for n, i in index_of.items()}
        for unknown in structure.findall("Outputs/Unknown"):
            output = names[int(unknown.get("index"))]
            _declare(unknown, feedthrough.get(output, []), index_of)
    if initial_unknowns:
        index_of = {sv.get("name"): i for i, sv in enumerate(variables.findall("ScalarVariable"), start=1)}
        names = {i: n for n, i in index_of.items()}
        knowns = {s.name for s in specs if s.kind in ("parameter", "input")}
        node = SubElement(structure, "InitialUnknowns")
        for index in sorted(initial_unknowns):
            unknown = SubElement(node, "Unknown", {"index": str(index)})
            if initial is not None:
                name = names[index]
                if name not in initial:
                    raise SpecError(f"INITIAL_DEPENDENCIES has no entry for the initial unknown {name!r}")
                deps = initial[name]
                stray = [d for d in deps if d not in knowns]
                if stray:
                    raise SpecError(f"INITIAL_DEPENDENCIES[{name!r}] names {stray}, which are not "
                                    f"parameters or inputs")
                _declare(unknown, deps, index_of)
    return root


def _declare(unknown: Element, names, index_of: dict) -> None:
    indices = sorted({index_of[n] for n in names})
    unknown.set("dependencies", " ".join(str(i) for i in indices))
    unknown.set("dependenciesKind", " ".join("dependent" for _ in indices))
