"""A live run: the pacer hook that publishes what is computed and takes the page's commands.

``LiveSession`` is a pacer (``cosim.core.pacing``): ``Simulation.run`` calls it before the
first step and after every step, in the thread that runs the FMUs. The web server's
threads only queue commands and read published samples; every FMU call (a set point
change) is made here, between two steps, so it reaches the FMUs at the next step exactly
like a scenario event at that tick, and it is recorded in the metadata (``live.changes``).

What is shown and what can be changed is found from the scenario, not from component names:

* the heading set point: the input connected to nothing that the scenario sets (an event
  or a parameter) to the value its ``metrics.course_keeping.setpoint_deg`` names, e.g.
  ``autopilot.heading_setpoint`` in course_change.toml; or the variable given (``--setpoint``).
  It is added to the logged columns, so the CSV has the ordered heading.
* the sea state: every component whose modelDescription has a tunable parameter named
  ``sea_state`` (the Disturbances FMU's, Table 2.1 classes 0-9) gets a control, limited to
  the declared min/max; it is added to the logged columns, so the CSV shows the change.
* more controls (``--control``), e.g. ``disturbances.wind_equivalent_rudder``: an input
  connected to nothing, or a tunable parameter (a fixed one, such as the Disturbances
  FMU's ``wave_components``, is refused: it cannot change after initialization).
* the signals: heading and rudder order as the scenario's ``metrics.course_keeping`` names
  them (else the logged variables named ``heading`` and ``rudder_order``); rudder angle and
  the track from the logged variables named ``rudder_angle``, ``position_north`` and
  ``position_east``. What a scenario does not log is not plotted.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..core import scenario as scenario_mod
from ..core import system as system_mod
from ..core.pacing import RealTime
from ..core.system import Endpoint, Setting
from ..errors import ScenarioError

ANGLE_UNITS = {"rad": 180.0 / math.pi, "deg": 1.0}  # FMU unit -> factor to the page's degrees
SIGNALS = (  # role, label, metrics.course_keeping key, variable name
    ("heading", "heading", "heading", "heading"),
    ("rudder_order", "rudder order", "rudder", "rudder_order"),
    ("rudder_angle", "rudder angle", None, "rudder_angle"),
    ("north", "north", None, "position_north"),
    ("east", "east", None, "position_east"),
)


SEA_STATE = "sea_state"  # the tunable parameter a sea-state control is found by (any component)


@dataclass(frozen=True)
class Control:
    """A variable the page can set: shown in ``page_unit``; ``factor`` converts to it."""
    key: str
    endpoint: Endpoint
    page_unit: str
    factor: float
    label: str = ""

    @property
    def dotted(self) -> str:
        return f"{self.endpoint.component}.{self.endpoint.variable.name}"

    def bounds(self) -> tuple:
        """The declared min and max in page units (None where not declared)."""
        v = self.endpoint.variable
        return tuple(None if b is None else b * self.factor for b in (v.min, v.max))

    def problem(self, value: float):
        """Why the page's ``value`` cannot be set (declared type and range), or None."""
        v = self.endpoint.variable
        if v.type == "Integer" and value != round(value):
            return f"{self.dotted} is an Integer: {value:g} is not a whole number"
        low, high = self.bounds()
        if (low is not None and value < low) or (high is not None and value > high):
            return (f"{self.dotted} = {value:g} {self.page_unit}".rstrip() + " is outside its declared range "
                    f"{'-inf' if low is None else f'{low:g}'}..{'inf' if high is None else f'{high:g}'}")
        return None

    def describe(self) -> dict:
        low, high = self.bounds()
        return {"key": self.key, "variable": self.dotted, "unit": self.page_unit, "label": self.label or self.dotted,
                "type": self.endpoint.variable.type, "min": low, "max": high}


def _page_unit(variable) -> tuple[str, float]:
    if variable.unit in ANGLE_UNITS:
        return "deg", ANGLE_UNITS[variable.unit]
    return variable.unit or "", 1.0


