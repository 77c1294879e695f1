"""`nfad run` of a study with a ``[compare]``: exit 1 when a variant's signal leaves the
tube (docs/master.md: exit 1 = a comparison failed), 0 when all stay inside; a
``compare.signals`` entry no variant logs is refused before anything runs (exit 2)."""
from __future__ import annotations

from tests.support.cli import nfad_inline
from tests.support.scenarios import ship_alone_dict, write_toml


def study(tmp_path, k_of_b: float, signals=("ship.heading",)):
    data = ship_alone_dict(stop_time=3.0)
    data["events"] = [{"time": 0.0, "set": {"ship.rudder_order": 0.2}}]
    data["variants"] = [{"label": "a"}, {"label": "b", "parameters": {"ship.K": k_of_b}}]
    data["compare"] = {"reference": "a", "signals": list(signals), "abs_tol": 1e-9}
    return write_toml(tmp_path / "study.toml", data)


def run(capsys, scenario, out, fmus_dir):
    return nfad_inline(capsys, "run", scenario, "--fmus", fmus_dir, "--out", out, "-q", "--no-plots")


def test_a_study_whose_variant_leaves_the_tube_exits_1(tmp_path, fmus_dir, capsys):
    code, out, err = run(capsys, study(tmp_path, k_of_b=0.2), tmp_path / "out", fmus_dir)
    assert code == 1, out + err
    assert "b: ship.heading: OUTSIDE the tube" in out and "left the tube" in err


def test_a_study_whose_variants_stay_inside_the_tube_exits_0(tmp_path, fmus_dir, capsys):
    from cosim.core.model_description import read
    default_k = float(read(fmus_dir / "ShipPlant.fmu").variables["K"].start)  # b runs as a does
    code, out, err = run(capsys, study(tmp_path, k_of_b=default_k), tmp_path / "out", fmus_dir)
    assert code == 0, out + err
    assert "b: ship.heading: inside the tube" in out


def test_a_compare_signal_no_variant_logs_is_refused_before_anything_runs(tmp_path, fmus_dir, capsys):
    out = tmp_path / "out"
    code, _, err = run(capsys, study(tmp_path, 0.2, signals=("ship.heading", "ship.rudder_angel")), out, fmus_dir)
    assert code == 2 and "Traceback" not in err, err
    assert "compare.signals[1]" in err and "did you mean 'ship.rudder_angle'" in err
    assert not out.exists()


def test_a_variant_logging_the_compared_column_in_deg_is_compared_in_the_references_rad(
        tmp_path, fmus_dir, capsys):
    data = ship_alone_dict(stop_time=3.0)
    data["events"] = [{"time": 0.0, "set": {"ship.rudder_order": 0.2}}]
    data["logging"]["variables"] = {"heading": {"variable": "ship.heading", "unit": "rad"}}
    data["variants"] = [{"label": "a"}, {"label": "b", "logging": {"variables": {
        "heading": {"variable": "ship.heading", "unit": "deg"}}}}]
    data["compare"] = {"reference": "a", "signals": ["heading"], "abs_tol": 1e-9}
    code, out, err = run(capsys, write_toml(tmp_path / "mixed.toml", data), tmp_path / "out", fmus_dir)
    assert code == 0, out + err
    line, = [ln for ln in out.splitlines() if ln.startswith("  b: heading:")]
    assert "inside the tube" in line and line.endswith(" rad")


def test_ctrl_c_during_a_study_says_where_the_partial_results_are_and_exits_130(tmp_path, fmus_dir, capsys,
                                                                                  monkeypatch):
    from cosim.cli import run as run_module

    def progress_bar(total, quiet, desc=None):
        def update(*_):
            if desc == "b":
                raise KeyboardInterrupt
        return update, lambda: None
    monkeypatch.setattr(run_module, "progress_bar", progress_bar)
    out = tmp_path / "out"
    code, _, err = run(capsys, study(tmp_path, k_of_b=0.2), out, fmus_dir)
    assert code == 130, err
    assert "interrupted in variant 'b'" in err and "finished variants (complete): 'a'" in err
    assert str(out / "ship_alone_b" / "ship_alone_b.csv") in err
    assert (out / "ship_alone_b" / "ship_alone_b.csv").exists()
