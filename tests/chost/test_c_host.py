"""Our FMUs loaded by a plain C host (dlopen, no Python in the process) with the override
variables (NFAD_FMU_LIBPYTHON, PYTHONHOME, PYTHONPATH: they come first in the shim's
search order), and with none (the shim finds Python itself). docs/fmus.md: 'Loading from
a C host'. The three FMUs together, "another machine" and the C-level conformance
checks are in test_c_master.py and test_conformance.py."""
import math
import os

import fmpy
import pytest

from tests.support.chost import DEG, build_host, c_host_env, libpython, run_host, vr  # noqa: F401


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    return build_host(tmp_path_factory.mktemp("chost"))


def test_ship_plant_in_a_c_host_matches_fmpy(host, built_fmus, tmp_path):
    fmu = built_fmus["ShipPlant"]
    run = run_host(host, fmu, tmp_path, vr(fmu, "rudder_order"), 20 * DEG, vr(fmu, "heading"))
    assert run.returncode == 0, run.stderr
    lines = run.stdout.split("\n")
    values = [tuple(map(float, line.split())) for line in lines if line and not line.startswith("status")]
    assert len(values) == 100 and values[-1][0] == pytest.approx(10.0)
    reference = fmpy.simulate_fmu(str(fmu), stop_time=10.0, output_interval=0.1,
                                  start_values={"rudder_order": 20 * DEG}, output=["heading"])
    assert values[-1][1] == pytest.approx(float(reference["heading"][-1]), abs=1e-12)
    assert values[-1][1] > 0.0
    # the refused non-finite input came back as fmi2Error (3), with the message logged
    assert "status_of_bad_input 3" in run.stdout
    assert "refused rudder_order" in run.stderr


@pytest.mark.parametrize("name,inp,out", [("Disturbances", "heading", "disturbance_rudder"),
                                          ("NfadAutopilot", "heading_setpoint", "rudder_order")])
def test_every_fmu_steps_in_a_c_host(host, built_fmus, tmp_path, name, inp, out):
    fmu = built_fmus[name]
    run = run_host(host, fmu, tmp_path, vr(fmu, inp), 50 * DEG, vr(fmu, out), steps=50)
    assert run.returncode == 0, run.stderr
    values = [float(line.split()[1]) for line in run.stdout.split("\n") if line and not line.startswith("status")]
    assert len(values) == 50 and all(math.isfinite(v) for v in values)


def test_without_any_variable_the_fmu_finds_python_itself(host, built_fmus, tmp_path):
    env = {"PATH": os.environ["PATH"]}  # no NFAD_FMU_LIBPYTHON, PYTHONHOME, PYTHONPATH
    fmu = built_fmus["ShipPlant"]
    run = run_host(host, fmu, tmp_path, vr(fmu, "rudder_order"), 20 * DEG, vr(fmu, "heading"), env=env)
    assert run.returncode == 0, run.stderr
    assert "status_of_bad_input 3" in run.stdout
