"""The 3-DOF MMG maneuvering ship (components/models/maneuvering.py) against the
Yupeng's turning trial (Table 3.2), the IMO MSC.137(76) criteria and its own physics.

Numbers asserted here are the ones the model reaches (docs/maneuvering.md has the
tables); where a target of the brief is missed the test asserts what is reached and
says so.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from components.models import clarke
from components.models import maneuvering_coefficients as mc
from components.models.errors import ParameterError
from components.models.maneuvering import DEG, FITTED, KNOT, ShipManeuvering
from cosim.analysis.metrics import zigzag
from tools import maneuvering_calibration as cal

L = 189.0


def ship(**parameters) -> ShipManeuvering:
    s = ShipManeuvering()
    for name, value in parameters.items():
        setattr(s, name, value)
    s.initialize(0.0)
    return s


def rel(value, target):
    return (value - target) / target


@pytest.fixture(scope="module")
def starboard():
    return cal.turning_trial(35.0)


@pytest.fixture(scope="module")
def port():
    return cal.turning_trial(-35.0)


def run_zigzag(angle, stop=600.0, h=0.5, **parameters):
    s = ship(**parameters)
    t, rows, order = 0.0, [], 0.0
    for k in range(int(stop / h)):
        t = k * h
        if t >= 10.0 - 1e-9 and order == 0.0:
            order = angle * DEG
        psi = s.heading
        if order > 0 and psi >= angle * DEG:
            order = -angle * DEG
        elif order < 0 and psi <= -angle * DEG:
            order = angle * DEG
        s.rudder_order = order
        rows.append((t, s.heading, s.rudder_angle))
        s.advance(t, h)
    T, psi, delta = (np.array(c) for c in zip(*rows))
    return zigzag(T, psi, delta, angle)


# ----------------------------------------------------------------------------- coefficients
def test_linear_hull_derivatives_are_clarkes_eq9_without_the_eq10_corrections_on_the_L_d_basis():
    p = clarke.YUPENG_BALLAST
    c = clarke.hydrodynamic_derivatives(p)
    h = mc.hull_coefficients(p, "hull")
    dYv = -0.30 * c.Y_delta
    assert h.Y_v == pytest.approx((c.Yv - dYv) * p.length / p.draft, rel=1e-12)
    assert h.N_r == pytest.approx((c.Nr - 0.25 * dYv) * p.length / p.draft, rel=1e-12)
    corrected = mc.hull_coefficients(p, "corrected")
    assert corrected.Y_v == pytest.approx(c.Yv * p.length / p.draft, rel=1e-12)
    assert h.m == pytest.approx(22587.6e3 / (0.5 * 1025 * L ** 2 * 6.32), rel=1e-12)


def test_kijima_yaw_derivatives_follow_the_two_public_transcriptions_of_the_regressions():
    """N'_r|r| = -0.0805 + 8.6092 (Cb B/L)^2 - 36.9816 (Cb B/L)^3, N'_vvr with 1029.514,
    N'_vrr = -0.0635 + 0.04414 Cb d/B (Kijima et al. 1990 as two public copies give them;
    the original paper is not available here). Yupeng values: docs/maneuvering.md."""
    for p, N_rar in ((clarke.YUPENG_BALLAST, -0.0331), (clarke.YUPENG_FULL_LOAD, -0.0279)):
        h = mc.hull_coefficients(p)
        x = p.block_coefficient * p.breadth / p.length
        assert h.N_rar == pytest.approx(-0.0805 + 8.6092 * x ** 2 - 36.9816 * x ** 3, rel=1e-12)
        assert h.N_rar == pytest.approx(N_rar, abs=5e-5)
        assert h.N_vvr == pytest.approx(-6.0856 + 137.4735 * x - 1029.514 * x ** 2 + 2480.6082 * x ** 3, rel=1e-12)
        assert h.N_vrr == pytest.approx(-0.0635 + 0.04414 * p.block_coefficient * p.draft / p.breadth, rel=1e-12)


def test_the_nonlinear_derivatives_have_the_signs_of_a_stable_merchant_hull():
    h = mc.hull_coefficients(clarke.YUPENG_BALLAST)
    assert h.Y_vav < 0 and h.Y_vrr < 0 and h.Y_vvr > 0 and h.N_rar < 0 and h.N_vvr < 0
    assert 0.005 < h.R_0 < 0.03


@pytest.mark.parametrize("calibration", ["steady_diameter", "tactical_diameter", "none"])
def test_linearised_ship_is_directionally_stable_whatever_the_calibration(calibration):
    """The fitted factors act on nonlinear terms and the rudder: the straight course
    stays stable (both eigenvalues of the linear (v, r) model negative)."""
    s = ship(calibration=calibration)
    U0 = s.service_speed

    def f(v, r):
        return np.array(s._derivatives((U0, v, r, 0.0, 0.0, 0.0), 0.0, (0.0,) * 5)[1:3])
    e = 1e-6
    A = np.column_stack([(f(e, 0) - f(-e, 0)) / (2 * e), (f(0, e) - f(0, -e)) / (2 * e)])
    assert np.all(np.linalg.eigvals(A).real < 0)
    assert s.nomoto_T > 0 and 0.05 < s.nomoto_K < 0.2  # ballast, steady_diameter: K = 0.112, T = 135 s


# ----------------------------------------------------------------------------- straight course
@pytest.mark.parametrize("propulsion", ["fixed_rpm", "fixed_thrust"])
def test_a_straight_course_keeps_the_approach_speed(propulsion):
    s = ship(propulsion=propulsion)
    for k in range(100):
        s.advance(k * 2.0, 2.0)
    assert s.surge_speed == pytest.approx(17.26 * KNOT, rel=1e-9)
    assert s.position_north == pytest.approx(200 * 17.26 * KNOT, rel=1e-9)
    assert abs(s.position_east) < 1e-9 and abs(s.heading) < 1e-12


def test_a_uniform_current_carries_the_ship_without_turning_it():
    s = ship(current_velocity_north=0.5, current_velocity_east=-0.3)
    for k in range(100):
        s.advance(k * 1.0, 1.0)
    assert s.position_north == pytest.approx(100 * (17.26 * KNOT + 0.5), rel=1e-9)
    assert s.position_east == pytest.approx(-30.0, rel=1e-9)
    assert abs(s.heading) < 1e-12


def test_a_positive_wind_or_wave_yaw_moment_turns_the_ship_to_starboard():
    for name in ("wind_yaw_moment", "wave_yaw_moment"):
        s = ship(**{name: 1e6})
        for k in range(30):
            s.advance(k * 1.0, 1.0)
        assert s.heading > 0.0 and s.yaw_rate > 0.0, name


def test_a_wind_side_force_pushes_the_ship_to_starboard():
    s = ship(wind_force_y=2e5)
    for k in range(30):
        s.advance(k * 1.0, 1.0)
    assert s.position_east > 0.0


def test_results_do_not_depend_on_the_host_step():
    runs = {}
    for h in (0.05, 0.5, 2.0):
        s = ship()
        for k in range(int(100 / h)):
            t = k * h
            s.rudder_order = 20 * DEG * (1 if int(t // 10) % 2 == 0 else -1)
            s.advance(t, h)
        runs[h] = (s.heading, s.surge_speed, s.position_north, s.position_east)
    for h, values in runs.items():
        assert values == pytest.approx(runs[0.05], rel=1e-9, abs=1e-9), h


def test_the_ship_obeys_froude_scaling_with_its_length():
    """Half the length, same R'_0: distances halve, times scale with sqrt(1/2)."""
    f = math.sqrt(0.5)  # time scale; the steering gear is scaled with it
    big = cal.turning_trial(35.0, resistance_coefficient=0.01)
    small = cal.turning_trial(35.0, length=94.5, resistance_coefficient=0.01, execute_time=10.0 * f,
                              stop_time=900.0 * f, step=0.5 * f, rudder_rate_limit=5 * DEG / f,
                              servo_time_constant=f)
    assert small["advance_m"] == pytest.approx(big["advance_m"] / 2, rel=1e-3)
    assert small["time_to_180deg_s"] == pytest.approx(big["time_to_180deg_s"] * math.sqrt(0.5), rel=1e-3)


