"""Metrics with any FMU: each logged column's unit is taken into account (a heading logged
in degrees gives the same metrics as one in radians), a column whose unit cannot serve a
metric is refused before the run, and ``updates`` (an autopilot's update counter) gives J
and the steering operations of a third-party autopilot (the project's C PID, degrees)."""
from __future__ import annotations

import copy
import math
import shutil

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.analysis import evaluate, metrics
from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.columns import Columns
from cosim.core.recorder import read_csv
from cosim.errors import ScenarioError, UnitError
from tests.support.scenarios import build_scenario

ROOT = __import__("pathlib").Path(__file__).resolve().parents[3]
HEADLINE = ("J_deg2", "steering_operations", "rudder_changes", "integral_delta_sq_rad2s", "overshoot_deg",
            "rise_time_s", "settling_time_s")


def c_ship_case(c_fmus, logging: dict, stop_time: float = 600.0) -> dict:
    """scenarios/swap.toml's 'C ship' case (our PID autopilot, the third-party C ship in deg)."""
    sc = scenario_mod.load(ROOT / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["components"]["ship"]["fmu"] = str(c_fmus["LinearNomotoShip"])
    data["stop_time"] = stop_time
    data["logging"] = {"variables": logging}
    data.pop("plots", None)  # the figures' columns are the case's own choice, not these
    return data


def headline(data, fmus_dir, out):
    sc = build_scenario(data)
    sim = simulation.run(sc, fmus=fmus_dir, out=out)
    return evaluate.evaluate(sc, read_csv(sim.result_csv))["course_keeping"]


def test_a_heading_logged_in_degrees_gives_the_metrics_of_one_logged_in_radians(c_fmus, fmus_dir, tmp_path):
    """The README's 'Swap a component' followed literally: the C ship's heading logged as it
    comes (deg). Before units were taken into account: overshoot 224.852 deg, rise 8.4 s."""
    in_rad = headline(c_ship_case(c_fmus, {"heading": {"variable": "ship.psi_deg", "unit": "rad"},
                                           "rudder_order": {"variable": "autopilot.rudder_order", "unit": "rad"}}),
                      fmus_dir, tmp_path / "rad")
    in_deg = headline(c_ship_case(c_fmus, {"heading": "ship.psi_deg",
                                           "rudder_order": {"variable": "autopilot.rudder_order", "unit": "deg"}}),
                      fmus_dir, tmp_path / "deg")
    print("deg-logged:", {k: in_deg[k] for k in HEADLINE})
    for key in HEADLINE:
        if math.isnan(in_rad[key]):
            assert math.isnan(in_deg[key]), key
        else:
            assert in_deg[key] == pytest.approx(in_rad[key], rel=1e-12, abs=1e-12), key
    assert 0.0 < in_deg["overshoot_deg"] < 10.0 and in_deg["rise_time_s"] > 100.0


@pytest.mark.parametrize("column, words", [
    ("ship.r_degps", ["metrics.course_keeping.heading", "'heading'", "'deg/s'", "an angle"]),
    ("ship.delta_cmd_deg", []),  # an angle in deg (an input, logged): accepted
])
def test_a_column_whose_unit_cannot_serve_a_metric_is_refused_before_the_run(c_fmus, fmus_dir, tmp_path,
                                                                             column, words):
    data = c_ship_case(c_fmus, {"heading": column, "rudder_order": "autopilot.rudder_order"}, stop_time=1.0)
    out = tmp_path / "out"
    if not words:
        simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=out)
        return
    with pytest.raises(ScenarioError) as info:
        simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=out)
    for word in words:
        assert word in str(info.value), str(info.value)
    assert not out.exists()


def test_a_column_without_a_unit_cannot_serve_as_an_angle(c_fmus, fmus_dir):
    data = c_ship_case(c_fmus, {"heading": "ship.psi_deg", "rudder_order": "autopilot.steering_operations"}, 1.0)
    with pytest.raises(ScenarioError, match=r"metrics.course_keeping.rudder: column 'rudder_order' has no unit"):
        simulation.Simulation(build_scenario(data), fmus=fmus_dir)


def test_columns_give_a_column_in_a_wanted_unit_and_refuse_another_quantity():
    c = Columns({"time": np.array([0.0, 1.0]), "heading": np.array([90.0, 180.0]), "n": np.array([1.0, 2.0])},
                {"time": "s", "heading": "deg", "n": None})
    np.testing.assert_allclose(c.in_unit("heading", "rad"), [math.pi / 2, math.pi], rtol=1e-15)
    np.testing.assert_allclose(c.in_unit("time", "ms"), [0.0, 1000.0])
    with pytest.raises(UnitError, match="different quantities"):
        c.in_unit("heading", "m")
    with pytest.raises(UnitError, match="column 'n' has no known unit"):
        c.in_unit("n", "rad")
    assert c.in_unit("n", "rad", assume="rad").tolist() == [1.0, 2.0]


# ------------------------------------------------------------------ the update counter

PID_STOP = 300.0
PID_PARAMETERS = {"limit_deg": 35.0, "sample_period": 8.0}


