"""ShipManeuvering.fmu (the 3-DOF MMG ship) gives the FMU guarantees every FMU of the
project gives, checked through fmpy (a real FMI host)."""
from __future__ import annotations

import math
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from tests.fmus.host import Instance, capture_logs, messages, restore_logs, status_of
from tests.support.chost import build_host, run_host, vr
from tests.support.step_independence import largest_differences

DEG = math.pi / 180.0
KNOT = 1852.0 / 3600.0
ERROR = 3
NAME = "ShipManeuvering"
INPUTS = {"rudder_order": 20 * DEG, "disturbance_rudder": 1 * DEG, "wind_yaw_moment": 2e5}
OUTPUTS = ["heading", "heading_measured", "yaw_rate", "surge_speed", "sway_velocity", "position_north",
           "position_east", "rudder_angle"]


@pytest.fixture(scope="module", autouse=True)
def logs():
    capture_logs()
    yield
    restore_logs()


@pytest.fixture(scope="module")
def path(built_fmus):
    return built_fmus[NAME]


def _run(fmu, start, stop, h, inputs):
    for name, value in inputs.items():
        fmu.set(name, value)
    for k in range(round(start / h), round(stop / h)):
        fmu.slave.doStep(k * h, h)


def test_fmpy_validation_reports_no_problem(path):
    assert validate_fmu(str(path)) == []


def test_model_description_declares_the_interface_with_units(path):
    md = fmpy.read_model_description(str(path))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    variables = {v.name: v for v in md.modelVariables}
    for name in OUTPUTS:
        assert variables[name].causality == "output"
    assert variables["rudder_order"].causality == "input" and variables["rudder_order"].unit == "rad"
    for name, unit in (("wind_force_x", "N"), ("wind_force_y", "N"), ("wind_yaw_moment", "N.m"),
                       ("wave_yaw_moment", "N.m"), ("current_velocity_north", "m/s"),
                       ("heading_disturbance", "rad")):
        assert variables[name].causality == "input" and variables[name].unit == unit
    assert variables["length"].causality == "parameter" and float(variables["length"].start) == 189.0
    assert variables["loading_condition"].start == "ballast"
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real" and v.causality in ("input", "output"):
            assert v.unit in units, v.name
    assert {u.variable.name for u in md.initialUnknowns} >= set(OUTPUTS)


def test_outputs_after_initialization_start_at_the_approach_speed(path):
    fmu = Instance(path, "init")
    try:
        fmu.initialize({"initial_heading": 0.3, "heading_disturbance": 0.01})
        assert fmu.get("surge_speed") == pytest.approx(17.26 * KNOT)
        assert fmu.get("sway_velocity") == 0.0 and fmu.get("yaw_rate") == 0.0
        assert fmu.get("heading") == pytest.approx(0.3)
        assert fmu.get("heading_measured") == pytest.approx(0.31)
        assert fmu.get("propeller_speed") > 0.0
    finally:
        fmu.close()


def test_a_straight_course_keeps_the_approach_speed(path):
    fmu = Instance(path, "straight")
    try:
        fmu.initialize()
        _run(fmu, 0.0, 200.0, 1.0, {})
        assert fmu.get("surge_speed") == pytest.approx(17.26 * KNOT, rel=1e-6)
        assert abs(fmu.get("position_east")) < 1e-6
        assert fmu.get("position_north") == pytest.approx(200.0 * 17.26 * KNOT, rel=1e-6)
    finally:
        fmu.close()


@pytest.mark.parametrize("variable,value", [
    ("length", -189.0), ("length", math.nan), ("loading_condition", "cargo"), ("propulsion", "sails"),
    ("rudder_rate_limit", -1 * DEG), ("approach_speed", 0.0), ("propeller_diameter", 40.0),
    ("yaw_damping_factor", 0.0), ("calibration", "guess")])
