"""The course_change loop exported as one container FMU (fmpy.container_fmu), run by fmpy
and by ecos, compared with our master's run of the same scenario, signal by signal.

Measured over 300 s (see docs/container-and-cross-check.md):
- fmpy and ecos run the container bit for bit alike (0.0 on every signal);
- against our master: every signal agrees to 1e-12 (heading 0 rad): the container's
  coupling is Jacobi with a delay of one internal step per connection, as our default,
  once its connection copies are ordered 'step_end'. This needs our FMUs to compute
  their outputs in initialization mode (FMI 2.0: InitialUnknowns with initial =
  calculated), because the container copies its connections once while its components
  are still there: before they did, the first order (35 deg) and disturbance (-1.6 deg)
  reached the ship one step late and the heading differed by 1.5e-3 rad;
- the container's heading_measured is read after the connection copy, so it already
  includes the new heading disturbance: it equals our master's heading +
  heading_disturbance (1.5e-16), not our logged heading_measured.
"""
import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim import cli
from cosim.core import model_description, simulation
from cosim.core import scenario as scenario_mod
from cosim.core.recorder import read_csv
from cosim.interop import container
from tests.support import REPO

pytest.importorskip("ecospy")

STOP = 300.0
TOLERANCE = 1e-12  # container vs our master, every signal (relative above 1)


def course_change(stop=STOP):
    return scenario_mod.load(REPO / "scenarios" / "course_change.toml").model_copy(update={"stop_time": stop})


@pytest.fixture(scope="module")
def runs(fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("container")
    sc = course_change()
    fmu, skipped = container.export(sc, fmus, tmp / "course_change.fmu")
    master = read_csv(simulation.run(sc, fmus=fmus, out=tmp / "master").result_csv)
    return {"scenario": sc, "fmu": fmu, "skipped": skipped, "master": master, "tmp": tmp,
            "fmpy": container.run_in_fmpy(fmu), "ecos": container.run(fmu, engine="ecos")}


def test_the_container_is_a_valid_fmi2_cs_fmu_with_the_loop_inside(runs):
    fmu = runs["fmu"]
    assert validate_fmu(str(fmu)) == []
    assert runs["skipped"] == ["metrics (evaluate them on the importer's results)"]
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "container_fmu"
    variables = {v.name: v for v in md.modelVariables}
    setpoint = variables["autopilot.heading_setpoint"]  # the t0 event, as a start value
    assert setpoint.causality == "input" and float(setpoint.start) == pytest.approx(math.radians(50.0))
    assert variables["autopilot.steering_step"].causality == "parameter"
    assert float(variables["autopilot.steering_step"].start) == 8.0
    assert variables["autopilot.mode"].start == "nfad"
    logged = [name for name in runs["master"] if name != "time"]
    assert [v.name for v in md.modelVariables if v.causality == "output"] == logged
    assert variables["ship.heading"].unit == "rad" and variables["autopilot.energy_J"].unit == "deg2"
    config = container.read_configuration(fmu)
    assert config["fixedStepSize"] == 0.1 and config["parallelDoStep"] is False
    assert [c["name"] for c in config["components"]] == ["disturbances", "ship", "autopilot"]
    assert {c["variableType"] for c in config["connections"]} == {"Float64"}  # not fmpy's "Real"
    assert len(config["connections"]) == len(runs["scenario"].connections)
    names = zipfile.ZipFile(fmu).namelist()
    assert "Container.zip" not in names  # shutil.make_archive zips its own output otherwise
    assert {"resources/ShipPlant/modelDescription.xml", "binaries/linux64/container_fmu.so"} <= set(names)


def test_fmpy_and_ecos_run_the_container_alike(runs):
    a, b = runs["fmpy"], runs["ecos"]
    assert a.keys() == b.keys() and len(a["time"]) == round(STOP / 0.1) + 1
    assert np.array_equal(a["time"], b["time"])
    for name in a:
        deviation = np.max(np.abs(a[name] - b[name]))
        print(f"{name}: fmpy vs ecos {deviation:.3g}")
        assert deviation <= 1e-15, name
    assert np.ptp(a["ship.heading"]) > 0.8  # the course change happened


@pytest.mark.parametrize("engine", ["fmpy", "ecos"])
def test_the_container_equals_our_master_signal_by_signal(runs, engine):
    ours, theirs = runs["master"], runs[engine]
    assert np.array_equal(theirs["time"], ours["time"])
    for name in theirs:
        if name == "time":
            continue
        expected = ours[name]
        if name == "ship.heading_measured":  # read after the copy of the new heading disturbance
            expected = ours["ship.heading"] + ours["disturbances.heading_disturbance"]
        deviation = np.max(np.abs(theirs[name] - expected))
        print(f"{engine}: {name}: container vs cosim {deviation:.3g}")
        assert deviation <= TOLERANCE * max(1.0, np.max(np.abs(expected))), name
    # the first order reaches the ship during the first step in both (the FMUs compute their
    # outputs in initialization mode, where the container copies its connections)
    assert ours["ship.rudder_angle"][1] > 0.008
    assert theirs["ship.rudder_angle"][1] == pytest.approx(ours["ship.rudder_angle"][1], abs=1e-15)


def test_file_order_of_the_copies_adds_feedthrough_and_changes_the_loop(runs, fmus, tmp_path):
    """In the scenario's order, disturbances -> ship.heading_disturbance is copied before
    ship.heading_measured -> autopilot: the autopilot sees the disturbance one step earlier."""
    ship = model_description.read(fmus / "ShipPlant.fmu").variables
    copies = [(c["srcComponent"], c["srcValueReferences"][0], c["dstComponent"], c["dstValueReferences"][0])
              for c in container.read_configuration(runs["fmu"])["connections"]]
    reads = next(i for i, c in enumerate(copies) if c[:2] == (1, ship["heading_measured"].value_reference))
    writes = next(i for i, c in enumerate(copies) if c[2:] == (1, ship["heading_disturbance"].value_reference))
    assert reads < writes  # 'step_end': the output as it was at the end of the step
    fmu, _ = container.export(course_change(60.0), fmus, tmp_path / "file_order.fmu", exchange="file")
    other = container.run_in_fmpy(fmu)
    deviation = np.max(np.abs(other["ship.heading"] - runs["fmpy"]["ship.heading"][:len(other["time"])]))
    print(f"exchange 'file' vs 'step_end': heading {deviation:.3g} rad over 60 s")
    assert deviation > 1e-6


def test_host_steps_are_whole_numbers_of_the_internal_step(runs):
    coarse = container.run_in_fmpy(runs["fmu"], stop_time=50.0, step=1.0)
    for name in coarse:
        assert np.array_equal(coarse[name], runs["fmpy"][name][:501:10]), name
    for run in (container.run_in_fmpy, container.run_in_ecos):
        with pytest.raises(ValueError, match="not a whole number of the container's fixed internal step"):
            run(runs["fmu"], stop_time=3.0, step=0.15)


def test_start_values_of_the_container_reach_the_components(runs):
    turned = container.run_in_fmpy(runs["fmu"], stop_time=100.0,
                                   start_values={"autopilot.heading_setpoint": math.radians(20.0)})
    default = runs["fmpy"]["ship.heading"][1000]
    assert turned["ship.heading"][-1] < default - math.radians(15.0)


def test_what_a_container_cannot_express_is_refused_by_name(fmus, tmp_path):
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    c_ship = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    with pytest.raises(container.ContainerError, match=r"connections\[0\] \(autopilot.rudder_order -> "
                                                       r"ship.delta_cmd_deg\): converts rad to deg"):
        container.export(c_ship, fmus, tmp_path / "x.fmu")
    data = course_change().model_dump(mode="python", by_alias=True, exclude={"source"})
    data["components"]["autopilot"]["step"] = 0.5
    data["algorithm"] = "gauss_seidel"
    bad = scenario_mod.from_dict(data, "multi-rate", None)
    with pytest.raises(container.ContainerError) as error:
        container.export(bad, fmus, tmp_path / "y.fmu")
    assert "components.autopilot.step 0.5 s" in str(error.value) and "algorithm 'gauss_seidel'" in str(error.value)
    with pytest.raises(container.ContainerError, match="ship.rudder_order is fed by a connection"):
        container.export(course_change(), fmus, tmp_path / "z.fmu", inputs=["ship.rudder_order"])
    with pytest.raises(container.ContainerError, match="has no variable 'headin'"):
        container.export(course_change(), fmus, tmp_path / "z.fmu", outputs={"psi": "ship.headin"})
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "z.fmu").exists()


