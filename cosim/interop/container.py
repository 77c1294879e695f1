"""Container FMUs: a scenario's closed loop exported as ONE FMI 2.0 co-simulation FMU
(``fmpy.container_fmu``), so that any FMI importer can run the whole loop as a block.

    from cosim.core import scenario
    from cosim.interop import container
    sc = scenario.load("scenarios/course_change.toml")
    fmu, skipped = container.export(sc, "fmus", "course_change_container.fmu")
    signals = container.run_in_fmpy(fmu, stop_time=300.0)   # {"time": ..., "ship.heading": ...}

What goes in: every component's FMU (extracted under ``resources/<FMU file stem>/``),
the connections, the scenario's parameters, the steering step and the t0 events (as
start values of container variables that the container's runtime sets right after
instantiation), the exposed inputs (default: every component input that no connection
feeds, e.g. ``autopilot.heading_setpoint``) and outputs (default: the scenario's logged
variables). Container variables are named ``component.variable`` (the master's column
names) unless a mapping ``{name: "component.variable"}`` is given.

What the runtime of fmpy 0.3.32 does (its Rust ``container_fmu`` binary, read and
measured): one fixed internal step for every component (``fixedInternalStepSize`` =
the scenario's base step); a host step must be a whole number of them. Each internal
step: all components step from t (in component order, or in parallel threads with
``parallel_do_step``), then every connection is copied (get from the source, set on the
target): Jacobi, each connection delayed by one internal step, as this master's default.
Initialization: the connections are copied once while all components are still in
initialization mode, then all leave it. Our FMUs compute their outputs when read there
(FMI 2.0, InitialUnknowns), so the container equals this master to 1e-12; an FMU that
computes them only when it leaves initialization mode would have its first outputs
reach their targets one internal step later (docs/container-and-cross-check.md).
Different FMUs with the same file name are copied as ``<component>.fmu`` first (the
runtime unpacks each into ``resources/<file stem>``).

What it cannot express, refused here with the connection or component named: unit
conversions on connections (values are copied unchanged), multi-rate (one step for all),
Gauss-Seidel, a start time other than 0 (its clock starts at 0 whatever
fmi2SetupExperiment says). Events after t0, conditional events, logging and metrics are
not exported (listed, as the SSP export does; a later event on an exposed input can be
replayed by the host as an input signal).

Quirks worked around: ``create_container_fmu`` writes FMI 2 connection types as
"Real"/"Integer", which the runtime refuses ("unknown variant"): rewritten as
"Float64"/"Int32"; it deletes the folder it is given and zips it while writing the
archive into it: a fresh temporary folder is used.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Optional, Sequence, Union

from ..core.scenario import Scenario
from ..errors import ContainerError

CONTAINER_JSON = "resources/container.json"
_RUNTIME_TYPES = {"Real": "Float64", "Integer": "Int32"}  # FMI 2 names -> the runtime's names
Exposure = Union[None, Sequence[str], Mapping[str, str]]




@dataclass
class Exposed:
    """One container variable: its name, the component variable(s) behind it, and its start."""
    name: str
    causality: str  # parameter | input | output
    component: str
    variable: object  # cosim.core.model_description.Variable
    start: object = None


def _exposure(spec: Exposure, default: list[str]) -> dict[str, str]:
    if spec is None:
        return {d: d for d in default}
    if isinstance(spec, Mapping):
        return dict(spec)
    return {d: d for d in spec}


def start_text(vtype: str, value) -> Optional[str]:
    """A start value as modelDescription text (also what fmu-manipulation-toolbox's start rules read)."""
    if value is None:
        return None
    if vtype == "Boolean":
        if isinstance(value, str):
            return "true" if value.lower() in ("true", "1") else "false"
        return "true" if value else "false"
    if vtype == "Real":
        return repr(float(value))
    if vtype in ("Integer", "Enumeration"):
        return str(int(value))
    return str(value)


def plan(scenario: Scenario, fmus_folder=None, inputs: Exposure = None, outputs: Exposure = None,
         sequential: bool = False, any_start_time: bool = False):
    """Check that ``scenario`` fits a container; return (system, [Exposed], skipped).

    ``sequential``: the container's runtime can step its components one after the other
    in ``order``, each with the outputs the earlier ones just computed (single-rate
    Gauss-Seidel: fmu-manipulation-toolbox's sequential mode); fmpy's cannot.
    ``any_start_time``: the runtime's clock starts at the host's start time (the toolbox's
    does; fmpy's starts at 0 whatever fmi2SetupExperiment says)."""
    from ..core import system as system_mod
    sys = system_mod.build(scenario, fmus_folder)
    source = str(scenario.source or scenario.name)
    problems, skipped = [], []
    blocks = [(i, c) for i, c in enumerate(scenario.connections) if c.is_block]
    for i, c in blocks:
        problems.append(f"{source}: connections[{i}] ({' + '.join(c.sources)} -> {c.target}): a signal block "
                        f"(sum, gain {c.gain:g}, offset {c.offset:g}); a container FMU copies values unchanged: "
                        f"run it with this master (SSP holds a gain and offset, OSP-IS too)")
    if blocks:
        raise ContainerError("\n".join(problems))
    for i, (c, link) in enumerate(zip(scenario.connections, sys.links)):
        if not link.convert.identity:
            problems.append(
                f"{source}: connections[{i}] ({c.source} -> {c.target}): converts "
                f"{link.source.variable.unit or c.assume_unit} to {link.target.variable.unit or c.assume_unit} "
                f"(factor {link.convert.factor:g}, offset {link.convert.offset:g}); a container FMU copies "
                f"values unchanged: give both ends the same unit, or run it with this master or as SSP")
    for name, m in sys.multiples.items():
        if m != 1:
            problems.append(f"{source}: components.{name}.step {m * scenario.step:g} s differs from the base "
                            f"step {scenario.step:g} s; a container FMU steps every component with one fixed "
                            f"step (no multi-rate)")
    if scenario.algorithm != "jacobi" and not sequential:
        problems.append(f"{source}: algorithm {scenario.algorithm!r}: fmpy's container FMU couples its components "
                        f"Jacobi-like only (all step, then all connections are copied); fmu-manipulation-toolbox's "
                        f"steps them in order (nfad export-container --builder fmutool)")
    if scenario.start_time != 0.0 and not any_start_time:
        problems.append(f"{source}: start_time {scenario.start_time:g}: fmpy's container runtime's clock starts at 0 "
                        f"(fmi2SetupExperiment's startTime is ignored by it); fmu-manipulation-toolbox's starts "
                        f"at the start time (nfad export-container --builder fmutool)")
    if any(tick > 0 for tick, _ in sys.events):
        skipped.append("events after t0 (a container FMU has no time events; replay those on exposed inputs "
                       "as the host's input signals)")
    if sys.triggers:
        skipped.append("conditional events")
    if scenario.variants:
        skipped.append("variants (export one case with Scenario.with_variant / --variant)")
    if scenario.metrics:
        skipped.append("metrics (evaluate them on the importer's results)")

    fed = {(l.target.component, l.target.variable.name) for l in sys.links}
    settings = {}
    for s in list(sys.parameters) + ([sys.steering] if sys.steering else []) + \
            [x for tick, group in sys.events if tick == 0 for x in group]:
        settings[s.target.component, s.target.variable.name] = s
    free_inputs = [f"{name}.{v.name}" for name in sys.order for v in sys.interfaces[name].variables.values()
                   if v.causality == "input" and (name, v.name) not in fed]
    logged = [f"{e.component}.{e.variable.name}" for e in sys.logged
              if e.variable.causality in ("output", "calculatedParameter")]
    not_outputs = [e.label for e in sys.logged if e.variable.causality not in ("output", "calculatedParameter")]
    if outputs is None and not_outputs:
        skipped.append(f"logged variables that are not outputs: {', '.join(not_outputs)} (expose outputs only)")
    exposed: list[Exposed] = []
    names: dict[str, str] = {}

    def endpoint(dotted: str, what: str):
        component, _, variable = dotted.partition(".")
        if component not in sys.interfaces:
            problems.append(f"{source}: {what} {dotted!r}: no component {component!r} "
                            f"(components: {', '.join(sys.order)})")
            return None
        try:
            return component, sys.interfaces[component].variable(variable, component)
        except KeyError as error:
            problems.append(f"{source}: {what} {dotted!r}: {error.args[0]}")
            return None

    def claim(name: str, what: str) -> bool:
        if name in names or name == "time":
            problems.append(f"{source}: container variable {name!r} ({what}) is already "
                            f"{'the independent variable' if name == 'time' else names[name]}")
            return False
        names[name] = what
        return True

    input_map = _exposure(inputs, free_inputs)
    for name, dotted in input_map.items():
        e = endpoint(dotted, "exposed input")
        if e is None:
            continue
        component, var = e
        if var.causality != "input":
            problems.append(f"{source}: exposed input {name!r}: {dotted} has causality {var.causality}; "
                            f"only inputs can be container inputs")
            continue
        if (component, var.name) in fed:
            problems.append(f"{source}: exposed input {name!r}: {dotted} is fed by a connection; the container "
                            f"would overwrite the host's value at every internal step")
            continue
        if not claim(name, f"input {dotted}"):
            continue
        s = settings.pop((component, var.name), None)
        exposed.append(Exposed(name, "input", component, var, s.value if s is not None else var.start))
    for (component, variable), s in list(settings.items()):
        var = s.target.variable
        dotted = f"{component}.{variable}"
        if var.causality == "input":  # set by the scenario but not exposed: it still needs a container variable
            if claim(dotted, f"input {dotted} (set by the scenario)"):
                exposed.append(Exposed(dotted, "input", component, var, s.value))
        elif claim(dotted, f"parameter {dotted}"):
            exposed.append(Exposed(dotted, "parameter", component, var, s.value))
    for name, dotted in _exposure(outputs, logged).items():
        e = endpoint(dotted, "exposed output")
        if e is None:
            continue
        component, var = e
        if var.causality not in ("output", "calculatedParameter"):
            problems.append(f"{source}: exposed output {name!r}: {dotted} has causality {var.causality}; "
                            f"only outputs (and calculated parameters) can be container outputs")
            continue
        if claim(name, f"output {dotted}"):
            exposed.append(Exposed(name, "output", component, var))
    if problems:
        raise ContainerError("\n".join(problems))
    return sys, exposed, skipped


EXCHANGES = ("step_end", "feedthrough", "file")
BUILDERS = ("fmpy", "fmutool")  # export (here) and fmucontainer.export (fmu-manipulation-toolbox)


def _feeds_through(md, output: str) -> Optional[set]:
    """Names of the inputs that ``output`` depends on directly (None: all, FMI 2.0 default)."""
    unknown = next((u for u in md.outputs if u.variable.name == output), None)
    if unknown is None or unknown.dependencies is None:
        return None
    return {v.name for v in unknown.dependencies}


def exchange_order(scenario: Scenario, sys, descriptions: dict, exchange: str = "step_end") -> list:
    """The links in the order the container runtime copies them after every internal step.

    The runtime copies the connections one after the other (get from the source, set on
    the target), so an output with direct feedthrough from an input that an earlier copy
    just set already shows the new input. ``step_end`` (default) copies every connection
    whose source feeds through from an input before the connection that sets that input:
    each connection then carries its source's output as it was at the end of the step,
    as this master's Jacobi and ecos do. ``feedthrough`` copies the other way round, so
    that such an output is consistent with its inputs at the communication point (an
    algebraic chain resolved in one sweep; no extra delay). ``file``: the scenario's order.
    A loop through direct feedthrough that no order can satisfy is refused."""
    links = list(sys.links)
    if exchange == "file":
        return links
    before = {i: set() for i in range(len(links))}  # i -> indices that must come before i
    for a, la in enumerate(links):
        through = _feeds_through(descriptions[la.source.component], la.source.variable.name)
        for b, lb in enumerate(links):
            if lb.target.component != la.source.component or a == b:
                continue
            if through is None or lb.target.variable.name in through:
                # la reads an output that depends on the input lb writes
                if exchange == "step_end":
                    before[b].add(a)
                else:
                    before[a].add(b)
    ordered, done = [], set()
    while len(ordered) < len(links):
        ready = [i for i in range(len(links)) if i not in done and before[i] <= done]
        if not ready:
            stuck = [f"connections[{i}] ({scenario.connections[i].source} -> {scenario.connections[i].target})"
                     for i in range(len(links)) if i not in done]
            raise ContainerError(f"{scenario.source or scenario.name}: no '{exchange}' order of the container's "
                                 f"connection copies exists: a loop through direct feedthrough among "
                                 f"{', '.join(stuck)} (try exchange 'file')")
        done.add(ready[0])
        ordered.append(links[ready[0]])
    return ordered


def export(scenario: Scenario, fmus_folder, out, inputs: Exposure = None, outputs: Exposure = None,
           parallel_do_step: bool = False, exchange: str = "step_end") -> tuple[Path, list[str]]:
    """Write the container FMU ``out``; return it and the list of what was not exported.

    ``inputs``/``outputs``: the container's interface, a list of 'component.variable'
    (the container variable has that name) or a mapping name -> 'component.variable'.
    ``parallel_do_step``: step the components in parallel threads (off: pythonfmu FMUs
    share one interpreter). ``exchange``: the order in which the runtime copies the
    connections, see exchange_order."""
    if exchange not in EXCHANGES:
        raise ContainerError(f"{scenario.source or scenario.name}: exchange {exchange!r}: expected one of "
                             f"{', '.join(EXCHANGES)}")
    sys, exposed, skipped = plan(scenario, fmus_folder, inputs, outputs)
    out = Path(out)
    if any(out.resolve() == Path(sys.interfaces[n].path).resolve() for n in sys.order):
        raise ContainerError(f"{out}: is the FMU of a component; write the container elsewhere")
    work = Path(tempfile.mkdtemp(prefix="cosim_container_"))
    try:
        return _build(scenario, sys, exposed, skipped, out, work, parallel_do_step, exchange)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _placed(sys, work: Path) -> dict:
    """component -> the FMU file the container gets. The runtime unpacks each FMU into
    resources/<file stem>: different FMUs with the same file name are copied as
    <component>.fmu first (one FMU used by several components stays one file)."""
    paths = {n: Path(sys.interfaces[n].path).resolve() for n in sys.order}
    by_stem: dict = {}
    for path in paths.values():
        by_stem.setdefault(path.stem, set()).add(path)
    placed = {}
    for name, path in paths.items():
        if len(by_stem[path.stem]) > 1:
            placed[name] = work / "fmus" / f"{name}.fmu"
            placed[name].parent.mkdir(exist_ok=True)
            shutil.copyfile(path, placed[name])
        else:
            placed[name] = path
    return placed


def _build(scenario, sys, exposed, skipped, out: Path, work: Path, parallel_do_step: bool, exchange: str):
    import fmpy
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable, Unknown
    descriptions, components = {}, {}
    placed = _placed(sys, work)
    for name in sys.order:
        path = placed[name]
        descriptions[name] = md = fmpy.read_model_description(str(path))
        components[name] = Component(name=name, filename=path, modelDescription=md)

    def fmpy_var(component: str, var) -> ModelVariable:
        return next(v for v in descriptions[component].modelVariables if v.name == var.name)

    units, used_units = {}, set()
    for name in sys.order:
        for unit in descriptions[name].unitDefinitions:
            units.setdefault(unit.name, unit)
    time_var = ModelVariable(name="time", type="Real", causality="independent", variability="continuous",
                             description="simulation time")
    variables, mappings = [time_var], {}
    for x in exposed:
        v = fmpy_var(x.component, x.variable)
        mv = ModelVariable(name=x.name, type=v.type, causality=x.causality,
                           description=f"{x.component}.{x.variable.name}: {x.variable.description}"[:500])
        if x.causality == "parameter":
            mv.variability = v.variability if v.variability in ("fixed", "tunable") else "fixed"
            mv.initial = "exact"
            mv.start = start_text(v.type, x.start)
        elif x.causality == "input":
            mv.variability = v.variability if v.variability in ("continuous", "discrete") else "continuous"
            mv.start = start_text(v.type, x.start if x.start is not None else v.start)
        else:
            mv.variability = v.variability
            mv.initial = "calculated"
        if v.type == "Real" and x.variable.unit:
            mv.unit = x.variable.unit
            used_units.add(x.variable.unit)
        variables.append(mv)
        mappings[mv] = [(components[x.component], v)]
    connections = [Connection(components[l.source.component], [fmpy_var(l.source.component, l.source.variable)],
                              components[l.target.component], [fmpy_var(l.target.component, l.target.variable)])
                   for l in exchange_order(scenario, sys, descriptions, exchange)]
    # ModelStructure: a container output depends directly on the container inputs that feed, in
    # the same component, an input its own output depends on (the container adds no feedthrough)
    by_var = {id(mv): x for mv, x in zip(variables[1:], exposed)}
    inputs_of = {}
    for mv in variables[1:]:
        x = by_var[id(mv)]
        if x.causality == "input":
            inputs_of.setdefault(x.component, {})[x.variable.name] = mv
    outputs_ms, initial_ms = [], []
    for mv in variables[1:]:
        x = by_var[id(mv)]
        if x.causality != "output":
            continue
        own = next((u for u in descriptions[x.component].outputs if u.variable.name == x.variable.name), None)
        if own is None or own.dependencies is None:
            deps = list(inputs_of.get(x.component, {}).values())
        else:
            deps = [inputs_of[x.component][d.name] for d in own.dependencies
                    if d.name in inputs_of.get(x.component, {})]
        outputs_ms.append(Unknown(variable=mv, dependencies=deps))
        initial_ms.append(Unknown(variable=mv, dependencies=deps))
    token = str(uuid.uuid5(uuid.NAMESPACE_URL, json.dumps({
        "scenario": scenario.name, "guids": [sys.interfaces[n].guid for n in sys.order],
        "variables": [(mv.name, mv.causality, mv.start) for mv in variables],
        "links": [(l.source.label, l.target.label) for l in sys.links]})))
    md = ModelDescription(
        fmiVersion="2.0", modelName=scenario.name, instantiationToken=token,
        description=(scenario.description or scenario.name)[:500],
        generationTool=f"nfad cosim.interop.container (fmpy {fmpy.__version__} container_fmu)",
        unitDefinitions=[units[u] for u in sorted(used_units) if u in units],
        defaultExperiment=DefaultExperiment(startTime=repr(scenario.start_time),
                                            stopTime=repr(scenario.stop_time), stepSize=repr(scenario.step)),
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=scenario.step),
        modelVariables=variables, outputs=outputs_ms, initialUnknowns=initial_ms)
    config = Configuration(parallelDoStep=parallel_do_step, modelDescription=md,
                           components=[components[n] for n in sys.order], connections=connections,
                           variableMappings=mappings)
    out.parent.mkdir(parents=True, exist_ok=True)
    raw = work / "raw.fmu"
    unzipdir = work / "unzipped"
    unzipdir.mkdir()
    create_container_fmu(config, unzipdir, raw)  # deletes and re-creates unzipdir
    _repack(raw, out)
    return out, skipped


