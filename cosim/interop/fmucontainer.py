"""Container FMUs built by fmu-manipulation-toolbox (its ``fmucontainer``, Renault), FMI 2.0
or FMI 3.0, from a scenario: the same loop as ``cosim.interop.container`` (fmpy's
container_fmu, FMI 2.0 only), in the other container runtime that is on PyPI.

    from cosim.core import scenario
    from cosim.interop import container, fmucontainer
    sc = scenario.load("scenarios/course_change.toml")
    fmu, skipped = fmucontainer.export(sc, "fmus", "course_change_fmi3.fmu", fmi=3)
    signals = container.run_in_fmpy(fmu, stop_time=300.0)   # fmpy 0.3.32 runs FMI 3.0 CS too

What goes in (as in the fmpy export, with ``container.plan``): every component's FMU
(embedded as ``<component>.fmu``, unpacked by the runtime under ``resources/NN/``), the
connections (the toolbox's LINK rules), the scenario's parameters and the steering step
(container parameters whose start is the scenario's value; the toolbox's runtime sets
them on the component before and after fmi2EnterInitializationMode), the t0 events and
the exposed inputs (container inputs, start = the t0 value), the exposed outputs
(default: the logged outputs). Container variables are named ``component.variable``.
The scenario's values win over a host's value set before initialization: the toolbox's
runtime sets them on the components in fmi2SetupExperiment, and again for inputs in
fmi2EnterInitializationMode (FMI 3.0: both in fmi3EnterInitializationMode); an FMI 2.0
parameter set after fmi2SetupExperiment, and any input set while stepping, reach their
component (measured: tests/cosim/interop/test_container_fmutool.py).
The value a link carries is a local variable of the container, named
``links.<component>.<output>`` (the toolbox names it ``<component>.<output>``, which is
the container output's name when that output is also exposed: two variables of one name).

How the toolbox's runtime (fmu-manipulation-toolbox 2.0, ``container.so``; read in its
``container/container.c`` and measured) couples the components: one fixed internal step
for all; default (``parallel`` in its words, mono-thread): every component gets its
inputs from the link buffers, all step from t, then every component's outputs go to the
buffers: Jacobi, each connection delayed by one internal step, as this master's default.
``sequential`` (used for ``algorithm = "gauss_seidel"``): each component in ``order``
gets its inputs, steps and passes its outputs on before the next one steps: this
master's single-rate Gauss-Seidel. A container output is read from its component (so
``ship.heading_measured`` is the ship's own value at the end of its step, as our
master logs it). Initialization: start values are set, the components enter
initialization mode, their outputs are propagated along the links in topological order
(a loop is cut before its first FMU), all leave initialization mode.

What it cannot express, refused with the connection or component named (``plan``):
unit conversions (values are copied unchanged; the toolbox converts types only),
signal blocks, multi-rate. A start time other than 0 is kept (the toolbox's clock starts
at the host's start time; fmpy's starts at 0). Not exported (listed): events
after t0, conditional events, variants, metrics. In an FMI 3.0 container a Boolean
variable of an FMI 2.0 FMU cannot be exposed (the toolbox's documented limit): a
Boolean parameter the scenario sets is set inside the container, not exposed (listed).

Workarounds of fmu-manipulation-toolbox 2.0 (measured): it writes a String start value
into the container's modelDescription.xml with a leading newline ("\\nnfad", the format
of its container.txt): rewritten to the value; it writes no units: each exposed Real
gets its component's unit and UnitDefinitions, as the fmpy export does.
"""
from __future__ import annotations

import logging
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..core.scenario import Scenario
from ..errors import ContainerError
from . import container
from .container import TOOLBOX_TXT, Exposure, plan, start_text

FMI_VERSIONS = (2, 3)
LINK_PREFIX = "links."  # the container's local variable of each link: links.<component>.<output>


