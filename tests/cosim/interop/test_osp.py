"""OSP configurations (cosim/interop/osp.py, OSP-IS 0.1): what the export writes is checked
against the FMUs' modelDescriptions and against libcosim's own XML schema; the import
runs it bit for bit like the scenario; what OSP-IS cannot hold is reported naming the
scenario item, and what this master cannot run is refused naming the element."""
import math
import re
import shutil
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from cosim import cli
from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.interop import osp
from tests.support import REPO
from tests.support.interop import (
    NS,
    assert_libcosim_schema_accepts,
    c_ship_case,
    course_change,
    model_variables,
    with_current,
)


def test_exported_structure_refers_to_what_the_fmus_have(fmus, tmp_path):
    structure, skipped = osp.export(with_current(), fmus, tmp_path / "cc_osp")
    assert skipped == ["metrics (course_keeping)"]
    root = ET.parse(structure).getroot()
    assert root.tag == f"{{{osp.SYSTEM_NS}}}OspSystemStructure" and root.get("version") == "0.1"
    order = [child.tag.split("}")[1] for child in root]
    assert order == ["StartTime", "EndTime", "BaseStepSize", "Algorithm", "Simulators", "Connections"]
    assert float(root.find("s:BaseStepSize", NS).text) == 0.1 and root.find("s:Algorithm", NS).text == "fixedStep"
    variables, groups = {}, {}
    for simulator in root.findall("s:Simulators/s:Simulator", NS):
        fmu = structure.parent / simulator.get("source")
        variables[simulator.get("name")] = model_variables(fmu)
        model_name = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml")).get("modelName")
        md = ET.parse(fmu.parent / f"{model_name}_OspModelDescription.xml").getroot()
        assert md.tag == f"{{{osp.MODEL_NS}}}OspModelDescription" and md.get("version") == "1.0"
        units = {u.get("name") for u in md.findall("m:UnitDefinitions/m:Unit", NS)}
        kinds = [g.tag.split("}")[1] for g in md.find("m:VariableGroups", NS)]
        assert set(kinds) <= set(osp.GROUP_ORDER)  # OSP-IS types only ...
        assert kinds == sorted(kinds, key=osp.GROUP_ORDER.index)  # ... in the schema's sequence order
        groups[simulator.get("name")] = {}
        for group in md.find("m:VariableGroups", NS):
            refs = [v.get("ref") for v in group.findall("m:Variable", NS)]
            kind = group.tag.split("}")[1]
            assert refs and (kind == "Generic" or len(refs) <= 3), group.get("name")
            for v in group.findall("m:Variable", NS):
                causality, unit = variables[simulator.get("name")][v.get("ref")]  # KeyError: no such variable
                assert v.get("unit") == unit and (unit is None or unit in units), (v.get("ref"), unit)
            groups[simulator.get("name")][group.get("name")] = (kind, refs)
    autopilot = {iv.get("variable"): next(iter(iv)).get("value")
                 for iv in root.findall("s:Simulators/s:Simulator[@name='autopilot']/s:InitialValues/s:InitialValue", NS)}
    assert autopilot == {"mode": "nfad", "steering_step": "8.0", "heading_setpoint": repr(math.radians(50.0))}
    connected = set()
    for connection in root.findall("s:Connections/s:VariableConnection", NS):
        (a, va), (b, vb) = [(v.get("simulator"), v.get("name")) for v in connection.findall("s:Variable", NS)]
        assert variables[a][va][0] == "output" and variables[b][vb][0] == "input", (a, va, b, vb)
        connected.add((f"{a}.{va}", f"{b}.{vb}"))
    group_connections = root.findall("s:Connections/s:VariableGroupConnection", NS)
    assert len(group_connections) == 1  # the current velocity, north and east
    for connection in group_connections:
        (a, ga), (b, gb) = [(g.get("simulator"), g.get("name")) for g in connection.findall("s:VariableGroup", NS)]
        (kind_a, refs_a), (kind_b, refs_b) = groups[a][ga], groups[b][gb]
        assert kind_a == kind_b == "LinearVelocity" and len(refs_a) == len(refs_b) == 2
        connected |= {(f"{a}.{x}", f"{b}.{y}") for x, y in zip(refs_a, refs_b)}
    assert connected == {(c.source, c.target) for c in with_current().connections}
    assert_libcosim_schema_accepts(structure)