def _fed(system) -> set:
    return {(l.target.component, l.target.variable.name) for l in system.links}


def _endpoint(system, dotted: str, what: str) -> Endpoint:
    component, _, name = dotted.partition(".")
    where = f"{system.scenario.source or system.scenario.name}: {what} {dotted!r}"
    if component not in system.interfaces or not name:
        raise ScenarioError(f"{where}: no component {component!r} (components: {', '.join(system.interfaces)})")
    try:
        variable = system.interfaces[component].variable(name, component)
    except (KeyError, ScenarioError) as error:
        raise ScenarioError(f"{where}: {str(error).strip(chr(39))}") from None
    return Endpoint(component, variable)


def find_sea_states(system) -> list:
    """``component.sea_state`` of every component whose modelDescription has a tunable Integer
    or Real parameter named ``sea_state`` (no component or FMU name is assumed)."""
    found = []
    for component, interface in system.interfaces.items():
        v = interface.variables.get(SEA_STATE)
        if v is not None and v.causality == "parameter" and v.variability == "tunable" and v.type in ("Integer", "Real"):
            found.append(f"{component}.{v.name}")
    return found


def control(system, dotted: str, key: str, what: str, label: str = "") -> Control:
    """A settable variable, checked: an input connected to nothing, or a tunable parameter."""
    endpoint = _endpoint(system, dotted, what)
    v = endpoint.variable
    where = f"{system.scenario.source or system.scenario.name}: {what} {dotted!r}"
    if v.causality == "input":
        if (endpoint.component, v.name) in _fed(system):
            raise ScenarioError(f"{where}: is connected (a connection overwrites it at every step)")
    elif v.causality != "parameter" or v.variability != "tunable":
        raise ScenarioError(f"{where}: is a {v.variability} {v.causality}: only an input connected to nothing "
                            f"or a tunable parameter can change during a run")
    if v.type not in ("Real", "Integer"):
        raise ScenarioError(f"{where}: is a {v.type}: the page sets numbers only")
    unit, factor = _page_unit(v)
    return Control(key, endpoint, unit, factor, label)


def find_setpoint(system) -> str:
    """The scenario's heading set point: the input connected to nothing that the scenario sets
    (an event or a parameter) to its ``metrics.course_keeping.setpoint_deg``; exactly one."""
    where = system.scenario.source or system.scenario.name
    wanted = (system.scenario.metrics.get("course_keeping") or {}).get("setpoint_deg")
    if wanted is None:
        raise ScenarioError(f"{where}: no heading set point is known (the scenario has no "
                            f"metrics.course_keeping.setpoint_deg): name it with --setpoint COMPONENT.VARIABLE")
    fed = _fed(system)
    settings = list(system.parameters) + [s for _, group in system.events for s in group]
    settings += [s for trigger in system.triggers for s in trigger.settings]
    found = []
    for s in settings:
        v = s.target.variable
        dotted = f"{s.target.component}.{v.name}"
        if (v.causality == "input" and (s.target.component, v.name) not in fed and v.unit in ANGLE_UNITS
                and isinstance(s.value, (int, float)) and math.isclose(s.value * ANGLE_UNITS[v.unit], wanted,
                                                                        rel_tol=1e-9, abs_tol=1e-9)
                and dotted not in found):
            found.append(dotted)
    if len(found) != 1:
        which = f"several ({', '.join(found)})" if found else "none"
        raise ScenarioError(f"{where}: the heading set point is the input connected to nothing that the scenario "
                            f"sets to metrics.course_keeping.setpoint_deg = {wanted:g} deg; found {which}: name it "
                            f"with --setpoint COMPONENT.VARIABLE")
    return found[0]


def _column_of(system, metric_key: Optional[str]) -> Optional[str]:
    spec = system.scenario.metrics.get("course_keeping") or {}
    return spec.get(metric_key) if metric_key else None