def export(scenario: Scenario, fmus_folder, out, inputs: Exposure = None, outputs: Exposure = None,
           fmi: int = 2, threads: bool = False) -> tuple[Path, list[str]]:
    """Write the container FMU ``out`` (FMI ``fmi`` = 2 or 3) with fmu-manipulation-toolbox;
    return it and the list of what was not exported.

    ``inputs``/``outputs`` as in container.export. ``threads``: the toolbox's multi-threaded
    mode (one thread per component; off by default: pythonfmu FMUs share one interpreter)."""
    source = str(scenario.source or scenario.name)
    if fmi not in FMI_VERSIONS:
        raise ContainerError(f"{source}: FMI version {fmi!r}: fmu-manipulation-toolbox writes FMI 2 or 3 containers")
    sequential = scenario.algorithm == "gauss_seidel"
    if sequential and threads:
        raise ContainerError(f"{source}: algorithm 'gauss_seidel' steps the components one after the other: "
                             f"it cannot also step them in parallel threads")
    sys, exposed, skipped = plan(scenario, fmus_folder, inputs, outputs, sequential=sequential, any_start_time=True)
    out = Path(out)
    if any(out.resolve() == Path(sys.interfaces[n].path).resolve() for n in sys.order):
        raise ContainerError(f"{out}: is the FMU of a component; write the container elsewhere")
    skipped = list(skipped)
    names = {x.name for x in exposed}
    clash = sorted(n for n in names if n.startswith(LINK_PREFIX)
                   and any(n == f"{LINK_PREFIX}{l.source.component}.{l.source.variable.name}" for l in sys.links))
    if clash:
        raise ContainerError(f"{source}: container variable {clash[0]!r}: is the name of the local variable of a "
                             f"link ({LINK_PREFIX}<component>.<output>); expose it under another name")
    work = Path(tempfile.mkdtemp(prefix="cosim_fmucontainer_"))
    try:
        return _build(scenario, sys, exposed, skipped, out, work, fmi, threads, sequential)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _build(scenario, sys, exposed, skipped, out: Path, work: Path, fmi: int, threads: bool, sequential: bool):
    source = str(scenario.source or scenario.name)
    try:
        from fmu_manipulation_toolbox.container import FMUContainer, FMUContainerError
    except ImportError as error:
        raise ContainerError(f"{source}: building a container with fmu-manipulation-toolbox needs it installed "
                             f"(pip install fmu-manipulation-toolbox==2.0): {error}") from None
    for name in sys.order:  # embedded as <component>.fmu: one file per component, named as the scenario does
        shutil.copyfile(sys.interfaces[name].path, work / f"{name}.fmu")
    identifier = _identifier(scenario.name)  # modelName and modelIdentifier (binaries/<platform>/<it>.so)
    toolbox = logging.getLogger("fmu_manipulation_toolbox")
    level = toolbox.level
    toolbox.setLevel(logging.ERROR)  # it logs every unconnected output as a warning
    try:
        c = FMUContainer(identifier, work, fmi_version=fmi)
        for name in sys.order:  # the order of container.txt: the sequential order, the initialization tie-break
            c.get_fmu(f"{name}.fmu")
        for i, link in enumerate(sys.links):
            what = f"connections[{i}] ({scenario.connections[i].source} -> {scenario.connections[i].target})"
            try:
                c.add_link(f"{link.source.component}.fmu", link.source.variable.name,
                           f"{link.target.component}.fmu", link.target.variable.name)
            except FMUContainerError as error:
                raise ContainerError(f"{source}: {what}: fmu-manipulation-toolbox refuses it: {error}") from None
        for x in exposed:
            fmu, var = f"{x.component}.fmu", x.variable
            what = f"{x.causality} {x.name} ({x.component}.{var.name})"
            try:
                if x.causality == "output":
                    c.add_output(fmu, var.name, x.name)
                    continue
                start = start_text(var.type, x.start)
                if fmi == 3 and var.type == "Boolean":  # the toolbox cannot expose an FMI 2 Boolean in FMI 3
                    if start is not None:
                        c.add_start_value(fmu, var.name, start)
                    skipped.append(f"{what}: an FMI 2.0 Boolean cannot be a variable of an FMI 3.0 container "
                                   f"(fmu-manipulation-toolbox); set inside to {start}")
                    continue
                c.add_input(x.name, fmu, var.name)
                if start is not None:
                    c.add_start_value(fmu, var.name, start)
            except FMUContainerError as error:
                raise ContainerError(f"{source}: {what}: fmu-manipulation-toolbox refuses it: {error}") from None
        for link in c.links.values():  # documented attribute (Link.name); default <component>.<output>
            link.name = LINK_PREFIX + link.name
        c.start_time, c.stop_time = scenario.start_time, scenario.stop_time
        c.make_fmu(f"{identifier}.fmu", scenario.step, mt=threads, sequential=sequential)
    except FMUContainerError as error:
        raise ContainerError(f"{source}: fmu-manipulation-toolbox could not build the container: {error}") from None
    finally:
        toolbox.setLevel(level)
    out.parent.mkdir(parents=True, exist_ok=True)
    _repack(work / f"{identifier}.fmu", out, sys, exposed, fmi)
    return out, skipped


