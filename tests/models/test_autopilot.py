"""NfadAutopilot: eq. 45-46 design, steering instants, modes, state, parameters."""
import json
import math

import pytest

from components.models.autopilot import NfadAutopilot
from components.models.errors import ParameterError
from components.models.fuzzy_gains import FuzzyGainScheduler
from components.models.pid_design import LISTING_GAINS, PRESETS, gain_shaping

DEG = math.pi / 180.0


# ---------------------------------------------------------------- eq. 45-46
def test_gain_shaping_numbers():
    g = gain_shaping(K=0.08, T=39.09, rho=2.0, epsilon=0.001)
    assert g.kp == pytest.approx(1 / 0.24 + 2.0) and g.kp == pytest.approx(6.1666667)
    assert g.ki == pytest.approx(0.001 / 0.24) and g.ki == pytest.approx(0.00416667)
    assert g.kd == pytest.approx(39.09 / 0.24) and g.kd == pytest.approx(162.875)
    assert PRESETS["paper"] == g
    # eq. 45 (rho = 0) for K = 0.31, T = 64.53 is the listing's block
    assert gain_shaping(0.31, 64.53, 0.0, 0.001) == pytest.approx(tuple(LISTING_GAINS))
    assert LISTING_GAINS.kp == pytest.approx(1.0752688) and LISTING_GAINS.kd == pytest.approx(69.387097)
    ap = NfadAutopilot(gain_source="gain_shaping")
    assert ap.base_gains() == pytest.approx(tuple(g))
    ap.gain_source = "direct"
    assert ap.base_gains() == pytest.approx(tuple(LISTING_GAINS))


# ---------------------------------------------------------------- helpers
def heading_schedule(t):
    """Measured heading, piecewise constant on 8 s intervals: every host step that ends
    on an instant 8k then holds the same value whatever its length."""
    j = math.floor(t / 8.0 + 1e-9)
    return 0.4 * math.sin(0.07 * 8.0 * j) + 0.05 * (j % 3)


def run(h, t_end=1000.0, **params):
    ap = NfadAutopilot(**params)
    ap.heading_setpoint = 50 * DEG
    ap.heading_measured = heading_schedule(0.0)
    ap.initialize(0.0)
    series = {0.0: ap.rudder_order}
    n = int(round(t_end / h))
    for i in range(n):
        t = i * h  # from the integer count
        ap.heading_measured = heading_schedule(t)
        ap.advance(t, h)
        series[round((i + 1) * h, 9)] = ap.rudder_order
    return ap, series


# ---------------------------------------------------------------- steering step
@pytest.mark.parametrize("mode", ["pid", "nfad"])
def test_host_step_does_not_change_results(mode):
    runs = {h: run(h, mode=mode) for h in (0.1, 0.5, 1.0, 2.0)}
    ap_ref, s_ref = runs[2.0]
    common = sorted(s_ref)
    assert len(common) == 501
    for h, (ap, s) in runs.items():
        assert [s[t] for t in common] == pytest.approx([s_ref[t] for t in common], rel=1e-12, abs=1e-15), h
        assert ap.steering_operations == ap_ref.steering_operations == 126  # t0 = 0 counted
        assert ap.energy_J == pytest.approx(ap_ref.energy_J, rel=1e-12)
        assert ap.rudder_order_integral_sq == pytest.approx(ap_ref.rudder_order_integral_sq, rel=1e-12)
        assert ap.rudder_travel == pytest.approx(ap_ref.rudder_travel, rel=1e-12)
        assert ap.rudder_order_changes == ap_ref.rudder_order_changes
        assert ap.late_steering_instants == 0
    # the order is constant between instants (finest host)
    _, s = runs[0.1]
    times = sorted(s)
    for a, b in zip(times, times[1:]):
        if s[b] != s[a]:
            assert abs(b / 8.0 - round(b / 8.0)) < 1e-9, (a, b)
    assert ap_ref.rudder_order_changes > 10  # the check above is not vacuous


