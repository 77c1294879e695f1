"""The course_change loop with our ShipPlant replaced by the third-party C
LinearNomotoShip (degrees, other names) through a scenario variant: the master
converts rad <-> deg on the connections, and the heading stays in a tight tube around
the baseline (ShipPlant with the linear Nomoto term, same K and T, ideal rate limiter).

Measured (300 s, 50 deg course change, NFAD, 8 s steering, chapter-5 disturbances):
heading deviation at most 1.2e-5 deg (2.2e-5 deg over 1000 s), rudder angle 3.6e-5 deg;
asserted: heading within 1e-4 deg, rudder within 5e-4 deg. The nonlinear ('listing')
ShipPlant (same K, T) leaves that tube by far (5.7 deg), so the tube tells ships apart.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.analysis import metrics
from cosim.core import simulation
from tests.support.scenarios import build_scenario, loop_dict, read_columns

STOP = 300.0
HEADING_TOL_DEG = 1e-4
RUDDER_TOL_DEG = 5e-4


def swap_scenario(c_fmus, ship_parameters=None):
    data = loop_dict(STOP)
    data["components"]["ship"]["parameters"] = ship_parameters or {
        "nonlinear_term": "linear", "K": 0.08, "T": 39.09, "servo_time_constant": 0.0}
    data["connections"] = [c for c in data["connections"] if "current_velocity" not in c["to"]]
    data["logging"] = {"variables": {
        "heading": {"variable": "ship.heading", "unit": "rad"},
        "rudder": {"variable": "ship.rudder_angle", "unit": "deg"},
        "order": "autopilot.rudder_order"}}
    data["variants"] = [
        {"label": "ours"},
        {"label": "C ship",
         "components": {"ship": {"fmu": str(c_fmus["LinearNomotoShip"]),
                                 "parameters": {"K_gain": 0.08, "T_const": 39.09,
                                                "max_rudder": 35.0, "max_rudder_rate": 5.0}}},
         "connections": [
             {"from": "autopilot.rudder_order", "to": "ship.delta_cmd_deg"},
             {"from": "disturbances.disturbance_rudder", "to": "ship.delta_dist_deg"},
             {"from": "disturbances.heading_disturbance", "to": "ship.psi_noise_deg"},
             {"from": "ship.psi_meas_deg", "to": "autopilot.heading_measured"},
             {"from": "ship.r_degps", "to": "autopilot.yaw_rate"},
             {"from": "ship.psi_deg", "to": "disturbances.heading"}],
         "logging": {"variables": {
             "heading": {"variable": "ship.psi_deg", "unit": "rad"},
             "rudder": {"variable": "ship.delta_deg", "unit": "deg"},
             "order": "autopilot.rudder_order"}}},
    ]
    return build_scenario(data)


@pytest.fixture(scope="module")
def runs(built_fmus, c_fmus, tmp_path_factory):
    fmus = built_fmus["ShipPlant"].parent
    sc = swap_scenario(c_fmus)
    out = {}
    for variant in sc.variants:
        case = sc.with_variant(variant)
        sim = simulation.run(case, fmus=fmus, out=tmp_path_factory.mktemp("swap"))
        out[variant.label] = (sim, {k: np.array(v) for k, v in read_columns(sim.result_csv).items()})
    return out


def test_the_swapped_connections_convert_units(runs):
    sim, _ = runs["C ship"]
    factors = {(l.source.variable.name, l.target.variable.name): l.convert.factor for l in sim.system.links}
    assert factors[("rudder_order", "delta_cmd_deg")] == pytest.approx(180.0 / math.pi, rel=1e-15)
    assert factors[("psi_meas_deg", "heading_measured")] == pytest.approx(math.pi / 180.0, rel=1e-15)
    assert factors[("r_degps", "yaw_rate")] == pytest.approx(math.pi / 180.0, rel=1e-15)
    assert factors[("disturbance_rudder", "delta_dist_deg")] == pytest.approx(180.0 / math.pi, rel=1e-15)
    assert sim.metadata["status"] == "completed"
    assert sim.metadata["fmus"]["ship"]["model_identifier"] == "LinearNomotoShip"


def test_both_runs_make_the_course_change(runs):
    for label, (_, c) in runs.items():
        assert len(c["time"]) == 3001 and c["time"][-1] == STOP
        heading = np.degrees(c["heading"])
        assert heading[0] == 0.0 and heading.max() > 49.0, label
        assert abs(heading[-1] - 50.0) < 3.0, label


def test_the_c_ship_heading_stays_in_the_tube(runs):
    _, ours = runs["ours"]
    _, theirs = runs["C ship"]
    assert np.array_equal(ours["time"], theirs["time"])
    dev = np.degrees(np.max(np.abs(ours["heading"] - theirs["heading"])))
    rudder_dev = np.max(np.abs(ours["rudder"] - theirs["rudder"]))
    print(f"swap: max heading deviation {dev:.3g} deg, rudder {rudder_dev:.3g} deg")
    assert dev < HEADING_TOL_DEG, dev
    assert rudder_dev < RUDDER_TOL_DEG, rudder_dev
    r = metrics.tube_compare(ours["time"], ours["heading"], theirs["time"], theirs["heading"],
                             abs_tol=math.radians(HEADING_TOL_DEG))
    assert r["passed"] and r["max_deviation"] == pytest.approx(math.radians(dev), rel=1e-9)
    # the orders of the (same) autopilot agree too
    assert np.max(np.abs(ours["order"] - theirs["order"])) < math.radians(1e-3)


def test_the_tube_tells_a_different_ship_apart(runs, built_fmus, c_fmus, tmp_path):
    """Our nonlinear ('listing') ship with the same K, T is far outside that tube."""
    sc = swap_scenario(c_fmus, ship_parameters={"nonlinear_term": "listing", "servo_time_constant": 0.0})
    sim = simulation.run(sc.with_variant(sc.variants[0]), fmus=built_fmus["ShipPlant"].parent, out=tmp_path)
    other = read_columns(sim.result_csv)
    _, ours = runs["ours"]
    dev = math.degrees(np.max(np.abs(np.array(other["heading"]) - ours["heading"])))
    assert dev > 100 * HEADING_TOL_DEG, dev
