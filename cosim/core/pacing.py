"""Real-time pacing: simulated time kept in step with wall time.

A pacer is the one hook ``Simulation.run`` calls around its steps (``start`` once before
the first step, ``after_step`` after each); it never touches a value, so a paced run's
CSV is byte-identical to an unpaced one. ``RealTime(factor)`` waits until the wall time
that the absolute schedule gives the simulated time just reached,

    due(t) = wall0 + (t - t0) / factor        (monotonic clock; wall0 = when the run starts)

so that sleeping late never accumulates into drift: a step that ends after its due time
(an *overrun*: the machine cannot keep up) is counted with its lag, and the steps after it
run without waiting until the schedule is met again. Paused time (a live run) moves the
schedule on by the time paused.
"""
from __future__ import annotations

import math
import time as wallclock
from typing import Callable

from ..errors import ScenarioError


class RealTime:
    """Pace a run at ``factor`` times real time (1 = real time, 10 = ten times faster)."""

    def __init__(self, factor: float = 1.0, clock: Callable[[], float] = wallclock.monotonic,
                 sleep: Callable[[float], None] = wallclock.sleep):
        try:
            factor = float(factor)
        except (TypeError, ValueError):
            raise ScenarioError(f"real-time factor {factor!r} is not a number") from None
        if not math.isfinite(factor) or factor <= 0.0:
            raise ScenarioError(f"real-time factor {factor:g} must be a positive finite number "
                                f"(1 = real time, 10 = ten times faster)")
        self.factor = factor
        self.clock = clock
        self.sleep = sleep
        self.overruns = 0
        self.worst_lag_s = 0.0
        self.steps = 0
        self.paused_s = 0.0
        self._wall0 = None
        self._sim0 = 0.0
        self._paused_at = None
        self._last = None  # (wall time the last step was released, its simulated time)

    # the hook Simulation.run calls
    def start(self, sim) -> None:
        self._wall0 = self.clock()
        self._sim0 = sim.time

    def after_step(self, sim) -> bool:
        """Wait for the due time of ``sim.time``; True (go on)."""
        self.wait_until(sim.time)
        return True

    def metadata(self) -> dict:
        return {"real_time": self.summary()}

    # the schedule
    def due(self, sim_time: float) -> float:
        return self._wall0 + (sim_time - self._sim0) / self.factor

    def wait_until(self, sim_time: float) -> None:
        self.steps += 1
        now = self.clock()
        lag = now - self.due(sim_time)
        self._last = (now if lag > 0.0 else now - lag, sim_time)
        if lag > 0.0:
            self.overruns += 1
            self.worst_lag_s = max(self.worst_lag_s, lag)
            return
        self.sleep(-lag)

    def pause(self) -> None:
        if self._paused_at is None:
            self._paused_at = self.clock()

    def resume(self) -> None:
        if self._paused_at is not None:
            paused = self.clock() - self._paused_at
            self.paused_s += paused
            if self._wall0 is not None:
                self._wall0 += paused  # the schedule moves on by the time paused
            self._paused_at = None

    def summary(self) -> dict:
        """factor; steps paced; overruns (steps that ended after their due time) and the worst
        lag (s); time paused (s); wall_s: from the start to the release of the last step, less
        the pauses, beside simulated_s (their ratio is the factor reached)."""
        wall = sim = None
        if self._last is not None:
            wall = self._last[0] - self._wall0  # _wall0 moved on by the pauses
            sim = self._last[1] - self._sim0
        return {"factor": self.factor, "steps": self.steps, "overruns": self.overruns,
                "worst_lag_s": self.worst_lag_s, "paused_s": self.paused_s,
                "wall_s": wall, "simulated_s": sim}


def pacer(real_time) -> RealTime | None:
    """``None``/``False`` -> no pacing; a number -> ``RealTime(number)``; a pacer as it is."""
    if real_time is None or real_time is False:
        return None
    if hasattr(real_time, "after_step"):
        return real_time
    return RealTime(real_time)
