"""SSP archives and OSP configurations written the way other tools write them (templates in
thirdparty_configs/, pointing at this project's FMUs): imported by cosim.interop.ssp.load and
cosim.interop.osp.load, run, and compared with the same loop run from our TOML scenario (bit for
bit) and, where the other engine reads the form, with libcosim and ecos run on the very
same files. What this master cannot run is refused naming the element and the file.

Modelled on (see thirdparty_configs/README.md): OMSimulator's exports (OpenModelica/
OMSimulator testsuite snapshots), FMPy's SSP reader (CATIA-Systems/FMPy fmpy/ssp), libcosim's
test data (open-simulation-platform/libcosim test/data/ssp, tests/data/msmi) and the OSP
demo cases (open-simulation-platform/demo-cases construction-vessel, gunnerus-dp, dp-ship).
"""
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.interop import osp, ssp
from tests.support import REPO
from tests.support.interop import step_ecos

TEMPLATES = Path(__file__).resolve().parent / "thirdparty_configs"
C_SHIP = {"LinearNomotoShip.fmu": "thirdparty/LinearNomotoShip.fmu",
          "PlainPidAutopilot.fmu": "thirdparty/PlainPidAutopilot.fmu", "Disturbances.fmu": "Disturbances.fmu"}
PLACES = {  # where each template expects the FMUs: path in the template -> path in the FMU folder
    "omsimulator_c_ship": {"resources/0001_disturbances.fmu": "Disturbances.fmu",
                           "resources/0002_ship.fmu": "thirdparty/LinearNomotoShip.fmu",
                           "resources/0003_autopilot.fmu": "NfadAutopilot.fmu"},
    "fmpy_c_pid": {"resources/fmus/Linear Nomoto Ship.fmu": "thirdparty/LinearNomotoShip.fmu",
                   "resources/fmus/PlainPidAutopilot.fmu": "thirdparty/PlainPidAutopilot.fmu",
                   "resources/fmus/Disturbances.fmu": "Disturbances.fmu"},
    "libcosim_c_pid": C_SHIP,
    "libcosim_functions": C_SHIP,
    "demo_cases_current": {"fmus/ShipPlant.fmu": "ShipPlant.fmu", "fmus/Disturbances.fmu": "Disturbances.fmu",
                           "fmus/NfadAutopilot.fmu": "NfadAutopilot.fmu"},
}
DEG = ("ship.psi_deg", "ship.psi_meas_deg", "ship.delta_deg", "autopilot.rudder_cmd_deg")


def stage(name: str, fmus: Path, tmp_path: Path, archive: bool = False) -> Path:
    """The template copied with the FMUs put where it expects them; zipped as an .ssp
    (as OMSimulator and FMPy exchange them) if ``archive``."""
    folder = tmp_path / name
    shutil.copytree(TEMPLATES / name, folder)
    for rel, source in PLACES[name].items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(fmus / source, folder / rel)
    if not archive:
        return folder
    ssp_file = tmp_path / f"{name}.ssp"
    with zipfile.ZipFile(ssp_file, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                z.write(path, path.relative_to(folder).as_posix())
    return ssp_file


def swap_case(label: str, stop: float, logged: list):
    """A variant of scenarios/swap.toml logging ``logged`` (as the imported scenario does)."""
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == label))
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, metrics={}, logging={"variables": list(logged)})
    return scenario_mod.from_dict(data, f"swap {label} (test)", sc.source)


def run(sc, out: Path, fmus=None) -> dict:
    return read_csv(simulation.run(sc, fmus=fmus, out=out).result_csv)


def assert_identical(ours: dict, theirs: dict, columns):
    for column in columns:
        assert np.array_equal(ours[column], theirs[column]), column


def libcosim(execution, scenario) -> dict:
    pytest.importorskip("libcosimpy")
    from cosim.interop import engines
    engines.quiet_libcosim()
    return engines.libcosim_samples(execution, scenario, None)


