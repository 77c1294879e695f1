"""cosim.analysis.metrics on synthetic signals whose answers are known in closed form."""
import json
import math

import numpy as np
import pytest

from cosim.analysis import metrics as M

D = math.radians


# ------------------------------------------------------------------ course keeping
def _first_order(tau=30.0, amp=50.0, t_end=600.0, dt=0.01):
    t = np.arange(0.0, t_end + dt / 2, dt)
    return t, D(amp) * (1.0 - np.exp(-t / tau))


def test_first_order_step_settling_and_rise():
    tau = 30.0
    t, psi = _first_order(tau)
    r = M.course_keeping(t, psi, np.zeros_like(t), D(50.0), steering_step=8.0)
    assert r["change_deg"] == pytest.approx(50.0)
    assert r["change_time_s"] == 0.0
    # |e| = 50 exp(-t/tau) = 2  ->  t = tau ln 25
    assert r["settling_time_s"] == pytest.approx(tau * math.log(25.0), rel=1e-5)
    assert r["overshoot_deg"] == 0.0
    assert math.isnan(r["rise_time_s"])  # never reaches the setpoint exactly
    assert r["rise_time_10_90_s"] == pytest.approx(tau * math.log(9.0), rel=1e-5)
    r2 = M.course_keeping(t, psi, np.zeros_like(t), D(50.0), steering_step=8.0, rise="10-90")
    assert r2["rise_time_s"] == r2["rise_time_10_90_s"]
    # a 5 deg band: tau ln 10
    r3 = M.course_keeping(t, psi, 0 * t, D(50.0), steering_step=8.0, settle_band=D(5.0))
    assert r3["settling_time_s"] == pytest.approx(tau * math.log(10.0), rel=1e-5)
    # steady error: mean of -50 exp(-t/tau) over the last 20 % (480..600 s), closed form
    a, b = 480.0, 600.0
    exact = -50.0 * tau * (math.exp(-a / tau) - math.exp(-b / tau)) / (b - a)
    assert r["steady_error_deg"] == pytest.approx(exact, rel=1e-4)
    # heading RMS after settling: sqrt(mean of (50 e^{-t/tau})^2 over [ts, 600])
    ts = tau * math.log(25.0)
    ms = 2500.0 * tau / 2 * (math.exp(-2 * ts / tau) - math.exp(-2 * b / tau)) / (b - ts)
    assert r["heading_rms_deg"] == pytest.approx(math.sqrt(ms), rel=1e-4)
    r4 = M.course_keeping(t, psi, 0 * t, D(50.0), steering_step=8.0, after=a)
    ms = 2500.0 * tau / 2 * (math.exp(-2 * a / tau) - math.exp(-2 * b / tau)) / (b - a)
    assert r4["heading_rms_deg"] == pytest.approx(math.sqrt(ms), rel=1e-4)


def test_never_settles_is_nan_and_setpoint_step_is_found():
    t = np.arange(0.0, 100.0, 0.1)
    sp = np.where(t >= 10.0, D(20.0), 0.0)
    psi = np.where(t >= 10.0, D(20.0) * (1 - np.exp(-(t - 10.0) / 200.0)), 0.0)
    r = M.course_keeping(t, psi, 0 * t, sp, steering_step=6.0)
    assert r["change_time_s"] == pytest.approx(10.0)
    assert r["change_deg"] == pytest.approx(20.0)
    assert math.isnan(r["settling_time_s"]) and math.isnan(r["heading_rms_deg"])


def test_underdamped_second_order_overshoot_peak_rise():
    zeta, wn = 0.3, 0.05
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.arange(0.0, 800.0, 0.01)
    y = 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta ** 2) * np.sin(wd * t + math.acos(zeta))
    amp = D(50.0)
    # a course change through north: 340 deg -> 30 deg (+50 deg), heading wrapped
    psi = M.wrap_angle(D(340.0) + amp * y)
    r = M.course_keeping(t, psi, 0 * t, D(30.0), steering_step=8.0)
    mp = math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    assert r["change_deg"] == pytest.approx(50.0)
    assert r["overshoot_deg"] == pytest.approx(50.0 * mp, rel=1e-6)
    assert r["overshoot_pct"] == pytest.approx(100.0 * mp, rel=1e-6)
    assert r["peak_time_s"] == pytest.approx(math.pi / wd, abs=1e-3)
    assert r["rise_time_s"] == pytest.approx((math.pi - math.acos(zeta)) / wd, rel=1e-6)
    # port-side change (-50 deg) mirrors
    r2 = M.course_keeping(t, M.wrap_angle(D(10.0) - amp * y), 0 * t, D(-40.0), steering_step=8.0)
    for k in ("overshoot_deg", "peak_time_s", "rise_time_s", "settling_time_s"):
        assert r2[k] == pytest.approx(r[k], rel=1e-9)
    assert r2["change_deg"] == pytest.approx(-50.0)