def test_round_trip_reproduces_our_csv_bit_for_bit(fmus, tmp_path):
    sc = with_current()
    structure, _ = osp.export(sc, fmus, tmp_path / "cc_osp")
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "ours").result_csv)
    back = osp.load(structure.parent)
    assert sorted(back.logging.variables) == sorted(c for c, _, _ in sc.logging.columns())  # LogConfig.xml
    again = read_csv(simulation.run(back, out=tmp_path / "back").result_csv)
    assert set(again) == set(ours)  # LogConfig.xml lists them simulator by simulator
    for column in ours:
        assert np.array_equal(again[column], ours[column]), column
    still = read_csv(simulation.run(course_change(), fmus=fmus, out=tmp_path / "still").result_csv)
    assert np.max(np.abs(still["ship.position_east"] - ours["ship.position_east"])) > 10.0  # the current moved it


def test_unit_conversions_become_linear_transformations(fmus, tmp_path):
    case = c_ship_case()
    structure, skipped = osp.export(case, fmus, tmp_path / "swap_osp")
    assert skipped == []
    root = ET.parse(structure).getroot()
    functions = {f.get("name"): float(f.get("factor")) for f in root.findall("s:Functions/s:LinearTransformation", NS)}
    assert functions["to_ship_delta_cmd_deg"] == pytest.approx(180.0 / math.pi)
    assert functions["to_autopilot_heading_measured"] == pytest.approx(math.pi / 180.0)
    assert len(functions) == 5 and len(root.findall("s:Connections/s:SignalConnection", NS)) == 10  # 5 deg<->rad links
    assert root.find("s:Simulators/s:Simulator[@name='autopilot']", NS).get("stepSize") == "0.5"
    ours = read_csv(simulation.run(case, fmus=fmus, out=tmp_path / "ours").result_csv)
    again = read_csv(simulation.run(osp.load(structure), out=tmp_path / "back").result_csv)
    assert np.array_equal(again["ship.psi_deg"], ours["ship.psi_deg"])
    assert_libcosim_schema_accepts(structure)


def test_what_osp_cannot_hold_is_named(fmus, tmp_path):
    sc = course_change(events=[{"time": 0.0, "set": {"autopilot.heading_setpoint": 0.5}},
                               {"time": 100.0, "set": {"autopilot.heading_setpoint": 0.2}}])
    _, skipped = osp.export(sc, fmus, tmp_path / "a")
    assert any(s.startswith("events[1] at t = 100 s (autopilot.heading_setpoint)") for s in skipped), skipped
    zigzag = scenario_mod.load(REPO / "scenarios" / "zigzag.toml")
    zigzag = zigzag.with_variant(zigzag.variants[0]) if zigzag.variants else zigzag
    _, skipped = osp.export(zigzag, fmus, tmp_path / "z")
    assert any("(when ship.heading" in s and "conditional" in s for s in skipped), skipped
    _, skipped = osp.export(c_ship_case(visibility="after_step"), fmus, tmp_path / "s")
    assert any("'after_step' for autopilot (0.5 s)" in s for s in skipped), skipped
    swap = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    _, skipped = osp.export(swap.with_variant(swap.variants[0]), fmus, tmp_path / "w")
    assert any(s.startswith("logging column 'heading' (ship.heading in rad)") for s in skipped), skipped
    _, skipped = osp.export(swap, fmus, tmp_path / "v")
    assert any(s.startswith("variants (our FMUs, C ship") for s in skipped), skipped