def schema_valid(document: Path, xsd: str):
    """Valid against the SSP 1.0 schemas FMPy ships (fmpy.ssp.ssd.read_ssd validates so)."""
    etree = pytest.importorskip("lxml.etree")
    import fmpy.ssp
    schema = etree.XMLSchema(file=str(Path(fmpy.ssp.__file__).parent / "schema" / xsd))
    assert schema.validate(etree.parse(str(document))), schema.error_log


# ----------------------------------------------------------------------------- SSP

def test_omsimulator_export_runs_like_the_scenario(fmus, tmp_path):
    """OMSimulator form: step from its FixedStepMaster, system-level parameters
    (component.variable, default-namespace .ssv, a value in deg for a rad input), automatic
    unit conversion on five connections (no transformations), ssd:Units, a system output
    connector. Bit-identical to swap.toml's 'C ship'."""
    archive = stage("omsimulator_c_ship", fmus, tmp_path, archive=True)
    sc = ssp.load(archive, work_dir=tmp_path / "unpacked")
    assert (sc.step, sc.stop_time) == (0.1, 300.0)
    assert sc.components["autopilot"].parameters == {
        "mode": "pid", "steering_step": 8.0, "heading_setpoint": scenario_mod.Quantity(value=50.0, unit="deg")}
    assert "ship.psi_deg" in sc.logging.variables  # also exposed as the system's heading_deg
    theirs = run(sc, tmp_path / "imported")
    ours = run(swap_case("C ship", 300.0, sc.logging.variables), tmp_path / "toml", fmus)
    assert_identical(ours, theirs, sc.logging.variables)
    assert np.ptp(theirs["ship.psi_deg"]) > 40.0  # the 50 deg course change happened


def test_fmpy_style_archive_is_schema_valid_and_runs_like_the_scenario(fmus, tmp_path):
    """FMPy form: schema-valid SSP 1.0 (FMPy's own reader parses it), ./ and %20 URIs, a
    prefixed system-level binding, LinearTransformation with suppressUnitConversion, a
    connector unit ('radian') defined only in ssd:Units, the step given by the caller.
    Bit-identical to swap.toml's 'C ship + C PID'."""
    archive = stage("fmpy_c_pid", fmus, tmp_path, archive=True)
    folder = tmp_path / "fmpy_c_pid"
    schema_valid(folder / "SystemStructure.ssd", "SystemStructureDescription.xsd")
    schema_valid(folder / "resources" / "parameters" / "autopilot.ssv", "SystemStructureParameterValues.xsd")
    from fmpy.ssp.ssd import read_ssd
    assert [c.name for c in read_ssd(str(archive)).system.elements] == ["ship", "autopilot", "disturbances"]
    with pytest.raises(scenario_mod.ScenarioError, match="no base step .* give the step"):
        ssp.load(archive, work_dir=tmp_path / "a")
    sc = ssp.load(archive, work_dir=tmp_path / "b", step=0.1)
    assert sc.components["autopilot"].parameters == {"limit_deg": 35.0, "sample_period": 8.0, "course_ref_deg": 50.0}
    theirs = run(sc, tmp_path / "imported")
    ours = run(swap_case("C ship + C PID", 300.0, sc.logging.variables), tmp_path / "toml", fmus)
    assert_identical(ours, theirs, sc.logging.variables)


