"""Fuzzed scenarios: whatever a scenario file or dict holds, the master refuses it with a
ScenarioError naming the source (and a key or component), or accepts it; the command
line answers exit code 2 without a traceback.

(a) random bytes / random text / random TOML as a scenario file -> ``scenario.load``;
(b) random mutations of valid scenario dicts -> ``scenario.from_dict`` + ``system.build``;
(c) ``python -m cosim.cli run FILE`` on a few fuzzed files -> exit 2, no traceback.

The random numbers of (b) are kept to moderate magnitudes (|x| <= 1e6, plus 0, -0,
+-inf, nan, 1e-9; integers within TOML's 64 bit): numbers whose tick counts or
conversions overflow a float are a known bug, shown by the xfail tests at the end
(``test_overflowing_*``) instead of making every fuzz run fail.
"""
from __future__ import annotations

import copy
import math
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cosim.core import scenario as scenario_mod
from cosim.core import system as system_mod
from cosim.core.scenario import ScenarioError
from tests.support.cli import nfad, nfad_inline
from tests.support.scenarios import loop_dict, ship_alone_dict, to_toml, write_toml

# CI runs a fixed set of examples (derandomize: the same every run, no flaky CI); set
# NFAD_FUZZ_RANDOM=1 to explore new ones (what found the bugs listed in the notes)
_FIXED = os.environ.get("NFAD_FUZZ_RANDOM") is None
FUZZ = settings(max_examples=150, deadline=None, database=None, derandomize=_FIXED,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
FEW = settings(max_examples=8, deadline=None, database=None, derandomize=_FIXED,
               suppress_health_check=[HealthCheck.function_scoped_fixture])

# tokens at least one of which every ScenarioError message must contain (a key or a component)
KEY_TOKENS = ("key '", "components.", "connections[", "events[", "logging.", "metrics.", "steering",
              "order", "stop_time", "start_time", "step", "component", "variable", "variants",
              "compare", "references", "name")


# ---------------------------------------------------------------------------- base scenarios
def rich_loop() -> dict:
    """The course_change loop with most features of the format in use (valid)."""
    data = loop_dict(stop_time=24.0)
    data["components"]["disturbances"]["parameters"] = {"seed": 7, "wind_speed": {"value": 20.0, "unit": "kn"}}
    data["components"]["ship"]["parameters"] = {"nonlinear_term": "listing",
                                                "rudder_limit": {"value": 35, "unit": "deg"}, "T": 60.0}
    data["components"]["autopilot"]["step"] = 0.2
    data["events"].append({"when": {"variable": "ship.heading", "above": {"value": 10.0, "unit": "deg"}},
                           "set": {"autopilot.heading_setpoint": {"value": 40.0, "unit": "deg"}}})
    data["events"].append({"time": 12.0, "set": {"ship.T": 70.0}})
    data["logging"] = {"variables": {"heading_deg": {"variable": "ship.heading", "unit": "deg"},
                                     "rudder": "autopilot.rudder_order",
                                     "yaw_rate": "ship.yaw_rate"},
                       "decimation": 2}
    data["metrics"] = {"course_keeping": {"heading": "heading_deg", "rudder": "rudder", "setpoint_deg": 50}}
    return data


BASES = {"loop": rich_loop, "ship_alone": lambda: ship_alone_dict(stop_time=2.0)}
SOURCE = Path("/fuzz/scenarios/fuzzed.toml")  # the scenario's path (need not exist: {fmus} is absolute)


@pytest.mark.parametrize("base", sorted(BASES))
def test_the_base_scenarios_are_valid(base, fmus_dir):
    scenario = scenario_mod.from_dict(BASES[base](), str(SOURCE), SOURCE)
    system_mod.build(scenario, fmus_dir)


# ---------------------------------------------------------------------------- strategies
SPECIAL = [0.0, -0.0, -1.0, math.inf, -math.inf, math.nan, 1e-9]
numbers = st.one_of(st.floats(min_value=-1e6, max_value=1e6), st.sampled_from(SPECIAL),
                    st.integers(min_value=-2 ** 63, max_value=2 ** 63 - 1))
scalars = st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=12))
json_like = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)), max_leaves=6)
names = st.one_of(st.sampled_from(["ship", "autopilot", "disturbances", "ghost", "Ship", "", "ship.x"]),
                  st.text(max_size=10))