def signals(system) -> list:
    """(role, label, index into the logged endpoints, factor to the page unit, page unit)."""
    columns = [name for name, _ in system.columns]
    out = []
    for role, label, metric_key, variable in SIGNALS:
        column = _column_of(system, metric_key)
        index = columns.index(column) if column in columns else next(
            (i for i, e in enumerate(system.logged) if e.variable.name == variable), None)
        if index is not None:
            unit, factor = _page_unit(system.logged[index].variable)
            out.append((role, label, index, factor, unit))
    return out


def with_logged(scenario, dotted: str):
    """The scenario with ``dotted`` among its logged variables (the CSV gets the ordered heading,
    the sea state)."""
    logged = scenario.logging.variables
    names = list(logged.values()) if isinstance(logged, dict) else list(logged)
    names = [n if isinstance(n, str) else n.variable for n in names]
    if dotted in names:
        return scenario
    data = scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
    if isinstance(logged, dict):
        data["logging"]["variables"][dotted] = dotted
    else:
        data["logging"]["variables"].append(dotted)
    return scenario_mod.from_dict(data, scenario.source or scenario.name, scenario.source)


def prepare(scenario, fmus: Optional[Path], setpoint: Optional[str] = None, controls=()):
    """(scenario to run, set point variable, extra control variables), checked before a run."""
    fmus = Path(fmus).resolve() if fmus is not None else scenario.folder().parent / "fmus"
    system = system_mod.build(scenario, fmus)
    setpoint = setpoint or find_setpoint(system)
    control(system, setpoint, "setpoint", "set point")
    for dotted in controls:
        control(system, dotted, dotted, "control")
    scenario = with_logged(scenario, setpoint)
    for dotted in find_sea_states(system):
        scenario = with_logged(scenario, dotted)
    return scenario, setpoint, list(controls)