def test_libcosim_style_folder_runs_alike_in_ours_libcosim_and_ecos(fmus, tmp_path):
    """libcosim test-data form (an unpacked folder, unit-less connectors, inline
    'initialValues' sets, LinearTransformations, the http:// OSP namespace): ours is
    bit-identical to the TOML run; libcosim and ecos run the same folder."""
    folder = stage("libcosim_c_pid", fmus, tmp_path)
    sc = ssp.load(folder)
    assert ssp.load(folder / "SystemStructure.ssd").components == sc.components  # the .ssd itself
    theirs = run(sc, tmp_path / "imported")
    ours = run(swap_case("C ship + C PID", 300.0, sc.logging.variables), tmp_path / "toml", fmus)
    assert_identical(ours, theirs, sc.logging.variables)
    from libcosimpy.CosimExecution import CosimExecution
    other = libcosim(CosimExecution.from_ssp_file(str(folder)), sc)
    for column in sc.logging.variables:
        deviation = np.max(np.abs(other[column] - theirs[column]))
        print(f"libcosim (SSP folder) {column}: {deviation:.3g}")
        assert deviation <= 1e-11, (column, deviation)  # measured: 8.1e-13 deg
    ecospy = pytest.importorskip("ecospy")
    names = [c for c in sc.logging.variables if c != "ship.psi_meas_deg"]  # ecos: read after the exchange
    rows = step_ecos(ecospy.EcosSimulation(step_size=0.1, ssp_path=str(folder)), names, 300.0, 0.1, "initialValues")
    for i, column in enumerate(names):
        deviation = np.max(np.abs(rows[:, i] - theirs[column]))
        print(f"ecos (SSP folder) {column}: {deviation:.3g}")
        assert deviation <= 1e-9, (column, deviation)


def test_our_exports_suppress_unit_conversion_where_they_transform(fmus, tmp_path):
    """SSP 1.0 applies a LinearTransformation on top of the automatic unit conversion unless
    suppressUnitConversion: our exports say so, and still import bit for bit."""
    case = swap_case("C ship", 60.0, ["ship.psi_deg"])
    archive, _ = ssp.export(case, fmus, tmp_path / "c.ssp")
    text = zipfile.ZipFile(archive).read("SystemStructure.ssd").decode()
    assert text.count('suppressUnitConversion="true"') == text.count("<ssc:LinearTransformation") == 5
    assert_identical(run(case, tmp_path / "a", fmus), run(ssp.load(archive), tmp_path / "b"), ["ship.psi_deg"])


# ----------------------------------------------------------------------------- OSP

def demo_cases_reference(stop: float, logged):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, metrics={}, logging={"variables": list(logged)})
    data["components"]["disturbances"]["parameters"] = {
        "current_speed": 1.0, "current_direction": 1.0, "sea_state": 4, "current_moment_in_rudder": True}
    return scenario_mod.from_dict(data, "course_change with current (test)", sc.source)


def test_demo_cases_configuration_runs_alike_in_ours_and_libcosim(fmus, tmp_path):
    """demo-cases form: config/ beside ../fmus/, group connections (LinearVelocity with
    axes, Generic, nested Generic of AngularDisplacements, the input group first), no
    EndTime, InitialValues Real/Integer/String/Boolean('1'), causality attributes."""
    from tests.support.interop import assert_libcosim_schema_accepts
    config = stage("demo_cases_current", fmus, tmp_path) / "config"
    assert_libcosim_schema_accepts(config / "OspSystemStructure.xml")
    with pytest.raises(scenario_mod.ScenarioError, match="no EndTime"):
        osp.load(config)
    sc = osp.load(config, stop_time=200.0)
    logged = ["ship.heading", "ship.yaw_rate", "ship.position_north", "ship.position_east",
              "autopilot.rudder_order", "disturbances.disturbance_rudder", "disturbances.current_velocity_east"]
    sc = sc.model_copy(update={"logging": scenario_mod.from_dict(
        {**sc.model_dump(mode="python", by_alias=True, exclude={"source"}), "logging": {"variables": logged}},
        "log").logging})
    theirs = run(sc, tmp_path / "imported")
    ours = run(demo_cases_reference(200.0, logged), tmp_path / "toml", fmus)
    assert_identical(ours, theirs, logged)
    assert np.ptp(theirs["ship.position_east"]) > 10.0  # the current (a group connection) moved the ship
    from libcosimpy.CosimExecution import CosimExecution
    other = libcosim(CosimExecution.from_osp_config_file(str(config)), sc)
    for column in logged:
        deviation = np.max(np.abs(other[column] - theirs[column]))
        print(f"libcosim (demo-cases OSP) {column}: {deviation:.3g}")
        assert deviation <= 1e-12 * max(1.0, float(np.max(np.abs(theirs[column])))), (column, deviation)


