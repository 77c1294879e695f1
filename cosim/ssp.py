"""SSP 1.0 archives: export a scenario (so that other engines run it), import one (so
that this master runs SSPs, at least those it writes).

An exported archive holds ``SystemStructure.ssd``, the FMUs under ``resources/``, one
parameter set per component (``resources/<component>.ssv``, all named ``initial``:
the parameters, the steering step and the t0 events), connections with a
``ssc:LinearTransformation`` where units are converted, and the OSP annotations
``FixedStepAlgorithm`` (base step) and ``StepSizeHint`` (each component's step), so
that multi-rate survives (when a slower component's outputs become visible is the
engine's choice: docs/engines.md). Events after t0, logging and metrics have no SSP form and
are not exported (the export says so).
"""
from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from . import system as system_mod
from .scenario import Scenario, ScenarioError, from_dict

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "https://opensimulationplatform.com/SSP/OSPAnnotations"}
OSP = "com.opensimulationplatform"
PARAMETER_SET = "initial"
_TYPE_TAG = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String"}

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _value_text(vtype: str, value) -> str:
    if vtype == "Boolean":
        return "true" if value else "false"
    if vtype == "Real":
        return repr(float(value))
    return str(value)


def export(scenario: Scenario, fmus_folder, archive: Path) -> tuple[Path, list[str]]:
    """Write ``archive`` (.ssp); return it and the list of what could not be exported."""
    sys = system_mod.build(scenario, fmus_folder)
    skipped = []
    if any(tick > 0 for tick, _ in sys.events):
        skipped.append("events after t0 (SSP has no time events)")
    if sys.triggers:
        skipped.append("conditional events")
    if scenario.variants:
        skipped.append("variants (export one case with Scenario.with_variant)")
    if scenario.algorithm != "jacobi":
        skipped.append(f"algorithm {scenario.algorithm!r} (OSP FixedStepAlgorithm is Jacobi-like)")
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": scenario.name})
    system = ET.SubElement(root, _q("ssd", "System"), {"name": scenario.name,
                                                       "description": scenario.description})
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    settings: dict = {}
    for s in list(sys.parameters) + ([sys.steering] if sys.steering else []) + \
            [x for tick, group in sys.events if tick == 0 for x in group]:
        settings.setdefault(s.target.component, {})[s.target.variable.name] = (s.target.variable.type, s.value)
    files = {}
    for name in sys.order:
        interface = sys.interfaces[name]
        source = f"resources/{interface.path.name}"
        files[source] = interface.path
        component = ET.SubElement(elements, _q("ssd", "Component"),
                                  {"name": name, "source": source, "type": "application/x-fmu-sharedlibrary"})
        connectors = ET.SubElement(component, _q("ssd", "Connectors"))
        used = {l.source.variable.name for l in sys.links if l.source.component == name} | \
               {l.target.variable.name for l in sys.links if l.target.component == name}
        for var in interface.variables.values():
            if var.name in used or var.causality in ("input", "output"):
                kind = {"calculatedParameter": "calculatedParameter"}.get(var.causality, var.causality)
                if kind not in ("input", "output", "parameter", "calculatedParameter"):
                    continue
                connector = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": var.name, "kind": kind})
                attributes = {"unit": var.unit} if var.unit and var.type == "Real" else {}
                ET.SubElement(connector, _q("ssc", _TYPE_TAG.get(var.type, "Real")), attributes)
        if name in settings:
            ssv = f"resources/{name}.ssv"
            files[ssv] = _parameter_set(settings[name])
            bindings = ET.SubElement(component, _q("ssd", "ParameterBindings"))
            ET.SubElement(bindings, _q("ssd", "ParameterBinding"), {"source": ssv})
        annotations = ET.SubElement(component, _q("ssd", "Annotations"))
        annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": OSP})
        ET.SubElement(annotation, _q("osp", "StepSizeHint"),
                      {"value": repr(sys.multiples[name] * scenario.step)})
    connections = ET.SubElement(system, _q("ssd", "Connections"))
    for link in sys.links:
        connection = ET.SubElement(connections, _q("ssd", "Connection"), {
            "startElement": link.source.component, "startConnector": link.source.variable.name,
            "endElement": link.target.component, "endConnector": link.target.variable.name})
        if not link.convert.identity:
            ET.SubElement(connection, _q("ssc", "LinearTransformation"),
                          {"factor": repr(link.convert.factor), "offset": repr(link.convert.offset)})
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"),
                               {"startTime": repr(scenario.start_time), "stopTime": repr(scenario.stop_time)})
    annotations = ET.SubElement(experiment, _q("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": OSP})
    algorithm = ET.SubElement(annotation, _q("osp", "Algorithm"))
    ET.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(scenario.step)})
    archive = Path(archive)
    archive.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="unicode", xml_declaration=True))
        for arcname, content in files.items():
            if isinstance(content, Path):
                z.write(content, arcname)
            else:
                z.writestr(arcname, content)
    return archive, skipped


def _parameter_set(values: dict) -> str:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
    parameters = ET.SubElement(root, _q("ssv", "Parameters"))
    for name, (vtype, value) in values.items():
        parameter = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": name})
        ET.SubElement(parameter, _q("ssv", vtype), {"value": _value_text(vtype, value)})
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


