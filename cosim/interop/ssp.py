"""SSP 1.0 archives: export a scenario (so that other engines run it), import one (so
that this master runs SSPs: those it writes and those other tools write, see ``load``).

An exported archive holds ``SystemStructure.ssd``, the FMUs under ``resources/``, one
parameter set per component (``resources/<component>.ssv``, all named ``initial``:
the parameters, the steering step and the t0 events), connections with a
``ssc:LinearTransformation`` where units are converted or a connection has a gain or an
offset (factor and offset of the whole: gain * unit conversion + offset; with
``suppressUnitConversion="true"``: SSP 1.0 applies a transformation on top of the
automatic unit conversion otherwise, so a unit-converting importer such as OMSimulator
would convert twice; libcosim and ecos apply the transformation alone), ``ssd:Units``
for the connectors' units (from the FMUs' unitDefinitions), and the OSP annotations
``FixedStepAlgorithm`` (base step) and, for a component whose step is not the base step,
``StepSizeHint``, so that multi-rate survives (when a slower component's outputs become
visible is the engine's choice: docs/engines.md). The SSD and the .ssv files validate
against the SSP 1.0 XSDs (tests/cosim/interop/test_ssp_schema.py, with FMPy's copy).
For OMSimulator's C++ importer, which refuses an ssd:Annotations in a Component and
ssv:String values (measured; docs/engines.md), a single-rate export has no component
annotations and a String parameter set to the FMU's own start value is not written; a
sum of outputs has no SSP form and is refused on export with the reason. Events after t0, conditional events, variants and
Gauss-Seidel have no SSP form and are listed as not exported (logging and metrics are
the importer's business). Two different FMUs with the same file name are placed as
``resources/<component>.fmu``.

Shared with cosim/osp.py: ``t0_settings``/``initial_values`` (what is applied at t0),
``not_exported`` (the items neither form holds, in one wording) and ``fmu_places``
(where each distinct FMU goes when file names clash).
"""
from __future__ import annotations

import atexit
import contextlib
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Optional
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from ..core import system as system_mod
from ..core.archive import extract
from ..core.scenario import Scenario, from_dict
from ..errors import ScenarioError
from ._common import Transformation, read_transformations, refuse_sums
from ._xml import local, number

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "https://opensimulationplatform.com/SSP/OSPAnnotations"}
OSP = "com.opensimulationplatform"
PARAMETER_SET = "initial"
_TYPES = ("Real", "Integer", "Boolean", "String")  # the ssc/ssv element names are the FMI type names

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def value_text(vtype: str, value) -> str:
    if vtype == "Boolean":
        return "true" if value else "false"
    if vtype == "Real":
        return repr(float(value))
    return str(value)


def t0_settings(sys) -> list:
    """The Settings applied at t0, in the order they are applied (a later one wins): the
    parameters, the steering step and the t0 events."""
    return list(sys.parameters) + ([sys.steering] if sys.steering else []) + \
        [x for tick, group in sys.events if tick == 0 for x in group]


def initial_values(sys) -> dict:
    """component -> {variable: (FMI type, value)} of ``t0_settings`` (the last one wins)."""
    settings: dict = {}
    for s in t0_settings(sys):
        settings.setdefault(s.target.component, {})[s.target.variable.name] = (s.target.variable.type, s.value)
    return settings


def not_exported(scenario, form: str) -> list[str]:
    """What neither an SSP nor an OSP-IS configuration holds, each naming the scenario
    item at fault (``form``: 'SSP' or 'OSP-IS', for the wording)."""
    skipped = []
    for i, event in enumerate(scenario.events):
        if event.time is not None and event.time > scenario.start_time:
            skipped.append(f"events[{i}] at t = {event.time:g} s ({', '.join(event.set)}): {form} has no "
                           f"time events (only t0 values, as {'InitialValues' if form == 'OSP-IS' else 'parameter sets'})")
        if event.when is not None:
            skipped.append(f"events[{i}] (when {event.when.variable} ...): {form} has no conditional events")
    if scenario.variants:
        skipped.append(f"variants ({', '.join(v.label for v in scenario.variants)}): export one case "
                       f"(--variant, Scenario.with_variant)")
    if scenario.algorithm != "jacobi":
        skipped.append(f"algorithm {scenario.algorithm!r}: OSP fixedStep is Jacobi (every component steps "
                       f"from the same exchanged values)")
    return skipped


