"""The ship plant model against closed-form results (no FMI here)."""
import math

import numpy as np
import pytest

from components.models import clarke
from components.models.errors import ParameterError
from components.models.ship import ShipPlant
from components.models.ship_dynamics import nomoto_steady_yaw_rate, nomoto_yaw_acceleration, nomoto_yaw_acceleration_function
from components.models.steering_gear import rudder_after, rudder_rate

DEG = math.pi / 180.0


def run(plant, stop, h, t0=0.0, record=("heading", "yaw_rate", "rudder_angle")):
    plant.initialize(t0)
    n = round(stop / h)
    out = {name: [getattr(plant, name)] for name in record}
    for k in range(n):
        plant.advance(t0 + k * h, h)
        for name in record:
            out[name].append(getattr(plant, name))
    return {name: np.array(v) for name, v in out.items()}


def linear_plant(delta):
    plant = ShipPlant()
    plant.nonlinear_term = "linear"
    plant.rudder_order = delta
    plant.initial_rudder_angle = delta  # rudder already at the order: a true step input
    return plant


def test_linear_nomoto_step_response_matches_closed_form():
    delta, K, T = 10 * DEG, 0.08, 39.09
    res = run(linear_plant(delta), stop=300.0, h=0.1)
    t = np.arange(len(res["yaw_rate"])) * 0.1
    r_exact = K * delta * (1 - np.exp(-t / T))  # eq. 41 step response
    psi_exact = K * delta * (t - T * (1 - np.exp(-t / T)))
    assert np.max(np.abs(res["yaw_rate"] - r_exact)) < 1e-10
    assert np.max(np.abs(res["heading"] - psi_exact)) < 1e-8


def test_steady_turning_rate_is_K_delta_for_the_linear_model():
    delta = 5 * DEG
    res = run(linear_plant(delta), stop=600.0, h=1.0)
    assert res["yaw_rate"][-1] == pytest.approx(0.08 * delta, rel=1e-6)


@pytest.mark.parametrize("term", ["listing", "text"])
def test_nonlinear_steady_turning_rate(term):
    delta = 20 * DEG
    plant = ShipPlant()
    plant.nonlinear_term = term
    plant.rudder_order = delta
    plant.initial_rudder_angle = delta
    # the text reading settles with T / (K alpha) = 499 s, the listing's with T / 1.92 = 20 s
    res = run(plant, stop=12000.0 if term == "text" else 1000.0, h=5.0)
    expected = nomoto_steady_yaw_rate(delta, 0.08, 0.98, 4.1, term)
    assert res["yaw_rate"][-1] == pytest.approx(expected, rel=1e-6)
    # the listing reading: T r' = K delta - (2 - K alpha) r + K beta r^2 -> about K delta / 1.92
    if term == "listing":
        assert expected == pytest.approx(0.08 * delta / (2 - 0.08 * 0.98), rel=0.01)


def test_steering_gear_rate_limit_and_servo():
    # ideal rate limiter: 0 -> 35 deg at 5 deg/s takes 7 s
    assert rudder_after(0.0, 35 * DEG, 3.0, 5 * DEG, 0.0) == pytest.approx(15 * DEG)
    assert rudder_after(0.0, 35 * DEG, 7.0, 5 * DEG, 0.0) == pytest.approx(35 * DEG)
    assert rudder_after(0.0, 35 * DEG, 9.0, 5 * DEG, 0.0) == pytest.approx(35 * DEG)
    # listing's servo delta' = sat(dc - d, +-5 deg/s): compare with a fine Euler integration
    d, dt = 0.0, 1e-5
    for _ in range(int(10.0 / dt)):
        d += dt * max(-5 * DEG, min(5 * DEG, 35 * DEG - d))
    assert rudder_after(0.0, 35 * DEG, 10.0, 5 * DEG, 1.0) == pytest.approx(d, abs=1e-6)


