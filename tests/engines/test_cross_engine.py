"""The course_change loop run by our master and by ecos (a C++ engine, through ecospy)
with the same FMUs and connections: signal by signal they must agree.

Measured over 3000 s: heading 5.4e-12 rad, rudder order 6.9e-11 rad. (Before the FMUs'
clock tolerances were widened to 1e-6 of a sample time, ecos' accumulated time, t += h,
made a gust sample and some steering instants fall one step apart: 1.9e-5 rad.)
"""
import math

import numpy as np
import pytest

from cosim.core import scenario, simulation
from cosim.core.recorder import read_csv
from tests.support import REPO
from tests.support.interop import step_ecos

ecospy = pytest.importorskip("ecospy")
STOP, H = 1000.0, 0.1
SIGNALS = {"ship.heading": 1e-9, "autopilot.rudder_order": 1e-8, "disturbances.disturbance_rudder": 1e-12}


def test_our_master_and_ecos_agree_on_course_change(fmus, tmp_path):
    sc = scenario.load(REPO / "scenarios" / "course_change.toml")
    sim = simulation.run(sc.model_copy(update={"stop_time": STOP}), fmus=fmus, out=tmp_path)
    ours = read_csv(sim.result_csv)

    structure = ecospy.EcosSimulationStructure()
    for name, fmu in (("disturbances", "Disturbances"), ("ship", "ShipPlant"), ("autopilot", "NfadAutopilot")):
        structure.add_model(name, fmus / f"{fmu}.fmu", H)
    for c in sc.connections:
        structure.make_real_connection(c.source.replace(".", "::"), c.target.replace(".", "::"))
    structure.add_parameter_set("p", {"autopilot::steering_step": 8.0, "autopilot::mode": "nfad",
                                      "autopilot::heading_setpoint": math.radians(50.0)})
    theirs = step_ecos(ecospy.EcosSimulation(structure=structure, step_size=H), list(SIGNALS), STOP, H, "p")
    for i, (name, tolerance) in enumerate(SIGNALS.items()):
        deviation = np.max(np.abs(theirs[:, i] - ours[name]))
        print(f"{name}: largest ecos - cosim deviation {deviation:.3g}")
        assert deviation <= tolerance, (name, deviation)
    assert np.ptp(ours["ship.heading"]) > 0.8  # the course change happened