class LiveSession:
    """The live hook of one Simulation (see the module docstring); ``start_paused``: the run
    waits for Resume on the page before its first step."""

    def __init__(self, sim, setpoint: str, controls=(), real_time: float = 1.0, start_paused: bool = True):
        self.sim = sim
        self.pacer = RealTime(real_time)
        system = sim.system
        self.controls = {"setpoint": control(system, setpoint, "setpoint", "set point", "heading set point")}
        for dotted in controls:
            self.controls[dotted] = control(system, dotted, dotted, "control")
        sea_states = find_sea_states(system)
        for dotted in sea_states:
            label = "sea state" + (f" ({dotted.partition('.')[0]})" if len(sea_states) > 1 else "")
            self.controls[dotted] = control(system, dotted, dotted, "sea state", label)
        self.signals = signals(system)
        self._setpoint = self.controls["setpoint"]
        self._read = sim_reader(sim, [system.logged[i] for _, _, i, _, _ in self.signals] + [self._setpoint.endpoint])
        self.changes: list = []  # the page's changes, as recorded in the metadata
        self.samples: list = []  # [t, signal values (page units)..., set point (deg)]
        self.state = "paused" if start_paused else "running"
        self.url = None
        self._commands: list = []
        self._changed = threading.Condition()
        self._stop = False

    # ---- what the server calls (other threads)
    def command(self, action: str, key: Optional[str] = None, value=None) -> None:
        """Queue a command: pause, resume, stop, or set (``key`` a control, ``value`` in page units).
        Bad commands raise ScenarioError (the server answers 400 with the message)."""
        if action == "set":
            if key not in self.controls:
                raise ScenarioError(f"no control {key!r} (controls: {', '.join(self.controls)})")
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ScenarioError(f"{self.controls[key].dotted}: {value!r} is not a number") from None
            if not math.isfinite(value):
                raise ScenarioError(f"{self.controls[key].dotted}: {value!r} is not a finite number")
            problem = self.controls[key].problem(value)
            if problem:
                raise ScenarioError(problem)
        elif action not in ("pause", "resume", "stop"):
            raise ScenarioError(f"unknown action {action!r} (pause, resume, stop, set)")
        with self._changed:
            self._commands.append((action, key, value))
            self._changed.notify_all()

    def describe(self) -> dict:
        return {"scenario": self.sim.scenario.name, "setpoint": self._setpoint.dotted, "start_time": self.sim.scenario.start_time,
                "stop_time": self.sim.scenario.stop_time, "real_time_factor": self.pacer.factor,
                "signals": [{"role": r, "label": label, "unit": u} for r, label, _, _, u in self.signals],
                "controls": [c.describe() for c in self.controls.values()]}

    def snapshot(self, cursor: int, timeout: float) -> tuple[int, dict]:
        """Wait up to ``timeout`` s for samples after ``cursor``; (new cursor, message)."""
        with self._changed:
            if len(self.samples) <= cursor and self.state in ("running", "paused"):
                self._changed.wait(timeout)
            new = self.samples[cursor:cursor + 5000]
            return cursor + len(new), {"state": self.state, "time": self.sim.time, "samples": new,
                                       "changes": list(self.changes)}

    # ---- the pacer hook (the simulation's thread)
    def start(self, sim) -> None:
        self._publish()
        self._obey()
        self.pacer.start(sim)

    def after_step(self, sim) -> bool:
        self._publish()
        if not self._obey():
            return False
        self.pacer.wait_until(sim.time)
        return True

    def finish(self) -> None:
        with self._changed:
            self.state = {"completed": "finished"}.get(self.sim.metadata.get("status"),
                                                         self.sim.metadata.get("status", "finished"))
            self._changed.notify_all()

    def metadata(self) -> dict:
        return {"real_time": self.pacer.summary(),
                "live": {"url": self.url, "controls": {k: c.dotted for k, c in self.controls.items()},
                         "changes": list(self.changes), "stopped_from_page": self._stop}}

    # ---- internals
    def _publish(self) -> None:
        values = self._read()
        row = [self.sim.time] + [values[i] * f for i, (_, _, _, f, _) in enumerate(self.signals)]
        row.append(values[-1] * self._setpoint.factor)
        with self._changed:
            self.samples.append(row)
            self._changed.notify_all()

    def _obey(self) -> bool:
        """Apply the queued commands; wait while paused. False: stop the run."""
        while True:
            with self._changed:
                commands, self._commands = self._commands, []
                if not commands and self.state == "paused" and not self._stop and not self.sim.interrupted:
                    self._changed.wait(0.2)  # short: Ctrl-C is seen within 0.2 s while paused
                    commands, self._commands = self._commands, []
            for action, key, value in commands:
                self._apply(action, key, value)
            if self._stop:
                return False
            if self.state != "paused" or self.sim.interrupted:
                return True

    def _apply(self, action, key, value) -> None:
        if action == "set":
            c = self.controls[key]
            raw = value / c.factor
            if c.endpoint.variable.type == "Integer":
                raw = int(round(raw))
            self.sim.coupling.apply([Setting(c.endpoint, raw)])  # as a scenario event at this tick
            with self._changed:
                self.changes.append({"time": self.sim.time, "tick": self.sim.tick, "variable": c.dotted,
                                     "value": raw, "unit": c.endpoint.variable.unit, "page_value": value,
                                     "page_unit": c.page_unit})
            return
        with self._changed:
            if action == "pause" and self.state == "running":
                self.state = "paused"
                self.pacer.pause()
            elif action == "resume" and self.state == "paused":
                self.state = "running"
                self.pacer.resume()
            elif action == "stop":
                self._stop = True
                self.state = "stopping"
            self._changed.notify_all()


def sim_reader(sim, endpoints: list):
    """Values of ``endpoints`` as the simulation sees them (the live FMU value where not observed)."""
    return lambda: sim.coupling.read(endpoints)
