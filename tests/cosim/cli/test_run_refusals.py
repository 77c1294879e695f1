"""Values `nfad run` refuses: before anything runs where the modelDescription allows a check,
else (a String the FMU refuses: FMI 2.0 cannot declare a String's choices) at initialization;
either way bad input: exit 2, one message naming the scenario file, no results folder."""
from __future__ import annotations

from tests.support.cli import nfad_inline
from tests.support.scenarios import loop_dict, write_toml


def run_loop(capsys, tmp_path, fmus_dir, mode):
    data = loop_dict(stop_time=2.0)
    data["components"]["autopilot"]["parameters"]["mode"] = mode
    scenario = write_toml(tmp_path / "loop.toml", data)
    out = tmp_path / "out"
    code, stdout, err = nfad_inline(capsys, "run", scenario, "--fmus", fmus_dir, "--out", out, "-q")
    return code, stdout, err, scenario, out


def test_a_mode_the_autopilot_does_not_know_is_refused_at_initialization_once_with_exit_2(tmp_path, fmus_dir, capsys):
    code, stdout, err, scenario, out = run_loop(capsys, tmp_path, fmus_dir, "nfadd")
    assert code == 2, err
    assert err.count("\n") == 1 and stdout == "", err  # one message, printed once
    assert err.startswith(f"error: {scenario}: component 'autopilot' (NfadAutopilot.fmu) refused")
    assert "mode = 'nfadd': must be one of 'pid', 'fuzzy_pid', 'nf', 'nd', 'nfad'" in err
    assert "Traceback" not in err and not out.exists()


def test_a_string_value_with_a_nul_character_is_refused_before_anything_runs(tmp_path, fmus_dir, capsys):
    # the FMU would get "nf" (an fmi2String ends at the NUL): another controller, without a word
    code, stdout, err, scenario, out = run_loop(capsys, tmp_path, fmus_dir, "nf\u0000ad")
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert "components.autopilot.parameters.mode: autopilot.mode = 'nf\\x00ad' holds a NUL character" in err
    assert "the FMU would get 'nf'" in err and "refused" not in err  # not the FMU's refusal: the master's check
    assert not out.exists()
