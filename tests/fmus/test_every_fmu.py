"""What every FMU of the project must do, checked through fmpy (a real FMI host)."""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from tests.fmus.host import Instance, capture_logs, messages, restore_logs, status_of

DEG = math.pi / 180.0
ERROR = 3

# per FMU: inputs that make it do something, and outputs to compare
EXERCISE = {
    "ShipPlant": dict(inputs={"rudder_order": 20 * DEG, "disturbance_rudder": 1 * DEG},
                      outputs=["heading", "yaw_rate", "rudder_angle", "position_north", "position_east"]),
    "Disturbances": dict(inputs={"heading": 50 * DEG},
                         outputs=["disturbance_rudder", "heading_disturbance"]),
    "NfadAutopilot": dict(inputs={"heading_setpoint": 50 * DEG, "heading_measured": 10 * DEG},
                          outputs=["rudder_order", "energy_J", "steering_operations"]),
}
# per FMU: parameters refused with fmi2Error (name, bad value)
BAD_PARAMETERS = {
    "ShipPlant": [("T", 0.0), ("T", -5.0), ("K", math.nan), ("rudder_rate_limit", -1 * DEG),
                  ("plant_model", "hovercraft"), ("nonlinear_term", "quartic")],
    "Disturbances": [("gust_covariance", -1e-4), ("gust_sample_time", 0.0), ("wind_model", "typhoon"),
                     ("wave_model", "tsunami"), ("sea_state", 12), ("gust_covariance", math.nan)],
    "NfadAutopilot": [("design_T", 0.0), ("design_T", math.nan), ("steering_step", -6.0),
                      ("mode", "banana"), ("w1", math.inf)],
}
NAMES = list(EXERCISE)


@pytest.fixture(scope="module", autouse=True)
def logs():
    capture_logs()
    yield
    restore_logs()


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validation_reports_no_problem(built_fmus, name):
    assert validate_fmu(str(built_fmus[name])) == []


@pytest.mark.parametrize("name", NAMES)
def test_model_description_is_complete(built_fmus, name):
    md = fmpy.read_model_description(str(built_fmus[name]))
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) > 0
    units = {u.name for u in md.unitDefinitions}
    assert "rad" in units
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert outputs
    assert {u.variable.name for u in md.initialUnknowns} >= {v.name for v in outputs}
    for v in md.modelVariables:
        assert v.description, f"{name}.{v.name} has no description"
        assert v.variability is not None, f"{name}.{v.name} has no explicit variability"
        if v.type == "Real" and v.causality in ("input", "output"):
            assert v.unit in units, f"{name}.{v.name} has no declared unit"
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    assert [d.name for d in rad.displayUnits] == ["deg"]


def test_module_and_model_names_are_unique(built_fmus):
    modules, identifiers = set(), set()
    for path in built_fmus.values():
        with zipfile.ZipFile(path) as z:
            modules.add(z.read("resources/slavemodule.txt").decode().strip())
        identifiers.add(fmpy.read_model_description(str(path)).coSimulation.modelIdentifier)
    assert len(modules) == len(built_fmus) == len(identifiers)


@pytest.mark.parametrize("name", NAMES)
def test_requirements_are_declared(built_fmus, name):
    with zipfile.ZipFile(built_fmus[name]) as z:
        requirements = z.read("resources/requirements.txt").decode().split()
    assert any(r.startswith("numpy") for r in requirements)
    if name == "NfadAutopilot":  # pure-Python packages travel inside (issue 10), binary ones do not
        assert any(r.startswith("scipy") for r in requirements)
        assert not any(r.startswith(("scikit-fuzzy", "networkx")) for r in requirements)
        with zipfile.ZipFile(built_fmus[name]) as z:
            assert "resources/site/skfuzzy/__init__.py" in z.namelist()


def test_missing_requirement_is_reported_with_what_to_install(built_fmus, tmp_path):
    """Load NfadAutopilot in a Python where scipy (a host requirement) cannot be found."""
    script = tmp_path / "load_without_skfuzzy.py"
    script.write_text(textwrap.dedent(f"""
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name == "scipy" or name.startswith("scipy."):
                    raise ModuleNotFoundError("blocked for the test: " + name)
        sys.meta_path.insert(0, Block())
        sys.path.insert(0, {str(tmp_path.parents[0])!r})
        import fmpy
        from fmpy.fmi2 import FMU2Slave
        path = {str(built_fmus["NfadAutopilot"])!r}
        md = fmpy.read_model_description(path)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ap")
        try:
            slave.instantiate()
        except Exception as error:
            print("INSTANTIATE FAILED:", error)
    """))
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    output = run.stdout + run.stderr
    assert "INSTANTIATE FAILED" in output
    assert "scipy" in output and "pip install -r" in output, output


