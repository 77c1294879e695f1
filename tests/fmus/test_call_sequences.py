"""FMI 2.0 call sequences against the built FMUs (sections 2.1.3-2.1.6, 4.2.4), through
``fmicheck`` (which knows nothing of our components), every sequence in a child process:
the legal sequences are accepted, each call a state forbids is refused with fmi2Error,
a seeded random walk finds no crash, no hang, no forbidden call accepted and no legal call
refused.

CI runs a fixed set. ``NFAD_CALLSEQ_RANDOM=1`` explores more: ``NFAD_CALLSEQ_COUNT``
random walks per FMU (default 100), from ``NFAD_CALLSEQ_SEED`` (default 1),
``NFAD_CALLSEQ_LENGTH`` calls each (default 25).
"""
from __future__ import annotations

import math
import os

import pytest
from fmpy.fmi1 import FMICallException

from fmicheck import rules, sequences
from fmicheck.driver import Driver
from tests.fmus.host import Instance, capture_logs, messages, restore_logs
from tests.thirdparty.build import SOURCES, build_c_fmu

OURS = ["ShipPlant", "Disturbances", "NfadAutopilot"]
# start values with which our FMUs' first doStep fails (the fault-injection parameters)
RECIPES = {rules.STEP_FAILED: {"fault_time": 0.0, "fault_kind": "discard"},
           rules.ERROR: {"fault_time": 0.0, "fault_kind": "error"}}
EXPLORE = os.environ.get("NFAD_CALLSEQ_RANDOM") == "1"
COUNT = int(os.environ.get("NFAD_CALLSEQ_COUNT", "100")) if EXPLORE else 6
SEED = int(os.environ.get("NFAD_CALLSEQ_SEED", "1"))
LENGTH = int(os.environ.get("NFAD_CALLSEQ_LENGTH", "25"))

# pythonfmu 0.7.0 answers fmi2GetRealStatus / fmi2GetBooleanStatus in its C++ layer without
# calling Python, with fmi2OK in every state: only the C status shim can refuse them
# (test_status_inquiries_are_refused_outside_the_states_that_allow_them)
STATUS_OUTSIDE_STEPPING = {(action, state) for action in rules.STATUS_INQUIRIES
                           for state in (rules.INSTANTIATED, rules.INITIALIZATION, rules.ERROR)}
NEEDS_SHIM = "needs the shim branch: "
NEEDS_SHIM_CHANGE = "needs a change in the C status shim (not on the shim branch's list): "


def known_shim_finding(verdict) -> bool:
    return (rules.base(verdict.action), verdict.state) in STATUS_OUTSIDE_STEPPING


def describe(verdicts):
    return [f"{v.sequence}: {v.action} in {v.state} -> {v.status}: {v.finding} ({v.strength}) "
            f"{v.messages[:1]}" for v in verdicts]


@pytest.fixture(scope="module")
def thirdparty_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("thirdparty_callseq")
    return {path.stem: path for path in (build_c_fmu(src, out) for src in SOURCES)}


# ---------------------------------------------------------------------- legal sequences
@pytest.mark.parametrize("name", OURS)
def test_every_legal_sequence_is_accepted_call_by_call(built_fmus, name):
    report = sequences.check_legal(built_fmus[name])
    assert report.sequences == len(sequences.LEGAL) and report.calls > 100
    assert describe(report.failures()) == []


def test_the_legal_sequences_survive_on_the_third_party_c_fmus(thirdparty_fmus):
    for path in thirdparty_fmus.values():
        report = sequences.check_legal(path)
        assert describe(report.failures(required_only=True)) == []


# ---------------------------------------------------------------------- forbidden calls
@pytest.mark.parametrize("state", rules.STATES)
@pytest.mark.parametrize("name", OURS)
def test_each_call_the_state_forbids_is_refused_with_fmi2Error(built_fmus, name, state):
    probes = {k: v for k, v in sequences.forbidden_probes(built_fmus[name], RECIPES).items()
              if k.endswith(" in " + state)}
    assert probes, f"no forbidden call probed in {state}"
    report = sequences.run(built_fmus[name], probes, together=True)
    forbidden = [v for v in report.verdicts if v.expected == "refuse"]
    assert len(forbidden) == len(probes)  # every probe reached its state and made its call
    assert all(v.state == state for v in forbidden)
    assert describe([v for v in report.failures() if not known_shim_finding(v)]) == []


