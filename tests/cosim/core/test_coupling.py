"""The coupling's store of visible values (cosim/core/simulation.py, Coupling): one C
array per FMI type that the batched fmi2Get* calls fill in place, read back for the
transfers and the logged columns by position."""
from __future__ import annotations

import math

from cosim.core import simulation
from tests.support.scenarios import build_scenario, loop_dict, read_rows

# Real and Integer columns interleaved, of all three components
MIXED = ["autopilot.steering_operations", "ship.heading", "ship.rudder_hold_samples", "disturbances.heading",
         "autopilot.rudder_order", "ship.yaw_rate", "autopilot.rudder_order_changes"]


def _live(sim, dotted):
    component, variable = dotted.split(".")
    v = sim.system.interfaces[component].variable(variable, component)
    return sim.instances[component].get(v.type, [v.value_reference])[0]


def test_each_logged_column_holds_its_own_variable_as_the_fmu_reports_it_with_real_and_integer_columns_mixed(
        fmus_dir, tmp_path):
    data = loop_dict(stop_time=20.0)
    data["components"]["ship"]["parameters"] = {"rudder_hold_interval": 0.5}  # samples count up
    data["logging"] = {"variables": MIXED}
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    sim.initialize()
    live = []
    while not sim.finished:
        sim.step()
        if sim.tick in (1, 80, 200):
            live.append([sim.time] + [_live(sim, c) for c in MIXED])
    sim.close()
    header, rows = read_rows(sim.result_csv)
    assert header == ["time"] + MIXED
    by_time = {float(row[0]): row for row in rows}
    for expected in live:
        row = by_time[expected[0]]
        for column, text, value in zip(header, row, expected):
            if isinstance(value, int):
                assert text == str(value), column  # an Integer column is written as an integer
            else:
                assert float(text) == value, column
    samples = [int(r[3]) for r in rows]
    assert samples[-1] > samples[0] and max(int(r[7]) for r in rows) > 0  # the integers move


def test_a_transfer_delivers_each_source_to_its_own_input(fmus_dir, tmp_path):
    """The ship's inputs come from two components (one batched fmi2SetReal): after each
    Jacobi step each input holds its source's output as visible at that step's start."""
    data = loop_dict(stop_time=5.0)
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    sim.initialize()
    pairs = [(c["from"], c["to"]) for c in data["connections"]]
    for _ in range(30):
        before = {source: _live(sim, source) for source, _ in pairs}
        sim.step()
        for source, target in pairs:
            assert _live(sim, target) == before[source], (source, target)
    assert not math.isnan(_live(sim, "ship.heading"))
    sim.close()