@pytest.mark.parametrize("name", NAMES)
def test_outputs_are_valid_right_after_initialization(built_fmus, name):
    fmu = Instance(built_fmus[name], f"init_{name}")
    try:
        fmu.initialize(EXERCISE[name]["inputs"])
        values = fmu.get_many(EXERCISE[name]["outputs"])
        assert all(math.isfinite(v) for v in values)
        if name == "ShipPlant":
            ship = Instance(built_fmus[name], "init_ship_heading")
            ship.initialize({"initial_heading": 0.3, "heading_disturbance": 0.01})
            assert ship.get("heading") == pytest.approx(0.3)
            assert ship.get("heading_measured") == pytest.approx(0.31)
            ship.close()
        if name == "NfadAutopilot":  # the order at t0 is issued at t0
            assert fmu.get("rudder_order") > 0 and fmu.get("steering_operations") == 1
    finally:
        fmu.close()


@pytest.mark.parametrize("name", NAMES)
def test_bad_parameters_are_refused_with_error_naming_them(built_fmus, name):
    for variable, value in BAD_PARAMETERS[name]:
        fmu = Instance(built_fmus[name], f"bad_{name}_{variable}")
        try:
            fmu.slave.setupExperiment(startTime=0.0)
            fmu.slave.enterInitializationMode()
            before = fmu.get(variable)
            assert status_of(fmu.set, variable, value) == ERROR, (variable, value)
            after = fmu.get(variable)
            assert after == before or (isinstance(after, float) and math.isnan(before)), \
                f"{variable} was applied"
            texts = [m[2] for m in messages(fmu.name, ERROR)]
            assert any(variable in t and repr(value if not isinstance(value, int) else value)[:4] in t
                       for t in texts), texts
            fmu.slave.exitInitializationMode()  # the instance is still usable
            fmu.slave.doStep(0.0, 0.1)
        finally:
            fmu.close()


@pytest.mark.parametrize("name", NAMES)
def test_non_finite_inputs_are_refused(built_fmus, name):
    fmu = Instance(built_fmus[name], f"nan_{name}")
    try:
        fmu.initialize()
        variable = next(iter(EXERCISE[name]["inputs"]))
        assert status_of(fmu.set, variable, math.nan) == ERROR
        assert status_of(fmu.set, variable, math.inf) == ERROR
        assert math.isfinite(fmu.get(variable))
        assert any(variable in m[2] and "nan" in m[2] for m in messages(fmu.name, ERROR))
        fmu.slave.doStep(0.0, 0.1)
        assert all(math.isfinite(v) for v in fmu.get_many(EXERCISE[name]["outputs"]))
    finally:
        fmu.close()


def test_percent_in_a_message_reaches_the_host_intact(built_fmus):
    fmu = Instance(built_fmus["NfadAutopilot"], "percent")
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        assert status_of(fmu.set, "mode", "100% %s %n nfad") == ERROR
        assert any("'100% %s %n nfad'" in m[2] for m in messages("percent", ERROR))
    finally:
        fmu.close()


def _run(fmu, start, stop, h, inputs):
    for name, value in inputs.items():
        fmu.set(name, value)
    k0, k1 = round(start / h), round(stop / h)
    for k in range(k0, k1):
        fmu.slave.doStep(k * h, h)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("serialize", [False, True])
def test_fmu_state_round_trip(built_fmus, name, serialize):
    spec = EXERCISE[name]
    fmu = Instance(built_fmus[name], f"state_{name}_{serialize}")
    try:
        fmu.initialize(spec["inputs"])
        _run(fmu, 0.0, 20.0, 0.1, spec["inputs"])
        state = fmu.slave.getFMUstate()
        if serialize:
            state = fmu.slave.deSerializeFMUstate(fmu.slave.serializeFMUstate(state))
        changed = {k: v * 0.5 for k, v in spec["inputs"].items()}
        _run(fmu, 20.0, 60.0, 0.1, changed)
        first = fmu.get_many(spec["outputs"])
        fmu.slave.setFMUstate(state)
        restored_inputs = {k: fmu.get(k) for k in spec["inputs"]}
        assert restored_inputs == pytest.approx(spec["inputs"])
        _run(fmu, 20.0, 60.0, 0.1, changed)
        assert fmu.get_many(spec["outputs"]) == first
    finally:
        fmu.close()


