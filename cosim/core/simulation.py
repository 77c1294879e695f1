"""The Python API of the master (the CLI is a thin user of it).

    from cosim.core import simulation
    with simulation.Simulation("scenarios/course_change.toml", fmus="fmus", out="results/cc") as sim:
        sim.run()                       # or: sim.initialize(); sim.step(); sim.get("ship.heading")
    print(sim.result_csv, sim.metadata["status"])

Initialization: every component enters initialization mode and gets its parameters
and start values; then, in ``order`` (the scenario's, else the file's), each receives
its inputs from the components already initialized and leaves initialization mode, so
that outputs at t0 (e.g. the autopilot's first order) see the initial state.
"""
from __future__ import annotations

import math
import operator
import shutil
import tempfile
import time as wallclock
from pathlib import Path
from typing import Callable, Optional, Union

from ..errors import FmuCallError, ScenarioError, SimulationError
from . import algorithms, batch, recorder
from . import pacing as pacing_mod
from . import scenario as scenario_mod
from . import system as system_mod
from .columns import definitions_to_json
from .instance import C_TYPES as _C_TYPE
from .instance import Instance
from .scenario import Scenario
from .system import Endpoint, Setting


class Coupling:
    """Batched exchange of connected values (one get and one set per FMU and type).

    Each component's outputs are *visible* as they were at its latest communication
    point: ``refresh`` reads them there, and transfers and logging use what was read.
    So a component with a longer step shows its outputs held between its own
    communication points, never the values it already computed for the end of a step
    that has not been reached (the algorithms decide when to refresh).

    The visible values live in one C array per FMI type (a list for String), which each
    component's batched fmi2Get* fills in place; a target's batched fmi2Set* takes its
    values from there with one ``operator.itemgetter`` (converted and summed in Python
    only where a connection has a unit conversion, a gain, an offset or several terms)."""

    def __init__(self, instances: dict, links: list, observed: dict):
        self.instances = instances
        self.links = links
        self.observed = observed  # component -> {type: [value references]} read at refresh
        # where each observed value is kept: (component, type, value reference) -> index
        # into self.stores[type]; each component's references of a type are contiguous
        self._index: dict = {}
        sizes: dict = {}
        for name in instances:
            for vtype, refs in observed.get(name, {}).items():
                for ref in refs:
                    self._index[(name, vtype, ref)] = sizes.get(vtype, 0)
                    sizes[vtype] = sizes.get(vtype, 0) + 1
        self.stores = {vtype: ([None] * n if vtype == "String" else (_C_TYPE[vtype] * n)())
                       for vtype, n in sizes.items()}
        self._reads = {name: [instance.filler(vtype, refs, self.stores[vtype],
                                              self._index[(name, vtype, refs[0])])
                              for vtype, refs in observed.get(name, {}).items() if refs]
                       for name, instance in instances.items()}
        self._writes: dict = {name: [] for name in instances}
        grouped: dict = {}
        summed: dict = {}  # connection -> its terms, for the connections that add several outputs
        for link in links:
            target = link.target
            term = (self._index[_key(link.source)], None if link.convert.identity else link.convert)
            if link.terms > 1:
                if link.connection in summed:
                    summed[link.connection].append(term)
                    continue
                summed[link.connection] = [term]
                term = (None, _Sum(summed[link.connection]))  # the sum of its terms
            sources, refs = grouped.setdefault((target.component, target.variable.type), ([], []))
            sources.append(term)
            refs.append(target.variable.value_reference)
        for (component, vtype), (sources, refs) in grouped.items():
            store = self.stores[vtype]
            write = self.instances[component].writer(vtype, refs, _gatherer(sources), store)
            write.sources = sources  # (index, Conversion or None) or (None, _Sum) per value: for batch.py
            self._writes[component].append(write)

    def refresh(self, component: str) -> None:
        for read in self._reads[component]:
            read()

    def refresh_all(self) -> None:
        for component in self.instances:
            self.refresh(component)

    def transfer(self, targets) -> None:
        for component in targets:
            for write in self._writes[component]:
                write()

    def reads(self, component: str) -> list:
        """The functions that refresh ``component`` (one per FMI type), to call in turn."""
        return list(self._reads[component])

    def writes(self, component: str) -> list:
        """The functions that transfer ``component``'s inputs (one per FMI type)."""
        return list(self._writes[component])

    def apply(self, settings: list) -> None:
        grouped: dict = {}
        for s in settings:
            refs, vals = grouped.setdefault((s.target.component, s.target.variable.type), ([], []))
            refs.append(s.target.variable.value_reference)
            vals.append(s.value)
        for (component, vtype), (refs, vals) in grouped.items():
            self.instances[component].set(vtype, refs, vals)

    def location(self, endpoint: Endpoint) -> tuple:
        """(FMI type, index into ``stores[type]``) of an observed endpoint's visible value."""
        return endpoint.variable.type, self._index[_key(endpoint)]

    def reader(self, endpoints: list):
        """A function returning the visible values of ``endpoints`` (all observed) as a list."""
        by_type: dict = {}
        for position, e in enumerate(endpoints):
            by_type.setdefault(e.variable.type, []).append((position, self._index[_key(e)]))
        if not by_type:
            return lambda: []
        if len(by_type) == 1:
            (vtype, pairs), = by_type.items()
            pick, store = _picker([i for _, i in pairs]), self.stores[vtype]
            return lambda: list(pick(store))
        groups = [(_picker([i for _, i in pairs]), self.stores[vtype]) for vtype, pairs in by_type.items()]
        # the groups' values one after the other, then back into the endpoints' order
        positions = [position for pairs in by_type.values() for position, _ in pairs]
        order = _picker(sorted(range(len(positions)), key=positions.__getitem__))

        def read():
            values = []
            for pick, store in groups:
                values += pick(store)
            return list(order(values))
        return read

    def read(self, endpoints: list) -> list:
        """Visible values (live from the FMU for variables that are not observed)."""
        out = []
        for e in endpoints:
            i = self._index.get(_key(e))
            out.append(self.stores[e.variable.type][i] if i is not None else
                       self.instances[e.component].get(e.variable.type, [e.variable.value_reference])[0])
        return out


