"""``nfad run --live`` and ``--real-time``: what is refused before a run, in the user's words (exit 2)."""
from __future__ import annotations

from tests.support import REPO
from tests.support.cli import nfad_inline
from tests.support.live import live_loop
from tests.support.scenarios import write_toml


def test_live_only_flags_without_live_are_refused_naming_them(fmus_dir, tmp_path, capsys):
    path = write_toml(tmp_path / "loop.toml", live_loop(stop_time=1.0))
    code, _, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "--out", tmp_path / "r",
                               "--setpoint", "autopilot.heading_setpoint", "--port", "9000")
    assert code == 2 and "--setpoint, --port: only with --live" in err
    assert not (tmp_path / "r").exists()


def test_live_and_real_time_refuse_a_study_of_variants(fmus_dir, tmp_path, capsys):
    for flags in (["--live"], ["--real-time", "5"]):
        code, _, err = nfad_inline(capsys, "run", REPO / "scenarios" / "steering_step.toml", "--fmus", fmus_dir,
                                   "--out", tmp_path / "r", *flags)
        assert code == 2 and "--live and --real-time run one scenario" in err and "variants" in err


def test_live_on_a_scenario_without_a_heading_set_point_asks_for_setpoint(fmus_dir, tmp_path, capsys):
    data = live_loop(stop_time=1.0)
    del data["metrics"]
    path = write_toml(tmp_path / "no_metrics.toml", data)
    code, _, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "--out", tmp_path / "r", "--live", "--port", "0")
    assert code == 2 and "no_metrics.toml" in err and "--setpoint COMPONENT.VARIABLE" in err


def test_live_control_that_is_fixed_is_refused_before_the_run(fmus_dir, tmp_path, capsys):
    path = write_toml(tmp_path / "loop.toml", live_loop(stop_time=1.0))
    code, _, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "--out", tmp_path / "r", "--live",
                               "--port", "0", "--control", "disturbances.wave_components")
    assert code == 2 and "disturbances.wave_components" in err and "fixed parameter" in err


def test_a_real_time_factor_of_zero_is_refused(fmus_dir, tmp_path, capsys):
    path = write_toml(tmp_path / "loop.toml", live_loop(stop_time=1.0))
    code, _, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "--out", tmp_path / "r", "--real-time", "0")
    assert code == 2 and "real-time factor 0 must be a positive finite number" in err