def _exported(fmus, tmp_path, case=None):
    structure, _ = osp.export(case or course_change(), fmus, tmp_path / "cfg")
    return structure, structure.read_text()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("<EndTime>200.0</EndTime>", ""), "no EndTime"),
    (lambda t: t.replace('version="0.1"', 'version="0.2"'), "version '0.2'"),
    (lambda t: t.replace("fixedStep", "ecco"), "Algorithm 'ecco'"),
    (lambda t: t.replace('source="ShipPlant.fmu"', 'source="proxyfmu://localhost?file=ShipPlant.fmu"'),
     "Simulator 'ship'.*proxyfmu"),
    (lambda t: t.replace('<Variable simulator="ship" name="yaw_rate" />', '<Variable simulator="ship" name="yaw_rat" />'),
     "ship has no variable 'yaw_rat'; did you mean yaw_rate"),
    (lambda t: t.replace('name="current_velocity" />\n      <VariableGroup simulator="ship"',
                         'name="current_speed" />\n      <VariableGroup simulator="ship"'),
     "simulator 'disturbances' has no variable group 'current_speed'"),
    (lambda t: t.replace("<Connections>", '<Functions><Sum name="total" inputCount="2" /></Functions>\n  <Connections>'),
     "Functions/Sum 'total'"),
])
def test_what_this_master_cannot_run_is_refused_naming_the_element(fmus, tmp_path, edit, message):
    structure, text = _exported(fmus, tmp_path)
    structure.write_text(edit(text))
    with pytest.raises(scenario_mod.ScenarioError, match=message):
        osp.load(structure)


def test_a_function_that_is_not_the_unit_conversion_is_a_gain_and_unconverted_units_are_refused(fmus, tmp_path):
    """libcosim applies a LinearTransformation alone: factor 57.0 on rad -> deg is read as
    the gain 57.0 / (180 / pi), so that the master converts by 57.0 exactly, as libcosim does."""
    from cosim.core import system as system_mod
    structure, text = _exported(fmus, tmp_path, c_ship_case())
    other = re.sub(r'(name="to_ship_delta_cmd_deg" factor=")[^"]+"', r'\g<1>57.0"', text)
    structure.write_text(other)
    sc = osp.load(structure)
    connection = next(c for c in sc.connections if c.target == "ship.delta_cmd_deg")
    assert connection.gain == pytest.approx(57.0 / (180.0 / np.pi), rel=1e-15) and connection.offset == 0.0
    link = next(x for x in system_mod.build(sc).links if x.target.variable.name == "delta_cmd_deg")
    assert (link.convert.factor, link.convert.offset) == (57.0, 0.0)
    root = ET.fromstring(text)  # the same link as a plain VariableConnection: rad copied into deg
    for element in root.findall("s:Connections/s:SignalConnection", NS):
        if element.find("s:Signal", NS).get("function") == "to_ship_delta_cmd_deg":
            root.find("s:Connections", NS).remove(element)
    functions = root.find("s:Functions", NS)
    functions.remove(functions.find("s:LinearTransformation[@name='to_ship_delta_cmd_deg']", NS))
    plain = ET.SubElement(root.find("s:Connections", NS), f"{{{osp.SYSTEM_NS}}}VariableConnection")
    for simulator, name in (("autopilot", "rudder_order"), ("ship", "delta_cmd_deg")):
        ET.SubElement(plain, f"{{{osp.SYSTEM_NS}}}Variable", {"simulator": simulator, "name": name})
    structure.write_text(ET.tostring(root, encoding="unicode"))
    with pytest.raises(scenario_mod.ScenarioError,
                       match="autopilot.rudder_order -> ship.delta_cmd_deg joins different units"):
        osp.load(structure)


