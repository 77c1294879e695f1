"""Behaviour checks of any FMI 2.0 co-simulation FMU, run inside a child process
(``fmicheck.isolated``): each check drives fresh instances through fmpy and returns rows
(``fmicheck.report.row``). Before every FMI call the child says which call it is making
(``emit(calling=...)``), so a crash or a hang is reported against that call.

Every check uses one input history built from the modelDescription alone:

* the *reference* run sets nothing: every input keeps its start value;
* the *perturbed* run sets each input (and, before initialization, each Real parameter)
  away from its start value (``perturbed_values``);
* the *step* history holds the start values and switches to the perturbed inputs half way,
  at a multiple of every communication step used, so that any difference between steps
  is the FMU's own doing.

Outputs (Real, Integer, Boolean) are sampled every ``sample`` seconds (a multiple of every
communication step); time is ``k * h`` on integer ticks.
"""
from __future__ import annotations

import math
import shutil

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from . import report
from .report import BEHAVIOUR, REQUIRED

STEP_FACTORS = (1, 2, 5)  # communication steps: the default step times these
QUICK_STEP_FACTORS = (1, 5)
SAMPLE_FACTOR = 10  # outputs sampled (and inputs changed) every 10 default steps
SAMPLES = 20  # a run lasts 20 sample periods
STEP_RTOL = 1e-6  # step independence: |y_h - y_finest| <= STEP_RTOL * max(1, max |y_finest|)

FMI_NAME = {"instantiate": "fmi2Instantiate", "setupExperiment": "fmi2SetupExperiment",
            "enterInitializationMode": "fmi2EnterInitializationMode",
            "exitInitializationMode": "fmi2ExitInitializationMode", "doStep": "fmi2DoStep",
            "terminate": "fmi2Terminate", "reset": "fmi2Reset", "freeInstance": "fmi2FreeInstance",
            "getReal": "fmi2GetReal", "getInteger": "fmi2GetInteger", "getBoolean": "fmi2GetBoolean",
            "setReal": "fmi2SetReal", "setInteger": "fmi2SetInteger", "setBoolean": "fmi2SetBoolean",
            "getFMUState": "fmi2GetFMUstate", "setFMUState": "fmi2SetFMUstate",
            "freeFMUState": "fmi2FreeFMUstate", "serializeFMUState": "fmi2SerializeFMUstate",
            "deserializeFMUState": "fmi2DeSerializeFMUstate"}
_GET = {"Real": "getReal", "Integer": "getInteger", "Boolean": "getBoolean"}
_SET = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean"}


class Refused(Exception):
    """An FMI call that a check needed returned fmi2Error / fmi2Fatal (or Discard)."""

    def __init__(self, call, error):
        self.call = call
        super().__init__(f"{call} refused: {error}")


class Fmu:
    """One FMU extracted once per child process; instances share its binary, as in any host."""

    def __init__(self, path, emit):
        self.path = str(path)
        self.md = fmpy.read_model_description(self.path)
        self.dir = fmpy.extract(self.path)
        self.emit = emit
        self.by_name = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output" and v.type in _GET]
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input" and v.type in _SET
                       and v.start is not None]
        self.real_parameters = [v for v in self.md.modelVariables if v.causality == "parameter"
                                and v.type == "Real" and v.variability in ("fixed", "tunable")
                                and v.start is not None]
        de = self.md.defaultExperiment
        self.h = float(de.stepSize) if de is not None and de.stepSize else 0.1
        self.start = float(de.startTime) if de is not None and de.startTime else 0.0
        self.count = 0

    def fresh(self):
        """The run of the first instance of this process, with start values (nothing set): the
        reference of the reset and two-instance checks, taken before any instance could
        leave a value behind in the FMU's binary. The child computes it first."""
        if getattr(self, "_fresh", None) is None:
            self._fresh = simulate(self.instance("fresh"), self.h, SAMPLES)
        return self._fresh

    def instance(self, label):
        self.count += 1
        return Instance(self, f"fmicheck_{label}_{self.count}")

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


