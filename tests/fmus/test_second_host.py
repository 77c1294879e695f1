"""Each FMU run alone in a second, independent FMI host (ecos, C++, through ecospy)
and in fmpy: the same FMU at the same step must give the same signals."""
from __future__ import annotations

import math

import pytest

from tests.fmus.host import Instance

ecospy = pytest.importorskip("ecospy", reason="ecospy needs Debian's libtbb12 (tools/setup.sh)")

DEG = math.pi / 180.0
STEP = 0.1
STEPS = 600  # 60 s

CASES = {
    "ShipPlant": dict(start={"rudder_order": 20 * DEG, "disturbance_rudder": 1 * DEG},
                      strings={"nonlinear_term": "listing"},
                      outputs=["heading", "yaw_rate", "rudder_angle", "position_north", "position_east"]),
    "Disturbances": dict(start={"heading": 50 * DEG}, strings={"wave_model": "filter"},
                         outputs=["disturbance_rudder", "heading_disturbance", "wind_rudder"]),
    "NfadAutopilot": dict(start={"heading_setpoint": 50 * DEG, "heading_measured": 10 * DEG,
                                 "steering_step": 6.0},
                          strings={"mode": "nfad"}, outputs=["rudder_order", "energy_J"]),
}


def run_fmpy(path, case):
    fmu = Instance(path, "fmpy_run")
    try:
        fmu.initialize({**case["strings"], **case["start"]})
        trace = [fmu.get_many(case["outputs"])]
        for k in range(STEPS):
            fmu.slave.doStep(k * STEP, STEP)
            trace.append(fmu.get_many(case["outputs"]))
        return trace
    finally:
        fmu.close()


def run_ecos(path, name, case):
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("unit", path, STEP)
    parameters = {f"unit::{k}": v for k, v in {**case["strings"], **case["start"]}.items()}
    structure.add_parameter_set("start", parameters)
    sim = ecospy.EcosSimulation(structure=structure, step_size=STEP)
    try:
        sim.init(parameter_set="start")
        trace = [[sim.get_real(f"unit::{o}") for o in case["outputs"]]]
        for _ in range(STEPS):
            sim.step()
            trace.append([sim.get_real(f"unit::{o}") for o in case["outputs"]])
        return trace
    finally:
        sim.terminate()
        sim.free()


@pytest.mark.parametrize("name", list(CASES))
def test_ecos_and_fmpy_agree(built_fmus, name):
    case = CASES[name]
    ours = run_fmpy(built_fmus[name], case)
    theirs = run_ecos(built_fmus[name], name, case)
    assert len(ours) == len(theirs)
    worst = max(abs(a - b) for ra, rb in zip(ours, theirs) for a, b in zip(ra, rb))
    # the same deterministic FMU at the same step: identical up to rounding
    assert worst <= 1e-12, f"{name}: largest ecos-fmpy difference {worst:.3g}"
    moving = [max(abs(r[i] - ours[0][i]) for r in ours) for i in range(len(case["outputs"]))]
    assert max(moving) > 0, f"{name}: nothing happened in 60 s; the comparison proves nothing"
