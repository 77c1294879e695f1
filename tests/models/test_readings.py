"""The listing reading's options (docs/paper-choices.md): servo output held after the
steering gear, continuous PID, Ki placement, integral separation."""
import math

import numpy as np
import pytest

from components.models.autopilot import NfadAutopilot
from components.models.errors import ParameterError
from components.models.ship import ShipPlant
from components.models.steering_gear import rudder_after

DEG = math.pi / 180.0


def held_ship(interval=8.0, order=20 * DEG):
    ship = ShipPlant()
    ship.rudder_hold_interval = interval
    ship.rudder_order = order
    ship.initialize(0.0)
    return ship


def test_held_rudder_is_constant_between_samples_and_equals_the_servo_output_at_each_sample():
    ship = held_ship()
    h = 0.1
    times, rudder, servo = [0.0], [ship.rudder_angle], [ship.servo_angle]
    for k in range(400):  # 40 s: samples at 0, 8, ..., 40
        if k == 150:
            ship.rudder_order = -10 * DEG  # a new order between two samples
        ship.advance(k * h, h)
        times.append((k + 1) * h)
        rudder.append(ship.rudder_angle)
        servo.append(ship.servo_angle)
    times, rudder, servo = map(np.array, (times, rudder, servo))
    at_sample = np.isclose(times / 8.0, np.round(times / 8.0), atol=1e-9)
    for a in range(len(times) - 1):
        if not at_sample[a + 1]:
            assert rudder[a + 1] == rudder[a], times[a + 1]  # constant between samples
    assert np.array_equal(rudder[at_sample], servo[at_sample])  # equals the gear output there
    assert len(set(rudder[at_sample].tolist())) >= 5  # the check is not vacuous
    assert np.any(servo != rudder)  # the gear moves while the ship sees the held value
    assert ship.rudder_hold_samples == 6  # t = 0, 8, 16, 24, 32, 40
    # the gear's own output is the exact servo solution of the held order
    assert servo[80] == pytest.approx(rudder_after(0.0, 20 * DEG, 8.0, 5 * DEG, 1.0), abs=1e-15)


def test_held_rudder_drives_the_yaw_dynamics():
    """With the hold the ship sees 0 for the first 8 s (the t0 sample), so it does not turn."""
    held, free = held_ship(), held_ship(interval=0.0)
    for k in range(79):
        held.advance(k * 0.1, 0.1)
        free.advance(k * 0.1, 0.1)
    assert held.yaw_rate == 0.0 and held.rudder_angle == 0.0
    assert free.yaw_rate > 1e-4 and free.rudder_angle == free.servo_angle > 0.0