def test_cli_exports_a_container(fmus, tmp_path, capsys):
    out = tmp_path / "steering.fmu"
    assert cli.main(["export-container", "steering_step", "--variant", "8 s", "--fmus", str(fmus),
                     "--out", str(out), "--output", "psi=ship.heading", "--output", "ship.rudder_angle"]) == 0
    md = read_model_description(str(out))
    assert [v.name for v in md.modelVariables if v.causality == "output"] == ["psi", "ship.rudder_angle"]
    assert "wrote" in capsys.readouterr().out
    assert cli.main(["export-container", "steering_step", "--variant", "9 s", "--fmus", str(fmus)]) == 2
    assert cli.main(["export-container", "swap", "--variant", "C ship", "--fmus", str(fmus),
                     "--out", str(tmp_path / "swap.fmu")]) == 2
    assert "converts" in capsys.readouterr().err


def test_run_scenario_is_the_container_as_one_more_engine(fmus):
    """What a cross-engine report calls: export + run, the master's column names."""
    sc = course_change(20.0)
    signals = container.run_scenario(sc, fmus, engine="ecos")
    assert signals["time"][-1] == 20.0 and len(signals["time"]) == 201
    assert {"ship.heading", "autopilot.rudder_order", "autopilot.energy_J"} <= signals.keys()
    with pytest.raises(ValueError, match="unknown engine 'libcosim'"):
        container.run_scenario(sc, fmus, engine="libcosim")


def test_different_fmus_with_the_same_file_name_are_kept_apart(fmus, tmp_path):
    """The runtime unpacks each FMU into resources/<file stem>: a Disturbances FMU named
    ShipPlant.fmu (another folder) must not land on the ship's."""
    import shutil
    (tmp_path / "alt").mkdir()
    shutil.copyfile(fmus / "Disturbances.fmu", tmp_path / "alt" / "ShipPlant.fmu")
    sc = course_change(20.0)
    components = dict(sc.components)
    components["disturbances"] = components["disturbances"].model_copy(
        update={"fmu": str(tmp_path / "alt" / "ShipPlant.fmu")})
    sc = sc.model_copy(update={"components": components})
    fmu, _ = container.export(sc, fmus, tmp_path / "clash.fmu")
    names = zipfile.ZipFile(fmu).namelist()
    assert "resources/disturbances/modelDescription.xml" in names
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "master").result_csv)
    theirs = container.run_in_fmpy(fmu, stop_time=20.0, step=0.1)
    assert np.max(np.abs(theirs["ship.heading"] - ours["ship.heading"])) <= 1e-12
    with pytest.raises(container.ContainerError, match="is the FMU of a component"):
        container.export(sc, fmus, fmus / "ShipPlant.fmu")
