"""The export commands: export-osp says how to run its folder (`nfad run`) and names what it
did not export once; the folder's run is named after the scenario it was exported from
(so that run finds that scenario's metrics), whatever the folder is called;
export-cross-check finds the FMUs as `nfad run` does; export-container keeps a file that
is not an FMU."""
from __future__ import annotations

from tests.support.cli import nfad_inline
from tests.support.scenarios import loop_dict, write_toml


def test_an_osp_export_in_a_folder_of_any_name_runs_under_its_scenarios_name_with_its_metrics(
        tmp_path, fmus_dir, capsys, monkeypatch):
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    data = loop_dict(stop_time=20.0, name="shortcc")
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order"}}
    write_toml(scenarios / "shortcc.toml", data)
    monkeypatch.setenv("NFAD_SCENARIOS", str(scenarios))
    code, out, err = nfad_inline(capsys, "export-osp", "shortcc", "--fmus", fmus_dir, "--out", tmp_path / "cc_osp")
    assert code == 0, err
    assert "cosim run" not in out and f"run it: nfad run {tmp_path / 'cc_osp'}" in out
    assert out.count("not exported: metrics") == 1, out
    code, out, err = nfad_inline(capsys, "run", tmp_path / "cc_osp", "--out", tmp_path / "res", "-q", "--no-plots")
    assert code == 0, err
    assert (tmp_path / "res" / "shortcc.csv").exists() and (tmp_path / "res" / "shortcc.metrics.json").exists()


def test_export_cross_check_from_another_folder_finds_the_fmus_as_nfad_run_does(tmp_path, fmus_dir, capsys,
                                                                                monkeypatch):
    monkeypatch.chdir(tmp_path)  # no ./fmus here
    monkeypatch.setenv("NFAD_FMUS", str(fmus_dir))
    code, out, err = nfad_inline(capsys, "export-cross-check", "--out", tmp_path / "xc", "--model", "ShipPlant")
    assert code == 0, out + err
    assert "0 problems in 1 FMUs" in out


def test_export_container_does_not_overwrite_a_file_that_is_not_an_fmu(tmp_path, fmus_dir, capsys):
    notes = tmp_path / "notes"
    notes.write_text("mine")
    code, _, err = nfad_inline(capsys, "export-container", "course_change", "--fmus", fmus_dir, "--out", notes)
    assert code == 2 and "not an FMU" in err and str(notes) in err
    assert notes.read_text() == "mine"
    code, _, err = nfad_inline(capsys, "export-container", "course_change", "--fmus", fmus_dir, "--out", tmp_path)
    assert code == 2 and "is a folder" in err