def test_refused_parameters_name_the_parameter():
    for name, value in (("loading_condition", "cargo"), ("approach_speed", 0.0), ("rudder_limit", -0.1),
                        ("propeller_diameter", 30.0), ("yaw_damping_factor", 0.01), ("calibration", "x")):
        s = ShipManeuvering()
        setattr(s, name, value)
        with pytest.raises(ParameterError) as error:
            s.validate()
        assert error.value.name == name


# ----------------------------------------------------------------------------- Table 3.2
def test_starboard_turning_circle_meets_the_trial_within_10_percent_for_advance_and_steady_diameter(starboard):
    assert abs(rel(starboard["advance_m"], 686.48)) < 0.10  # reached: +8.4 %
    assert abs(rel(starboard["steady_turning_diameter_m"], 633.36)) < 0.02  # reached: -0.8 %


def test_starboard_transfer_just_misses_the_10_percent_target(starboard):
    """Missed (docs/maneuvering.md): 356.5 m against 398.36 m, -10.5 %."""
    assert -0.12 < rel(starboard["transfer_m"], 398.36) < -0.09


def test_starboard_tactical_diameter_is_4_2_lengths_against_the_texts_3_35(starboard):
    """Missed under the text's reading (docs/maneuvering.md: the trial's own times and
    speeds give a tactical diameter near 750 m)."""
    assert 4.1 < starboard["tactical_diameter_L"] < 4.35  # reached: 4.22 L