@pytest.mark.parametrize("name", OURS)
def test_status_inquiries_are_refused_outside_the_states_that_allow_them(built_fmus, name):
    probes = {k: v for k, v in sequences.forbidden_probes(built_fmus[name], RECIPES).items()
              if k.split(" in ")[0] in rules.STATUS_INQUIRIES}
    report = sequences.run(built_fmus[name], probes, together=True)
    # the shim refuses them before fmi2ExitInitializationMode (pythonfmu 0.7.0 answers fmi2OK in
    # every state, in C++); in the error state the standard leaves them undefined
    assert len(probes) == 2 * 3 and describe(report.failures(required_only=True)) == []


# ---------------------------------------------------------------------- random walk
@pytest.mark.parametrize("name", OURS)
def test_a_seeded_random_walk_finds_no_crash_no_forbidden_call_accepted_no_legal_call_refused(built_fmus, name):
    report = sequences.check_random(built_fmus[name], COUNT, SEED, LENGTH)
    assert report.sequences == COUNT and report.calls >= COUNT * LENGTH // 2
    assert sum(v.expected == "refuse" for v in report.verdicts) > 0  # forbidden calls were made
    assert describe([v for v in report.failures() if not known_shim_finding(v)]) == []


def test_a_seeded_random_walk_neither_crashes_nor_hangs_the_third_party_c_fmus(thirdparty_fmus):
    for path in thirdparty_fmus.values():
        report = sequences.check_random(path, COUNT, SEED, LENGTH)
        assert [v for v in report.verdicts if v.expected == "no crash"] == []


def test_the_random_walk_is_the_same_for_the_same_seed_and_differs_for_another(built_fmus):
    import fmpy
    md = fmpy.read_model_description(str(built_fmus["ShipPlant"]))
    assert sequences.random_walk(md, 7) == sequences.random_walk(md, 7)
    assert sequences.random_walk(md, 7) != sequences.random_walk(md, 8)


# ---------------------------------------------------------------------- single rules
@pytest.fixture
def logs():
    capture_logs()
    yield
    restore_logs()


def test_a_forbidden_call_is_refused_with_a_message_naming_the_call_and_the_state(built_fmus, logs):
    ship = Instance(built_fmus["ShipPlant"], "sequence_ship")
    try:
        ship.initialize()
        ship.slave.doStep(0.0, 0.1)
        with pytest.raises(FMICallException) as refused:
            ship.slave.enterInitializationMode()
        assert refused.value.status == 3
        text = messages("sequence_ship", 3)[-1][2]
        assert "fmi2EnterInitializationMode" in text and "stepComplete" in text
        with pytest.raises(FMICallException):  # a fixed parameter cannot change mid-run either
            ship.set("length", 100.0)
        assert ship.get("length") != 100.0
        ship.slave.doStep(0.1, 0.1)  # nothing was re-initialized: the run goes on
    finally:
        ship.close()


def test_doStep_past_a_defined_stopTime_is_refused_and_changes_nothing(built_fmus, logs):
    ship = Instance(built_fmus["ShipPlant"], "stop_ship")
    try:
        ship.slave.setupExperiment(startTime=0.0, stopTime=0.3)
        ship.slave.enterInitializationMode()
        ship.set("rudder_order", math.radians(10.0))
        ship.slave.exitInitializationMode()
        for k in range(3):
            ship.slave.doStep(k * 0.1, 0.1)  # 0.1 * 3 ends at stopTime within rounding
        before = ship.get("heading")
        with pytest.raises(FMICallException) as refused:
            ship.slave.doStep(0.3, 0.1)
        assert refused.value.status == 3
        assert "stopTime" in messages("stop_ship", 3)[-1][2]
        assert ship.get("heading") == before
    finally:
        ship.close()


