"""OSP configurations (OSP-IS, the Open Simulation Platform Interface Specification):
export a scenario as a folder that libcosim (cosim-cli, libcosimpy) runs, and import
one (so that this master runs OspSystemStructure.xml files, at least those it writes).

An exported folder holds:

- ``OspSystemStructure.xml`` (namespace http://opensimulationplatform.com/MSMI/OSPSystemStructure,
  version 0.1): StartTime, EndTime, BaseStepSize, Algorithm ``fixedStep``; one
  Simulator per component (name, source, stepSize; InitialValues = the parameters, the
  steering step and the t0 events); Connections: VariableGroupConnection where typed
  groups of both ends match one to one, VariableConnection otherwise, and a
  ``Functions/LinearTransformation`` with two SignalConnections where units are
  converted or a connection has a gain or an offset (a sum of outputs is refused).
  Elements are written in the order of the OSP-IS 0.1 schema (osp-validator's
  ``OspSystemStructure.xsd``: its Connections is a sequence). ``EndTime`` is not in that
  schema; libcosim's own schema (0.1.1, embedded in libcosim, same version attribute
  "0.1") has it: without it the stop time would be lost.
- each FMU, with ``<modelName>_OspModelDescription.xml`` beside it (OSP-IS model
  description, namespace https://open-simulation-platform.com/OspModelDescription/1.0.1,
  version 1.0, where libcosim looks for it): UnitDefinitions (fmi2Unit) and
  VariableGroups of the OSP-IS types that fit the units (AngularDisplacement,
  AngularVelocity, LinearVelocity, Force, ...), variables that share a stem
  (``current_velocity_north``/``_east``) in one group with axes; Generic groups for
  untyped variables that share a stem.
- ``LogConfig.xml`` (libcosim's file-observer configuration, namespace
  http://opensimulationplatform.com/LogConfig): the logged variables and decimation.

Later events, conditional events, variants, metrics, renamed or unit-converted log
columns and Gauss-Seidel have no OSP form: they are listed as not exported. So is
output_visibility 'after_step' in a multi-rate scenario: libcosim passes a slower
component's outputs on at its communication points only ('communication_point',
measured to 5e-13 deg; ecos shows them right after its step, as 'after_step').
"""
from __future__ import annotations

import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from ..errors import ScenarioError
from ._common import Transformation, read_transformations, refuse_sums
from ._xml import child, children, local, number

SYSTEM_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
MODEL_NS = "https://open-simulation-platform.com/OspModelDescription/1.0.1"
LOG_NS = "http://opensimulationplatform.com/LogConfig"
STRUCTURE_FILE = "OspSystemStructure.xml"
LOG_FILE = "LogConfig.xml"

# OSP-IS typed variable groups (OspModelDescription 1.0.1), in the schema's order (the
# VariableGroups element is an xs:sequence, so the order matters), and the base-unit
# exponents (kg, m, s, A, K, mol, cd, rad) that each stands for. Torque and energy share
# kg m2 s-2: Torque is taken for N.m-like unit names only.
GROUP_ORDER = ("Generic", "Force", "Torque", "Voltage", "Pressure", "LinearVelocity", "AngularVelocity",
               "Current", "VolumeFlowRate", "LinearDisplacement", "AngularDisplacement", "Charge", "Volume",
               "LinearAcceleration", "AngularAcceleration")
QUANTITIES = {
    (1, 1, -2, 0, 0, 0, 0, 0): "Force", (1, 2, -2, 0, 0, 0, 0, 0): "Torque",
    (1, 2, -3, -1, 0, 0, 0, 0): "Voltage", (1, -1, -2, 0, 0, 0, 0, 0): "Pressure",
    (0, 1, -1, 0, 0, 0, 0, 0): "LinearVelocity", (0, 0, -1, 0, 0, 0, 0, 1): "AngularVelocity",
    (0, 0, 0, 1, 0, 0, 0, 0): "Current", (0, 3, -1, 0, 0, 0, 0, 0): "VolumeFlowRate",
    (0, 1, 0, 0, 0, 0, 0, 0): "LinearDisplacement", (0, 0, 0, 0, 0, 0, 0, 1): "AngularDisplacement",
    (0, 0, 1, 1, 0, 0, 0, 0): "Charge", (0, 3, 0, 0, 0, 0, 0, 0): "Volume",
    (0, 1, -2, 0, 0, 0, 0, 0): "LinearAcceleration", (0, 0, -2, 0, 0, 0, 0, 1): "AngularAcceleration",
}
_TORQUE_UNITS = re.compile(r"^(k|M)?N\.?m$")
# name suffixes that give a variable's axis (OSP-IS AxisType x|y|z; north-east-down is x-y-z)
_AXES = {"north": "x", "east": "y", "down": "z", "x": "x", "y": "y", "z": "z"}
_MAX_TYPED = 3  # OSP-IS: a typed group holds at most three variables

