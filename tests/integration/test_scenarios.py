"""Every scenario in scenarios/ is valid against the built FMUs; the quick ones run to the
end through the CLI and give the figures the README reports (within stated bands)."""
import json
import math

import pytest

from cosim import cli
from cosim.core import scenario as scenario_mod
from cosim.core import system as system_mod
from cosim.core.recorder import read_csv
from cosim.core.simulation import Simulation
from tests.support import REPO

SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario_is_valid_against_the_fmus(path, fmus):
    scenario = scenario_mod.load(path)
    cases = [scenario.with_variant(v) for v in scenario.variants] or [scenario]
    for case in cases:
        system = system_mod.build(case, fmus)
        assert system.links or len(case.components) == 1
        assert system.logged


def run_study(name, fmus, tmp_path):
    out = tmp_path / name
    assert cli.main(["run", str(REPO / "scenarios" / f"{name}.toml"), "--fmus", str(fmus),
                     "--out", str(out), "-q", "--no-plots"]) == 0
    rows = {}
    import csv
    with open(out / f"{name}.table.csv", newline="") as f:
        for row in csv.DictReader(f):
            rows[row["case"]] = row
    return rows


def test_steering_step_reproduces_the_paper(fmus, tmp_path):
    rows = run_study("steering_step", fmus, tmp_path)
    assert float(rows["6 s"]["steering_operations"]) == 167
    assert float(rows["8 s"]["steering_operations"]) == 126
    assert float(rows["6 s"]["J_deg2"]) == pytest.approx(6127.88, rel=0.2)
    assert float(rows["8 s"]["J_deg2"]) == pytest.approx(4430.05, rel=0.2)
    assert 150.0 < float(rows["8 s"]["settling_time_s"]) < 260.0  # paper: about 200 s


def test_swap_stays_in_the_tube(fmus, tmp_path):
    rows = run_study("swap", fmus, tmp_path)
    for case in ("C ship", "C ship + C PID"):
        assert rows[case]["heading_in_tube"] == "True"
        assert float(rows[case]["heading_max_deviation"]) < 1e-5  # rad (measured 2.9e-7)


def test_maneuvers(fmus, tmp_path):
    turning = run_study("turning_circle", fmus, tmp_path)
    for side in ("starboard", "port"):
        assert 3.0 < float(turning[side]["tactical_diameter_L"]) < 4.5  # trial 3.35 L, paper sim 3.10 L
    assert float(turning["port"]["tactical_diameter_m"]) == pytest.approx(
        float(turning["starboard"]["tactical_diameter_m"]), rel=0.02)  # listing's r^2: slightly asymmetric
    zigzag = run_study("zigzag", fmus, tmp_path)
    assert 0.0 < float(zigzag["10/10"]["first_overshoot_deg"]) < float(zigzag["20/20"]["first_overshoot_deg"])
    pullout = run_study("pullout", fmus, tmp_path)
    for side in ("starboard", "port"):
        assert abs(float(pullout[side]["residual_yaw_rate_deg_s"])) < 0.01  # stable ship


@pytest.mark.parametrize("name", ["controller_comparison", "sea_states", "course_change"])
def test_long_scenarios_run_shortened(name, fmus, tmp_path):
    """The long studies are run for 40 s here (the full runs are in the README)."""
    scenario = scenario_mod.load(REPO / "scenarios" / f"{name}.toml")
    cases = [scenario.with_variant(v) for v in scenario.variants[:2]] or [scenario]
    for case in cases:
        short = case.model_copy(update={"stop_time": 40.0})
        sim = Simulation(short, fmus=fmus, out=tmp_path / short.name)
        sim.run()
        assert sim.metadata["status"] == "completed"
        assert sim.metadata["time_reached"] == 40.0
        meta = json.loads(sim.metadata_json.read_text())
        assert all(len(f["sha256"]) == 64 for f in meta["fmus"].values())
        columns = read_csv(sim.result_csv)
        assert columns["time"][-1] == 40.0 and math.isfinite(columns["ship.heading"][-1])