def test_osp_model_description_named_after_the_fmu_file_is_found(fmus, tmp_path):
    """osp-validator and ospx name the OspModelDescription after the FMU file (libcosim:
    after the modelName); beside the FMU or the configuration."""
    config = stage("demo_cases_current", fmus, tmp_path) / "config"
    (config.parent / "fmus" / "NfadAutopilot.fmu").rename(config.parent / "fmus" / "autopilot_v2.fmu")
    (config / "NfadAutopilot_OspModelDescription.xml").rename(
        config.parent / "fmus" / "autopilot_v2_OspModelDescription.xml")
    structure = config / "OspSystemStructure.xml"
    structure.write_text(structure.read_text().replace("NfadAutopilot.fmu", "autopilot_v2.fmu"))
    sc = osp.load(config, stop_time=10.0)
    assert {(c.source, c.target) for c in sc.connections} >= {("ship.heading_measured", "autopilot.heading_measured"),
                                                              ("ship.yaw_rate", "autopilot.yaw_rate")}


def test_libcosim_functions_configuration_runs_alike_in_ours_and_libcosim(fmus, tmp_path):
    """libcosim test-data form: EndTime, LinearTransformation functions for the rad/deg
    links, Variable- and SignalConnections interleaved, no OspModelDescriptions."""
    from tests.support.interop import assert_libcosim_schema_accepts
    folder = stage("libcosim_functions", fmus, tmp_path)
    assert_libcosim_schema_accepts(folder / "OspSystemStructure.xml")
    sc = osp.load(folder)
    theirs = run(sc, tmp_path / "imported")
    ours = run(swap_case("C ship + C PID", 300.0, sc.logging.variables), tmp_path / "toml", fmus)
    assert_identical(ours, theirs, sc.logging.variables)
    from libcosimpy.CosimExecution import CosimExecution
    other = libcosim(CosimExecution.from_osp_config_file(str(folder)), sc)
    for column in DEG:
        deviation = np.max(np.abs(other[column] - theirs[column]))
        print(f"libcosim (OSP functions) {column}: {deviation:.3g}")
        assert deviation <= 1e-11, (column, deviation)


# ----------------------------------------------------------------------------- refused

def _model_exchange_only(fmu: Path):
    """Rewrite an FMU's modelDescription: ModelExchange instead of CoSimulation."""
    with zipfile.ZipFile(fmu) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    text = entries["modelDescription.xml"].decode()
    entries["modelDescription.xml"] = re.sub(  # keep the modelIdentifier, drop the co-simulation flags
        r"<CoSimulation\b[^>]*?(modelIdentifier=\"[^\"]*\")[^>]*?(/?)>", r"<ModelExchange \1\2>", text).replace(
        "</CoSimulation>", "</ModelExchange>").encode()
    with zipfile.ZipFile(fmu, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)


