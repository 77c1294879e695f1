"""Live runs without a browser: what is found from the scenario, a page's change applied like a
scenario event, pause/stop through the server, and bad commands answered in the user's words."""
from __future__ import annotations

import json
import math
import re
import threading
import urllib.error
import urllib.request

import pytest

from cosim import live
from cosim.core import simulation
from cosim.core import system as system_mod
from cosim.errors import ScenarioError
from cosim.live import session as session_mod
from tests.support.live import SETPOINT, live_loop
from tests.support.scenarios import build_scenario, read_columns

SEA_STATE = "disturbances.sea_state"  # found by the modelDescription: logged by every live run of live_loop


def test_the_heading_set_point_is_found_from_the_scenario_and_added_to_the_logged_columns(fmus_dir):
    scenario, setpoint, controls = session_mod.prepare(build_scenario(live_loop()), fmus_dir)
    assert setpoint == SETPOINT and controls == []
    assert SETPOINT in scenario.logging.variables


def test_a_scenario_without_a_known_set_point_asks_for_setpoint(fmus_dir):
    data = live_loop()
    del data["metrics"]
    with pytest.raises(ScenarioError, match="--setpoint"):
        session_mod.prepare(build_scenario(data), fmus_dir)


@pytest.mark.parametrize("dotted, words", [
    ("disturbances.wave_components", "fixed parameter"),      # built at initialization
    ("ship.rudder_order", "is connected"),                   # a connection overwrites it
    ("ship.heading", "output"),
    ("autopilot.no_such_variable", "no_such_variable"),
    ("nobody.heading", "no component 'nobody'"),
])
def test_a_control_that_cannot_change_during_a_run_is_refused_naming_it(fmus_dir, dotted, words):
    with pytest.raises(ScenarioError, match=re.escape(words)) as error:
        session_mod.prepare(build_scenario(live_loop()), fmus_dir, controls=[dotted])
    assert dotted.split(".")[0] in str(error.value) or dotted in str(error.value)


def run_with_a_page_change(fmus_dir, tmp_path, data, key, value):
    """A live run (as fast as possible) whose page sets ``key`` to ``value`` from another thread
    once step 100 has ended (it reaches the FMUs before step 101 or later); the closed Simulation."""
    scenario, setpoint, _ = session_mod.prepare(build_scenario(data), fmus_dir)
    sim = simulation.Simulation(scenario, fmus=fmus_dir, out=tmp_path / "live")
    session = session_mod.LiveSession(sim, setpoint, real_time=1e6, start_paused=False)
    sim.pacing = session

    def progress(tick, total):
        if tick == 100:
            threading.Thread(target=session.command, args=("set", key, value)).start()
    sim.initialize()
    sim.run(progress=progress)
    return sim


def test_a_set_point_change_is_applied_like_a_scenario_event_at_that_tick(fmus_dir, tmp_path):
    """The page's change is queued by another thread and applied between two steps: the CSV is
    byte-identical to a run whose scenario has that event, and the change is in the metadata."""
    sim = run_with_a_page_change(fmus_dir, tmp_path, live_loop(), "setpoint", 80.0)
    changes = sim.metadata["live"]["changes"]
    assert len(changes) == 1
    tick = changes[0]["tick"]
    assert tick >= 101 and changes[0]["variable"] == SETPOINT
    assert changes[0]["value"] == pytest.approx(math.radians(80.0)) and changes[0]["unit"] == "rad"

    data = live_loop()
    data["logging"]["variables"] += [SETPOINT, SEA_STATE]  # the live run logs both
    data["events"].append({"time": round(tick * 0.1, 10), "set": {SETPOINT: {"value": 80.0, "unit": "deg"}}})
    planned = simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path / "event")
    assert sim.result_csv.read_bytes() == planned.result_csv.read_bytes()


def _post(url, body):
    request = urllib.request.Request(url + "command", data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=30) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read())


def _stream_until(url, condition, timeout=120.0):
    """Read the page's event stream until ``condition(message)``; that message."""
    with urllib.request.urlopen(url + "events", timeout=timeout) as stream:
        for line in stream:
            if line.startswith(b"data: "):
                message = json.loads(line[6:])
                if condition(message):
                    return message
    raise AssertionError("the stream ended before the condition held")


def _live_in_thread_driver(tmp_path, fmus_dir, drive, stop_time=60.0, real_time=20.0):
    """Run live in this (main) thread while ``drive(url)`` talks to the page's server."""
    found, problems = threading.Event(), []
    urls = []

    def announce(text):
        urls.append(re.search(r"http://\S+/", text).group(0))
        found.set()

    def driver():
        try:
            assert found.wait(120), "the live page was never announced"
            drive(urls[0])
        except BaseException as error:  # noqa: BLE001 - reported by the test below
            problems.append(error)
            if urls:
                _post(urls[0], {"action": "stop"})
    thread = threading.Thread(target=driver)
    thread.start()
    sim = live.run(build_scenario(live_loop(stop_time)), fmus=fmus_dir, out=tmp_path, real_time=real_time,
                   port=0, announce=announce)
    thread.join(60)
    assert not problems, problems
    return sim


