"""Call sequences over the FMI 2.0 co-simulation API, for any FMU: the legal sequences,
one probe per forbidden call in each state, and a seeded random walk; each run in a child
process (``fmicheck.child``) and judged against ``fmicheck.rules``.

    from fmicheck import sequences
    report = sequences.check_forbidden("X.fmu", state_recipes={...})
    report.failures(required_only=True)   # -> [Verdict]
"""
from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import fmpy

from . import rules
from .driver import Variables

TIMEOUT = 120.0  # s for one child process; a hang beyond it is a verdict

# the prefix of calls that brings a fresh instance into each state (the FMU's own doStep
# must fail for stepFailed / error: the caller names start values that make it do so)
REACH = {
    rules.INSTANTIATED: [],
    rules.INITIALIZATION: ["SetupExperiment", "EnterInitializationMode"],
    rules.STEP_COMPLETE: ["SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep"],
    rules.STEP_FAILED: ["SetupExperiment", "EnterInitializationMode", "ExitInitializationMode",
                        "DoStep:expect-failure"],
    rules.TERMINATED: ["SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep",
                       "Terminate"],
    rules.ERROR: ["SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep:expect-failure"],
}

SETUP = ["SetupExperiment", "EnterInitializationMode", "ExitInitializationMode"]
LEGAL = {
    "set, initialize, step, read, terminate, free": [
        "SetupExperiment", "SetFixedParameter", "SetTunableParameter", "SetInputs",
        "EnterInitializationMode", "SetFixedParameter", "SetInputs", "GetReal", "GetInteger", "GetBoolean",
        "GetString", "ExitInitializationMode", "GetReal", "SetInputs", "DoStep", "DoStep",
        "SetTunableParameter", "DoStep", "GetReal", "GetInteger", "GetBoolean", "GetString",
        "GetRealStatusLastSuccessfulTime", "GetBooleanStatusTerminated", "Terminate", "GetReal",
        "GetString", "FreeInstance"],
    "a defined stopTime is reached exactly": [
        "SetupExperiment:stop", "EnterInitializationMode", "ExitInitializationMode"] + ["DoStep"] * 5 + [
        "GetRealStatusLastSuccessfulTime", "GetBooleanStatusTerminated", "Terminate", "FreeInstance"],
    "reset after termination and run again": SETUP + ["DoStep", "DoStep", "Terminate", "Reset"] + SETUP + [
        "DoStep", "DoStep", "GetBooleanStatusTerminated", "GetReal", "Terminate", "Reset", "FreeInstance"],
    "reset from every state": ["SetupExperiment", "Reset", "SetupExperiment", "EnterInitializationMode", "Reset"]
        + SETUP + ["DoStep", "Reset"] + SETUP + ["DoStep", "Terminate", "Reset"] + SETUP + ["DoStep",
        "FreeInstance"],
    "FMU state got, set and serialized in every state": [
        "GetFMUstate", "SerializeRoundTrip", "SetFMUstate", "SetupExperiment", "EnterInitializationMode",
        "GetFMUstate", "SerializeRoundTrip", "SetFMUstate", "GetReal", "ExitInitializationMode", "DoStep",
        "GetFMUstate", "DoStep", "DoStep", "SetFMUstate", "DoStep", "SerializeRoundTrip", "SetFMUstate",
        "DoStep", "Terminate", "GetFMUstate", "SetFMUstate", "GetReal", "FreeFMUstate", "SetFMUstate",
        "DoStep", "Terminate", "FreeFMUstate", "FreeFMUstate", "FreeFMUstate", "FreeFMUstate",
        "FreeFMUstate", "FreeInstance"],
    "restore a state taken before initialization, then initialize": [
        "SetupExperiment", "GetFMUstate", "EnterInitializationMode", "ExitInitializationMode", "DoStep",
        "SetFMUstate", "EnterInitializationMode", "ExitInitializationMode", "DoStep", "FreeFMUstate",
        "Terminate", "FreeInstance"],
    "debug logging, platform and version in every state": [
        "SetDebugLogging", "GetTypesPlatform", "GetVersion", "SetupExperiment", "EnterInitializationMode",
        "SetDebugLogging", "GetVersion", "ExitInitializationMode", "SetDebugLogging", "DoStep",
        "GetTypesPlatform", "Terminate", "SetDebugLogging", "GetVersion", "FreeInstance"],
    "free while instantiated": ["FreeInstance"],
    "free in initialization mode": ["SetupExperiment", "EnterInitializationMode", "FreeInstance"],
    "free while stepping, without terminate": SETUP + ["DoStep", "FreeInstance"],
}