def _key(endpoint: Endpoint) -> tuple:
    return endpoint.component, endpoint.variable.type, endpoint.variable.value_reference


def _picker(indices: list):
    """store -> the values at ``indices`` as a sequence: a slice where they are
    consecutive (one value included), else an ``operator.itemgetter``."""
    if indices == list(range(indices[0], indices[0] + len(indices))):
        return operator.itemgetter(slice(indices[0], indices[0] + len(indices)))
    return operator.itemgetter(*indices)


def _gatherer(sources: list):
    """store -> a target's values: ``sources`` are (index, Conversion or None) or (None, _Sum)."""
    if all(convert is None for _, convert in sources):
        return _picker([i for i, _ in sources])
    terms = [(i, convert) for i, convert in sources]
    return lambda store: [store[i] if convert is None else convert(store[i]) if i is not None else convert(store)
                          for i, convert in terms]


class _Sum:
    """The value of a summing connection: the sum of its converted terms, in file order.
    Called with the store of visible values."""

    def __init__(self, terms: list):
        self.terms = terms  # (index into the store, Conversion or None)

    def __call__(self, store) -> float:
        # 0.0 + each term in order (not sum(): Python 3.12's sum() of floats compensates
        # rounding, which cosim/core/native_batch.c does not; this is the same on every version)
        total = 0.0
        for i, convert in self.terms:
            total += store[i] if convert is None else convert(store[i])
        return total


def observed_variables(system) -> dict:
    """What to read from each component at its communication points."""
    observed: dict = {}

    def add(endpoint):
        refs = observed.setdefault(endpoint.component, {}).setdefault(endpoint.variable.type, [])
        if endpoint.variable.value_reference not in refs:
            refs.append(endpoint.variable.value_reference)
    for link in system.links:
        add(link.source)
    for endpoint in system.logged:
        add(endpoint)
    for trigger in system.triggers:
        add(trigger.watched)
    return observed