def test_energy_of_a_held_rudder_series():
    dt, step, t_end = 0.1, 8.0, 80.0
    t = np.round(np.arange(0.0, t_end + dt / 2, dt), 10)
    orders_deg = np.array([10.0, -5.0, -5.0, 3.0, 0.0, 2.0, -1.0, 4.0, 4.0, 1.0, 2.0])
    tk = step * np.arange(orders_deg.size)  # 0, 8, ..., 80: 11 instants
    k = np.minimum((t / step + 1e-9).astype(int), orders_deg.size - 1)
    rudder = D(1.0) * orders_deg[k]
    r = M.course_keeping(t, 0 * t, rudder, 0.0, steering_times=tk)
    assert r["J_deg2"] == pytest.approx(float(np.sum(orders_deg ** 2)), rel=1e-12)
    assert r["steering_operations"] == 11
    assert r["rudder_changes"] == 9  # 10 (from 0), -5, 3, 0, 2, -1, 4, 1, 2
    # exact integral of the held signal: each order held 8 s, the last one at t = 80 s for 0 s
    integ = float(np.sum(np.radians(orders_deg[:-1]) ** 2) * step)
    assert r["integral_delta_sq_rad2s"] == pytest.approx(integ, rel=1e-9)
    assert r["rudder_rms_deg"] == pytest.approx(math.sqrt(integ / t_end) / D(1.0), rel=1e-9)
    travel = abs(orders_deg[0]) + np.sum(np.abs(np.diff(orders_deg)))
    assert r["rudder_travel_rad"] == pytest.approx(np.radians(travel), rel=1e-12)
    # the same instants from steering_step, and from the order changes (repeats are invisible)
    r_step = M.course_keeping(t, 0 * t, rudder, 0.0, steering_step=step)
    assert r_step["J_deg2"] == r["J_deg2"] and r_step["steering_operations"] == 11
    r_chg = M.course_keeping(t, 0 * t, rudder, 0.0)
    assert r_chg["steering_operations"] == 9
    assert r_chg["J_deg2"] == pytest.approx(r["J_deg2"] - 25.0 - 16.0, rel=1e-12)
    # trapezoid differs from the exact hold integral
    r_tr = M.course_keeping(t, 0 * t, rudder, 0.0, steering_step=step, integration="trapezoid")
    assert r_tr["integral_delta_sq_rad2s"] != pytest.approx(integ, rel=1e-6)
    # paper's counts: 1000 s at 6 s and 8 s, t = 0 included
    t2 = np.arange(0.0, 1000.0 + 0.05, 0.1)
    assert M.steering_instants(t2, None, steering_step=6.0).size == 167
    assert M.steering_instants(t2, None, steering_step=8.0).size == 126


def test_results_are_plain_floats_and_jsonable():
    t, psi = _first_order()
    r = M.course_keeping(t, psi, 0 * t, D(50.0), steering_step=8.0)
    assert all(type(v) is float for v in r.values())
    json.loads(json.dumps(M.to_jsonable(r), allow_nan=False))


# ------------------------------------------------------------------ turning circle
def _circle(R=300.0, psi0=0.0, side=1.0, turns_deg=720.0, n=40001, t_exec=20.0, omega=D(0.5)):
    """Straight run for t_exec, then a circle of radius R at yaw rate omega."""
    # the execute on a sample: the heading has a kink there
    t = np.concatenate([np.linspace(0.0, t_exec, 200, endpoint=False),
                        np.linspace(t_exec, t_exec + D(turns_deg) / omega, n)])
    th = np.clip(t - t_exec, 0.0, None) * omega
    V = omega * R
    s_pre = np.minimum(t, t_exec) * V - t_exec * V  # along-course before the execute (<= 0)
    x = R * np.sin(th) + s_pre  # along the original course
    y = side * R * (1 - np.cos(th))  # to starboard if side > 0
    north = x * math.cos(psi0) - y * math.sin(psi0) + 1000.0
    east = x * math.sin(psi0) + y * math.cos(psi0) - 500.0
    return t, psi0 + side * th, north, east, t_exec