class Instance:
    def __init__(self, fmu: Fmu, name):
        self.fmu = fmu
        fmu.emit(calling="fmi2Instantiate (loading the shared library)")
        try:
            self.slave = FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.dir,
                                   modelIdentifier=fmu.md.coSimulation.modelIdentifier, instanceName=name)
        except Exception as error:  # noqa: BLE001 - no binary for this platform, a missing symbol
            raise Refused("fmi2Instantiate", f"cannot load the shared library: {error}") from None
        self.call("instantiate")
        self.tick = 0
        self.h = fmu.h

    def call(self, method, *args):
        name = FMI_NAME.get(method, method)
        self.fmu.emit(calling=name)
        try:
            return getattr(self.slave, method)(*args)
        except FMICallException as error:
            raise Refused(name, error) from None
        except Exception as error:  # noqa: BLE001 - fmpy raises plain Exception for a NULL instance
            raise Refused(name, f"{type(error).__name__}: {error}") from None

    def set(self, values: dict) -> None:
        for name, value in values.items():
            v = self.fmu.by_name[name]
            self.call(_SET[v.type], [v.valueReference], [value])

    def outputs(self) -> tuple:
        out = []
        for vtype, method in _GET.items():
            chosen = [v for v in self.fmu.outputs if v.type == vtype]
            if chosen:
                out += list(self.call(method, [v.valueReference for v in chosen]))
        return tuple(out)

    def initialize(self, parameters=None):
        self.call("setupExperiment", None, self.fmu.start)
        if parameters:
            self.set(parameters)
        self.call("enterInitializationMode")
        self.call("exitInitializationMode")
        self.tick = 0

    def step(self, h=None):
        h = h or self.h
        self.call("doStep", self.fmu.start + self.tick * h, h)
        self.tick += 1

    def free(self):
        self.call("terminate")
        self.call("freeInstance")


def output_names(fmu: Fmu) -> list:
    return [v.name for t in _GET for v in fmu.outputs if v.type == t]


def _number(v, text):
    if v.type == "Real":
        return float(text)
    if v.type == "Integer":
        return int(text)
    return str(text).lower() in ("true", "1")


def moved(v):
    """A value away from ``v``'s start, inside min/max: None if there is none."""
    start = _number(v, v.start)
    if v.type == "Boolean":
        return not start
    step = max(abs(start) * 0.1, 1.0) if v.type == "Real" else 1
    low = float(v.min) if v.min is not None else -math.inf
    high = float(v.max) if v.max is not None else math.inf
    for value in (start + step, start - step, start + step / 10, start - step / 10):
        if low <= value <= high:
            return value
    return None


def perturbed_values(fmu: Fmu, variables) -> dict:
    out = {}
    for v in variables:
        value = moved(v)
        if value is not None:
            out[v.name] = value
    return out


def same(a: tuple, b: tuple) -> bool:
    """Bit-identical (NaN equal to NaN)."""
    return len(a) == len(b) and all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
                                    for x, y in zip(a, b))


def simulate(inst: Instance, h, samples, inputs_at=None, parameters=None, first=0, initialize=True):
    """Outputs at every sample instant (k * sample, k = first..samples) at step h;
    ``inputs_at(k_sample)`` -> inputs set at the start of that sample period."""
    per = round(inst.fmu.h * SAMPLE_FACTOR / h)
    inst.h = h
    if initialize:
        inst.initialize(parameters)
    out = [inst.outputs()]
    for k in range(first, samples):
        values = inputs_at(k) if inputs_at else {}
        for _ in range(per):
            if values:
                inst.set(values)
            inst.step(h)
        out.append(inst.outputs())
    return out


def step_history(fmu: Fmu, moved_inputs: dict):
    """k -> every moved input at its start value, from half way on at its moved value: set
    in every sample period, so that no value an instance left behind can matter."""
    starts = {name: _number(fmu.by_name[name], fmu.by_name[name].start) for name in moved_inputs}
    return lambda k: moved_inputs if k >= SAMPLES // 2 else starts


def first_difference(names, a, b):
    for k, (x, y) in enumerate(zip(a, b)):
        if not same(x, y):
            for name, p, q in zip(names, x, y):
                if not same((p,), (q,)):
                    return f"first at sample {k} ({name}: {p!r} vs {q!r})"
    return "different lengths"


