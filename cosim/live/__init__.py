"""Live runs: a run paced to wall time, served as a local web page that shows what is computed
and steers the ship (pause, resume, stop, the heading set point and other controls).

    from cosim import live
    sim = live.run("scenarios/course_change.toml", real_time=10, port=0, announce=print)

``session`` is the pacer hook that the run calls between steps (every FMU call happens in
the run's thread), ``server`` the page's HTTP server (standard library + Server-Sent Events).
Layer: like study and sweep, it uses core (and errors) only.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from ..core import scenario as scenario_mod
from ..core import simulation
from .server import LiveServer
from .session import LiveSession, prepare

__all__ = ["LiveServer", "LiveSession", "prepare", "run", "serve", "simulation_for"]


def simulation_for(scenario, fmus=None, out=None, real_time: float = 1.0, setpoint: Optional[str] = None,
                   controls=(), start_paused: bool = True, logging_on: bool = False) -> simulation.Simulation:
    """A Simulation of ``scenario`` whose pacer is a LiveSession (checked before anything runs:
    the set point and the controls), not yet served: see ``serve``."""
    if not isinstance(scenario, scenario_mod.Scenario):
        scenario = scenario_mod.load(Path(scenario))
    scenario, setpoint, controls = prepare(scenario, fmus, setpoint, controls)
    sim = simulation.Simulation(scenario, fmus=fmus, out=out, logging_on=logging_on)
    sim.pacing = LiveSession(sim, setpoint, controls, real_time=real_time, start_paused=start_paused)
    return sim


def serve(sim, host: str = "127.0.0.1", port: int = 8765, announce: Callable[[str], None] = lambda text: None,
          progress=None) -> dict:
    """Serve the page of ``sim`` (from ``simulation_for``) while it runs; its metadata."""
    server = LiveServer(sim.pacing, host, port)
    try:
        announce(f"live page: {server.url}" + (" (press Start there)" if sim.pacing.state == "paused" else ""))
        return sim.run(progress=progress)
    finally:
        server.close()


def run(scenario, fmus=None, out=None, real_time: float = 1.0, host: str = "127.0.0.1", port: int = 8765,
        setpoint: Optional[str] = None, controls=(), start_paused: bool = True,
        announce: Callable[[str], None] = lambda text: None, progress=None, logging_on: bool = False):
    """Run ``scenario`` live: the page at the ``announce``d URL; the run waits for Start there when
    ``start_paused``. Returns the closed Simulation (its metadata has ``real_time`` and ``live``)."""
    sim = simulation_for(scenario, fmus, out, real_time, setpoint, controls, start_paused, logging_on)
    serve(sim, host, port, announce, progress)
    return sim
