"""The interim main job: the three FMUs in one closed loop through fmpy, the paper's
chapter-5 course change (50 deg), steering every 6 s and every 8 s."""
import math
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples"))
import closed_loop  # noqa: E402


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


def test_the_course_change_settles(runs):
    for step, run in runs.items():
        heading = [math.degrees(r[1]) for r in run["rows"] if r[0] >= 300.0]
        assert max(abs(h - 50.0) for h in heading) < 5.0, f"steering {step} s does not settle"
        rudder = [abs(math.degrees(r[3])) for r in run["rows"]]
        assert max(rudder) <= 35.0 + 1e-9


def test_eight_second_steering_saves_energy(runs):
    """The paper's headline: J = sum delta_k^2 is lower with 8 s than with 6 s."""
    j6, j8 = runs[6.0]["metrics"]["energy_J"], runs[8.0]["metrics"]["energy_J"]
    print(f"J(6 s) = {j6:.1f}, J(8 s) = {j8:.1f} (paper: 6127.88 and 4430.05)")
    assert j8 < j6
    assert 1000.0 < j8 < 20000.0  # same order as the paper's 4430, not a limit cycle
