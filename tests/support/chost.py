"""The one-FMU C host of tests/chost (host.c): build it, run an FMU in it."""
import math
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import fmpy
import pytest

HERE = Path(__file__).resolve().parents[1] / "chost"  # host.c
DEG = math.pi / 180.0


def libpython() -> Path:
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    return Path(sysconfig.get_config_var("LIBDIR")) / name


def build_host(folder: Path) -> Path:
    """Compile tests/chost/host.c (the one-FMU C host) into folder; its path."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed for the C host")
    if not libpython().exists():
        pytest.skip(f"this Python has no shared libpython ({libpython()})")
    out = folder / "host"
    subprocess.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(out), str(HERE / "host.c"), "-ldl"],
                   check=True, capture_output=True, text=True)
    return out


def c_host_env():
    import numpy
    site = str(Path(numpy.__file__).resolve().parents[1])  # the site-packages with our requirements
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.update(NFAD_FMU_LIBPYTHON=str(libpython()), PYTHONHOME=sys.base_prefix, PYTHONPATH=site)
    return env


def run_host(host, fmu, tmp_path, vr_in, value, vr_out, steps=100, h=0.1, env=None):
    md = fmpy.read_model_description(str(fmu))
    directory = tmp_path / md.coSimulation.modelIdentifier
    fmpy.extract(str(fmu), str(directory))
    run = subprocess.run([str(host), str(directory), md.coSimulation.modelIdentifier, md.guid,
                          str(vr_in), repr(value), str(vr_out), str(steps), repr(h)],
                         capture_output=True, text=True, timeout=120, env=env or c_host_env())
    return run


def vr(fmu, name):
    return next(v.valueReference for v in fmpy.read_model_description(str(fmu)).modelVariables
                if v.name == name)