variables = st.one_of(st.sampled_from(["heading", "rudder_order", "T", "seed", "nope", "heading ",
                                       "position_north", "mode", ""]), st.text(max_size=10))
# steps/times: bad ones and non-multiples of the base step
TIMES = ["stop_time", "step", "start_time"]
time_values = st.one_of(st.sampled_from(SPECIAL + [0.15, 0.25, 0.3, 7.0, 1e6, 29.95, 24.0, 30.0, 2.0]),
                        st.floats(min_value=-1e3, max_value=1e3))


def containers(data, path=()):
    """Every (path, container) in nested dicts/lists, the top level included."""
    yield path, data
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for key, value in items:
        if isinstance(value, (dict, list)):
            yield from containers(value, path + (key,))


def leaves(data, path=()):
    """Every (path) to a value inside nested dicts/lists."""
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for key, value in items:
        yield path + (key,)
        if isinstance(value, (dict, list)) and value:
            yield from leaves(value, path + (key,))


def at(data, path):
    for key in path:
        data = data[key]
    return data


def other_type(value):
    """A JSON-like value of another type than ``value``."""
    kind = type(value)
    return json_like.filter(lambda v: type(v) is not kind and not (isinstance(v, (int, float))
                                                                   and isinstance(value, (int, float))
                                                                   and not isinstance(v, bool)))


def rename(dotted: str, draw) -> str:
    component, _, variable = dotted.partition(".")
    if draw(st.booleans()):
        component = draw(names)
    else:
        variable = draw(variables)
    return f"{component}.{variable}" if draw(st.integers(0, 9)) else draw(st.text(max_size=6))


def _dicts(value) -> dict:
    return value if isinstance(value, dict) else {}


def _lists(value) -> list:
    return value if isinstance(value, list) else []