# ---------------------------------------------------------------------- the checks
def outputs_after_initialization(fmu: Fmu, quick=False):
    section = "FMI 2.0 4.2.4 (outputs readable in initialization mode and after), 2.2.8 (InitialUnknowns)"
    if not fmu.outputs:
        return [report.row("outputs valid after initialization", "n/a", BEHAVIOUR, "no outputs", section)]
    inst = fmu.instance("outputs")
    inst.call("setupExperiment", None, fmu.start)
    inst.call("enterInitializationMode")
    during = inst.outputs()
    inst.call("exitInitializationMode")
    after = inst.outputs()
    inst.step()
    stepped = inst.outputs()
    inst.free()
    names = output_names(fmu)
    bad = [f"{n} = {x!r} ({when})" for when, values in (("in initialization mode", during),
                                                        ("after fmi2ExitInitializationMode", after),
                                                        ("after the first step", stepped))
           for n, x in zip(names, values) if isinstance(x, float) and not math.isfinite(x)]
    if bad:
        return [report.row("outputs valid after initialization", "fail", BEHAVIOUR,
                           f"{len(bad)} non-finite: " + "; ".join(bad[:5]), section)]
    return [report.row("outputs valid after initialization", "pass", BEHAVIOUR,
                       f"{len(names)} outputs finite in initialization mode, after it and after one step",
                       section)]


def step_independence(fmu: Fmu, quick=False):
    section = "FMI 2.0 4.2.2 (fmi2DoStep); not a rule of the standard: expected of a co-simulation FMU"
    name = "communication-step independence"
    if not fmu.outputs:
        return [report.row(name, "n/a", BEHAVIOUR, "no outputs", section)]
    factors = QUICK_STEP_FACTORS if quick else STEP_FACTORS
    moved_inputs = perturbed_values(fmu, fmu.inputs)

    history = step_history(fmu, moved_inputs)

    runs = {}
    for factor in factors:
        runs[factor] = simulate(fmu.instance(f"step{factor}"), fmu.h * factor, SAMPLES, history)
    names = output_names(fmu)
    finest = runs[factors[0]]
    worst, where = 0.0, ""
    failed = []
    for factor in factors[1:]:
        for k, (ref, got) in enumerate(zip(finest, runs[factor])):
            for n, x, y in zip(names, ref, got):
                diff = abs(float(x) - float(y))
                scale = max(1.0, max(abs(float(r[names.index(n)])) for r in finest))
                if diff / scale > worst or math.isnan(diff):
                    worst, where = diff / scale, f"{n} at t = {fmu.start + k * fmu.h * SAMPLE_FACTOR:g} s, " \
                                                 f"step {fmu.h * factor:g} s: {y!r} vs {x!r}"
                if not diff <= STEP_RTOL * scale:
                    failed.append(factor)
    steps = ", ".join(f"{fmu.h * f:g}" for f in factors)
    evidence = (f"steps {steps} s, {len(moved_inputs)} inputs stepped at t = "
                f"{fmu.start + SAMPLES // 2 * fmu.h * SAMPLE_FACTOR:g} s; largest difference "
                f"{worst:.3g} of max(1, |y|) (tolerance {STEP_RTOL:g})" + (f", {where}" if where else ""))
    return [report.row(name, "fail" if failed else "pass", BEHAVIOUR, evidence, section)]


def determinism(fmu: Fmu, quick=False):
    section = "not a rule of the standard: expected of a co-simulation FMU (same inputs, same outputs)"
    moved_inputs = perturbed_values(fmu, fmu.inputs)

    history = step_history(fmu, moved_inputs)

    a = simulate(fmu.instance("det"), fmu.h, SAMPLES, history)
    b = simulate(fmu.instance("det"), fmu.h, SAMPLES, history)
    if same_runs(a, b):
        return [report.row("determinism", "pass", BEHAVIOUR,
                           f"two runs of {SAMPLES * SAMPLE_FACTOR} steps bit-identical", section)]
    return [report.row("determinism", "fail", BEHAVIOUR,
                       "two runs differ: " + first_difference(output_names(fmu), a, b), section)]


def same_runs(a, b):
    return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))