def test_bad_parameters_are_refused_with_an_error_naming_them(path, variable, value):
    fmu = Instance(path, f"bad_{variable}")
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        before = fmu.get(variable)
        assert status_of(fmu.set, variable, value) == ERROR, (variable, value)
        after = fmu.get(variable)
        assert after == before, f"{variable} was applied"
        texts = [m[2] for m in messages(fmu.name, ERROR)]
        assert any(variable in t for t in texts), texts
        fmu.slave.exitInitializationMode()  # the instance is still usable
        fmu.slave.doStep(0.0, 0.1)
    finally:
        fmu.close()


def test_non_finite_inputs_are_refused_and_the_ship_goes_on(path):
    fmu = Instance(path, "nan")
    try:
        fmu.initialize()
        for variable in ("rudder_order", "wind_force_y", "current_velocity_east"):
            assert status_of(fmu.set, variable, math.nan) == ERROR
            assert status_of(fmu.set, variable, math.inf) == ERROR
            assert math.isfinite(fmu.get(variable))
        fmu.slave.doStep(0.0, 0.1)
        assert all(math.isfinite(v) for v in fmu.get_many(OUTPUTS))
    finally:
        fmu.close()


def test_fixed_parameters_are_refused_after_initialization(path):
    fmu = Instance(path, "fixed")
    try:
        fmu.initialize()
        assert status_of(fmu.set, "loading_condition", "full_load") == ERROR
        assert fmu.get("loading_condition") == "ballast"
        assert any("fixed parameter" in m[2] for m in messages(fmu.name, ERROR))
    finally:
        fmu.close()


@pytest.mark.parametrize("serialize", [False, True])
def test_fmu_state_round_trip_gives_identical_outputs(path, serialize):
    fmu = Instance(path, f"state_{serialize}")
    try:
        fmu.initialize(INPUTS)
        _run(fmu, 0.0, 20.0, 0.1, INPUTS)
        state = fmu.slave.getFMUstate()
        if serialize:
            state = fmu.slave.deSerializeFMUstate(fmu.slave.serializeFMUstate(state))
        changed = {k: v * 0.5 for k, v in INPUTS.items()}
        _run(fmu, 20.0, 60.0, 0.1, changed)
        first = fmu.get_many(OUTPUTS)
        fmu.slave.setFMUstate(state)
        assert {k: fmu.get(k) for k in INPUTS} == pytest.approx(INPUTS)
        _run(fmu, 20.0, 60.0, 0.1, changed)
        assert fmu.get_many(OUTPUTS) == first
    finally:
        fmu.close()


def test_two_instances_are_independent(path):
    alone, a, b = (Instance(path, n) for n in ("alone", "a", "b"))
    try:
        alone.initialize(INPUTS)
        a.initialize(INPUTS)
        b.initialize({k: -v for k, v in INPUTS.items()})
        for k in range(200):
            for fmu in (alone, a, b):
                fmu.slave.doStep(k * 0.1, 0.1)
        assert a.get_many(OUTPUTS) == alone.get_many(OUTPUTS)
        assert b.get_many(OUTPUTS) != a.get_many(OUTPUTS)
    finally:
        for fmu in (alone, a, b):
            fmu.close()


def test_instantiate_and_free_many_times(path):
    directory = fmpy.extract(str(path))
    for k in range(12):
        fmu = Instance(path, f"again_{k}", unzip_dir=directory)
        fmu.initialize(INPUTS)
        fmu.slave.doStep(0.0, 0.1)
        fmu.close()


