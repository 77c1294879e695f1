"""A connection's gain and offset (to = gain * converted(from) + offset) exported as an SSP
LinearTransformation and as an OSP-IS LinearTransformation function, and read back by our
importers as the same gain and offset: the re-run gives the TOML run's CSV bit for bit, and
libcosim and ecos, which apply the transformation alone, run the same loop."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.errors import ScenarioError
from cosim.interop import osp, ssp
from tests.support import REPO
from tests.support.scenarios import write_toml

STOP = 120.0
GAINS = {  # connection target -> (gain, offset): a rudder bias after rad -> deg, a stronger sea
    "ship.delta_cmd_deg": (0.3, 1.0),
    "ship.psi_noise_deg": (2.0, 0.0),
    "disturbances.heading": (1.0, 0.05),  # deg -> rad, then + 0.05 rad
}


def gain_case_data(fmus, gains=GAINS) -> dict:
    """swap.toml's 'C ship' (the third-party C ship in degrees, our NFAD autopilot): five
    unit-converting connections, three of them with a gain or an offset."""
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    data = case.model_dump(mode="json", by_alias=True, exclude_none=True,
                           exclude={"source", "variants", "references", "compare"})
    data.update(name="swap_gains", stop_time=STOP, metrics={}, plots={})
    for component in data["components"].values():
        component["fmu"] = component["fmu"].replace("{fmus}", str(fmus))
    for connection in data["connections"]:
        gain, offset = gains.get(connection["to"], (1.0, 0.0))
        connection.update(gain=gain, offset=offset)
    return data


def logged_like(data: dict, imported) -> dict:
    """The case logging what the imported scenario logs (every output), so the CSVs compare byte for byte."""
    return {**data, "logging": {"variables": list(imported.logging.variables)}}


def csv_bytes(sc, out, fmus=None) -> bytes:
    return simulation.run(sc, fmus=fmus, out=out).result_csv.read_bytes()


def test_an_exported_gain_and_offset_read_back_give_the_toml_runs_csv_bit_for_bit(fmus, tmp_path):
    data = gain_case_data(fmus)
    archive, skipped = ssp.export(scenario_mod.from_dict(data, "gains"), fmus, tmp_path / "gains.ssp")
    assert skipped == []
    imported = ssp.load(archive, work_dir=tmp_path / "unpacked")
    structure, _ = osp.export(scenario_mod.from_dict(data, "gains"), fmus, tmp_path / "gains_osp")
    from_osp = osp.load(structure)
    for back in (imported, from_osp):
        read = {c.target: (c.gain, c.offset) for c in back.connections}
        for target, (gain, offset) in GAINS.items():
            assert read[target][0] == pytest.approx(gain, rel=1e-15) and read[target][1] == pytest.approx(offset, abs=1e-15)
        assert read["autopilot.heading_measured"] == (1.0, 0.0)  # a unit conversion alone stays one
    toml = scenario_mod.load(write_toml(tmp_path / "swap_gains.toml", logged_like(data, imported)))
    expected = csv_bytes(toml, tmp_path / "toml")
    assert csv_bytes(imported, tmp_path / "from_ssp") == expected
    toml_osp = scenario_mod.load(write_toml(tmp_path / "swap_gains_osp.toml", logged_like(data, from_osp)))
    assert csv_bytes(from_osp, tmp_path / "from_osp") == csv_bytes(toml_osp, tmp_path / "toml_osp")
    plain = read_csv(simulation.run(scenario_mod.from_dict(logged_like(gain_case_data(fmus, {}), imported), "no gains"),
                                    out=tmp_path / "p").result_csv)
    ours = read_csv(simulation.run(toml, out=tmp_path / "again").result_csv)
    assert np.max(np.abs(ours["ship.psi_deg"] - plain["ship.psi_deg"])) > 1.0  # the gains do change the run (deg)


def test_libcosim_and_ecos_apply_the_exported_gain_and_offset_as_our_master_does(fmus, tmp_path):
    pytest.importorskip("libcosimpy")
    ecospy = pytest.importorskip("ecospy")
    from cosim.interop import engines
    from tests.support.interop import step_ecos
    data = gain_case_data(fmus)
    data["logging"] = {"variables": ["ship.psi_deg", "autopilot.rudder_order"]}
    sc = scenario_mod.from_dict(data, "gains")
    ours = read_csv(simulation.run(sc, out=tmp_path / "ours").result_csv)
    for run in (engines.run_libcosim_ssp, engines.run_libcosim_osp):
        theirs = run(sc, fmus, tmp_path)
        deviation = np.max(np.abs(theirs["ship.psi_deg"] - ours["ship.psi_deg"]))
        print(f"{run.__name__}: heading deviation {deviation:.3g} deg")
        assert deviation < 1e-10
    rows = step_ecos(ecospy.EcosSimulation(step_size=sc.step, ssp_path=str(tmp_path / f"{sc.name}.ssp")),
                     ["ship.psi_deg"], STOP, sc.step, ssp.PARAMETER_SET)
    deviation = np.max(np.abs(rows[:, 0] - ours["ship.psi_deg"]))
    print(f"ecos (SSP): heading deviation {deviation:.3g} deg")
    assert deviation < 1e-9


def _edited(archive, tmp_path, edit):
    """The archive's SSD edited, as an unpacked folder."""
    folder = tmp_path / "edited"
    with zipfile.ZipFile(archive) as z:
        z.extractall(folder)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(edit(ssd.read_text()))
    return folder


