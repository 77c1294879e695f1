"""``nfad export-container --builder fmpy|fmutool --fmi 2|3``: which container it writes,
what it refuses (exit 2, one message naming the thing), and that the parser stays light."""
from __future__ import annotations

import subprocess
import sys

from fmpy import read_model_description

from cosim.cli import export as export_commands
from cosim.interop import container, fmucontainer
from tests.support import REPO


def nfad(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


def test_the_builders_and_fmi_versions_the_parser_repeats_are_the_librarys():
    assert export_commands.BUILDERS == container.BUILDERS
    assert export_commands.FMI_VERSIONS == fmucontainer.FMI_VERSIONS


def test_fmi_3_is_built_by_fmutool_and_the_default_is_still_fmpys_fmi_2(fmus, tmp_path):
    three = tmp_path / "cc3.fmu"
    proc = nfad("export-container", "course_change", "--fmus", fmus, "--fmi", "3", "--out", three)
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {three} (FMI 3.0, fmu-manipulation-toolbox)" in proc.stdout
    assert "not exported: metrics" in proc.stdout
    md = read_model_description(str(three))
    assert md.fmiVersion == "3.0" and md.generationTool == "FMUContainer-2.0"
    signals = container.run_in_fmpy(three, stop_time=2.0, outputs=["ship.heading"])
    assert len(signals["time"]) == 21 and signals["ship.heading"][-1] > 0.0
    default = tmp_path / "default.fmu"
    proc = nfad("export-container", "course_change", "--fmus", fmus, "--out", default)
    assert proc.returncode == 0, proc.stderr
    md = read_model_description(str(default))
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "container_fmu"  # fmpy's, unchanged
    two = tmp_path / "cc2.fmu"
    proc = nfad("export-container", "course_change", "--fmus", fmus, "--builder", "fmutool", "--out", two,
                "--output", "psi=ship.heading")
    assert proc.returncode == 0, proc.stderr
    md = read_model_description(str(two))
    assert md.fmiVersion == "2.0" and [v.name for v in md.modelVariables if v.causality == "output"] == ["psi"]


def test_what_the_command_cannot_do_exits_2_with_one_message_and_writes_nothing(fmus, tmp_path):
    out = tmp_path / "x.fmu"
    cases = [
        (["course_change", "--builder", "fmpy", "--fmi", "3"], "fmpy's container_fmu writes FMI 2.0 containers only"),
        (["course_change", "--builder", "fmutool", "--exchange", "file"], "--exchange file: is an option of fmpy's"),
        (["swap", "--variant", "C ship", "--fmi", "3"], "connections[0] (autopilot.rudder_order -> "
                                                        "ship.delta_cmd_deg): converts rad to deg"),
        (["swap_summed", "--variant", "the master adds the noise", "--builder", "fmutool"], "a signal block"),
        (["course_change", "--fmi", "3", "--input", "ship.rudder_order"], "is fed by a connection"),
    ]
    for args, message in cases:
        proc = nfad("export-container", *args, "--fmus", fmus, "--out", out)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert message in proc.stderr and proc.stderr.count("error:") == 1, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert not out.exists()
    proc = nfad("export-container", "course_change", "--fmi", "4", "--fmus", fmus)
    assert proc.returncode == 2 and "invalid choice: 4" in proc.stderr


def test_the_help_of_export_container_names_both_builders_without_importing_them():
    code = ("import sys; from cosim.cli.main import parser; parser().parse_args(['list']); "
            "print(sorted(m for m in ('fmu_manipulation_toolbox', 'fmpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
    proc = nfad("export-container", "--help")
    assert proc.returncode == 0
    assert "--builder {fmpy,fmutool}" in proc.stdout and "--fmi {2,3}" in proc.stdout
