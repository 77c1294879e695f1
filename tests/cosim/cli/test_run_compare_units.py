"""`nfad compare` of two runs that logged a column in different units of one quantity: the
result's column is converted to the reference's unit (Columns.in_unit), the line says so;
one of another quantity is refused."""
from __future__ import annotations

from tests.support.cli import nfad_inline
from tests.support.scenarios import ship_alone_dict, write_toml


def run_logging_heading_in(capsys, tmp_path, fmus_dir, unit, label):
    data = ship_alone_dict(stop_time=5.0)
    data["events"] = [{"time": 0.0, "set": {"ship.rudder_order": 0.2}}]
    data["logging"]["variables"] = {"heading": {"variable": "ship.heading", "unit": unit}}
    out = tmp_path / label
    code, _, err = nfad_inline(capsys, "run", write_toml(tmp_path / f"{label}.toml", data), "--fmus", fmus_dir,
                               "--out", out, "-q")
    assert code == 0, err
    return out / "ship_alone.csv"


def test_a_result_logged_in_deg_is_compared_with_a_reference_in_rad_after_converting_it(tmp_path, fmus_dir, capsys):
    rad = run_logging_heading_in(capsys, tmp_path, fmus_dir, "rad", "rad")
    deg = run_logging_heading_in(capsys, tmp_path, fmus_dir, "deg", "deg")
    code, out, err = nfad_inline(capsys, "compare", rad, deg, "--abs-tol", "1e-12")
    assert code == 0, out + err
    assert "ok   heading  max deviation" in out and "rad (the result's deg converted)" in out
    code, out, _ = nfad_inline(capsys, "compare", deg, rad, "--abs-tol", "1e-12")
    assert code == 0 and "deg (the result's rad converted)" in out


def test_a_result_logged_in_another_quantity_is_refused_naming_the_column(tmp_path, fmus_dir, capsys):
    rad = run_logging_heading_in(capsys, tmp_path, fmus_dir, "rad", "rad")
    other = tmp_path / "other.csv"
    other.write_text(rad.read_text())
    meta = rad.with_name("ship_alone.metadata.json").read_text().replace('"heading": "rad"', '"heading": "m"')
    other.with_name("other.metadata.json").write_text(meta)
    code, _, err = nfad_inline(capsys, "compare", rad, other)
    assert code == 2 and "'heading'" in err, err
