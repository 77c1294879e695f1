"""Real-time pacing (cosim.core.pacing): the schedule with a fake clock, and paced runs of the
course-keeping loop (wall time, overruns, results unchanged)."""
from __future__ import annotations

import json
import math
import time

import pytest

from cosim.core import pacing, simulation
from cosim.errors import ScenarioError
from tests.support.cli import nfad_inline
from tests.support.scenarios import build_scenario, loop_dict, write_toml


class FakeClock:
    """A monotonic clock that advances only when told (sleep moves it on)."""

    def __init__(self):
        self.now = 100.0
        self.slept = []

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.slept.append(seconds)
        self.now += seconds


class At:
    def __init__(self, time):
        self.time = time


def test_a_paced_step_waits_until_the_absolute_due_time_of_its_simulated_time():
    clock = FakeClock()
    pacer = pacing.RealTime(10.0, clock=clock, sleep=clock.sleep)
    pacer.start(At(0.0))
    clock.now += 0.004  # the step took 4 ms of its 10 ms (0.1 s simulated at 10x)
    pacer.after_step(At(0.1))
    assert clock.slept == [pytest.approx(0.006)]
    clock.now += 0.002
    pacer.after_step(At(0.2))
    assert clock.now == pytest.approx(100.02)  # on the schedule, no drift from the sleeps
    assert pacer.summary()["overruns"] == 0


def test_a_step_that_ends_late_is_an_overrun_with_its_lag_and_the_next_steps_catch_up():
    clock = FakeClock()
    pacer = pacing.RealTime(10.0, clock=clock, sleep=clock.sleep)
    pacer.start(At(0.0))
    clock.now += 0.035  # a slow step: due at +10 ms, ends at +35 ms
    pacer.after_step(At(0.1))
    assert clock.slept == []
    clock.now += 0.001
    pacer.after_step(At(0.2))  # due at +20 ms, now +36 ms: late too, no wait
    clock.now += 0.001
    pacer.after_step(At(0.3))  # due at +30 ms, now +37 ms
    clock.now += 0.001
    pacer.after_step(At(0.4))  # due at +40 ms, now +38 ms: back on the schedule
    assert clock.slept == [pytest.approx(0.002)]
    summary = pacer.summary()
    assert summary["overruns"] == 3 and summary["steps"] == 4
    assert summary["worst_lag_s"] == pytest.approx(0.025)
    assert summary["wall_s"] == pytest.approx(0.04) and summary["simulated_s"] == pytest.approx(0.4)


def test_time_paused_moves_the_schedule_on():
    clock = FakeClock()
    pacer = pacing.RealTime(1.0, clock=clock, sleep=clock.sleep)
    pacer.start(At(0.0))
    pacer.pause()
    clock.now += 5.0
    pacer.resume()
    pacer.after_step(At(0.5))
    assert clock.slept == [pytest.approx(0.5)]
    assert pacer.summary()["paused_s"] == pytest.approx(5.0) and pacer.summary()["overruns"] == 0


@pytest.mark.parametrize("factor", [0, -1, math.nan, math.inf, "fast"])
def test_a_real_time_factor_that_is_not_a_positive_number_is_refused_naming_it(factor):
    with pytest.raises(ScenarioError, match="real-time factor"):
        pacing.RealTime(factor)


def _loop(stop_time):
    return build_scenario(loop_dict(stop_time=stop_time, name="paced"))


def _timed_run(fmus_dir, out, factor, stop_time=20.0):
    """(wall time of the run itself, Simulation): from the first step to the end of the last
    one's wait (the progress callback after it), not process start, FMU loading or closing."""
    sim = simulation.Simulation(_loop(stop_time), fmus=fmus_dir, out=out, pacing=factor)
    sim.initialize()
    ended = []
    started = time.monotonic()
    sim.run(progress=lambda tick, total: ended.append(time.monotonic()) if tick == total else None)
    return ended[0] - started, sim


def test_a_20_s_run_at_ten_times_real_time_takes_2_s_within_5_percent(fmus_dir, tmp_path):
    wall, sim = _timed_run(fmus_dir, tmp_path, 10.0)
    assert abs(wall - 2.0) < 0.1, f"took {wall:.3f} s"
    meta = json.loads(sim.metadata_json.read_text())["real_time"]
    assert meta["factor"] == 10.0 and meta["steps"] == 200
    assert meta["simulated_s"] == pytest.approx(20.0) and abs(meta["wall_s"] - 2.0) < 0.1


def test_overruns_are_counted_with_the_worst_lag_when_the_machine_cannot_keep_up(fmus_dir, tmp_path):
    wall, sim = _timed_run(fmus_dir, tmp_path, 1e6)  # 20 s in 20 us: every step ends late
    meta = sim.metadata["real_time"]
    assert meta["overruns"] >= 0.9 * meta["steps"] and meta["steps"] == 200
    assert meta["worst_lag_s"] > 0.0
    assert json.loads(sim.metadata_json.read_text())["real_time"]["overruns"] == meta["overruns"]


def test_pacing_changes_no_computed_value_the_csv_is_byte_identical(fmus_dir, tmp_path):
    _, paced = _timed_run(fmus_dir, tmp_path / "paced", 50.0)
    plain = simulation.run(_loop(20.0), fmus=fmus_dir, out=tmp_path / "plain")
    assert "real_time" not in plain.metadata
    assert paced.result_csv.read_bytes() == plain.result_csv.read_bytes()


def test_nfad_run_real_time_writes_the_factor_and_overruns_to_the_metadata(fmus_dir, tmp_path, capsys):
    path = write_toml(tmp_path / "paced.toml", loop_dict(stop_time=5.0, name="paced"))
    code, out, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "--out", tmp_path / "r",
                                 "--real-time", "25", "--no-plots", "-q")
    assert code == 0, err
    meta = json.loads((tmp_path / "r" / "paced.metadata.json").read_text())
    assert meta["status"] == "completed"
    assert meta["real_time"]["factor"] == 25.0 and meta["real_time"]["steps"] == 50
    assert set(meta["real_time"]) >= {"overruns", "worst_lag_s"}


def test_nfad_run_real_time_without_a_factor_is_real_time():
    from cosim.cli.main import parser
    args = parser().parse_args(["run", "x.toml", "--real-time"])
    assert args.real_time == 1.0
    assert parser().parse_args(["run", "x.toml"]).real_time is None
