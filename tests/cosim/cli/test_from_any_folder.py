"""``nfad`` from any folder: named scenarios from ./scenarios, $NFAD_SCENARIOS and the installed
project, `nfad list` says where it looked, "did you mean" for names, a missing FMU hints at
build_fmus.py and --fmus; SSP runs write their own results folder with the scenario's metrics;
inspect shows start values, whole descriptions and what a host needs; compare shows units."""
from __future__ import annotations

import json

from tests.support import REPO
from tests.support.cli import nfad
from tests.support.scenarios import ship_alone_dict, write_toml


def test_list_from_another_folder_names_every_folder_it_looked_in(tmp_path):
    code, out, _ = nfad("list", cwd=tmp_path)
    assert code == 0
    assert f"{tmp_path / 'scenarios'}: no such folder" in out
    assert f"{REPO / 'scenarios'}: " in out and "course_change " in out


def test_a_scenario_in_nfad_scenarios_is_found_by_name_and_listed(tmp_path, monkeypatch, fmus_dir):
    mine = tmp_path / "mine"
    mine.mkdir()
    write_toml(mine / "ship_only.toml", ship_alone_dict(stop_time=1.0))
    monkeypatch.setenv("NFAD_SCENARIOS", str(mine))
    code, out, _ = nfad("list", cwd=tmp_path)
    assert code == 0 and f"{mine}: 1 scenarios" in out and "ship_only" in out
    code, out, err = nfad("run", "ship_only", "--fmus", fmus_dir, "--no-plots", "-q", cwd=tmp_path)
    assert code == 0, err
    assert (tmp_path / "results" / "ship_alone" / "ship_alone.csv").is_file()  # under the current folder


def test_a_misspelt_scenario_name_says_where_it_looked_and_the_close_name(tmp_path):
    code, _, err = nfad("run", "course_chnage", cwd=tmp_path)
    assert code == 2
    assert "no scenario 'course_chnage'" in err and str(REPO / "scenarios") in err
    assert "did you mean course_change" in err
    code, _, err = nfad("run", "qqqq", cwd=tmp_path)
    assert code == 2 and "did you mean" not in err


def test_a_missing_fmu_hints_at_build_fmus_and_the_fmus_option(tmp_path, monkeypatch):
    monkeypatch.setenv("NFAD_FMUS", str(tmp_path / "empty"))
    code, _, err = nfad("run", "course_change", cwd=tmp_path)
    assert code == 2
    assert f"{tmp_path / 'empty' / 'ShipPlant.fmu'}: no such FMU file" in err
    assert "python build_fmus.py" in err and "--fmus" in err
    assert not (tmp_path / "results").exists()


def test_an_exported_ssp_runs_into_its_own_folder_with_the_scenarios_metrics(tmp_path, fmus_dir):
    code, out, err = nfad("export-ssp", "course_change", "--fmus", fmus_dir, "--out", tmp_path / "cc.ssp",
                          cwd=tmp_path)
    assert code == 0, err
    assert "not exported: logging" in out and "not exported: metrics (course_keeping)" in out
    code, out, err = nfad("run", "course_change", "--fmus", fmus_dir, "--stop-time", "30", "-q", "--no-plots",
                          cwd=tmp_path)
    assert code == 0, err
    code, out, err = nfad("run", "cc.ssp", "--stop-time", "30", "-q", "--no-plots", cwd=tmp_path)
    assert code == 0, err
    toml_run, ssp_run = tmp_path / "results" / "course_change", tmp_path / "results" / "course_change.ssp"
    assert sorted(p.name for p in ssp_run.iterdir()) == [
        "course_change.csv", "course_change.metadata.json", "course_change.metrics.json", "nfad-manifest.json"]
    assert json.loads((toml_run / "course_change.metadata.json").read_text())["scenario_file"].endswith(".toml")
    a = json.loads((toml_run / "course_change.metrics.json").read_text())
    b = json.loads((ssp_run / "course_change.metrics.json").read_text())
    assert a["course_keeping"]["J_deg2"] == b["course_keeping"]["J_deg2"]  # the same loop, the same J


def test_inspect_shows_start_values_whole_descriptions_and_what_a_host_needs(fmus_dir):
    code, out, _ = nfad("inspect", fmus_dir / "NfadAutopilot.fmu")
    assert code == 0
    assert "steering_step" in out and "start 8" in out
    long_one = "PID derivative: error_difference (difference of g(e) over the steering step) | yaw_rate"
    assert long_one in " ".join(line.strip() for line in out.splitlines())  # wrapped, not cut
    assert "what a host machine needs (resources/requirements.json):" in out and "numpy>=1.24" in out
    code, out, _ = nfad("inspect", fmus_dir / "NfadAutopilot.fmu", "--json")
    data = json.loads(out)
    variable = {v["name"]: v for v in data["variables"]}["steering_step"]
    assert variable["start"] == "8" or float(variable["start"]) == 8.0
    assert variable["unit"] == "s" and data["requirements"]["python"]["minimum"] == "3.11"


def test_inspect_of_an_fmu_without_requirements_says_so(fmus_dir):
    code, out, _ = nfad("inspect", fmus_dir / "thirdparty" / "PlainPidAutopilot.fmu")
    assert code == 0 and "not stated (no resources/requirements.json)" in out


def test_compare_shows_each_deviation_in_its_unit(tmp_path, fmus_dir):
    data = ship_alone_dict(stop_time=2.0)
    data["components"]["ship"]["parameters"] = {"rudder_limit": {"value": 30, "unit": "deg"}}
    data["logging"]["variables"] = {"heading": "ship.heading", "rudder": {"variable": "ship.rudder_angle",
                                                                         "unit": "deg"}}
    path = write_toml(tmp_path / "s.toml", data)
    for out in ("a", "b"):
        code, _, err = nfad("run", path, "--fmus", fmus_dir, "--out", tmp_path / out, "--no-plots", "-q")
        assert code == 0, err
    code, out, err = nfad("compare", tmp_path / "a" / "ship_alone.csv", tmp_path / "b" / "ship_alone.csv")
    assert code == 0, err
    assert "max deviation 0 rad" in out and "max deviation 0 deg" in out
