"""`nfad run` into a folder an earlier run wrote: the folder ends with only this run's files
(cosim/cli/common.py ResultsFolder); the user's files and files changed since are kept."""
from __future__ import annotations

import json

import pytest

from cosim.cli.common import MANIFEST
from tests.support.cli import nfad_inline
from tests.support.scenarios import failing_loop, ship_alone_dict, write_toml

# a 10 s pull-out (enough to draw a PNG) is too short for the residual-yaw-rate fit: scipy warns
pytestmark = pytest.mark.filterwarnings("ignore::scipy.optimize.OptimizeWarning")


def pullout_file(tmp_path, **top):
    data = ship_alone_dict(stop_time=10.0, **top)
    data["metrics"] = {"pullout": {"heading": "ship.heading", "yaw_rate": "ship.yaw_rate", "release_time": 5.0}}
    return write_toml(tmp_path / "po.toml", data)


def run(capsys, scenario, out, fmus_dir, *more):
    return nfad_inline(capsys, "run", scenario, "--fmus", fmus_dir, "--out", out, "-q", *more)


def files(folder) -> set:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def test_a_rerun_without_plots_removes_the_earlier_png_and_keeps_the_users_files(tmp_path, fmus_dir, capsys):
    scenario, out = pullout_file(tmp_path), tmp_path / "out"
    code, _, err = run(capsys, scenario, out, fmus_dir)
    assert code == 0, err
    assert files(out) == {"ship_alone.csv", "ship_alone.metadata.json", "ship_alone.metrics.json",
                          "ship_alone_pullout.png", MANIFEST}
    (out / "notes.txt").write_text("mine")
    (out / "mine").mkdir()
    (out / "mine" / "ship_alone_pullout.png").write_bytes(b"a user's picture of the same name")
    code, stdout, err = run(capsys, scenario, out, fmus_dir, "--no-plots")
    assert code == 0, err
    assert files(out) == {"ship_alone.csv", "ship_alone.metadata.json", "ship_alone.metrics.json", MANIFEST,
                          "notes.txt", "mine/ship_alone_pullout.png"}
    assert "removed 1 file(s) an earlier run wrote and this one did not: ship_alone_pullout.png" in stdout
    manifest = json.loads((out / MANIFEST).read_text())
    assert sorted(manifest["files"]) == ["ship_alone.csv", "ship_alone.metadata.json", "ship_alone.metrics.json"]


def test_a_file_an_earlier_run_wrote_and_the_user_changed_since_is_kept_and_said(tmp_path, fmus_dir, capsys):
    scenario, out = pullout_file(tmp_path), tmp_path / "out"
    assert run(capsys, scenario, out, fmus_dir)[0] == 0
    (out / "ship_alone_pullout.png").write_bytes(b"edited by hand")
    code, stdout, _ = run(capsys, scenario, out, fmus_dir, "--no-plots")
    assert code == 0
    assert (out / "ship_alone_pullout.png").read_bytes() == b"edited by hand"
    assert "kept 1 file(s) an earlier run wrote that were changed since: ship_alone_pullout.png" in stdout
    assert "ship_alone_pullout.png" not in json.loads((out / MANIFEST).read_text())["files"]


def test_a_run_of_another_scenario_into_a_studys_folder_removes_the_studys_case_folders(tmp_path, fmus_dir, capsys):
    data = ship_alone_dict(stop_time=2.0)
    data["variants"] = [{"label": "a"}, {"label": "b", "parameters": {"ship.K": 0.08}}]
    study, out = write_toml(tmp_path / "study.toml", data), tmp_path / "out"
    code, _, err = run(capsys, study, out, fmus_dir)
    assert code == 0, err
    assert {"ship_alone_a", "ship_alone_b"} <= {p.name for p in out.iterdir()}
    (out / "ship_alone_b" / "keep.txt").write_text("mine")
    code, _, err = run(capsys, pullout_file(tmp_path), out, fmus_dir)
    assert code == 0, err
    assert files(out) == {"ship_alone.csv", "ship_alone.metadata.json", "ship_alone.metrics.json",
                          "ship_alone_pullout.png", MANIFEST, "ship_alone_b/keep.txt"}
    assert not (out / "ship_alone_a").exists()  # emptied: removed; ship_alone_b holds the user's file


def test_a_run_refused_before_it_starts_leaves_the_earlier_results_as_they_were(tmp_path, fmus_dir, capsys):
    scenario, out = pullout_file(tmp_path), tmp_path / "out"
    assert run(capsys, scenario, out, fmus_dir)[0] == 0
    before = {name: (out / name).read_bytes() for name in files(out)}
    bad = ship_alone_dict(stop_time=10.0)
    bad["components"]["ship"]["parameters"] = {"T": -1.0}
    code, stdout, err = run(capsys, write_toml(tmp_path / "bad.toml", bad), out, fmus_dir)
    assert code == 2 and "T = -1" in err
    assert {name: (out / name).read_bytes() for name in files(out)} == before
    assert "removed" not in stdout + err


def test_a_failed_run_leaves_its_partial_results_and_none_of_the_earlier_runs(tmp_path, fmus_dir, capsys):
    out = tmp_path / "out"
    good = failing_loop(stop_time=10.0)
    good["events"].pop()  # without the refused event
    good["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order"}}
    assert run(capsys, write_toml(tmp_path / "good.toml", good), out, fmus_dir)[0] == 0
    assert "loop_course_keeping.png" in files(out)
    code, _, err = run(capsys, write_toml(tmp_path / "bad.toml", failing_loop(stop_time=10.0)), out, fmus_dir)
    assert code == 3, err
    assert files(out) == {"loop.csv", "loop.metadata.json", MANIFEST}
    assert "removed 2 file(s) an earlier run wrote" in err


def test_a_manifest_never_removes_a_file_outside_its_folder(tmp_path, fmus_dir, capsys):
    scenario, out = pullout_file(tmp_path), tmp_path / "out"
    outside = tmp_path / "precious.txt"
    outside.write_text("x")
    import hashlib
    digest = hashlib.sha256(b"x").hexdigest()
    out.mkdir()
    (out / MANIFEST).write_text(json.dumps({"files": {"../precious.txt": digest, str(outside): digest}}))
    assert run(capsys, scenario, out, fmus_dir)[0] == 0
    assert outside.read_text() == "x"