def test_operations_count_and_energy():
    ap, series = run(1.0, mode="pid")
    # instants t = 0, 8, ..., 1000: 1000/8 + 1 = 126, the one at t0 = 0 included
    assert ap.steering_operations == 126
    orders = [series[8.0 * k] for k in range(126)]
    assert ap.energy_J == pytest.approx(sum((d / DEG) ** 2 for d in orders))  # deg^2
    assert ap.rudder_travel == pytest.approx(sum(abs(b - a) for a, b in zip([0.0] + orders, orders)))
    assert ap.rudder_order_integral_sq == pytest.approx(sum(d * d * 8.0 for d in orders[:-1]))
    ap6, _ = run(1.0, mode="pid", steering_step=6.0)
    assert ap6.steering_operations == 167  # 1000/6 -> 0, 6, ..., 996


def test_host_steps_missing_instants_act_late():
    ap, _ = run(3.0, t_end=1002.0, mode="pid")
    assert ap.steering_operations == 126  # instants 0..1000
    # instants 8k with k % 3 == 0 coincide with a step end; k = 1..125 others are late
    assert ap.late_steering_instants == 125 - 41
    ap, _ = run(20.0, t_end=1000.0, mode="pid")  # several instants per host step
    assert ap.steering_operations == 126


def test_steering_step_zero_acts_every_host_step():
    ap, _ = run(0.5, t_end=10.0, mode="pid", steering_step=0.0)
    assert ap.steering_operations == 1 + 20 and ap.late_steering_instants == 0


def test_unchanged_order_still_counts():
    ap = NfadAutopilot(gain_source="gain_shaping", mode="pid", rudder_limit=1 * DEG)
    ap.heading_setpoint = 40 * DEG  # saturates: the order stays at the limit
    ap.initialize(0.0)
    for i in range(10):
        ap.advance(8.0 * i, 8.0)
    assert ap.rudder_order == pytest.approx(1 * DEG)
    assert ap.steering_operations == 11 and ap.rudder_order_changes == 1


# ---------------------------------------------------------------- modes
def test_pid_mode_ignores_fuzzy_and_tanh():
    e0, e1 = 0.05, 0.03
    outs = []
    for extra in ({}, {"w1": 0.3, "w2": 0.2, "fuzzy_scaling": "raw", "fuzzy_kp_authority": 1.0}):
        ap = NfadAutopilot(gain_source="gain_shaping", mode="pid", **extra)
        ap.heading_setpoint = e0
        ap.initialize(0.0)
        kp, ki, kd = gain_shaping()
        assert ap.rudder_order == pytest.approx(kp * e0)  # no derivative, no integral yet
        assert (ap.kp_effective, ap.ki_effective, ap.kd_effective) == pytest.approx((kp, ki, kd))
        ap.heading_setpoint = e1
        ap.advance(0.0, 8.0)
        u = kp * e1 + ki * e0 * 8.0 + kd * (e1 - e0) / 8.0
        assert ap.pid_output == pytest.approx(u)
        assert ap.rudder_order == pytest.approx(max(min(u, 35 * DEG), -35 * DEG))
        outs.append(ap.rudder_order)
    assert outs[0] == outs[1]


def test_nfad_hand_computation():
    e0, e1 = 0.1, 0.06  # rad
    ap = NfadAutopilot(gain_source="gain_shaping", mode="nfad")
    ap.heading_setpoint = e0
    ap.initialize(0.0)
    fz = FuzzyGainScheduler()
    kp0, ki0, kd0 = gain_shaping()

    def gains(s, ds):
        dkp, dki, dkd = fz.evaluate(math.degrees(s) * 0.2, math.degrees(ds) * 1.0)
        return (kp0 * (1 + 0.5 * dkp / 30), ki0 * (1 + 0.5 * dki / 0.9), kd0 * (1 + 0.5 * dkd / 30))

    s0 = math.tanh(0.9 * e0)  # g(e)
    kp, ki, kd = gains(s0, 0.0)
    u0 = kp * s0
    assert ap.kp_effective == pytest.approx(kp) and ap.ki_effective == pytest.approx(ki)
    assert kp != pytest.approx(kp0)  # the fuzzy part acted
    assert ap.pid_output == pytest.approx(u0)
    assert ap.rudder_order == pytest.approx(math.tanh(0.8 * u0))  # h(u), inside the limit
    # second instant: derivative of g(e) over the 8 s steering step, forward-Euler integral
    ap.heading_setpoint = e1
    ap.advance(0.0, 8.0)
    s1 = math.tanh(0.9 * e1)
    ds = (s1 - s0) / 8.0
    kp1, ki1, kd1 = gains(s1, ds)
    u1 = kp1 * s1 + ki * s0 * 8.0 + kd1 * ds
    assert ap.pid_output == pytest.approx(u1)
    assert ap.rudder_order == pytest.approx(max(min(math.tanh(0.8 * u1), 35 * DEG), -35 * DEG))
    # nf: g only; nd: h only
    for mode, g, hh in (("nf", True, False), ("nd", False, True), ("fuzzy_pid", False, False)):
        a = NfadAutopilot(gain_source="gain_shaping", mode=mode)
        a.heading_setpoint = e0
        a.initialize(0.0)
        s = math.tanh(0.9 * e0) if g else e0
        u = gains(s, 0.0)[0] * s
        d = math.tanh(0.8 * u) if hh else u
        assert a.rudder_order == pytest.approx(max(min(d, 35 * DEG), -35 * DEG)), mode