def mutate(data: dict, draw) -> str:
    """Apply one random mutation in place (a no-op where an earlier mutation removed
    what it needs); a short label of what was done."""
    kind = draw(st.sampled_from(["drop", "add", "retype", "time", "component_step", "event_time",
                                 "steering", "decimation", "rename", "fmu",  # and, reaching build:
                                 "rename", "rename", "param", "param", "assume_unit", "component_step"]))
    components = _dicts(data.get("components"))
    tables = sorted(k for k, v in components.items() if isinstance(v, dict))
    if kind == "drop" and list(leaves(data)):
        path = draw(st.sampled_from(list(leaves(data))))
        del at(data, path[:-1])[path[-1]]
    elif kind == "add":
        path, container = draw(st.sampled_from([(p, c) for p, c in containers(data) if isinstance(c, dict)]))
        key = draw(st.one_of(st.sampled_from(["unknown", "Step", "stoptime", "from ", "fmus", "_"]),
                             st.text(min_size=1, max_size=8)))
        if key not in container:
            container[key] = draw(json_like)
    elif kind == "retype" and list(leaves(data)):
        path = draw(st.sampled_from(list(leaves(data))))
        parent = at(data, path[:-1])
        parent[path[-1]] = draw(other_type(parent[path[-1]]))
    elif kind == "time":
        data[draw(st.sampled_from(TIMES))] = draw(time_values)
    elif kind == "component_step" and tables:
        components[draw(st.sampled_from(tables))]["step"] = draw(time_values)
    elif kind == "event_time" and isinstance(data.get("events", []), list):
        events = data.setdefault("events", [])
        if not events:
            events.append({"time": 0.0, "set": {"ship.T": 50.0}})
        event = events[draw(st.integers(0, len(events) - 1))]
        if isinstance(event, dict):
            event["time"] = draw(time_values)
    elif kind == "steering" and isinstance(data.get("steering", {}), dict):
        steering = data.setdefault("steering", {"step": 8.0})
        field = draw(st.sampled_from(["step", "component", "parameter"]))
        steering[field] = draw(time_values) if field == "step" else draw(names if field == "component"
                                                                          else variables)
    elif kind == "decimation" and isinstance(data.get("logging", {}), dict):
        data.setdefault("logging", {})["decimation"] = draw(st.one_of(numbers, st.integers(-3, 3)))
    elif kind == "rename":
        where = draw(st.sampled_from(["connections", "logging", "events", "order"]))
        connections = [c for c in _lists(data.get("connections")) if isinstance(c, dict)
                       and isinstance(c.get("from"), str) and isinstance(c.get("to"), str)]
        logged = _dicts(data.get("logging")).get("variables")
        events = [e for e in _lists(data.get("events")) if isinstance(e, dict) and _dicts(e.get("set"))]
        order = _lists(data.get("order"))
        if where == "connections" and connections:
            c = draw(st.sampled_from(connections))
            end = draw(st.sampled_from(["from", "to"]))
            c[end] = rename(c[end], draw)
        elif where == "logging" and isinstance(logged, list) and logged:
            i = draw(st.integers(0, len(logged) - 1))
            logged[i] = rename(logged[i], draw) if isinstance(logged[i], str) else draw(names)
        elif where == "logging" and isinstance(logged, dict) and logged:
            column = draw(st.sampled_from(sorted(logged)))
            item = logged[column]
            if isinstance(item, dict) and isinstance(item.get("variable"), str):
                item["variable"] = rename(item["variable"], draw)
            elif isinstance(item, str):
                logged[column] = rename(item, draw)
        elif where == "events" and events:
            ev = draw(st.sampled_from(events))
            when = _dicts(ev.get("when"))
            if isinstance(when.get("variable"), str) and draw(st.booleans()):
                when["variable"] = rename(when["variable"], draw)
            else:
                old = draw(st.sampled_from(sorted(ev["set"])))
                ev["set"][rename(old, draw)] = ev["set"].pop(old)
        elif where == "order" and order:
            order[draw(st.integers(0, len(order) - 1))] = draw(names)
        else:
            kind += "(noop)"
    elif kind == "param" and tables:
        table = components[draw(st.sampled_from(tables))]
        if not isinstance(table.get("parameters", {}), dict):
            table["parameters"] = {}
        value = draw(st.one_of(scalars, st.fixed_dictionaries(
            {"value": numbers, "unit": st.one_of(st.sampled_from(["deg", "rad", "s", "kn", "m", "degC", "1",
                                                                  "", "furlong"]), st.text(max_size=5))})))
        table.setdefault("parameters", {})[draw(variables)] = value
    elif kind == "assume_unit" and any(isinstance(c, dict) for c in _lists(data.get("connections"))):
        c = draw(st.sampled_from([c for c in data["connections"] if isinstance(c, dict)]))
        c["assume_unit"] = draw(st.one_of(st.sampled_from(["deg", "rad", "s", "m/s", ""]), st.text(max_size=4)))
    elif kind == "fmu" and tables:
        name = draw(st.sampled_from(tables))
        components[name]["fmu"] = draw(st.one_of(
            st.sampled_from(["{fmus}/Nope.fmu", "{fmus}", "Nope.fmu", "", "{fmus}/NfadAutopilot.fmu",
                             "{fmus}/Disturbances.fmu", "/", "{fmus}/../fmus"]), st.text(max_size=12)))
    else:
        kind += "(noop)"
    return kind


@st.composite
def mutated(draw):
    base = draw(st.sampled_from(sorted(BASES)))
    data = BASES[base]()
    done = [mutate(data, draw) for _ in range(draw(st.integers(1, 3)))]
    return base, done, data


def check_scenario_error(error: ScenarioError, source: str, data: dict) -> None:
    text = str(error)
    assert text.strip(), "empty ScenarioError message"
    assert source in text, f"the message does not name the source {source!r}: {text!r}"
    given = data.get("components")
    components = [name for name in given if isinstance(name, str) and name] if isinstance(given, dict) else []
    assert text.startswith(source), f"the message does not start with the source: {text!r}"
    # one problem a line, each starting with the source (a line not starting with it is
    # the rest of a problem whose quoted user text held a line break)
    problems = [line for line in text.split("\n") if line.startswith(source)]
    assert problems
    for line in problems:
        assert any(t in line for t in KEY_TOKENS) or any(c in line for c in components), \
            f"a problem names no key and no component: {line!r}"


# ---------------------------------------------------------------------------- (a) files
def load_only_scenario_error(path: Path):
    try:
        scenario_mod.load(path)
    except ScenarioError as error:
        assert str(error).startswith(str(path)), str(error)
        return "refused"
    return "accepted"


@FUZZ
@given(content=st.binary(max_size=400))
def test_random_bytes_as_a_scenario_file(tmp_path, content):
    path = tmp_path / "random.toml"
    path.write_bytes(content)
    load_only_scenario_error(path)