def fmu_places(sys, clash_place, model_names: bool = False) -> dict:
    """component -> (resolved source FMU, relative POSIX destination) for every component:
    one destination per distinct FMU, named after its file, or ``clash_place(component,
    file name)`` where a different FMU already has that file name (or that modelName, if
    ``model_names``: the OSP model descriptions are named after it) or destination."""
    placed: dict = {}  # resolved source -> destination
    owner: dict = {}  # file name / modelName / destination -> resolved source
    where = {}
    for component in sys.order:
        interface = sys.interfaces[component]
        source = interface.path.resolve()
        if source not in placed:
            keys = [interface.path.name] + ([f"model:{interface.model_name}"] if model_names else [])
            destination = interface.path.name
            if any(owner.get(k, source) != source for k in keys):
                destination = clash_place(component, interface.path.name)
                stem, suffix, n = destination.removesuffix(".fmu"), ".fmu" if destination.endswith(".fmu") else "", 2
                while owner.get(destination, source) != source:
                    destination, n = f"{stem}_{n}{suffix}", n + 1
            placed[source] = destination
            for k in keys + [destination]:
                owner.setdefault(k, source)
        where[component] = (source, placed[source])
    return where


def export(scenario: Scenario, fmus_folder, archive: Path) -> tuple[Path, list[str]]:
    """Write ``archive`` (.ssp); return it and the list of what could not be exported.
    Refuses (ScenarioError) an archive path that is one of the component FMUs."""
    sys = system_mod.build(scenario, fmus_folder)
    archive = Path(archive)
    for name in sys.order:
        if archive.resolve() == sys.interfaces[name].path.resolve():
            raise ScenarioError(f"{archive}: is the FMU of component {name!r}: write the archive elsewhere")
    refuse_sums(scenario, sys, "SSP 1.0", "connects one output to each input connector and has no sum block "
                                          "(run it with this master, or split the sum into a model of its own)")
    skipped = not_exported(scenario, "SSP")
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": scenario.name})
    system = ET.SubElement(root, _q("ssd", "System"), {"name": scenario.name,
                                                       "description": scenario.description})
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    settings = initial_values(sys)
    files = {}
    places = fmu_places(sys, lambda component, file_name: f"{component}.fmu")
    used_units: dict = {}  # connector unit -> the components whose connectors have it
    for name in sys.order:
        interface = sys.interfaces[name]
        fmu, place = places[name]
        source = f"resources/{place}"
        files[source] = fmu
        component = ET.SubElement(elements, _q("ssd", "Component"),
                                  {"name": name, "source": source, "type": "application/x-fmu-sharedlibrary"})
        connectors = ET.SubElement(component, _q("ssd", "Connectors"))
        used = {l.source.variable.name for l in sys.links if l.source.component == name} | \
               {l.target.variable.name for l in sys.links if l.target.component == name}
        for var in interface.variables.values():
            if var.name in used or var.causality in ("input", "output"):
                kind = var.causality
                if kind not in ("input", "output", "parameter", "calculatedParameter"):
                    continue
                connector = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": var.name, "kind": kind})
                attributes = {"unit": var.unit} if var.unit and var.type == "Real" else {}
                if attributes:
                    used_units.setdefault(var.unit, []).append(name)
                ET.SubElement(connector, _q("ssc", var.type if var.type in _TYPES else "Real"), attributes)
        values = _written(settings.get(name, {}), interface)
        if values:
            ssv = f"resources/{name}.ssv"
            files[ssv] = _parameter_set(values)
            bindings = ET.SubElement(component, _q("ssd", "ParameterBindings"))
            ET.SubElement(bindings, _q("ssd", "ParameterBinding"), {"source": ssv})
        if sys.multiples[name] != 1:
            # only where the component's step is not the base step: OMSimulator's SSP importer
            # refuses ssd:Annotations in a Component ('Unexpected tag "ssd:Annotations"', docs/engines.md),
            # although SSP 1.0 allows them; libcosim steps a component without a hint at the base step
            annotations = ET.SubElement(component, _q("ssd", "Annotations"))
            annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": OSP})
            ET.SubElement(annotation, _q("osp", "StepSizeHint"),
                          {"value": repr(sys.multiples[name] * scenario.step)})
    if sys.links:  # SSP 1.0: an ssd:Connections holds at least one ssd:Connection
        connections = ET.SubElement(system, _q("ssd", "Connections"))
    for link in sys.links:
        connection = ET.SubElement(connections, _q("ssd", "Connection"), {
            "startElement": link.source.component, "startConnector": link.source.variable.name,
            "endElement": link.target.component, "endConnector": link.target.variable.name})
        if not link.convert.identity:  # the transformation instead of (not on top of) a unit conversion
            connection.set("suppressUnitConversion", "true")
            ET.SubElement(connection, _q("ssc", "LinearTransformation"),
                          {"factor": repr(link.convert.factor), "offset": repr(link.convert.offset)})
    _units(root, sys, used_units)
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"),
                               {"startTime": repr(scenario.start_time), "stopTime": repr(scenario.stop_time)})
    annotations = ET.SubElement(experiment, _q("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": OSP})
    algorithm = ET.SubElement(annotation, _q("osp", "Algorithm"))
    ET.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(scenario.step)})
    archive.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="unicode", xml_declaration=True))
        for arcname, content in files.items():
            if isinstance(content, Path):
                z.write(content, arcname)
            else:
                z.writestr(arcname, content)
    return archive, skipped


