"""Multi-rate stepping and the two coupling schemes, on a ShipPlant + C PID pair.

The C PID with sample_period = 0 orders at the end of every doStep, so its output
changes exactly when it is stepped and n_orders counts its doSteps (+1 for t0); with
kp = 1, ki = kd = 0 the order is course_ref - course_meas (deg), which makes the
delay of each connection visible.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.core import simulation
from tests.support.scenarios import build_scenario, loop_dict, pid_ship, read_columns, read_rows, run

REF = 40.0


def pid_loop(c_fmus, algorithm="jacobi", pid_step=None, order=("ship", "pid")):
    data = pid_ship(c_fmus, algorithm=algorithm, order=list(order))
    if pid_step is not None:
        data["components"]["pid"]["step"] = pid_step
    return data


def columns(data, fmus_dir, out):
    c = read_columns(run(data, fmus_dir, out).result_csv)
    return {k: np.array(v) for k, v in c.items()}


def test_a_slow_component_steps_every_fifth_tick(fmus_dir, c_fmus, tmp_path):
    c = columns(pid_loop(c_fmus, pid_step=0.5), fmus_dir, tmp_path)
    t, n, order = c["time"], c["pid.n_orders"], c["pid.rudder_cmd_deg"]
    assert len(t) == 201
    assert n[-1] == 1 + 40  # t0 + 20 s / 0.5 s doSteps (base step alone would give 201)
    ticks = np.flatnonzero(np.diff(n)) + 1  # rows at which n_orders went up
    assert len(ticks) == 40 and np.all(np.diff(ticks) == 5)
    assert np.all(np.diff(n)[np.diff(n) != 0] == 1)
    # the order is held between those rows and changes only there
    changed = np.flatnonzero(np.diff(order)) + 1
    assert set(changed) <= set(ticks) and len(changed) >= 35
    # the ship (base step) is fed every tick: its rudder keeps moving between PID steps
    assert np.count_nonzero(np.diff(c["ship.heading"])) > 190


def test_base_rate_pid_steps_every_tick(fmus_dir, c_fmus, tmp_path):
    c = columns(pid_loop(c_fmus), fmus_dir, tmp_path)
    assert c["pid.n_orders"][-1] == 201
    assert np.all(np.diff(c["pid.n_orders"]) == 1)


def test_a_slow_components_outputs_appear_at_its_own_communication_points(fmus_dir, c_fmus, tmp_path):
    c = columns(pid_loop(c_fmus, pid_step=0.5), fmus_dir, tmp_path)
    t, n = c["time"], c["pid.n_orders"]
    # at t = 0.1 s the PID has made only its t0 order: n_orders = 1 until t = 0.5 s
    assert n[1] == 1, f"n_orders = {n[1]} at t = {t[1]}"
    went_up = t[np.flatnonzero(np.diff(n)) + 1]
    assert np.allclose(went_up % 0.5, 0.0, atol=1e-9) or np.allclose(went_up % 0.5, 0.5, atol=1e-9)


def test_jacobi_delays_every_connection_by_one_step(fmus_dir, c_fmus, tmp_path):
    c = columns(pid_loop(c_fmus, "jacobi"), fmus_dir, tmp_path)
    heading_deg = np.degrees(c["ship.heading"])
    order = c["pid.rudder_cmd_deg"]
    assert order[0] == pytest.approx(REF - 30.0, abs=1e-12)
    # the order logged at t_k was computed from the heading at t_(k-1)
    assert np.max(np.abs(order[1:] - (REF - heading_deg[:-1]))) < 1e-9
    assert np.max(np.abs(order[1:] - (REF - heading_deg[1:]))) > 1e-3  # not from t_k
    # and the ship's rudder order at t_k is the PID's order of t_(k-1)
    assert np.max(np.abs(c["ship.rudder_order"][1:] - np.radians(order[:-1]))) < 1e-12


def test_gauss_seidel_ship_first_removes_the_delay_into_the_pid(fmus_dir, c_fmus, tmp_path):
    """Ship first: at tick k the ship steps to t_(k+1) with the order of t_k (one step of
    delay, as in Jacobi), then the PID receives the heading at t_(k+1) before it steps:
    its order at t_(k+1) uses the heading of t_(k+1) -- that connection has no delay."""
    gs = columns(pid_loop(c_fmus, "gauss_seidel"), fmus_dir, tmp_path / "gs")
    heading_deg = np.degrees(gs["ship.heading"])
    order = gs["pid.rudder_cmd_deg"]
    assert np.max(np.abs(order - (REF - heading_deg))) < 1e-9
    assert np.max(np.abs(gs["pid.course_meas_deg"] - heading_deg)) < 1e-9
    # the connection PID -> ship (against the order) still delays by one step
    assert np.max(np.abs(gs["ship.rudder_order"][1:] - np.radians(order[:-1]))) < 1e-12
    jac = columns(pid_loop(c_fmus, "jacobi"), fmus_dir, tmp_path / "jac")
    assert np.array_equal(gs["time"], jac["time"])
    diff = np.max(np.abs(gs["ship.heading"] - jac["ship.heading"]))
    assert diff > 1e-6, diff  # the schemes give different results
    # measured: 2.44e-3 deg apart after 20 s; one loop delay less keeps it close
    assert math.degrees(diff) < 0.05


def test_gauss_seidel_pid_first_is_jacobi_for_this_pair(fmus_dir, c_fmus, tmp_path):
    """PID first: it steps with the heading of t_k (like Jacobi), then the ship receives
    the PID's new order of t_(k+1) -- for the ship that connection has no delay."""
    gs = columns(pid_loop(c_fmus, "gauss_seidel", order=("pid", "ship")), fmus_dir, tmp_path / "gs")
    order = gs["pid.rudder_cmd_deg"]
    assert np.max(np.abs(order[1:] - (REF - np.degrees(gs["ship.heading"][:-1])))) < 1e-9
    # the ship's input at row t_k (for the step just taken) is the PID's order of t_k
    assert np.max(np.abs(gs["ship.rudder_order"][1:] - np.radians(order[1:]))) < 1e-12


def test_gauss_seidel_holds_a_slow_components_outputs(fmus_dir, tmp_path):
    """A ship stepping 1 s in a 0.1 s Gauss-Seidel loop is logged (and seen) at its own
    communication points only: the heading changes only at whole seconds."""
    data = loop_dict(stop_time=20.0, algorithm="gauss_seidel")
    data["components"]["ship"]["step"] = 1.0
    sim = simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    header, rows = read_rows(sim.result_csv)
    i = header.index("ship.heading")
    for previous, row in zip(rows, rows[1:]):
        if row[i] != previous[i]:
            assert abs(float(row[0]) - round(float(row[0]))) < 1e-9, row[0]
