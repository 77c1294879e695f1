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
