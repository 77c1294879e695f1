"""Sweep files: every problem is reported before any case runs, naming the file and the
key (no Dask cluster is started here)."""
from __future__ import annotations

import math

import pytest

from cosim import cli, sweep
from cosim.core import simulation
from tests.support import REPO
from tests.support.sweep import GOOD, load, problem, write_sweep


def test_unknown_axis_variable_names_the_key_and_close_matches(tmp_path, fmus):
    text = problem(tmp_path, '"disturbances.sea_stat" = [1, 2]', fmus)
    assert "key 'axes.\"disturbances.sea_stat\"'" in text
    assert "sea_state" in text  # did you mean


def test_unknown_component(tmp_path, fmus):
    text = problem(tmp_path, '"rudder.limit" = [1.0]', fmus)
    assert "key 'axes.\"rudder.limit\"': no component 'rudder'" in text
    assert "autopilot" in text and "ship" in text


def test_an_output_cannot_be_an_axis(tmp_path, fmus):
    text = problem(tmp_path, '"ship.heading" = [1.0]', fmus)
    assert "causality output" in text


def test_a_value_of_the_wrong_type_names_the_key_and_index(tmp_path, fmus):
    text = problem(tmp_path, '"disturbances.sea_state" = [1, 2.5]', fmus)
    assert "axes.\"disturbances.sea_state\"[1]" in text and "Integer" in text
    assert "[0]" not in text  # the good value is not reported


def test_a_unit_that_does_not_convert(tmp_path, fmus):
    text = problem(tmp_path, '"ship.rudder_limit" = { values = [25], unit = "m" }', fmus)
    assert "axes.\"ship.rudder_limit\"[0]" in text


def test_all_problems_are_reported_together(tmp_path, fmus):
    text = problem(tmp_path, '"ship.Tx" = [1.0]\n"autopilot.mode" = ["pid", 3]', fmus)
    assert "ship.Tx" in text and "autopilot.mode\"[1]" in text


@pytest.mark.parametrize("axes, key, words", [
    ('"ship.T" = []', 'axes."ship.T"', "no values"),
    ('"ship.T" = [1.0, 1.0]', 'axes."ship.T"[1]', "already value [0]"),
    ('"ship.T" = { start = 5, stop = 1, step = 1 }', 'axes."ship.T".stop', "before start"),
    ('"ship.T" = { start = 1, stop = 5, step = 0 }', 'axes."ship.T".step', "> 0"),
    ('"ship.T" = { start = 1, stop = 5, stp = 1 }', 'axes."ship.T"', "expected a list"),
    ('"ship.T" = { values = [1.0], units = "s" }', 'axes."ship.T".units', "unknown key"),
    ('"ship.T" = [nan]', 'axes."ship.T"[0]', "finite"),
    ('"ship.T" = [[1.0]]', 'axes."ship.T"[0]', "expected a number"),
    ('"ship.T" = 3.0', 'axes."ship.T"', "expected a list"),
    ('"disturbances.seed" = { monte_carlo = 0 }', 'axes."disturbances.seed".monte_carlo', "1.."),
    ('"disturbances.seed" = { monte_carlo = 3, seed = -1 }', 'axes."disturbances.seed".seed', ">= 0"),
    ('steering_step = [-1.0]', "axes.steering_step[0]", ">= 0"),
    ('variant = ["6 s"]', "axes.variant[0]", "no variant"),
    ("shipT = [1.0]", "axes.shipT", "component.variable"),
])
def test_bad_axis_values_name_the_key(tmp_path, axes, key, words):
    text = problem(tmp_path, axes)
    assert f"key '{key}'" in text and words in text, text


def test_unknown_base_scenario_names_the_key(tmp_path):
    path = write_sweep(tmp_path, 'name = "t"\nbase = "no_such_scenario"\n[axes]\nsteering_step = [6.0]\n')
    with pytest.raises(sweep.SweepError) as error:
        sweep.load(path)
    assert f"{path}: key 'base': no scenario 'no_such_scenario'" in str(error.value)


def test_unknown_and_missing_top_level_keys(tmp_path):
    path = write_sweep(tmp_path, 'name = "t"\nbase = "{BASE}"\naxs = {}\nstop_time = -1\n')
    with pytest.raises(sweep.SweepError) as error:
        sweep.load(path)
    text = str(error.value)
    assert "unknown key 'axs'" in text and "missing key 'axes'" in text and "key 'stop_time'" in text


def test_a_stop_time_that_is_not_whole_steps_is_reported_with_the_sweep_file(tmp_path, fmus):
    path = write_sweep(tmp_path, GOOD.replace("60.0", "60.05") % "steering_step = [6.0]")
    with pytest.raises(sweep.SweepError) as error:
        sweep.load(path).check(fmus)
    assert str(path) in str(error.value) and "whole number of steps" in str(error.value)


