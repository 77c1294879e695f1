"""Fixtures and helpers for the co-simulation master's tests (cosim/).

Scenarios are built as Python dicts (the same data a TOML file holds) and validated
with cosim.scenario.from_dict; the project's FMUs come from the session fixture
``built_fmus`` (tests/conftest.py) and the two third-party C FMUs are built once here.
"""
from __future__ import annotations

import copy
import csv
import json
import shutil
from pathlib import Path

import pytest
from fmpy.fmi2 import FMU2Slave

from cosim.core import scenario as scenario_mod
from cosim.core import simulation

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def fmus_dir(built_fmus) -> Path:
    folder = Path(built_fmus["ShipPlant"]).parent
    assert all(Path(p).parent == folder for p in built_fmus.values())
    return folder


@pytest.fixture(scope="session")
def c_fmus(tmp_path_factory) -> dict:
    """{"LinearNomotoShip": path, "PlainPidAutopilot": path}, built with gcc."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed to build the third-party C FMUs")
    from tests.thirdparty.build import SOURCES, build_c_fmu
    out = tmp_path_factory.mktemp("c_fmus")
    return {p.stem: p for p in (build_c_fmu(src, out) for src in SOURCES)}


def loop_dict(stop_time: float = 30.0, step: float = 0.1, **top) -> dict:
    """The course_change loop (ship + disturbances + NFAD autopilot) as scenario data."""
    data = {
        "name": "loop",
        "stop_time": stop_time,
        "step": step,
        "algorithm": "jacobi",
        "order": ["disturbances", "ship", "autopilot"],
        "steering": {"step": 8.0, "component": "autopilot", "parameter": "steering_step"},
        "components": {
            "ship": {"fmu": "{fmus}/ShipPlant.fmu"},
            "disturbances": {"fmu": "{fmus}/Disturbances.fmu"},
            "autopilot": {"fmu": "{fmus}/NfadAutopilot.fmu", "parameters": {"mode": "nfad"}},
        },
        "connections": [
            {"from": "autopilot.rudder_order", "to": "ship.rudder_order"},
            {"from": "disturbances.disturbance_rudder", "to": "ship.disturbance_rudder"},
            {"from": "disturbances.heading_disturbance", "to": "ship.heading_disturbance"},
            {"from": "ship.heading_measured", "to": "autopilot.heading_measured"},
            {"from": "ship.yaw_rate", "to": "autopilot.yaw_rate"},
            {"from": "ship.heading", "to": "disturbances.heading"},
        ],
        "events": [{"time": 0.0, "set": {"autopilot.heading_setpoint": {"value": 50.0, "unit": "deg"}}}],
        "logging": {"variables": ["ship.heading", "ship.yaw_rate", "autopilot.rudder_order",
                                  "autopilot.steering_operations"]},
    }
    data.update(top)
    return copy.deepcopy(data)


def ship_alone_dict(stop_time: float = 20.0, step: float = 0.1, **top) -> dict:
    data = {
        "name": "ship_alone",
        "stop_time": stop_time,
        "step": step,
        "components": {"ship": {"fmu": "{fmus}/ShipPlant.fmu"}},
        "logging": {"variables": ["ship.heading", "ship.yaw_rate", "ship.rudder_angle"]},
    }
    data.update(top)
    return copy.deepcopy(data)


def build_scenario(data: dict, source: str = "<test>", path: Path | None = None):
    return scenario_mod.from_dict(copy.deepcopy(data), source, path)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(value)


def to_toml(data: dict) -> str:
    """Scenario data as TOML text (one line per top-level key, inline tables)."""
    return "\n".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in data.items()) + "\n"


def write_toml(path: Path, data: dict) -> Path:
    path.write_text(to_toml(data))
    return path


def run(data: dict, fmus_dir: Path, out: Path) -> simulation.Simulation:
    return simulation.run(build_scenario(data), fmus=fmus_dir, out=out)


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def read_columns(path: Path) -> dict:
    header, body = read_rows(path)
    return {name: [float(r[i]) for r in body] for i, name in enumerate(header)}


# ------------------------------------------------------------------ FMI calls reaching the FMUs
CALLS = ["setupExperiment", "enterInitializationMode", "exitInitializationMode", "doStep", "setReal",
         "setInteger", "setBoolean", "setString", "getReal", "getInteger", "getBoolean", "getString",
         "terminate", "freeInstance"]


class _Spy:
    """A C function of an FMU, called through and logged (the master calls the C
    functions directly with preallocated arrays, not only through fmpy's methods)."""

    def __init__(self, function, name: str, instance: str, log: list):
        self.function, self.name, self.instance, self.log = function, name, instance, log
        self.argnames = getattr(function, "argnames", None)
        self.argtypes, self.restype = function.argtypes, function.restype

    def __call__(self, *args):
        self.log.append((self.instance, self.name))
        return self.function(*args)


@pytest.fixture
def fmi_calls(monkeypatch):
    """Every call of the FMI functions in CALLS that reaches an FMU: [(instance name, method)]."""
    log = []
    original = FMU2Slave._loadFunctions

    def load_and_spy(self):
        original(self)
        for c_name, function in list(self._functions.items()):
            name = c_name[4].lower() + c_name[5:]  # fmi2SetReal -> setReal
            if name in CALLS:
                self._functions[c_name] = _Spy(function, name, self.instanceName, log)
    monkeypatch.setattr(FMU2Slave, "_loadFunctions", load_and_spy)
    return log