def test_raw_scaling_adds_fuzzy_outputs():
    ap = NfadAutopilot(gain_source="gain_shaping", mode="fuzzy_pid", fuzzy_scaling="raw")
    ap.heading_setpoint = 0.0
    ap.initialize(0.0)
    kp0, ki0, kd0 = gain_shaping()
    # e = ec = 0: dKp = dKd = 0, dKi = centroid of PB on [-0.9, 0.9] = 0.8
    assert ap.kp_effective == pytest.approx(kp0, abs=1e-9)
    assert ap.ki_effective == pytest.approx(ki0 + 0.8)
    assert ap.kd_effective == pytest.approx(kd0, abs=1e-9)


def test_yaw_rate_derivative():
    ap = NfadAutopilot(gain_source="gain_shaping", mode="nf", derivative_source="yaw_rate", fuzzy_kp_authority=0.0,
                       fuzzy_ki_authority=0.0, fuzzy_kd_authority=0.0)
    ap.heading_setpoint = 0.2
    ap.yaw_rate = 0.01
    ap.initialize(0.0)
    kp, _, kd = gain_shaping()
    s = math.tanh(0.9 * 0.2)
    assert ap.pid_output == pytest.approx(kp * s + kd * (-0.9 * (1 - s * s) * 0.01))


def test_heading_error_wrapped():
    ap = NfadAutopilot(gain_source="gain_shaping", mode="pid")
    ap.heading_setpoint = 170 * DEG
    ap.heading_measured = -170 * DEG
    ap.initialize(0.0)
    assert ap.heading_error == pytest.approx(-20 * DEG)
    ap.heading_setpoint, ap.heading_measured = math.pi, 0.0
    ap.advance(0.0, 1.0)
    assert ap.heading_error == pytest.approx(math.pi)
    ap.heading_setpoint, ap.heading_measured = 0.0, math.pi
    ap.advance(1.0, 1.0)
    assert ap.heading_error == pytest.approx(math.pi)  # (-pi, pi]


# ---------------------------------------------------------------- state
def test_state_round_trip():
    ap, _ = run(0.5, t_end=100.0, mode="nfad")  # state after 100 s (mid-interval: 100 = 8*12.5)
    state = json.loads(json.dumps(ap.get_state()))

    def go_on(model):
        out = []
        for i in range(200, 400):
            t = i * 0.5
            model.heading_measured = heading_schedule(t)
            model.advance(t, 0.5)
            out.append((model.rudder_order, model.energy_J, model.steering_operations,
                        model.rudder_order_integral_sq, model.kd_effective))
        return out

    first = go_on(ap)
    ap.set_state(state)
    again = go_on(ap)
    other = NfadAutopilot(mode="nfad")
    other.heading_setpoint = 50 * DEG
    other.set_state(state)
    third = go_on(other)
    assert first == again == third