@dataclass
class Verdict:
    sequence: str
    index: int
    action: str
    state: str
    status: object  # int, or "crash" / "hang" / "exit"
    expected: str  # "accept" | "refuse" | "no crash"
    ok: bool
    strength: str
    section: str
    finding: str = ""
    messages: list = field(default_factory=list)


@dataclass
class Report:
    fmu: str
    verdicts: list = field(default_factory=list)
    sequences: int = 0
    calls: int = 0
    load_errors: list = field(default_factory=list)

    def failures(self, required_only=False):
        return [v for v in self.verdicts if not v.ok and (not required_only or v.strength == rules.REQUIRED)]

    def count(self, finding, strength=None):
        return sum(1 for v in self.verdicts if v.finding == finding and (strength is None or v.strength == strength))

    def summary(self) -> dict:
        findings = {}
        for v in self.verdicts:
            if not v.ok:
                key = f"{v.finding} ({v.strength})"
                findings[key] = findings.get(key, 0) + 1
        return dict(fmu=self.fmu, sequences=self.sequences, calls=self.calls,
                    forbidden_calls=sum(1 for v in self.verdicts if v.expected == "refuse"),
                    findings=findings, load_errors=self.load_errors)

    def to_json(self) -> str:
        return json.dumps(dict(summary=self.summary(), verdicts=[asdict(v) for v in self.verdicts]), indent=1)

    def extend(self, other: "Report"):
        self.verdicts += other.verdicts
        self.sequences += other.sequences
        self.calls += other.calls
        self.load_errors += other.load_errors


# ---------------------------------------------------------------------- running and judging
def run_child(fmu, runs, timeout=TIMEOUT, logging=False):
    """Run ``runs`` ([{"start_values", "actions"}]) in one child process.
    -> (records, returncode or None on timeout)."""
    job = json.dumps(dict(fmu=str(fmu), runs=runs, logging=logging))
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    try:
        proc = subprocess.run([sys.executable, "-m", "fmicheck.child"], input=job, capture_output=True,
                              text=True, timeout=timeout, env=env)
        out, rc = proc.stdout, proc.returncode
    except subprocess.TimeoutExpired as expired:
        out = expired.stdout.decode() if isinstance(expired.stdout, bytes) else (expired.stdout or "")
        rc = None
    records = []
    for line in out.splitlines():
        try:
            records.append(json.loads(line))
        except ValueError:
            continue  # something the FMU printed
    return records, rc


def judge(fmu, names, runs, records, rc) -> Report:
    """Replay each run through ``rules.Model`` with the statuses the FMU returned."""
    report = Report(fmu=str(fmu))
    by_run = {}
    for record in records:
        if "run" in record:
            by_run.setdefault(record["run"], []).append(record)
    done = any(r.get("done") for r in records)
    for run, name in enumerate(names):
        report.sequences += 1
        model = rules.Model()
        lines = by_run.get(run, [])
        pending, load_error = None, None
        for record in lines:
            if "load_error" in record:
                load_error = record["load_error"]
                report.load_errors.append(load_error)
                continue
            if "starting" in record:
                pending = record["starting"]
                continue
            if "action" not in record:
                continue
            pending = None
            action, status = record["action"], record["status"]
            if status is None:
                continue  # not applicable at this point (no FMU state held, no such variable)
            report.calls += 1
            expect, strength = model.expectation(action)
            accepted = rules.accepted(action, status)
            verdict = Verdict(sequence=name, index=report.calls, action=action, state=model.state,
                              status=status, expected="accept" if expect else "refuse", ok=True,
                              strength=strength, section=rules.section(action),
                              messages=record.get("messages", []))
            if action.endswith(":expect-failure"):  # the recipe's step, meant to fail
                verdict.expected = "fail"
                if status not in (2, 3):
                    verdict.ok, verdict.finding = False, "the step meant to fail (state recipe) did not"
            elif expect and not accepted:
                verdict.ok, verdict.finding = False, "legal call refused"
            elif not expect and accepted:
                verdict.ok, verdict.finding = False, "forbidden call accepted"
            elif not expect and status != 3:
                verdict.ok, verdict.finding = False, f"forbidden call answered with status {status}, not fmi2Error"
            if status == 4:
                verdict.ok, verdict.finding = False, "fmi2Fatal"
                verdict.strength = rules.REQUIRED if expect else rules.UNDEFINED
            if (action == "GetBooleanStatusTerminated" and accepted and record.get("value")
                    and model.last_step_ok and verdict.ok):
                verdict.ok, verdict.finding = False, "fmi2Terminated true after a successful step"
                verdict.strength = rules.UNDEFINED
            report.verdicts.append(verdict)
            model.after(action, status, accepted)
        if load_error is not None:
            break  # the child stops at an FMU it cannot instantiate: nothing more to judge
        # the child died in the call it had started, or before this run began, or (last
        # run) before it could say it was done
        crashed = pending is not None or not lines or (run == len(names) - 1 and not done)
        if crashed:
            what = "hang" if rc is None else "crash"
            report.verdicts.append(Verdict(sequence=name, index=report.calls, action=pending or "(start)",
                                           state=model.state, status=what, expected="no crash", ok=False,
                                           strength=rules.REQUIRED, section="FMI 2.0 2.1.3",
                                           finding=f"{what} in the call" + (f" (exit status {rc})" if rc else "")))
            break
    if done and rc not in (0, None) and not report.load_errors:
        report.verdicts.append(Verdict(sequence=names[-1], index=report.calls, action="(process exit)",
                                       state="end", status="exit", expected="no crash", ok=False,
                                       strength=rules.REQUIRED, section="FMI 2.0 2.1.5",
                                       finding=f"crash at exit (exit status {rc})"))
    return report