ET.register_namespace("", SYSTEM_NS)


def _s(tag: str) -> str:
    return f"{{{SYSTEM_NS}}}{tag}"


def _m(tag: str) -> str:
    return f"{{{MODEL_NS}}}{tag}"


@dataclass
class Group:
    """One OSP-IS variable group of a model: its type (element name), name, variables
    (names in the modelDescription) and their axes (or None)."""
    type: str
    name: str
    variables: list
    axes: list = field(default_factory=list)
    causality: str = ""
    unit: Optional[str] = None


def quantity(var, definitions: dict) -> Optional[str]:
    """The OSP-IS group type for a Real variable's unit, or None."""
    from ..core import units
    if var.type != "Real" or not var.unit:
        return None
    resolved = units.resolve(var.unit, definitions)
    if resolved is None or resolved.exponents is None:
        return None
    kind = QUANTITIES.get(tuple(resolved.exponents))
    if kind == "Torque" and not _TORQUE_UNITS.match(var.unit):
        return None  # J, W.s, ...: same base units as a torque, another quantity
    return kind


def _stem(name: str) -> tuple[str, Optional[str]]:
    head, sep, tail = name.rpartition("_")
    if sep and head and tail.lower() in _AXES:
        return head, _AXES[tail.lower()]
    return name, None


def groups(interface) -> list[Group]:
    """The variable groups of one model: inputs and outputs with an OSP-IS quantity, those
    that share a stem, causality and unit together (up to three, with axes), the others
    alone; untyped inputs/outputs that share a stem form a Generic group."""
    buckets: dict = {}
    for var in interface.variables.values():
        if var.causality not in ("input", "output"):
            continue
        kind = quantity(var, interface.units)
        stem, axis = _stem(var.name)
        key = (kind or "Generic", var.causality, var.unit if kind else None, stem)
        buckets.setdefault(key, []).append((var.name, axis))
    result, names = [], set(interface.variables)
    taken: set = set()

    def unique(name: str) -> str:
        candidate, i = name, 2
        while candidate in taken:
            candidate, i = f"{name}_{i}", i + 1
        taken.add(candidate)
        return candidate
    for (kind, causality, unit, stem), members in buckets.items():
        axes = [a for _, a in members]
        together = len(members) >= 2 and len(set(axes)) == len(axes) and None not in axes
        if kind == "Generic":
            if together:
                result.append(Group(kind, unique(stem), [n for n, _ in members], [None] * len(members),
                                    causality))
            continue
        if together and len(members) <= _MAX_TYPED:
            result.append(Group(kind, unique(stem if stem not in names else f"{stem}_group"),
                                [n for n, _ in members], axes, causality, unit))
        else:
            for name, _ in members:
                result.append(Group(kind, unique(name), [name], [None], causality, unit))
    result.sort(key=lambda g: (GROUP_ORDER.index(g.type), g.name))
    return result


