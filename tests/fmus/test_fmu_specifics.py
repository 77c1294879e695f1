"""Behaviour specific to one FMU, seen through fmpy."""
import math

import fmpy
import pytest

from tests.fmus.host import Instance, capture_logs, messages, restore_logs

DEG = math.pi / 180.0
WARNING = 1


@pytest.fixture(scope="module", autouse=True)
def logs():
    capture_logs()
    yield
    restore_logs()


def test_output_dependencies_declare_the_direct_feedthrough(built_fmus):
    md = fmpy.read_model_description(str(built_fmus["ShipPlant"]))
    deps = {o.variable.name: sorted(d.name for d in (o.dependencies or [])) for o in md.outputs}
    assert deps["heading_measured"] == ["heading_disturbance"]
    assert deps["rudder_rate"] == ["rudder_order"]
    assert deps["heading"] == [] and deps["yaw_rate"] == [] and deps["rudder_angle"] == []
    for name in ("Disturbances", "NfadAutopilot"):  # no feedthrough: no algebraic loop
        md = fmpy.read_model_description(str(built_fmus[name]))
        assert all(o.dependencies == [] for o in md.outputs), name


def test_heading_measured_follows_the_wave_input_without_a_step(built_fmus):
    ship = Instance(built_fmus["ShipPlant"], "feedthrough")
    try:
        ship.initialize({"initial_heading": 0.2})
        ship.set("heading_disturbance", 0.05)
        assert ship.get("heading_measured") == pytest.approx(0.25)
    finally:
        ship.close()


@pytest.mark.parametrize("term,expected_K,expected_T", [
    ("listing", 0.08 / (2 - 0.08 * 0.98), 39.09 / (2 - 0.08 * 0.98)),
    ("linear", 0.08, 39.09),
    ("text", 1 / 0.98, 39.09 / (0.08 * 0.98))])
def test_linearised_K_and_T_are_reported(built_fmus, term, expected_K, expected_T):
    ship = Instance(built_fmus["ShipPlant"], f"lin_{term}")
    try:
        ship.initialize({"nonlinear_term": term})
        assert ship.get("nomoto_K") == pytest.approx(0.08)
        assert ship.get("linearised_K") == pytest.approx(expected_K)
        assert ship.get("linearised_T") == pytest.approx(expected_T)
        texts = [m[2] for m in messages(ship.name, WARNING)]
        assert any("eq. 39" in t for t in texts) == (term == "text")
        ship.set("K", 0.1)  # K is tunable: what is in use follows it
        assert ship.get("nomoto_K") == pytest.approx(0.1)
    finally:
        ship.close()


def test_clarke_mode_reports_K_and_T_from_the_particulars(built_fmus):
    ship = Instance(built_fmus["ShipPlant"], "clarke")
    try:
        ship.initialize({"kt_source": "clarke", "ship_preset": "yupeng_full_load", "nonlinear_term": "linear"})
        assert ship.get("nomoto_T") == pytest.approx(39.09, abs=0.01)
        assert ship.get("nomoto_K") == pytest.approx(0.0773, abs=1e-4)
    finally:
        ship.close()


def test_a_step_longer_than_the_noise_sample_time_is_warned_once(built_fmus):
    dist = Instance(built_fmus["Disturbances"], "long_step")
    try:
        dist.initialize()
        for k in range(3):
            dist.slave.doStep(k * 1.0, 1.0)
        warnings = [m[2] for m in messages("long_step", WARNING)]
        assert len(warnings) == 1 and "longer than the noise sample time 0.5 s" in warnings[0]
    finally:
        dist.close()
    quiet = Instance(built_fmus["Disturbances"], "short_step")
    try:
        quiet.initialize()
        for k in range(10):
            quiet.slave.doStep(k * 0.5, 0.5)
        assert messages("short_step", WARNING) == []
    finally:
        quiet.close()
