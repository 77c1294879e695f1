"""``fmicheck.check_fmu`` (``nfad check``) on our three FMUs, the project's C FMUs, and
broken copies of LinearNomotoShip (tests/fmicheck/broken): the C FMUs pass every check, so
each broken copy is reported with its own fault and nothing else."""
from __future__ import annotations

import dataclasses
import shutil

import pytest

from fmicheck import rules
from fmicheck.check import check_fmu, run_isolated
from fmicheck.report import BEHAVIOUR, REQUIRED
from tests.fmicheck.broken import VARIANTS, build

OURS = ["ShipPlant", "Disturbances", "NfadAutopilot"]


def failing(report, strength=None):
    return [r for r in report.rows if r["verdict"] == "fail" and (strength is None or r["strength"] == strength)]


def describe(rows):
    return [f"{r['check']}: {r['strength']}: {r['evidence'][:300]}" for r in rows]


@pytest.fixture(scope="module")
def broken(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed to build the broken C FMUs")
    out = tmp_path_factory.mktemp("broken_fmus")
    return {name: build(name, out) for name in VARIANTS}


@pytest.fixture(scope="module")
def reports(broken):
    """The full check of every broken FMU, once."""
    return {name: check_fmu(path) for name, path in broken.items()}


def soft_findings(report):
    """(check, strength) of every failure that is not required (the unbroken FMU's: NULL
    arguments to fmi2Instantiate accepted, undefined by the standard)."""
    return {(r["check"], r["strength"]) for r in failing(report) if r["strength"] != REQUIRED}


# ---------------------------------------------------------------------- our FMUs
@pytest.fixture(scope="module")
def ours(built_fmus):
    """name -> the full check of our FMU, made once."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = check_fmu(built_fmus[name])
        return cache[name]
    return get


@pytest.mark.parametrize("name", OURS)
def test_our_fmus_fail_no_required_check(ours, name):
    report = ours(name)
    assert report.load_error is None and len(report.rows) >= 16
    assert describe(failing(report, REQUIRED)) == [] and report.exit_code == 0
    assert describe(failing(report, BEHAVIOUR)) == []  # step independence, determinism, finite outputs
    checks = {r["check"]: r["verdict"] for r in report.rows}
    for check in ("communication-step independence", "determinism", "FMU state round trip",
                  "serialized FMU state round trip", "fmi2Reset equivalent to a fresh instance",
                  "two instances independent", "declared output dependencies (direct feedthrough)",
                  "declared InitialUnknowns dependencies", "outputs valid after initialization",
                  "legal sequences", "resource locations", "fmpy validation", "units on interface variables"):
        assert checks.get(check) == "pass", (check, describe(report.rows))


@pytest.mark.parametrize("name", OURS)
def test_the_quick_check_of_our_fmus_runs_the_quick_subset_and_passes(built_fmus, name):
    report = check_fmu(built_fmus[name], quick=True)
    assert report.exit_code == 0, describe(failing(report))
    assert {r["check"] for r in report.rows} >= {"fmpy validation", "legal sequences", "determinism",
                                                 "communication-step independence", "two instances independent"}
    assert not any(r["check"] in ("forbidden calls", "random walk", "resource locations") for r in report.rows)


# ---------------------------------------------------------------------- the project's C FMUs
@pytest.fixture(scope="module")
def c_reports(c_fmus):
    """name -> the full check of the project's C FMU (tests/thirdparty), made once."""
    return {name: check_fmu(path) for name, path in c_fmus.items()}


@pytest.mark.parametrize("name", ["LinearNomotoShip", "PlainPidAutopilot"])
def test_the_project_c_fmus_pass_every_check(c_reports, name):
    """Their state machine (tests/thirdparty/*/*.c) refuses what FMI 2.0 4.2.4 forbids,
    fmi2GetReal before fmi2EnterInitializationMode, status inquiries before stepping and
    a step past a defined stopTime (2.1.6) included; they answer fmi2Terminated."""
    report = c_reports[name]
    assert report.load_error is None and report.exit_code == 0, describe(failing(report, REQUIRED))
    # the only finding: they instantiate with a NULL instance name or resource location
    # (they read no resources), which 2.1.5 leaves to the master: "undefined"
    soft = [r for r in failing(report) if r["check"] != "resource locations"]
    assert describe(soft) == []
    for r in failing(report):
        assert r["strength"] == rules.UNDEFINED and {d["form"] for d in r["details"]} == {
            "NULL resource location", "NULL instance name"}, describe([r])
        assert all(d["outcome"] == "instantiated although the argument is NULL" for d in r["details"])
    checks = {r["check"]: r["verdict"] for r in report.rows}
    for check in ("legal sequences", "forbidden calls", "random walk",
                  "communication-step independence", "determinism", "FMU state round trip",
                  "fmi2Reset equivalent to a fresh instance", "two instances independent"):
        assert checks.get(check) == "pass", (check, describe(report.rows))


# ---------------------------------------------------------------------- broken C FMUs
def test_the_conformant_control_built_like_the_broken_copies_fails_nothing_required(reports):
    report = reports["Conformant"]
    assert report.exit_code == 0 and describe(failing(report, REQUIRED)) == []
    assert soft_findings(report) == {("resource locations", rules.UNDEFINED)}  # NULL arguments accepted
    assert len([r for r in report.rows if r["verdict"] == "pass"]) >= 12


def test_an_fmu_that_accepts_a_call_its_state_forbids_is_reported_as_such_and_nothing_else(reports):
    report = reports["AcceptsForbidden"]
    assert report.exit_code == 1
    bad = failing(report, REQUIRED)
    assert {r["check"] for r in bad} == {"forbidden calls", "random walk"}
    for r in bad:
        required = [d for d in r["details"] if d["strength"] == REQUIRED]
        assert required and all(d["action"] == "SetupExperiment" and d["finding"] == "forbidden call accepted"
                                for d in required), r["details"]
    states = {d["state"] for d in failing(report, REQUIRED)[0]["details"]}
    assert states == {rules.INITIALIZATION, rules.STEP_COMPLETE, rules.TERMINATED}
    assert soft_findings(report) == soft_findings(reports["Conformant"])


def test_an_fmu_whose_results_depend_on_the_communication_step_is_reported_as_such_and_nothing_else(reports):
    report = reports["StepDependent"]
    assert failing(report, REQUIRED) == [] and report.exit_code == 0
    assert dataclasses.replace(report, strict=True).exit_code == 1  # --strict counts it
    (row,) = failing(report, BEHAVIOUR)
    assert row["check"] == "communication-step independence"
    assert "tolerance 1e-06" in row["evidence"] and "step 0.5 s" in row["evidence"]
    assert soft_findings(report) - {(row["check"], BEHAVIOUR)} == soft_findings(reports["Conformant"])


def test_an_fmu_that_crashes_in_fmi2DoStep_is_reported_as_crashing_there_and_nothing_else(reports):
    report = reports["CrashesInDoStep"]
    assert report.exit_code == 1
    bad = failing(report, REQUIRED)
    behaviour = [r for r in bad if r["family"] == "behaviour"]
    assert len(behaviour) == 7  # every behaviour check steps, each in a new child process
    assert all(r["evidence"].startswith("crash in fmi2DoStep (exit status -11)") for r in behaviour)
    for r in bad:
        if r["family"] == "call sequences" and r["check"] != "resource locations":
            required = [d for d in r["details"] if d["strength"] == REQUIRED]
            assert required and all(d["action"] == "DoStep" and d["status"] == "crash" for d in required), r
    (forms,) = [r for r in bad if r["check"] == "resource locations"]
    assert all(d["outcome"].startswith("crash") for d in forms["details"] if d["strength"] == REQUIRED)
    assert {r["check"] for r in report.rows if r["family"] == "static"} <= {
        r["check"] for r in report.rows if r["verdict"] == "pass"}


def test_an_fmu_that_leaks_state_between_instances_and_across_reset_is_reported_as_such_and_nothing_else(reports):
    report = reports["LeaksState"]
    assert report.exit_code == 1
    bad = failing(report, REQUIRED)
    assert {r["check"] for r in bad} == {"fmi2Reset equivalent to a fresh instance", "two instances independent"}
    assert all("psi_deg" in r["evidence"] for r in bad)
    assert soft_findings(report) == soft_findings(reports["Conformant"])


def test_a_file_that_is_not_an_fmu_cannot_be_loaded(tmp_path):
    path = tmp_path / "notes.fmu"
    path.write_text("not a zip")
    report = check_fmu(path)
    assert report.exit_code == 2 and str(path) in report.load_error and report.rows == []


def test_an_fmu_that_hangs_in_fmi2DoStep_is_reported_as_a_hang_there_and_the_next_check_still_runs(tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed to build the broken C FMUs")
    path = build("HangsInDoStep", tmp_path)
    rows, load_error = run_isolated(path, ["determinism", "units"], timeout=3.0)
    assert load_error is None
    hang, units = rows
    assert hang["check"] == "determinism" and hang["verdict"] == "fail" and hang["strength"] == REQUIRED
    assert hang["evidence"] == "hang in fmi2DoStep (no answer in 3 s)"
    assert units["check"] == "units on interface variables" and units["verdict"] == "pass"
