"""The course_change loop exported as one container FMU by fmu-manipulation-toolbox 2.0
(``fmucontainer``'s Python API, cosim/interop/fmucontainer.py), FMI 2.0 and FMI 3.0, run
in fmpy 0.3.32 and compared with our master's run of the same scenario, signal by signal.

Measured over 300 s at 0.1 s (docs/container-and-cross-check.md): FMI 2.0 and FMI 3.0
alike, every signal equals our master's bit for bit at every row but the last (3000 of
3001 rows: heading, heading_measured, rudder order, energy... 0.0); at the last row our
master's last step ends exactly at the stop time (300 - 299.9 = 0.1 + 2.3e-14 s) while
the container steps 0.1 s: position 4.5e-13 m, rudder angle 1.4e-17 rad, yaw rate 2.2e-19
rad/s, heading 0.0. The tolerance asserted is 1e-12 (relative above 1) on every signal;
the heading must be equal at every row but the last. Gauss-Seidel (the toolbox's
sequential mode) equals our master's Gauss-Seidel in the same way, in both orders tried.
"""
import math
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.interop import container, fmucontainer
from tests.support import REPO

STOP = 300.0
TOLERANCE = 1e-12  # container vs our master, every signal (relative above 1)
FMUTOOL = shutil.which("fmutool", path=str(Path(sys.executable).parent)) or shutil.which("fmutool")


def course_change(stop=STOP, **changes):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml").model_copy(update={"stop_time": stop})
    if not changes:
        return sc
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    for dotted, value in changes.items():
        *path, key = dotted.split("/")
        place = data
        for part in path:
            place = place.setdefault(part, {})
        place[key] = value
    return scenario_mod.from_dict(data, "course_change (changed)", None)


def master(sc, fmus, out):
    return read_csv(simulation.run(sc, fmus=fmus, out=out).result_csv)


def deviations(theirs, ours):
    """{signal: (max |difference| over every row but the last, at the last row)}."""
    assert np.array_equal(theirs["time"], ours["time"])
    return {name: (float(np.max(np.abs(theirs[name][:-1] - ours[name][:-1]))),
                   float(abs(theirs[name][-1] - ours[name][-1])))
            for name in theirs if name != "time"}


def assert_equal_to_master(theirs, ours, label):
    for name, (before_last, last) in deviations(theirs, ours).items():
        print(f"{label}: {name}: container vs cosim {before_last:.3g} (last row {last:.3g})")
        scale = max(1.0, float(np.max(np.abs(ours[name]))))
        assert max(before_last, last) <= TOLERANCE * scale, name
    assert np.array_equal(theirs["ship.heading"][:-1], ours["ship.heading"][:-1])


