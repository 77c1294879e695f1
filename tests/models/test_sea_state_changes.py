"""The sea state changed during a run (Disturbances: sea_state / significant_wave_height are
tunable): the wave model is re-derived at the next step, deterministically, the phases and the
noise kept; its statistics become those of the new sea state."""
import math

import numpy as np
import pytest

from components.models import wave_filter as wf
from components.models import waves
from components.models.disturbances import Disturbances
from components.models.wave_filter import WaveFilter

H = 0.1
SPECTRAL = dict(wave_model="spectral", wave_direction=math.radians(20.0), heading=math.radians(50.0))
FILTER = dict(wave_filter_tuning="sea_state")


def run(params, steps, change=None):
    """(heading_disturbance, wave_rudder) per step; ``change`` = (step, name, value): set before it."""
    d = Disturbances(**params)
    d.initialize(0.0)
    out = np.empty((steps, 2))
    for k in range(steps):
        if change is not None and k == change[0]:
            setattr(d, change[1], change[2])
        d.advance(k * H, H)
        out[k] = d.heading_disturbance, d.wave_rudder
    return out


@pytest.mark.parametrize("params, column", [(SPECTRAL, 1), (FILTER, 0)], ids=["spectral", "filter"])
def test_a_mid_run_sea_state_change_is_bit_identical_twice_and_leaves_the_steps_before_it_alone(params, column):
    plain = run(params, 600)
    first = run(params, 600, change=(300, "sea_state", 7))
    again = run(params, 600, change=(300, "sea_state", 7))
    assert np.array_equal(first, again)
    assert np.array_equal(first[:300], plain[:300])
    assert not np.array_equal(first[300:, column], plain[300:, column])


@pytest.mark.parametrize("params", [SPECTRAL, FILTER, {}], ids=["spectral", "filter", "paper filter"])
def test_setting_the_sea_state_it_already_has_changes_nothing(params):
    assert np.array_equal(run(params, 400), run(params, 400, change=(200, "sea_state", 4)))


def _rms_over_seeds(params, column, seeds, steps=2000, skip=300):
    return np.array([np.sqrt(np.mean(run(dict(params, seed=s), steps)[skip:, column] ** 2)) for s in range(seeds)])


def test_the_rms_heading_disturbance_over_many_seeds_grows_with_the_sea_state_as_the_filter_predicts():
    """'sea_state' filter: RMS over 8 seeds x 170 s against the exact stationary std of the filter
    at each sea state's coefficients (ZOH noise, time-averaged; ~ H13)."""
    means = []
    for s in (2, 4, 6, 8):
        measured = _rms_over_seeds(dict(FILTER, sea_state=s), 0, seeds=8).mean()
        kw, a1, a0 = wf.sea_state_coefficients(waves.significant_wave_height(s), 0.4198, 0.3638, 0.3675)
        exact = math.sqrt(wf.discrete_variance(1e-5, 0.5, kw, a1, a0, "s", time_averaged=True))
        assert measured == pytest.approx(exact, rel=0.15)
        means.append(measured)
    assert means == sorted(means) and means[0] > 0
    assert np.all(_rms_over_seeds(dict(FILTER, sea_state=0), 0, seeds=2, steps=400) == 0.0)


def test_the_rms_wave_rudder_over_many_seeds_grows_with_the_sea_state():
    """Spectral (ITTC, eq. 26-36): the equivalent rudder of the wave yaw moment grows with H13
    (a sum of 50 sinusoids: its RMS hardly depends on the seed, 3 seeds x 70 s)."""
    means = [_rms_over_seeds(dict(SPECTRAL, sea_state=s), 1, seeds=3, steps=1000).mean() for s in range(1, 8)]
    assert means == sorted(means) and means[0] > 0


@pytest.mark.parametrize("params, column, seeds", [(SPECTRAL, 1, 3), (FILTER, 0, 6)], ids=["spectral", "filter"])
def test_after_a_change_the_disturbance_has_the_statistics_of_the_new_sea_state(params, column, seeds):
    """Changed from 3 to 6 at 50 s: after it, the RMS over 3 (spectral) or 6 (filter) seeds is that
    of runs at 6 from the start (within 15 %), and before it that of runs at 3 (exactly)."""
    def rms(change, sea_state, part):
        values = []
        for seed in range(seeds):
            out = run(dict(params, seed=seed, sea_state=sea_state), 2000, change)[:, column]
            values.append(np.sqrt(np.mean(out[part] ** 2)))
        return np.mean(values)
    after, before = slice(800, 2000), slice(100, 500)
    changed_after = rms((500, "sea_state", 6), 3, after)
    assert changed_after == pytest.approx(rms(None, 6, after), rel=0.15)
    assert rms((500, "sea_state", 6), 3, before) == rms(None, 3, before)
    assert changed_after > 2 * rms(None, 3, after)


