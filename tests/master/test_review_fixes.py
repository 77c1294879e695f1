"""Defects an independent review found in the master, each fixed and pinned here."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from cosim.core import simulation, system, units
from cosim.core.model_description import UnitDefinition
from cosim.core.scenario import ScenarioError

from tests.master.conftest import REPO, build_scenario, loop_dict, read_rows, ship_alone_dict, write_toml


def test_ctrl_c_stops_cleanly_between_steps(fmus_dir, tmp_path):
    """SIGINT must not reach the FMUs (they run in this interpreter: a KeyboardInterrupt
    inside one becomes fmi2Fatal); the run stops at a step boundary, exit 130."""
    scenario = write_toml(tmp_path / "long.toml", loop_dict(stop_time=3000.0))
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", str(scenario), "--fmus",
                                str(fmus_dir), "--out", str(out), "-q", "--no-plots"], cwd=str(REPO),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(REPO)})
    metadata = out / "loop.metadata.json"
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until it is stepping
        if metadata.exists() and (out / "loop.csv").exists() and (out / "loop.csv").stat().st_size > 2000:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    meta = json.loads(metadata.read_text())
    assert meta["status"] == "interrupted" and "Fatal" not in (meta["error"] or "")
    header, rows = read_rows(out / "loop.csv")
    assert rows and all(len(r) == len(header) for r in rows)
    assert len(rows) == meta["rows"]


def test_the_last_do_step_ends_exactly_at_the_stop_time(fmus_dir, tmp_path, monkeypatch):
    calls = []
    original = simulation.Instance.do_step

    def spy(self, t, h):
        calls.append((t, h))
        return original(self, t, h)
    monkeypatch.setattr(simulation.Instance, "do_step", spy)
    simulation.run(build_scenario(ship_alone_dict(stop_time=300.0)), fmus=fmus_dir, out=tmp_path)
    t, h = calls[-1]
    assert t + h == 300.0  # 0 + 2999 * 0.1 + 0.1 would be 300.00000000000006


def test_closing_before_the_stop_time_is_not_completed(fmus_dir, tmp_path):
    with simulation.Simulation(build_scenario(ship_alone_dict()), fmus=fmus_dir, out=tmp_path) as sim:
        sim.initialize()
        sim.step()
        sim.step()
    assert json.loads(sim.metadata_json.read_text())["status"] == "stopped"


@pytest.mark.parametrize("key", ["stop_time", "step"])
def test_infinite_numbers_are_refused(key):
    with pytest.raises(ScenarioError, match=key):
        build_scenario(ship_alone_dict(**{key: float("inf")}))


def test_conditional_events_may_not_change_fixed_parameters(fmus_dir):
    data = loop_dict()
    data["events"].append({"when": {"variable": "ship.heading", "above": 0.01},
                           "set": {"disturbances.gust_covariance": 0.0}})
    with pytest.raises(ScenarioError, match="gust_covariance.*only tunable parameters and inputs"):
        system.build(build_scenario(data), fmus_dir)


def test_integer_values_must_fit_32_bits(fmus_dir):
    data = loop_dict()
    data["components"]["disturbances"]["parameters"] = {"wave_components": 2 ** 40}
    with pytest.raises(ScenarioError, match="wave_components.*32 bit"):
        system.build(build_scenario(data), fmus_dir)


def test_a_unit_without_base_units_is_a_name_only():
    name_only = {"km": UnitDefinition("km", None), "deg": UnitDefinition("deg", None)}
    assert units.conversion("km", name_only, "m", {}, "x").factor == 1000.0  # from the table
    assert units.conversion("deg", name_only, "rad", {}, "x").factor == pytest.approx(0.017453292519943295)
    with pytest.raises(units.UnitError):
        units.conversion("deg", name_only, "1", {}, "x")


@pytest.mark.parametrize("variables", [["ship.heading", "ship.heading"],
                                       {"time": "ship.heading"}])
def test_logging_columns_are_unique_and_not_time(variables):
    data = ship_alone_dict()
    data["logging"] = {"variables": variables}
    with pytest.raises(ScenarioError):
        build_scenario(data)


def test_compare_without_common_signals_is_bad_input(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("time,x\n0.0,1.0\n")
    b.write_text("time,y\n0.0,1.0\n")
    from cosim import cli
    assert cli.main(["compare", str(a), str(b)]) == cli.EXIT_BAD_INPUT


def test_a_bad_steering_step_override_is_bad_input(fmus_dir, tmp_path):
    from cosim import cli
    scenario = write_toml(tmp_path / "loop.toml", loop_dict())
    assert cli.main(["run", str(scenario), "--fmus", str(fmus_dir), "--out", str(tmp_path / "o"),
                     "--steering-step", "-1", "-q"]) == cli.EXIT_BAD_INPUT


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
