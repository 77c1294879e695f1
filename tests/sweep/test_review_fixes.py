"""Findings of the third review in the sweeps, pinned: an axis over a value the base sets
at t0 takes effect; an axis over a fed input is refused before anything runs; a plot
of an unknown metric is refused; an output folder that cannot be made is bad input."""
from __future__ import annotations

import math

from cosim import cli
from cosim.core import simulation
from tests.sweep.test_sweep_file import load, problem


def test_an_axis_over_a_value_the_base_sets_at_t0_replaces_it(tmp_path, fmus):
    s = load(tmp_path, '"autopilot.heading_setpoint" = { values = [10, 30], unit = "deg" }', fmus)
    for case, degrees in zip(s.cases(), (10, 30)):
        sim = simulation.Simulation(s.case_scenario(case), fmus=fmus, out=tmp_path / case.label)
        sim.initialize()
        try:
            assert sim.get("autopilot.heading_setpoint") == math.radians(degrees)
        finally:
            sim.close()


def test_an_axis_over_a_connected_input_is_refused_before_running(tmp_path, fmus):
    text = problem(tmp_path, '"ship.heading_disturbance" = [0.1, 0.2]', fmus)
    assert "ship.heading_disturbance" in text and "fed by the connection" in text, text


def test_a_plot_of_an_unknown_metric_is_refused(tmp_path):
    text = problem(tmp_path, 'steering_step = [6.0, 8.0]\n\n[[plots]]\nmetric = "J_dge2"\nx = "steering_step"')
    assert "plots[0].metric" in text and "J_dge2" in text and "J_deg2" in text, text


def test_an_out_folder_that_cannot_be_made_is_bad_input(tmp_path, fmus, capsys):
    path = tmp_path / "t.toml"
    load(tmp_path, 'steering_step = [6.0, 8.0]')
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = cli.main(["sweep", str(path), "--fmus", str(fmus), "--out", str(blocker / "x"), "-q", "--workers", "1"])
    assert code == cli.EXIT_BAD_INPUT and "Traceback" not in capsys.readouterr().err