def fmu_state(fmu: Fmu, quick=False):
    section = "FMI 2.0 2.1.8 (fmi2GetFMUstate / fmi2SetFMUstate / fmi2SerializeFMUstate)"
    cs = fmu.md.coSimulation
    rows = []
    if not cs.canGetAndSetFMUstate:
        return [report.row("FMU state round trip", "n/a", REQUIRED, "canGetAndSetFMUstate is false", section)]
    moved_inputs = perturbed_values(fmu, fmu.inputs)

    history = step_history(fmu, moved_inputs)

    half = SAMPLES // 4
    inst = fmu.instance("state")
    simulate(inst, fmu.h, half, history)
    state = inst.call("getFMUState")
    tick = inst.tick
    first = simulate(inst, fmu.h, SAMPLES, history, first=half, initialize=False)
    inst.call("setFMUState", state)
    inst.tick = tick
    again = simulate(inst, fmu.h, SAMPLES, history, first=half, initialize=False)
    names = output_names(fmu)
    evidence = f"state got at t = {fmu.start + tick * fmu.h:g} s, run on, restored and run again"
    rows.append(report.row("FMU state round trip", "pass" if same_runs(first, again) else "fail", REQUIRED,
                           evidence + ("" if same_runs(first, again) else ": " + first_difference(names, first, again)),
                           section))
    if cs.canSerializeFMUstate:
        data = inst.call("serializeFMUState", state)
        copy = inst.call("deserializeFMUState", data)
        inst.call("setFMUState", copy)
        inst.tick = tick
        third = simulate(inst, fmu.h, SAMPLES, history, first=half, initialize=False)
        ok = same_runs(first, third)
        rows.append(report.row("serialized FMU state round trip", "pass" if ok else "fail", REQUIRED,
                               f"{len(data)} bytes; restored from them and run again"
                               + ("" if ok else ": " + first_difference(names, first, third)), section))
        inst.call("freeFMUState", copy)
    else:
        rows.append(report.row("serialized FMU state round trip", "n/a", REQUIRED,
                               "canSerializeFMUstate is false", section))
    inst.call("freeFMUState", state)
    inst.free()
    return rows


def _runs(fmu: Fmu, parameters) -> bool:
    """Does the FMU initialize and run as long as a check does with these parameter
    values and the inputs moved?"""
    inst = fmu.instance("probe")
    moved_inputs = perturbed_values(fmu, fmu.inputs)
    try:
        inst.initialize(parameters)
        for _ in range(SAMPLE_FACTOR * SAMPLES):
            inst.set(moved_inputs)
            inst.step()
        inst.free()
        return True
    except Refused:
        try:
            inst.call("freeInstance")
        except Refused:
            pass
        return False


def usable_parameters(fmu: Fmu, quick=False) -> dict:
    """The Real parameters moved away from their start values, each kept only if the FMU
    still initializes and steps with it (a moved parameter may switch on a fault, or be out
    of a range the modelDescription does not state). quick, with inputs: none."""
    if getattr(fmu, "_usable", None) is None:
        moved_all = perturbed_values(fmu, fmu.real_parameters)
        if quick and fmu.inputs:
            fmu._usable = {}
        elif not moved_all or _runs(fmu, moved_all):
            fmu._usable = moved_all
        else:  # one at a time, each kept if the FMU still runs with it and those kept before
            fmu._usable = {}
            for k, v in moved_all.items():
                if _runs(fmu, dict(fmu._usable, **{k: v})):
                    fmu._usable[k] = v
    return fmu._usable


def _perturbed_run(fmu: Fmu, inst: Instance, quick=False):
    """Run ``inst`` with every input and the usable Real parameters moved. -> (samples, what moved)."""
    parameters = usable_parameters(fmu, quick)
    moved_inputs = perturbed_values(fmu, fmu.inputs)
    return simulate(inst, fmu.h, SAMPLES, lambda k: moved_inputs, parameters=parameters), \
        f"{len(moved_inputs)} inputs and {len(parameters)} parameters moved"


def reset(fmu: Fmu, quick=False):
    section = "FMI 2.0 2.1.6 (fmi2Reset: the same state as after fmi2Instantiate, every variable at its default)"
    fresh = fmu.fresh()
    inst = fmu.instance("reset")
    moved_run, what = _perturbed_run(fmu, inst, quick)
    inst.call("terminate")
    inst.call("reset")
    after = simulate(inst, fmu.h, SAMPLES)
    inst.free()
    names = output_names(fmu)
    note = "" if not same_runs(moved_run, fresh) else " (the perturbation changed no output: a leak could not show)"
    if same_runs(after, fresh):
        return [report.row("fmi2Reset equivalent to a fresh instance", "pass", REQUIRED,
                           f"run with {what}, reset, run with start values: bit-identical to a fresh instance"
                           + note, section)]
    return [report.row("fmi2Reset equivalent to a fresh instance", "fail", REQUIRED,
                       f"run with {what}, reset, run with start values differs from a fresh instance: "
                       + first_difference(names, fresh, after), section)]