def test_a_foreign_transformation_reads_as_a_gain_where_its_meaning_is_decided(fmus, tmp_path):
    """Between the same units (rad -> rad) a LinearTransformation without
    suppressUnitConversion means the same in SSP 1.0 and in libcosim: read as a gain. Between
    different units it does not (SSP: on top of the unit conversion; libcosim, ecos: alone):
    refused, naming the connection."""
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml").model_copy(update={"stop_time": 20.0})
    archive, _ = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    same_units = _edited(archive, tmp_path / "a", lambda t: t.replace(
        'endElement="ship" endConnector="heading_disturbance" />', 'endElement="ship" endConnector="heading_disturbance">'
        '<ssc:LinearTransformation factor="2.5" offset="0.01" /></ssd:Connection>'))
    back = ssp.load(same_units)
    connection = next(c for c in back.connections if c.target == "ship.heading_disturbance")
    assert (connection.gain, connection.offset) == (2.5, 0.01)

    swap = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = swap.with_variant(next(v for v in swap.variants if v.label == "C ship")).model_copy(update={"stop_time": 20.0})
    archive, _ = ssp.export(case, fmus, tmp_path / "c.ssp")
    unsuppressed = _edited(archive, tmp_path / "b", lambda t: t.replace(
        'endConnector="delta_cmd_deg" suppressUnitConversion="true"', 'endConnector="delta_cmd_deg"'))
    assert 'endConnector="delta_cmd_deg" suppressUnitConversion' not in (unsuppressed / "SystemStructure.ssd").read_text()
    # the unit conversion itself (rad -> deg) without the flag is still read as that conversion
    rudder = next(c for c in ssp.load(unsuppressed).connections if c.target == "ship.delta_cmd_deg")
    assert (rudder.gain, rudder.offset) == (1.0, 0.0)
    doubled = _edited(archive, tmp_path / "c", lambda t: t.replace(
        'endConnector="delta_cmd_deg" suppressUnitConversion="true"', 'endConnector="delta_cmd_deg"').replace(
        'factor="57.29577951308232"', 'factor="114.59155902616465"', 1))
    with pytest.raises(ScenarioError, match=r"Connection autopilot.rudder_order -> ship.delta_cmd_deg: "
                                            r"LinearTransformation factor 114.59.* without suppressUnitConversion.*"
                                            r"not decided"):
        ssp.load(doubled)



def _fake_system(pairs):
    """A built system as read_transformations sees it: links with typed ends and a conversion."""
    from types import SimpleNamespace as NS

    from cosim.core import units

    def end(dotted, vtype):
        component, name = dotted.split(".")
        return NS(component=component, variable=NS(name=name, type=vtype))
    return NS(links=[NS(source=end(a, vtype), target=end(b, vtype), convert=units.Conversion(*conversion))
                     for a, b, vtype, conversion in pairs])


def test_a_transformation_on_integer_values_is_refused_naming_it():
    from cosim.interop._common import Transformation, read_transformations
    system = _fake_system([("a.n", "b.n", "Integer", (1.0, 0.0))])
    data = {"connections": [{"from": "a.n", "to": "b.n"}]}
    with pytest.raises(ScenarioError, match=r"Connection a.n -> b.n: LinearTransformation factor 2.0 .*Integer"):
        read_transformations(data, [Transformation(0, "a.n", "b.n", 2.0, 0.0, "x.ssd: Connection a.n -> b.n")],
                             lambda d: system)
    assert data["connections"][0] == {"from": "a.n", "to": "b.n"}


def test_gains_read_back_to_the_bit_over_unit_conversions():
    """For 100 000 seeded random gains and offsets on rad -> deg and deg -> rad (with and
    without a unit offset), the exported factor and offset (gain * unit factor, gain * unit
    offset + offset) give back a gain and offset whose conversion is the exported one to the
    bit. Plain division and subtraction miss a few (measured: 3 of 100 000, all offsets)."""
    import math
    import random

    from cosim.core import units
    from cosim.interop._common import as_gain_and_offset
    rng = random.Random(11)
    misses, naive_misses, n = 0, 0, 100_000
    for k in range(n):
        unit = units.Conversion(180.0 / math.pi if k % 2 else math.pi / 180.0, 0.0 if k % 4 < 2 else 273.15)
        gain, offset = rng.uniform(-10, 10), rng.uniform(-5, 5)
        exported = (gain * unit.factor, gain * unit.offset + offset)
        g, o = as_gain_and_offset(unit, *exported)
        misses += (g * unit.factor, g * unit.offset + o) != exported
        naive = exported[0] / unit.factor
        naive_misses += (naive * unit.factor, naive * unit.offset + (exported[1] - naive * unit.offset)) != exported
    print(f"bit-exact misses: {misses} of {n}; plain division: {naive_misses} of {n}")
    assert misses == 0 and naive_misses > 0
