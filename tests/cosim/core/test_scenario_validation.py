"""cosim.core.scenario: a scenario file is refused before anything runs, with a message that
names the file and the key (from_dict for data, load for TOML files)."""
from __future__ import annotations

import pytest

from cosim.core import scenario as scenario_mod
from cosim.core.scenario import ScenarioError
from tests.support.scenarios import build_scenario, loop_dict, ship_alone_dict, write_toml

SOURCE = "scenarios/under_test.toml"


def refused(data: dict) -> str:
    with pytest.raises(ScenarioError) as info:
        scenario_mod.from_dict(data, SOURCE)
    text = str(info.value)
    assert SOURCE in text, text
    return text


def test_the_reference_data_is_valid():
    sc = scenario_mod.from_dict(loop_dict(), SOURCE)
    assert sc.ticks == 300 and sc.algorithm == "jacobi"
    assert [c.source for c in sc.connections][0] == "autopilot.rudder_order"


def test_the_repository_scenarios_load():
    from tests.support import REPO
    for name in ("course_change", "steering_step"):
        sc = scenario_mod.load(REPO / "scenarios" / f"{name}.toml")
        assert sc.name == name and sc.source.name == f"{name}.toml"
        assert sc.step == 0.1 and sc.ticks == round(sc.stop_time / 0.1) and "ship" in sc.components


def test_malformed_toml_names_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('name = "x"\nstop_time = = 3\n')
    with pytest.raises(ScenarioError, match="not valid TOML") as info:
        scenario_mod.load(path)
    assert str(path) in str(info.value)


def test_missing_file_and_binary_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        scenario_mod.load(tmp_path / "nope.toml")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(ScenarioError) as info:
        scenario_mod.load(binary)
    assert str(binary) in str(info.value)


def test_unknown_key_is_named_with_the_file(tmp_path):
    data = loop_dict()
    data["stop_tim"] = 30.0
    text = refused(data)
    assert "unknown key 'stop_tim'" in text
    # through a TOML file: the message names that file
    path = write_toml(tmp_path / "typo.toml", data)
    with pytest.raises(ScenarioError) as info:
        scenario_mod.load(path)
    assert str(path) in str(info.value) and "'stop_tim'" in str(info.value)


def test_unknown_nested_key_gives_its_full_path():
    data = loop_dict()
    data["components"]["ship"]["fmuu"] = "x.fmu"
    assert "unknown key 'components.ship.fmuu'" in refused(data)
    data = loop_dict()
    data["connections"][2]["too"] = "ship.x"
    assert "unknown key 'connections[2].too'" in refused(data)


def test_missing_key():
    data = loop_dict()
    del data["stop_time"]
    assert "missing key 'stop_time'" in refused(data)
    data = loop_dict()
    del data["components"]["ship"]["fmu"]
    assert "missing key 'components.ship.fmu'" in refused(data)
    data = loop_dict()
    del data["connections"][0]["to"]
    assert "missing key 'connections[0].to'" in refused(data)


@pytest.mark.parametrize("key,value,shown", [
    ("step", "abc", "'abc'"),
    ("stop_time", [1, 2], "[1, 2]"),
    ("algorithm", "rk4", "'rk4'"),
])
def test_wrong_type_or_value_names_the_key_and_the_value(key, value, shown):
    data = loop_dict()
    data[key] = value
    text = refused(data)
    assert f"key '{key}'" in text and shown in text


def test_wrong_nested_type():
    data = loop_dict()
    data["logging"]["decimation"] = 1.5
    assert "key 'logging.decimation'" in refused(data)
    data = loop_dict()
    data["components"]["ship"]["step"] = -0.1
    assert "key 'components.ship.step'" in refused(data)


@pytest.mark.parametrize("stop_time,step", [(30.05, 0.1), (1.0, 0.3), (10.0, 4.0)])
def test_stop_time_must_be_a_whole_number_of_steps(stop_time, step):
    text = refused(loop_dict(stop_time, step))
    assert "stop_time" in text and "not a whole number of steps" in text


@pytest.mark.parametrize("stop_time,step", [(0.3, 0.1), (1000.0, 0.1), (0.7, 0.1), (30.0, 0.01)])
def test_float_quotients_close_to_whole_are_accepted(stop_time, step):
    sc = scenario_mod.from_dict(loop_dict(stop_time, step), SOURCE)
    assert sc.ticks == round(stop_time / step)


@pytest.mark.parametrize("order", [[], ["ship", "autopilot"], ["ship", "ship", "autopilot"],
                                   ["ship", "autopilot", "disturbances", "wind"]])
def test_gauss_seidel_needs_a_complete_order(order):
    data = loop_dict(algorithm="gauss_seidel", order=order)
    text = refused(data)
    assert "gauss_seidel" in text and "'order'" in text


def test_gauss_seidel_with_a_complete_order_is_accepted():
    sc = scenario_mod.from_dict(loop_dict(algorithm="gauss_seidel", order=["ship", "autopilot", "disturbances"]),
                                SOURCE)
    assert sc.order == ["ship", "autopilot", "disturbances"]


def test_event_after_stop_time():
    data = loop_dict(30.0)
    data["events"].append({"time": 30.1, "set": {"ship.K": 0.1}})
    text = refused(data)
    assert "after stop_time" in text and "30.1" in text
    data["events"][-1]["time"] = -1.0
    assert "key 'events[1].time'" in refused(data)


@pytest.mark.parametrize("bad", ["ship", ".heading", "ship.", ""])
def test_bad_dotted_names_in_connections(bad):
    data = loop_dict()
    data["connections"][3]["to"] = bad
    text = refused(data)
    assert "key 'connections[3].to'" in text and "'component.variable'" in text and repr(bad) in text