def _model_description_xml(interface, model_groups: list[Group]) -> str:
    from ..core import model_description, units
    root = ET.Element("OspModelDescription", {"xmlns": MODEL_NS, "version": "1.0"})
    used = sorted({g.unit for g in model_groups if g.unit})
    if used:
        definitions = ET.SubElement(root, "UnitDefinitions")
        for name in used:
            resolved = units.resolve(name, interface.units)
            unit = ET.SubElement(definitions, "Unit", {"name": name})
            attributes = {b: str(e) for b, e in zip(model_description.BASE_UNITS, resolved.exponents) if e}
            if resolved.factor != 1.0:
                attributes["factor"] = repr(resolved.factor)
            if resolved.offset != 0.0:
                attributes["offset"] = repr(resolved.offset)
            ET.SubElement(unit, "BaseUnit", attributes)
    container = ET.SubElement(root, "VariableGroups")
    for g in model_groups:
        element = ET.SubElement(container, g.type, {"name": g.name})
        for name, axis in zip(g.variables, g.axes):
            attributes = {"ref": name}
            if g.unit:
                attributes["unit"] = g.unit
            if axis:
                attributes["axis"] = axis
            ET.SubElement(element, "Variable", attributes)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def not_exported(scenario, sys) -> list[str]:
    """What the OSP configuration cannot hold, each naming the scenario item at fault (the
    items SSP cannot hold either are worded by cosim.interop.ssp.not_exported)."""
    from .ssp import not_exported as not_in_either
    skipped = not_in_either(scenario, "OSP-IS")
    slow = [f"{n} ({m * scenario.step:g} s)" for n, m in sys.multiples.items() if m > 1]
    if slow and scenario.output_visibility != "communication_point":
        skipped.append(f"output_visibility {scenario.output_visibility!r} for {', '.join(slow)}: libcosim "
                       f"passes a slower component's outputs on at its communication points only (measured: "
                       f"as output_visibility 'communication_point'; ecos differs); set that to match")
    for column, dotted, unit in scenario.logging.columns():
        if column != dotted or unit is not None:
            skipped.append(f"logging column {column!r} ({dotted}{' in ' + unit if unit else ''}): LogConfig "
                           f"logs variables under their own names and units; {dotted} is logged instead")
    if scenario.metrics:
        skipped.append(f"metrics ({', '.join(scenario.metrics)})")
    return skipped


def _copy_fmus(sys, folder: Path) -> dict:
    """Copy each distinct FMU into ``folder`` (a subfolder named after the component when
    another FMU has the same file name or modelName: cosim.interop.ssp.fmu_places); component ->
    path in the folder. An FMU already there (``folder`` is its own folder) is not copied."""
    from .ssp import fmu_places
    where = {}
    for component, (source, place) in fmu_places(sys, lambda c, file_name: f"{c}/{file_name}",
                                                 model_names=True).items():
        destination = folder / place
        destination.parent.mkdir(parents=True, exist_ok=True)
        if not (destination.exists() and destination.samefile(source)):
            shutil.copyfile(source, destination)
        where[component] = destination
    return where