def _number(text: str):
    return float(text)


def load(archive, work_dir=None, output_visibility: str = "communication_point") -> Scenario:
    """A Scenario from an SSP 1.0 archive (or folder) of FMI 2.0 co-simulation FMUs.

    Supported: components with FMU sources, connections (a LinearTransformation must
    match the unit conversion that the master derives from the connectors' units),
    parameter bindings (.ssv files or inline values, ssv Real/Integer/Boolean/String),
    OSP FixedStepAlgorithm and StepSizeHint. Every output is logged. SSP does not say
    when a slower component's outputs become visible; engines differ (libcosim: at its
    communication points, like this master's default; ecos: as soon as it has
    stepped): ``output_visibility`` chooses (docs/engines.md)."""
    archive = Path(archive)
    where = str(archive)
    if not archive.exists():
        raise ScenarioError(f"{where}: no such SSP archive")
    folder = Path(work_dir or tempfile.mkdtemp(prefix="cosim_ssp_"))
    if archive.is_dir():
        shutil.copytree(archive, folder, dirs_exist_ok=True)
    else:
        try:
            with zipfile.ZipFile(archive) as z:
                for member in z.namelist():
                    target = (folder / member).resolve()
                    if not str(target).startswith(str(folder.resolve())):
                        raise ScenarioError(f"{where}: entry {member!r} would be written outside the folder")
                z.extractall(folder)
        except zipfile.BadZipFile as error:
            raise ScenarioError(f"{where}: not an SSP archive: {error}") from None
    ssd = folder / "SystemStructure.ssd"
    if not ssd.is_file():
        raise ScenarioError(f"{where}: has no SystemStructure.ssd")
    try:
        root = ET.parse(ssd).getroot()
    except ET.ParseError as error:
        raise ScenarioError(f"{where}: SystemStructure.ssd is not XML: {error}") from None
    if root.tag != _q("ssd", "SystemStructureDescription") or root.get("version") != "1.0":
        raise ScenarioError(f"{where}: not an SSP 1.0 SystemStructureDescription")
    system = root.find("ssd:System", NS)
    experiment = root.find("ssd:DefaultExperiment", NS)
    base = experiment.find(".//osp:FixedStepAlgorithm", NS) if experiment is not None else None
    if base is None:
        raise ScenarioError(f"{where}: DefaultExperiment has no OSP FixedStepAlgorithm (base step)")
    step = _number(base.get("baseStepSize"))
    data = {"name": root.get("name") or archive.stem, "description": system.get("description", ""),
            "output_visibility": output_visibility,
            "start_time": _number(experiment.get("startTime", "0")),
            "stop_time": _number(experiment.get("stopTime")), "step": step, "components": {},
            "connections": [], "logging": {"variables": []}}
    order = []
    for component in system.find("ssd:Elements", NS).findall("ssd:Component", NS):
        name = component.get("name")
        order.append(name)
        entry = {"fmu": str((folder / component.get("source")).resolve()), "parameters": {}}
        hint = component.find(".//osp:StepSizeHint", NS)
        if hint is not None:
            entry["step"] = _number(hint.get("value"))
        for binding in component.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            inline = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            pset = inline if inline is not None else ET.parse(folder / binding.get("source")).getroot()
            for parameter in pset.findall("ssv:Parameters/ssv:Parameter", NS):
                typed = list(parameter)[0]
                tag = typed.tag.split("}")[1]
                text = typed.get("value")
                value = {"Real": float, "Integer": int, "Boolean": lambda v: v == "true",
                         "String": str}[tag](text)
                entry["parameters"][parameter.get("name")] = value
        for connector in component.findall("ssd:Connectors/ssd:Connector", NS):
            if connector.get("kind") == "output":
                data["logging"]["variables"].append(f"{name}.{connector.get('name')}")
        data["components"][name] = entry
    data["order"] = order
    transforms = []
    for connection in system.findall("ssd:Connections/ssd:Connection", NS):
        source = f"{connection.get('startElement')}.{connection.get('startConnector')}"
        target = f"{connection.get('endElement')}.{connection.get('endConnector')}"
        data["connections"].append({"from": source, "to": target})
        transform = connection.find("ssc:LinearTransformation", NS)
        if transform is not None:
            transforms.append((source, target, float(transform.get("factor", 1)), float(transform.get("offset", 0))))
    scenario = from_dict(data, where)
    built = system_mod.build(scenario)  # the master's own unit conversions
    derived = {(f"{l.source.component}.{l.source.variable.name}", f"{l.target.component}.{l.target.variable.name}"):
               l.convert for l in built.links}
    for source, target, factor, offset in transforms:
        convert = derived[source, target]
        if abs(convert.factor - factor) > 1e-12 * abs(factor) or abs(convert.offset - offset) > 1e-12:
            raise ScenarioError(f"{where}: connection {source} -> {target}: LinearTransformation factor {factor} "
                                f"offset {offset} differs from the connectors' unit conversion "
                                f"({convert.factor}, {convert.offset}); this master converts by units only")
    return scenario