def test_bad_dotted_names_elsewhere():
    data = loop_dict()
    data["logging"]["variables"].append("heading")
    assert "key 'logging.variables'" in refused(data)
    data = loop_dict()
    data["events"][0]["set"] = {"heading_setpoint": 1.0}
    assert "key 'events[0].set'" in refused(data)
    data = loop_dict()
    data["events"][0]["set"] = {}
    assert "at least one variable" in refused(data)
    data = loop_dict()
    data["components"]["sh.ip"] = {"fmu": "x.fmu"}
    assert "'sh.ip'" in refused(data)


def test_every_problem_of_a_file_is_reported_at_once():
    data = loop_dict()
    data["stop_tim"] = 1.0
    data["step"] = "fast"
    del data["name"]
    text = refused(data)
    assert "'stop_tim'" in text and "key 'step'" in text and "missing key 'name'" in text
    assert len(text.splitlines()) == 3


def test_a_misspelt_metric_key_is_refused():
    import numpy as np

    from cosim.analysis import evaluate
    data = loop_dict(stop_time=10.0)
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order",
                                          "setpoint_dge": 50.0}}
    try:
        sc = scenario_mod.from_dict(data, SOURCE)
    except ScenarioError as error:
        assert "setpoint_dge" in str(error)
        return
    t = np.arange(101) * 0.1
    columns = {"time": t, "ship.heading": np.radians(50.0) * np.minimum(t / 5.0, 1.0),
               "autopilot.rudder_order": np.zeros_like(t)}
    with pytest.raises(Exception, match="setpoint_dge"):
        evaluate.evaluate(sc, columns)


def test_variant_parameters_survive_a_component_replacement():
    data = loop_dict()
    data["variants"] = [{"label": "C ship",
                         "components": {"ship": {"fmu": "/somewhere/LinearNomotoShip.fmu",
                                                 "parameters": {"U": 5.0}}},
                         "parameters": {"ship.K_gain": 0.05, "autopilot.kp": 2.0}}]
    sc = scenario_mod.from_dict(data, SOURCE)
    case = sc.with_variant(sc.variants[0])
    assert case.components["autopilot"].parameters["kp"] == 2.0  # a kept component: fine
    assert case.components["ship"].fmu == "/somewhere/LinearNomotoShip.fmu"
    assert case.components["ship"].parameters.get("U") == 5.0
    assert case.components["ship"].parameters.get("K_gain") == 0.05, case.components["ship"].parameters


def test_variant_changes_are_applied_and_validated():
    data = loop_dict()
    data["variants"] = [{"label": "6 s / K", "steering_step": 6.0, "parameters": {"ship.K": 0.1}},
                        {"label": "bad", "steering_step": 6.0,
                         "events": [{"time": 99.0, "set": {"ship.K": 0.1}}]}]
    sc = scenario_mod.from_dict(data, SOURCE)
    case = sc.with_variant(sc.variants[0])
    assert case.name == "loop_6_s___k" and case.steering.step == 6.0
    assert case.components["ship"].parameters == {"K": 0.1}
    assert sc.steering.step == 8.0 and sc.components["ship"].parameters == {}  # the original untouched
    with pytest.raises(ScenarioError, match="after stop_time") as info:
        sc.with_variant(sc.variants[1])
    assert "variant 'bad'" in str(info.value)


@pytest.mark.parametrize("key", ["stop_time", "step"])
def test_infinite_numbers_are_refused(key):
    with pytest.raises(ScenarioError, match=key):
        build_scenario(ship_alone_dict(**{key: float("inf")}))


@pytest.mark.parametrize("variables", [["ship.heading", "ship.heading"],
                                       {"time": "ship.heading"}])
def test_logging_columns_are_unique_and_not_time(variables):
    data = ship_alone_dict()
    data["logging"] = {"variables": variables}
    with pytest.raises(ScenarioError):
        build_scenario(data)


def test_a_compare_signal_a_variant_does_not_log_is_refused_naming_its_index_and_the_close_column():
    data = ship_alone_dict()
    data["variants"] = [{"label": "a"}, {"label": "b", "logging": {"variables": ["ship.heading"]}}]
    data["compare"] = {"reference": "a", "signals": ["ship.heading", "ship.yaw_rat"], "abs_tol": 1e-6}
    text = refused(data)
    assert "compare.signals[1]" in text and "'ship.yaw_rat'" in text and "did you mean 'ship.yaw_rate'" in text
    data["compare"]["signals"] = ["ship.heading", "ship.yaw_rate"]  # b logs no yaw rate
    assert "variant 'b'" in refused(data)
    data["compare"]["signals"] = ["ship.heading"]
    scenario_mod.from_dict(data, SOURCE)


@pytest.mark.parametrize("decimation", [7, 100])
def test_course_keeping_with_logged_rows_that_miss_steering_instants_is_refused(decimation):
    data = loop_dict()
    data["logging"]["decimation"] = decimation
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order"}}
    text = refused(data)
    assert f"logging.decimation = {decimation}" in text and "metrics.course_keeping" in text
    assert "steering.step = 8 s" in text and "(1, 2, 4, 5, 8, 10, 16, 20, 40, 80)" in text


def test_course_keeping_with_logged_rows_at_every_steering_instant_is_accepted():
    data = loop_dict()
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order"}}
    for decimation in (1, 4, 80):
        data["logging"]["decimation"] = decimation
        scenario_mod.from_dict(data, SOURCE)
    data["logging"]["decimation"] = 1000  # no course_keeping: any decimation
    data["metrics"] = {}
    scenario_mod.from_dict(data, SOURCE)
