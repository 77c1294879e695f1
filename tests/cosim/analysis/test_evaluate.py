"""The metric kinds: one table of keys (core.metric_kinds) and one evaluator per kind
(analysis.evaluate), which must name the same kinds."""
from __future__ import annotations

import pytest

from cosim.analysis.evaluate import EVALUATORS, headline
from cosim.core.metric_kinds import HEADLINE, METRIC_KEYS, METRIC_KINDS


def test_every_metric_kind_has_an_evaluator_and_every_evaluator_a_kind():
    assert EVALUATORS.keys() == METRIC_KINDS.keys() == METRIC_KEYS.keys() == HEADLINE.keys()


def test_the_headline_keeps_the_table_order_and_skips_what_a_run_did_not_give():
    results = {"zigzag": {"period_s": 3.0, "first_overshoot_deg": 1.5, "other": 0.0}}
    assert headline(results) == [("zigzag", "first_overshoot_deg", 1.5), ("zigzag", "period_s", 3.0)]


def test_course_keeping_from_rows_at_every_steering_instant_equals_the_undecimated_one(tmp_path, fmus_dir):
    from cosim.analysis.evaluate import evaluate
    from cosim.core.recorder import read_csv
    from tests.support.scenarios import build_scenario, loop_dict, run
    got = {}
    for decimation in (1, 40):
        data = loop_dict(stop_time=60.0)
        data["logging"]["decimation"] = decimation
        data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order"}}
        scenario = build_scenario(data)
        sim = run(data, fmus_dir, tmp_path / str(decimation))
        got[decimation] = evaluate(scenario, read_csv(sim.result_csv))["course_keeping"]
    for key in ("J_deg2", "steering_operations", "rudder_changes", "integral_delta_sq_rad2s"):
        assert got[40][key] == pytest.approx(got[1][key], rel=1e-12), key


def setpoint_loop(events, **spec):
    from tests.support.scenarios import build_scenario, loop_dict
    data = loop_dict(stop_time=600.0)
    data["events"] = events
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order", **spec}}
    return build_scenario(data)


def deg_event(time, degrees):
    return {"time": time, "set": {"autopilot.heading_setpoint": {"value": degrees, "unit": "deg"}}}


def test_course_keeping_takes_the_set_point_from_the_events_and_measures_the_first_changes_segment():
    import math

    import numpy as np

    from cosim.analysis.evaluate import evaluate, setpoint_notes
    t = np.arange(0.0, 600.0 + 1e-9, 0.1)
    # a first-order heading: 50 deg reached with tau 30 s, then 20 deg from 300 s
    psi = np.where(t < 300.0, 50.0 * (1 - np.exp(-t / 30.0)), 20.0 + 30.0 * np.exp(-(t - 300.0) / 30.0))
    columns = {"time": t, "ship.heading": np.radians(psi), "autopilot.rudder_order": 0 * t}
    scenario = setpoint_loop([deg_event(0.0, 50.0), deg_event(300.0, 20.0)])
    r = evaluate(scenario, columns)["course_keeping"]
    assert r["change_time_s"] == 0.0 and r["change_deg"] == pytest.approx(50.0)
    assert r["settling_time_s"] == pytest.approx(30.0 * math.log(50.0 / 2.0), abs=0.05)
    settled = 30.0 * math.log(25.0)  # e = 50 exp(-t/30) deg from there to the window's end at 300 s
    rms = math.sqrt(2500.0 * 15.0 * (math.exp(-2 * settled / 30) - math.exp(-20.0)) / (300.0 - settled))
    assert r["heading_rms_deg"] == pytest.approx(rms, rel=2e-3)  # 0.543 deg, not the 20 deg segment's
    note, = setpoint_notes(scenario)
    assert "changes at 300 s (to 20 deg)" in note and "[0, 300) s" in note
    explicit = setpoint_loop([deg_event(0.0, 50.0), deg_event(300.0, 20.0)], setpoint_deg=50.0)
    assert "20 deg at 300 s" in setpoint_notes(explicit)[0]


@pytest.mark.parametrize("events, words", [
    ([{"time": 0.0, "set": {"autopilot.heading_setpoint": 0.87}}], "plain number"),
    ([deg_event(0.0, 50.0), {"when": {"variable": "ship.heading", "above": 0.1},
                             "set": {"autopilot.heading_setpoint": {"value": 20.0, "unit": "deg"}}}],
     "conditional event"),
    ([deg_event(0.0, 50.0), {"time": 0.0, "set": {"ship.other_setpoint": 1.0}}], "2 set points"),
])
def test_a_set_point_the_metrics_cannot_read_from_the_events_is_refused_before_the_run(events, words):
    from cosim.errors import ScenarioError
    with pytest.raises(ScenarioError, match="metrics.course_keeping") as info:
        setpoint_loop(events)
    assert words in str(info.value) and "setpoint_deg" in str(info.value)
    setpoint_loop(events, setpoint_deg=50.0)  # an explicit set point: accepted