def test_held_rudder_does_not_depend_on_how_the_host_splits_the_steps():
    """A sample inside a host step is taken at its exact time (the step is split there)."""
    finals = []
    for h in (0.1, 0.7, 3.0, 13.0):
        ship = held_ship()
        t = 0.0
        steps = [h] * int(104.0 // h)
        rest = 104.0 - sum(steps)
        if rest > 1e-9:
            steps.append(rest)
        for s in steps:
            ship.advance(t, s)
            t += s
        finals.append((ship.heading, ship.rudder_angle, ship.rudder_hold_samples))
    for f in finals[1:]:
        assert f[0] == pytest.approx(finals[0][0], rel=1e-9)
        assert f[1] == pytest.approx(finals[0][1], rel=1e-12)
        assert f[2] == finals[0][2] == 14  # 0, 8, ..., 104


def test_held_rudder_survives_get_and_set_state():
    a = held_ship()
    for k in range(55):
        a.advance(k * 0.1, 0.1)
    state = a.get_state()
    b = held_ship()
    b.set_state(state)
    for k in range(55, 300):
        a.advance(k * 0.1, 0.1)
        b.advance(k * 0.1, 0.1)
    assert (b.heading, b.rudder_angle, b.rudder_hold_samples) == (a.heading, a.rudder_angle, a.rudder_hold_samples)


def test_negative_hold_interval_is_refused_naming_it():
    ship = ShipPlant()
    ship.rudder_hold_interval = -1.0
    with pytest.raises(ParameterError, match="rudder_hold_interval"):
        ship.validate()


def test_continuous_pid_changes_the_order_every_host_step_with_the_yaw_rate_derivative():
    ap = NfadAutopilot(mode="nfad", steering_step=0.0, derivative_source="yaw_rate")
    ap.heading_setpoint = 50 * DEG
    ap.initialize(0.0)
    orders = [ap.rudder_order]
    for k in range(50):
        ap.heading_measured = 0.2 * DEG * k  # the ship turning at 2 deg/s
        ap.yaw_rate = 2 * DEG
        ap.advance(k * 0.1, 0.1)
        orders.append(ap.rudder_order)
    assert all(b != a for a, b in zip(orders, orders[1:]))
    assert ap.steering_operations == 51
    # the derivative term is Kd * g'(e) * (-r): a faster turn lowers the order at once
    fast = NfadAutopilot(mode="pid", steering_step=0.0, derivative_source="yaw_rate")
    slow = NfadAutopilot(mode="pid", steering_step=0.0, derivative_source="yaw_rate")
    for ap_, r in ((fast, 1 * DEG), (slow, 0.0)):
        ap_.heading_setpoint = 10 * DEG
        ap_.initialize(0.0)
        ap_.yaw_rate = r
        ap_.advance(0.0, 0.1)
    assert slow.pid_output - fast.pid_output == pytest.approx(slow.kd * 1 * DEG, rel=1e-12)


def test_ki_outside_the_integral_rescales_what_was_integrated_when_ki_changes():
    runs = {}
    for placement in ("inside", "outside"):
        ap = NfadAutopilot(mode="pid", ki_placement=placement, kp=0.0, kd=0.0, ki=0.01)
        ap.heading_setpoint = 0.1
        ap.initialize(0.0)
        ap.advance(0.0, 8.0)
        ap.advance(8.0, 8.0)  # integral = ki * 0.1 * 16 either way
        assert ap.pid_output == pytest.approx(0.01 * 0.1 * 16.0)
        ap.ki = 0.03  # the scheduler (or the user) triples Ki at t = 24
        ap.advance(16.0, 8.0)
        ap.advance(24.0, 8.0)
        runs[placement] = ap.pid_output
    # inside: integral of Ki e dt, the new Ki only weighs what is integrated from t = 24 on
    assert runs["inside"] == pytest.approx(0.01 * 0.1 * 24.0 + 0.03 * 0.1 * 8.0)
    assert runs["outside"] == pytest.approx(0.03 * 0.1 * 32.0)  # Ki * integral of e dt


def test_integral_separation_integrates_only_inside_the_band():
    ap = NfadAutopilot(mode="pid", anti_windup="integral_separation", integral_band=5 * DEG,
                       kp=0.0, kd=0.0, ki=0.01)
    ap.heading_setpoint = 20 * DEG  # outside the band: no integral
    ap.initialize(0.0)
    for k in range(5):
        ap.advance(8.0 * k, 8.0)
    assert ap.pid_output == 0.0
    ap.heading_setpoint = 3 * DEG  # inside: integrates again (from the next instant on)
    ap.advance(40.0, 8.0)
    ap.advance(48.0, 8.0)
    assert ap.pid_output == pytest.approx(0.01 * 3 * DEG * 8.0)
    plain = NfadAutopilot(mode="pid", kp=0.0, kd=0.0, ki=0.01)
    plain.heading_setpoint = 20 * DEG
    plain.initialize(0.0)
    plain.advance(0.0, 8.0)
    assert plain.pid_output > 0.0  # without separation it does integrate


@pytest.mark.parametrize("name, value", [("ki_placement", "between"), ("anti_windup", "clamp"),
                                         ("integral_band", 0.0), ("integral_band", float("inf"))])
def test_bad_new_autopilot_options_are_refused_naming_them(name, value):
    with pytest.raises(ParameterError, match=name):
        NfadAutopilot(**{name: value}).validate()


def test_listing_wiring_lowers_calm_water_J_to_the_independent_implementation():
    """Issue 12's independent loop wired as the listing: 6 s 4041, 8 s 3212 (calm water);
    ours as the text reads it: 4953 / 4007. Models only, Jacobi exchange at 0.1 s."""
    def calm_J(ts, listing):
        ship, ap = ShipPlant(), NfadAutopilot()
        if listing:
            ship.rudder_hold_interval, ap.steering_step, ap.derivative_source = ts, 0.0, "yaw_rate"
        else:
            ap.steering_step = ts
        ap.heading_setpoint = 50 * DEG
        ship.initialize(0.0)
        ap.initialize(0.0)
        samples = [ship.rudder_angle if listing else ap.rudder_order]
        every = round(ts / 0.1)
        for k in range(10000):
            ship.rudder_order = ap.rudder_order
            ap.heading_measured, ap.yaw_rate = ship.heading_measured, ship.yaw_rate
            ship.advance(k * 0.1, 0.1)
            ap.advance(k * 0.1, 0.1)
            if (k + 1) % every == 0:
                samples.append(ship.rudder_angle if listing else ap.rudder_order)
        return sum((d / DEG) ** 2 for d in samples)
    assert calm_J(6.0, False) == pytest.approx(4953, rel=2e-3)
    assert calm_J(8.0, False) == pytest.approx(4007, rel=2e-3)
    assert calm_J(6.0, True) == pytest.approx(4041, rel=5e-3)
    assert calm_J(8.0, True) == pytest.approx(3212, rel=5e-3)