OMS_SSD = "omsimulator_c_ship/SystemStructure.ssd"
SSP_REFUSALS = [  # (file, edit, message)
    (OMS_SSD, lambda t: t.replace("<ssd:Elements>", '<ssd:Elements><ssd:System name="sub"><ssd:Elements/></ssd:System>'),
     r"SystemStructure.ssd: System 'root': nested ssd:System 'sub'"),
    (OMS_SSD, lambda t: t.replace('endConnector="heading" />', 'endConnector="heading">'
                                  '<ssc:BooleanMappingTransformation/></ssd:Connection>'),
     r"Connection ship.psi_deg -> disturbances.heading: ssc:BooleanMappingTransformation"),
    (OMS_SSD, lambda t: t.replace('endConnector="heading" />', 'endConnector="heading">'
                                  '<ssc:MapTransformation/></ssd:Connection>'),
     r"Connection ship.psi_deg -> disturbances.heading: ssc:MapTransformation"),
    (OMS_SSD, lambda t: t.replace('endConnector="heading" />', 'endConnector="heading" suppressUnitConversion="true" />'),
     r"Connection ship.psi_deg -> disturbances.heading \(suppressUnitConversion"),
    (OMS_SSD, lambda t: t.replace("<oms:FixedStepMaster", "<oms:VariableStepMaster"), r"VariableStepMaster"),
    (OMS_SSD, lambda t: t.replace('source="resources/0002_ship.fmu"', 'source="fmu-proxy://localhost:9090?file=ship.fmu"'),
     r"Component 'ship'.*fmu-proxy://"),
    (OMS_SSD, lambda t: t.replace('source="resources/0002_ship.fmu"', 'source="resources/0002_ship.ssp"'
                                  ).replace('type="application/x-fmu-sharedlibrary"\n        source="resources/0002',
                                            'type="application/x-ssp-package"\n        source="resources/0002'),
     r"Component 'ship': type 'application/x-ssp-package'"),
    (OMS_SSD, lambda t: t.replace('source="resources/root.ssv" />', 'source="resources/root.ssv">'
                                  '<ssd:ParameterMapping source="resources/root.ssm"/></ssd:ParameterBinding>'),
     r"System 'root': ParameterBinding resources/root.ssv has an ssd:ParameterMapping"),
    (OMS_SSD, lambda t: t.replace('name="psi_deg"\n            kind="output">\n            <ssc:Real\n              unit="deg"',
                                  'name="psi_deg"\n            kind="output">\n            <ssc:Real\n              unit="rad"'),
     r"Component 'ship' Connector 'psi_deg': unit 'rad' differs from the FMU's 'deg'"),
    (OMS_SSD, lambda t: t.replace('version="1.0">', 'version="Draft20180219">', 1), r"not an SSP 1.0"),
    ("omsimulator_c_ship/resources/root.ssv",
     lambda t: t.replace('<String\n        value="pid" />', '<Enumeration\n        value="pid" />'),
     r"resources/root.ssv: Parameter 'autopilot.mode': Enumeration"),
    ("omsimulator_c_ship/resources/root.ssv", lambda t: t.replace('"autopilot.mode"', '"pilot.mode"'),
     r"Parameter 'pilot.mode': a system-level parameter names 'component.variable'"),
]


@pytest.mark.parametrize("document, edit, message", SSP_REFUSALS, ids=[m[:40] for _, _, m in SSP_REFUSALS])
def test_what_this_master_cannot_run_in_an_ssp_is_refused_naming_it(fmus, tmp_path, document, edit, message):
    folder = stage("omsimulator_c_ship", fmus, tmp_path)
    path = tmp_path / document
    path.write_text(edit(path.read_text()))
    with pytest.raises(scenario_mod.ScenarioError, match=message):
        ssp.load(folder)


def test_a_model_exchange_only_fmu_is_refused_naming_the_component(fmus, tmp_path):
    folder = stage("omsimulator_c_ship", fmus, tmp_path)
    _model_exchange_only(folder / "resources" / "0002_ship.fmu")
    with pytest.raises(scenario_mod.ScenarioError,
                       match=r"Component 'ship': .*0002_ship.fmu: has no CoSimulation interface \(model exchange only\)"):
        ssp.load(folder)


OSP_REFUSALS = [  # edits of libcosim_functions/OspSystemStructure.xml, in forms found in demo-cases / libcosim
    (lambda t: t.replace(' version="0.1"', "").replace("<Connections>", "<VariableConnections>").replace(
        "</Connections>", "</VariableConnections>"), r"pre-OSP-IS MSMI draft"),  # dp-ship
    (lambda t: t.replace("<Algorithm>fixedStep</Algorithm>", "<Algorithm>ecco</Algorithm>"),
     r"Algorithm 'ecco'"),  # quarter_truck
    (lambda t: t.replace("</Functions>", '<VectorSum name="winch_input" inputCount="2" dimension="6"/></Functions>'),
     r"Functions/VectorSum 'winch_input'"),  # construction-vessel
    (lambda t: t.replace('<Simulator name="ship" source="LinearNomotoShip.fmu"/>',
                         '<Simulator name="ship" source="proxyfmu://localhost?file=LinearNomotoShip.fmu"/>'),
     r"Simulator 'ship'.*proxyfmu"),
]