@FUZZ
@given(content=st.text(max_size=300))
def test_random_text_as_a_scenario_file(tmp_path, content):
    path = tmp_path / "random.toml"
    path.write_text(content, encoding="utf-8")
    load_only_scenario_error(path)


toml_keys = st.sampled_from(["name", "stop_time", "step", "start_time", "algorithm", "order", "components",
                             "connections", "events", "logging", "steering", "metrics", "variants", "compare",
                             "references", "description", "extra"])
toml_values = st.recursive(
    st.one_of(st.booleans(), st.integers(-2 ** 63, 2 ** 63 - 1), st.floats(min_value=-1e6, max_value=1e6),
              st.sampled_from([math.inf, -math.inf, math.nan, 0.0]), st.text(max_size=10)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.one_of(toml_keys, st.text(min_size=1, max_size=6)), inner,
                                            max_size=3)), max_leaves=8)


@FUZZ
@given(data=st.dictionaries(toml_keys, toml_values, max_size=8))
def test_random_toml_documents(tmp_path, data):
    """Syntactically valid TOML with the scenario's keys and random values."""
    path = tmp_path / "random.toml"
    path.write_text(to_toml(data))
    load_only_scenario_error(path)


@FUZZ
@given(case=mutated())
def test_mutated_scenario_files_load(tmp_path, case):
    """Mutated scenarios written as TOML files (no None in TOML: those values dropped)."""
    _, _, data = case

    def strip(value):
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if v is not None}
        if isinstance(value, list):
            return [strip(v) for v in value if v is not None]
        return value
    path = tmp_path / "mutated.toml"
    path.write_text(to_toml(strip(data)))
    load_only_scenario_error(path)


def test_files_that_are_not_files(tmp_path):
    with pytest.raises(ScenarioError, match=re.escape(str(tmp_path / "missing.toml"))):
        scenario_mod.load(tmp_path / "missing.toml")
    with pytest.raises(ScenarioError) as info:
        scenario_mod.load(tmp_path)  # a directory
    assert str(info.value).startswith(str(tmp_path))
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes('name = "K\xf8benhavn"\n'.encode("latin-1"))
    with pytest.raises(ScenarioError) as info:
        scenario_mod.load(latin1)
    assert str(info.value).startswith(str(latin1))


# ---------------------------------------------------------------------------- (b) dicts
STATS = {"examples": 0, "accepted": 0, "refused_validation": 0, "refused_build": 0}


@settings(FUZZ, max_examples=200)
@given(case=mutated())
def test_mutated_scenarios_are_refused_cleanly_or_accepted(fmus_dir, case):
    base, done, data = case
    source = str(SOURCE)
    STATS["examples"] += 1
    try:
        scenario = scenario_mod.from_dict(copy.deepcopy(data), source, SOURCE)
    except ScenarioError as error:
        STATS["refused_validation"] += 1
        check_scenario_error(error, source, data)
        return
    try:
        system_mod.build(scenario, fmus_dir)
    except ScenarioError as error:
        STATS["refused_build"] += 1
        check_scenario_error(error, source, data)
        return
    STATS["accepted"] += 1


def test_report_fuzz_statistics(capsys):
    """Not a check: prints how the mutation fuzz split (run with -s to see it)."""
    with capsys.disabled():
        if STATS["examples"]:
            print(f"\nmutation fuzz: {STATS}")


# ---------------------------------------------------------------------------- (c) the CLI
def _fuzzed_file(kind, payload, folder: Path) -> Path:
    path = folder / "fuzzed.toml"
    if kind == "bytes":
        path.write_bytes(payload)
    else:
        path.write_text(to_toml(payload))
    return path


@st.composite
def refused_file_content(draw, fmus_dir):
    if draw(st.booleans()):
        return "bytes", draw(st.binary(min_size=1, max_size=200))
    base, done, data = draw(mutated())

    def strip(value):
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if v is not None}
        if isinstance(value, list):
            return [strip(v) for v in value if v is not None]
        return value
    data = strip(data)
    try:  # only files the master refuses (a valid one would start a run)
        system_mod.build(scenario_mod.from_dict(copy.deepcopy(data), "x"), fmus_dir)
    except ScenarioError:
        return "toml", data
    assume(False)


CLI_RUNS = []


