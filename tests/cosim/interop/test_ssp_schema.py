"""Every scenario the project ships, and every variant of it, exported as SSP 1.0 is valid
against the SSP 1.0 XSDs that FMPy ships (fmpy/ssp/schema: SystemStructureDescription.xsd
and SystemStructureParameterValues.xsd, which include SystemStructureCommon.xsd), is read by
FMPy's SSP reader (which validates again) and by our importer; libcosim and ecos read the
forms that differ (no connection at all, multi-rate step hints, unit transformations).
What OMSimulator's C++ importer was measured to refuse is not written where it can be
avoided (docs/engines.md)."""
from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.core import scenario as scenario_mod
from cosim.errors import ScenarioError
from cosim.interop import ssp
from tests.support import REPO

etree = pytest.importorskip("lxml.etree")
import fmpy.ssp  # noqa: E402  (after the lxml check: FMPy's SSP reader needs lxml)
from fmpy.ssp.ssd import read_ssd  # noqa: E402

SCHEMAS = Path(fmpy.ssp.__file__).parent / "schema"
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def cases():
    """(id, scenario file, variant label or None) of every scenario and every variant."""
    found = []
    for toml in SCENARIOS:
        sc = scenario_mod.load(toml)
        found.append(pytest.param(toml, None, id=toml.stem))
        found += [pytest.param(toml, v.label, id=f"{toml.stem}[{v.label}]") for v in sc.variants]
    return found


@pytest.fixture(scope="module")
def schemas():
    return {kind: etree.XMLSchema(file=str(SCHEMAS / f"SystemStructure{kind}.xsd"))
            for kind in ("Description", "ParameterValues")}


def invalid(schema, text: bytes) -> list[str]:
    """The schema's complaints about one document ([] if it is valid)."""
    return [] if schema.validate(etree.parse(io.BytesIO(text))) else [str(e) for e in schema.error_log]


def case_of(toml: Path, label):
    sc = scenario_mod.load(toml)
    return sc if label is None else sc.with_variant(next(v for v in sc.variants if v.label == label))


SUMMED = {("swap_summed", "the master adds the noise")}  # a sum block: SSP 1.0 has none (refused on export)


@pytest.mark.parametrize("toml, label", cases())
def test_every_exported_scenario_is_valid_ssp_1_0_and_read_by_fmpy_and_by_us(toml, label, fmus, tmp_path, schemas):
    case = case_of(toml, label)
    if (toml.stem, label) in SUMMED:
        with pytest.raises(ScenarioError, match=r"sums 2 outputs into one input; SSP 1\.0 connects one output"):
            ssp.export(case, fmus, tmp_path / "x.ssp")
        return
    archive, _ = ssp.export(case, fmus, tmp_path / "x.ssp")
    with zipfile.ZipFile(archive) as z:
        documents = {n: z.read(n) for n in z.namelist() if n.endswith((".ssd", ".ssv"))}
    assert "SystemStructure.ssd" in documents
    for name, text in documents.items():
        schema = schemas["Description" if name.endswith(".ssd") else "ParameterValues"]
        assert invalid(schema, text) == [], name
    ssd = read_ssd(str(archive))  # FMPy: validates the SSD and each .ssv it binds, reads them
    assert sorted(c.name for c in ssd.system.elements) == sorted(case.components)
    back = ssp.load(archive, work_dir=tmp_path / "unpacked")
    assert set(back.components) == set(case.components)
    assert (back.step, back.stop_time) == (case.step, case.stop_time)


def test_the_schemas_are_fmpys_and_do_refuse_what_strict_importers_refuse(fmus, tmp_path, schemas):
    """The check can fail: an empty ssd:Connections (what pullout exported before) and an
    annotation outside ssc:Annotation are invalid."""
    sc = scenario_mod.load(REPO / "scenarios" / "pullout.toml")
    archive, _ = ssp.export(sc, fmus, tmp_path / "p.ssp")
    text = zipfile.ZipFile(archive).read("SystemStructure.ssd")
    assert b"<ssd:Connections" not in text  # pullout has no connection
    assert invalid(schemas["Description"], text) == []
    empty = text.replace(b"</ssd:Elements>", b"</ssd:Elements><ssd:Connections />")
    assert any("Connections" in e for e in invalid(schemas["Description"], empty))
    bare = text.replace(b"<ssd:DefaultExperiment", b"<ssd:Annotations><osp:StepSizeHint value='1'/></ssd:Annotations>"
                        b"<ssd:DefaultExperiment", 1)
    assert invalid(schemas["Description"], bare)