@pytest.mark.parametrize("psi0", [0.0, D(30.0), D(250.0)])
def test_perfect_circle_starboard_and_port(psi0):
    R, L = 300.0, 189.0
    res = {}
    for side in (1.0, -1.0):
        t, psi, n, e, te = _circle(R, psi0, side)
        r = M.turning_circle(t, M.wrap_angle(psi), n, e, L, execute_time=te)
        assert r["turn_direction"] == side
        assert r["advance_m"] == pytest.approx(R, rel=1e-6)
        assert r["transfer_m"] == pytest.approx(R, rel=1e-6)
        assert r["tactical_diameter_m"] == pytest.approx(2 * R, rel=1e-6)
        assert r["steady_turning_diameter_m"] == pytest.approx(2 * R, rel=1e-6)
        assert r["steady_fit_from_deg"] == 540.0
        assert r["advance_L"] == pytest.approx(R / L, rel=1e-6)
        assert r["tactical_diameter_L"] == pytest.approx(2 * R / L, rel=1e-6)
        assert r["max_advance_m"] == pytest.approx(R, rel=1e-6)
        assert r["max_transfer_m"] == pytest.approx(2 * R, rel=1e-6)
        for a in (90, 180, 270, 360, 540):
            assert r[f"time_to_{a}deg_s"] == pytest.approx(D(a) / D(0.5), rel=1e-9)
            assert r[f"speed_at_{a}deg_kn"] == pytest.approx(D(0.5) * R / M.KNOT, rel=1e-6)
        res[side] = r
    for k, v in res[1.0].items():
        if k != "turn_direction":
            assert res[-1.0][k] == pytest.approx(v, rel=1e-9, abs=1e-9), k


def test_circle_fit_from_360_and_short_runs():
    t, psi, n, e, te = _circle(250.0, 0.0, 1.0, turns_deg=500.0, n=20001)
    r = M.turning_circle(t, psi, n, e, 189.0, execute_time=te)
    assert r["steady_fit_from_deg"] == 360.0
    assert r["steady_turning_diameter_m"] == pytest.approx(500.0, rel=1e-6)
    assert math.isnan(r["time_to_540deg_s"])
    t, psi, n, e, te = _circle(250.0, 0.0, 1.0, turns_deg=120.0, n=5001)
    r = M.turning_circle(t, psi, n, e, 189.0, execute_time=te)
    assert r["advance_m"] == pytest.approx(250.0, rel=1e-6)
    assert math.isnan(r["tactical_diameter_m"]) and math.isnan(r["steady_turning_diameter_m"])


# ------------------------------------------------------------------ zig-zag
@pytest.mark.parametrize("angle,side", [(10.0, 1.0), (20.0, 1.0), (10.0, -1.0)])
def test_zigzag_on_a_sinusoid(angle, side):
    A, w, t1 = D(angle + 7.0), 2 * math.pi / 120.0, 5.0
    t = np.arange(0.0, 400.0, 0.01)
    psi0 = D(100.0)
    psi = psi0 + side * A * np.sin(w * np.clip(t - t1, 0.0, None))
    # square rudder triggered by the heading: +d until +angle, -d until -angle, ...
    ph = np.arcsin(D(angle) / A)
    tt = np.clip(t - t1, 0.0, None) * w  # phase
    k = np.floor((tt - ph) / math.pi)  # number of reversals so far
    rudder = np.where(t < t1, 0.0, side * D(angle) * np.where(k % 2 == 0, -1.0, 1.0))
    rudder = np.where((t >= t1) & (tt < ph), side * D(angle), rudder)
    r = M.zigzag(t, psi, rudder, angle)
    assert r["side"] == side
    assert r["first_execute_s"] == pytest.approx(t1)
    assert r["second_execute_s"] == pytest.approx(t1 + ph / w, rel=1e-7)
    assert r["initial_turning_time_s"] == pytest.approx(ph / w, rel=1e-6)
    assert r["third_execute_s"] == pytest.approx(t1 + (math.pi + ph) / w, rel=1e-7)
    assert r["fourth_execute_s"] == pytest.approx(t1 + (2 * math.pi + ph) / w, rel=1e-7)
    assert r["first_overshoot_deg"] == pytest.approx(7.0, rel=1e-6)
    assert r["second_overshoot_deg"] == pytest.approx(7.0, rel=1e-6)
    assert r["time_to_check_yaw_s"] == pytest.approx((math.pi / 2 - ph) / w, rel=1e-5)
    assert r["period_s"] == pytest.approx(120.0, rel=1e-7)


def test_zigzag_asymmetric_overshoots():
    # heading A sin + a drift to starboard: second overshoot (to port) is smaller
    t = np.arange(0.0, 300.0, 0.005)
    w, A, b = 2 * math.pi / 100.0, D(15.0), D(0.02)
    psi = A * np.sin(w * t) + b * t
    rudder = np.full_like(t, D(10.0))
    r = M.zigzag(t, psi, rudder, 10.0)
    # reference by brute force on a very fine grid
    tf = np.linspace(0.0, 300.0, 3_000_001)
    z = np.degrees(A * np.sin(w * tf) + b * tf)
    i2 = np.argmax(z >= 10.0)
    i3 = i2 + np.argmax(z[i2:] <= -10.0)
    i4 = i3 + np.argmax(z[i3:] >= 10.0)
    assert r["first_overshoot_deg"] == pytest.approx(z[i2:i3].max() - 10.0, abs=1e-6)
    assert r["second_overshoot_deg"] == pytest.approx(-z[i3:i4].min() - 10.0, abs=1e-6)
    assert r["first_overshoot_deg"] > r["second_overshoot_deg"]
    assert r["period_s"] == pytest.approx(tf[i4] - tf[i2], abs=1e-3)


