"""OSP configurations (cosim/osp.py, OSP-IS 0.1): what the export writes is checked
against the FMUs' modelDescriptions and against libcosim's own XML schema; the import
runs it bit for bit like the scenario; what OSP-IS cannot hold is reported naming the
scenario item, and what this master cannot run is refused naming the element."""
import math
import re
import shutil
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from cosim import cli, osp, scenario as scenario_mod, simulation
from cosim.postprocess import read_csv

REPO = Path(__file__).resolve().parents[2]
NS = {"s": osp.SYSTEM_NS, "m": osp.MODEL_NS}
STOP = 200.0


def course_change(stop=STOP, **changes):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, **changes)
    return scenario_mod.from_dict(data, "course_change (test)", sc.source)


def with_current(stop=STOP):
    """course_change with a 1 m/s current: the current velocity (a LinearVelocity group
    connection in the OSP form) then moves the ship."""
    sc = course_change(stop)
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["components"]["disturbances"]["parameters"] = {"current_speed": 1.0, "current_direction": 1.0}
    return scenario_mod.from_dict(data, "course_change with current", sc.source)


def c_ship_case(stop=STOP, visibility="communication_point"):
    """The swap case with the C ship in degrees (unit conversions on five connections)
    and a 0.5 s autopilot (multi-rate; libcosim's output visibility by default)."""
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, output_visibility=visibility, metrics={})
    data["components"]["autopilot"]["step"] = 0.5
    data["steering"]["step"] = 0.0
    data["logging"] = {"variables": ["ship.psi_deg", "ship.delta_deg", "autopilot.rudder_order"]}
    return scenario_mod.from_dict(data, "swap C ship 0.5 s", sc.source)


def model_variables(fmu: Path) -> dict:
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    return {v.get("name"): (v.get("causality"), next(iter(v)).get("unit")) for v in root.iter("ScalarVariable")}


def assert_libcosim_schema_accepts(structure: Path):
    """Validate against the OspSystemStructure XSD that libcosim itself validates with
    (0.1.1, embedded in libcosimc; strict OSP-IS 0.1 plus EndTime)."""
    pytest.importorskip("libcosimpy")
    etree = pytest.importorskip("lxml.etree")
    import libcosimpy
    binary = (Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so").read_bytes()
    found = re.search(rb"<\?xml[^>]*\?>\s*(?:<!--.*?-->\s*)?<xs:schema[^>]*OSPSystemStructure.*?</xs:schema>",
                      binary, re.S)
    assert found, "no OspSystemStructure schema found in libcosimc"
    schema = etree.XMLSchema(etree.fromstring(found.group(0)))
    assert schema.validate(etree.parse(str(structure))), schema.error_log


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


def test_unconverted_or_wrongly_converted_units_are_refused(fmus, tmp_path):
    structure, text = _exported(fmus, tmp_path, c_ship_case())
    wrong = re.sub(r'(name="to_ship_delta_cmd_deg" factor=")[^"]+"', r'\g<1>57.0"', text)
    structure.write_text(wrong)
    with pytest.raises(scenario_mod.ScenarioError, match="LinearTransformation 'to_ship_delta_cmd_deg'.*57.0"):
        osp.load(structure)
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
    a, b = read_csv(tmp_path / "a" / "short.csv"), read_csv(tmp_path / "b" / "short.csv")
    assert len(a["time"]) == 501 and np.array_equal(a["ship.heading"], b["ship.heading"])
    assert cli.main(["export-osp", "steering_step", "--variant", "9 s", "--fmus", str(fmus),
                     "--out", str(tmp_path / "x")]) == 2
    broken = tmp_path / "broken.xml"
    broken.write_text("<OspSystemStructure")
    assert cli.main(["run", str(broken), "-q", "--no-plots"]) == 2
