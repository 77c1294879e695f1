"""The combined Disturbances model: protocol, reproducibility, validation, table."""
import json
import math

import numpy as np
import pytest

from components.models.disturbances import VARIABLES, Disturbances
from components.models.errors import ParameterError
from components.models.wave_filter import discrete_variance

OUTPUTS = [v["name"] for v in VARIABLES if v["kind"] == "output"]

CONFIGS = {
    "paper": dict(),
    "listing": dict(wind_equivalent_rudder=3 * 3.14 / 180, wave_filter_numerator="constant",
                    gust_seed=23341, wave_seed=23341),
    "forces_spectral": dict(wind_model="force_model", wave_model="spectral", sea_state=6,
                            wave_direction=math.radians(130), current_speed=1.0,
                            current_direction=math.radians(20), wave_components=30),
    "china_absolute": dict(wind_model="force_model", wave_model="spectral",
                           wave_spectrum="china_coastal", wave_frequency="absolute",
                           wave_direction=math.radians(250)),
}


def heading_at(t):
    """Piecewise-constant heading that changes only at multiples of 3 s."""
    return math.radians(50.0) + 0.05 * math.sin(math.floor(t / 3.0 + 1e-9))


def run(params, h, t_end=30.0, t0=0.0):
    d = Disturbances(**params)
    d.heading = heading_at(t0)
    d.initialize(t0)
    rows = {0: [getattr(d, n) for n in OUTPUTS]}
    n = int(round((t_end - t0) / h))
    for i in range(n):
        t = t0 + i * h
        d.heading = heading_at(t)
        d.advance(t, h)
        t_new = t0 + (i + 1) * h
        if abs(t_new / 3.0 - round(t_new / 3.0)) < 1e-9:
            rows[int(round(t_new / 3.0))] = [getattr(d, n) for n in OUTPUTS]
    return np.array([rows[k] for k in sorted(rows)])


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_host_step_independence(name):
    params = CONFIGS[name]
    ref = run(params, 0.05)
    scale = np.maximum(np.max(np.abs(ref), axis=0), 1e-300)
    for h in (0.1, 0.3, 0.5, 1.0):
        other = run(params, h)
        # 1e-12 relative to each output's magnitude (rad outputs are O(1e-2),
        # moments O(1e7) N m); random outputs are non-trivial
        assert np.all(np.abs(other - ref) <= 1e-12 * scale), (name, h)
    assert np.max(np.abs(ref[:, OUTPUTS.index("disturbance_rudder")])) > 0


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_state_round_trip(name):
    d = Disturbances(**CONFIGS[name])
    d.heading = 0.7
    d.initialize(0.0)
    for i in range(37):
        d.advance(0.3 * i, 0.3)
    saved = json.loads(json.dumps(d.get_state()))
    t_saved = d.time

    def go_on():
        out = []
        for i in range(50):
            d.heading = 0.7 + 0.01 * i
            d.advance(t_saved + 0.4 * i, 0.4)
            out.append([getattr(d, n) for n in OUTPUTS])
        return out

    first = go_on()
    d.set_state(saved)
    assert d.time == t_saved
    second = go_on()
    assert first == second
    # a fresh instance restored from the state continues identically
    e = Disturbances(**CONFIGS[name])
    e.heading = 0.7
    e.set_state(saved)
    d.set_state(saved)
    d.heading = 0.7
    d.advance(t_saved, 1.7)
    e.advance(t_saved, 1.7)
    assert [getattr(d, n) for n in OUTPUTS] == [getattr(e, n) for n in OUTPUTS]


def test_paper_defaults_and_statistics():
    d = Disturbances()
    # the text's 0.95 deg, with the sign the force model gives for the same wind
    assert d.wind_equivalent_rudder == pytest.approx(math.radians(-0.95))
    force = Disturbances(wind_model="force_model", heading=math.radians(50.0), gust_covariance=0.0)
    force.initialize(0.0)
    samples = []
    for i in range(4000):
        force.advance(0.5 * i, 0.5)
        samples.append(force.wind_rudder)
    assert np.sign(np.mean(samples)) == np.sign(d.wind_equivalent_rudder)
    assert abs(np.mean(samples)) == pytest.approx(math.radians(0.95), rel=0.1)
    d.initialize(0.0)
    # outputs valid at t0
    assert d.disturbance_rudder == pytest.approx(d.wind_equivalent_rudder + d._gust.value)
    gust, heading = [], []
    for i in range(40_000):
        d.advance(0.5 * i, 0.5)
        gust.append(d.disturbance_rudder - d.wind_equivalent_rudder)
        heading.append(d.heading_disturbance)
    gust, heading = np.array(gust), np.array(heading[1000:])
    # gust sample variance Cov/Ts = 2e-4 rad^2 (40 000 samples, std err 0.7 %): 4 %
    assert gust.var() == pytest.approx(1e-4 / 0.5, rel=0.04)
    # wave-filter output at the noise instants vs discrete Lyapunov (std err ~2 %): 8 %
    exact = discrete_variance(1e-5, 0.5, 0.4198, 0.3638, 0.3675, "s")
    assert heading.var() == pytest.approx(exact, rel=0.08)
    assert d.wave_elevation == 0.0 and d.wave_yaw_moment == 0.0


