"""A long communication step gets an answer, never a hang (components/models/protocol.py
MAX_STEP_WORK): without a stopTime a doStep of 1e300 s, 1e9 s or 1e6 s is legal, so each FMU
refuses it with fmi2Error before doing anything, with a message naming h, the internal
step and the limit; nothing changed, and the instance then takes normal steps.

Each FMU runs in its own subprocess (fmpy): a hang shows as the subprocess's timeout,
which is a guard against a hang, not a timing measurement (without the bound ShipPlant did
not answer doStep(h = 1e6) within 60 s, NfadAutopilot took 11 s at 1e6 and hung at 1e9)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from components.models.protocol import MAX_STEP_WORK

REPO = Path(__file__).resolve().parents[2]
HUGE_STEPS = (1e300, 1e9, 1e6)
# the internal step each refusal must name, as the message prints it
UNIT = {"ShipPlant": "internal steps of 0.05 s", "ShipManeuvering": "internal steps of 0.05 s",
        "NfadAutopilot": "steering instants of 8 s", "Disturbances": "noise samples of 0.5 s"}
# an input that makes the outputs move on normal steps (Disturbances' noise moves anyway)
INPUT = {"ShipPlant": ("rudder_order", 0.1), "ShipManeuvering": ("rudder_order", 0.1),
         "NfadAutopilot": ("heading_setpoint", 0.5), "Disturbances": None}

WORKER = r"""
import json, sys
sys.path.insert(0, sys.argv[2])
from tests.fmus.host import Instance, capture_logs, messages, status_of
capture_logs()
inst = Instance(sys.argv[1], "long").initialize()
if json.loads(sys.argv[4]):
    inst.set(*json.loads(sys.argv[4]))
outputs = [v.name for v in inst.md.modelVariables if v.causality == "output" and v.type == "Real"]
before = inst.get_many(outputs)
report = {"refused": []}
for h in json.loads(sys.argv[3]):
    n = len(messages("long"))
    status = status_of(inst.slave.doStep, 0.0, h)
    report["refused"].append({"h": h, "status": status, "messages": [m[2] for m in messages("long")[n:]],
                              "unchanged": inst.get_many(outputs) == before})
report["normal"] = [status_of(inst.slave.doStep, 0.0, 0.1), status_of(inst.slave.doStep, 0.1, 100.0)]
report["moved_on"] = inst.get_many(outputs) != before
inst.close()
print(json.dumps(report))
"""


@pytest.fixture(scope="module")
def long_step_reports(built_fmus):
    reports = {}
    for name in UNIT:
        run = subprocess.run([sys.executable, "-c", WORKER, str(built_fmus[name]), str(REPO),
                              json.dumps(HUGE_STEPS), json.dumps(INPUT[name])], capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, f"{name}: exit {run.returncode}\n{run.stderr[-3000:]}"
        reports[name] = json.loads(run.stdout.splitlines()[-1])
    return reports


@pytest.mark.parametrize("name", sorted(UNIT))
def test_a_huge_step_is_refused_with_fmi2error_naming_h_the_internal_step_and_the_limit(
        long_step_reports, name):
    for refused in long_step_reports[name]["refused"]:
        assert refused["status"] == 3, refused  # fmi2Error
        text = " ".join(refused["messages"])
        assert f"h = {refused['h']:g} s" in text, text
        assert UNIT[name] in text and str(MAX_STEP_WORK) in text and "nothing changed" in text, text


@pytest.mark.parametrize("name", sorted(UNIT))
def test_after_a_refused_huge_step_nothing_changed_and_normal_steps_go_on(long_step_reports, name):
    report = long_step_reports[name]
    assert all(r["unchanged"] for r in report["refused"]), report
    assert report["normal"] == [0, 0] or (name == "Disturbances" and report["normal"][0] == 0
                                          and report["normal"][1] == 1), report
    assert report["moved_on"], report
