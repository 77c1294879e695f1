"""One FMU instance and FMI 2.0's rules after an error (sections 2.1.3-2.1.5): which calls
still reach the FMU, and which messages are reported."""
from __future__ import annotations

import pytest

from cosim.core import simulation
from cosim.core.instance import FmuCallError, Instance
from cosim.core.model_description import read
from tests.support.scenarios import build_scenario, loop_dict


def test_an_error_at_initialization_gets_no_fmi2terminate(fmus_dir, tmp_path, fmi_calls):
    """FMI 2.0: fmi2Terminate only after initialization; an instance still in
    initialization mode when the run fails gets fmi2FreeInstance only."""
    data = loop_dict(5.0)
    data["components"]["ship"]["parameters"] = {"T": -1.0}  # refused in initialization mode
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    with pytest.raises(simulation.SimulationError, match="refused T = -1"):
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
