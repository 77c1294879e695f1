"""One FMU instance and FMI 2.0's rules after an error (sections 2.1.3-2.1.5): which calls
still reach the FMU, and which messages are reported; a run that an FMU stops raises a
SimulationError naming the instance, the call and the time, with the rows up to then on
disk and metadata 'failed'."""
from __future__ import annotations

import json

import pytest

from cosim.core import simulation
from cosim.core.instance import FmuCallError, Instance
from cosim.core.model_description import read
from cosim.errors import ScenarioError
from tests.support.scenarios import build_scenario, failing_loop, loop_dict, read_rows


def test_an_error_at_initialization_gets_no_fmi2terminate(fmus_dir, tmp_path, fmi_calls):
    """FMI 2.0: fmi2Terminate only after initialization; an instance still in
    initialization mode when the run fails gets fmi2FreeInstance only."""
    data = loop_dict(5.0)
    data["components"]["ship"]["parameters"] = {"T": -1.0}  # refused in initialization mode
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    with pytest.raises(ScenarioError, match="refused T = -1"):  # bad input: the FMU refused a value
        sim.run()
    # the others were still in initialization mode: freed, not terminated
    calls = [(who, c) for who, c in fmi_calls if c in ("terminate", "freeInstance")]
    assert [c for _, c in calls] == ["freeInstance"] * 3, calls


def test_an_error_message_of_an_earlier_run_is_not_reported_again(fmus_dir, tmp_path):
    fmu = read(fmus_dir / "ShipPlant.fmu")
    messages = []
    for kind in ("error", "discard"):
        ship = Instance("ship", fmu, tmp_path / kind)
        try:
            ship.setup(0.0, 10.0)
            ship.set("Real", [fmu.variables["fault_time"].value_reference], [0.0])
            ship.set("String", [fmu.variables["fault_kind"].value_reference], [kind])
            ship.exit_initialization()
            with pytest.raises(FmuCallError) as info:
                ship.do_step(0.0, 0.1)
            messages.append(str(info.value))
        finally:
            ship.close()
    assert "injected fault (error)" in messages[0]
    assert messages[1].endswith("returned Discard") and "injected" not in messages[1], messages[1]


def test_an_fmu_error_mid_run_stops_the_master(fmus_dir, tmp_path, fmi_calls):
    sim = simulation.Simulation(build_scenario(failing_loop()), fmus=fmus_dir, out=tmp_path)
    with pytest.raises(simulation.SimulationError) as info:
        sim.run()
    text = str(info.value)
    assert "stopped at t = 5 s" in text
    assert "FMU instance 'ship'" in text and "fmi2SetReal" in text and "returned Error" in text
    assert "T = -1" in text  # the FMU's own log message is passed on
    assert sim.tick == 50 and sim.time == 5.0
    # the CSV holds the rows t = 0 .. 5 s
    header, rows = read_rows(sim.result_csv)
    times = [float(r[0]) for r in rows]
    assert len(rows) == 51 and times[0] == 0.0 and times[-1] == 5.0
    assert all(len(r) == len(header) for r in rows)
    meta = json.loads(sim.metadata_json.read_text())
    assert meta["status"] == "failed" and meta["time_reached"] == 5.0 and meta["rows"] == 51
    assert "fmi2SetReal" in meta["error"] and "'ship'" in meta["error"]
    # every instance is closed; the failed one got nothing but terminate/free after the error
    assert {n: i.state for n, i in sim.instances.items()} == dict.fromkeys(sim.instances, "closed")
    ship = [call for who, call in fmi_calls if who == "ship"]
    failing = max(i for i, call in enumerate(ship) if call == "setReal")
    # FMI 2.0 2.1.3: after fmi2Error only fmi2FreeInstance (fmi2Terminate only after a Discard)
    assert ship[failing + 1:] == ["freeInstance"], ship[failing - 2:]
    assert ship.count("doStep") == 50
    # and the Instance refuses anything further itself
    with pytest.raises(FmuCallError, match="refused"):
        sim.instances["ship"].do_step(5.0, 0.1)
    with pytest.raises(FmuCallError, match="refused"):
        sim.instances["ship"].get("Real", [0])
    assert ship == [call for who, call in fmi_calls if who == "ship"]  # no new call reached fmpy
    sim.close()
    assert json.loads(sim.metadata_json.read_text())["status"] == "failed"  # not overwritten


def test_an_fmu_refusing_a_value_at_initialization_is_bad_input_naming_the_scenario_and_leaves_no_folder(
        fmus_dir, tmp_path):
    data = loop_dict(10.0)
    data["components"]["ship"]["parameters"] = {"T": -1.0}
    path = tmp_path / "refused.toml"
    path.write_text("")
    sim = simulation.Simulation(build_scenario(data, str(path), path), fmus=fmus_dir, out=tmp_path / "out")
    with pytest.raises(ScenarioError) as info:
        sim.run()
    text = str(info.value)
    assert text.startswith(str(path)) and "component 'ship' (ShipPlant.fmu)" in text
    assert "refused T = -1" in text and "during initialization" in text
    assert text.count("refused T = -1") == 1
    assert not (tmp_path / "out").exists()  # nothing was computed: no results folder


def test_the_instance_state_machine_after_an_error(fmus_dir, tmp_path):
    """Between the failing call and the master's clean-up: 'error' allows getters only."""
    from cosim.core import model_description
    from cosim.core.instance import Instance
    interface = model_description.read(fmus_dir / "ShipPlant.fmu")
    inst = Instance("lonely_ship", interface, tmp_path)
    try:
        inst.setup(0.0, 10.0)
        inst.exit_initialization()
        assert inst.state == "stepping"
        ref_T = interface.variables["T"].value_reference
        ref_h = interface.variables["heading"].value_reference
        inst.do_step(0.0, 0.1)
        with pytest.raises(FmuCallError, match="fmi2SetReal at t = 0.1 s returned Error"):
            inst.set("Real", [ref_T], [-1.0])
        assert inst.state == "error"
        assert inst.get("Real", [ref_h]) == [0.0]  # getters are still allowed
        with pytest.raises(FmuCallError, match="refused: the instance reported an error"):
            inst.do_step(0.1, 0.1)
    finally:
        inst.close()
    assert inst.state == "closed" and not inst.dir.exists()