class Simulation:
    def __init__(self, scenario: Union[str, Path, Scenario], fmus=None, out=None, logging_on: bool = False,
                 work_dir=None, pacing=None):
        """``work_dir``: where the FMUs are extracted while the run lasts (a fresh folder
        under it, removed at the end; default the system's temporary folder).
        ``pacing``: a real-time factor (``cosim.core.pacing.RealTime``) or a pacer object
        that ``run`` calls around its steps (see ``cosim.core.pacing``); None = as fast as possible."""
        self.scenario = scenario if isinstance(scenario, Scenario) else scenario_mod.load(scenario)
        # {fmus} in a scenario: the folder given, else fmus/ beside the scenario's folder
        self.fmus = Path(fmus).resolve() if fmus is not None else self.scenario.folder().parent / "fmus"
        self.system = system_mod.build(self.scenario, self.fmus)
        self.out = Path(out) if out is not None else Path("results") / self.scenario.name
        self.logging_on = logging_on
        self.work_dir = work_dir
        self.instances: dict[str, Instance] = {}
        self.tick = 0
        self.metadata: dict = {}
        self.result_csv = self.out / f"{self.scenario.name}.csv"
        self.metadata_json = self.out / f"{self.scenario.name}.metadata.json"
        self._recorder = None
        self._work = None
        self._started = None
        self._scheme = algorithms.SCHEMES[self.scenario.algorithm]
        self._advance = None  # step(tick) of the scheme, made at initialization
        self._batch = None  # the compiled path (cosim/core/batch.py), if this run can take it
        self.stepping = "python"  # which path the base steps take (the metadata's "stepping")
        self._ticks = self.system.ticks
        self._events = dict(self.system.events)
        self._armed = 0  # index of the next conditional event (they fire in sequence)
        self.fired: list = []  # (time, event index) of the conditional events that fired
        self.pacing = pacing_mod.pacer(pacing)
        self.interrupted: list = []  # SIGINTs received during run() (a pacer that waits looks at it)

    # ------------------------------------------------------------------ time
    def time_of(self, tick: int) -> float:
        if tick == self.system.ticks:
            return self.scenario.stop_time  # the last step ends exactly at the stop time
        return self.scenario.start_time + tick * self.scenario.step

    @property
    def time(self) -> float:
        return self.time_of(self.tick)

    @property
    def finished(self) -> bool:
        return self.tick >= self.system.ticks

    # ------------------------------------------------------------------ lifecycle
    def initialize(self) -> None:
        self._started = wallclock.perf_counter()
        created = not self.out.exists()
        self.out.mkdir(parents=True, exist_ok=True)
        if self.work_dir is not None:
            Path(self.work_dir).mkdir(parents=True, exist_ok=True)
        self._work = Path(tempfile.mkdtemp(prefix=f"cosim_{self.scenario.name}_", dir=self.work_dir))
        self._write_metadata("running")
        try:
            for name in self.system.order:
                self.instances[name] = Instance(name, self.system.interfaces[name], self._work,
                                                logging_on=self.logging_on)
            self.coupling = Coupling(self.instances, self.system.links, observed_variables(self.system))
            self._advance = self._scheme(self.coupling, self.system, self.time_of)
            t0, t1 = self.scenario.start_time, self.scenario.stop_time
            for instance in self.instances.values():
                instance.setup(t0, t1)
            settings = list(self.system.parameters)
            if self.system.steering is not None:
                settings.append(self.system.steering)
            settings += self._events.pop(0, [])
            self.coupling.apply(settings)
            self.coupling.refresh_all()  # initialization-mode values, for those not yet initialized
            for name in self.system.order:
                self.coupling.transfer(targets=(name,))
                self.instances[name].exit_initialization()
                self.coupling.refresh(name)
            columns = [column for column, _ in self.system.columns]
            self._recorder = recorder.CsvRecorder(self.result_csv, columns, self.scenario.logging.decimation)
            self._logged = self.coupling.reader(self.system.logged)  # logged endpoints are all observed
            self._conversions = [(i, c) for i, (_, c) in enumerate(self.system.columns) if not c.identity]
            self._record(final=False)
            why_not = batch.unsupported(self)
            if why_not is None:
                self._batch = batch.build(self, algorithms.schedule(self.coupling, self.system))
                self.stepping = "compiled"
            else:
                self.stepping = f"python ({why_not})"
        except BaseException as error:  # noqa: BLE001 - Ctrl-C too: the FMUs are closed, the metadata written
            self._fail(error)
            if isinstance(error, FmuCallError) and error.call != "fmi2Instantiate":
                # an FMU refusing the scenario's parameters or start values is bad input; nothing
                # was computed, so this run's files go (and its folder, if it made it)
                self._remove_outputs(created)
                source = self.scenario.source or self.scenario.name
                fmu = self.system.interfaces[error.instance].path.name if error.instance in self.system.interfaces \
                    else "its FMU"
                raise ScenarioError(f"{source}: component {error.instance!r} ({fmu}) refused the scenario's "
                                    f"values during initialization: "
                                    f"{error.args[0].split(': ', 1)[-1] if ': ' in error.args[0] else error}") \
                    from None
            raise self._as_simulation_error(error) from None

    def _remove_outputs(self, folder_created: bool) -> None:
        for path in (self.result_csv, self.metadata_json):
            path.unlink(missing_ok=True)
        if folder_created:
            try:
                self.out.rmdir()
            except OSError:
                pass

    def step(self) -> None:
        """Advance one base step."""
        self._steps(1)

    def _steps(self, limit: int) -> None:
        """Advance up to ``limit`` base steps, never past the next event (conditional
        events armed: one step, as they are looked at every communication point)."""
        tick = self.tick
        if tick >= self._ticks:
            raise SimulationError(f"{self.scenario.name}: already at the stop time")
        if not self.instances:
            raise SimulationError(f"{self.scenario.name}: not initialized (call initialize() first)")
        if self.metadata.get("status") != "running":  # its FMUs are closed; its metadata says how it ended
            raise SimulationError(f"{self.scenario.name}: the run has ended ({self.metadata.get('status')} "
                                  f"at t = {self.time:g} s); it cannot be stepped on")
        try:
            if tick in self._events:
                self.coupling.apply(self._events.pop(tick))
            n = 1
            if self._armed < len(self.system.triggers):
                self._check_triggers()
            elif limit > 1:  # batches end at multiples of limit (progress sees those ticks) and before events
                n = min(limit - tick % limit, min((e for e in self._events if e > tick), default=self._ticks) - tick)
            if self._batch is not None and self._batch.ready():
                self.tick, rows, failure = self._batch.run(tick, n)
                for row in rows:
                    self._record_row(*row)
                if failure is not None:
                    failure()
                return
            recording = self._recorder is not None
            for _ in range(n):
                self._advance(tick)
                self.tick = tick = tick + 1
                if recording and (tick % self._recorder.decimation == 0 or tick == self._ticks):
                    self._record(final=tick == self._ticks)
        except BaseException as error:  # noqa: BLE001 - Ctrl-C too: the FMUs are closed, the metadata written
            self._fail(error)
            raise self._as_simulation_error(error) from None

    def run(self, progress: Optional[Callable[[int, int], None]] = None, real_time=None) -> dict:
        """Initialize (if needed), run to the stop time, close; return the metadata.

        ``real_time``: pace the run at this factor of wall time (as ``pacing``); a pacer
        whose ``after_step`` returns False stops the run there (status 'stopped').

        Ctrl-C (SIGINT) is deferred to the end of the current step: the FMUs run in
        this interpreter, and a KeyboardInterrupt raised inside one would make it fail
        fatally. The run then stops cleanly with status 'interrupted'."""
        import signal
        import threading
        interrupted = self.interrupted
        if real_time is not None:
            self.pacing = pacing_mod.pacer(real_time)
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGINT, lambda number, frame: interrupted.append(number))
        try:
            if not self.instances:
                self.initialize()
            total = self.scenario.ticks
            paced = self.pacing
            if paced is not None:
                paced.start(self)
            # paced: one base step at a time (the pacer waits after each); else batches
            # of up to batch.BATCH base steps, Ctrl-C and progress seen between them
            limit = 1 if paced is not None else batch.BATCH
            while not self.finished:
                if interrupted:
                    raise KeyboardInterrupt
                self._steps(limit)
                if paced is not None and not paced.after_step(self):
                    break  # stopped by the pacer (a live run's Stop): close() says 'stopped'
                if progress is not None:
                    progress(self.tick, total)
            if interrupted:
                raise KeyboardInterrupt
        except BaseException as error:
            if self.metadata.get("status") == "running":
                self._fail(error)
            raise
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        self.close()
        return self.metadata

    def close(self, status: str = "completed") -> None:
        if self._recorder is not None:
            self._recorder.close()
        for instance in self.instances.values():
            instance.close()
        self._remove_work()
        if not self.metadata or self.metadata.get("status") == "running":
            if status == "completed" and not self.finished:
                status = "stopped"  # closed before the stop time (step-by-step use)
            self._write_metadata(status)

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace):
        if self.metadata.get("status") == "running":
            self.close("completed" if error is None else "failed")
        return False

    # ------------------------------------------------------------------ access by name
    def _endpoint(self, dotted: str) -> Endpoint:
        component, _, variable = dotted.partition(".")
        if component not in self.system.interfaces:
            raise KeyError(f"no component {component!r} (components: {', '.join(self.system.interfaces)})")
        return Endpoint(component, self.system.interfaces[component].variable(variable, component))

    def get(self, dotted: str):
        return self.coupling.read([self._endpoint(dotted)])[0]

    def set(self, dotted: str, value) -> None:
        endpoint = self._endpoint(dotted)
        self.coupling.apply([Setting(endpoint, value)])
        self.coupling.refresh(endpoint.component)  # outputs with direct feedthrough may follow

    # ------------------------------------------------------------------ internals
    def _check_triggers(self) -> None:
        """Conditional events take effect at the first communication point where they hold."""
        while self._armed < len(self.system.triggers):
            trigger = self.system.triggers[self._armed]
            if not trigger.holds(self.coupling.read([trigger.watched])[0]):
                return
            self.coupling.apply(trigger.settings)
            self.fired.append((self.time, trigger.index))
            self._armed += 1

    def _record(self, final: bool) -> None:
        if final or self.tick % self._recorder.decimation == 0:
            self._record_row(self.tick, self._logged())

    def _record_row(self, tick: int, values: list) -> None:
        """The CSV row of ``tick``: the logged visible values, converted to the logging units."""
        if self._conversions:
            for i, convert in self._conversions:
                values[i] = convert(values[i])
        self._recorder.record(self.time_of(tick), values)

    def _fail(self, error: BaseException) -> None:
        status = "interrupted" if isinstance(error, KeyboardInterrupt) else "failed"
        if self._recorder is not None:
            self._recorder.close()
        for instance in self.instances.values():
            instance.close()
        self._remove_work()
        self._write_metadata(status, error=str(error))

    def _remove_work(self) -> None:
        if self._work is not None:
            shutil.rmtree(self._work, ignore_errors=True)
            if self.work_dir is not None:
                try:
                    Path(self.work_dir).rmdir()  # only if nothing else is in it
                except OSError:
                    pass

    def _as_simulation_error(self, error: BaseException) -> BaseException:
        if isinstance(error, KeyboardInterrupt):
            return error
        rows = self._recorder.rows if self._recorder is not None else 0
        text = (f"{self.scenario.name}: stopped at t = {self.time:g} s: {error}\n"
                f"partial results ({rows} rows): {self.result_csv}; metadata: {self.metadata_json}")
        return SimulationError(text)

    def _write_metadata(self, status: str, error: str = "") -> None:
        sc = self.scenario
        fmus = {name: {"path": str(i.path), "model_identifier": i.model_identifier, "guid": i.guid,
                       "sha256": i.sha256, "generation_tool": i.generation_tool,
                       "fmi_version": i.fmi_version, "step": self.system.multiples[name] * sc.step}
                for name, i in self.system.interfaces.items()}
        seeds = {f"{s.target.component}.{s.target.variable.name}": s.value for s in self.system.parameters
                 if "seed" in s.target.variable.name}
        self.metadata = {
            "scenario": sc.name,
            "scenario_file": str(sc.source) if sc.source else None,
            "status": status,
            "error": error or None,
            "time_reached": self.time,
            "start_time": sc.start_time,
            "stop_time": sc.stop_time,
            "base_step": sc.step,
            "algorithm": sc.algorithm,
            "stepping": self.stepping,
            "order": self.system.order,
            "steering_step": sc.steering.step if sc.steering else None,
            "seeds": seeds,
            "conditional_events_fired": [{"time": t, "event": i} for t, i in self.fired],
            "fmus": fmus,
            "results": str(self.result_csv),
            "column_units": self.system.column_units,
            "unit_definitions": definitions_to_json(self.system.unit_definitions),
            "rows": self._recorder.rows if self._recorder else 0,
            "wall_time_s": (wallclock.perf_counter() - self._started) if self._started else 0.0,
            "tools": recorder.tool_versions(),
            "scenario_definition": sc.model_dump(mode="json", by_alias=True, exclude={"source"}),
        }
        if self.pacing is not None:
            self.metadata.update(self.pacing.metadata())
        if math.isnan(self.metadata["wall_time_s"]):
            self.metadata["wall_time_s"] = None
        self.out.mkdir(parents=True, exist_ok=True)
        recorder.write_metadata(self.metadata_json, self.metadata)


def run(scenario, fmus=None, out=None, progress=None, logging_on: bool = False, real_time=None) -> Simulation:
    """Run a scenario file (or Scenario) to the end; return the closed Simulation.
    ``real_time``: pace it at this factor of wall time (see ``cosim.core.pacing``)."""
    sim = Simulation(scenario, fmus=fmus, out=out, logging_on=logging_on, pacing=real_time)
    sim.run(progress=progress)
    return sim