@pytest.mark.parametrize("name", NAMES)
def test_two_instances_are_independent(built_fmus, name):
    spec = EXERCISE[name]
    alone = Instance(built_fmus[name], f"alone_{name}")
    a = Instance(built_fmus[name], f"a_{name}")
    b = Instance(built_fmus[name], f"b_{name}")
    try:
        alone.initialize(spec["inputs"])
        a.initialize(spec["inputs"])
        other = {k: -v for k, v in spec["inputs"].items()}
        if name == "Disturbances":
            other["seed"] = 99  # a different realisation next door must not change a's
        b.initialize(other)
        for k in range(200):
            for fmu in (alone, a, b):
                fmu.slave.doStep(k * 0.1, 0.1)
        assert a.get_many(spec["outputs"]) == alone.get_many(spec["outputs"])
        assert b.get_many(spec["outputs"]) != a.get_many(spec["outputs"])
    finally:
        for fmu in (alone, a, b):
            fmu.close()


@pytest.mark.parametrize("name", NAMES)
def test_instantiate_and_free_many_times(built_fmus, name):
    """pythonfmu 0.7.0 drops references on every instantiation (components/fmi/slave.py)."""
    directory = fmpy.extract(str(built_fmus[name]))
    for k in range(12):
        fmu = Instance(built_fmus[name], f"again_{name}_{k}", unzip_dir=directory)
        fmu.initialize(EXERCISE[name]["inputs"])
        fmu.slave.doStep(0.0, 0.1)
        fmu.close()


@pytest.mark.parametrize("name,variable,value", [
    ("Disturbances", "wave_components", 20), ("Disturbances", "seed", 7),
    ("NfadAutopilot", "steering_step", 6.0), ("ShipPlant", "plant_model", "state_space")])
def test_fixed_parameters_are_refused_after_initialization(built_fmus, name, variable, value):
    """Parameters built into the model at initialization cannot be tuned later (no silent no-op)."""
    fmu = Instance(built_fmus[name], f"fixed_{name}_{variable}")
    try:
        fmu.initialize(EXERCISE[name]["inputs"])
        before = fmu.get(variable)
        assert status_of(fmu.set, variable, value) == ERROR
        assert fmu.get(variable) == before
        assert any("fixed parameter" in m[2] and variable in m[2] for m in messages(fmu.name, ERROR))
    finally:
        fmu.close()


def test_tunable_parameter_takes_effect_during_the_run(built_fmus):
    """Switching the autopilot from pid to nfad mid-run changes the next order."""
    runs = []
    for switch in (False, True):
        fmu = Instance(built_fmus["NfadAutopilot"], f"tune_{switch}")
        try:
            fmu.initialize({"mode": "pid", "heading_setpoint": 50 * DEG, "heading_measured": 0.0})
            for k in range(160):
                if switch and k == 80:
                    fmu.set("mode", "nfad")
                fmu.slave.doStep(k * 0.1, 0.1)
            runs.append(fmu.get("rudder_order"))
        finally:
            fmu.close()
    assert runs[0] != runs[1]


def test_variables_doc_is_up_to_date():
    import subprocess
    run = subprocess.run([sys.executable, "tools/variables_doc.py", "--check"], capture_output=True,
                         text=True, cwd=str(__import__("pathlib").Path(__file__).resolve().parents[2]))
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.parametrize("name", NAMES)
def test_documentation_lists_every_variable_and_cites_the_paper(built_fmus, name):
    with zipfile.ZipFile(built_fmus[name]) as z:
        page = z.read("documentation/index.html").decode()
    md = fmpy.read_model_description(str(built_fmus[name]))
    missing = [v.name for v in md.modelVariables if f"<code>{v.name}</code>" not in page]
    assert not missing, missing
    assert "eq. " in page and "<h2>Equations" in page