def two_instances(fmu: Fmu, quick=False):
    section = "FMI 2.0 2.1.5 (fmi2Instantiate; canBeInstantiatedOnlyOncePerProcess = false)"
    name = "two instances independent"
    if fmu.md.coSimulation.canBeInstantiatedOnlyOncePerProcess:
        return [report.row(name, "n/a", REQUIRED, "canBeInstantiatedOnlyOncePerProcess is true", section)]
    fresh = fmu.fresh()
    parameters = usable_parameters(fmu, quick)
    a, b = fmu.instance("a"), fmu.instance("b")
    moved_inputs = perturbed_values(fmu, fmu.inputs)
    a.initialize()
    b.initialize(parameters)
    out_a, out_b = [a.outputs()], [b.outputs()]
    for _ in range(SAMPLES):
        for _ in range(SAMPLE_FACTOR):
            b.set(moved_inputs)
            b.step()
            a.step()
        out_a.append(a.outputs())
        out_b.append(b.outputs())
    a.free()
    b.free()
    what = f"beside an instance with {len(moved_inputs)} inputs and {len(parameters)} parameters moved"
    note = "" if not same_runs(out_b, fresh) else " (the perturbation changed no output: a leak could not show)"
    if same_runs(out_a, fresh):
        return [report.row(name, "pass", REQUIRED, f"an instance stepped {what}, interleaved: bit-identical "
                           "to one alone" + note, section)]
    return [report.row(name, "fail", REQUIRED, f"an instance stepped {what}, interleaved, differs from one "
                       "alone: " + first_difference(output_names(fmu), fresh, out_a), section)]


def output_dependencies(fmu: Fmu, quick=False):
    """Outputs: after initialization, each input moved alone, outputs read without a step:
    an output that changes depends directly on that input (2.2.8 Outputs). InitialUnknowns:
    ``dependencies.measured_initial``."""
    from . import dependencies
    section = "FMI 2.0 2.2.8 (ModelStructure: Outputs, InitialUnknowns dependencies)"
    rows = []
    declared = {}
    for unknown in fmu.md.outputs:
        deps = unknown.dependencies
        declared[unknown.variable.name] = None if deps is None else {d.name for d in deps}
    inst = fmu.instance("deps")
    inst.initialize()
    names = output_names(fmu)
    reference = inst.outputs()
    measured = {n: set() for n in names}
    for v in fmu.inputs:
        value = moved(v)
        if value is None:
            continue
        try:
            inst.set({v.name: value})
        except Refused:
            continue
        for n, x, y in zip(names, reference, inst.outputs()):
            if not same((x,), (y,)):
                measured[n].add(v.name)
        inst.set({v.name: _number(v, v.start)})
    inst.free()
    rows.append(_compare("declared output dependencies (direct feedthrough)", declared, measured, section))
    declared_init = dependencies.declared_initial(fmu.md)
    try:
        fmu.emit(calling="fmi2SetReal (InitialUnknowns perturbation in initialization mode)")
        measured_init = dependencies.measured_initial(fmu.path)
    except FMICallException as error:
        raise Refused("InitialUnknowns perturbation", error) from None
    rows.append(_compare("declared InitialUnknowns dependencies", declared_init, measured_init, section))
    return rows


def _compare(name, declared, measured, section):
    missing = []
    for unknown, found in measured.items():
        deps = declared.get(unknown, None)
        if unknown not in declared:
            continue  # not listed: nothing declared to compare
        if deps is not None and found - deps:
            missing.append(f"{unknown} changes with {', '.join(sorted(found - deps))} (declared: "
                           f"{', '.join(sorted(deps)) or 'nothing'})")
    extra = sum(1 for u, deps in declared.items() if deps is not None and u in measured and deps - measured[u])
    if missing:
        return report.row(name, "fail", REQUIRED, "measured, not declared: " + "; ".join(missing[:5]), section)
    return report.row(name, "pass", REQUIRED,
                      f"{len(measured)} unknowns: every measured dependency is declared"
                      + (f" ({extra} declare more than a perturbation showed: allowed)" if extra else ""), section)


CHECKS = {"outputs after initialization": outputs_after_initialization,
          "communication-step independence": step_independence, "determinism": determinism,
          "FMU state": fmu_state, "reset": reset, "two instances": two_instances,
          "dependencies": output_dependencies}
QUICK = ("outputs after initialization", "communication-step independence", "determinism", "FMU state",
         "reset", "two instances")
