"""libcosim (OSP's C++ engine, through libcosimpy) runs our exports: course_change as an
OSP configuration and as an SSP archive, compared signal by signal with our master.

Measured (tools/cross_engine_report.py, 3000 s): heading 1.7e-15 rad, rudder order
1.5e-14 rad, positions 2.2e-10 m, every other logged variable below 1e-11, the same
from the OSP configuration and from the SSP archive. libcosim's time is integer
nanoseconds (no accumulated-time drift), and like our master it samples the outputs
right after each step (before the exchange), so even the direct-feedthrough output
ship.heading_measured agrees (ecos reads it after the exchange: 8e-4 rad). Multi-rate:
libcosim passes a slower component's outputs on at its communication points (our
output_visibility 'communication_point'), unlike ecos ('after_step').
"""
import numpy as np
import pytest

from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.interop import engines
from tests.support.interop import c_ship_case, course_change, with_current

pytest.importorskip("libcosimpy")
STOP = 1000.0
ANGLES = {"ship.heading", "ship.heading_measured", "ship.yaw_rate", "ship.rudder_angle", "autopilot.rudder_order",
          "disturbances.disturbance_rudder", "disturbances.heading_disturbance"}


def tolerance(column, values):
    """1e-12 rad (rad/s) on angles, else 1e-12 of the signal's range (at least 1e-12)."""
    return 1e-12 if column in ANGLES else 1e-12 * max(1.0, float(np.max(np.abs(values))))


@pytest.mark.parametrize("engine", ["libcosim (OSP)", "libcosim (SSP)"])
def test_libcosim_runs_course_change_like_our_master(fmus, tmp_path, engine):
    sc = course_change(STOP)
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "ours").result_csv)
    theirs = engines.ENGINES[engine](sc, fmus, tmp_path)
    assert np.array_equal(theirs["time"].round(9), ours["time"].round(9))
    columns = [c for c, _, _ in sc.logging.columns()]
    assert set(columns) <= set(theirs)
    for column in columns:
        deviation = np.max(np.abs(theirs[column] - ours[column]))
        print(f"{engine} {column}: {deviation:.3g}")
        assert deviation <= tolerance(column, ours[column]), (column, deviation)
    assert np.ptp(ours["ship.heading"]) > 0.8  # the course change happened
    assert theirs["autopilot.steering_operations"][-1] == ours["autopilot.steering_operations"][-1] > 100


def test_libcosim_follows_the_group_connection(fmus, tmp_path):
    """The current velocity goes through a VariableGroupConnection (LinearVelocity,
    north/east) that libcosim expands from the OspModelDescriptions: the drift agrees."""
    sc = with_current(300.0)
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "ours").result_csv)
    theirs = engines.run_libcosim_osp(sc, fmus, tmp_path)
    still = read_csv(simulation.run(course_change(300.0), fmus=fmus, out=tmp_path / "still").result_csv)
    assert np.max(np.abs(ours["ship.position_east"] - still["ship.position_east"])) > 10.0
    for column in ("ship.position_north", "ship.position_east", "ship.heading"):
        assert np.max(np.abs(theirs[column] - ours[column])) <= tolerance(column, ours[column]), column


def test_libcosim_converts_units_and_steps_multi_rate_like_our_master(fmus, tmp_path):
    """The C ship in degrees (five LinearTransformation functions) with a 0.5 s autopilot.
    libcosim passes the slow autopilot's order on at its communication points: our
    master's output_visibility 'communication_point' (the default). With 'after_step'
    (what ecos does) the heading differs by about 0.16 deg over 300 s."""
    runs = {v: read_csv(simulation.run(c_ship_case(300.0, v), fmus=fmus, out=tmp_path / v).result_csv)
            for v in ("communication_point", "after_step")}
    ours = runs["communication_point"]
    for run in (engines.run_libcosim_osp, engines.run_libcosim_ssp):
        theirs = run(c_ship_case(300.0), fmus, tmp_path)
        deviation = np.max(np.abs(np.radians(theirs["ship.psi_deg"] - ours["ship.psi_deg"])))
        print(f"{run.__name__}: C ship heading deviation {deviation:.3g} rad")
        assert deviation < 1e-12
        assert np.max(np.abs(theirs["autopilot.rudder_order"] - ours["autopilot.rudder_order"])) < 1e-12
        other = np.max(np.abs(np.radians(theirs["ship.psi_deg"] - runs["after_step"]["ship.psi_deg"])))
        assert other > 1e-3, other  # the other visibility is measurably different
    held = np.diff(ours["autopilot.rudder_order"][:60])
    assert np.count_nonzero(held) <= 12  # the order changes at the 0.5 s steps only