# ------------------------------------------------------------------ pull-out
@pytest.mark.parametrize("residual", [0.2, -0.15, 0.0])
def test_pullout_fit(residual):
    t = np.arange(0.0, 400.0, 0.1)
    tr, T, r0 = 100.0, 30.0, 0.8
    r_deg = np.where(t < tr, r0, residual + (r0 - residual) * np.exp(-(t - tr) / T))
    yaw = D(1.0) * r_deg
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (yaw[1:] + yaw[:-1]) * np.diff(t))])
    out = M.pullout(t, psi, yaw, tr)
    assert out["residual_yaw_rate_deg_s"] == pytest.approx(residual, abs=1e-8)
    assert out["residual_sign"] == (0.0 if residual == 0.0 else math.copysign(1.0, residual))
    assert out["time_constant_s"] == pytest.approx(T, rel=1e-6)
    assert out["yaw_rate_at_release_deg_s"] == pytest.approx(r0)
    assert out["final_yaw_rate_deg_s"] == pytest.approx(residual, abs=1e-3)
    d = t[-1] - tr
    exact = residual * d + (r0 - residual) * T * (1 - math.exp(-d / T))
    assert out["heading_change_after_release_deg"] == pytest.approx(exact, rel=1e-4)
    out2 = M.pullout(t, psi, None, tr)  # yaw rate from the heading
    assert out2["time_constant_s"] == pytest.approx(T, rel=1e-2)


# ------------------------------------------------------------------ tube compare
def test_tube_pass_fail():
    tr = np.linspace(0.0, 10.0, 1001)
    ref = np.sin(tr)
    ts = np.linspace(0.0, 10.0, 3333)
    ok = M.tube_compare(tr, ref, ts, np.sin(ts) + 0.009, abs_tol=0.01)
    assert ok["passed"] and ok["fraction_outside"] == 0.0 and math.isnan(ok["first_violation_time"])
    assert ok["max_deviation"] == pytest.approx(0.009, abs=1e-4)
    assert ok["max_excess"] == 0.0
    bad = M.tube_compare(tr, ref, ts, np.sin(ts) + np.where(ts > 4.0, 0.05, 0.0), abs_tol=0.01)
    assert not bad["passed"]
    assert bad["first_violation_time"] == pytest.approx(4.0, abs=0.02)
    assert bad["fraction_outside"] == pytest.approx(0.6, abs=0.01)
    assert bad["max_deviation"] == pytest.approx(0.05, abs=1e-5)
    assert bad["max_excess"] == pytest.approx(0.04, abs=1e-5)
    # relative tolerance: 1 % of |ref| plus 1e-3
    rel = M.tube_compare(tr, ref, tr, ref * 1.009, abs_tol=1e-3, rel_tol=0.01)
    assert rel["passed"]
    assert not M.tube_compare(tr, ref, tr, ref * 1.02, abs_tol=1e-3, rel_tol=0.01)["passed"]
    json.dumps(M.to_jsonable(bad), allow_nan=False)


def test_tube_time_tolerance_and_coverage():
    tr = np.linspace(0.0, 100.0, 10001)
    ref = np.where(tr >= 50.0, 1.0, 0.0)  # a step
    late = np.where(tr >= 50.3, 1.0, 0.0)  # the same step 0.3 s late
    assert not M.tube_compare(tr, ref, tr, late, abs_tol=0.01)["passed"]
    assert M.tube_compare(tr, ref, tr, late, abs_tol=0.01, time_tol=0.35)["passed"]
    assert not M.tube_compare(tr, ref, tr, late, abs_tol=0.01, time_tol=0.25)["passed"]
    short = M.tube_compare(tr, ref, tr[:5000], ref[:5000], abs_tol=0.01)
    assert not short["passed"] and short["max_deviation"] == math.inf
    assert short["first_violation_time"] == pytest.approx(tr[5000])


def test_a_nan_or_inf_signal_value_where_the_reference_is_finite_is_outside_the_tube():
    tr = np.array([0.0, 1.0, 2.0])
    ref = np.array([1.0, 2.0, 3.0])
    for value in (math.nan, math.inf, -math.inf):
        r = M.tube_compare(tr, ref, tr, np.array([1.0, 2.0, value]), abs_tol=1e-6)
        assert not r["passed"] and r["n_nonfinite"] == 1.0
        assert r["max_deviation"] == math.inf and r["first_violation_time"] == 2.0
    assert M.tube_compare(tr, ref, tr, ref.copy(), abs_tol=1e-6)["n_nonfinite"] == 0.0
