"""Shared by the integration tests: the FMU folder, and stepping an ecos simulation."""
import numpy as np
import pytest


@pytest.fixture(scope="module")
def fmus(built_fmus):
    """The folder of the session's FMUs (build_fmus.py also put the third-party C FMUs
    in its thirdparty/ subfolder)."""
    folder = built_fmus["ShipPlant"].parent
    assert (folder / "thirdparty" / "LinearNomotoShip.fmu").exists()
    return folder


def step_ecos(sim, names, stop, h, parameter_set):
    """Initialize an ecospy simulation, step it to ``stop``, return the signals
    ('component.variable') at t0 and after every step, then free it."""
    rows = []
    try:
        sim.init(parameter_set=parameter_set)
        for k in range(round(stop / h) + 1):
            rows.append([sim.get_real(n.replace(".", "::")) for n in names])
            if k < round(stop / h):
                sim.step()
    finally:
        sim.terminate()
        sim.free()
    return np.array(rows)
