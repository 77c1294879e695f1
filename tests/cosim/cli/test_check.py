"""``nfad check``: the table on stdout, --json and --html, and the exit codes (0 nothing
required fails, 1 something does, 2 an FMU cannot be loaded), on broken copies of the
project's C FMU (tests/fmicheck/broken), --quick."""
from __future__ import annotations

import json
import shutil

import pytest

from cosim.cli.main import main
from tests.fmicheck.broken import build


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed to build the broken C FMUs")
    out = tmp_path_factory.mktemp("cli_check")
    return {name: build(name, out) for name in ("Conformant", "LeaksState", "StepDependent")}


def test_a_conformant_fmu_exits_0_and_the_json_and_html_hold_one_row_per_check(fmus, tmp_path, capsys):
    code = main(["check", str(fmus["Conformant"]), "--quick", "--json", str(tmp_path / "r.json"),
                 "--html", str(tmp_path / "html")])
    out = capsys.readouterr().out
    assert code == 0, out
    data = json.loads((tmp_path / "r.json").read_text())
    (report,) = data["reports"]
    assert report["exit_code"] == 0 and report["quick"] is True
    checks = [r["check"] for r in report["rows"]]
    assert "two instances independent" in checks and "legal sequences" in checks
    assert all(r["section"].startswith("FMI 2.0") or "standard" in r["section"] for r in report["rows"])
    page = (tmp_path / "html" / "index.html").read_text()
    assert page.count("<tr class=") == len(checks) and "two instances independent" in page
    assert "quick check" in out and "exit 0" in out


def test_an_fmu_that_fails_a_required_check_exits_1_and_the_table_names_the_check(fmus, capsys):
    code = main(["check", str(fmus["LeaksState"]), "--quick"])
    out = capsys.readouterr().out
    assert code == 1
    failing = [line for line in out.splitlines() if line.strip().startswith("FAIL")]
    assert len(failing) == 2 and any("two instances independent" in line for line in failing)


def test_a_behaviour_failure_exits_0_by_default_and_1_with_strict(fmus, capsys):
    """Results that depend on the communication step break no rule of the standard: reported
    (fail:behaviour) but exit 0; --strict counts it (FAIL:behaviour, exit 1)."""
    assert main(["check", str(fmus["StepDependent"]), "--quick"]) == 0
    out = capsys.readouterr().out
    (line,) = [line for line in out.splitlines() if "communication-step independence" in line]
    assert line.split()[0] == "fail:behaviour" and "exit 0" in out
    assert main(["check", str(fmus["StepDependent"]), "--quick", "--strict"]) == 1
    out = capsys.readouterr().out
    (line,) = [line for line in out.splitlines() if "communication-step independence" in line]
    assert line.split()[0] == "FAIL:behaviour" and "quick strict check" in out and "exit 1" in out
    assert not any(line.strip().startswith("FAIL ") for line in out.splitlines())  # nothing required


def test_strict_changes_nothing_for_an_fmu_without_behaviour_failures(fmus, capsys):
    assert main(["check", str(fmus["Conformant"]), "--quick", "--strict"]) == 0
    assert main(["check", str(fmus["LeaksState"]), "--quick", "--strict"]) == 1
    assert "exit 1" in capsys.readouterr().out


def test_an_fmu_that_cannot_be_loaded_exits_2_after_the_others_are_checked(fmus, tmp_path, capsys):
    bad = tmp_path / "Broken.fmu"
    bad.write_bytes(b"PK not really")
    code = main(["check", str(fmus["Conformant"]), str(bad), "--quick"])
    captured = capsys.readouterr()
    assert code == 2
    assert "exit 0" in captured.out and f"error: {bad}: cannot read the modelDescription" in captured.err


def test_a_missing_fmu_and_a_bad_recipe_are_bad_input_naming_them(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nowhere.fmu")]) == 2
    assert "nowhere.fmu: no such FMU file" in capsys.readouterr().err
    assert main(["check", str(tmp_path / "x.fmu"), "--recipe", "stepComplete:a=1"]) == 2
    assert "--recipe 'stepComplete:a=1'" in capsys.readouterr().err
