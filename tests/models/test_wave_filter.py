"""Wave filter (eq. 54-55): exact ZOH integration and closed-form variances.

Figures (paper numbers Kw 0.4198, a1 0.3638, a0 0.3675, Cov 1e-5, Ts 0.5):
numerator "s": continuous q Kw^2/(2 a1) = 2.422e-6 rad^2, ZOH-exact at the sample
instants 2.397e-6; numerator "constant": 6.591e-6 vs 6.541e-6.
"""

import numpy as np
import pytest
from scipy import signal

from components.models import wave_filter as wf
from components.models.wave_filter import WaveFilter

PAPER = dict(gain=0.4198, a1=0.3638, a0=0.3675)


@pytest.mark.parametrize("numerator, expected", [("s", 1e-5 * 0.4198 ** 2 / (2 * 0.3638)),
                                                 ("constant",
                                                  1e-5 * 0.4198 ** 2 / (2 * 0.3638 * 0.3675))])
def test_continuous_formula(numerator, expected):
    v = wf.continuous_variance(1e-5, PAPER["gain"], PAPER["a1"], PAPER["a0"], numerator)
    assert v == pytest.approx(expected, rel=1e-15)
    # the ZOH-sampled noise is nearly white at w0 = 0.61 rad/s with Ts = 0.5 s
    vd = wf.discrete_variance(1e-5, 0.5, PAPER["gain"], PAPER["a1"], PAPER["a0"], numerator)
    assert vd == pytest.approx(v, rel=0.02)
    # and converges to it as Ts -> 0
    vd_fine = wf.discrete_variance(1e-5, 0.01, PAPER["gain"], PAPER["a1"], PAPER["a0"],
                                   numerator)
    assert vd_fine == pytest.approx(v, rel=1e-3)


@pytest.mark.parametrize("numerator", ["s", "constant"])
def test_long_run_variance_matches_discrete_lyapunov(numerator):
    # 150 000 samples (75 000 s, ~27 000 correlation times 2/a1): the standard error
    # of the variance estimate is ~1 %; tolerance 5 %.
    f = WaveFilter(numerator=numerator, seed=4242)
    n = 150_000
    y = np.empty(n)
    for i in range(n):
        y[i] = f.output_at(0.5 * (i + 1))
    y = y[1000:]
    exact = f.discrete_variance()
    assert abs(y.var() / exact - 1.0) < 0.05
    assert abs(y.var() / f.continuous_variance() - 1.0) < 0.06


def test_time_averaged_variance_off_the_noise_clock():
    f = WaveFilter(seed=77)
    ts_host = 0.35  # incommensurate with 0.5 s: samples all positions in the hold
    y = np.array([f.output_at(ts_host * (i + 1)) for i in range(100_000)])[1000:]
    assert abs(y.var() / f.discrete_variance(time_averaged=True) - 1.0) < 0.05


def test_matches_scipy_lsim_with_held_input():
    f = WaveFilter(numerator="s", seed=3)
    noise = wf.BandLimitedWhiteNoise(1e-5, 0.5, 3)
    T = np.arange(0.0, 60.0 + 1e-9, 0.05)
    U = np.array([noise.value_at(t) for t in T])
    sys = signal.lti([PAPER["gain"], 0.0], [1.0, PAPER["a1"], PAPER["a0"]])
    _, y_ref, _ = signal.lsim(sys, U, T, interp=False)
    y = np.array([f.output_at(t) for t in T])
    assert np.max(np.abs(y - y_ref)) < 1e-9 * np.max(np.abs(y_ref)) + 1e-15


def test_host_step_independent():
    results = []
    for h in (0.05, 0.1, 0.3, 0.5, 1.0):
        f = WaveFilter(numerator="constant", seed=11)
        out = {}
        n = int(round(60.0 / h))
        for i in range(1, n + 1):
            t = i * h
            y = f.output_at(t)
            if abs(t / 3.0 - round(t / 3.0)) < 1e-9:
                out[round(t / 3.0)] = y
        results.append(np.array([out[k] for k in range(1, 21)]))
    for r in results[1:]:
        assert np.max(np.abs(r - results[0])) < 1e-12
    assert np.max(np.abs(results[0])) > 1e-4  # not trivially zero


def test_state_round_trip():
    f = WaveFilter(seed=5)
    f.output_at(12.3)
    saved = f.get_state()
    a = [f.output_at(12.3 + 0.2 * i) for i in range(100)]
    f.set_state(saved)
    b = [f.output_at(12.3 + 0.2 * i) for i in range(100)]
    assert a == b


def numpy_recursion(f: WaveFilter, times) -> list:
    """The outputs of the module docstring's recursion written with numpy's operators:
    x_{k+1} = Phi(Ts) @ x_k + Gamma(Ts) u_k, y(t) = C @ (Phi(tau) @ x_k + Gamma(tau) u_k)."""
    A, B, C = wf.state_space(f.gain, f.a1, f.a0, f.numerator)
    Phi, Gam = wf.zoh(A, B, f.sample_time)
    noise = wf.BandLimitedWhiteNoise(f.noise.covariance, f.sample_time, f.noise.seed, f.noise.t0)
    x, out, transitions = np.zeros(2), [], {}
    for t in times:
        k = noise.index_at(t)
        while noise.k < k:
            x = Phi @ x + Gam * noise.value
            noise.step()
        tau = t - noise.sample_start()
        if tau <= wf.BOUNDARY_EPS * f.sample_time:
            xt = x
        else:
            key = round(tau, 12)
            Ph, Ga = transitions[key] if key in transitions else transitions.setdefault(key, wf.zoh(A, B, key))
            xt = Ph @ x + Ga * noise.value
        out.append(float(C @ xt))
    return out


@pytest.mark.parametrize("numerator", ["s", "constant"])
@pytest.mark.parametrize("gain", [PAPER["gain"], 0.0])  # 0: sea state 0 with the "sea_state" tuning
def test_the_output_has_the_bits_of_the_recursion_written_with_numpy_operators(numerator, gain):
    rng = np.random.default_rng(12)
    grid = [0.1 * k for k in range(3000)]
    accumulated = np.cumsum(rng.choice([0.05, 0.1, 0.37, 0.5, 1.3], 400)).tolist()
    for times in (grid, accumulated):
        f = WaveFilter(gain=gain, damping_coefficient=PAPER["a1"], stiffness_coefficient=PAPER["a0"],
                       numerator=numerator, seed=21)
        outputs = [f.output_at(t) for t in times]
        assert [repr(y) for y in outputs] == [repr(y) for y in numpy_recursion(f, times)]  # repr: the sign of 0 too
        assert max(abs(y) for y in outputs) > (1e-4 if gain else -1.0)
