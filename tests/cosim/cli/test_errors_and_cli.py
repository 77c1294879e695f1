"""A run that an FMU stops: SimulationError naming the instance, the call and the time;
the rows up to then on disk, metadata 'failed', no further call into the failed
instance. And the command line: exit codes of run, list, inspect, compare."""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys

import pytest

from cosim.core import simulation
from cosim.core.instance import FmuCallError
from tests.support import REPO
from tests.support.scenarios import build_scenario, loop_dict, read_rows


def failing_loop(stop_time=20.0):
    data = loop_dict(stop_time)
    data["events"].append({"time": 5.0, "set": {"ship.T": -1.0}})  # tunable; the ShipPlant refuses it
    return data


def test_an_fmu_error_mid_run_stops_the_master(fmus_dir, tmp_path, fmi_calls):
    sim = simulation.Simulation(build_scenario(failing_loop()), fmus=fmus_dir, out=tmp_path)
    with pytest.raises(simulation.SimulationError) as info:
        sim.run()
    text = str(info.value)
    assert "stopped at t = 5 s" in text
    assert "FMU instance 'ship'" in text and "fmi2SetReal" in text and "returned Error" in text
    assert "T = -1" in text  # the FMU's own log message is passed on
    assert sim.tick == 50 and sim.time == 5.0
    # the CSV holds the rows t = 0 .. 5 s
    header, rows = read_rows(sim.result_csv)
    times = [float(r[0]) for r in rows]
    assert len(rows) == 51 and times[0] == 0.0 and times[-1] == 5.0
    assert all(len(r) == len(header) for r in rows)
    meta = json.loads(sim.metadata_json.read_text())
    assert meta["status"] == "failed" and meta["time_reached"] == 5.0 and meta["rows"] == 51
    assert "fmi2SetReal" in meta["error"] and "'ship'" in meta["error"]
    # every instance is closed; the failed one got nothing but terminate/free after the error
    assert {n: i.state for n, i in sim.instances.items()} == dict.fromkeys(sim.instances, "closed")
    ship = [call for who, call in fmi_calls if who == "ship"]
    failing = max(i for i, call in enumerate(ship) if call == "setReal")
    # FMI 2.0 2.1.3: after fmi2Error only fmi2FreeInstance (fmi2Terminate only after a Discard)
    assert ship[failing + 1:] == ["freeInstance"], ship[failing - 2:]
    assert ship.count("doStep") == 50
    # and the Instance refuses anything further itself
    with pytest.raises(FmuCallError, match="refused"):
        sim.instances["ship"].do_step(5.0, 0.1)
    with pytest.raises(FmuCallError, match="refused"):
        sim.instances["ship"].get("Real", [0])
    assert ship == [call for who, call in fmi_calls if who == "ship"]  # no new call reached fmpy
    sim.close()
    assert json.loads(sim.metadata_json.read_text())["status"] == "failed"  # not overwritten


def test_an_error_at_initialization(fmus_dir, tmp_path):
    data = loop_dict(10.0)
    data["components"]["ship"]["parameters"] = {"T": -1.0}
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    with pytest.raises(simulation.SimulationError, match="FMU instance 'ship'.*at t = 0 s"):
        sim.run()
    meta = json.loads(sim.metadata_json.read_text())
    assert meta["status"] == "failed" and meta["rows"] == 0


def test_the_instance_state_machine_after_an_error(fmus_dir, tmp_path):
    """Between the failing call and the master's clean-up: 'error' allows getters only."""
    from cosim.core import model_description
    from cosim.core.instance import Instance
    interface = model_description.read(fmus_dir / "ShipPlant.fmu")
    inst = Instance("lonely_ship", interface, tmp_path)
    try:
        inst.setup(0.0, 10.0)
        inst.exit_initialization()
        assert inst.state == "stepping"
        ref_T = interface.variables["T"].value_reference
        ref_h = interface.variables["heading"].value_reference
        inst.do_step(0.0, 0.1)
        with pytest.raises(FmuCallError, match="fmi2SetReal at t = 0.1 s returned Error"):
            inst.set("Real", [ref_T], [-1.0])
        assert inst.state == "error"
        assert inst.get("Real", [ref_h]) == [0.0]  # getters are still allowed
        with pytest.raises(FmuCallError, match="refused: the instance reported an error"):
            inst.do_step(0.1, 0.1)
    finally:
        inst.close()
    assert inst.state == "closed" and not inst.dir.exists()


# ------------------------------------------------------------------ the command line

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
    assert lines[0].startswith("bad") and "INVALID" in lines[0] and "missing key" in lines[0]
    assert lines[1].startswith("good") and lines[1].endswith("a good one")
    r = cli("list")  # the repository's scenarios
    assert r.returncode == 0
    names = {line.split()[0] for line in r.stdout.splitlines()}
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