def test_a_significant_wave_height_override_changed_mid_run_is_a_sea_change_too():
    by_state = run(SPECTRAL, 500, change=(250, "sea_state", 6))
    by_height = run(SPECTRAL, 500, change=(250, "significant_wave_height", waves.significant_wave_height(6)))
    assert np.array_equal(by_state, by_height)


def test_a_sea_state_change_the_wave_model_does_not_use_is_warned_not_silent():
    d = Disturbances()  # the paper's fixed eq. 55 filter
    d.initialize(0.0)
    assert d.step_warning(H) is None
    d.sea_state = 7
    assert "no effect" in d.step_warning(H) and "wave_filter_tuning" in d.step_warning(H)
    china = Disturbances(wave_model="spectral", wave_spectrum="china_coastal")
    china.initialize(0.0)
    china.sea_state = 2
    assert "China coastal" in china.step_warning(H)


def test_the_china_coastal_spectrum_follows_a_wind_speed_change():
    params = dict(SPECTRAL, wave_spectrum="china_coastal")
    plain = run(params, 400)
    windier = run(params, 400, change=(200, "wind_speed", 20.0))
    assert np.array_equal(plain[:200], windier[:200]) and not np.array_equal(plain[200:], windier[200:])


@pytest.mark.parametrize("params", [SPECTRAL, FILTER], ids=["spectral", "filter"])
def test_a_state_saved_after_a_change_continues_like_the_run_it_came_from(params):
    d = Disturbances(**params)
    d.initialize(0.0)
    for k in range(137):
        if k == 55:
            d.sea_state = 7
        d.advance(k * H, H)
    saved = d.get_state()
    rest = []
    for k in range(137, 200):
        d.advance(k * H, H)
        rest.append((d.heading_disturbance, d.wave_rudder))
    e = Disturbances(**dict(params, sea_state=7))
    e.initialize(0.0)
    e.set_state(saved)
    again = []
    for k in range(137, 200):
        e.advance(k * H, H)
        again.append((e.heading_disturbance, e.wave_rudder))
    assert again == rest


def test_a_wave_filter_retuned_to_its_own_coefficients_mid_sample_runs_on_unchanged():
    """The retune anchors the state at the change (inside a noise sample): same output to 1e-12."""
    plain, retuned = WaveFilter(seed=5), WaveFilter(seed=5)
    for k in range(1, 400):
        t = k * 0.1
        if k == 123:  # 12.3 s: inside the noise sample [12.0, 12.5)
            retuned.retune(t - 0.1, plain.gain, plain.a1, plain.a0)
        assert retuned.output_at(t) == pytest.approx(plain.output_at(t), abs=1e-12 * 1e-3)


def test_the_sea_state_filter_holds_the_papers_coefficients_at_the_reference_height():
    h_ref = wf.ittc_peak_h13(math.sqrt(0.3675))
    assert h_ref == pytest.approx(4.292, abs=1e-3)
    assert wf.sea_state_coefficients(h_ref, 0.4198, 0.3638, 0.3675) == pytest.approx((0.4198, 0.3638, 0.3675), rel=1e-12)
    kw, a1, a0 = wf.sea_state_coefficients(h_ref / 4, 0.4198, 0.3638, 0.3675)
    # w0 ~ H13^-1/2, Kw ~ H13^3/4, damping ratio kept: the output std ~ H13
    assert (kw, math.sqrt(a0)) == pytest.approx((0.4198 / 4 ** 0.75, math.sqrt(0.3675) * 2), rel=1e-12)
    assert a1 / (2 * math.sqrt(a0)) == pytest.approx(0.3638 / (2 * math.sqrt(0.3675)), rel=1e-12)
    ratio = wf.continuous_variance(1, kw, a1, a0) / wf.continuous_variance(1, 0.4198, 0.3638, 0.3675)
    assert math.sqrt(ratio) == pytest.approx(0.25, rel=1e-12)


def test_a_spectral_sea_retuned_to_the_same_height_gives_the_same_elevation():
    plain = waves.SpectralWaves("ittc", 1.5, n_components=20, seed=3)
    retuned = waves.SpectralWaves("ittc", 1.5, n_components=20, seed=3)
    for w in (plain, retuned):
        w.reset(0.0)
        w.set_conditions(0.0, 1.0, 9.0)
    retuned.retune(40.0, 1.5, 0.0)
    retuned.set_conditions(40.0, 1.0, 9.0)
    for t in np.arange(40.0, 80.0, 0.7):
        assert retuned.elevation(t) == pytest.approx(plain.elevation(t), abs=1e-9)
