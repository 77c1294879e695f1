"""Instances never cross-talk and runs are reproducible.

Every pythonfmu FMU of a process runs in the one embedded interpreter, so two
instances of the same FMU (two ships, two autopilots) share modules: any state kept at
module level would leak from one instance to the other. Here ship1/autopilot1 run
alone, beside a differently tuned ship2/autopilot2 (own or shared disturbances, either
algorithm, either initialization order) and interleaved with another Simulation in the
same process: ship1's columns must be bit-identical every time. And the same scenario
run twice gives byte-identical CSVs.
"""
from __future__ import annotations

import copy
import csv
from pathlib import Path

import pytest

from cosim.core import simulation
from cosim.core.scenario import from_dict

STOP = 20.0
LOOP_LINKS = [("autopilot{i}.rudder_order", "ship{i}.rudder_order"),
              ("{d}.disturbance_rudder", "ship{i}.disturbance_rudder"),
              ("{d}.heading_disturbance", "ship{i}.heading_disturbance"),
              ("ship{i}.heading_measured", "autopilot{i}.heading_measured"),
              ("ship{i}.yaw_rate", "autopilot{i}.yaw_rate")]
LOGGED = ["ship{i}.heading", "ship{i}.yaw_rate", "ship{i}.rudder_angle", "ship{i}.position_north",
          "ship{i}.position_east", "autopilot{i}.rudder_order", "autopilot{i}.steering_operations",
          "autopilot{i}.energy_J"]
TUNING = {  # ship1's loop is the course_change loop; ship2's differs in every respect
    1: dict(setpoint=50.0, mode="nfad", T=None, seed=None, wind=None),
    2: dict(setpoint=-30.0, mode="pid", T=90.0, seed=99, wind=25.0),
}


def add_loop(data: dict, i: int, disturbances: str, feed_disturbances: bool) -> None:
    tune = TUNING[i]
    ship = {"fmu": "{fmus}/ShipPlant.fmu", "parameters": {}}
    if tune["T"] is not None:
        ship["parameters"]["T"] = tune["T"]
    data["components"][f"ship{i}"] = ship
    data["components"][f"autopilot{i}"] = {"fmu": "{fmus}/NfadAutopilot.fmu",
                                           "parameters": {"mode": tune["mode"], "steering_step": 8.0}}
    if disturbances not in data["components"]:
        params = {}
        if tune["seed"] is not None:
            params = {"seed": tune["seed"], "wind_speed": {"value": tune["wind"], "unit": "m/s"}}
        data["components"][disturbances] = {"fmu": "{fmus}/Disturbances.fmu", "parameters": params}
    for a, b in LOOP_LINKS:
        data["connections"].append({"from": a.format(i=i, d=disturbances), "to": b.format(i=i, d=disturbances)})
    if feed_disturbances:
        data["connections"].append({"from": f"ship{i}.heading", "to": f"{disturbances}.heading"})
    data["events"].append({"time": 0.0, "set": {f"autopilot{i}.heading_setpoint":
                                                {"value": tune["setpoint"], "unit": "deg"}}})
    data["logging"]["variables"] += [v.format(i=i) for v in LOGGED]


def scenario(loops: list, shared: bool = False, algorithm: str = "jacobi", reverse: bool = False,
             name: str = "ships") -> dict:
    """ship{i}/autopilot{i} for i in ``loops``; disturbances{i} each, or one shared
    'disturbances' fed by ship1's heading."""
    data = {"name": name, "stop_time": STOP, "step": 0.1, "algorithm": algorithm, "components": {},
            "connections": [], "events": [], "logging": {"variables": []}}
    for i in loops:
        d = "disturbances" if shared else f"disturbances{i}"
        add_loop(data, i, d, feed_disturbances=(not shared) or i == 1)
    loop_order = {i: ["disturbances" if shared else f"disturbances{i}", f"ship{i}", f"autopilot{i}"]
                  for i in loops}
    order = []
    for i in (reversed(loops) if reverse else loops):
        order += [c for c in loop_order[i] if c not in order]
    data["order"] = order
    return copy.deepcopy(data)