def export(scenario, fmus_folder, folder) -> tuple[Path, list[str]]:
    """Write the OSP configuration of ``scenario`` into ``folder``; return the path of its
    OspSystemStructure.xml and the list of what could not be exported. Raises
    ScenarioError (naming the component and variable) for values OSP-IS cannot hold."""
    from ..core import system as system_mod

    # shared with SSP: one spelling of typed values (xs:double, xs:boolean), the t0 values
    from .ssp import initial_values, t0_settings, value_text
    sys = system_mod.build(scenario, fmus_folder)
    refuse_sums(scenario, sys, "this OSP-IS export", "writes LinearTransformation functions only, not the Sum "
                                                    "function (run it with this master)")
    skipped = not_exported(scenario, sys)
    for s in t0_settings(sys):
        var = s.target.variable
        if var.type not in ("Real", "Integer", "Boolean", "String"):
            raise ScenarioError(f"{scenario.source or scenario.name}: {s.target.label} is {var.type}: an OSP-IS "
                                f"InitialValue is Real, Integer, Boolean or String")
    settings = initial_values(sys)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fmu_at = _copy_fmus(sys, folder)
    model_groups = {}
    for component in sys.order:
        interface = sys.interfaces[component]
        model_groups[component] = {g.name: g for g in groups(interface)}
        target = fmu_at[component].parent / f"{interface.model_name}_OspModelDescription.xml"
        target.write_text(_model_description_xml(interface, list(model_groups[component].values())))

    root = ET.Element(_s("OspSystemStructure"), {"version": "0.1"})
    ET.SubElement(root, _s("StartTime")).text = repr(float(scenario.start_time))
    ET.SubElement(root, _s("EndTime")).text = repr(float(scenario.stop_time))
    ET.SubElement(root, _s("BaseStepSize")).text = repr(float(scenario.step))
    ET.SubElement(root, _s("Algorithm")).text = "fixedStep"
    simulators = ET.SubElement(root, _s("Simulators"))
    for component in sys.order:
        attributes = {"name": component, "source": fmu_at[component].relative_to(folder).as_posix()}
        if sys.multiples[component] != 1 or scenario.components[component].step is not None:
            attributes["stepSize"] = repr(sys.multiples[component] * scenario.step)
        simulator = ET.SubElement(simulators, _s("Simulator"), attributes)
        if component in settings:
            values = ET.SubElement(simulator, _s("InitialValues"))
            for name, (vtype, value) in settings[component].items():
                initial = ET.SubElement(values, _s("InitialValue"), {"variable": name})
                ET.SubElement(initial, _s(vtype), {"value": value_text(vtype, value)})

    grouped, plain, transformed = _connections(sys, model_groups)
    if transformed:
        functions = ET.SubElement(root, _s("Functions"))
        for name, link in transformed:
            ET.SubElement(functions, _s("LinearTransformation"), {
                "name": name, "factor": repr(link.convert.factor), "offset": repr(link.convert.offset)})
    connections = ET.SubElement(root, _s("Connections"))
    for link in plain:  # OSP-IS 0.1: VariableConnection*, SignalConnection*, VariableGroupConnection*
        connection = ET.SubElement(connections, _s("VariableConnection"))
        for end in (link.source, link.target):
            ET.SubElement(connection, _s("Variable"), {"simulator": end.component, "name": end.variable.name})
    for name, link in transformed:
        into = ET.SubElement(connections, _s("SignalConnection"))
        ET.SubElement(into, _s("Variable"), {"simulator": link.source.component, "name": link.source.variable.name})
        ET.SubElement(into, _s("Signal"), {"function": name, "name": "in"})
        out = ET.SubElement(connections, _s("SignalConnection"))
        ET.SubElement(out, _s("Signal"), {"function": name, "name": "out"})
        ET.SubElement(out, _s("Variable"), {"simulator": link.target.component, "name": link.target.variable.name})
    for (a, ga), (b, gb) in grouped:
        connection = ET.SubElement(connections, _s("VariableGroupConnection"))
        ET.SubElement(connection, _s("VariableGroup"), {"simulator": a, "name": ga})
        ET.SubElement(connection, _s("VariableGroup"), {"simulator": b, "name": gb})
    ET.indent(root)
    comment = f"<!-- scenario {scenario.name!r}: {scenario.description} (exported by cosim.interop.osp) -->\n"
    text = ET.tostring(root, encoding="unicode", xml_declaration=True)
    declaration, _, body = text.partition("\n")
    structure = folder / STRUCTURE_FILE
    structure.write_text(f"{declaration}\n{comment}{body}\n")
    (folder / LOG_FILE).write_text(_log_config(scenario))
    return structure, skipped


def _connections(sys, model_groups: dict):
    """Split the links into group connections (both ends typed groups of the same type and
    size, linked member by member without conversion), plain ones and converted ones."""
    remaining = list(sys.links)
    by_ends = {(l.source.component, l.source.variable.name): l for l in remaining}
    grouped = []
    for a in sys.order:
        for ga in model_groups[a].values():
            if ga.causality != "output" or len(ga.variables) < 2:
                continue
            links = [by_ends.get((a, v)) for v in ga.variables]
            if None in links or any(not l.convert.identity for l in links):
                continue
            b = links[0].target.component
            if any(l.target.component != b for l in links):
                continue
            targets = [l.target.variable.name for l in links]
            match = next((gb for gb in model_groups[b].values()
                          if gb.type == ga.type and gb.causality == "input" and gb.variables == targets), None)
            if match is not None:
                grouped.append(((a, ga.name), (b, match.name)))
                for l in links:
                    remaining.remove(l)
    plain = [l for l in remaining if l.convert.identity]
    transformed, names = [], set()
    for l in remaining:
        if not l.convert.identity:
            name = re.sub(r"[^A-Za-z0-9_]", "_", f"to_{l.target.component}_{l.target.variable.name}")
            while name in names or name in sys.interfaces:
                name += "_"
            names.add(name)
            transformed.append((name, l))
    return grouped, plain, transformed