def _written(values: dict, interface) -> dict:
    """The t0 values of one component as its .ssv holds them: all but a String equal to the
    FMU's declared start (the FMU starts with it anyway). OMSimulator's SSP importer refuses
    ssv:String, which SSP 1.0 allows (docs/engines.md): so a scenario that sets a String
    parameter only to its default (course_change's mode = "nfad") gives it none."""
    kept = {}
    for variable, (vtype, value) in values.items():
        var = interface.variables.get(variable)
        if vtype == "String" and var is not None and var.start is not None and str(var.start) == str(value):
            continue
        kept[variable] = (vtype, value)
    return kept


def _units(root, sys, used: dict) -> None:
    """ssd:Units (SSP 1.0 5.5) for the connectors' units, from the FMUs' unitDefinitions
    (or the known units, for an FMU that names a unit without defining it), so that a
    connector's unit refers to a definition in the SSD, as SSP 1.0 5.3.3 asks. A unit
    without base units, or that two FMUs define differently, is left out (its connectors
    keep the name)."""
    from ..core.model_description import BASE_UNITS
    from ..core.units import resolve
    definitions = {}
    for unit, components in used.items():
        found = {resolve(unit, sys.interfaces[c].units) for c in dict.fromkeys(components)}
        if len(found) == 1 and None not in found:
            definitions[unit] = found.pop()
    if not definitions:
        return
    units = ET.SubElement(root, _q("ssd", "Units"))
    for name, definition in definitions.items():
        unit = ET.SubElement(units, _q("ssc", "Unit"), {"name": name})
        attributes = {b: str(e) for b, e in zip(BASE_UNITS, definition.exponents) if e}
        if definition.factor != 1.0:
            attributes["factor"] = repr(float(definition.factor))
        if definition.offset != 0.0:
            attributes["offset"] = repr(float(definition.offset))
        ET.SubElement(unit, _q("ssc", "BaseUnit"), attributes)


def _parameter_set(values: dict) -> str:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
    parameters = ET.SubElement(root, _q("ssv", "Parameters"))
    for name, (vtype, value) in values.items():
        parameter = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": name})
        ET.SubElement(parameter, _q("ssv", vtype), {"value": value_text(vtype, value)})
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


# ----------------------------------------------------------------------------- import

OMS = "org.openmodelica"  # OMSimulator's annotation type (its FixedStepMaster gives the step)
FMU_TYPE = "application/x-fmu-sharedlibrary"
PARAMETER_SET_TYPE = "application/x-ssp-parameter-set"
# SSP 1.0 5.3.2.x: the other transformations of a connection (value maps): no form here
_MAPS = ("BooleanMappingTransformation", "IntegerMappingTransformation", "EnumerationMappingTransformation")
_CONNECTION_CHILDREN = ("LinearTransformation", "ConnectionGeometry", "Annotations")
_BOOLEAN = {"true": True, "1": True, "false": False, "0": False}  # xs:boolean