@pytest.mark.parametrize("edit, message", OSP_REFUSALS, ids=[m[:30] for _, m in OSP_REFUSALS])
def test_what_this_master_cannot_run_in_an_osp_configuration_is_refused(fmus, tmp_path, edit, message):
    folder = stage("libcosim_functions", fmus, tmp_path)
    structure = folder / "OspSystemStructure.xml"
    structure.write_text(edit(structure.read_text()))
    with pytest.raises(scenario_mod.ScenarioError, match=message):
        osp.load(folder)
    if "ecco" not in message:
        return
    _model_exchange_only(folder / "LinearNomotoShip.fmu")
    structure.write_text(structure.read_text().replace("ecco", "fixedStep"))
    with pytest.raises(scenario_mod.ScenarioError, match=r"Simulator 'ship'.*model exchange only"):
        osp.load(folder)


def test_a_foreign_function_that_is_not_the_unit_conversion_runs_as_libcosim_runs_it(fmus, tmp_path):
    """headingToRad with factor 0.0175 (not pi/180): libcosim applies it as written; so
    does this master (read as a gain on the deg -> rad conversion)."""
    from cosim.core import system as system_mod
    folder = stage("libcosim_functions", fmus, tmp_path)
    structure = folder / "OspSystemStructure.xml"
    structure.write_text(structure.read_text().replace('factor="0.017453292519943295"', 'factor="0.0175"'))
    sc = osp.load(folder)
    link = next(x for x in system_mod.build(sc).links if x.target.variable.name == "heading"
                and x.target.component == "disturbances")
    assert (link.convert.factor, link.convert.offset) == (0.0175, 0.0)
    sc = sc.model_copy(update={"stop_time": 60.0})
    ours = run(sc, tmp_path / "ours")
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    theirs = libcosim(CosimExecution.from_osp_config_file(str(folder)), sc)
    for column in DEG:
        assert np.max(np.abs(theirs[column] - ours[column])) <= 1e-11, column


# ----------------------------------------------------------------------------- nfad run

def test_nfad_run_routes_ssd_files_and_ssp_folders_with_step_and_stop_time(fmus, tmp_path, capsys):
    """`nfad run` reads an .ssd and an unpacked SSP folder with ssp.load; --step gives the
    base step an SSP lacks (FMPy's form), --stop-time shortens the run."""
    from cosim import cli
    folder = stage("libcosim_c_pid", fmus, tmp_path)
    options = ["--stop-time", "10", "-q", "--no-plots"]
    assert cli.main(["run", str(folder), "--out", str(tmp_path / "a")] + options) == 0
    assert cli.main(["run", str(folder / "SystemStructure.ssd"), "--out", str(tmp_path / "b")] + options) == 0
    a, b = (read_csv(next((tmp_path / x).glob("*.csv"))) for x in "ab")
    assert len(a["time"]) == 101 and a["time"][-1] == pytest.approx(10.0)
    assert_identical(a, b, list(a))
    fmpy_archive = stage("fmpy_c_pid", fmus, tmp_path, archive=True)
    capsys.readouterr()
    assert cli.main(["run", str(fmpy_archive), "--out", str(tmp_path / "c")] + options) == 2
    assert "no base step" in capsys.readouterr().err
    assert cli.main(["run", str(fmpy_archive), "--step", "0.1", "--out", str(tmp_path / "c")] + options) == 0
    assert len(read_csv(next((tmp_path / "c").glob("*.csv")))["time"]) == 101
    config = stage("demo_cases_current", fmus, tmp_path) / "config"  # no EndTime: --stop-time gives it
    assert cli.main(["run", str(config), "--out", str(tmp_path / "d")] + options) == 0
