"""Fuzzy gain scheduler: rule tables, fast path vs skfuzzy.control, timings (printed)."""
import time

import numpy as np
import pytest

from components.models import fuzzy_gains as fg
from components.models.fuzzy_tables import DKI_TABLE, LABELS, TABLES, table_indices

# Largest |fast - ControlSystem| allowed per output on the test grid, at the default
# resolution (50 intervals between vertices). The only difference is that ControlSystem
# adds the cut crossing points to the output universe; measured 3.4e-4 / 6.3e-6 / 9.2e-4
# (dKp / dKi / dKd) on this grid and up to ~2e-3 / 3.4e-5 / 2e-3 on others tried; the
# tolerances leave a margin of ~2.5 over the worst seen.
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")  # skfuzzy np.maximum(a, b, out)

TOLERANCE = {"dKp": 5e-3, "dKi": 1.5e-4, "dKd": 5e-3}


@pytest.fixture(scope="module")
def scheduler():
    return fg.FuzzyGainScheduler()


@pytest.fixture(scope="module")
def control_system():
    from skfuzzy import control as ctrl

    t = time.perf_counter()
    cs = fg.build_control_system()
    build = time.perf_counter() - t
    print(f"\n[bench] skfuzzy ControlSystem build: {build * 1e3:.0f} ms")
    return cs, ctrl.ControlSystemSimulation(cs)


def test_tables_shape_and_pd_reading():
    for name, tab in TABLES.items():
        assert len(tab) == 7 and all(len(row) == 7 for row in tab), name
        assert all(cell in LABELS for row in tab for cell in row), name
    # table 4.2 row PS, column NS: "PD" in the paper, read as PS (symmetric with row NS)
    assert DKI_TABLE[4][2] == "PS" and DKI_TABLE[2][2] == "PS"
    assert DKI_TABLE[4] == DKI_TABLE[2]


def test_grids_contain_vertices():
    for lo, hi in [fg.E_RANGE, fg.EC_RANGE] + list(fg.OUTPUT_RANGES.values()):
        x = fg.universe(lo, hi, 7)
        assert x.size == 6 * 7 + 1 and x[0] == lo and x[-1] == hi
        assert set(fg.set_vertices(lo, hi)) <= set(x.tolist())
        assert fg.set_vertices(lo, hi)[3] == 0.0
        mf = fg.memberships(x, lo, hi)
        np.testing.assert_allclose(mf.sum(axis=0), 1.0, atol=1e-12)  # partition of unity


@pytest.mark.parametrize("name", ["dKp", "dKi", "dKd"])
def test_rule_table_at_set_centres(scheduler, name):
    """At the centres of e set i and ec set j exactly one rule fires with degree 1,
    so the output is the centroid of the full output set table[i][j]."""
    k = fg.OUTPUT_NAMES.index(name)
    lo, hi = fg.OUTPUT_RANGES[name]
    tab = table_indices(TABLES[name])
    e_c = fg.set_vertices(*fg.E_RANGE)
    ec_c = fg.set_vertices(*fg.EC_RANGE)
    for i in range(7):
        for j in range(7):
            a, b, c = fg.triangle_params(lo, hi)[tab[i][j]]
            expected = (a + b + c) / 3.0  # triangle / half-triangle centroid
            got = scheduler.evaluate(e_c[i], ec_c[j])[k]
            assert got == pytest.approx(expected, abs=1e-9 * (hi - lo)), (name, LABELS[i], LABELS[j])


def test_centroid_matches_skfuzzy_defuzz(scheduler):
    import skfuzzy

    for e_q, ec_q in [(1.3, -0.27), (-3.7, 0.11), (5.5, 0.95), (0.2, 0.05)]:
        agg = scheduler.aggregate_full(e_q, ec_q)
        ref = [skfuzzy.defuzz(scheduler.output_universes[k], agg[k], "centroid") for k in range(3)]
        np.testing.assert_allclose(scheduler.evaluate(e_q, ec_q), ref, rtol=1e-12, atol=1e-12)


def test_inputs_outside_universe_are_clipped(scheduler):
    assert scheduler.evaluate(9.0, -4.0) == pytest.approx(scheduler.evaluate(6.0, -1.0))
    assert scheduler.evaluate(-100.0, 0.3) == pytest.approx(scheduler.evaluate(-6.0, 0.3))


def test_fast_path_vs_control_system(scheduler, control_system):
    _, sim = control_system
    es = np.linspace(-6.0, 6.0, 13)  # vertices (even) and mid-points between them (odd)
    ecs = np.linspace(-1.0, 1.0, 11)  # mostly off the vertices (spacing 1/3)
    ecs[1:-1] += 0.013  # shift off any vertex
    grid = [(float(e), float(ec)) for e in es for ec in ecs] + [(6.7, -1.2)]  # + one clipped
    fast = np.array([scheduler.evaluate(e, ec) for e, ec in grid])
    t = time.perf_counter()
    ref = np.array([fg.control_system_evaluate(sim, e, ec) for e, ec in grid])
    t_ref = (time.perf_counter() - t) / len(grid)
    n = 2000
    t = time.perf_counter()
    for _ in range(n // len(grid) + 1):
        for e, ec in grid:
            scheduler.evaluate(e, ec)
    t_fast = (time.perf_counter() - t) / ((n // len(grid) + 1) * len(grid))
    diff = np.abs(fast - ref).max(axis=0)
    print(f"\n[bench] {len(grid)} points: ControlSystem {t_ref * 1e3:.1f} ms/eval, "
          f"fast path {t_fast * 1e6:.1f} us/eval ({t_ref / t_fast:.0f}x)")
    for k, name in enumerate(fg.OUTPUT_NAMES):
        print(f"[bench] max |fast - ControlSystem| {name}: {diff[k]:.3g} (tolerance {TOLERANCE[name]:g})")
    for k, name in enumerate(fg.OUTPUT_NAMES):
        assert diff[k] < TOLERANCE[name], name


def test_resolution_converges():
    """Finer grids bring the fixed-grid centroid to the exact (continuous) value."""
    coarse = fg.FuzzyGainScheduler(5).evaluate(1.3, -0.27)
    fine = fg.FuzzyGainScheduler(400).evaluate(1.3, -0.27)
    mid = fg.FuzzyGainScheduler(50).evaluate(1.3, -0.27)
    assert np.all(np.abs(np.subtract(mid, fine)) <= np.abs(np.subtract(coarse, fine)) + 1e-12)