def _uri_path(source: str, base: Path, where: str) -> Path:
    """A local file from an SSP URI reference (SSP 1.0 5.3.1: relative to the SSD):
    ``resources/a.fmu``, ``./resources/a.fmu``, ``resources/my%20ship.fmu``, ``file:...``."""
    parsed = urlparse(source)
    if parsed.scheme not in ("", "file"):
        raise ScenarioError(f"{where}: source {source!r}: only files of the archive (or local files) can "
                            f"run here, not {parsed.scheme}:// (remote or proxy FMUs)")
    path = Path(unquote(parsed.path))
    return path if path.is_absolute() else (base / path).resolve()


def _ssd_units(root) -> dict:
    """The ssd:Units of the SSD (SSP 1.0 5.5, ssc:Unit/ssc:BaseUnit), as UnitDefinitions."""
    from ..core.model_description import BASE_UNITS, UnitDefinition
    found = {}
    for unit in root.findall("ssd:Units/ssc:Unit", NS):
        base = unit.find("ssc:BaseUnit", NS)
        attributes = base.attrib if base is not None else {}
        found[unit.get("name")] = UnitDefinition(
            unit.get("name"), tuple(int(attributes.get(b, 0)) for b in BASE_UNITS),
            float(attributes.get("factor", 1.0)), float(attributes.get("offset", 0.0)))
    return found


def _osp(element, name: str):
    """The first OSP annotation element ``name`` under ``element``: in an ssc:Annotation of
    type com.opensimulationplatform, in either namespace URI in use (libcosim's test data and
    demo cases write http://opensimulationplatform.com/SSP/OSPAnnotations, this module
    https://; libcosim itself reads the osp: prefix and ignores the URI)."""
    if element is None:
        return None
    for annotation in element.iter(_q("ssc", "Annotation")):
        if annotation.get("type") == OSP:
            for found in annotation.iter():
                if local(found.tag) == name and found.tag.startswith(("{https://opensimulationplatform.com/",
                                                                       "{http://opensimulationplatform.com/")):
                    return found
    return None


def _base_step(root, system, where: str) -> Optional[float]:
    """The base step from the annotations other tools write: the OSP FixedStepAlgorithm
    (DefaultExperiment, as libcosim and ecos read it) or OMSimulator's FixedStepMaster
    (the system's org.openmodelica annotation)."""
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is not None:
        base = _osp(experiment, "FixedStepAlgorithm")
        if base is not None:
            return number(base.get("baseStepSize"), f"{where}: osp:FixedStepAlgorithm baseStepSize")
    for annotation in system.findall("ssd:Annotations/ssc:Annotation", NS):
        if annotation.get("type") != OMS:
            continue
        for element in annotation.iter():
            if local(element.tag) == "FixedStepMaster":
                return number(element.get("stepSize"), f"{where}: OMSimulator FixedStepMaster stepSize")
            if local(element.tag) == "VariableStepMaster":
                raise ScenarioError(f"{where}: System {system.get('name')!r} asks for OMSimulator's "
                                    f"VariableStepMaster; this master steps at a fixed step: give the step")
    return None


