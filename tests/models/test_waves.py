"""Spectral waves (eq. 26-36, table 2.1): closed forms checked against quadrature."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from components.models import waves

G = 9.81


@pytest.mark.parametrize("h13", [1.0, 3.0, 5.0, 7.0])
def test_ittc_m0_and_h13(h13):
    m0 = waves.spectrum_m0("ittc", h13=h13)
    num, _ = quad(lambda w: float(waves.ittc_spectrum(w, h13)), 0.0, np.inf, limit=200)
    assert m0 == pytest.approx(num, rel=1e-8)
    # 4 sqrt(m0) = 4 sqrt(8.10e-3 g^2 / (4 * 3.11)) H13 = 1.0013 H13: within 1 %
    assert 4.0 * math.sqrt(m0) == pytest.approx(h13, rel=0.01)


@pytest.mark.parametrize("vt", [5.0, 10.0, 15.0])
def test_china_coastal_m0(vt):
    m0 = waves.spectrum_m0("china_coastal", wind_speed=vt)
    num, _ = quad(lambda w: float(waves.china_coastal_spectrum(w, vt)), 0.0, np.inf, limit=200)
    assert m0 == pytest.approx(num, rel=1e-8)
    assert m0 == pytest.approx(0.74 * vt ** 4 / (2 * G ** 4), rel=1e-12)


@pytest.mark.parametrize("kind, kw", [("ittc", dict(h13=3.0)), ("china_coastal", dict(wind_speed=12.0))])
@pytest.mark.parametrize("rule", ["centroid", "median"])
def test_equal_energy_split(kind, kw, rule):
    n = 40
    w, a, edges = waves.equal_energy_components(kind, n, rule=rule, **kw)
    m0 = waves.spectrum_m0(kind, **kw)
    S = (lambda x: float(waves.ittc_spectrum(x, kw["h13"]))) if kind == "ittc" else \
        (lambda x: float(waves.china_coastal_spectrum(x, kw["wind_speed"])))
    # eq. 31: sum of component variances a^2/2 is the spectrum's integral
    assert np.sum(a ** 2 / 2) == pytest.approx(m0, rel=1e-12)
    assert np.all(np.diff(edges) > 0) and edges[0] == 0 and np.isinf(edges[-1])
    # eq. 33: every band holds m0/N (quadrature), frequency inside its band
    for j in range(n):
        band, _ = quad(S, edges[j], edges[j + 1], limit=200)
        assert band == pytest.approx(m0 / n, rel=1e-6)
        assert edges[j] < w[j] < edges[j + 1]
    if rule == "centroid":
        j = n // 2
        first, _ = quad(lambda x: x * S(x), edges[j], edges[j + 1])
        assert w[j] == pytest.approx(first / (m0 / n), rel=1e-8)


def test_sea_state_table():
    expected = {0: 0.0, 1: 0.095, 2: 0.38, 3: 0.76, 4: 1.235, 5: 2.085, 6: 3.6,
                7: 5.495, 8: 7.385, 9: 10.0}
    for s, h in expected.items():
        assert waves.significant_wave_height(s) == pytest.approx(h, abs=1e-12)
        assert waves.sea_state_of(waves.significant_wave_height(s)) == s
    assert waves.significant_wave_height(4, override=2.5) == 2.5
    assert waves.significant_wave_height(4, override=-1.0) == pytest.approx(1.235)
    with pytest.raises(ValueError):
        waves.significant_wave_height(10)
    # zero sea: no energy, finite outputs
    sw = waves.SpectralWaves("ittc", h13=0.0, n_components=5)
    sw.reset(0.0)
    assert sw.elevation(3.0) == 0.0


def test_elevation_statistics():
    # time average of zeta^2 over a long record -> sum a_i^2 / 2 = m0 (5 %)
    sw = waves.SpectralWaves("ittc", h13=3.0, n_components=50, seed=1, encounter=False)
    sw.reset(0.0)
    t = np.arange(0.0, 20000.0, 0.5)
    z = np.array([sw.elevation(x) for x in t[::4]])
    assert np.mean(z ** 2) == pytest.approx(sw.m0, rel=0.05)
    assert 4 * math.sqrt(sw.m0) == pytest.approx(3.0, rel=0.01)


def test_yaw_moment_limits():
    w = np.linspace(0.2, 2.0, 30)
    amp = np.ones_like(w)
    L, B, d = 189.0, 27.8, 11.0
    for gamma in (0.0, math.pi / 2, math.pi, -math.pi / 2):
        M = waves.yaw_moment_amplitudes(w, amp, gamma, L, B, d)
        assert np.all(np.isfinite(M))
        assert np.max(np.abs(M)) < 1e-6 * np.max(np.abs(
            waves.yaw_moment_amplitudes(w, amp, math.pi / 4, L, B, d)))
    # continuity across the series switch (|c| = 1e-3) and oddness in gamma
    for g0 in (1e-7, 1e-5, 1e-4):
        M1 = waves.yaw_moment_amplitudes(w, amp, g0, L, B, d)
        M2 = waves.yaw_moment_amplitudes(w, amp, -g0, L, B, d)
        assert np.allclose(M1, -M2, rtol=1e-12, atol=0)
        assert np.all(np.isfinite(M1))
    x = np.array([0.9e-3, 1.1e-3])
    exact = (x * np.cos(x) - np.sin(x)) / x ** 2
    assert np.allclose(waves._f(x), exact, rtol=1e-6)
    assert waves._f(np.array([0.0]))[0] == 0.0


def test_equivalent_rudder_constant_matches_clarke():
    rho, L, Ar, V = 1025.0, 189.0, 38.0, 9.0
    k = waves.default_rudder_constant(rho, L)
    assert 2 * k * Ar * V ** 2 == pytest.approx(waves.rudder_moment_derivative(rho, L, Ar, V),
                                                rel=1e-14)
    assert waves.equivalent_rudder(2 * k * Ar * V ** 2 * 0.01, Ar, V, k) == pytest.approx(0.01)


def test_encounter_frequency():
    w = np.array([0.5, 1.0])
    assert np.allclose(waves.encounter_frequency(w, 9.0, math.pi / 2), w)
    assert np.allclose(waves.encounter_frequency(w, 9.0, math.pi), w + w ** 2 * 9.0 / G)
    assert np.allclose(waves.encounter_frequency(w, 9.0, 0.0), w - w ** 2 * 9.0 / G)
