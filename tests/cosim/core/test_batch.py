"""The compiled base steps (cosim/core/batch.py, native_batch.c) give the Python path's results
(cosim/core/algorithms.py) to the bit: every scenario of the project, both coupling
schemes, both output visibilities, multi-rate, unit conversions and summed connections,
failures inside a batch, events and conditional events between batches. And a run says
which path it took; the compiled one is built where the suite runs."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

import pytest

from cosim.core import batch, simulation
from cosim.core import scenario as scenario_mod
from cosim.errors import SimulationError
from tests.support import REPO
from tests.support.scenarios import build_scenario, loop_dict, pid_ship, ship_alone_dict

SCENARIOS = sorted(p.stem for p in (REPO / "scenarios").glob("*.toml"))


@contextlib.contextmanager
def python_steps(on: bool):
    before = os.environ.get(batch.ENV_PYTHON)
    os.environ[batch.ENV_PYTHON] = "1" if on else "0"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(batch.ENV_PYTHON, None)
        else:
            os.environ[batch.ENV_PYTHON] = before


def both(sc, fmus, tmp_path, name="run"):
    """Run ``sc`` on the compiled path and on the Python path: (compiled, python) as
    (Simulation, CSV bytes, error text or None)."""
    out = []
    for python in (False, True):
        folder = tmp_path / f"{name}_{'python' if python else 'compiled'}"
        sim = simulation.Simulation(sc, fmus=fmus, out=folder)
        error = None
        with python_steps(python):
            try:
                sim.run()
            except SimulationError as e:
                error = str(e).replace(str(folder), "<out>")
        out.append((sim, sim.result_csv.read_bytes(), error))
    return out


def assert_same(compiled, python):
    (sim_c, csv_c, error_c), (sim_p, csv_p, error_p) = compiled, python
    assert sim_c.stepping == "compiled", sim_c.stepping
    assert sim_p.stepping.startswith("python")
    assert csv_c == csv_p
    assert error_c == error_p
    assert sim_c.tick == sim_p.tick and sim_c.time == sim_p.time
    assert sim_c.metadata["rows"] == sim_p.metadata["rows"]
    assert {n: i.time for n, i in sim_c.instances.items()} == {n: i.time for n, i in sim_p.instances.items()}


def test_the_compiled_stepping_is_built_here():
    # without it every run would silently take the Python path: the suite must show it is there
    assert batch.AVAILABLE


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_gives_the_same_csv_on_both_paths(name, fmus, tmp_path):
    sc = scenario_mod.load(REPO / "scenarios" / f"{name}.toml")
    assert_same(*both(sc, fmus, tmp_path))


@pytest.mark.parametrize("changes", [
    {"algorithm": "gauss_seidel"},
    {"output_visibility": "after_step"},
    {"algorithm": "gauss_seidel", "output_visibility": "after_step"},
], ids=["gauss_seidel", "after_step", "gauss_seidel_after_step"])
def test_the_loop_gives_the_same_csv_on_both_paths_in_every_scheme(changes, fmus, tmp_path):
    assert_same(*both(build_scenario(loop_dict(120.0, **changes)), fmus, tmp_path))


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss_seidel"])
@pytest.mark.parametrize("visibility", ["communication_point", "after_step"])
@pytest.mark.parametrize("order", [("ship", "pid"), ("pid", "ship")])
def test_multi_rate_with_unit_conversions_gives_the_same_csv_on_both_paths(algorithm, visibility, order, fmus,
                                                                           c_fmus, tmp_path):
    data = pid_ship(c_fmus, algorithm=algorithm, output_visibility=visibility, order=list(order), stop_time=7.3)
    data["components"]["pid"]["step"] = 0.5  # 73 ticks: the last pid step is cut at the stop time
    data["stop_time"] = 7.5
    assert_same(*both(build_scenario(data), fmus, tmp_path))


@pytest.mark.parametrize("kind", ["error", "discard", "fatal"])
@pytest.mark.parametrize("fault_time", [0.0, 5.0, 6.35, 19.9])
def test_a_failing_step_inside_a_batch_stops_both_paths_alike(kind, fault_time, fmus, tmp_path):
    data = loop_dict(20.0)
    data["components"]["ship"]["parameters"] = {"fault_time": fault_time, "fault_kind": kind}
    compiled, python = both(build_scenario(data), fmus, tmp_path)
    assert_same(compiled, python)
    sim, _, error = compiled
    assert sim.metadata["status"] == "failed" and "fmi2DoStep" in error
    assert sim.time == pytest.approx(round(fault_time * 10 + 0.4999) / 10)  # the first step at or after it


def test_events_and_conditional_events_between_batches_give_the_same_csv(fmus, tmp_path):
    data = loop_dict(200.0)
    data["events"] += [{"time": 6.3, "set": {"autopilot.heading_setpoint": {"value": 20.0, "unit": "deg"}}},
                       {"time": 100.1, "set": {"autopilot.heading_setpoint": {"value": -10.0, "unit": "deg"}}},
                       {"when": {"variable": "ship.heading", "above": {"value": 5.0, "unit": "deg"}},
                        "set": {"autopilot.heading_setpoint": {"value": 0.0, "unit": "deg"}}}]
    compiled, python = both(build_scenario(data), fmus, tmp_path)
    assert_same(compiled, python)
    assert compiled[0].fired == python[0].fired and compiled[0].fired


def test_decimated_logging_gives_the_same_csv_on_both_paths(fmus, tmp_path):
    data = ship_alone_dict(30.05, 0.05)
    data["logging"]["decimation"] = 7  # rows at multiples of 7 ticks and the last one (601)
    assert_same(*both(build_scenario(data), fmus, tmp_path))


def test_a_run_says_which_path_it_took_and_why(fmus, tmp_path):
    data = ship_alone_dict(1.0)
    data["logging"]["variables"].append("ship.fault_kind")  # a String: only the Python path reads it
    sim = simulation.run(build_scenario(data), fmus=fmus, out=tmp_path / "s")
    assert sim.stepping == "python (a String value is observed or transferred)"
    assert sim.metadata["stepping"] == sim.stepping
    with python_steps(True):
        sim = simulation.run(build_scenario(ship_alone_dict(1.0)), fmus=fmus, out=tmp_path / "p")
    assert sim.metadata["stepping"] == f"python ({batch.ENV_PYTHON} is set)"
    with python_steps(False):
        sim = simulation.run(build_scenario(ship_alone_dict(1.0)), fmus=fmus, out=tmp_path / "c")
    assert sim.metadata["stepping"] == "compiled"


def test_progress_is_reported_between_batches_up_to_the_stop_time(fmus, tmp_path):
    seen = []
    sim = simulation.Simulation(build_scenario(ship_alone_dict(20.0)), fmus=fmus, out=tmp_path)
    sim.run(progress=lambda tick, total: seen.append((tick, total)))
    ticks = [t for t, _ in seen]
    assert ticks == sorted(ticks) and ticks[-1] == 200 and all(total == 200 for _, total in seen)
    assert max(b - a for a, b in zip([0] + ticks, ticks)) <= batch.BATCH


def test_a_progress_callback_that_interrupts_keeps_the_rows_of_the_finished_batches(fmus, tmp_path):
    def stop(tick, total):
        if tick >= 100:
            raise KeyboardInterrupt
    sim = simulation.Simulation(build_scenario(ship_alone_dict(20.0)), fmus=fmus, out=tmp_path)
    with pytest.raises(KeyboardInterrupt):
        sim.run(progress=stop)
    assert sim.metadata["status"] == "interrupted"
    rows = sim.result_csv.read_text().splitlines()[1:]
    assert len(rows) == sim.tick + 1 and 100 <= sim.tick <= 100 + batch.BATCH


def test_stepping_a_closed_run_is_refused_in_words_and_its_metadata_kept(fmus, tmp_path):
    sim = simulation.Simulation(build_scenario(ship_alone_dict(20.0)), fmus=fmus, out=tmp_path)
    sim.initialize()
    sim.step()
    sim.close()  # the FMUs are freed: a compiled call into them would be a call into freed memory
    with pytest.raises(SimulationError, match=r"the run has ended \(stopped at t = 0.1 s\)"):
        sim.step()
    assert sim.metadata["status"] == "stopped"  # not rewritten as failed


def test_stepping_on_after_a_failed_step_is_refused_and_no_fmu_is_called(fmus, tmp_path):
    data = ship_alone_dict(20.0)
    data["components"]["ship"]["parameters"] = {"fault_time": 1.0, "fault_kind": "error"}
    sim = simulation.Simulation(build_scenario(data), fmus=fmus, out=tmp_path)
    with pytest.raises(SimulationError, match="fmi2DoStep"):
        sim.run()
    with pytest.raises(SimulationError, match=r"the run has ended \(failed at t = 1 s\)"):
        sim.step()
    assert sim.metadata["status"] == "failed"


def test_stepping_before_initialization_is_refused_in_words(fmus, tmp_path):
    sim = simulation.Simulation(build_scenario(ship_alone_dict(20.0)), fmus=fmus, out=tmp_path)
    with pytest.raises(SimulationError, match=r"not initialized \(call initialize\(\) first\)"):
        sim.step()


def test_a_run_that_logs_nothing_keeps_its_time_rows_on_both_paths(fmus, tmp_path):
    data = ship_alone_dict(10.0)
    data["logging"] = {"variables": [], "decimation": 10}
    compiled, python = both(build_scenario(data), fmus, tmp_path)
    assert_same(compiled, python)
    assert compiled[1].decode().splitlines() == ["time"] + [repr(float(t)) for t in range(11)]


def test_a_multi_threaded_container_of_our_fmus_runs_on_the_compiled_path_without_deadlock(fmus, tmp_path):
    # fmu-manipulation-toolbox's parallel container steps our pythonfmu FMUs in its own
    # threads, whose shims take the GIL: a batch holding the GIL across its calls would
    # wait for them for ever (the GIL is released for the whole batch)
    from tests.support.cli import nfad
    container = tmp_path / "cc.fmu"
    code, out, err = nfad("export-container", "course_change", "--builder", "fmutool", "--parallel",
                          "--out", container, "--fmus", fmus, "--output", "heading=ship.heading")
    assert code == 0, err
    (tmp_path / "one.toml").write_text(f'name = "one"\nstop_time = 50.0\nstep = 0.1\n'
                                       f'[components.c]\nfmu = "{container}"\n[logging]\nvariables = ["c.heading"]\n')
    code, out, err = nfad("run", tmp_path / "one.toml", "--out", tmp_path / "out", timeout=120)
    assert code == 0, err
    assert '"stepping": "compiled"' in (tmp_path / "out" / "one.metadata.json").read_text()
    assert len((tmp_path / "out" / "one.csv").read_text().splitlines()) == 502


FAILING_CALLS = {  # LinearNomotoShip.c with fmi2GetReal / fmi2SetReal failing from $FAIL_AT s on
    "fmi2GetReal": '    CHECK_STATE(c, "fmi2GetReal", MASK_fmi2Get);\n',
    "fmi2SetReal": '    CHECK_STATE(c, "fmi2SetReal", MASK_fmi2SetInput);\n',
}


def failing_ship(call: str, out: Path) -> Path:
    import shutil

    from tests.thirdparty.build import build_c_fmu
    source = REPO / "tests" / "thirdparty" / "linear_nomoto_ship"
    folder = out / f"src_{call}"
    shutil.copytree(source, folder)
    code = (folder / "LinearNomotoShip.c").read_text()
    anchor = FAILING_CALLS[call]
    assert code.count(anchor) == 1
    code = code.replace(anchor, anchor + '    { const char *e = getenv("FAIL_AT"); if (e && c->s.mode == MODE_STEP && '
                        f'c->s.time >= atof(e) - 1e-9) {{ LOG_ERROR(c, "{call}: injected failure"); '
                        'return fmi2Error; } }\n')
    (folder / "LinearNomotoShip.c").write_text(code)
    return build_c_fmu(folder, out / f"fmu_{call}")


@pytest.mark.parametrize("call", sorted(FAILING_CALLS))
@pytest.mark.parametrize("ship_step", [None, 0.5])
def test_a_failing_get_or_set_inside_a_batch_stops_both_paths_alike(call, ship_step, fmus, c_fmus, tmp_path,
                                                                    monkeypatch):
    data = {
        "name": "cship", "stop_time": 10.0, "step": 0.1, "order": ["ship", "pid"],
        "components": {"ship": {"fmu": str(failing_ship(call, tmp_path))},
                       "pid": {"fmu": str(c_fmus["PlainPidAutopilot"]),
                               "parameters": {"kp": 1.0, "ki": 0.0, "kd": 0.0, "sample_period": 0.0}}},
        "connections": [{"from": "ship.psi_meas_deg", "to": "pid.course_meas_deg"},
                        {"from": "pid.rudder_cmd_deg", "to": "ship.delta_cmd_deg"}],
        "events": [{"time": 0.0, "set": {"pid.course_ref_deg": 40.0}}],
        "logging": {"variables": ["ship.psi_deg", "pid.rudder_cmd_deg", "pid.n_orders"]},
    }
    if ship_step is not None:
        data["components"]["ship"]["step"] = ship_step
    monkeypatch.setenv("FAIL_AT", "5.0")
    compiled, python = both(build_scenario(data), fmus, tmp_path)
    assert_same(compiled, python)
    assert call in compiled[2] and compiled[0].metadata["status"] == "failed"
