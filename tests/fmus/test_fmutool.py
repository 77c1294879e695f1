"""fmu-manipulation-toolbox's ``fmutool -check`` (an independent FMI 2.0 compliance check:
schema conformity and the semantic rules of FMI 2.0 section 2.2) on every FMU we build:
ours and the third-party C FMUs."""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.thirdparty.build import SOURCES, build_c_fmu

FMUTOOL = shutil.which("fmutool", path=str(Path(sys.executable).parent)) or shutil.which("fmutool")


def check(fmu) -> tuple[int, str]:
    assert FMUTOOL, "fmutool not found: install the test extras (fmu-manipulation-toolbox)"
    proc = subprocess.run([FMUTOOL, "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def thirdparty_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("thirdparty_fmutool")
    return {path.stem: path for path in (build_c_fmu(src, out) for src in SOURCES)}


@pytest.mark.parametrize("name", ["ShipPlant", "Disturbances", "NfadAutopilot"])
def test_fmutool_finds_each_of_our_fmus_compliant_with_fmi_2_0(built_fmus, name):
    rc, out = check(built_fmus[name])
    assert rc == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out and "No semantic error" in out, out
    assert "ERROR" not in out and "WARNING" not in out, out


def test_fmutool_finds_the_third_party_c_fmus_compliant_with_fmi_2_0(thirdparty_fmus):
    for path in thirdparty_fmus.values():
        rc, out = check(path)
        assert rc == 0 and "compliant with FMI-2.0" in out and "ERROR" not in out, out


def test_fmutool_reports_a_variable_with_an_impossible_variability(thirdparty_fmus, tmp_path):
    """The check above can fail: a copy whose first output has variability 'banana'."""
    source = next(iter(thirdparty_fmus.values()))
    broken = tmp_path / source.name
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                at = text.index('causality="output"')
                end = text.index(">", at)
                head = text[at:end]
                start = head.index('variability="')
                stop = head.index('"', start + len('variability="'))
                text = text[:at] + head[:start] + 'variability="banana' + head[stop:] + text[end:]
                data = text.encode()
            zout.writestr(item, data)
    rc, out = check(broken)
    assert rc != 0 and "banana" in out and "does not validate" in out, out