@FEW
@given(data=st.data())
def test_cli_on_fuzzed_files_exits_2_without_traceback(tmp_path, fmus_dir, data):
    kind, payload = data.draw(refused_file_content(fmus_dir))
    folder = tmp_path / f"cli{len(CLI_RUNS)}"
    folder.mkdir()
    path = _fuzzed_file(kind, payload, folder)
    code, out, err = nfad("run", path, "--fmus", fmus_dir, "-q", "--no-plots", "--out", folder / "out",
                          tmpdir=folder)
    CLI_RUNS.append((kind, code))
    assert "Traceback" not in err, err
    assert code == 2, (code, err)
    assert err.startswith("error: "), err
    assert str(path) in err or path.name in err, err


# ---------------------------------------------------------------------------- known bugs
BIG = 10 ** 400  # TOML integers have no size limit in Python's tomllib


@pytest.mark.parametrize("times", [dict(stop_time=1e308, step=1e-10),
                                   dict(start_time=-1e308, stop_time=1e308, step=1.0),
                                   dict(stop_time=1.0, step=5e-324)], ids=["ratio", "range", "denormal"])
def test_overflowing_tick_count_is_a_scenario_error(times):
    data = ship_alone_dict(**times)
    with pytest.raises(ScenarioError):
        scenario_mod.from_dict(data, "<overflow>")


def test_overflowing_component_step_is_a_scenario_error(fmus_dir):
    data = ship_alone_dict()
    data["components"]["ship"]["step"] = 1e308
    data["step"] = 1e-10
    data["stop_time"] = 1.0
    scenario = scenario_mod.from_dict(data, "<overflow>")
    with pytest.raises(ScenarioError, match="components.ship.step"):
        system_mod.build(scenario, fmus_dir)


def test_overflowing_integer_for_a_real_parameter_is_a_scenario_error(fmus_dir):
    data = ship_alone_dict()
    data["components"]["ship"]["parameters"] = {"T": BIG}
    scenario = scenario_mod.from_dict(data, "<overflow>")
    with pytest.raises(ScenarioError, match="components.ship.parameters.T"):
        system_mod.build(scenario, fmus_dir)


OVERFLOW_FILES = {
    "tick_count": 'name = "o"\nstop_time = 1e308\nstep = 1e-10\n'
                  '[components.ship]\nfmu = "{fmus}/ShipPlant.fmu"\n',
    "component_step": 'name = "o"\nstop_time = 1.0\nstep = 1e-10\n'
                      '[components.ship]\nfmu = "{fmus}/ShipPlant.fmu"\nstep = 1e308\n',
    "real_parameter": f'name = "o"\nstop_time = 1.0\nstep = 0.1\n'
                      f'[components.ship]\nfmu = "{{fmus}}/ShipPlant.fmu"\nparameters = {{ T = {BIG} }}\n',
}


@pytest.mark.parametrize("case", sorted(OVERFLOW_FILES))
def test_cli_on_overflowing_numbers_exits_2(case, tmp_path, fmus_dir, capsys):
    path = tmp_path / f"{case}.toml"
    path.write_text(OVERFLOW_FILES[case])
    code, out, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "-q", "--no-plots",
                                 "--out", tmp_path / "out")
    assert "Traceback" not in err and code == 2, (code, err[-500:])


# The scenario name becomes a file name (results CSV/metadata) and the prefix of the
# temporary extraction folder: nothing checks it.
BAD_NAMES = {"slash": "a/b", "absolute": "/x/abs", "nul": "x\x00y", "too_long": "n" * 300}


@pytest.mark.parametrize("case", sorted(BAD_NAMES))
def test_cli_scenario_names_that_are_not_file_names(case, tmp_path, fmus_dir, capsys):
    path = write_toml(tmp_path / "named.toml", ship_alone_dict(stop_time=0.2, name=BAD_NAMES[case]))
    code, out, err = nfad_inline(capsys, "run", path, "--fmus", fmus_dir, "-q", "--no-plots",
                                 "--out", tmp_path / "out")
    assert "Traceback" not in err and code == 2, (code, err[-500:])


@pytest.mark.parametrize("name", ["a#b", "caf\u00e9"], ids=["hash", "non_ascii"])
def test_cli_scenario_name_with_uri_characters_does_not_crash(name, tmp_path, fmus_dir):
    path = write_toml(tmp_path / "named.toml", ship_alone_dict(stop_time=0.2, name=name))
    code, out, err = nfad("run", path, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "out",
                          tmpdir=tmp_path)
    assert code in (0, 2), (code, err[-500:])