def pid_loop(c_fmus, updates: bool) -> dict:
    """The C ship steered by the C PID, both in degrees, no [steering] table: the metric
    knows the PID's instants only from its counter n_orders."""
    data = {
        "name": "c_pid", "stop_time": PID_STOP, "step": 0.1, "order": ["ship", "pid"],
        "components": {"ship": {"fmu": str(c_fmus["LinearNomotoShip"])},
                       "pid": {"fmu": str(c_fmus["PlainPidAutopilot"]), "parameters": dict(PID_PARAMETERS)}},
        "connections": [{"from": "pid.rudder_cmd_deg", "to": "ship.delta_cmd_deg"},
                        {"from": "ship.psi_meas_deg", "to": "pid.course_meas_deg"}],
        "events": [{"time": 0.0, "set": {"pid.course_ref_deg": 50.0}}],
        "logging": {"variables": {"heading": "ship.psi_deg", "order": "pid.rudder_cmd_deg", "n": "pid.n_orders"}},
        "metrics": {"course_keeping": {"heading": "heading", "rudder": "order", "setpoint_deg": 50.0}},
    }
    if updates:
        data["metrics"]["course_keeping"]["updates"] = "n"
    return copy.deepcopy(data)


class _Slave:
    def __init__(self, path, name):
        self.md = read_model_description(str(path))
        self.dir = fmpy.extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate()

    def set(self, **values):
        for name, value in values.items():
            self.s.setReal([self.vr[name]], [float(value)])

    def real(self, name):
        return self.s.getReal([self.vr[name]])[0]

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def independent_pid_sum(c_fmus, h=0.1):
    """The same loop driven directly with fmpy (Jacobi: both read at t_k, then both step):
    the sum of the squared orders [deg^2] at the PID's own updates (whenever n_orders
    grew, the t0 order included) and their number."""
    ship, pid = _Slave(c_fmus["LinearNomotoShip"], "ship"), _Slave(c_fmus["PlainPidAutopilot"], "pid")
    try:
        for fmu in (ship, pid):
            fmu.s.setupExperiment(startTime=0.0, stopTime=PID_STOP)
            fmu.s.enterInitializationMode()
        pid.set(**PID_PARAMETERS, course_ref_deg=50.0)
        ship.set(delta_cmd_deg=pid.real("rudder_cmd_deg"))
        ship.s.exitInitializationMode()
        pid.set(course_meas_deg=ship.real("psi_meas_deg"))
        pid.s.exitInitializationMode()
        n_vr = pid.vr["n_orders"]
        count = pid.s.getInteger([n_vr])[0]
        total = pid.real("rudder_cmd_deg") ** 2 * count  # the t0 order (count 1)
        ticks = int(round(PID_STOP / h))
        for k in range(ticks):
            order, psi = pid.real("rudder_cmd_deg"), ship.real("psi_meas_deg")
            ship.set(delta_cmd_deg=order)
            pid.set(course_meas_deg=psi)
            t, size = k * h, (PID_STOP - k * h if k == ticks - 1 else h)
            ship.s.doStep(t, size)
            pid.s.doStep(t, size)
            n = pid.s.getInteger([n_vr])[0]
            assert n - count in (0, 1)
            if n != count:
                total += pid.real("rudder_cmd_deg") ** 2
                count = n
        return total, count
    finally:
        ship.close()
        pid.close()


def test_the_update_counter_gives_a_third_party_autopilots_own_j_and_operations(c_fmus, fmus_dir, tmp_path):
    reference_j, reference_n = independent_pid_sum(c_fmus)
    with_counter = headline(pid_loop(c_fmus, updates=True), fmus_dir, tmp_path / "counter")
    without = headline(pid_loop(c_fmus, updates=False), fmus_dir, tmp_path / "changes")
    print(f"C PID, 300 s at 8 s: reference J {reference_j:.6f} deg^2 in {reference_n} updates; "
          f"updates = n: J {with_counter['J_deg2']:.6f} in {with_counter['steering_operations']:g}; "
          f"from the order's changes: J {without['J_deg2']:.6f} in {without['steering_operations']:g}")
    assert reference_n == 1 + int(PID_STOP / 8.0)  # t = 0, 8, ..., 296
    assert with_counter["steering_operations"] == reference_n
    assert with_counter["J_deg2"] == pytest.approx(reference_j, rel=1e-12)
    # without the counter (and no [steering]) the instants come from the order's changes: the
    # saturated orders that repeat (35 deg, the 50 deg change) are missed
    assert without["steering_operations"] < reference_n and without["J_deg2"] < reference_j - 1.0


def test_an_update_counter_that_skips_a_value_is_refused_naming_the_row():
    assert metrics.update_rows([1, 1, 2, 2, 3]).tolist() == [0, 2, 4]
    assert metrics.update_rows([0, 0, 1]).tolist() == [2]
    assert metrics.update_rows([0.5, 0.5, 0.75]).tolist() == [0, 2]  # a Real counter: any change
    with pytest.raises(ValueError, match=r"from 1 to 3 in one logged row \(row 2\)"):
        metrics.update_rows([1, 1, 3])
