"""Wind (eq. 23-24, chapter 5): conventions and the paper's 0.95 deg case."""
import math

import pytest

from components.models import wind


def test_beaufort_table():
    assert wind.beaufort_wind_speed(6) == pytest.approx(12.3)
    assert wind.beaufort_wind_speed(0) == pytest.approx(0.1)
    assert wind.beaufort_wind_speed(12) == 32.7
    speeds = [wind.beaufort_wind_speed(f) for f in range(13)]
    assert speeds == sorted(speeds)
    with pytest.raises(ValueError):
        wind.beaufort_wind_speed(13)


def test_relative_wind_conventions():
    # ship at rest, heading north, wind from the east -> from starboard (+90 deg)
    vr, phi = wind.relative_wind(10.0, math.pi / 2, 0.0, 0.0)
    assert vr == pytest.approx(10.0) and phi == pytest.approx(math.pi / 2)
    # no wind, moving ship: head wind of the ship's speed
    vr, phi = wind.relative_wind(0.0, 0.0, 1.0, 9.0)
    assert vr == pytest.approx(9.0) and phi == pytest.approx(0.0, abs=1e-12)
    # head wind adds
    vr, phi = wind.relative_wind(10.0, 0.3, 0.3, 9.0)
    assert vr == pytest.approx(19.0) and phi == pytest.approx(0.0, abs=1e-12)


def test_load_signs():
    X, Y, N = wind.wind_loads(20.0, 0.0, 1.225, 450.0, 2000.0, 189.0)
    assert X < 0 and Y == pytest.approx(0.0, abs=1e-6) and N == pytest.approx(0.0, abs=1e-3)
    X, Y, N = wind.wind_loads(20.0, math.pi / 4, 1.225, 450.0, 2000.0, 189.0)
    assert Y < 0 and N < 0  # from starboard bow: pushed to port, bow to port
    X, Y, N = wind.wind_loads(20.0, math.pi / 2, 1.225, 450.0, 2000.0, 189.0)
    assert Y == pytest.approx(-0.5 * 1.225 * 2000.0 * 400.0 * 0.9)


def test_gust_std_eq24():
    s = wind.gust_moment_std(20.0, math.pi / 4, 12.0, 1.225, 2000.0, 189.0)
    assert s == pytest.approx(1.225 * 20.0 * 2000.0 * 189.0 * 0.2 * 12.0 * 0.1)


def test_paper_chapter5_case_magnitude():
    # Beaufort 6, wind from 100 deg, course 50 deg, 17.5 kn: the force model with the
    # default windage areas gives |delta_eq| ~ 0.94 deg (the text states 0.95 deg)
    U = 17.5 * 1852 / 3600
    vr, phi = wind.relative_wind(wind.beaufort_wind_speed(6), math.radians(100),
                                 math.radians(50), U)
    _, _, N = wind.wind_loads(vr, phi, 1.225, 450.0, 2000.0, 189.0)
    d = wind.equivalent_rudder(N, wind.rudder_moment_derivative(1025.0, 189.0, 38.0, U))
    assert abs(math.degrees(d)) == pytest.approx(0.95, abs=0.05)
