"""`nfad compare`: a NaN/inf in the result where the reference is finite fails (exit 1, said
so); a file of one row and a negative tolerance are bad input (exit 2, naming them)."""
from __future__ import annotations

from tests.support.cli import nfad_inline


def test_a_nan_in_the_result_where_the_reference_is_finite_fails_the_comparison(tmp_path, capsys):
    ref, res = tmp_path / "x.csv", tmp_path / "w.csv"
    ref.write_text("time,a\n0,1\n1,2\n")
    res.write_text("time,a\n0,1\n1,nan\n")
    code, out, err = nfad_inline(capsys, "compare", ref, res)
    assert code == 1, out + err
    assert "FAIL a" in out and "NaN/inf where the reference is finite" in out


def test_a_file_of_one_row_is_bad_input_naming_the_file(tmp_path, capsys):
    ref, one = tmp_path / "x.csv", tmp_path / "one.csv"
    ref.write_text("time,a\n0,1\n1,2\n")
    one.write_text("time,a\n0,1\n")
    for args in ((ref, one), (one, ref)):
        code, out, err = nfad_inline(capsys, "compare", *args)
        assert code == 2 and "Traceback" not in err, err
        assert "one.csv" in err and "one row" in err


def test_a_negative_or_non_finite_tolerance_is_bad_input(tmp_path, capsys):
    ref = tmp_path / "x.csv"
    ref.write_text("time,a\n0,1\n1,2\n")
    for flag, value in (("--abs-tol", "-1"), ("--rel-tol", "-0.1"), ("--time-tol", "nan")):
        code, _, err = nfad_inline(capsys, "compare", ref, ref, flag, value)
        assert code == 2 and flag in err, (flag, err)
    assert nfad_inline(capsys, "compare", ref, ref, "--abs-tol", "0")[0] == 0
