"""Band-limited white noise: statistics, own clock, state round trip."""
import json
import math

import numpy as np

from components.models.noise import BandLimitedWhiteNoise


def test_sample_variance_is_cov_over_ts():
    # 100 000 independent samples: the relative standard error of the sample variance
    # is sqrt(2/n) = 0.45 %; tolerance 3 % (about 7 standard errors).
    cov, ts, n = 1e-4, 0.5, 100_000
    noise = BandLimitedWhiteNoise(cov, ts, 23341)
    x = np.array([noise.value] + [noise.step() for _ in range(n - 1)])
    assert abs(x.var() / (cov / ts) - 1.0) < 0.03
    assert abs(x.mean()) < 5 * math.sqrt(cov / ts / n)
    assert noise.variance == cov / ts


def test_piecewise_constant_and_host_step_independent():
    ts = 0.5
    ref = BandLimitedWhiteNoise(1e-5, ts, 7)
    expected = [ref.value] + [ref.step() for _ in range(40)]
    for h in (0.05, 0.1, 0.3, 0.5, 1.0):
        noise = BandLimitedWhiteNoise(1e-5, ts, 7)
        n_steps = int(round(20.0 / h))
        for i in range(n_steps + 1):
            t = i * h
            k = int(math.floor(t / ts + 1e-9))
            assert noise.value_at(t) == expected[k]
    # accumulated host time 0.1 + ... + 0.1 (ten times) = 0.9999999999999999 counts as 1.0
    noise = BandLimitedWhiteNoise(1e-5, ts, 7)
    t = 0.0
    for _ in range(10):
        t += 0.1
    assert t != 1.0 and noise.value_at(t) == expected[2]


def test_skipping_samples_equals_stepping():
    a = BandLimitedWhiteNoise(1.0, 1.0, 99)
    b = BandLimitedWhiteNoise(1.0, 1.0, 99)
    for _ in range(17):
        a.step()
    b.advance_to_index(17)
    assert a.normal == b.normal and a.get_state() == b.get_state()


def test_same_seed_same_sequence_and_clock_origin():
    a = BandLimitedWhiteNoise(1e-4, 0.5, 23341)
    b = BandLimitedWhiteNoise(1e-5, 0.5, 23341, t0=10.0)
    # same standard normals (the listing's wind and wave blocks share a seed)
    assert a.normal == b.normal
    assert a.value_at(1.2) / math.sqrt(1e-4 / 0.5) == b.value_at(11.2) / math.sqrt(1e-5 / 0.5)


def test_state_round_trip_json():
    noise = BandLimitedWhiteNoise(2.0, 0.25, 5)
    noise.value_at(3.3)
    saved = json.loads(json.dumps(noise.get_state()))
    first = [noise.value_at(3.3 + 0.1 * i) for i in range(50)]
    noise.set_state(saved)
    second = [noise.value_at(3.3 + 0.1 * i) for i in range(50)]
    assert first == second