def _repack(raw: Path, out: Path) -> None:
    """Copy the archive, with the runtime's type names in container.json."""
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.is_dir() or item.filename == "Container.zip":  # make_archive zipped its own output
                continue
            data = src.read(item.filename)
            if item.filename == CONTAINER_JSON:
                config = json.loads(data)
                for c in config["connections"]:
                    c["variableType"] = _RUNTIME_TYPES.get(c["variableType"], c["variableType"])
                for v in config["variables"]:
                    v["variableType"] = _RUNTIME_TYPES.get(v["variableType"], v["variableType"])
                data = json.dumps(config, indent=4).encode()
            dst.writestr(item.filename, data)


def read_configuration(container_fmu) -> dict:
    with zipfile.ZipFile(container_fmu) as z:
        return json.loads(z.read(CONTAINER_JSON))


TOOLBOX_TXT = "resources/container.txt"  # fmu-manipulation-toolbox's runtime configuration


def fixed_step(container_fmu) -> float:
    """The internal step of a container FMU, fmpy's (container.json) or fmu-manipulation-
    toolbox's (container.txt: the line after '# Internal time step in seconds')."""
    with zipfile.ZipFile(container_fmu) as z:
        names = set(z.namelist())
        if CONTAINER_JSON in names:
            return float(json.loads(z.read(CONTAINER_JSON))["fixedStepSize"])
        if TOOLBOX_TXT in names:
            lines = z.read(TOOLBOX_TXT).decode().splitlines()
            marker = "# Internal time step in seconds"
            if marker in lines:
                return float(lines[lines.index(marker) + 1])
    raise ValueError(f"{container_fmu}: not a container FMU of fmpy ({CONTAINER_JSON}) or of "
                     f"fmu-manipulation-toolbox ({TOOLBOX_TXT})")