def _identifier(name: str) -> str:
    """``name`` as a C identifier (the toolbox uses it as modelIdentifier: the binary's name)."""
    text = re.sub(r"\W", "_", name, flags=re.ASCII) or "container"
    return f"_{text}" if text[0].isdigit() else text


def _repack(raw: Path, out: Path, sys, exposed, fmi: int) -> None:
    """Copy the archive with its modelDescription.xml mended: String starts without the
    leading newline, the components' units on the exposed Reals (and UnitDefinitions)."""
    by_name = {x.name: x for x in exposed}
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.is_dir():
                continue
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _mended(data, sys, by_name, fmi)
            dst.writestr(item.filename, data)


def _mended(xml: bytes, sys, by_name: dict, fmi: int) -> bytes:
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables")
    used: dict[str, object] = {}
    for v in variables:
        x = by_name.get(v.get("name"))
        if fmi == 2:
            typed = next(iter(v), None)
            if typed is None:
                continue
            kind, start_holder = typed.tag, typed
        else:
            kind, typed = v.tag, v
            start_holder = v.find("Start") if v.tag == "String" else v
        if kind == "String" and start_holder is not None:
            key = "value" if fmi == 3 else "start"
            if (start_holder.get(key) or "").startswith("\n"):
                start_holder.set(key, start_holder.get(key)[1:])
        if x is not None and kind in ("Real", "Float64") and x.variable.unit:
            typed.set("unit", x.variable.unit)
            used[x.variable.unit] = x.component
    if used:
        definitions = ET.Element("UnitDefinitions")
        for unit, component in sorted(used.items()):
            definition = _unit_definition(sys.interfaces[component].path, unit)
            if definition is not None:
                definitions.append(definition)
        if len(definitions):
            after = [i for i, e in enumerate(root) if e.tag in ("CoSimulation", "ModelExchange")]
            root.insert(after[-1] + 1 if after else 0, definitions)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _unit_definition(fmu_path, unit: str):
    """The <Unit> element of ``unit`` in an FMU's modelDescription (FMI 2 and 3 write it alike)."""
    with zipfile.ZipFile(fmu_path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for element in root.iterfind("UnitDefinitions/Unit"):
        if element.get("name") == unit:
            return element
    return None


def read_configuration(container_fmu) -> list[str]:
    """The lines of the toolbox runtime's resources/container.txt."""
    with zipfile.ZipFile(container_fmu) as z:
        return z.read(TOOLBOX_TXT).decode().splitlines()


def run_scenario(scenario: Scenario, fmus_folder, engine: str = "fmpy", fmu=None, fmi: int = 2,
                 **export_options) -> dict:
    """container.run_scenario with this builder: export (FMI ``fmi``) and run in ``engine``."""
    return container.run_scenario(scenario, fmus_folder, engine=engine, fmu=fmu, write=export, fmi=fmi,
                                  **export_options)