@pytest.fixture(scope="module")
def runs(fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fmucontainer")
    sc = course_change()
    built = {fmi: fmucontainer.export(sc, fmus, tmp / f"course_change_fmi{fmi}.fmu", fmi=fmi) for fmi in (2, 3)}
    return {"scenario": sc, "master": master(sc, fmus, tmp / "master"), "tmp": tmp,
            "fmu": {fmi: fmu for fmi, (fmu, _) in built.items()},
            "skipped": {fmi: skipped for fmi, (_, skipped) in built.items()},
            "fmpy": {fmi: container.run_in_fmpy(fmu) for fmi, (fmu, _) in built.items()}}


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_toolbox_container_is_a_valid_cs_fmu_of_its_fmi_version_with_the_loop_inside(runs, fmi):
    fmu = runs["fmu"][fmi]
    assert validate_fmu(str(fmu)) == []
    assert runs["skipped"][fmi] == ["metrics (evaluate them on the importer's results)"]
    md = read_model_description(str(fmu))
    assert md.fmiVersion == f"{fmi}.0" and md.coSimulation.modelIdentifier == "course_change"
    real = "Real" if fmi == 2 else "Float64"
    variables = {v.name: v for v in md.modelVariables}
    setpoint = variables["autopilot.heading_setpoint"]  # the t0 event, as the start of a container input
    assert setpoint.causality == "input" and float(setpoint.start) == pytest.approx(math.radians(50.0))
    assert setpoint.type == real and setpoint.unit == "rad"
    assert variables["autopilot.steering_step"].causality == "parameter"
    assert float(variables["autopilot.steering_step"].start) == 8.0 and variables["autopilot.steering_step"].unit == "s"
    assert variables["autopilot.mode"].start == "nfad"  # the toolbox writes "\nnfad"
    logged = [name for name in runs["master"] if name != "time"]
    assert [v.name for v in md.modelVariables if v.causality == "output"] == logged
    assert variables["ship.heading"].unit == "rad" and variables["autopilot.energy_J"].unit == "deg2"
    assert {u.name for u in md.unitDefinitions} >= {"rad", "rad/s", "m", "s", "deg2"}
    # each link's buffer is a local variable named apart from the container's outputs
    assert variables["links.ship.heading"].causality == "local"
    assert len([v for v in md.modelVariables if v.causality == "local"]) == len(runs["scenario"].connections)
    lines = fmucontainer.read_configuration(fmu)
    assert lines[lines.index("# Container flags <MT> <Profiling> <Sequential>") + 1] == "0 0 0"
    assert container.fixed_step(fmu) == 0.1


@pytest.mark.skipif(not FMUTOOL, reason="fmutool (fmu-manipulation-toolbox) not on PATH")
@pytest.mark.parametrize("fmi", [2, 3])
def test_fmutool_finds_the_toolbox_container_compliant_with_its_fmi_version(runs, fmi):
    proc = subprocess.run([FMUTOOL, "-input", str(runs["fmu"][fmi]), "-check"], capture_output=True, text=True,
                          timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert f"compliant with FMI-{fmi}.0" in out and f"No semantic error against the FMI-{fmi} standard" in out, out
    assert "ERROR" not in out and "WARNING" not in out, out


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_toolbox_container_run_in_fmpy_equals_our_master_signal_by_signal(runs, fmi):
    ours, theirs = runs["master"], runs["fmpy"][fmi]
    assert theirs.keys() == ours.keys() and len(theirs["time"]) == round(STOP / 0.1) + 1
    assert_equal_to_master(theirs, ours, f"FMI {fmi}")
    assert np.ptp(theirs["ship.heading"]) > 0.8  # the course change happened
    # the first order reaches the ship during the first step in both
    assert ours["ship.rudder_angle"][1] > 0.008 and theirs["ship.rudder_angle"][1] == ours["ship.rudder_angle"][1]
    # heading_measured is the ship's own output at the end of its step, as our master logs it
    assert np.array_equal(theirs["ship.heading_measured"], ours["ship.heading_measured"])


def test_the_fmi2_and_fmi3_toolbox_containers_run_alike(runs):
    a, b = runs["fmpy"][2], runs["fmpy"][3]
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_the_fmi2_toolbox_container_runs_alike_in_ecos(runs):
    pytest.importorskip("ecospy")
    ecos = container.run_in_ecos(runs["fmu"][2], stop_time=30.0)
    fmpy_run = runs["fmpy"][2]
    for name in ecos:
        assert np.array_equal(ecos[name], fmpy_run[name][:301]), name


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_hosts_values_reach_the_components_where_the_toolbox_runtime_lets_them(runs, fmi):
    """The toolbox's runtime sets the scenario's values (its START rules) on the components
    in fmi2SetupExperiment and again, for inputs, in fmi2EnterInitializationMode (FMI 3:
    both inside fmi3EnterInitializationMode): a host's value set before initialization is
    overwritten, except an FMI 2 parameter set after fmi2SetupExperiment (as fmpy does);
    an input set while stepping reaches its component."""
    fmu, outputs = runs["fmu"][fmi], ["ship.heading", "autopilot.steering_operations"]
    base = container.run_in_fmpy(fmu, stop_time=100.0, outputs=outputs)
    six = container.run_in_fmpy(fmu, stop_time=100.0, outputs=outputs, start_values={"autopilot.steering_step": 6.0})
    operations = (base["autopilot.steering_operations"][-1], six["autopilot.steering_operations"][-1])
    assert operations == ((13.0, 17.0) if fmi == 2 else (13.0, 13.0))  # every 8 s vs every 6 s over 100 s
    before = container.run_in_fmpy(fmu, stop_time=100.0, outputs=outputs,
                                   start_values={"autopilot.heading_setpoint": math.radians(20.0)})
    assert np.array_equal(before["ship.heading"], base["ship.heading"])  # overwritten by the t0 event's 50 deg
    signal = np.array([(0.0, math.radians(20.0)), (100.0, math.radians(20.0))],
                      dtype=[("time", float), ("autopilot.heading_setpoint", float)])
    driven = fmpy.simulate_fmu(str(fmu), stop_time=100.0, output_interval=0.1, step_size=0.1, output=["ship.heading"],
                               input=signal, validate=False)
    assert driven["ship.heading"][-1] < base["ship.heading"][-1] - math.radians(15.0)


def test_the_toolbox_multi_threaded_mode_runs_the_loop_bit_for_bit_alike(runs, fmus, tmp_path):
    """One thread per component (the toolbox's -mt): our pythonfmu FMUs call into Python
    under its GIL; measured 3 of 3 runs of 300 s and 5 of 5 of this test identical."""
    fmu, _ = fmucontainer.export(runs["scenario"].model_copy(update={"stop_time": 60.0}), fmus,
                                 tmp_path / "mt.fmu", fmi=3, threads=True)
    lines = fmucontainer.read_configuration(fmu)
    assert lines[lines.index("# Container flags <MT> <Profiling> <Sequential>") + 1] == "1 0 0"
    threaded = container.run_in_fmpy(fmu)
    for name in threaded:
        assert np.array_equal(threaded[name], runs["fmpy"][3][name][:601]), name


@pytest.mark.parametrize("order", [["disturbances", "ship", "autopilot"], ["autopilot", "ship", "disturbances"]])
def test_gauss_seidel_is_the_toolbox_sequential_mode_and_equals_our_master(fmus, tmp_path, order, runs):
    sc = course_change(60.0, algorithm="gauss_seidel", order=order)
    ours = master(sc, fmus, tmp_path / "master")
    # Gauss-Seidel differs from Jacobi here (the loop would not tell the two apart otherwise)
    assert np.max(np.abs(ours["ship.heading"] - runs["master"]["ship.heading"][:601])) > 1e-4
    for fmi in (2, 3):
        fmu, _ = fmucontainer.export(sc, fmus, tmp_path / f"gs{fmi}.fmu", fmi=fmi)
        lines = fmucontainer.read_configuration(fmu)
        assert lines[lines.index("# Container flags <MT> <Profiling> <Sequential>") + 1] == "0 0 1"
        assert [line.split()[0] for line in lines if line.endswith(".fmu 2 0")] == [f"{n}.fmu" for n in order]
        assert_equal_to_master(container.run_in_fmpy(fmu), ours, f"Gauss-Seidel {order}, FMI {fmi}")
    with pytest.raises(container.ContainerError, match="algorithm 'gauss_seidel': fmpy's container FMU"):
        container.export(sc, fmus, tmp_path / "fmpy.fmu")


def test_a_string_parameter_reaches_its_component_through_the_toolbox_container(fmus, tmp_path, runs):
    sc = course_change(60.0, **{"components/autopilot/parameters/mode": "pid"})
    ours = master(sc, fmus, tmp_path / "master")
    assert np.max(np.abs(ours["ship.heading"] - runs["master"]["ship.heading"][:601])) > 1e-2  # pid is not nfad
    fmu, _ = fmucontainer.export(sc, fmus, tmp_path / "pid.fmu", fmi=3)
    assert {v.name: v for v in read_model_description(str(fmu)).modelVariables}["autopilot.mode"].start == "pid"
    assert_equal_to_master(container.run_in_fmpy(fmu), ours, "mode pid, FMI 3")


def test_a_boolean_parameter_is_set_inside_an_fmi3_container_and_exposed_in_an_fmi2_one(fmus, tmp_path):
    changes = {"components/disturbances/parameters/current_speed": 0.5,
               "components/disturbances/parameters/current_direction": 1.0,
               "components/disturbances/parameters/current_moment_in_rudder": True}
    sc = course_change(30.0, **changes)
    ours = master(sc, fmus, tmp_path / "master")
    without = master(course_change(30.0, **{**changes, "components/disturbances/parameters/current_moment_in_rudder":
                                            False}), fmus, tmp_path / "without")
    assert np.max(np.abs(ours["disturbances.disturbance_rudder"] - without["disturbances.disturbance_rudder"])) > 1e-4
    fmu3, skipped = fmucontainer.export(sc, fmus, tmp_path / "b3.fmu", fmi=3)
    assert any(s.startswith("parameter disturbances.current_moment_in_rudder") and "set inside to true" in s
               for s in skipped), skipped
    names3 = {v.name for v in read_model_description(str(fmu3)).modelVariables}
    assert "disturbances.current_moment_in_rudder" not in names3 and "disturbances.current_speed" in names3
    assert_equal_to_master(container.run_in_fmpy(fmu3), ours, "Boolean set inside, FMI 3")
    fmu2, skipped2 = fmucontainer.export(sc, fmus, tmp_path / "b2.fmu", fmi=2)
    variables2 = {v.name: v for v in read_model_description(str(fmu2)).modelVariables}
    assert variables2["disturbances.current_moment_in_rudder"].type == "Boolean"
    assert variables2["disturbances.current_moment_in_rudder"].start == "true"
    assert not any("current_moment_in_rudder" in s for s in skipped2)


def test_a_scenario_that_starts_later_runs_in_the_toolbox_container_as_in_our_master(fmus, tmp_path):
    """The toolbox's clock starts at the host's start time (fmpy's container starts at 0
    whatever fmi2SetupExperiment says, so that export refuses it)."""
    late = course_change(160.0, start_time=100.0,
                         events=[{"time": 100.0, "set": {"autopilot.heading_setpoint": {"value": 50.0, "unit": "deg"}}}])
    ours = master(late, fmus, tmp_path / "master")
    fmu, _ = fmucontainer.export(late, fmus, tmp_path / "late.fmu", fmi=3)
    assert float(read_model_description(str(fmu)).defaultExperiment.startTime) == 100.0
    theirs = container.run_in_fmpy(fmu)
    assert theirs["time"][0] == 100.0 and len(theirs["time"]) == 601
    assert_equal_to_master(theirs, ours, "start at 100 s, FMI 3")
    with pytest.raises(container.ContainerError, match="start_time 100: fmpy's container runtime's clock starts at 0"):
        container.export(late, fmus, tmp_path / "fmpy.fmu")
    signals = fmucontainer.run_scenario(late, fmus, fmi=2)
    assert np.array_equal(signals["ship.heading"], theirs["ship.heading"])


def test_what_the_toolbox_container_cannot_express_is_refused_by_name(fmus, tmp_path):
    swap = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    c_ship = swap.with_variant(next(v for v in swap.variants if v.label == "C ship"))
    with pytest.raises(container.ContainerError, match=r"connections\[0\] \(autopilot.rudder_order -> "
                                                       r"ship.delta_cmd_deg\): converts rad to deg"):
        fmucontainer.export(c_ship, fmus, tmp_path / "x.fmu", fmi=3)
    summed = scenario_mod.load(REPO / "scenarios" / "swap_summed.toml")
    master_adds = summed.with_variant(next(v for v in summed.variants if v.label == "the master adds the noise"))
    with pytest.raises(container.ContainerError, match=r"connections\[\d+\] \(ship.psi_deg \+ "
                                                       r"disturbances.heading_disturbance -> .*\): a signal block"):
        fmucontainer.export(master_adds, fmus, tmp_path / "x.fmu", fmi=2)
    multi = course_change(20.0, **{"components/autopilot/step": 0.5})
    with pytest.raises(container.ContainerError, match=r"components.autopilot.step 0.5 s differs from the base step"):
        fmucontainer.export(multi, fmus, tmp_path / "x.fmu", fmi=3)
    gauss = course_change(20.0, algorithm="gauss_seidel")
    with pytest.raises(container.ContainerError, match="cannot also step them in parallel threads"):
        fmucontainer.export(gauss, fmus, tmp_path / "x.fmu", fmi=2, threads=True)
    with pytest.raises(container.ContainerError, match="FMI version 4"):
        fmucontainer.export(course_change(20.0), fmus, tmp_path / "x.fmu", fmi=4)
    with pytest.raises(container.ContainerError, match="ship.rudder_order is fed by a connection"):
        fmucontainer.export(course_change(20.0), fmus, tmp_path / "x.fmu", inputs=["ship.rudder_order"])
    with pytest.raises(container.ContainerError, match="'links.ship.heading'.*local variable of a link"):
        fmucontainer.export(course_change(20.0), fmus, tmp_path / "x.fmu", outputs={"links.ship.heading": "ship.heading"})
    with pytest.raises(container.ContainerError, match="is the FMU of a component"):
        fmucontainer.export(course_change(20.0), fmus, fmus / "ShipPlant.fmu")
    assert not (tmp_path / "x.fmu").exists()