def test_stop_from_the_page_ends_the_run_with_what_it_computed(fmus_dir, tmp_path):
    def drive(url):
        first = _stream_until(url, lambda m: m["samples"])
        assert first["state"] == "paused" and first["samples"][0][0] == 0.0  # waits for Start
        assert _post(url, {"action": "resume"}) == (200, {"ok": True})
        _stream_until(url, lambda m: m["time"] >= 5.0)
        assert _post(url, {"action": "stop"}) == (200, {"ok": True})
    sim = _live_in_thread_driver(tmp_path, fmus_dir, drive)
    meta = json.loads(sim.metadata_json.read_text())
    assert meta["status"] == "stopped" and meta["live"]["stopped_from_page"]
    assert 5.0 <= meta["time_reached"] < 60.0
    rows = sim.result_csv.read_text().splitlines()
    assert len(rows) - 1 == meta["rows"] and float(rows[-1].split(",")[0]) == pytest.approx(meta["time_reached"])


def test_pause_holds_the_run_and_the_pause_is_not_counted_as_lag(fmus_dir, tmp_path):
    def drive(url):
        _post(url, {"action": "resume"})
        _stream_until(url, lambda m: m["time"] >= 2.0)
        _post(url, {"action": "pause"})
        held = _stream_until(url, lambda m: m["state"] == "paused")["time"]
        # three more messages (0.25 s apart at least) while paused: the time stays
        seen = []
        _stream_until(url, lambda m: seen.append(m["time"]) or len(seen) >= 4)
        assert seen[-1] == held
        _post(url, {"action": "resume"})
    sim = _live_in_thread_driver(tmp_path, fmus_dir, drive, stop_time=10.0)
    meta = sim.metadata
    assert meta["status"] == "completed"
    assert meta["real_time"]["paused_s"] > 0.5
    assert meta["real_time"]["worst_lag_s"] < meta["real_time"]["paused_s"]


def test_bad_commands_are_answered_400_naming_the_control_or_value(fmus_dir, tmp_path):
    answers = {}

    def drive(url):
        answers["value"] = _post(url, {"action": "set", "control": "setpoint", "value": "north"})
        answers["control"] = _post(url, {"action": "set", "control": "rudder", "value": 1})
        answers["action"] = _post(url, {"action": "jump"})
        answers["json"] = _post(url, ["resume"])
        _post(url, {"action": "stop"})
    sim = _live_in_thread_driver(tmp_path, fmus_dir, drive, stop_time=5.0)
    assert answers["value"][0] == 400 and "autopilot.heading_setpoint: 'north' is not a number" in answers["value"][1]["error"]
    assert answers["control"][0] == 400 and "no control 'rudder'" in answers["control"][1]["error"]
    assert answers["action"][0] == 400 and "unknown action 'jump'" in answers["action"][1]["error"]
    assert answers["json"][0] == 400
    assert sim.metadata["live"]["changes"] == []


def test_the_page_and_its_plotting_library_are_served_locally(fmus_dir, tmp_path):
    pages = {}

    def drive(url):
        with urllib.request.urlopen(url, timeout=30) as r:
            pages["html"] = r.read().decode()
        with urllib.request.urlopen(url + "plotly.min.js", timeout=30) as r:
            pages["js"] = (r.status, len(r.read()))
        with urllib.request.urlopen(url + "info", timeout=30) as r:
            pages["info"] = json.loads(r.read())
        _post(url, {"action": "stop"})
    _live_in_thread_driver(tmp_path, fmus_dir, drive, stop_time=5.0)
    sources = re.findall(r'(?:src|href)="([^"]*)"', pages["html"])
    assert sources == ["/plotly.min.js"]
    assert "://" not in pages["html"].replace("http://www.w3.org", "")
    assert pages["js"][0] == 200 and pages["js"][1] > 1_000_000
    assert [s["role"] for s in pages["info"]["signals"]] == ["heading", "rudder_order", "rudder_angle", "north", "east"]
    assert pages["info"]["controls"] == [
        {"key": "setpoint", "variable": SETPOINT, "unit": "deg", "label": "heading set point", "type": "Real",
         "min": None, "max": None},
        {"key": SEA_STATE, "variable": SEA_STATE, "unit": "", "label": "sea state", "type": "Integer", "min": 0.0, "max": 9.0}]


def test_the_server_binds_to_127_0_0_1_by_default(fmus_dir, tmp_path):
    urls = []

    def drive(url):
        urls.append(url)
        _post(url, {"action": "stop"})
    _live_in_thread_driver(tmp_path, fmus_dir, drive, stop_time=5.0)
    assert urls[0].startswith("http://127.0.0.1:")


