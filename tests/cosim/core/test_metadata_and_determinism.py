"""The run-metadata JSON (identity of every FMU, settings, versions, status) and
bit-identical results for the same scenario."""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from fmpy import read_model_description

from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from tests.support import REPO
from tests.support.scenarios import build_scenario, loop_dict, read_columns, ship_alone_dict


def short_course_change(stop_time=20.0, **changes):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop_time, **changes)
    return scenario_mod.from_dict(data, "course_change (short)", sc.source)


@pytest.fixture(scope="module")
def completed(built_fmus, tmp_path_factory):
    sc = short_course_change()
    sc.components["disturbances"].parameters.update(seed=7, gust_seed=11)
    out = tmp_path_factory.mktemp("meta")
    fmus = built_fmus["ShipPlant"].parent
    sim = simulation.run(sc, fmus=fmus, out=out)
    return sim, json.loads(sim.metadata_json.read_text())


def test_status_and_run_figures(completed):
    sim, meta = completed
    assert meta["status"] == "completed" and meta["error"] is None
    assert meta["scenario"] == "course_change" and meta["scenario_file"].endswith("course_change.toml")
    assert meta["base_step"] == 0.1 and meta["algorithm"] == "jacobi"
    assert meta["order"] == ["disturbances", "ship", "autopilot"]
    assert meta["start_time"] == 0.0 and meta["stop_time"] == 20.0 and meta["time_reached"] == 20.0
    assert meta["steering_step"] == 8.0 and meta["rows"] == 201
    assert meta["results"] == str(sim.result_csv) and meta["wall_time_s"] > 0.0
    assert meta["scenario_definition"]["stop_time"] == 20.0
    assert meta == sim.metadata


def test_fmu_identity(completed, built_fmus):
    _, meta = completed
    assert set(meta["fmus"]) == {"ship", "disturbances", "autopilot"}
    files = {"ship": "ShipPlant", "disturbances": "Disturbances", "autopilot": "NfadAutopilot"}
    for component, name in files.items():
        entry, path = meta["fmus"][component], built_fmus[name]
        assert entry["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert entry["guid"] == read_model_description(str(path)).guid
        assert entry["model_identifier"] == name and entry["fmi_version"] == "2.0"
        assert entry["path"] == str(path.resolve()) and entry["step"] == 0.1
    assert len({e["guid"] for e in meta["fmus"].values()}) == 3


def test_seeds_and_tools(completed):
    _, meta = completed
    assert meta["seeds"] == {"disturbances.seed": 7, "disturbances.gust_seed": 11}
    tools = meta["tools"]
    import fmpy
    import numpy
    import pydantic

    import cosim
    assert tools["fmpy"] == fmpy.__version__ and tools["numpy"] == numpy.__version__
    assert tools["pydantic"] == pydantic.__version__ and tools["cosim"] == cosim.__version__
    assert tools["python"].count(".") == 2 and tools["platform"]


def test_metadata_while_running(fmus_dir, tmp_path):
    sim = simulation.Simulation(build_scenario(loop_dict(1.0)), fmus=fmus_dir, out=tmp_path)
    sim.initialize()
    assert json.loads(sim.metadata_json.read_text())["status"] == "running"
    sim.run()
    assert json.loads(sim.metadata_json.read_text())["status"] == "completed"


def test_same_scenario_twice_is_bit_identical(fmus_dir, tmp_path):
    def once(folder, seed=None):
        data = loop_dict(30.0)
        data["logging"]["variables"] += ["disturbances.disturbance_rudder", "disturbances.heading_disturbance",
                                         "ship.heading_measured"]
        if seed is not None:
            data["components"]["disturbances"]["parameters"] = {"seed": seed}
        return simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path / folder).result_csv
    a, b = once("a"), once("b")
    assert a.read_bytes() == b.read_bytes()
    c = read_columns(a)
    assert np.std(c["disturbances.heading_disturbance"]) > 0.0  # random disturbances are in play
    assert np.ptp(c["ship.heading"]) > 0.01
    # and the seed matters, so the identity above is not trivial
    assert once("c", seed=12345).read_bytes() != a.read_bytes()


def test_closing_before_the_stop_time_is_not_completed(fmus_dir, tmp_path):
    with simulation.Simulation(build_scenario(ship_alone_dict()), fmus=fmus_dir, out=tmp_path) as sim:
        sim.initialize()
        sim.step()
        sim.step()
    assert json.loads(sim.metadata_json.read_text())["status"] == "stopped"
