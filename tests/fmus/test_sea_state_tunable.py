"""Disturbances.fmu's sea_state is tunable: set through fmpy in stepComplete (fmi2SetInteger, on
the status shim's fast path and on pythonfmu's path), it reaches the model at the next
fmi2DoStep, exactly as the model computes it; out of range it is refused and the run goes on;
a scenario event at t > 0 sets it (``nfad run``), one outside 0..9 is refused before the run."""
from __future__ import annotations

import math

import fmpy
import pytest

from components.models.disturbances import Disturbances
from tests.fmus import host
from tests.support.cli import nfad_inline
from tests.support.scenarios import loop_dict, read_columns, write_toml

ERROR = 3
START = {"wave_model": "spectral", "wave_direction": math.radians(20.0), "heading": math.radians(50.0)}
H = 0.1


def model_run(steps, change):
    d = Disturbances(**START)
    d.initialize(0.0)
    out = []
    for k in range(steps):
        if k == change[0]:
            d.sea_state = change[1]
        d.advance(k * H, H)
        out.append(d.wave_rudder)
    return out


def test_sea_state_is_declared_tunable_with_the_table_2_1_range(built_fmus):
    v = {v.name: v for v in fmpy.read_model_description(str(built_fmus["Disturbances"])).modelVariables}["sea_state"]
    assert (v.causality, v.variability, v.type, v.min, v.max) == ("parameter", "tunable", "Integer", "0", "9")


@pytest.mark.parametrize("fast", [True, False], ids=["fast path", "pythonfmu path"])
def test_a_sea_state_set_in_step_complete_reaches_the_model_at_the_next_step(built_fmus, monkeypatch, fast):
    if not fast:
        monkeypatch.setenv("NFAD_FMU_NO_FAST_PATH", "1")  # read by the shim at fmi2Instantiate
    fmu = host.Instance(built_fmus["Disturbances"], f"sea_{fast}")
    try:
        fmu.initialize(START)
        out = []
        for k in range(200):
            if k == 100:
                fmu.set("sea_state", 7)
                assert fmu.get("sea_state") == 7
            fmu.slave.doStep(k * H, H)
            out.append(fmu.get("wave_rudder"))
    finally:
        fmu.close()
    expected = model_run(200, (100, 7))
    assert out == expected  # to the last bit
    assert out[100:] != model_run(200, (100, 4))[100:]


def test_a_sea_state_out_of_range_during_the_run_is_refused_and_the_run_goes_on(built_fmus, logs):
    fmu = host.Instance(built_fmus["Disturbances"], "sea_bad")
    try:
        fmu.initialize(START)
        fmu.slave.doStep(0.0, H)
        assert host.status_of(fmu.set, "sea_state", 12) == ERROR
        assert fmu.get("sea_state") == 4
        assert any("sea_state" in m[2] and "12" in m[2] for m in host.messages("sea_bad", ERROR))
        fmu.slave.doStep(H, H)
        assert math.isfinite(fmu.get("wave_rudder"))
    finally:
        fmu.close()


def test_an_fmu_state_taken_after_a_sea_state_change_restores_the_changed_sea(built_fmus):
    fmu = host.Instance(built_fmus["Disturbances"], "sea_state_restore")
    try:
        fmu.initialize(START)
        for k in range(50):
            if k == 20:
                fmu.set("sea_state", 7)
            fmu.slave.doStep(k * H, H)
        saved = fmu.slave.getFMUstate()
        first = []
        for k in range(50, 80):
            fmu.slave.doStep(k * H, H)
            first.append(fmu.get("wave_rudder"))
        fmu.set("sea_state", 2)
        fmu.slave.setFMUstate(saved)
        assert fmu.get("sea_state") == 7
        again = []
        for k in range(50, 80):
            fmu.slave.doStep(k * H, H)
            again.append(fmu.get("wave_rudder"))
        fmu.slave.freeFMUstate(saved)
    finally:
        fmu.close()
    assert again == first


def _sea_scenario(tmp_path, value):
    data = loop_dict(stop_time=40.0, name="sea_event")
    data["components"]["disturbances"]["parameters"] = {"wave_model": "spectral"}
    data["events"].append({"time": 20.0, "set": {"disturbances.sea_state": value}})
    data["logging"]["variables"] += ["disturbances.sea_state", "disturbances.wave_rudder"]
    return write_toml(tmp_path / "sea_event.toml", data)


def test_nfad_run_applies_a_scenario_event_at_t_gt_0_that_sets_the_sea_state(fmus_dir, tmp_path, capsys):
    code, _, err = nfad_inline(capsys, "run", _sea_scenario(tmp_path, 7), "--fmus", fmus_dir, "--out", tmp_path / "r",
                               "--no-plots", "-q")
    assert code == 0, err
    rows = read_columns(tmp_path / "r" / "sea_event.csv")
    sea = dict(zip(rows["time"], rows["disturbances.sea_state"]))
    # the row at 20 s is recorded before that tick's events, as for any event
    assert {v for t, v in sea.items() if t <= 20.0} == {4.0} and {v for t, v in sea.items() if t > 20.0} == {7.0}
    wave = [(t, abs(v)) for t, v in zip(rows["time"], rows["disturbances.wave_rudder"])]
    before = max(v for t, v in wave if 10.0 <= t <= 20.0)
    after = max(v for t, v in wave if 30.0 <= t)
    assert after > 5 * before  # H13 5.5 m against 1.2 m


def test_a_scenario_event_with_a_sea_state_outside_0_to_9_is_refused_before_the_run(fmus_dir, tmp_path, capsys):
    code, _, err = nfad_inline(capsys, "run", _sea_scenario(tmp_path, 12), "--fmus", fmus_dir, "--out", tmp_path / "r",
                               "--no-plots", "-q")
    assert code == 2 and "sea_state" in err and "12" in err
    assert not (tmp_path / "r" / "sea_event.csv").exists()