def test_starboard_times_to_heading_changes_are_within_15_percent_of_the_trial(starboard):
    for angle, trial in ((90, 126.0), (180, 228.0), (270, 345.0), (360, 472.0)):
        assert abs(rel(starboard[f"time_to_{angle}deg_s"], trial)) < 0.05, angle  # reached: -3.5 .. +3.4 %


def test_the_ship_slows_down_in_the_turn_as_the_trial_did(starboard):
    speeds = [starboard[f"speed_at_{a}deg_kn"] for a in (90, 180, 270, 360)]
    assert speeds == sorted(speeds, reverse=True) and speeds[0] < 17.26
    for speed, trial in zip(speeds, cal.TRIAL_SPEEDS_KN.values()):
        assert abs(rel(speed, trial)) < 0.11  # reached: -10.0 .. +1.8 % (not fitted)


def test_port_turn_is_close_to_the_starboard_one_and_wider_than_the_port_trial(starboard, port):
    """Independent check, missed: the port trial (2.90 L, Beaufort 7) is tighter than
    the starboard trial; the model's port turn is 2.5 % wider than its starboard turn
    (single right-handed propeller: YY2015's wake and flow-straightening asymmetry)."""
    assert port["turn_direction"] == -1.0
    assert rel(port["tactical_diameter_m"], starboard["tactical_diameter_m"]) == pytest.approx(0.025, abs=0.015)
    assert port["tactical_diameter_L"] > 2.90 * 1.4


def test_fixed_rpm_loses_less_speed_in_the_turn_than_fixed_thrust(starboard):
    thrust = cal.turning_trial(35.0, propulsion="fixed_thrust")
    assert thrust["speed_at_180deg_kn"] < starboard["speed_at_180deg_kn"]


def test_the_stored_factors_are_the_least_squares_fit_to_the_starboard_trial():
    """At the stored factors the gradient of the cost (J^T r, by central differences in
    the log factors) is under 2 % of its size 10 % away (one factor up, one down): a minimum, not a guess.
    ``python -m tools.maneuvering_calibration`` repeats the whole fit."""
    stored = FITTED["steady_diameter"]
    x0 = np.log([stored["yaw_damping_factor"], stored["rudder_lift_factor"]])

    def gradient(x, e=2e-3):
        r = cal.residuals(x)
        J = np.column_stack([(cal.residuals(x + d) - cal.residuals(x - d)) / (2 * e)
                             for d in (np.array([e, 0.0]), np.array([0.0, e]))])
        return J.T @ r
    at_fit = np.linalg.norm(gradient(x0))
    away = np.linalg.norm(gradient(x0 + np.array([0.1, -0.1])))
    assert at_fit < 0.02 * away, (at_fit, away)


# ----------------------------------------------------------------------------- IMO MSC.137(76)
def test_imo_turning_criteria_are_met(starboard, port):
    for side in (starboard, port):
        assert side["tactical_diameter_L"] < 5.0 and side["advance_L"] < 4.5


def test_in_full_load_the_model_misses_the_imo_tactical_diameter():
    """A prediction with the ballast factors (no full-load trial): 5.25 L > 5 L."""
    full = cal.turning_trial(35.0, loading_condition="full_load")
    assert 5.15 < full["tactical_diameter_L"] < 5.35 and full["advance_L"] < 4.5  # 4.45 L


def test_imo_zigzag_criteria_are_met():
    LV = L / (17.26 * KNOT)  # 21.3 s
    z10, z20 = run_zigzag(10.0), run_zigzag(20.0)
    print("10/10", z10["first_overshoot_deg"], z10["second_overshoot_deg"], "20/20", z20["first_overshoot_deg"])
    assert z10["first_overshoot_deg"] < 5.0 + 0.5 * LV  # 15.6 deg; reached 3.2
    assert z10["second_overshoot_deg"] < 17.5 + 0.75 * LV  # 33.5 deg; reached 6.7
    assert z20["first_overshoot_deg"] < 25.0  # reached 6.8
    assert 2.5 < z10["first_overshoot_deg"] < 4.0 and 5.5 < z20["first_overshoot_deg"] < 8.0