def _parameter_sets(binding, base: Path, where: str) -> list:
    """(ParameterSet element, file or 'inline') of one ssd:ParameterBinding (SSP 1.0 5.3.4:
    a referenced .ssv, or inline ssd:ParameterValues)."""
    kind = binding.get("type", PARAMETER_SET_TYPE)
    if kind != PARAMETER_SET_TYPE:
        raise ScenarioError(f"{where}: ParameterBinding type {kind!r}: only {PARAMETER_SET_TYPE} (.ssv) is read")
    if binding.find("ssd:ParameterMapping", NS) is not None:
        raise ScenarioError(f"{where}: ParameterBinding {binding.get('source') or '(inline)'} has an "
                            f"ssd:ParameterMapping (.ssm): parameter mappings are not supported by this master")
    if binding.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError(f"{where}: ParameterBinding {binding.get('source')!r} with sourceBase "
                            f"{binding.get('sourceBase')!r}: only sources relative to the SSD are read")
    sets = []
    if binding.get("source") is not None:
        path = _uri_path(binding.get("source"), base, where)
        try:
            root = ET.parse(path).getroot()
        except FileNotFoundError:
            raise ScenarioError(f"{where}: ParameterBinding source {binding.get('source')!r}: no such file") from None
        except ET.ParseError as error:
            raise ScenarioError(f"{where}: {binding.get('source')}: not XML: {error}") from None
        if root.tag != _q("ssv", "ParameterSet"):
            raise ScenarioError(f"{where}: {binding.get('source')}: not an SSP 1.0 ssv:ParameterSet "
                                f"(root {root.tag!r})")
        sets.append((root, binding.get("source")))
    inline = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
    if inline is not None:
        sets.append((inline, "inline ParameterValues"))
    return sets


def load(archive, work_dir=None, output_visibility: str = "communication_point", step: Optional[float] = None,
         stop_time: Optional[float] = None, parameter_set: Optional[str] = None) -> Scenario:
    """A Scenario from an SSP 1.0 archive (.ssp), its unpacked folder, or an .ssd file, of
    FMI 2.0 co-simulation FMUs: those this module exports and those other tools write
    (OMSimulator, libcosim's and ecos's examples, FMPy's).

    Read (SSP 1.0 section 5): one ssd:System of ssd:Component elements of type
    application/x-fmu-sharedlibrary whose sources are relative URIs (``./``, ``%20``,
    ``file:`` allowed); ssd:Connectors (their units, resolved with ssd:Units, must agree
    with the FMU's; a connector unit stands for an FMU variable without one); connections
    (an ssc:LinearTransformation equal to the unit conversion the master derives is that
    conversion, with or without suppressUnitConversion, as libcosim and ecos apply it
    alone; any other becomes the connection's gain and offset (``Connection.gain``,
    ``offset``: target = factor * source + offset, what this module exports), with
    suppressUnitConversion or between the same units, and is refused between different
    units without it, where SSP 1.0 and those engines read it differently; without a
    transformation, units are converted as SSP says, unless suppressUnitConversion, which
    is then refused where the units differ); connections to the system's own output connectors
    (logged); parameter bindings (5.3.4) on components and on the system (hierarchical
    ``component.variable`` names, ``prefix``), from .ssv files (any namespace prefix) or
    inline, ssv Real (with ``unit``: converted), Integer, Boolean, String; the step from
    ``step``, else the OSP FixedStepAlgorithm, else OMSimulator's FixedStepMaster; the
    start and stop time from the DefaultExperiment (or ``stop_time``); OSP StepSizeHint.
    Every output connector is logged (every FMU output where a component lists none).
    ``parameter_set`` applies only the parameter sets of that name (libcosim and ecos
    choose one so); by default every binding applies, and two that give one variable
    different values are refused. Refused, naming the element and the file: nested
    systems, signal dictionaries, other component types, model-exchange-only FMUs,
    parameter mappings, value-map transformations, Enumeration/Binary values.

    SSP does not say when a slower component's outputs become visible; engines differ
    (libcosim: at its communication points, like this master's default; ecos: as soon as
    it has stepped): ``output_visibility`` chooses (docs/engines.md).

    An archive is unpacked into ``work_dir`` (the caller's: kept) or, without one, into a
    fresh ``cosim_ssp_*`` temporary folder that is removed when the load fails and at
    interpreter exit otherwise (the scenario's FMUs live there). ``loaded`` removes it
    on leaving its ``with`` block instead."""
    made = None
    archive = Path(archive)
    if work_dir is None and archive.is_file() and archive.suffix.lower() != ".ssd":
        made = work_dir = tempfile.mkdtemp(prefix="cosim_ssp_")
    try:
        scenario = _load(archive, work_dir, output_visibility, step, stop_time, parameter_set)
    except BaseException:
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)
        raise
    if made is not None:
        _UNPACKED.append(made)
    return scenario


