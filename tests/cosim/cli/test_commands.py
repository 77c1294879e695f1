"""The ``nfad`` commands: exit codes and output of run, list, inspect, compare; bad arguments
are bad input (exit 2), naming what is wrong."""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys

from tests.support import REPO
from tests.support.scenarios import loop_dict, read_rows, write_toml


def cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def short_course_change(tmp_path, stop_time=20.0, extra="", top=""):
    """scenarios/course_change.toml cut to ``stop_time``; ``top`` goes before its first
    table, ``extra`` after its last."""
    text = (REPO / "scenarios" / "course_change.toml").read_text()
    assert "stop_time = 1000.0" in text
    path = tmp_path / "short_cc.toml"
    path.write_text(top + text.replace("stop_time = 1000.0", f"stop_time = {stop_time}") + extra)
    return path


def test_cli_run_ok(fmus_dir, tmp_path):
    path = short_course_change(tmp_path)
    out = tmp_path / "out"
    r = cli("run", path, "--fmus", fmus_dir, "--out", out, "--no-plots", "-q")
    assert r.returncode == 0, r.stderr
    csv_path = out / "course_change.csv"
    assert len(read_rows(csv_path)[1]) == 201
    assert json.loads((out / "course_change.metadata.json").read_text())["status"] == "completed"
    assert (out / "course_change.metrics.json").is_file() and "metrics:" in r.stdout


def test_cli_run_fmu_error_exit_3(fmus_dir, tmp_path):
    path = short_course_change(tmp_path, extra='\n[[events]]\ntime = 5.0\nset = { "ship.T" = -1.0 }\n')
    out = tmp_path / "out"
    r = cli("run", path, "--fmus", fmus_dir, "--out", out, "--no-plots", "-q")
    assert r.returncode == 3, (r.stdout, r.stderr)
    assert "FMU instance 'ship'" in r.stderr and "fmi2SetReal" in r.stderr and "t = 5 s" in r.stderr
    assert len(read_rows(out / "course_change.csv")[1]) == 51
    assert json.loads((out / "course_change.metadata.json").read_text())["status"] == "failed"


def test_cli_run_bad_scenario_exit_2(fmus_dir, tmp_path):
    path = short_course_change(tmp_path, top="stop_tim = 3.0\n")
    r = cli("run", path, "--fmus", fmus_dir, "--out", tmp_path / "out", "--no-plots", "-q")
    assert r.returncode == 2
    assert str(path) in r.stderr and "unknown key 'stop_tim'" in r.stderr
    assert not (tmp_path / "out").exists()  # nothing ran
    r = cli("run", tmp_path / "nope.toml", "--fmus", fmus_dir, "--no-plots", "-q")
    assert r.returncode == 2 and "no such scenario file" in r.stderr
    # a scenario that validates but does not fit the FMUs is bad input too
    path.write_text(short_course_change(tmp_path).read_text().replace(
        'to = "ship.rudder_order"', 'to = "ship.rudder_ordr"'))
    r = cli("run", path, "--fmus", fmus_dir, "--out", tmp_path / "out", "--no-plots", "-q")
    assert r.returncode == 2 and "ship has no variable 'rudder_ordr'" in r.stderr


def test_cli_list(tmp_path):
    (tmp_path / "good.toml").write_text(
        'name = "good"\ndescription = "a good one"\nstop_time = 1.0\nstep = 0.1\n'
        '[components.ship]\nfmu = "{fmus}/ShipPlant.fmu"\n')
    (tmp_path / "bad.toml").write_text('name = "bad"\nstop_time = 1.0\n')
    r = cli("list", "--scenarios", tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == f"{tmp_path}: 2 scenarios"  # where it looked
    assert lines[1].split()[0] == "bad" and "INVALID" in lines[1] and "missing key" in lines[1]
    assert lines[2].split()[0] == "good" and lines[2].endswith("a good one")
    r = cli("list")  # the repository's scenarios
    assert r.returncode == 0
    names = {line.split()[0] for line in r.stdout.splitlines()[1:] if line.startswith("  ")}
    assert {"course_change", "steering_step"} <= names and "INVALID" not in r.stdout


def test_cli_inspect(built_fmus, tmp_path):
    path = built_fmus["ShipPlant"]
    r = cli("inspect", path)
    assert r.returncode == 0, r.stderr
    assert f"sha256 {hashlib.sha256(path.read_bytes()).hexdigest()}" in r.stdout
    assert "ShipPlant (ShipPlant), FMI 2.0" in r.stdout
    for heading in ("parameters:", "inputs:", "outputs:"):
        assert heading in r.stdout
    assert any(line.split()[:3] == ["heading", "Real", "rad"] for line in r.stdout.splitlines())
    (tmp_path / "junk.fmu").write_bytes(b"not a zip")
    r = cli("inspect", tmp_path / "junk.fmu")
    assert r.returncode == 2 and "junk.fmu" in r.stderr


def test_cli_compare(tmp_path):
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    body = "time,x,y\n0.0,1.0,2.0\n0.1,1.5,2.5\n0.2,2.0,3.0\n"
    a.write_text(body)
    b.write_text(body)
    c.write_text(body.replace("1.5,2.5", "1.5,2.6"))
    r = cli("compare", a, b)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.count("ok") == 2
    r = cli("compare", a, c)
    assert r.returncode == 1
    assert "FAIL y" in r.stdout and "ok   x" in r.stdout
    assert cli("compare", a, c, "--signal", "x").returncode == 0
    assert cli("compare", a, c, "--abs-tol", "0.2").returncode == 0
    assert cli("compare", a, c, "--signal", "z").returncode == 2
    assert cli("compare", a, tmp_path / "missing.csv").returncode == 2


def test_cli_unknown_metric_kind_is_bad_input(fmus_dir, tmp_path):
    path = short_course_change(tmp_path, stop_time=5.0)
    path.write_text(path.read_text().replace("[metrics.course_keeping]", "[metrics.course_keepin]"))
    r = cli("run", path, "--fmus", fmus_dir, "--out", tmp_path / "out", "--no-plots", "-q")
    assert "Traceback" not in r.stderr
    assert r.returncode == 2 and "course_keepin" in r.stderr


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