def test_two_fmus_with_one_file_name_get_their_own_folders(fmus, tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    shutil.copyfile(fmus / "thirdparty" / "LinearNomotoShip.fmu", other / "ShipPlant.fmu")  # same file name
    case = c_ship_case()
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["components"]["ship"]["fmu"] = str(other / "ShipPlant.fmu")
    data["components"]["twin"] = {"fmu": str(fmus / "ShipPlant.fmu")}
    data["order"].append("twin")
    case = scenario_mod.from_dict(data, "two ShipPlant.fmu", case.source)
    structure, _ = osp.export(case, fmus, tmp_path / "cfg")
    sources = {s.get("name"): s.get("source") for s in ET.parse(structure).getroot().iter(f"{{{osp.SYSTEM_NS}}}Simulator")}
    assert len({sources["ship"], sources["twin"]}) == 2
    for name in ("ship", "twin"):
        fmu = structure.parent / sources[name]
        model_name = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml")).get("modelName")
        assert (fmu.parent / f"{model_name}_OspModelDescription.xml").is_file()
    assert osp.load(structure).components["twin"].fmu.endswith("ShipPlant.fmu")


def test_cli_exports_and_runs_an_osp_configuration(fmus, tmp_path):
    scenario_file = tmp_path / "short.toml"
    text = (REPO / "scenarios" / "course_change.toml").read_text()
    scenario_file.write_text(text.replace("stop_time = 1000.0", "stop_time = 50.0"))
    folder = tmp_path / "short_osp"
    assert cli.main(["export-osp", str(scenario_file), "--fmus", str(fmus), "--out", str(folder)]) == 0
    assert (folder / "OspSystemStructure.xml").is_file() and (folder / "LogConfig.xml").is_file()
    assert cli.main(["run", str(folder / "OspSystemStructure.xml"), "--out", str(tmp_path / "a"), "-q", "--no-plots"]) == 0
    assert cli.main(["run", str(folder), "--out", str(tmp_path / "b"), "-q", "--no-plots"]) == 0
    # named after the scenario exported (course_change), not the file or the folder
    a, b = read_csv(tmp_path / "a" / "course_change.csv"), read_csv(tmp_path / "b" / "course_change.csv")
    assert len(a["time"]) == 501 and np.array_equal(a["ship.heading"], b["ship.heading"])
    assert cli.main(["export-osp", "steering_step", "--variant", "9 s", "--fmus", str(fmus),
                     "--out", str(tmp_path / "x")]) == 2
    broken = tmp_path / "broken.xml"
    broken.write_text("<OspSystemStructure")
    assert cli.main(["run", str(broken), "-q", "--no-plots"]) == 2


# ----------------------------------------------------------------------------- review fixes

@pytest.mark.parametrize("edit, message", [
    (lambda t: re.sub(r'(<InitialValue variable="mode">)\s*<String value="nfad" />', r"\1", t),
     r"OspSystemStructure.xml: Simulator 'autopilot': InitialValue 'mode': needs one Real, Integer, Boolean or "
     r"String element, has 0"),
    (lambda t: t.replace('<Real value="8.0" />', "<Real />"),
     r"OspSystemStructure.xml: Simulator 'autopilot': InitialValue 'steering_step': Real has no value attribute"),
    (lambda t: t.replace('<String value="nfad" />', "<String />"), r"InitialValue 'mode': String has no value"),
    (lambda t: t.replace('<Real value="8.0" />', '<Boolean value="yes" />'),
     r"InitialValue 'steering_step': Boolean 'yes' is not"),
    (lambda t: t.replace('<InitialValue variable="mode">', "<InitialValue>"),
     r"Simulator 'autopilot': InitialValues\[0\]: has no variable attribute"),
    (lambda t: t.replace('<Variable simulator="ship" name="yaw_rate" />', ""),
     r"OspSystemStructure.xml: Connections\[\d+\] \(VariableConnection\): needs two Variable ends, has 1"),
    (lambda t: re.sub(r'<VariableGroup simulator="ship" name="current_velocity" />', "", t),
     r"Connections\[\d+\] \(VariableGroupConnection\): needs two VariableGroup ends, has 1"),
    (lambda t: t.replace('<Variable simulator="ship" name="yaw_rate" />', '<Variable simulator="ship" />'),
     r"Connections\[\d+\] \(VariableConnection\): a Variable without a name attribute"),
    (lambda t: t.replace('source="ShipPlant.fmu"', ""), r"Simulator 'ship': has no source"),
    (lambda t: t.replace('name="ship" source=', "source="), r"Simulators\[\d\]: has no name"),
])
def test_malformed_elements_are_refused_naming_the_file_and_element(fmus, tmp_path, edit, message):
    structure, text = _exported(fmus, tmp_path, with_current())
    changed = edit(text)
    assert changed != text
    structure.write_text(changed)
    with pytest.raises(scenario_mod.ScenarioError, match=message):
        osp.load(structure)


def _deletions(root):
    """Every configuration with one element, one attribute or one text of ``root`` removed."""
    import copy
    elements = list(root.iter())
    for index, element in enumerate(elements):
        items = [("element", None)] if index else []
        items += [("attribute", a) for a in element.attrib] + ([("text", None)] if (element.text or "").strip() else [])
        for kind, name in items:
            mutated = copy.deepcopy(root)
            target = list(mutated.iter())[index]
            if kind == "element":
                parent = next(p for p in mutated.iter() if target in list(p))
                parent.remove(target)
            elif kind == "attribute":
                del target.attrib[name]
            else:
                target.text = None
            yield f"{kind} {name or ''} of <{element.tag.rpartition('}')[2]}> #{index}", mutated


def test_any_one_deletion_from_an_exported_configuration_loads_or_is_a_scenario_error(fmus, tmp_path):
    """Remove one element, attribute or text at a time from every file of an exported
    configuration (the structure with groups and functions, LogConfig.xml, an
    OspModelDescription): osp.load gives a Scenario or a ScenarioError, nothing else."""
    cases = {"current": with_current(20.0), "c_ship": c_ship_case(20.0)}
    checked = 0
    for label, case in cases.items():
        structure, _ = osp.export(case, fmus, tmp_path / label)
        files = [structure, structure.parent / osp.LOG_FILE]
        files += sorted(structure.parent.glob("*_OspModelDescription.xml"))[:2]
        for path in files:
            original = path.read_bytes()
            for what, mutated in _deletions(ET.fromstring(original)):
                path.write_text(ET.tostring(mutated, encoding="unicode"))
                try:
                    osp.load(structure)
                except scenario_mod.ScenarioError:
                    pass
                except Exception as error:  # noqa: BLE001 - the point of the test
                    pytest.fail(f"{label} {path.name}: {what}: {type(error).__name__}: {error}")
                checked += 1
            path.write_bytes(original)
    assert checked > 200


def test_log_config_decimation_survives_a_round_trip(fmus, tmp_path):
    data = course_change(20.0).model_dump(mode="python", by_alias=True, exclude={"source"})
    data["logging"]["decimation"] = 5
    structure, _ = osp.export(scenario_mod.from_dict(data, "decimated"), fmus, tmp_path / "cfg")
    assert osp.load(structure).logging.decimation == 5
    log = structure.parent / osp.LOG_FILE
    text = log.read_text()
    log.write_text(text.replace('decimationFactor="5"', 'decimationFactor="3"', 1))
    assert osp.load(structure).logging.decimation == 3  # simulators disagree: the smallest
    log.write_text(text.replace('decimationFactor="5"', 'decimationFactor="x"', 1))
    with pytest.raises(scenario_mod.ScenarioError, match=r"LogConfig.xml: simulator '\w+': decimationFactor 'x'"):
        osp.load(structure)


def test_export_into_the_fmus_folder_and_an_out_that_cannot_be_made(fmus, tmp_path, capsys):
    own = tmp_path / "fmus"
    own.mkdir()
    for fmu in fmus.glob("*.fmu"):
        shutil.copyfile(fmu, own / fmu.name)
    before = {p.name: p.read_bytes() for p in own.glob("*.fmu")}
    assert cli.main(["export-osp", "course_change", "--fmus", str(own), "--out", str(own)]) == 0
    assert {p.name: p.read_bytes() for p in own.glob("*.fmu")} == before  # not copied onto themselves
    assert (own / "OspSystemStructure.xml").is_file()
    assert osp.load(own, stop_time=5.0).components["ship"].fmu == str(own / "ShipPlant.fmu")
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    capsys.readouterr()
    assert cli.main(["export-osp", "course_change", "--fmus", str(own), "--out", str(blocker / "cfg")]) == 2
    assert str(blocker) in capsys.readouterr().err


def test_cli_run_step_and_stop_time_reach_the_osp_importer_and_toml_scenarios(fmus, tmp_path, capsys):
    structure, _ = osp.export(course_change(), fmus, tmp_path / "cfg")
    assert cli.main(["run", str(structure.parent), "--stop-time", "20", "--step", "0.05",
                     "--out", str(tmp_path / "a"), "-q", "--no-plots"]) == 0
    rows = read_csv(next((tmp_path / "a").glob("*.csv")))
    assert len(rows["time"]) == 401 and rows["time"][-1] == pytest.approx(20.0)
    assert cli.main(["run", "course_change", "--fmus", str(fmus), "--stop-time", "20",
                     "--out", str(tmp_path / "b"), "-q", "--no-plots"]) == 0
    assert len(read_csv(tmp_path / "b" / "course_change.csv")["time"]) == 201
    capsys.readouterr()
    assert cli.main(["run", "course_change", "--fmus", str(fmus), "--stop-time", "-1", "-q", "--no-plots"]) == 2
    assert "key 'stop_time'" in capsys.readouterr().err
    assert cli.main(["run", "course_change", "--fmus", str(fmus), "--step", "0.0", "-q", "--no-plots"]) == 2
    assert "key 'step'" in capsys.readouterr().err


def test_ssp_and_osp_exports_share_the_t0_values_and_the_not_exported_wording(fmus, tmp_path):
    from cosim.core import system as system_mod
    from cosim.interop import ssp
    sc = course_change(events=[{"time": 0.0, "set": {"autopilot.heading_setpoint": 0.5}},
                               {"time": 100.0, "set": {"autopilot.heading_setpoint": 0.2}}])
    structure, osp_skipped = osp.export(sc, fmus, tmp_path / "cfg")
    archive, ssp_skipped = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    event = [s for s in osp_skipped if s.startswith("events[1]")]
    assert event and [s.replace("OSP-IS", "SSP").replace("InitialValues", "parameter sets") for s in event] == \
        [s for s in ssp_skipped if s.startswith("events[1]")]
    initial = {iv.get("variable"): next(iter(iv)).get("value") for iv in ET.parse(structure).getroot().findall(
        "s:Simulators/s:Simulator[@name='autopilot']/s:InitialValues/s:InitialValue", NS)}
    ssv = ET.fromstring(zipfile.ZipFile(archive).read("resources/autopilot.ssv"))
    ssv_ns = {"ssv": ssp.NS["ssv"]}
    written = {p.get("name"): next(iter(p)).get("value") for p in ssv.findall("ssv:Parameters/ssv:Parameter", ssv_ns)}
    # the .ssv leaves out a String equal to the FMU's start (OMSimulator refuses ssv:String): mode = "nfad"
    assert initial == {**written, "mode": "nfad"} and "mode" not in written
    assert initial["heading_setpoint"] == "0.5"
    assert ssp.initial_values(system_mod.build(sc, fmus))["autopilot"]["heading_setpoint"] == ("Real", 0.5)