def test_seeds_default_independent_and_listing_shared():
    d = Disturbances()
    d.initialize(0.0)
    assert d._gust.normal != d._filter.noise.normal
    e = Disturbances(gust_seed=23341, wave_seed=23341)
    e.initialize(0.0)
    for t in (0.0, 0.5, 7.0):
        e.advance(t, 0.0) if t == 0.0 else e.advance(t - 0.5, 0.5)
        assert e._gust.normal == e._filter.noise.normal


def test_seed_changes_realisation():
    a = run(CONFIGS["forces_spectral"], 0.5)
    b = run(dict(CONFIGS["forces_spectral"], seed=1), 0.5)
    assert not np.allclose(a, b)


def test_current_outputs():
    d = Disturbances(wind_model="off", wave_model="off", current_speed=2.0,
                     current_direction=math.radians(90))
    d.heading = 0.0
    d.initialize(0.0)
    assert d.current_velocity_north == pytest.approx(0.0, abs=1e-12)
    assert d.current_velocity_east == pytest.approx(2.0)
    # current flowing east = coming from port (beta = -90 deg): pushed to starboard
    assert d.current_force_y > 0
    assert d.current_yaw_moment == pytest.approx(0.0, abs=1e-3)
    assert d.disturbance_rudder == pytest.approx(d.current_rudder)
    assert d.heading_disturbance == 0.0 and d.wind_rudder == 0.0


def test_variables_table():
    kinds = {"parameter", "input", "output"}
    names = [v["name"] for v in VARIABLES]
    assert len(names) == len(set(names))
    d = Disturbances()
    for v in VARIABLES:
        assert {"name", "kind", "unit", "description", "start"} <= set(v) <= {
            "name", "kind", "unit", "description", "start", "variability", "choices", "min", "max"}
        assert v["kind"] in kinds and v["description"]
        assert getattr(d, v["name"]) == v["start"]
    for required in ("wind_model", "wind_equivalent_rudder", "gust_covariance",
                     "gust_sample_time", "wind_speed", "wind_direction", "wave_model",
                     "wave_filter_numerator", "wave_noise_covariance", "wave_sample_time",
                     "wave_gain", "wave_damping_coefficient", "wave_stiffness_coefficient",
                     "wave_spectrum", "sea_state", "significant_wave_height",
                     "wave_direction", "wave_components", "current_speed",
                     "current_direction", "seed", "ship_length", "ship_breadth",
                     "ship_draft", "ship_speed", "rudder_area", "lateral_windage_area",
                     "frontal_windage_area", "rho_water", "rho_air", "heading",
                     "disturbance_rudder", "heading_disturbance", "relative_wind_speed",
                     "relative_wind_angle", "wave_elevation", "wind_yaw_moment",
                     "wave_yaw_moment", "current_yaw_moment", "wind_force_x",
                     "wind_force_y", "current_velocity_north", "current_velocity_east"):
        assert required in names
    assert Disturbances.VARIABLES is VARIABLES


BAD = [
    ("gust_covariance", float("nan")), ("gust_covariance", -1e-4),
    ("wave_noise_covariance", -1.0), ("gust_sample_time", 0.0),
    ("wave_sample_time", -0.5), ("wind_model", "gale"), ("wave_model", "tsunami"),
    ("wave_filter_numerator", "s2"), ("wave_spectrum", "jonswap"),
    ("wave_frequency", "x"), ("sea_state", 10), ("sea_state", -1), ("sea_state", 2.5),
    ("wave_components", 0), ("wind_speed", -3.0), ("wind_direction", float("nan")),
    ("ship_length", 0.0), ("rho_air", float("inf")), ("seed", -5), ("gust_seed", -2),
    ("significant_wave_height", float("nan")), ("rudder_moment_constant", 0.0),
    ("current_speed", -1.0), ("wave_gain", float("nan")),
]


@pytest.mark.parametrize("name, value", BAD)
def test_bad_parameters_raise(name, value):
    d = Disturbances()
    setattr(d, name, value)
    with pytest.raises(ParameterError) as info:
        d.initialize(0.0)
    assert info.value.name == name


def test_zero_ship_speed_rejected_only_when_needed():
    Disturbances(ship_speed=0.0).initialize(0.0)  # paper model needs no speed
    with pytest.raises(ParameterError) as info:
        Disturbances(ship_speed=0.0, wave_model="spectral").initialize(0.0)
    assert info.value.name == "ship_speed"
