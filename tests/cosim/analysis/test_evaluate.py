"""The metric kinds: one table of keys (core.metric_kinds) and one evaluator per kind
(analysis.evaluate), which must name the same kinds."""
from __future__ import annotations

from cosim.analysis.evaluate import EVALUATORS, headline
from cosim.core.metric_kinds import HEADLINE, METRIC_KEYS, METRIC_KINDS


def test_every_metric_kind_has_an_evaluator_and_every_evaluator_a_kind():
    assert EVALUATORS.keys() == METRIC_KINDS.keys() == METRIC_KEYS.keys() == HEADLINE.keys()


def test_the_headline_keeps_the_table_order_and_skips_what_a_run_did_not_give():
    results = {"zigzag": {"period_s": 3.0, "first_overshoot_deg": 1.5, "other": 0.0}}
    assert headline(results) == [("zigzag", "first_overshoot_deg", 1.5), ("zigzag", "period_s", 3.0)]