def columns(csv_path: Path) -> dict:
    """column -> the exact text of its values (bit-identical means equal strings: repr)."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [r[j] for r in rows[1:]] for j, name in enumerate(rows[0])}


def run(data: dict, fmus_dir: Path, out: Path) -> Path:
    sim = simulation.run(from_dict(copy.deepcopy(data)), fmus=fmus_dir, out=out)
    assert sim.metadata["status"] == "completed"
    return sim.result_csv


def ship1_part(cols: dict) -> dict:
    return {k: v for k, v in cols.items() if k == "time" or k.startswith(("ship1.", "autopilot1."))}


CASES = {
    "own_disturbances": dict(shared=False),
    "own_disturbances_ship2_initialized_first": dict(shared=False, reverse=True),
    "shared_disturbances": dict(shared=True),
    "gauss_seidel_ship2_first": dict(shared=False, algorithm="gauss_seidel", reverse=True),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_ship1_is_bit_identical_alone_and_beside_ship2(case, fmus_dir, tmp_path):
    opts = dict(CASES[case])
    reverse = opts.pop("reverse", False)
    alone = columns(run(scenario([1], **opts), fmus_dir, tmp_path / "alone"))
    both = columns(run(scenario([1, 2], reverse=reverse, **opts), fmus_dir, tmp_path / "both"))
    assert len(alone["time"]) == round(STOP / 0.1) + 1
    mine = ship1_part(both)
    assert sorted(mine) == sorted(alone) and len(alone) == len(LOGGED) + 1
    for name in alone:
        assert mine[name] == alone[name], f"{case}: {name} differs with ship2 beside it"
    # and ship2 really is another vessel doing another thing (else the check proves little)
    for var in ("heading", "rudder_angle"):
        assert both[f"ship2.{var}"] != both[f"ship1.{var}"]
    assert float(both["ship1.heading"][-1]) > 0 > float(both["ship2.heading"][-1])


def test_interleaved_simulations_in_one_process_do_not_cross_talk(fmus_dir, tmp_path):
    """Two Simulations alive at once, stepped alternately: each as if alone."""
    one, two = scenario([1], name="one"), scenario([2], name="two")
    alone_one = columns(run(one, fmus_dir, tmp_path / "alone1"))
    alone_two = columns(run(two, fmus_dir, tmp_path / "alone2"))
    a = simulation.Simulation(from_dict(copy.deepcopy(one)), fmus=fmus_dir, out=tmp_path / "inter1")
    b = simulation.Simulation(from_dict(copy.deepcopy(two)), fmus=fmus_dir, out=tmp_path / "inter2")
    try:
        a.initialize()
        b.initialize()
        while not (a.finished and b.finished):
            if not a.finished:
                a.step()
            for _ in range(2 if a.tick % 7 == 0 else 1):  # not in lock step
                if not b.finished:
                    b.step()
            if a.tick == 50:  # reading one does not disturb the other either
                a.get("ship1.heading"), b.get("autopilot2.rudder_order")
    finally:
        a.close()
        b.close()
    assert columns(a.result_csv) == alone_one
    assert columns(b.result_csv) == alone_two


@pytest.mark.parametrize("shared", [False, True], ids=["own_disturbances", "shared_disturbances"])
def test_the_same_scenario_twice_gives_byte_identical_csvs(shared, fmus_dir, tmp_path):
    data = scenario([1, 2], shared=shared)
    first = run(data, fmus_dir, tmp_path / "first").read_bytes()
    second = run(data, fmus_dir, tmp_path / "second").read_bytes()
    assert first == second
    assert first.count(b"\n") == round(STOP / 0.1) + 2  # header + every step
