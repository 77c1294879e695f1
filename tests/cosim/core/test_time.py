"""Time on integer ticks: t_k = t0 + k h (never accumulated), the last row at the stop
time exactly, the t0 row always present, decimation keeping the first and last rows."""
from __future__ import annotations

import pytest

from cosim.core import simulation
from tests.support.scenarios import build_scenario, read_rows, run, ship_alone_dict


def test_last_time_is_the_stop_time_exactly(fmus_dir, tmp_path):
    assert 3 * 0.1 != 0.3  # the trap: 0.30000000000000004
    sim = run(ship_alone_dict(0.3, 0.1), fmus_dir, tmp_path)
    header, rows = read_rows(sim.result_csv)
    assert header[0] == "time"
    assert [r[0] for r in rows] == ["0.0", "0.1", "0.2", "0.3"]
    assert float(rows[-1][0]) == 0.3
    assert sim.time == 0.3 and sim.metadata["time_reached"] == 0.3 and sim.metadata["rows"] == 4


def test_times_are_k_times_h_not_a_running_sum(fmus_dir, tmp_path):
    sim = run(ship_alone_dict(20.0, 0.1), fmus_dir, tmp_path)
    times = [float(r[0]) for r in read_rows(sim.result_csv)[1]]
    n = 200
    assert len(times) == n + 1
    assert times[:-1] == [k * 0.1 for k in range(n)]
    assert times[-1] == 20.0
    accumulated, t = [], 0.0
    for _ in range(n):
        accumulated.append(t)
        t += 0.1
    assert accumulated != times[:-1]  # a running sum would have drifted (the test can tell)
    assert times[3] == 0.30000000000000004  # k h, as documented


def test_t0_row_has_the_initial_values(fmus_dir, tmp_path):
    data = ship_alone_dict(1.0)
    data["components"]["ship"]["parameters"] = {"initial_heading": 0.5, "initial_yaw_rate": 0.01}
    header, rows = read_rows(run(data, fmus_dir, tmp_path).result_csv)
    first = dict(zip(header, rows[0]))
    assert float(first["time"]) == 0.0
    assert float(first["ship.heading"]) == 0.5 and float(first["ship.yaw_rate"]) == 0.01
    assert float(dict(zip(header, rows[1]))["ship.heading"]) > 0.5


def test_decimation_keeps_t0_and_the_stop_time(fmus_dir, tmp_path):
    data = ship_alone_dict(1.0)
    data["logging"]["decimation"] = 3
    sim = run(data, fmus_dir, tmp_path)
    times = [float(r[0]) for r in read_rows(sim.result_csv)[1]]
    assert times == [0.0, 3 * 0.1, 6 * 0.1, 9 * 0.1, 1.0]


def test_stepwise_api_time(fmus_dir, tmp_path):
    sim = simulation.Simulation(build_scenario(ship_alone_dict(0.5)), fmus=fmus_dir, out=tmp_path)
    with sim:
        sim.initialize()
        seen = [sim.time]
        while not sim.finished:
            sim.step()
            seen.append(sim.time)
        assert seen == [0.0, 0.1, 0.2, 0.30000000000000004, 0.4, 0.5]
        assert sim.instances["ship"].time == 0.5
        with pytest.raises(simulation.SimulationError, match="already at the stop time"):
            sim.step()
    assert sim.metadata["status"] == "completed"


def test_the_last_do_step_ends_exactly_at_the_stop_time(fmus_dir, tmp_path, monkeypatch):
    # the compiled path: each instance's time after its last doStep (t + h, computed there)
    sim = simulation.run(build_scenario(ship_alone_dict(stop_time=300.0)), fmus=fmus_dir, out=tmp_path / "c")
    assert sim.stepping == "compiled" and sim.instances["ship"].time == 300.0
    # the Python path: the doStep calls themselves
    monkeypatch.setenv("NFAD_PYTHON_STEPS", "1")
    calls = []
    original = simulation.Instance.do_step

    def spy(self, t, h):
        calls.append((t, h))
        return original(self, t, h)
    monkeypatch.setattr(simulation.Instance, "do_step", spy)
    simulation.run(build_scenario(ship_alone_dict(stop_time=300.0)), fmus=fmus_dir, out=tmp_path)
    t, h = calls[-1]
    assert t + h == 300.0  # 0 + 2999 * 0.1 + 0.1 would be 300.00000000000006