def _records(fmu, actions, **run):
    records, rc = sequences.run_child(fmu, [dict(run, start_values=run.pop("start_values", {}),
                                                 actions=actions)])
    assert rc == 0, records
    return [r for r in records if "action" in r]


@pytest.mark.parametrize("name", OURS)
def test_garbage_serialized_state_is_refused_with_fmi2Error_and_the_instance_goes_on(built_fmus, name):
    records = _records(built_fmus[name], sequences.SETUP + ["DoStep", "DeSerializeGarbage", "DoStep", "GetReal",
                                                             "Terminate", "FreeInstance"])
    garbage = records[4]
    assert garbage["action"] == "DeSerializeGarbage" and garbage["status"] == 3
    # the shim checks the header of serialized bytes before Python sees them (fmi_shim/README.md)
    assert "not an FMU state serialized by this FMU" in " ".join(garbage["messages"])
    assert [r["status"] for r in records[5:]] == [0, 0, 0, 0]


def test_fmi2Terminated_stays_false_after_a_refused_doStep(built_fmus):
    records = _records(built_fmus["ShipPlant"], ["SetupExperiment:stop", "EnterInitializationMode",
                                                 "ExitInitializationMode"] + ["DoStep"] * 5 + [
        "DoStepPastStopTime", "GetBooleanStatusTerminated", "FreeInstance"])
    assert records[8]["action"] == "DoStepPastStopTime" and records[8]["status"] == 3
    assert records[9]["status"] == 0 and records[9]["value"] is False


def test_fmi2Terminated_is_false_after_fmi2Reset_following_a_discarded_step(built_fmus):
    records = _records(built_fmus["ShipPlant"], sequences.SETUP + [
        "DoStep", "Terminate", "Reset"] + sequences.SETUP + ["DoStep", "GetBooleanStatusTerminated", "FreeInstance"],
        start_values={"fault_time": 0.0, "fault_kind": "discard"})
    assert records[3]["status"] == 2  # the discarded step
    assert records[-2]["status"] == 0 and records[-2]["value"] is False


def test_fmi2FreeFMUstate_sets_the_pointer_to_NULL(built_fmus):
    records = _records(built_fmus["Disturbances"], ["GetFMUstate", "FreeFMUstate", "FreeInstance"])
    assert records[1]["status"] == 0 and records[1]["pointer_nulled"] is True


def test_a_string_that_is_not_UTF_8_is_refused_with_fmi2Error(built_fmus):
    records = _records(built_fmus["ShipPlant"], ["SetStringNotUtf8", "SetupExperiment", "EnterInitializationMode",
                                                  "ExitInitializationMode", "DoStep", "FreeInstance"])
    assert [r["status"] for r in records] == [3, 0, 0, 0, 0, 0]


@pytest.mark.parametrize("name", OURS)
def test_every_resource_location_form_of_rfc_8089_and_null_arguments_are_handled(built_fmus, name):
    outcome = sequences.check_instantiation(built_fmus[name])
    assert {form: result for form, result in outcome.items() if result not in ("ok", "NULL, as required")} == {}


def test_the_c_fmus_accept_every_resource_location_form(thirdparty_fmus):
    forms = {k: v for k, v in sequences.INSTANTIATION_FORMS.items() if not v.get("expect_null")}
    for path in thirdparty_fmus.values():
        assert set(sequences.check_instantiation(path, forms).values()) == {"ok"}, path


def test_a_driver_records_each_call_with_its_status(built_fmus):
    """The driver itself: a refused call is reported, nothing is hidden."""
    driver = Driver(built_fmus["ShipPlant"], instance_name="driver_probe")
    try:
        assert driver.do("GetReal")["status"] == 3  # not in instantiated
        assert [driver.do(a)["status"] for a in sequences.SETUP] == [0, 0, 0]
        record = driver.do("DoStep")
        assert record["status"] == 0 and record["time"] == 0.0
        assert driver.do("FreeInstance")["status"] == 0
        assert driver.do("DoStep")["status"] is None  # nothing is called after the free
    finally:
        driver.cleanup()
