"""The interim main job: the three FMUs in one closed loop through fmpy, the paper's
chapter-5 course change (50 deg), steering every 6 s and every 8 s."""
import math
import sys

import pytest

from tests.support import REPO

sys.path.insert(0, str(REPO / "examples"))
import closed_loop


@pytest.fixture(scope="module")
def runs(built_fmus, tmp_path_factory):
    fmus = built_fmus["ShipPlant"].parent
    out = {}
    for step in (6.0, 8.0):
        folder = tmp_path_factory.mktemp(f"loop_{int(step)}")
        assert closed_loop.main(["--fmus", str(fmus), "--out", str(folder),
                                 "--steering-step", str(step)]) == 0
        out[step] = dict(closed_loop.LAST_RUN, folder=folder)
    return out


def test_files_are_written(runs):
    for run in runs.values():
        assert (run["folder"] / "closed_loop.csv").stat().st_size > 10_000
        assert (run["folder"] / "closed_loop.png").stat().st_size > 10_000


def test_steering_operations_match_the_paper(runs):
    # 1000 s: 167 instants at 6 s and 126 at 8 s, t = 0 included (paper: about 167 and 125)
    assert runs[6.0]["metrics"]["steering_operations"] == 167
    assert runs[8.0]["metrics"]["steering_operations"] == 126


def test_the_course_change_rises_in_a_few_hundred_seconds_and_stays_near_the_course(runs):
    """Paper: both settle in about 200 s. Measured: 50 deg reached at 261 s (6 s) and 264 s (8 s)."""
    for step, run in runs.items():
        times = [r[0] for r in run["rows"]]
        heading = [math.degrees(r[1]) for r in run["rows"]]
        reached = next(t for t, h in zip(times, heading) if h >= 50.0)
        assert 150.0 < reached < 300.0, f"steering {step} s reaches 50 deg at {reached} s"  # 261-264 s
        overshoot = max(heading) - 50.0
        assert overshoot < 5.0, f"steering {step} s overshoots by {overshoot:.2f} deg"
        late = [h for t, h in zip(times, heading) if t >= 300.0]
        assert max(abs(h - 50.0) for h in late) < 4.0


def test_energy_J_is_close_to_the_papers(runs):
    """J = sum of delta_k^2 (deg^2): paper 6127.88 (6 s) and 4430.05 (8 s)."""
    j6, j8 = runs[6.0]["metrics"]["energy_J"], runs[8.0]["metrics"]["energy_J"]
    i6, i8 = (runs[s]["metrics"]["rudder_order_integral_sq"] for s in (6.0, 8.0))
    print(f"J(6 s) = {j6:.1f}, J(8 s) = {j8:.1f} (paper 6127.88, 4430.05); "
          f"integral delta^2 dt: {i6:.3f} vs {i8:.3f} rad^2 s")
    assert j8 < j6
    assert j6 == pytest.approx(6127.88, rel=0.20)
    assert j8 == pytest.approx(4430.05, rel=0.20)
