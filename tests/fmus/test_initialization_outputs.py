"""FMI 2.0 (InitialUnknowns, initial = calculated): outputs read in initialization mode
are computed from the parameters and inputs set so far, and again after a set; the
values at exit equal what a fresh initialization gives."""
import math

import pytest

from .host import Instance


@pytest.fixture
def autopilot(built_fmus):
    fmu = Instance(built_fmus["NfadAutopilot"], "autopilot")
    yield fmu
    fmu.close()


def test_outputs_are_computed_in_initialization_mode_and_follow_sets(autopilot, built_fmus):
    autopilot.slave.setupExperiment(startTime=0.0)
    autopilot.slave.enterInitializationMode()
    autopilot.set("heading_setpoint", math.radians(50.0))
    first = autopilot.get("rudder_order")
    assert first > math.radians(1.0)  # the first order, not the start value 0
    autopilot.set("heading_setpoint", math.radians(-50.0))
    again = autopilot.get("rudder_order")
    assert again == pytest.approx(-first, rel=1e-12)  # recomputed after the set
    autopilot.slave.exitInitializationMode()
    assert autopilot.get("rudder_order") == again
    fresh = Instance(built_fmus["NfadAutopilot"], "fresh")
    try:
        fresh.initialize({"heading_setpoint": math.radians(-50.0)})
        assert fresh.get("rudder_order") == again
        for k in range(20):  # and stepping on is the same as for a fresh instance
            autopilot.slave.doStep(k * 0.1, 0.1)
            fresh.slave.doStep(k * 0.1, 0.1)
        assert autopilot.get("rudder_order") == fresh.get("rudder_order")
        assert autopilot.get("energy_J") == fresh.get("energy_J")
    finally:
        fresh.close()


def test_a_feedthrough_output_follows_its_input_in_initialization_mode(built_fmus):
    ship = Instance(built_fmus["ShipPlant"], "ship")
    try:
        ship.slave.setupExperiment(startTime=0.0)
        ship.slave.enterInitializationMode()
        ship.set("heading_disturbance", 0.01)
        assert ship.get("heading_measured") == pytest.approx(0.01)  # heading 0 + disturbance
    finally:
        ship.close()