# ---------------------------------------------------------------------- running a container
NUMERIC_TYPES = ("Real", "Integer", "Boolean", "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32",
                 "UInt32", "Int64", "UInt64")  # FMI 2 and FMI 3 variable types read as numbers
def _signals(container_fmu, names):
    import fmpy
    md = fmpy.read_model_description(str(container_fmu))
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type in NUMERIC_TYPES]
    if names is None:
        return md, [v.name for v in outputs]
    known = {v.name for v in md.modelVariables}
    missing = [n for n in names if n not in known]
    if missing:
        raise KeyError(f"{container_fmu}: no container variable {', '.join(map(repr, missing))} "
                       f"(outputs: {', '.join(v.name for v in outputs)})")
    return md, list(names)


def _experiment(container_fmu, md, stop_time, step):
    """(stop time, host step, number of steps), checked against the runtime's fixed step
    (a host step that is not a whole number of them makes every doStep fail; ecos would
    not even say so and go on returning the initial values)."""
    e = md.defaultExperiment
    start = float(e.startTime) if e is not None and e.startTime is not None else 0.0
    stop = float(stop_time if stop_time is not None else e.stopTime)
    h = float(step if step is not None else e.stepSize)
    fixed = fixed_step(container_fmu)
    if not h > 0 or abs(h / fixed - round(h / fixed)) > 1e-9 * max(1.0, h / fixed) or round(h / fixed) < 1:
        raise ValueError(f"{container_fmu}: host step {h} s is not a whole number of the container's "
                         f"fixed internal step {fixed} s")
    ticks = round((stop - start) / h)
    if ticks < 1 or abs(start + ticks * h - stop) > 1e-9 * max(1.0, abs(stop)):
        raise ValueError(f"{container_fmu}: stop time {stop} s is not the start time {start} s plus a whole "
                         f"number of host steps of {h} s")
    return start, stop, h, ticks


