"""Every check of one FMU, each in a child process: ``check_fmu(path) -> FmuReport``.

* static (``fmicheck.static``): fmpy's validation, units on interface variables, a
  DefaultExperiment;
* call sequences (``fmicheck.sequences``): the legal sequences, each forbidden call in each
  state, the resource-location forms, a seeded random walk;
* behaviour (``fmicheck.behaviour``): outputs valid after initialization,
  communication-step independence, determinism, the FMU state round trip, fmi2Reset, two
  instances, declared dependencies against perturbation.

``quick``: the static checks, the legal sequences and the behaviour checks but the
dependencies, with two communication steps instead of three (``QUICK``); no forbidden-call
probes, no resource-location forms, no random walk.
"""
from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

from . import behaviour, report, rules, sequences, static
from .report import FmuReport

TIMEOUT = 120.0  # s for one check (static, behaviour) or one call-sequence child; beyond it: a hang
STARTUP = 60.0  # s a child may take to start Python, import fmpy and begin its first check
STATIC = tuple(static.CHECKS)
BEHAVIOUR = tuple(behaviour.CHECKS)
QUICK = STATIC + ("legal sequences",) + behaviour.QUICK
RANDOM_WALKS, RANDOM_SEED, RANDOM_LENGTH = 6, 1, 25


def _env():
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _family(check):
    return "static" if check in STATIC else "behaviour"


