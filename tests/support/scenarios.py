"""Scenarios as Python dicts (the same data a TOML file holds), validated with
cosim.core.scenario.from_dict, written as TOML, run; result CSVs read back."""
from __future__ import annotations

import copy
import csv
import json
from pathlib import Path

from cosim.core import scenario as scenario_mod
from cosim.core import simulation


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


def pid_ship(c_fmus, **top):
    """Our ship steered by the third-party C PID (degrees): unit conversions on both connections."""
    return {
        "name": "pid_ship", "stop_time": 20.0, "step": 0.1, "order": ["ship", "pid"],
        "components": {
            "ship": {"fmu": "{fmus}/ShipPlant.fmu", "parameters": {"initial_heading": {"value": 30, "unit": "deg"}}},
            "pid": {"fmu": str(c_fmus["PlainPidAutopilot"]),
                    "parameters": {"kp": 1.0, "ki": 0.0, "kd": 0.0, "sample_period": 0.0, "limit_deg": 1000.0}},
        },
        "connections": [{"from": "ship.heading", "to": "pid.course_meas_deg"},
                        {"from": "pid.rudder_cmd_deg", "to": "ship.rudder_order"}],
        "events": [{"time": 0.0, "set": {"pid.course_ref_deg": 40.0}}],
        "logging": {"variables": ["ship.heading", "pid.course_meas_deg", "pid.rudder_cmd_deg",
                                  "ship.rudder_order", "pid.n_orders"]},
        **top,
    }


def failing_loop(stop_time=20.0):
    """The loop with an event at 5 s that the ShipPlant refuses (T = -1): the run stops on an FMU error."""
    data = loop_dict(stop_time)
    data["events"].append({"time": 5.0, "set": {"ship.T": -1.0}})  # tunable; the ShipPlant refuses it
    return data