def _log_config(scenario) -> str:
    root = ET.Element("simulators", {"xmlns": LOG_NS, "timeStampedFileNames": "false"})
    per_component: dict = {}
    for _, dotted, _ in scenario.logging.columns():
        component, _, variable = dotted.partition(".")
        per_component.setdefault(component, []).append(variable)
    for component, variables in per_component.items():
        simulator = ET.SubElement(root, "simulator", {"name": component,
                                                      "decimationFactor": str(scenario.logging.decimation)})
        for variable in variables:
            ET.SubElement(simulator, "variable", {"name": variable})
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


# ----------------------------------------------------------------------------- import





def _source_path(source: str, base: Path, where: str) -> Path:
    parsed = urlparse(source)
    if parsed.scheme in ("", "file") or (len(parsed.scheme) == 1 and source[1] == ":"):
        text = unquote(parsed.path) if parsed.scheme == "file" else source
        path = Path(text)
        return path if path.is_absolute() else (base / path).resolve()
    raise ScenarioError(f"{where}: source {source!r}: only local FMU files can run here (not {parsed.scheme}://)")


def _read_groups(path: Path) -> dict:
    """name -> (variables, nested group names) for every group of an OspModelDescription,
    nested ones included (libcosim resolves a name at any depth)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise ScenarioError(f"{path}: not XML: {error}") from None
    found: dict = {}

    def visit(element):
        name = element.get("name")
        variables = [v.get("ref") for v in children(element, "Variable")]
        nested = [c for c in element if isinstance(c.tag, str) and local(c.tag) != "Variable"]
        if not name or None in variables or any(not c.get("name") for c in nested):
            raise ScenarioError(f"{path}: VariableGroups/{local(element.tag)} {name!r}: a group or variable without "
                         f"{'a name' if not name or any(not c.get('name') for c in nested) else 'a ref'}")
        found.setdefault(name, (variables, [c.get("name") for c in nested]))
        for c in nested:
            visit(c)
    container = child(root, "VariableGroups")
    for element in (container if container is not None else []):
        visit(element)
    return found


def _expand(a: str, ga: str, b: str, gb: str, emds: dict, where: str, depth: int = 0) -> list:
    """Pairs of variable names of a VariableGroupConnection, as libcosim pairs them
    (nested groups by position, then variables by position)."""
    if depth > 50:
        raise ScenarioError(f"{where}: groups {a}:{ga} and {b}:{gb} nest more than 50 deep (a group inside itself?)")
    for simulator, name in ((a, ga), (b, gb)):
        if simulator not in emds:
            raise ScenarioError(f"{where}: simulator {simulator!r} has no OspModelDescription "
                                f"(<modelName>_OspModelDescription.xml beside its FMU or the configuration)")
        if name not in emds[simulator]:
            raise ScenarioError(f"{where}: simulator {simulator!r} has no variable group {name!r} "
                                f"(groups: {', '.join(sorted(emds[simulator])) or 'none'})")
    va, na = emds[a][ga]
    vb, nb = emds[b][gb]
    if len(va) != len(vb) or len(na) != len(nb):
        raise ScenarioError(f"{where}: groups {a}:{ga} ({len(va)} variables, {len(na)} groups) and {b}:{gb} "
                            f"({len(vb)} variables, {len(nb)} groups) differ in size")
    pairs = []
    for x, y in zip(na, nb):
        pairs += _expand(a, x, b, y, emds, where, depth + 1)
    return pairs + [((a, x), (b, y)) for x, y in zip(va, vb)]


def load(path, stop_time: Optional[float] = None, step: Optional[float] = None):
    """A Scenario from an OspSystemStructure.xml (or a folder holding one) of FMI 2.0
    co-simulation FMUs.

    Supported (OSP-IS 0.1, with libcosim's reading): StartTime, EndTime (or ``stop_time``),
    BaseStepSize (or ``step``; libcosim's default 0.1 s if absent), Algorithm fixedStep, Simulators
    with local sources and stepSize, InitialValues, VariableConnection (directed by the
    variables' causalities; their ``causality`` and ``powerBond`` attributes are not
    needed), VariableGroupConnection (groups from the OspModelDescriptions, 1.0.0 or 1.0.1,
    named after the modelName (libcosim) or the FMU file (osp-validator, ospx), beside the
    FMUs or the configuration, nested groups included), LinearTransformation
    functions (applied alone, as libcosim does: one equal to the conversion the master
    derives from the units is that conversion, any other becomes the connection's gain and
    offset, as this module exports them). Refused, naming the element: Sum and VectorSum
    functions, SignalGroupConnection, the ecco algorithm, the pre-OSP-IS MSMI format
    (no version, VariableConnections/ScalarConnection). Logged: LogConfig.xml's
    variables if the folder has one, else every output; its ``decimationFactor`` (per
    simulator in libcosim; one for the whole result here) becomes logging.decimation: the
    simulators' common factor, or the smallest where they differ (absent: 1). Malformed
    elements (a missing child, value or attribute, a connection without two ends) are
    refused as ScenarioError naming the file and the element. Multi-rate semantics are
    libcosim's: a slower simulator's outputs are passed on at its communication points
    (output_visibility 'communication_point'; libcosim's fixed_step_algorithm transfers a
    connection when the step counter is a multiple of both ends' decimation factors)."""
    from ..core import model_description
    from ..core import system as system_mod
    from ..core.scenario import from_dict
    path = Path(path)
    structure = path / STRUCTURE_FILE if path.is_dir() else path
    where = str(structure)
    if not structure.is_file():
        raise ScenarioError(f"{where}: no such OSP configuration")
    try:
        root = ET.parse(structure).getroot()
    except ET.ParseError as error:
        raise ScenarioError(f"{where}: not XML: {error}") from None
    if root.tag != _s("OspSystemStructure"):
        raise ScenarioError(f"{where}: the root is {root.tag!r}, not OspSystemStructure in namespace {SYSTEM_NS}")
    if root.get("version") != "0.1":
        legacy = " (VariableConnections/ScalarConnection: the pre-OSP-IS MSMI draft, which libcosim no longer " \
                 "reads either)" if child(root, "VariableConnections") is not None else ""
        raise ScenarioError(f"{where}: OspSystemStructure version {root.get('version')!r}{legacy}; OSP-IS 0.1 is read")
    base = structure.parent.resolve()
    algorithm = (child(root, "Algorithm").text or "").strip() if child(root, "Algorithm") is not None else "fixedStep"
    if algorithm != "fixedStep":
        raise ScenarioError(f"{where}: Algorithm {algorithm!r}: this master runs fixedStep only")
    start = number(child(root, "StartTime").text, f"{where}: StartTime") if child(root, "StartTime") is not None else 0.0
    end = child(root, "EndTime")
    if stop_time is None:
        if end is None:
            raise ScenarioError(f"{where}: no EndTime (OSP-IS 0.1 has none; libcosim's 0.1.1 schema does): "
                                f"give the stop time")
        stop_time = number(end.text, f"{where}: EndTime")
    if step is None:
        step = number(child(root, "BaseStepSize").text, f"{where}: BaseStepSize") \
            if child(root, "BaseStepSize") is not None else 0.1
    # named as the scenario it was exported from (export's comment), so that `nfad run` finds
    # that scenario's metrics whatever the folder is called; else after the folder
    exported = re.search(r"<!-- scenario '([A-Za-z0-9_.-]{1,100})': .*\(exported by cosim\.interop\.osp\) -->",
                         structure.read_text(errors="replace")[:4096])
    name = exported.group(1) if exported else \
        re.sub(r"[^A-Za-z0-9_.-]", "_", base.name.removesuffix("_osp"))[:100] or "osp"
    data = {"name": name if name not in (".", "..") else "osp", "start_time": start, "stop_time": stop_time,
            "step": step, "output_visibility": "communication_point",  # libcosim's multi-rate semantics
            "components": {}, "connections": [],
            "logging": {"variables": []}}
    interfaces, emds, order = {}, {}, []
    simulators = child(root, "Simulators")
    for i, simulator in enumerate(children(simulators, "Simulator") if simulators is not None else []):
        component = simulator.get("name")
        at = f"{where}: Simulator {component!r}" if component else f"{where}: Simulators[{i}]"
        if not component:
            raise ScenarioError(f"{at}: has no name")
        if component in interfaces:
            raise ScenarioError(f"{at}: a second Simulator of that name")
        if not simulator.get("source"):
            raise ScenarioError(f"{at}: has no source (the FMU)")
        fmu = _source_path(simulator.get("source"), base, at)
        try:
            interface = model_description.read(fmu)
        except model_description.FmuError as error:
            raise ScenarioError(f"{at}: {error}") from None
        interfaces[component] = interface
        order.append(component)
        entry = {"fmu": str(fmu), "parameters": {}}
        if simulator.get("stepSize") is not None:
            entry["step"] = number(simulator.get("stepSize"), f"{at}: stepSize")
        values = child(simulator, "InitialValues")
        for k, initial in enumerate(children(values, "InitialValue") if values is not None else []):
            variable_name = initial.get("variable")
            here = f"{at}: InitialValue {variable_name!r}" if variable_name else f"{at}: InitialValues[{k}]"
            if not variable_name:
                raise ScenarioError(f"{here}: has no variable attribute")
            typed = [c for c in initial if isinstance(c.tag, str)]
            if len(typed) != 1:
                raise ScenarioError(f"{here}: needs one Real, Integer, Boolean or String element, has {len(typed)}")
            kind, text = local(typed[0].tag), typed[0].get("value")
            if text is None:
                raise ScenarioError(f"{here}: {kind} has no value attribute")
            try:
                value = {"Real": float, "Integer": int, "Boolean": lambda v: {"true": True, "1": True, "false": False,
                                                                              "0": False}[v.strip()],
                         "String": str}[kind](text)
            except (KeyError, ValueError, TypeError, AttributeError):
                raise ScenarioError(f"{here}: {kind} {text!r} is not a Real, Integer, Boolean or String value") from None
            entry["parameters"][variable_name] = value
        data["components"][component] = entry
        # libcosim: <modelName>_OspModelDescription.xml beside the configuration; osp-validator
        # and ospx: <FMU file name>_OspModelDescription.xml beside the FMU or the configuration
        for folder in (fmu.parent, base):
            for stem in dict.fromkeys((interface.model_name, fmu.stem)):
                candidate = folder / f"{stem}_OspModelDescription.xml"
                if component not in emds and candidate.is_file():
                    emds[component] = _read_groups(candidate)
    data["order"] = order

    def variable(simulator: str, name: str, at: str):
        if not simulator or not name:
            raise ScenarioError(f"{at}: an end without {'a simulator' if not simulator else 'a name'} attribute")
        if simulator not in interfaces:
            raise ScenarioError(f"{at}: no simulator {simulator!r} (simulators: {', '.join(order)})")
        try:
            return interfaces[simulator].variable(name, simulator)
        except KeyError as error:
            raise ScenarioError(f"{at}: {error.args[0]}") from None

    def connect(a, b, at: str):
        va, vb = variable(*a, at), variable(*b, at)
        source, target = (a, b) if va.causality in ("output", "calculatedParameter") else (b, a)
        entry = {"from": ".".join(source), "to": ".".join(target)}
        if va.type == "Real" and bool(va.unit) != bool(vb.unit):
            entry["assume_unit"] = va.unit or vb.unit  # libcosim copies the value as it is
        data["connections"].append(entry)

    connections = child(root, "Connections")
    connections = list(connections) if connections is not None else []
    for i, element in enumerate(connections):
        kind, at = local(element.tag), f"{where}: Connections[{i}] ({local(element.tag)})"
        end_tag = {"VariableConnection": "Variable", "VariableGroupConnection": "VariableGroup"}.get(kind)
        ends = [(e.get("simulator"), e.get("name")) for e in children(element, end_tag)] if end_tag else []
        if end_tag and len(ends) != 2:
            raise ScenarioError(f"{at}: needs two {end_tag} ends, has {len(ends)}")
        for simulator, name in ends:
            if not simulator or not name:
                raise ScenarioError(f"{at}: a {end_tag} without {'a simulator' if not simulator else 'a name'} attribute")
        if kind == "VariableConnection":
            connect(ends[0], ends[1], at)
        elif kind == "VariableGroupConnection":
            (a, ga), (b, gb) = ends
            for x, y in _expand(a, ga, b, gb, emds, at):
                connect(x, y, at)
        elif kind == "SignalGroupConnection":
            raise ScenarioError(f"{at}: signal groups (VectorSum functions) are not supported by this master")
        elif kind == "SignalConnection":
            signals, variables = children(element, "Signal"), children(element, "Variable")
            if len(signals) != 1 or len(variables) != 1:
                raise ScenarioError(f"{at}: needs one Signal and one Variable, has {len(signals)} and {len(variables)}")
            for end, keys in ((signals[0], ("function", "name")), (variables[0], ("simulator", "name"))):
                missing = [k for k in keys if not end.get(k)]
                if missing:
                    raise ScenarioError(f"{at}: a {local(end.tag)} without a {missing[0]} attribute")
    transforms = []
    functions = child(root, "Functions")
    for function in (functions if functions is not None else []):
        kind, fname = local(function.tag), function.get("name")
        at = f"{where}: Functions/{kind} {fname!r}"
        if kind != "LinearTransformation":
            raise ScenarioError(f"{at}: only LinearTransformation functions are supported by this master")
        if not fname:
            raise ScenarioError(f"{at}: has no name")
        signal_ends = {}
        for element in connections:
            if local(element.tag) != "SignalConnection":
                continue
            signal, var = child(element, "Signal"), child(element, "Variable")
            if signal is not None and var is not None and signal.get("function") == fname:
                signal_ends[signal.get("name")] = (var.get("simulator"), var.get("name"))
        if set(signal_ends) != {"in", "out"}:
            raise ScenarioError(f"{at}: needs a SignalConnection to 'in' and one from 'out' "
                                f"(found {sorted(signal_ends)})")
        variable(*signal_ends["in"], at), variable(*signal_ends["out"], at)
        source, target = ".".join(signal_ends["in"]), ".".join(signal_ends["out"])
        data["connections"].append({"from": source, "to": target})
        transforms.append(Transformation(len(data["connections"]) - 1, source, target,  # libcosim: alone
                                         number(function.get("factor", "1"), f"{at}: factor"),
                                         number(function.get("offset", "0"), f"{at}: offset"), at))
    named = {f.get("name") for f in (functions if functions is not None else [])}
    for i, element in enumerate(connections):
        signal = child(element, "Signal") if local(element.tag) == "SignalConnection" else None
        if signal is not None and signal.get("function") not in named:
            raise ScenarioError(f"{where}: Connections[{i}] (SignalConnection): no function {signal.get('function')!r} "
                         f"(Functions: {', '.join(sorted(n for n in named if n)) or 'none'})")
    data["logging"]["variables"], data["logging"]["decimation"] = _logged(base, interfaces, order)
    # a function that is not the unit conversion: the connection's gain and offset
    derived = read_transformations(data, transforms, lambda d: system_mod.build(from_dict(d, where)))
    for t in transforms:
        if (t.source, t.target) not in derived:  # also a plain connection: the master keeps one link per input
            raise ScenarioError(f"{t.at}: {t.source} -> {t.target} is connected twice (also without the function)")
    scenario = from_dict(data, where)
    functional = {(t.source, t.target) for t in transforms}
    for (source, target), convert in derived.items():
        if (source, target) not in functional and not convert.identity:
            raise ScenarioError(f"{where}: connection {source} -> {target} joins different units without a "
                                f"LinearTransformation: libcosim copies the value unconverted, this master would "
                                f"convert it (factor {convert.factor:g}, offset {convert.offset:g}); refused")
    return scenario


def _logged(base: Path, interfaces: dict, order: list) -> tuple[list, int]:
    """The logged variables and the decimation of LogConfig.xml (the simulators' common
    decimationFactor, else the smallest; 1 where absent); every output, 1 without one."""
    log = base / LOG_FILE
    if log.is_file():
        try:
            root = ET.parse(log).getroot()
        except ET.ParseError as error:
            raise ScenarioError(f"{log}: not XML: {error}") from None
        names, factors = [], []
        for i, simulator in enumerate(children(root, "simulator")):
            name = simulator.get("name")
            at = f"{log}: simulator {name!r}" if name else f"{log}: simulator[{i}]"
            if not name:
                raise ScenarioError(f"{at}: has no name")
            text = simulator.get("decimationFactor", "1")
            try:
                factor = int(text)
            except ValueError:
                factor = 0
            if factor < 1:
                raise ScenarioError(f"{at}: decimationFactor {text!r} is not a whole number >= 1")
            factors.append(factor)
            for k, var in enumerate(children(simulator, "variable")):
                if not var.get("name"):
                    raise ScenarioError(f"{at}: variable[{k}] has no name")
                names.append(f"{name}.{var.get('name')}")
        if names:
            return names, min(factors)
    return [f"{c}.{v.name}" for c in order for v in interfaces[c].variables.values() if v.causality == "output"], 1