def test_results_do_not_depend_on_the_communication_step(path):
    """Steps 0.05, 0.1, 0.5, 1 s; the rudder order switches +-20 deg every 10 s. The
    internal RK4 grid is 0.05 s for all four: rounding only."""
    def schedule(t):
        return {"rudder_order": 20 * DEG * (1 if int(t // 10) % 2 == 0 else -1)}
    worst = largest_differences(path, {}, schedule, ["heading", "yaw_rate", "surge_speed",
                                                     "rudder_angle", "position_north", "position_east"])
    print("ShipManeuvering largest differences over the steps", worst)
    assert worst["heading"] < 1e-9 and worst["yaw_rate"] < 1e-9 and worst["rudder_angle"] < 1e-9
    assert worst["surge_speed"] < 1e-9
    assert worst["position_north"] < 1e-6 and worst["position_east"] < 1e-6


def test_documentation_lists_every_variable_and_cites_the_equations(path):
    with zipfile.ZipFile(path) as z:
        page = z.read("documentation/index.html").decode()
    md = fmpy.read_model_description(str(path))
    missing = [v.name for v in md.modelVariables if f"<code>{v.name}</code>" not in page]
    assert not missing, missing
    assert "Yasukawa" in page and "Kijima" in page and "eq. 9" in page


# ----------------------------------------------------------------------------- in the master
def _study(name, path, tmp_path):
    import csv
    from pathlib import Path

    from cosim import cli

    scenarios = Path(__file__).resolve().parents[2] / "scenarios"
    out = tmp_path / name
    assert cli.main(["run", str(scenarios / f"{name}.toml"), "--fmus", str(path.parent), "--out", str(out),
                     "-q", "--no-plots"]) == 0
    with open(out / f"{name}.table.csv", newline="") as f:
        return {row["case"]: row for row in csv.DictReader(f)}


def test_turning_circle_mmg_scenario_gives_the_models_turning_circle(path, tmp_path):
    rows = _study("turning_circle_mmg", path, tmp_path)
    star, port = rows["starboard"], rows["port"]
    assert float(star["steady_turning_diameter_m"]) == pytest.approx(633.36, rel=0.02)  # 628.3 m
    assert float(star["advance_m"]) == pytest.approx(686.48, rel=0.10)  # 744.4 m
    assert float(star["time_to_180deg_s"]) == pytest.approx(228.0, rel=0.05)  # 235.8 s
    assert float(port["tactical_diameter_L"]) < 5.0 and float(port["advance_L"]) < 4.5  # IMO


def test_zigzag_mmg_scenario_meets_the_imo_overshoot_limits(path, tmp_path):
    rows = _study("zigzag_mmg", path, tmp_path)
    LV = 189.0 / (17.26 * KNOT)
    assert 0.0 < float(rows["10/10"]["first_overshoot_deg"]) < 5.0 + 0.5 * LV  # 3.1 deg
    assert float(rows["10/10"]["second_overshoot_deg"]) < 17.5 + 0.75 * LV  # 6.7 deg
    assert float(rows["10/10"]["first_overshoot_deg"]) < float(rows["20/20"]["first_overshoot_deg"]) < 25.0


def test_the_nfad_autopilot_steers_the_mmg_ship_through_the_course_change(path, tmp_path):
    rows = _study("steering_step_mmg", path, tmp_path)
    six, eight = rows["6 s"], rows["8 s"]
    assert float(six["steering_operations"]) == 167 and float(eight["steering_operations"]) == 126
    assert float(eight["J_deg2"]) < float(six["J_deg2"])  # seed 23341: 5336 vs 6997 deg^2
    assert float(eight["overshoot_deg"]) < 3.0  # 2.0 deg


def test_the_mmg_ship_in_a_c_host_matches_fmpy(path, tmp_path):
    host = build_host(tmp_path)
    run = run_host(host, path, tmp_path, vr(path, "rudder_order"), 20 * DEG, vr(path, "heading"))
    assert run.returncode == 0, run.stderr
    values = [tuple(map(float, line.split())) for line in run.stdout.split("\n")
              if line and not line.startswith("status")]
    assert len(values) == 100 and values[-1][0] == pytest.approx(10.0)
    reference = fmpy.simulate_fmu(str(path), stop_time=10.0, output_interval=0.1,
                                  start_values={"rudder_order": 20 * DEG}, output=["heading"])
    assert values[-1][1] == pytest.approx(float(reference["heading"][-1]), abs=1e-12)
    assert values[-1][1] > 0.0
    assert "status_of_bad_input 3" in run.stdout and "refused rudder_order" in run.stderr


def test_rudder_normal_force_is_declared_to_depend_on_the_disturbance_rudder(path):
    md = fmpy.read_model_description(str(path))
    outputs = {u.variable.name: u for u in md.outputs}
    assert [d.name for d in outputs["rudder_normal_force"].dependencies] == ["disturbance_rudder"]
    assert outputs["heading"].dependencies == []
