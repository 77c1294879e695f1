"""The ``nfad`` commands refuse bad arguments as bad input (exit 2), naming what is wrong."""
from __future__ import annotations

from tests.support.scenarios import loop_dict, write_toml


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