def run(fmu, sequences: dict, start_values=None, timeout=TIMEOUT, together=False) -> Report:
    """Run named sequences {name: [actions]} (or {name: (start_values, [actions])}); each in
    its own child process unless ``together``."""
    runs, names = [], []
    for name, spec in sequences.items():
        if isinstance(spec, dict):  # a full run: start_values, actions, resource_form, ...
            runs.append(dict(spec))
        else:
            values, actions = spec if isinstance(spec, tuple) else (start_values, spec)
            runs.append(dict(start_values=values or {}, actions=list(actions)))
        names.append(name)
    report = Report(fmu=str(fmu))
    batches = [list(range(len(runs)))] if together else [[i] for i in range(len(runs))]
    for batch in batches:
        records, rc = run_child(fmu, [runs[i] for i in batch], timeout=timeout)
        report.extend(judge(fmu, [names[i] for i in batch], [runs[i] for i in batch], records, rc))
    return report


# ---------------------------------------------------------------------- the three families
def applicable(md, action: str) -> bool:
    cs = md.coSimulation
    base = action.split(":")[0]
    if base in ("GetFMUstate", "SetFMUstate", "FreeFMUstate") and not cs.canGetAndSetFMUstate:
        return False
    if base in ("SerializeRoundTrip", "DeSerializeGarbage") and not cs.canSerializeFMUstate:
        return False
    return Variables(md).available(action)


def legal_sequences(fmu) -> dict:
    md = fmpy.read_model_description(str(fmu))
    return {name: [a for a in actions if applicable(md, a)] for name, actions in LEGAL.items()}


def check_legal(fmu, start_values=None, timeout=TIMEOUT) -> Report:
    return run(fmu, legal_sequences(fmu), start_values=start_values, timeout=timeout, together=True)


def forbidden_probes(fmu, state_recipes=None) -> dict:
    """{"<call> in <state>": (start_values, prefix + [call, FreeInstance])}: one probe per call
    that the state forbids. ``state_recipes``: {state: start values} making the FMU reach
    stepFailed (its doStep returns fmi2Discard) or error (fmi2Error); states without a
    recipe that need one are left out."""
    md = fmpy.read_model_description(str(fmu))
    recipes = dict(state_recipes or {})
    probes = {}
    for state in rules.STATES:
        if state in (rules.STEP_FAILED, rules.ERROR) and state not in recipes:
            continue
        for action in rules.ACTIONS:
            if action == "FreeInstance" or not applicable(md, action):
                continue
            forbidden = state not in rules.ALLOWED[action] or action in ("DoStepPastStopTime",)
            if not forbidden:
                continue
            prefix = list(REACH[state])
            if action == "DoStepPastStopTime":
                if state != rules.STEP_COMPLETE:
                    continue  # forbidden there anyway as DoStep
                prefix[0] = "SetupExperiment:stop"
            if action in ("SetFMUstate",):
                continue  # needs a state: allowed everywhere anyway
            probes[f"{action} in {state}"] = (recipes.get(state, {}), prefix + [action, "FreeInstance"])
    return probes