_UNPACKED: list = []  # temporary folders load() unpacked into (no work_dir): removed at exit


@atexit.register
def _remove_unpacked() -> None:
    while _UNPACKED:
        shutil.rmtree(_UNPACKED.pop(), ignore_errors=True)


@contextlib.contextmanager
def loaded(archive, **options):
    """``load`` into a temporary folder that is removed on leaving the ``with`` block
    (``nfad run X.ssp`` runs so): ``with ssp.loaded(path) as scenario: ...``."""
    with tempfile.TemporaryDirectory(prefix="cosim_ssp_") as work:
        yield load(archive, work_dir=work, **options)


def _load(archive: Path, work_dir, output_visibility: str, step: Optional[float], stop_time: Optional[float],
          parameter_set: Optional[str]) -> Scenario:
    from ..core import model_description
    archive = Path(archive)
    where = str(archive)
    if not archive.exists():
        raise ScenarioError(f"{where}: no such SSP archive")
    if archive.is_dir():
        folder, ssd = archive, archive / "SystemStructure.ssd"
    elif archive.suffix.lower() == ".ssd":
        folder, ssd = archive.parent, archive
    else:
        folder = Path(work_dir)
        folder.mkdir(parents=True, exist_ok=True)
        if not zipfile.is_zipfile(archive):
            raise ScenarioError(f"{where}: not an SSP archive (not a zip file)")
        extract(archive, folder, where)  # refuses unsafe paths and zip bombs before unpacking anything
        ssd = folder / "SystemStructure.ssd"
    if not ssd.is_file():
        raise ScenarioError(f"{where}: has no SystemStructure.ssd")
    base = ssd.parent.resolve()
    if ssd != archive:
        where = f"{where}: {ssd.name}"
    try:
        root = ET.parse(ssd).getroot()
    except ET.ParseError as error:
        raise ScenarioError(f"{where}: not XML: {error}") from None
    if root.tag != _q("ssd", "SystemStructureDescription") or root.get("version") != "1.0":
        raise ScenarioError(f"{where}: not an SSP 1.0 SystemStructureDescription (root {root.tag!r}, version "
                            f"{root.get('version')!r}; namespace {NS['ssd']}, version 1.0 is read)")
    system = root.find("ssd:System", NS)
    if system is None:
        raise ScenarioError(f"{where}: has no ssd:System")
    at_system = f"{where}: System {system.get('name')!r}"
    elements = system.find("ssd:Elements", NS)
    elements = list(elements) if elements is not None else []
    for element in elements:
        kind = local(element.tag)
        if kind == "System":
            raise ScenarioError(f"{at_system}: nested ssd:System {element.get('name')!r}: hierarchical systems are "
                                f"not supported by this master (flatten it: one System of Components)")
        if kind == "SignalDictionaryReference":
            raise ScenarioError(f"{at_system}: ssd:SignalDictionaryReference {element.get('name')!r}: signal "
                                f"dictionaries are not supported by this master")
    experiment = root.find("ssd:DefaultExperiment", NS)
    if step is None:
        step = _base_step(root, system, where)
    if step is None:
        raise ScenarioError(f"{where}: no base step (neither an OSP FixedStepAlgorithm in the DefaultExperiment "
                            f"nor an OMSimulator FixedStepMaster): give the step")
    start = number(experiment.get("startTime", "0"), f"{where}: DefaultExperiment startTime") \
        if experiment is not None else 0.0
    if stop_time is None:
        if experiment is None or experiment.get("stopTime") is None:
            raise ScenarioError(f"{where}: the DefaultExperiment has no stopTime: give the stop time")
        stop_time = number(experiment.get("stopTime"), f"{where}: DefaultExperiment stopTime")
    ssd_units = _ssd_units(root)
    data = {"name": root.get("name") or archive.stem, "description": system.get("description", ""),
            "output_visibility": output_visibility, "start_time": start, "stop_time": stop_time,
            "step": step, "components": {}, "connections": [], "logging": {"variables": []}}
    interfaces, connectors, order = {}, {}, []
    logged = data["logging"]["variables"]
    for component in elements:
        if local(component.tag) != "Component":
            continue
        name = component.get("name")
        at = f"{where}: Component {name!r}"
        kind = component.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise ScenarioError(f"{at}: type {kind!r}: only FMUs ({FMU_TYPE}) can run here")
        if component.get("implementation", "any") not in ("any", "CoSimulation"):
            raise ScenarioError(f"{at}: implementation {component.get('implementation')!r}: this master runs "
                                f"FMI 2.0 co-simulation FMUs")
        fmu = _uri_path(component.get("source", ""), base, at)
        try:
            interfaces[name] = model_description.read(fmu)
        except model_description.FmuError as error:
            raise ScenarioError(f"{at}: {error}") from None
        order.append(name)
        entry = {"fmu": str(fmu), "parameters": {}}
        hint = _osp(component, "StepSizeHint")
        if hint is not None:
            entry["step"] = number(hint.get("value"), f"{at}: osp:StepSizeHint")
        declared = component.findall("ssd:Connectors/ssd:Connector", NS)
        connectors[name] = {}
        for connector in declared:
            typed = next((c for c in connector if local(c.tag) in _TYPES), None)
            connectors[name][connector.get("name")] = typed.get("unit") if typed is not None else None
            if connector.get("kind") == "output":
                logged.append(f"{name}.{connector.get('name')}")
        if not declared:
            logged += [f"{name}.{v.name}" for v in interfaces[name].variables.values() if v.causality == "output"]
        data["components"][name] = entry
    data["order"] = order
    _check_connector_units(interfaces, connectors, ssd_units, where)

    # parameter bindings: the components' (bare names) and the system's (component.variable)
    sources: dict = {}

    def bind(element, owner: Optional[str], at: str):
        for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            prefix = binding.get("prefix", "")
            for pset, origin in _parameter_sets(binding, base, at):
                if parameter_set is not None and pset.get("name") != parameter_set:
                    continue
                for parameter in pset.findall("ssv:Parameters/ssv:Parameter", NS):
                    full = prefix + (parameter.get("name") or "")
                    here = f"{at}: {origin}: Parameter {parameter.get('name')!r}"
                    component, variable = (owner, full) if owner else _split(full, order, here)
                    value = _parameter_value(parameter, interfaces[component], variable, here)
                    key = (component, variable)
                    if key in sources and sources[key][0] != value:
                        raise ScenarioError(f"{here}: {component}.{variable} = {value!r}, but {sources[key][1]} "
                                            f"gives {sources[key][0]!r}: which applies is not decided here "
                                            f"(choose one with parameter_set)")
                    sources[key] = (value, f"{at}: {origin}")
                    data["components"][component]["parameters"][variable] = value
    for component in elements:
        if local(component.tag) == "Component":
            bind(component, component.get("name"), f"{where}: Component {component.get('name')!r}")
    bind(system, None, at_system)

    transforms = []
    for connection in system.findall("ssd:Connections/ssd:Connection", NS):
        a, ca, b, cb = (connection.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector"))
        at = f"{where}: Connection {a or '(system)'}.{ca} -> {b or '(system)'}.{cb}"
        for element in connection:
            if isinstance(element.tag, str) and local(element.tag) not in _CONNECTION_CHILDREN:
                kind = "value-map transformations are" if local(element.tag) in _MAPS else "it is"
                raise ScenarioError(f"{at}: ssc:{local(element.tag)}: {kind} not supported by this master "
                                    f"(only ssc:LinearTransformation)")
        if b is None and a in interfaces:  # the system's own output connector: exposes a component output
            logged.append(f"{a}.{ca}")
            continue
        if a is None or b is None or a not in interfaces or b not in interfaces:
            raise ScenarioError(f"{at}: connects {'the system' if a is None or b is None else 'an unknown element'}"
                                f" (elements: {', '.join(order)}): only connections between components run here")
        source, target = f"{a}.{ca}", f"{b}.{cb}"
        entry = {"from": source, "to": target}
        va, vb = (_variable(interfaces[c], c, v, at) for c, v in ((a, ca), (b, cb)))
        if va.type == "Real" and bool(va.unit) != bool(vb.unit):  # a connector unit stands for a missing one
            assumed = connectors[a].get(ca) or connectors[b].get(cb)
            if assumed:
                entry["assume_unit"] = assumed
        data["connections"].append(entry)
        suppress = _BOOLEAN.get(connection.get("suppressUnitConversion", "false").strip())
        transform = connection.find("ssc:LinearTransformation", NS)
        index = len(data["connections"]) - 1
        if transform is not None:
            # with suppressUnitConversion (as this module writes) it replaces the unit conversion; without,
            # SSP 1.0 applies it on top of one, libcosim and ecos alone: only the same units read alike
            factor = number(transform.get("factor", "1"), f"{at}: factor")
            offset = number(transform.get("offset", "0"), f"{at}: offset")
            refused = None if suppress else (
                f"LinearTransformation factor {factor} offset {offset} without suppressUnitConversion: SSP 1.0 "
                f"applies it on top of the unit conversion, libcosim and ecos alone, so what it means is not "
                f"decided (with suppressUnitConversion=\"true\" it replaces the conversion)")
            transforms.append(Transformation(index, source, target, factor, offset, at, refused))
        elif suppress:
            transforms.append(Transformation(index, source, target, 1.0, 0.0, f"{at} (suppressUnitConversion, no "
                                             f"transformation)", "the value would be copied unconverted between "
                                                                 "different units"))
    logged[:] = list(dict.fromkeys(logged))
    # a transformation that is not the unit conversion: the connection's gain and offset
    read_transformations(data, transforms, lambda d: system_mod.build(from_dict(d, where)))
    return from_dict(data, where)


def _variable(interface, component: str, name: str, at: str):
    try:
        return interface.variable(name, component)
    except KeyError as error:
        raise ScenarioError(f"{at}: {error.args[0]}") from None


def _split(full: str, order: list, at: str) -> tuple[str, str]:
    """'component.variable' of a system-level parameter (the longest component name that
    prefixes it: FMU variable names have dots too)."""
    for component in sorted(order, key=len, reverse=True):
        if full.startswith(component + "."):
            return component, full[len(component) + 1:]
    raise ScenarioError(f"{at}: a system-level parameter names 'component.variable' (components: "
                        f"{', '.join(order)}); {full!r} names none")


def _parameter_value(parameter, interface, variable: str, at: str):
    typed = next((c for c in parameter if isinstance(c.tag, str) and c.tag.startswith("{" + NS["ssv"])), None)
    kind = local(typed.tag) if typed is not None else None
    if kind not in _TYPES:
        raise ScenarioError(f"{at}: {kind or 'no value'}: only ssv Real, Integer, Boolean and String values are read")
    text = typed.get("value")
    try:
        if kind == "Real":
            value = float(text)
            unit = typed.get("unit")
            var = interface.variables.get(variable)
            if unit and var is not None and var.unit and unit != var.unit:
                return {"value": value, "unit": unit}  # converted by the master into the variable's unit
            return value
        if kind == "Integer":
            return int(text)
        if kind == "Boolean":
            return _BOOLEAN[text.strip()]
        return text if text is not None else ""
    except (TypeError, ValueError, KeyError, AttributeError):
        raise ScenarioError(f"{at}: {kind} {text!r} is not an xs:{kind.lower() if kind != 'Real' else 'double'}") from None


def _check_connector_units(interfaces: dict, connectors: dict, ssd_units: dict, where: str) -> None:
    """A connector's unit (SSP 1.0 5.3.3, resolved with ssd:Units) must be the FMU
    variable's (or stand for a variable without one): this master converts by the FMUs' units."""
    from ..core import units
    for component, declared in connectors.items():
        interface = interfaces[component]
        for name, unit in declared.items():
            var = interface.variables.get(name)
            if unit is None or var is None or var.unit is None or var.type != "Real" or unit == var.unit:
                continue
            at = f"{where}: Component {component!r} Connector {name!r}"
            try:
                same = units.conversion(unit, ssd_units, var.unit, interface.units, at).identity
            except units.UnitError as error:
                raise ScenarioError(str(error)) from None
            if not same:
                raise ScenarioError(f"{at}: unit {unit!r} differs from the FMU's {var.unit!r}; this master "
                                    f"takes units from the FMUs")