def test_single_rate_exports_carry_no_component_annotations_and_no_default_strings(fmus, tmp_path):
    """course_change as OMSimulator's C++ importer needs it (measured: it refuses
    ssd:Annotations in a Component and ssv:String): mode = "nfad" is the FMU's start, the
    three components step at the base step. A String that differs from the start is kept."""
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    archive, _ = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    with zipfile.ZipFile(archive) as z:
        ssd, ssv = z.read("SystemStructure.ssd").decode(), z.read("resources/autopilot.ssv").decode()
    assert "StepSizeHint" not in ssd and ssd.count("<ssd:Annotations>") == 1  # the DefaultExperiment's
    assert "FixedStepAlgorithm" in ssd and "ssv:String" not in ssv and 'name="steering_step"' in ssv
    pid = sc.model_copy(update={"components": {**sc.components, "autopilot": sc.components["autopilot"].model_copy(
        update={"parameters": {"mode": "pid"}})}})
    archive, _ = ssp.export(pid, fmus, tmp_path / "pid.ssp")
    assert '<ssv:String value="pid" />' in zipfile.ZipFile(archive).read("resources/autopilot.ssv").decode()
    back = ssp.load(archive, work_dir=tmp_path / "back")
    assert back.components["autopilot"].parameters["mode"] == "pid"


def test_connector_units_are_defined_in_the_ssd_as_the_fmus_define_them(fmus, tmp_path):
    from cosim.core import model_description
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    archive, _ = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    root = etree.fromstring(zipfile.ZipFile(archive).read("SystemStructure.ssd"))
    ns = ssp.NS
    used = {r.get("unit") for r in root.iterfind(".//ssd:Connector/ssc:Real", ns) if r.get("unit")}
    defined = {u.get("name"): u.find("ssc:BaseUnit", ns) for u in root.iterfind("ssd:Units/ssc:Unit", ns)}
    assert used and used == set(defined)
    energy = model_description.read(fmus / "NfadAutopilot.fmu").units["deg2"]  # J in deg^2: a scaled unit
    assert int(defined["deg2"].get("rad")) == 2 and float(defined["deg2"].get("factor")) == energy.factor
    assert defined["rad/s"].attrib == {"s": "-1", "rad": "1"}


@pytest.mark.parametrize("scenario_file", ["pullout.toml", "course_change.toml"])
def test_libcosim_and_ecos_read_an_export_without_connections_or_component_annotations(fmus, tmp_path,
                                                                                        scenario_file):
    """pullout has no connection (so no ssd:Connections; its rudder order here set at t0,
    which SSP holds), course_change no step hints: both engines load the archive and step
    it like our master."""
    pytest.importorskip("libcosimpy")
    ecospy = pytest.importorskip("ecospy")
    from cosim.core import simulation
    from cosim.core.recorder import read_csv
    from cosim.interop import engines
    from tests.support.interop import step_ecos
    sc = scenario_mod.load(REPO / "scenarios" / scenario_file)
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source", "variants"})
    data["stop_time"] = 20.0
    if scenario_file == "pullout.toml":
        data["events"] = [{"time": 0.0, "set": {"ship.rudder_order": {"value": 20.0, "unit": "deg"}}}]
    case = scenario_mod.from_dict(data, f"{sc.name} (test)", sc.source)
    assert ssp.not_exported(case, "SSP") == []
    ours = read_csv(simulation.run(case, fmus=fmus, out=tmp_path / "ours").result_csv)
    theirs = engines.run_libcosim_ssp(case, fmus, tmp_path)
    archive = tmp_path / f"{case.name}.ssp"  # run_libcosim_ssp's export
    assert np.max(np.abs(theirs["ship.heading"] - ours["ship.heading"])) < 1e-12
    rows = step_ecos(ecospy.EcosSimulation(step_size=case.step, ssp_path=str(archive)), ["ship.heading"],
                     case.stop_time, case.step, ssp.PARAMETER_SET)
    assert np.max(np.abs(rows[:, 0] - ours["ship.heading"])) < 1e-9
    assert np.ptp(ours["ship.heading"]) > 0.01  # the ship did turn