def check_forbidden(fmu, state_recipes=None, timeout=TIMEOUT) -> Report:
    """All forbidden-call probes, one child process per state (each probe on a fresh instance)."""
    probes = forbidden_probes(fmu, state_recipes)
    report = Report(fmu=str(fmu))
    for state in rules.STATES:
        chosen = {name: spec for name, spec in probes.items() if name.endswith(" in " + state)}
        if chosen:
            report.extend(run(fmu, chosen, timeout=timeout, together=True))
    return report


def random_walk(md, seed: int, length: int = 25) -> list:
    """A seeded random sequence: three calls in four allowed by the ideal model, the rest
    forbidden; after an error mostly the standard's way out (reset, restore); ends with
    fmi2FreeInstance."""
    rng = random.Random(seed)
    model = rules.Model()
    candidates = [a for a in rules.ACTIONS if a != "FreeInstance" and applicable(md, a)]
    candidates.append("SetupExperiment:stop")
    actions = []
    base = rules.base
    for _ in range(length):
        allowed = [a for a in candidates if model.state in rules.ALLOWED[base(a)] and base(a) != "DoStepPastStopTime"]
        if model.tainted and rng.random() < 0.5:
            allowed = [a for a in ("Reset", "SetFMUstate") if a in candidates and (a != "SetFMUstate" or model.snapshots)]
            pool = allowed or ["Reset"]
        elif rng.random() < 0.75 and allowed:
            pool = allowed + [a for a in allowed if base(a) == "DoStep"] * 4
        else:
            pool = [a for a in candidates if a not in allowed] or allowed
        action = rng.choice(pool)
        actions.append(action)
        ok = model.allowed(base(action)) and base(action) != "DoStepPastStopTime"
        model.after(base(action), 0 if ok else 3, ok)
    return actions + ["FreeInstance"]


def random_sequences(fmu, count: int, seed: int, length: int = 25) -> dict:
    md = fmpy.read_model_description(str(fmu))
    return {f"random walk seed {seed + i}": random_walk(md, seed + i, length) for i in range(count)}


def check_random(fmu, count: int, seed: int, length: int = 25, timeout=TIMEOUT, start_values=None) -> Report:
    """``count`` random walks, each in its own child process."""
    return run(fmu, random_sequences(fmu, count, seed, length), start_values=start_values, timeout=timeout)


# ---------------------------------------------------------------------- instantiation forms
# FMI 2.0 2.1.5 (fmi2Instantiate, fmuResourceLocation "as URI according to RFC 3986") and
# RFC 8089 (file URIs): every form below names the same folder and must work; a NULL name or
# resource location must give NULL (with a message), never a crash.
INSTANTIATION_FORMS = {
    "file:/// (fmpy's form)": dict(resource_form="file:///"),
    "file:/": dict(resource_form="file:/"),
    "file://localhost/": dict(resource_form="file://localhost/"),
    "file:/// under a non-ASCII folder (percent-encoded UTF-8)": dict(resource_form="file:///", unzip_under="Ålesund"),
    "file:/ under a folder with a space": dict(resource_form="file:/", unzip_under="sea trials"),
    "NULL resource location": dict(resource_form=None, expect_null=True),
    "NULL instance name": dict(instance_name=None, expect_null=True),
}
_RUN_THROUGH = SETUP + ["DoStep", "Terminate", "FreeInstance"]


def check_instantiation(fmu, forms=None, timeout=TIMEOUT) -> dict:
    """{form: "ok" | "NULL, as required" | what went wrong}, each form in its own child."""
    outcome = {}
    for name, spec in (forms or INSTANTIATION_FORMS).items():
        spec = dict(spec)
        expect_null = spec.pop("expect_null", False)
        run = dict(spec, start_values={}, actions=[] if expect_null else list(_RUN_THROUGH))
        records, rc = run_child(fmu, [run], timeout=timeout)
        load = [r["load_error"] for r in records if "load_error" in r]
        statuses = [r["status"] for r in records if "action" in r]
        done = any(r.get("done") for r in records)
        if rc is None:
            outcome[name] = "hang"
        elif load:
            outcome[name] = ("NULL, as required" if expect_null and "returned NULL" in load[0] and rc in (0, 2)
                             else f"not instantiated: {load[0][:200]}")
        elif rc not in (0,) or not done and not load:
            outcome[name] = f"crash (exit status {rc})"
        elif expect_null:
            outcome[name] = "instantiated although the argument is NULL"
        elif any(s is None or s > 1 for s in statuses):
            outcome[name] = f"calls refused: statuses {statuses}"
        else:
            outcome[name] = "ok"
    return outcome
