"""Fixtures of the C-host tests: the C programs compiled with gcc, the FMUs extracted, and
"another machine": a mount namespace (unshare -m, as root) in which the checkout, the
build's virtual environment, every other worktree under /work and the build's Python
installation (/root/.pyenv) are empty folders, with no environment variable but PATH."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import fmpy
import pytest

HERE = Path(__file__).resolve().parent


def compile_c(source: Path, out: Path) -> Path:
    subprocess.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(out), str(source), "-ldl"],
                   check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="session")
def c_programs(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.fail("gcc is needed for the C hosts (tools/setup.sh installs it)")
    folder = tmp_path_factory.mktemp("cprograms")
    return {name: compile_c(HERE / f"{name}.c", folder / name) for name in ("master", "conformance")}


@pytest.fixture(scope="session")
def extracted(built_fmus, tmp_path_factory):
    """{name: (folder, modelIdentifier, guid)} of each FMU extracted once."""
    folder = tmp_path_factory.mktemp("extracted")
    out = {}
    for name, fmu in built_fmus.items():
        md = fmpy.read_model_description(str(fmu))
        target = folder / name
        fmpy.extract(str(fmu), str(target))
        out[name] = (target, md.coSimulation.modelIdentifier, md.guid)
    return out