def run_isolated(fmu, names, quick=False, timeout=TIMEOUT):
    """Run the static/behaviour checks ``names`` in child processes: one child for all of
    them, and a new one for the rest after a crash or a hang. -> (rows, load_error)."""
    rows, remaining = [], list(names)
    while remaining:
        job = json.dumps(dict(fmu=str(fmu), checks=remaining, quick=quick))
        proc = subprocess.Popen([sys.executable, "-m", "fmicheck.isolated"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=_env())
        lines: queue.Queue = queue.Queue()

        def read(stream=proc.stdout):
            for line in stream:
                lines.put(line)
            lines.put(None)

        threading.Thread(target=read, daemon=True).start()
        proc.stdin.write(job)
        proc.stdin.close()
        current, calling, started, got, hung, ended = None, None, time.monotonic(), [], False, False
        while True:
            # the clock of a check starts at its "start"; a child gets STARTUP to get there
            allowed = timeout if current is not None else max(timeout, STARTUP)
            try:
                line = lines.get(timeout=max(0.0, started + allowed - time.monotonic()))
            except queue.Empty:
                hung = True
                proc.kill()
                break
            if line is None:
                break
            try:
                record = json.loads(line)
            except ValueError:
                continue  # something the FMU printed
            if "load_error" in record:
                proc.wait()
                if not rows:
                    return rows, record["load_error"]
                rows.append(report.row(record["check"], "fail", report.REQUIRED, record["load_error"],
                                       "FMI 2.0 2.1.5 (fmi2Instantiate)", family=_family(record["check"])))
                remaining.remove(record["check"])
                current = None
                break
            if record.get("start"):
                current, calling, started, got = record["check"], None, time.monotonic(), []
            elif "calling" in record:
                calling = record["calling"]
            elif "row" in record:
                got.append(record["row"])
            elif record.get("done"):
                seconds = time.monotonic() - started
                started = time.monotonic()
                for r in got:
                    r["seconds"] = seconds
                rows += got
                remaining.remove(current)
                current, got = None, []
            elif record.get("finished"):
                ended = True
        rc = proc.wait()
        if current is None:
            if remaining and not ended:  # died before it started a check
                rows.append(report.row(remaining[0], "fail", report.REQUIRED,
                                       f"the checking process {'hung' if hung else 'died'} (exit status {rc}) "
                                       "before the check began",
                                       "FMI 2.0 2.1.3", family=_family(remaining[0])))
                remaining.pop(0)
            elif ended and rc != 0:
                rows.append(report.row("process exit", "fail", report.REQUIRED,
                                       f"crash at exit after the checks (exit status {rc})",
                                       "FMI 2.0 2.1.5 (fmi2FreeInstance)", family="behaviour"))
            continue
        what = f"hang in {calling} (no answer in {timeout:g} s)" if hung else \
            f"crash in {calling} (exit status {rc})"
        rows.append(dict(report.row(current, "fail", report.REQUIRED, what, "FMI 2.0 2.1.3 (an FMU never "
                                    "crashes its host)", family=_family(current)),
                         seconds=time.monotonic() - started))
        remaining.remove(current)
    return rows, None


# ---------------------------------------------------------------------- call sequences as rows
def _evidence(rep: sequences.Report, extra="") -> str:
    summary = rep.summary()
    head = f"{summary['sequences']} sequences, {summary['calls']} calls" + extra
    if not summary["findings"]:
        return head + ": no finding"
    failures = sorted(rep.failures(), key=lambda v: v.strength != rules.REQUIRED)
    shown = "; ".join(f"{v.action} in {v.state} -> {v.status}: {v.finding} ({v.sequence})" for v in failures[:4])
    return head + f": findings {json.dumps(summary['findings'])}; {shown}"


def sequence_row(name, rep: sequences.Report, section, extra="") -> dict:
    if rep.failures(required_only=True):
        verdict, strength = "fail", rules.REQUIRED
    elif rep.failures():
        verdict, strength = "fail", rules.UNDEFINED
    else:
        verdict, strength = "pass", rules.REQUIRED
    r = report.row(name, verdict, strength, _evidence(rep, extra), section, family="call sequences")
    r["details"] = [dict(sequence=v.sequence, action=v.action, state=v.state, status=v.status, finding=v.finding,
                         strength=v.strength, section=v.section) for v in rep.failures()]
    return r


def call_sequence_rows(fmu, names, recipes=None, timeout=TIMEOUT):
    rows = []
    for name in names:
        started = time.monotonic()
        if name == "legal sequences":
            r = sequence_row(name, sequences.check_legal(fmu, timeout=timeout), "FMI 2.0 4.2.4, 2.1.6, 2.1.8")
        elif name == "forbidden calls":
            probed = [s for s in rules.STATES if s not in (rules.STEP_FAILED, rules.ERROR) or s in (recipes or {})]
            r = sequence_row(name, sequences.check_forbidden(fmu, recipes, timeout=timeout),
                             "FMI 2.0 4.2.4 (table), 2.1.3, 2.1.6 (stopTime)",
                             f" in {', '.join(probed)}" + ("" if len(probed) == len(rules.STATES) else
                                                           " (stepFailed / error need a --recipe)"))
        elif name == "random walk":
            r = sequence_row(name, sequences.check_random(fmu, RANDOM_WALKS, RANDOM_SEED, RANDOM_LENGTH,
                                                          timeout=timeout),
                             "FMI 2.0 4.2.4, 2.1.3", f" (seeds {RANDOM_SEED}..{RANDOM_SEED + RANDOM_WALKS - 1})")
        elif name == "resource locations":
            outcome = sequences.check_instantiation(fmu, timeout=timeout)
            bad = {k: v for k, v in outcome.items() if v not in ("ok", "NULL, as required")}
            # a NULL name or resource location is the master's fault (2.1.5 asks the master for
            # both): an FMU that still instantiates is "undefined"; a crash stays required
            soft = {k: v for k, v in bad.items() if v == "instantiated although the argument is NULL"}
            strength = rules.REQUIRED if len(soft) < len(bad) else rules.UNDEFINED
            r = dict(details=[dict(form=k, outcome=v, strength=rules.UNDEFINED if k in soft else rules.REQUIRED)
                              for k, v in bad.items()])
            r = dict(report.row(name, "fail" if bad else "pass", strength if bad else rules.REQUIRED,
                           (f"{len(bad)} of {len(outcome)} forms: " + "; ".join(f"{k}: {v}" for k, v in bad.items()))
                           if bad else f"all {len(outcome)} forms: " + ", ".join(outcome),
                           "FMI 2.0 2.1.5 (fmi2Instantiate: fmuResourceLocation as a URI, RFC 8089)",
                           family="call sequences"), **r)
        else:
            raise ValueError(f"unknown call-sequence check {name!r}")
        r["seconds"] = time.monotonic() - started
        rows.append(r)
    return rows


SEQUENCES = ("legal sequences", "forbidden calls", "resource locations", "random walk")


def check_fmu(path, quick=False, recipes=None, timeout=TIMEOUT, strict=False) -> FmuReport:
    """Every check of ``path`` (``quick``: the subset QUICK); never raises for a bad FMU:
    one that cannot be loaded has ``load_error`` set (exit code 2). ``strict``: behaviour
    failures (step dependence, determinism, finite outputs) count for the exit code."""
    started = time.monotonic()
    rep = FmuReport(fmu=str(path), quick=quick, strict=strict)
    try:
        static.loadable(path)
    except ValueError as error:
        rep.load_error = str(error)
        rep.seconds = time.monotonic() - started
        return rep
    chosen = QUICK if quick else STATIC + SEQUENCES + BEHAVIOUR
    isolated = [c for c in chosen if c not in SEQUENCES]
    rows, load_error = run_isolated(path, isolated, quick=quick, timeout=timeout)
    if load_error is not None:
        rep.load_error = load_error
    else:
        static_rows = [r for r in rows if r["family"] == "static"]
        rep.rows = (static_rows + call_sequence_rows(path, [c for c in chosen if c in SEQUENCES], recipes, timeout)
                    + [r for r in rows if r["family"] != "static"])
    rep.seconds = time.monotonic() - started
    return rep