# ---------------------------------------------------------------- parameters
@pytest.mark.parametrize("name, value", [
    ("mode", "fuzzy"), ("mode", 3), ("steering_step", -1.0), ("steering_step", float("nan")),
    ("design_T", 0.0), ("design_T", -39.0), ("design_K", 0.0), ("design_K", float("nan")),
    ("rho", float("inf")), ("epsilon", -0.001), ("kp", float("nan")), ("w1", 0.0),
    ("w2", float("nan")), ("fuzzy_scaling", "absolute"), ("fuzzy_ki_authority", 1.5),
    ("error_quantization", 0.0), ("rudder_limit", -0.1), ("derivative_source", "rate"),
    ("gain_source", "table"), ("fuzzy_resolution", 0), ("fuzzy_resolution", 2.5),
])
def test_bad_parameters_raise(name, value):
    ap = NfadAutopilot(**{name: value})
    with pytest.raises(ParameterError) as err:
        ap.validate()
    assert err.value.name == name
    with pytest.raises(ParameterError):
        ap.initialize(0.0)


def test_bad_input_raises():
    ap = NfadAutopilot()
    ap.initialize(0.0)
    ap.heading_measured = float("nan")
    with pytest.raises(ParameterError) as err:
        ap.advance(0.0, 8.0)
    assert err.value.name == "heading_measured"


@pytest.mark.parametrize("name", ["heading_setpoint", "heading_measured"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_a_non_finite_heading_input_is_refused_naming_that_input(name, value):
    ap = NfadAutopilot()
    ap.initialize(0.0)
    setattr(ap, name, value)
    with pytest.raises(ParameterError, match="must be finite") as err:
        ap.advance(0.0, 0.1)  # between steering instants too: heading_error is an output of every step
    assert err.value.name == name


def test_variables_table():
    ap = NfadAutopilot()
    names = [v["name"] for v in NfadAutopilot.VARIABLES]
    assert len(names) == len(set(names))
    for v in NfadAutopilot.VARIABLES:
        assert {"name", "kind", "type", "unit", "description", "start"} <= set(v) <= {
            "name", "kind", "type", "unit", "description", "start", "variability", "choices"}
        assert v["kind"] in {"parameter", "input", "output"}
        assert v["type"] in {"real", "integer", "string"}
        assert getattr(ap, v["name"]) == v["start"]
        assert v["description"]
    required = {"rudder_order", "steering_operations", "rudder_order_changes", "energy_J",
                "rudder_order_integral_sq", "rudder_travel", "heading_error", "kp_effective",
                "ki_effective", "kd_effective", "late_steering_instants",
                "heading_setpoint", "heading_measured", "yaw_rate"}
    assert required <= set(names)
    ap.validate()  # the defaults are valid
    ap.initialize(0.0)
    for v in NfadAutopilot.VARIABLES:  # outputs keep their declared types
        val = getattr(ap, v["name"])
        assert isinstance(val, {"real": float, "integer": int, "string": str}[v["type"]]), v["name"]


def test_default_base_gains_are_the_listing_gains():
    """The default reproduces the paper's chapter-5 loop (docs/paper-choices.md)."""
    assert NfadAutopilot().base_gains() == pytest.approx(tuple(LISTING_GAINS))


def test_error_difference_does_not_kick_across_the_wrap():
    """pid mode: heading passing through 180 deg must not give a 2 pi / Ts derivative."""
    ap = NfadAutopilot(mode="pid", steering_step=8.0)
    ap.heading_setpoint = math.radians(179.0)
    ap.heading_measured = math.radians(178.0)  # e = +1 deg
    ap.initialize(0.0)
    ap.heading_measured = math.radians(-179.5)  # = 180.5 deg: e = -1.5 deg across the wrap
    ap.advance(0.0, 8.0)
    kp, ki, kd = ap.base_gains()
    expected_ds = math.radians(-2.5) / 8.0
    assert ap.pid_output == pytest.approx(kp * math.radians(-1.5) + ki * math.radians(1.0) * 8.0
                                          + kd * expected_ds)


def test_conditional_anti_windup_holds_the_integral_at_the_limit():
    runs = {}
    for aw in ("none", "conditional"):
        ap = NfadAutopilot(mode="pid", steering_step=8.0, anti_windup=aw)
        ap.heading_setpoint = math.radians(50.0)
        ap.heading_measured = 0.0  # a ship that never turns: the order stays at the limit
        ap.initialize(0.0)
        for k in range(20):
            ap.advance(k * 8.0, 8.0)
        assert ap.rudder_order == pytest.approx(ap.rudder_limit)
        runs[aw] = ap.get_state()["integral"]
    assert runs["none"] > 0.0
    assert runs["conditional"] == 0.0  # saturated from the first instant: never integrated