def test_rudder_order_is_limited():
    plant = ShipPlant()
    plant.rudder_limit = 25 * DEG
    plant.rudder_order = 40 * DEG
    res = run(plant, stop=20.0, h=0.5)
    assert res["rudder_angle"].max() == pytest.approx(25 * DEG)
    assert np.max(np.diff(res["rudder_angle"])) <= 5 * DEG * 0.5 + 1e-12


@pytest.mark.parametrize("h", [0.05, 0.1, 0.5, 1.0])
def test_results_do_not_depend_on_the_communication_step(h):
    """Inputs changing every 10 s (a multiple of every step): same results at common times."""
    def schedule(t):
        return (15 * DEG) * (1 if int(t // 10) % 2 == 0 else -1)

    reference = None
    for step in (0.05, h):
        plant = ShipPlant()
        plant.initialize(0.0)
        values = []
        n = round(100.0 / step)
        for k in range(n):
            t = k * step
            plant.rudder_order = schedule(t)
            plant.advance(t, step)
            if abs(((k + 1) * step) % 1.0) < 1e-9 or abs(((k + 1) * step) % 1.0 - 1.0) < 1e-9:
                values.append([plant.heading, plant.yaw_rate, plant.rudder_angle, plant.position_east])
        values = np.array(values)
        if reference is None:
            reference = values
    # stated tolerance: 1e-9 rad on heading (same 0.05 s internal grid: rounding only)
    assert np.max(np.abs(values - reference)[:, :3]) < 1e-9
    assert np.max(np.abs(values - reference)[:, 3]) < 1e-6  # metres


def test_kinematics_straight_run_and_current():
    plant = ShipPlant()
    plant.current_velocity_east = 0.5
    plant.initialize(0.0)
    for k in range(100):
        plant.advance(k * 1.0, 1.0)
    assert plant.position_north == pytest.approx(plant.speed * 100.0, rel=1e-12)
    assert plant.position_east == pytest.approx(50.0, rel=1e-12)


def test_clarke_values_for_yupeng():
    full = clarke.nomoto_indices(clarke.YUPENG_FULL_LOAD)
    ballast = clarke.nomoto_indices(clarke.YUPENG_BALLAST)
    assert full.T == pytest.approx(39.09, abs=0.01)  # the paper's T
    assert abs(full.K) == pytest.approx(0.08, abs=0.005)  # the paper's K (0.0773)
    assert full.K < 0  # Clarke's sign convention, N'delta < 0
    assert full.T1 + full.T2 - full.T3 == pytest.approx(full.T, rel=1e-9)  # eq. 20
    assert ballast.T == pytest.approx(107.47, abs=0.01)
    assert abs(ballast.K) == pytest.approx(0.2084, abs=1e-4)


def test_clarke_mode_uses_the_regressions():
    plant = ShipPlant()
    plant.kt_source = "clarke"
    plant.ship_preset = "yupeng_ballast"
    plant.validate()
    assert plant.nomoto_T == pytest.approx(107.47, abs=0.01)
    assert plant.nomoto_K == pytest.approx(0.2084, abs=1e-4)


def test_state_space_model_turns_to_starboard_and_reaches_its_steady_rate():
    plant = ShipPlant()
    plant.plant_model = "state_space"
    plant.rudder_order = 10 * DEG
    plant.initial_rudder_angle = 10 * DEG
    res = run(plant, stop=1500.0, h=1.0)
    A, B = clarke.state_space(clarke.YUPENG_FULL_LOAD)
    steady = -np.linalg.solve(A, -B * 10 * DEG)
    assert res["yaw_rate"][-1] > 0
    assert res["yaw_rate"][-1] == pytest.approx(steady[1], rel=1e-6)
    # its DC gain is the Nomoto K of eq. 21
    assert res["yaw_rate"][-1] / (10 * DEG) == pytest.approx(abs(clarke.nomoto_indices(
        clarke.YUPENG_FULL_LOAD).K), rel=1e-6)


def test_state_round_trip():
    plant = ShipPlant()
    plant.rudder_order = 20 * DEG
    plant.initialize(0.0)
    for k in range(30):
        plant.advance(k * 0.5, 0.5)
    saved = plant.get_state()
    for k in range(30, 60):
        plant.advance(k * 0.5, 0.5)
    first = (plant.heading, plant.yaw_rate, plant.rudder_angle, plant.position_north)
    plant.set_state(saved)
    for k in range(30, 60):
        plant.advance(k * 0.5, 0.5)
    assert (plant.heading, plant.yaw_rate, plant.rudder_angle, plant.position_north) == first


@pytest.mark.parametrize("name,value", [("T", 0.0), ("T", -1.0), ("K", math.nan),
                                        ("rudder_rate_limit", -0.1), ("plant_model", "boat"),
                                        ("nonlinear_term", "cubic"), ("max_internal_step", 0.0)])
def test_bad_parameters_are_refused_by_name(name, value):
    plant = ShipPlant()
    setattr(plant, name, value)
    with pytest.raises(ParameterError) as info:
        plant.validate()
    assert info.value.name == name


# --- the unrolled integrator (ShipPlant._integrate) against the textbook forms, to the bit

def initialized_plant(config: dict) -> ShipPlant:
    plant = ShipPlant()
    for name, value in config.items():
        setattr(plant, name, value)
    plant.initialize(0.0)
    return plant


PLANTS = [dict(nonlinear_term="listing"), dict(nonlinear_term="text", alpha=12.0), dict(nonlinear_term="linear"),
          dict(plant_model="state_space"), dict(servo_time_constant=0.0), dict(kt_source="clarke")]


@pytest.mark.parametrize("term", ["listing", "text", "linear"])
def test_the_nomoto_yaw_acceleration_with_bound_parameters_equals_the_generic_one_to_the_bit(term):
    rng = np.random.default_rng(7)
    for _ in range(2000):
        K, T = rng.uniform(0.01, 0.5), rng.uniform(5.0, 200.0)
        alpha, beta = rng.uniform(-20.0, 20.0), rng.uniform(-10.0, 10.0)
        r, delta_total = rng.normal(0.0, 0.05), rng.normal(0.0, 0.3)
        bound = nomoto_yaw_acceleration_function(K, T, alpha, beta, term)
        assert bound(r, delta_total) == nomoto_yaw_acceleration(r, delta_total, K, T, alpha, beta, term)


@pytest.mark.parametrize("config", PLANTS, ids=lambda c: "-".join(f"{k}={v}" for k, v in c.items()))
def test_the_plant_rates_are_the_yaw_dynamics_and_the_kinematics_of_the_plant_in_use(config):
    rng = np.random.default_rng(8)
    plant = initialized_plant(config)
    for _ in range(200):
        plant.disturbance_rudder = float(rng.normal(0.0, 0.02))
        plant.current_velocity_north, plant.current_velocity_east = (float(a) for a in rng.normal(0.0, 0.5, 2))
        v, r, psi, delta = (float(a) for a in rng.normal(0.0, [0.5, 0.02, 3.0, 0.3]))
        delta_total = delta + plant.disturbance_rudder
        if plant.plant_model == "state_space":
            (a11, a12), (a21, a22) = plant._A
            dv = a11 * v + a12 * r + plant._B[0] * delta_total  # eq. 12
            dr = a21 * v + a22 * r + plant._B[1] * delta_total
        else:
            dv = 0.0
            dr = nomoto_yaw_acceleration(r, delta_total, plant.nomoto_K, plant.nomoto_T, plant.alpha,
                                         plant.beta, plant.nonlinear_term)
        U = plant._speed
        expected = (dv, dr, U * math.cos(psi) - v * math.sin(psi) + plant.current_velocity_north,
                    U * math.sin(psi) + v * math.cos(psi) + plant.current_velocity_east)
        assert plant._rates()(v, r, psi, delta) == expected


def vector_rk4(plant, x, delta, h, held):
    """The textbook form of ShipPlant._integrate: RK4 on the state vector, x + c dt k per stage."""
    n = max(1, math.ceil(h / plant.max_internal_step - 1e-9))
    dt = h / n
    half, sixth = 0.5 * dt, dt / 6.0
    f = plant._rates()
    order = max(-plant.rudder_limit, min(plant.rudder_limit, plant.rudder_order))

    def derivatives(x, d):
        dv, dr, dn, de = f(x[0], x[1], x[2], d)
        return dv, dr, x[1], dn, de
    for _ in range(n):
        d_mid = rudder_after(delta, order, half, plant.rudder_rate_limit, plant.servo_time_constant)
        d_end = rudder_after(delta, order, dt, plant.rudder_rate_limit, plant.servo_time_constant)
        s0, s_mid, s_end = (delta, d_mid, d_end) if held is None else (held, held, held)
        k1 = derivatives(x, s0)
        k2 = derivatives([a + half * b for a, b in zip(x, k1)], s_mid)
        k3 = derivatives([a + half * b for a, b in zip(x, k2)], s_mid)
        k4 = derivatives([a + dt * b for a, b in zip(x, k3)], s_end)
        x = [a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
        delta = d_end
    return x, delta


@pytest.mark.parametrize("config", PLANTS, ids=lambda c: "-".join(f"{k}={v}" for k, v in c.items()))
def test_the_unrolled_rk4_gives_the_same_bits_as_the_vector_rk4_on_random_states(config):
    rng = np.random.default_rng(9)
    plant = initialized_plant(config)
    for _ in range(300):
        x = [float(a) for a in rng.normal(0.0, [0.5, 0.02, 3.0, 1e4, 1e4])]
        delta = float(rng.normal(0.0, 0.3))
        plant.rudder_order = float(rng.normal(0.0, 0.5))
        plant.disturbance_rudder = float(rng.normal(0.0, 0.02))
        plant.current_velocity_north, plant.current_velocity_east = (float(a) for a in rng.normal(0.0, 0.5, 2))
        h = float(rng.choice([0.1, 0.05, 0.37, 2.0]))
        held = None if rng.random() < 0.5 else float(rng.normal(0.0, 0.3))
        plant._x, plant._delta = list(x), delta
        plant._integrate(h, held)
        assert (plant._x, plant._delta) == vector_rk4(plant, x, delta, h, held)


@pytest.mark.parametrize("config", [dict(), dict(rudder_hold_interval=8.0), dict(plant_model="state_space")],
                         ids=["continuous", "held rudder", "state space"])
def test_refreshing_the_outputs_after_new_inputs_gives_every_output_its_value_from_the_state_and_inputs(config):
    rng = np.random.default_rng(10)
    plant = initialized_plant(config)
    for k in range(300):
        plant.rudder_order = float(rng.normal(0.0, 0.5))
        plant.heading_disturbance = float(rng.normal(0.0, 0.01))
        plant.disturbance_rudder = float(rng.normal(0.0, 0.02))
        plant.current_velocity_north, plant.current_velocity_east = (float(a) for a in rng.normal(0.0, 0.5, 2))
        if k % 50 == 25:  # tunable steering-gear parameters change too
            plant.rudder_limit, plant.rudder_rate_limit = float(rng.uniform(0.3, 0.7)), float(rng.uniform(0.03, 0.1))
        plant.refresh_outputs()
        state = plant.get_state()
        v, r, psi, north, east = state["x"]
        order = max(-plant.rudder_limit, min(plant.rudder_limit, plant.rudder_order))
        assert (plant.sway_velocity, plant.yaw_rate, plant.heading, plant.position_north, plant.position_east) == \
            (v, r, psi, north, east)
        assert plant.heading_measured == psi + plant.heading_disturbance
        assert plant.servo_angle == state["delta"]
        assert plant.rudder_angle == (state["held"] if plant.rudder_hold_interval > 0.0 else state["delta"])
        assert plant.rudder_rate == rudder_rate(state["delta"], order, plant.rudder_rate_limit,
                                                plant.servo_time_constant)
        plant.advance(0.1 * k, 0.1)