def run_in_fmpy(container_fmu, stop_time: Optional[float] = None, step: Optional[float] = None,
                outputs: Optional[Sequence[str]] = None, start_values: Optional[dict] = None) -> dict:
    """Run a container FMU with ``fmpy.simulate_fmu``; {"time": array, name: array, ...} at
    t0 and after every communication step (``step``, default the container's DefaultExperiment
    step, passed as fmpy's output_interval, which is its communication step)."""
    import fmpy
    import numpy as np
    md, names = _signals(container_fmu, outputs)
    start, stop, h, _ = _experiment(container_fmu, md, stop_time, step)
    result = fmpy.simulate_fmu(str(container_fmu), start_time=start, stop_time=stop, output_interval=h,
                               step_size=h, output=names, start_values=start_values or {}, validate=False)
    return {"time": np.asarray(result["time"], dtype=float),
            **{n: np.asarray(result[n], dtype=float) for n in names}}


def run_in_ecos(container_fmu, stop_time: Optional[float] = None, step: Optional[float] = None,
                outputs: Optional[Sequence[str]] = None, start_values: Optional[dict] = None) -> dict:
    """Run a container FMU as the only model of an ecos simulation (ecospy); the same
    signals as run_in_fmpy, at t0 and after every step (t = k h from integer ticks)."""
    import ecospy
    import numpy as np
    md, names = _signals(container_fmu, outputs)
    start, stop, h, ticks = _experiment(container_fmu, md, stop_time, step)
    if start != 0.0:
        raise ValueError(f"{container_fmu}: starts at {start} s; run_in_ecos runs containers from 0 (use run_in_fmpy)")
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("container", str(container_fmu), h)
    parameter_set = None
    if start_values:
        structure.add_parameter_set("start", {f"container::{k}": v for k, v in start_values.items()})
        parameter_set = "start"
    sim = ecospy.EcosSimulation(structure=structure, step_size=h)
    types = {v.name: v.type for v in md.modelVariables}
    getters = [(getattr(sim, {"Integer": "get_integer", "Boolean": "get_bool"}.get(types[n], "get_real")),
                f"container::{n}") for n in names]
    rows = []
    try:
        sim.init(parameter_set=parameter_set) if parameter_set else sim.init()
        for k in range(ticks + 1):
            rows.append([get(identifier) for get, identifier in getters])
            if k < ticks:
                sim.step()
    finally:
        sim.terminate()
        sim.free()
    data = np.array(rows, dtype=float)
    return {"time": np.array([k * h for k in range(ticks)] + [stop]),
            **{n: data[:, i] for i, n in enumerate(names)}}


ENGINES = {"fmpy": run_in_fmpy, "ecos": run_in_ecos}


def run(container_fmu, engine: str = "fmpy", **options) -> dict:
    """run_in_fmpy or run_in_ecos by name (for reports that treat the container as an engine)."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r} (known: {', '.join(ENGINES)})")
    return ENGINES[engine](container_fmu, **options)


def run_scenario(scenario: Scenario, fmus_folder, engine: str = "fmpy", fmu=None, write=None,
                 **export_options) -> dict:
    """Export ``scenario`` as a container (to ``fmu``, default a temporary file) and run it
    to its stop time at its base step in ``engine``: the container as one more engine
    beside this master (same column names as the master's CSV for the default outputs).
    ``write``: the exporter (default ``export``, fmpy's; fmucontainer.run_scenario passes
    fmu-manipulation-toolbox's)."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r} (known: {', '.join(ENGINES)})")
    write = write or export
    work = None
    if fmu is None:
        work = Path(tempfile.mkdtemp(prefix="cosim_container_run_"))
        fmu = work / f"{scenario.name}.fmu"
    try:
        write(scenario, fmus_folder, fmu, **export_options)
        return run(fmu, engine, stop_time=scenario.stop_time, step=scenario.step)
    finally:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
