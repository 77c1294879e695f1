"""Faults injected through the FMUs' own parameters (fault_time, fault_kind; see
components/fmi/fault.py): a run that an FMU stops mid-way leaves its partial CSV and
metadata and exits non-zero, whatever the kind of failure; a process killed by an
FMU leaves a readable CSV prefix."""
from __future__ import annotations

import csv
import json
import signal

import pytest

from cosim.core.instance import FmuCallError
from tests.support import REPO
from tests.support.cli import nfad

STATUS_OF_KIND = {"error": "Error", "discard": "Discard", "fatal": "Fatal"}


def fault_scenario(tmp_path, fmus_dir, kind: str, component: str = "ship", fault_time: float = 5.0,
                   stop_time: float = 20.0):
    """course_change with a fault in ``component``, over ``stop_time``."""
    text = (REPO / "scenarios" / "course_change.toml").read_text()
    text = text.replace("stop_time = 1000.0", f"stop_time = {stop_time}")
    fmu_name = {"ship": "ShipPlant", "disturbances": "Disturbances"}[component]
    line = f'fmu = "{{fmus}}/{fmu_name}.fmu"'
    assert line in text
    text = text.replace(line, f'{line}\nparameters = {{ fault_time = {fault_time}, fault_kind = "{kind}" }}')
    path = tmp_path / f"fault_{kind}.toml"
    path.write_text(text)
    return path


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.mark.parametrize("kind", ["error", "discard", "fatal"])
def test_a_failing_fmu_leaves_partial_results_metadata_and_exit_3(kind, tmp_path, fmus_dir):
    scenario = fault_scenario(tmp_path, fmus_dir, kind)
    out = tmp_path / "out"
    code, stdout, stderr = nfad("run", scenario, "--fmus", fmus_dir, "--out", out, "-q", "--no-plots")
    assert code == 3, (code, stderr)
    assert "Traceback (most recent call last)" not in stderr
    assert f"FMU instance 'ship': fmi2DoStep at t = 5 s returned {STATUS_OF_KIND[kind]}" in stderr, stderr
    header, rows = read(out / "course_change.csv")
    times = [float(r[0]) for r in rows]
    assert times[0] == 0.0 and times[-1] == 5.0 and len(rows) == 51  # every step up to the fault
    assert all(len(r) == len(header) for r in rows)
    meta = json.loads((out / "course_change.metadata.json").read_text())
    assert meta["status"] == "failed" and meta["time_reached"] == 5.0 and meta["rows"] == 51
    assert "'ship'" in meta["error"] and "fmi2DoStep" in meta["error"]
    if kind == "error":
        assert "injected fault (error) at t = 5.0 s" in stderr  # the FMU's own message is passed on


def test_a_fault_in_a_second_fmu_names_that_one(tmp_path, fmus_dir):
    scenario = fault_scenario(tmp_path, fmus_dir, "error", component="disturbances", fault_time=2.5)
    code, _, stderr = nfad("run", scenario, "--fmus", fmus_dir, "--out", tmp_path / "out", "-q", "--no-plots")
    assert code == 3 and "FMU instance 'disturbances': fmi2DoStep at t = 2.5 s returned Error" in stderr, stderr


def test_a_negative_fault_time_never_fires_and_a_bad_kind_is_refused(tmp_path, fmus_dir):
    scenario = fault_scenario(tmp_path, fmus_dir, "error", fault_time=-1.0, stop_time=3.0)
    code, _, stderr = nfad("run", scenario, "--fmus", fmus_dir, "--out", tmp_path / "ok", "-q", "--no-plots")
    assert code == 0, stderr
    scenario = fault_scenario(tmp_path, fmus_dir, "explode", stop_time=3.0)
    code, _, stderr = nfad("run", scenario, "--fmus", fmus_dir, "--out", tmp_path / "bad", "-q", "--no-plots")
    # refused by the FMU during initialization: bad input (exit 2), printed once
    assert code == 2 and "fault_kind" in stderr and "explode" in stderr, stderr
    assert stderr.count("refused fault_kind") == 1 and not (tmp_path / "bad").exists(), stderr


def test_an_fmu_that_aborts_its_host_leaves_a_readable_csv_prefix(tmp_path, fmus_dir):
    """A crash kills the host process (pythonfmu FMUs run inside it): no cleanup runs,
    but the rows flushed so far (every 0.5 s of wall time at most) stay readable."""
    scenario = fault_scenario(tmp_path, fmus_dir, "abort", fault_time=30.0, stop_time=60.0)
    out = tmp_path / "out"
    code, _, stderr = nfad("run", scenario, "--fmus", fmus_dir, "--out", out, "-q", "--no-plots")
    assert code in (-signal.SIGABRT, 128 + signal.SIGABRT), (code, stderr)
    assert "injected fault (abort)" in stderr
    header, rows = read(out / "course_change.csv")
    assert header[0] == "time" and all(len(r) == len(header) for r in rows[:-1])
    times = [float(r[0]) for r in rows[:-1]]
    assert len(times) > 0 and all(abs(t - 0.1 * k) < 1e-9 for k, t in enumerate(times))
    meta = json.loads((out / "course_change.metadata.json").read_text())
    assert meta["status"] == "running"  # what a killed run leaves: it never got to say more


def test_the_fault_parameters_are_in_every_fmu_and_refuse_a_late_change(fmus_dir, tmp_path):
    from cosim.core import model_description
    from cosim.core.instance import Instance
    for name in ("ShipPlant", "Disturbances", "NfadAutopilot"):
        fmu = model_description.read(fmus_dir / f"{name}.fmu")
        assert fmu.variables["fault_time"].causality == "parameter"
        assert fmu.variables["fault_time"].unit == "s"
        assert fmu.variables["fault_kind"].type == "String"
    fmu = model_description.read(fmus_dir / "ShipPlant.fmu")
    ship = Instance("ship", fmu, tmp_path / "work")
    try:
        ship.setup(0.0, 10.0)
        ship.exit_initialization()
        with pytest.raises(FmuCallError, match="fault_time"):  # fixed: only before initialization ends
            ship.set("Real", [fmu.variables["fault_time"].value_reference], [1.0])
    finally:
        ship.close()
