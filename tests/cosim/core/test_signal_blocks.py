"""Signal blocks on connections: to = gain * sum(from) + offset, each output converted to
the input's unit first (SSP's and OSP-IS's LinearTransformation; OSP-IS's Sum); the
exports hold a gain and offset and refuse a sum with the reason."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.core import simulation, system
from cosim.core.recorder import read_csv
from cosim.errors import ContainerError, ScenarioError
from cosim.interop import container, osp, ssp
from tests.support.scenarios import build_scenario, loop_dict

SUMMED = {"from": ["ship.psi_deg", "disturbances.heading_disturbance"], "to": "autopilot.heading_measured"}


def c_ship_loop(c_fmus, stop_time=60.0, summed=True):
    """Our PID autopilot steering the third-party C ship (deg); the master adds the
    heading disturbance (rad) onto the ship's true heading on the way to the autopilot."""
    data = loop_dict(stop_time)
    data["components"]["ship"] = {"fmu": str(c_fmus["LinearNomotoShip"])}
    data["components"]["autopilot"]["parameters"] = {"mode": "pid"}
    data["connections"] = [
        {"from": "autopilot.rudder_order", "to": "ship.delta_cmd_deg"},
        {"from": "disturbances.disturbance_rudder", "to": "ship.delta_dist_deg"},
        {"from": list(SUMMED["from"]), "to": SUMMED["to"]} if summed
        else {"from": "ship.psi_meas_deg", "to": "autopilot.heading_measured"},
        {"from": "ship.psi_deg", "to": "disturbances.heading"}]
    data["logging"] = {"variables": {
        "heading": "ship.psi_deg",
        "noise": {"variable": "disturbances.heading_disturbance", "unit": "deg"},
        "measured": {"variable": "autopilot.heading_measured", "unit": "deg"}}}
    return data


def test_a_summing_connection_gives_the_input_the_sum_of_the_converted_outputs(c_fmus, fmus_dir, tmp_path):
    sim = simulation.run(build_scenario(c_ship_loop(c_fmus)), fmus=fmus_dir, out=tmp_path)
    c = read_csv(sim.result_csv)
    assert c.unit("heading") == "deg" and c.unit("measured") == "deg"
    # Jacobi: the input set at t_k (from the outputs visible at t_k) is what the row at t_k+1 reads back
    expected = c["heading"][:-1] + c["noise"][:-1]
    assert np.max(np.abs(c["noise"])) > 0.01  # the sea does disturb the heading
    np.testing.assert_allclose(c["measured"][1:], expected, rtol=1e-12, atol=1e-12)
    links = [link for link in sim.system.links if link.target.variable.name == "heading_measured"]
    assert [link.terms for link in links] == [2, 2]
    assert links[0].convert.factor == pytest.approx(math.pi / 180.0, rel=1e-15) and links[1].convert.identity


def test_gain_and_offset_apply_after_the_unit_conversion(c_fmus, fmus_dir):
    data = c_ship_loop(c_fmus, summed=False)
    data["connections"][0].update(gain=0.5, offset=1.0)  # rad -> deg, then * 0.5, + 1 deg
    link = system.build(build_scenario(data), fmus_dir).links[0]
    assert link.convert.factor == pytest.approx(0.5 * 180.0 / math.pi, rel=1e-15)
    assert link.convert.offset == 1.0
    assert link.convert(math.radians(10.0)) == pytest.approx(6.0, rel=1e-14)


def test_summed_gain_and_offset_count_the_offset_once(c_fmus, fmus_dir):
    data = c_ship_loop(c_fmus)
    data["connections"][2].update(gain=2.0, offset=0.25)
    links = [x for x in system.build(build_scenario(data), fmus_dir).links if x.terms == 2]
    total = sum(x.convert(v) for x, v in zip(links, (10.0, 0.1)))  # 10 deg, 0.1 rad
    assert total == pytest.approx(2.0 * (math.radians(10.0) + 0.1) + 0.25, rel=1e-14)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["connections"].append({"from": "ship.r_degps", "to": "autopilot.heading_measured"}),
     "list them in one connection"),
    (lambda d: d["connections"][2].update({"from": ["ship.psi_deg", "ship.r_degps"]}), "different quantities"),
    (lambda d: d["connections"][2].update({"from": ["ship.psi_deg", "autopilot.heading_setpoint"]}),
     "a connection starts at an output"),
])
def test_a_sum_that_cannot_work_is_refused_before_the_run_naming_the_connection(c_fmus, fmus_dir, change,
                                                                                message):
    data = c_ship_loop(c_fmus)
    change(data)
    with pytest.raises(ScenarioError, match=message) as info:
        system.build(build_scenario(data), fmus_dir)
    assert "connections[" in str(info.value)


def test_a_sum_of_one_output_or_of_one_output_twice_is_refused_by_the_scenario(c_fmus):
    for sources in (["ship.psi_deg"], ["ship.psi_deg", "ship.psi_deg"]):
        data = c_ship_loop(c_fmus)
        data["connections"][2]["from"] = sources
        with pytest.raises(ScenarioError, match=r"connections\[2\]\.from"):
            build_scenario(data)


def test_the_exports_refuse_a_sum_with_the_reason(c_fmus, fmus_dir, tmp_path):
    sc = build_scenario(c_ship_loop(c_fmus))
    with pytest.raises(ScenarioError, match=r"connections\[2\].*sums 2 outputs.*SSP 1.0 connects one output"):
        ssp.export(sc, fmus_dir, tmp_path / "summed.ssp")
    assert not (tmp_path / "summed.ssp").exists()
    with pytest.raises(ScenarioError, match=r"connections\[2\].*sums 2 outputs.*Sum"):
        osp.export(sc, fmus_dir, tmp_path / "osp")
    with pytest.raises(ContainerError, match=r"connections\[2\].*signal block"):
        container.plan(sc, fmus_dir)


def test_an_ssp_export_holds_a_gain_and_offset_as_its_linear_transformation(c_fmus, fmus_dir, tmp_path):
    import zipfile
    data = c_ship_loop(c_fmus, summed=False)
    data["connections"][0].update(gain=0.5, offset=1.0)
    archive, _ = ssp.export(build_scenario(data), fmus_dir, tmp_path / "gain.ssp")
    ssd = zipfile.ZipFile(archive).read("SystemStructure.ssd").decode()
    factor = 0.5 * 180.0 / math.pi
    assert f'factor="{factor!r}"' in ssd and 'offset="1.0"' in ssd