def test_plot_axes_must_be_axes(tmp_path):
    text = problem(tmp_path, 'steering_step = [6.0]\n[[plots]]\nmetric = "J_deg2"\nx = "ship.T"')
    assert "key 'plots[0].x'" in text


def test_cases_are_the_cartesian_product_with_unique_labels(tmp_path, fmus):
    s = load(tmp_path, 'steering_step = [6.0, 8.0]\n"ship.rudder_limit" = { values = [25, 35], unit = "deg" }\n'
                       '"autopilot.kp" = { start = 0.8, stop = 1.2, step = 0.2 }\n'
                       '"disturbances.seed" = { monte_carlo = 2, seed = 1 }', fmus)
    cases = s.cases()
    assert len(cases) == s.n_cases == 2 * 2 * 3 * 2
    assert len({c.label for c in cases}) == len(cases)
    assert s.axes[2].shown == [0.8, 1.0, 1.2]
    first = s.case_scenario(cases[0])
    assert first.stop_time == 60.0 and first.steering.step == 6.0
    assert first.components["ship"].parameters["rudder_limit"].unit == "deg"
    assert not first.variants


def test_monte_carlo_seeds_are_reproducible_distinct_and_not_adjacent():
    seeds = sweep.monte_carlo_seeds(500, 7)
    assert seeds == sweep.monte_carlo_seeds(500, 7) and seeds != sweep.monte_carlo_seeds(500, 8)
    ordered = sorted(seeds)
    assert all(b - a > 1 for a, b in zip(ordered, ordered[1:]))
    assert all(0 <= s <= 2 ** 31 - 2 for s in seeds)


def test_nothing_runs_when_a_case_is_bad(tmp_path, fmus):
    """run() checks first: no cluster, no output folder."""
    s = sweep.load(write_sweep(tmp_path, GOOD % '"ship.T" = [39.0]\n"ship.kk" = [1.0]'))
    with pytest.raises(sweep.SweepError):
        sweep.run(s, fmus=fmus, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_cli_bad_sweep_exits_2_and_dry_run_lists_the_cases(tmp_path, fmus, capsys):
    bad = write_sweep(tmp_path, GOOD % '"disturbances.sea_stat" = [1]', "bad.toml")
    assert cli.main(["sweep", str(bad), "--fmus", str(fmus)]) == 2
    assert "sea_stat" in capsys.readouterr().err
    ok = write_sweep(tmp_path, GOOD % 'steering_step = [6.0, 8.0]', "ok.toml")
    assert cli.main(["sweep", str(ok), "--fmus", str(fmus), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "2 cases" in out and "steering_step = 6.0" in out


def test_the_shipped_sweep_is_valid(fmus):
    s = sweep.load(REPO / "scenarios" / "sweeps" / "sea_state_steering.toml")
    s.check(fmus)
    assert s.n_cases == 30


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


def test_a_sweep_file_in_any_folder_finds_its_named_base_in_the_scenario_folders(tmp_path, fmus_dir):
    """A named base ("course_change") is looked for beside the sweep file, then in --scenarios
    (or ./scenarios, $NFAD_SCENARIOS and the installed project's scenarios)."""
    from tests.support.cli import nfad
    from tests.support.scenarios import ship_alone_dict, write_toml
    (tmp_path / "elsewhere").mkdir()
    sweep_file = tmp_path / "elsewhere" / "s.toml"
    sweep_file.write_text('name = "s"\nbase = "course_change"\nstop_time = 10.0\n[axes]\nsteering_step = [6.0, 8.0]\n')
    code, out, err = nfad("sweep", sweep_file, "--fmus", fmus_dir, "--dry-run", cwd=tmp_path)
    assert code == 0, err
    assert "2 cases" in out
    mine = tmp_path / "mine"
    mine.mkdir()
    write_toml(mine / "ship_only.toml", ship_alone_dict(stop_time=1.0))
    sweep_file.write_text('name = "s"\nbase = "ship_only"\nstop_time = 1.0\n[axes]\n"ship.K" = [0.05, 0.1]\n')
    code, out, err = nfad("sweep", sweep_file, "--fmus", fmus_dir, "--dry-run", cwd=tmp_path)
    assert code == 2 and "no scenario 'ship_only'" in err and str(REPO / "scenarios" / "ship_only.toml") in err
    code, out, err = nfad("sweep", sweep_file, "--scenarios", mine, "--fmus", fmus_dir, "--dry-run",
                          cwd=tmp_path)
    assert code == 0, err
    assert "2 cases" in out


def test_an_axis_over_the_steering_target_is_refused_before_running_pointing_to_the_steering_step_axis(
        tmp_path, fmus):
    text = problem(tmp_path, '"autopilot.steering_step" = [1.0, 8.0]', fmus)
    assert "autopilot.steering_step" in text and "use the steering_step axis" in text, text