def test_a_port_in_use_is_a_clear_error(fmus_dir, tmp_path):
    import socket
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        scenario, setpoint, _ = session_mod.prepare(build_scenario(live_loop()), fmus_dir)
        sim = simulation.Simulation(scenario, fmus=fmus_dir, out=tmp_path)
        with pytest.raises(ScenarioError, match=f"cannot serve on 127.0.0.1:{port}.*--port 0"):
            live.LiveServer(session_mod.LiveSession(sim, setpoint), port=port)


def test_signals_are_found_from_the_metrics_and_the_logged_variables(fmus_dir):
    data = live_loop()
    data["logging"]["variables"].remove("ship.position_east")
    system = system_mod.build(build_scenario(data), fmus_dir)
    assert [role for role, *_ in session_mod.signals(system)] == ["heading", "rudder_order", "rudder_angle", "north"]



def sea_loop(**top):
    """live_loop with a wave filter that follows the sea state, logging its heading disturbance."""
    data = live_loop(**top)
    data["components"]["disturbances"]["parameters"] = {"wave_filter_tuning": "sea_state"}
    data["logging"]["variables"].append("disturbances.heading_disturbance")
    return data


def renamed(data, old, new):
    """The scenario data with component ``old`` called ``new`` everywhere."""
    text = json.dumps(data).replace(f'"{old}"', f'"{new}"').replace(f'"{old}.', f'"{new}.')
    return json.loads(text)


def test_a_sea_state_control_is_found_by_the_model_description_whatever_the_component_is_called(fmus_dir):
    data = renamed(sea_loop(), "disturbances", "weather")
    scenario, setpoint, _ = session_mod.prepare(build_scenario(data), fmus_dir)
    assert "weather.sea_state" in scenario.logging.variables  # the CSV shows the sea state
    session = session_mod.LiveSession(simulation.Simulation(scenario, fmus=fmus_dir), setpoint)  # not run
    described = {c["variable"]: c for c in session.describe()["controls"]}
    assert described["weather.sea_state"] == {"key": "weather.sea_state", "variable": "weather.sea_state", "unit": "",
                                              "label": "sea state", "type": "Integer", "min": 0.0, "max": 9.0}


def test_a_scenario_without_a_tunable_sea_state_gets_no_sea_state_control(fmus_dir):
    data = live_loop()
    del data["components"]["disturbances"]
    data["order"].remove("disturbances")
    data["connections"] = [c for c in data["connections"] if "disturbances" not in c["from"] + c["to"]]
    scenario, setpoint, _ = session_mod.prepare(build_scenario(data), fmus_dir)
    session = session_mod.LiveSession(simulation.Simulation(scenario, fmus=fmus_dir), setpoint)  # not run
    assert [c["key"] for c in session.describe()["controls"]] == ["setpoint"]


def test_a_sea_state_change_from_the_page_is_a_scenario_event_at_that_tick_and_changes_the_waves(fmus_dir, tmp_path):
    sim = run_with_a_page_change(fmus_dir, tmp_path, sea_loop(), SEA_STATE, 8)
    [change] = sim.metadata["live"]["changes"]
    assert change["variable"] == SEA_STATE and change["value"] == 8 and change["page_value"] == 8.0
    tick = change["tick"]

    data = sea_loop()
    data["logging"]["variables"] += [SETPOINT, SEA_STATE]
    data["events"].append({"time": round(tick * 0.1, 10), "set": {SEA_STATE: 8}})
    planned = simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path / "event")
    assert sim.result_csv.read_bytes() == planned.result_csv.read_bytes()

    data = sea_loop()
    data["logging"]["variables"] += [SETPOINT, SEA_STATE]
    calm = simulation.run(build_scenario(data), fmus=fmus_dir, out=tmp_path / "calm")
    live_rows, calm_rows = read_columns(sim.result_csv), read_columns(calm.result_csv)
    assert live_rows[SEA_STATE][:tick + 1] == calm_rows[SEA_STATE][:tick + 1] == [4.0] * (tick + 1)
    assert set(live_rows[SEA_STATE][tick + 1:]) == {8.0}
    wave = "disturbances.heading_disturbance"
    assert live_rows[wave][:tick + 1] == calm_rows[wave][:tick + 1]
    rms = [math.sqrt(sum(v * v for v in rows[wave][tick + 1:]) / len(rows[wave][tick + 1:])) for rows in (live_rows, calm_rows)]
    assert rms[0] > 3 * rms[1]  # sea state 8 (H13 7.4 m) against 4 (1.2 m): std ~ H13


@pytest.mark.parametrize("value, words", [(12, "outside its declared range 0..9"), (-1, "outside its declared range 0..9"),
                                          (2.5, "is an Integer: 2.5 is not a whole number")])
def test_a_sea_state_the_fmu_would_refuse_is_refused_by_the_page_in_words(fmus_dir, value, words):
    scenario, setpoint, _ = session_mod.prepare(build_scenario(sea_loop()), fmus_dir)
    session = session_mod.LiveSession(simulation.Simulation(scenario, fmus=fmus_dir), setpoint)  # not run
    with pytest.raises(ScenarioError, match=re.escape(words)) as error:
        session.command("set", SEA_STATE, value)
    assert SEA_STATE in str(error.value)
