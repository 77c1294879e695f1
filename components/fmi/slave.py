"""The FMI behaviour of every slave, written once, for any pure model of
``components.models``.

A per-FMU slave script defines ``class X(Fmi2Slave)`` directly, calls ``attach`` in
``__init__`` and ``do_step`` in ``do_step``, and ``install(X)`` copies the remaining
methods onto the class. Why not a common base class: pythonfmu 0.7.0's C layer
walks the ``__mro__`` of the classes in the slave module on every instantiation and
drops references it does not own; an intermediate base class is freed after a few
instantiations and the next one fails ("[ctor] findClass") or crashes (measured:
instantiate/free twice is enough). With ``X(Fmi2Slave)`` the MRO holds only
pythonfmu's and Python's own classes. Everything FMI lives here:

* variables generated from the model's ``VARIABLES`` table, with units, ranges and
  InitialUnknowns completed in the modelDescription (``model_description.py``);
* the FMI 2.0 state machine in one table (``states.py``): a call in a state that does
  not allow it is logged as an error naming the call and the state (fmi2Error through
  the status shim) and changes nothing; so is fmi2DoStep past a defined stopTime;
* values are checked when they are set: a refused parameter or input is not applied
  and is logged with status fmi2Error naming the variable and the value; the status
  shim (fmi_shim/status_shim.c) makes that call return fmi2Error;
* no Python exception ever leaves a slave method (pythonfmu would turn it into
  fmi2Fatal and free the instance, fmi-pitfalls item 5): it is logged with its
  traceback as an error and the call reports failure;
* every log message has '%' escaped (pythonfmu passes messages as printf formats);
* outputs are computed in exit_initialization_mode (valid before the first step);
* the FMU state holds the variables *and* the model's internal state, as JSON.
"""
from __future__ import annotations

import json
import math
import traceback

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from ..models.errors import ParameterError
from . import fast, fault, model_description, states
from .variables import normalise

_TYPES = {"real": Real, "integer": Integer, "string": String, "boolean": Boolean}
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output, "calculated": Fmi2Causality.calculatedParameter}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
                "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}
_DEFAULTS = {"real": math.nan, "integer": 0, "string": "", "boolean": False}
_CAST = {"real": float, "integer": int, "string": str, "boolean": bool}


_INVALID = "invalid serialized FMU state"
_STEP_COMPLETE, _INF = states.STEP_COMPLETE, math.inf  # looked up on every fmi2DoStep


_CURRENT = object()  # _log_failure: the traceback of the exception being handled

_STATE_KEYS = ("values", "model", "phase", "start_time", "stop_time", "initial_outputs", "time")


def _state_problem(state):
    """None if ``state`` looks like a snapshot of ours, else what is wrong with it."""
    if not isinstance(state, dict):
        return f"the FMU state is not one this FMU made ({type(state).__name__})"
    if _INVALID in state:
        return state[_INVALID]
    missing = [k for k in _STATE_KEYS if k not in state]
    if missing:
        return f"the FMU state is not one this FMU made (no {', '.join(missing)})"
    if state["phase"] not in states.STATES:
        return f"the FMU state has an unknown phase {state['phase']!r}"
    return None


def escape_percent(text: str) -> str:
    """pythonfmu hands messages to the host as printf formats: '%' must be '%%'."""
    return text.replace("%", "%%")


METADATA = dict(author="NFAD course-keeping toolkit developers", license="MIT", version="0.1.0",
                default_experiment=DefaultExperiment(start_time=0.0, stop_time=1000.0, step_size=0.1))


def attach(slave: Fmi2Slave, model_class) -> None:
    """Call from the slave's ``__init__`` after ``super().__init__``."""
    _SlaveMethods._attach(slave, model_class)


def do_step(slave: Fmi2Slave, current_time: float, step_size: float) -> bool:
    return _SlaveMethods.do_step(slave, current_time, step_size)


def install(cls):
    """Copy the shared FMI methods and metadata onto a slave class ``X(Fmi2Slave)``."""
    for name, value in vars(_SlaveMethods).items():
        if callable(value) and not name.startswith("__") and name not in ("_attach",):
            if name not in vars(cls):
                setattr(cls, name, value)
    for name, value in METADATA.items():
        setattr(cls, name, value)
    return cls


class _SlaveMethods:
    """Not a base class: a holder whose functions ``install`` copies onto a slave."""

    def _attach(self, model_class):
        self.model = model_class()
        fault.defaults(self.model)
        self.specs = normalise(fault.table(model_class), model_class.__name__)
        self._spec_by_name = {s.name: s for s in self.specs}
        self._phase = states.INSTANTIATED  # FMI 2.0 4.2.4, see states.py
        self._start_time = 0.0
        self._stop_time = None  # defined by fmi2SetupExperiment, else None
        self._stop_limit = states.stop_limit(None)  # a step may end up to there
        self._time = None  # the FMU's time: the start time, then where the last step ended
        self._initial_outputs = False
        self._warned = set()
        self._inputs_changed = False
        # the model's step_warning(h) depends on h and the parameters only: asked again
        # when the step size differs from the last one asked or a parameter was set
        self._step_warning = getattr(self.model, "step_warning", None)
        self._checked_step = None
        self._step_refusal = getattr(self.model, "step_refusal", None)  # models/protocol.py
        for spec in self.specs:
            self.register_variable(self._variable(spec))
        # value reference -> spec, per FMI type: the get/set paths below look names up
        # here directly instead of through pythonfmu's per-variable getter/setter lambdas
        self._by_vr = {kind: {var.value_reference: self._spec_by_name[var.name]
                              for var in self.vars.values() if isinstance(var, _TYPES[kind])}
                       for kind in _TYPES}
        fast.announce(self)  # the status shim's fast path (fast.py)

    # ------------------------------------------------------------------ variables
    def _variable(self, spec):
        kwargs = dict(causality=_CAUSALITY[spec.kind], description=spec.description,
                      variability=_VARIABILITY[spec.fmi_variability],
                      getter=lambda name=spec.name: getattr(self.model, name))
        if spec.kind in ("parameter", "input"):
            kwargs["setter"] = lambda value, s=spec: self._set(s, value)
        return _TYPES[spec.type](spec.name, **kwargs)

    def _set(self, spec, raw) -> None:
        try:
            value = spec.coerce(raw)
        except (TypeError, ValueError):
            self._refuse(spec.name, raw, f"is not a valid {spec.type}")
            return
        reason = spec.check(value)
        if reason:
            self._refuse(spec.name, value, reason)
            return
        if spec.kind == "parameter":
            if self._phase not in states.FIXED_SETTABLE and spec.variability == "fixed":
                self._refuse(spec.name, value, "is a fixed parameter: it can only be set before "
                                               "initialization ends")
                return
            previous = getattr(self.model, spec.name)
            setattr(self.model, spec.name, value)
            self._checked_step = None  # the step warning may change with a parameter
            error = self._validation_error()
            if error is not None and (error.name == spec.name or self._phase == states.STEP_COMPLETE):
                setattr(self.model, spec.name, previous)
                self._validation_error()  # restore the derived quantities
                self._refuse(error.name, error.value, error.reason)
                return
            if self._phase == states.STEP_COMPLETE and hasattr(self.model, "on_parameters_changed"):
                self.model.on_parameters_changed()
        else:
            setattr(self.model, spec.name, value)
            self._inputs_changed = True

    def _validation_error(self):
        try:
            self.model.validate()
        except ParameterError as error:
            return error
        return None

    def _refuse(self, name, value, reason) -> None:
        self.log_error(f"{self.instance_name}: refused {name} = {value!r}: {reason}")

    # ------------------------------------------------------------------ logging
    def log_error(self, message: str) -> None:
        self.log(escape_percent(message), Fmi2Status.error)

    def log_warning(self, message: str) -> None:
        self.log(escape_percent(message), Fmi2Status.warning)

    def log_info(self, message: str) -> None:
        self.log(escape_percent(message), Fmi2Status.ok)

    def _guarded(self, what: str, action, failure=None):
        """Run ``action``; log any exception with its traceback instead of raising."""
        try:
            return action()
        except Exception as error:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            self._log_failure(what, error)
        return failure

    def _log_failure(self, what: str, error: Exception, tb=_CURRENT) -> None:
        """What ``_guarded`` does with an exception: inside the ``except`` with the
        traceback being handled, or with ``tb``, the traceback from the frame of the
        callable that raised (``error.__traceback__.tb_next`` in the frame that caught
        it; ``error.__traceback__`` where C called it, the status shim's fast path), so
        that both paths log the same text."""
        if isinstance(error, ParameterError):
            self.log_error(f"{self.instance_name}: {what}: {error}")
            return
        self._phase = states.ERROR if self._phase == states.STEP_COMPLETE else self._phase
        text = traceback.format_exc() if tb is _CURRENT else "".join(
            traceback.format_exception(type(error), error, tb))
        self.log_error(f"{self.instance_name}: {what} failed:\n{text}")

    # ------------------------------------------------------------------ FMI calls
    def _allowed(self, call: str) -> bool:
        """The one check of the FMI 2.0 state machine (states.ALLOWED); a refused call is
        logged as an error and has no effect."""
        reason = states.refusal(call, self._phase)
        if reason is None or getattr(self, "_describing", False):
            return True
        self.log_error(f"{self.instance_name}: {reason}: refused, nothing changed")
        return False

    def setup_experiment(self, start_time=0.0, stop_time=None, tolerance=None):
        if not self._allowed("fmi2SetupExperiment"):
            return
        self._start_time = float(start_time)
        self._stop_time = None if stop_time is None else float(stop_time)
        self._stop_limit = states.stop_limit(self._stop_time)
        self._initial_outputs = False

    def enter_initialization_mode(self):
        if not self._allowed("fmi2EnterInitializationMode"):
            return
        self._phase = states.INITIALIZATION
        self._initial_outputs = False  # outputs not yet computed for the current values

    def _compute_initial_outputs(self):
        """FMI 2.0 (3.2.3, 4.2.4): in initialization mode a host may read the outputs
        (InitialUnknowns, initial = calculated) and gets them computed from the current
        parameters and inputs. Computed on the first read, again after any set. If the
        values do not initialize the model, the start values stay and the error is
        reported by fmi2ExitInitializationMode."""
        try:
            self.model.initialize(self._start_time)
            self._initial_outputs = True
        except Exception:  # noqa: BLE001 - reported at exit_initialization_mode
            pass

    def exit_initialization_mode(self):
        if not self._allowed("fmi2ExitInitializationMode"):
            return

        def initialize():
            if not self._initial_outputs:
                self.model.initialize(self._start_time)
            self._initial_outputs = False
            self._phase = states.STEP_COMPLETE
            self._time = self._start_time
            for warning in getattr(self.model, "warnings", lambda: [])():
                self.log_warning(f"{self.instance_name}: {warning}")
        self._guarded("exit_initialization_mode", initialize)

    def do_step(self, current_time: float, step_size: float) -> bool:
        # A refused step returns True with an error logged: the status shim makes the call
        # fmi2Error all the same, but pythonfmu 0.7.0's fmi2DoStep latches
        # fmi2GetBooleanStatus(fmi2Terminated) = true for the rest of the instance's life
        # (fmi2Reset included) whenever do_step returns False (measured: a discarded step,
        # then fmi2Reset and a successful step, still reads true). A step that was
        # attempted and failed returns False (fmi2Discard without the shim).
        if self._phase != _STEP_COMPLETE and not self._allowed("fmi2DoStep"):
            return True
        if not (0.0 < step_size < _INF and -_INF < current_time < _INF):
            self.log_error(f"{self.instance_name}: fmi2DoStep refused: communication step "
                           f"{step_size!r} at t = {current_time!r} must be finite and > 0; nothing changed")
            return True
        # FMI 2.0 4.2.2: currentCommunicationPoint is where the FMU's time stands (the start
        # time, then the end of the last step; a jump needs fmi2SetFMUstate). Refused as the
        # Reference-FMUs refuse it, but the instance stays usable; a host that sums its steps
        # drifts by far less than the tolerance (ecos: 5e-12 s over 30 000 steps).
        now = self._time
        if now is not None and abs(current_time - now) > 1e-6 * step_size + 1e-12 * abs(now):  # hot path: no max()
            self.log_error(f"{self.instance_name}: fmi2DoStep refused: currentCommunicationPoint "
                           f"{current_time!r} s, but the FMU's time is {self._time!r} s (the start time or the "
                           f"end of the last step; FMI 2.0 section 4.2.2); nothing changed")
            return True
        if current_time + step_size > self._stop_limit:  # states.past_stop_time
            self.log_error(f"{self.instance_name}: fmi2DoStep refused: the step from t = {current_time!r} s "
                           f"by {step_size!r} s ends past the stopTime {self._stop_time!r} s given to "
                           f"fmi2SetupExperiment (FMI 2.0 section 2.1.6); nothing changed")
            return True
        # a bounded answer to a long step (a host must never hang); like the step warning it
        # depends on h and the parameters only, so it is asked again only when one changed
        # (a refused step is never recorded as checked)
        refusal = (self._step_refusal(step_size)
                   if self._step_refusal is not None and step_size != self._checked_step else None)
        if refusal:
            self.log_error(f"{self.instance_name}: fmi2DoStep refused at t = {current_time!r} s: "
                           f"{refusal}; nothing changed")
            return True

        model = self.model
        if model.fault_time >= 0.0 and fault.due(model, current_time):
            result = fault.strike(model, self.instance_name, current_time, self.log_error)
            self._phase = states.ERROR if model.fault_kind == "error" else states.STEP_FAILED
            return result
        try:
            if step_size != self._checked_step:
                check = self._step_warning
                warning = check(step_size) if check is not None else None
                if warning and warning not in self._warned:  # once per instance and message
                    self._warned.add(warning)
                    self.log_warning(f"{self.instance_name}: {warning}")
                self._checked_step = step_size  # refusal and warning asked for this h
            model.advance(current_time, step_size)
            self._time = current_time + step_size
            return True
        except Exception as error:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            return self._step_failed(current_time, error, error.__traceback__.tb_next)

    def _step_failed(self, current_time: float, error: Exception, tb) -> bool:
        """A step whose model raised (``tb``: from the frame that raised, as in
        ``_log_failure``; the status shim's fast stepper calls this too): stays in error."""
        self._phase = states.ERROR
        if isinstance(error, ParameterError):
            self.log_error(f"{self.instance_name}: do_step at t = {current_time!r}: {error}")
        else:
            text = "".join(traceback.format_exception(type(error), error, tb))
            self.log_error(f"{self.instance_name}: do_step at t = {current_time!r} failed:\n{text}")
        return False

    def terminate(self):
        if self._allowed("fmi2Terminate"):
            self._phase = states.TERMINATED

    # One Python call per FMI call; a wrong value reference or type is logged as an error
    # (pythonfmu's own methods raise, and an exception here would become fmi2Fatal).
    def _get(self, kind, vrs):
        if not self._allowed(f"fmi2Get{kind.capitalize()}"):
            return [_DEFAULTS[kind]] * len(vrs)
        if self._phase == states.INITIALIZATION and not self._initial_outputs:
            self._compute_initial_outputs()
        specs, model, cast = self._by_vr[kind], self.model, _CAST[kind]
        try:
            return [cast(getattr(model, specs[vr].name)) for vr in vrs]
        except KeyError:
            bad = [vr for vr in vrs if vr not in specs]
            self.log_error(f"{self.instance_name}: get{kind.capitalize()}: value references {bad} "
                           f"are not {kind} variables")
        except Exception:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            self.log_error(f"{self.instance_name}: get{kind.capitalize()} failed:\n{traceback.format_exc()}")
        return [_DEFAULTS[kind]] * len(vrs)

    def get_real(self, vrs):
        return self._get("real", vrs)

    def get_integer(self, vrs):
        return self._get("integer", vrs)

    def get_boolean(self, vrs):
        return self._get("boolean", vrs)

    def get_string(self, vrs):
        return self._get("string", vrs)

    def _put(self, kind, vrs, values):
        if not self._allowed(f"fmi2Set{kind.capitalize()}"):
            return
        if self._phase == states.INITIALIZATION:
            self._initial_outputs = False
        specs = self._by_vr[kind]
        for vr, value in zip(vrs, values):
            spec = specs.get(vr)
            if spec is None:
                var = self.vars.get(vr)
                what = f"unknown value reference {vr}" if var is None else f"{var.name} is not a {kind} variable"
                self.log_error(f"{self.instance_name}: set{kind.capitalize()}: {what}")
                continue
            if spec.kind not in ("parameter", "input"):
                self.log_error(f"{self.instance_name}: set{kind.capitalize()}: {spec.name} is an output "
                               f"or a calculated parameter and cannot be set")
                continue
            self._put_one(kind, spec, value)
        self._after_put(kind)

    # _put_one and _after_put are also the status shim's fast path (fast.py)
    def _put_one(self, kind, spec, value) -> None:
        try:
            self._set(spec, value)
        except ParameterError as error:
            self.log_error(f"{self.instance_name}: set{kind.capitalize()} {spec.name}: {error}")
        except Exception:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            self.log_error(f"{self.instance_name}: set{kind.capitalize()} {spec.name} failed:\n"
                           f"{traceback.format_exc()}")

    def _after_put(self, kind) -> None:
        if not self._inputs_changed:
            return
        refresh = getattr(self.model, "refresh_outputs", None) if self._phase == states.STEP_COMPLETE else None
        if refresh is not None:
            try:
                refresh()
            except Exception as error:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
                self._log_failure("refresh outputs after set" + kind.capitalize(), error,
                                  error.__traceback__.tb_next)
        self._inputs_changed = False

    def set_real(self, vrs, values):
        self._put("real", vrs, values)

    def set_integer(self, vrs, values):
        self._put("integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._put("boolean", vrs, values)

    def set_string(self, vrs, values):
        self._put("string", vrs, values)

    # ------------------------------------------------------------------ FMU state
    # FMI 2.0 2.1.8 and the 4.2.4 table: fmi2GetFMUstate / fmi2SetFMUstate in every state
    # of a living instance, before and during initialization too. Before the model is
    # initialized it has no internal state: the snapshot then holds the values and the
    # phase, and restoring it leaves the model to be initialized again.
    def _model_initialized(self) -> bool:
        return self._phase not in (states.INSTANTIATED, states.INITIALIZATION) or (
            self._phase == states.INITIALIZATION and self._initial_outputs)

    def _get_fmu_state(self):
        def snapshot():
            values = {s.name: getattr(self.model, s.name) for s in self.specs
                      if s.kind in ("parameter", "input")}
            built = self._model_initialized()
            return {"values": values, "model": self.model.get_state() if built else None,
                    "phase": self._phase, "start_time": self._start_time, "stop_time": self._stop_time,
                    "initial_outputs": self._initial_outputs and built, "time": self._time}
        return self._guarded("fmi2GetFMUstate", snapshot, failure={})

    def _set_fmu_state(self, state):
        problem = _state_problem(state)
        if problem:
            self.log_error(f"{self.instance_name}: fmi2SetFMUstate refused: {problem}; nothing changed")
            return

        def restore():
            model_state = state["model"]
            before = {name: getattr(self.model, name) for name in state["values"]}
            try:
                for name, value in state["values"].items():
                    setattr(self.model, name, value)
                if model_state is not None:
                    self.model.set_state(model_state)
            except Exception:
                for name, value in before.items():
                    setattr(self.model, name, value)
                raise
            # the states module's own string (a deserialized state's is an equal copy): the
            # shim's fast path recognizes stepComplete by identity (fmi_shim/README.md)
            self._phase = states.STATES[states.STATES.index(state["phase"])]
            self._start_time = state["start_time"]
            self._stop_time = state["stop_time"]
            self._stop_limit = states.stop_limit(self._stop_time)
            self._initial_outputs = state["initial_outputs"]
            self._time = state["time"]
            self._checked_step = None
        self._guarded("fmi2SetFMUstate", restore)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        """fmi2DeSerializeFMUstate: pythonfmu 0.7.0 calls this on the class (no instance to
        log to) and turns an exception into fmi2Fatal, which loses the instance (measured:
        garbage bytes -> fmi2Fatal). Bytes that are not a state become a marker that
        fmi2SetFMUstate refuses with fmi2Error, naming the problem; the instance stays usable."""
        try:
            state = json.loads(bytes(data).decode("utf-8"))
        except Exception as error:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            return {_INVALID: f"the serialized FMU state is not one this FMU wrote ({type(error).__name__}: "
                              f"{error}; {len(data)} bytes)"}
        if not isinstance(state, dict):
            return {_INVALID: f"the serialized FMU state is not one this FMU wrote (a JSON {type(state).__name__})"}
        return state

    # ------------------------------------------------------------------ modelDescription
    def to_xml(self, model_options=dict()):
        # build time only: pythonfmu reads the start values through get_real & co. on a
        # freshly instantiated slave, a state in which an FMI host may not read values
        self._describing = True
        try:
            root = Fmi2Slave.to_xml(self, model_options)
        finally:
            self._describing = False
        return model_description.complete(root, self.specs,
                                          getattr(self.model, "DIRECT_FEEDTHROUGH", None),
                                          getattr(self.model, "INITIAL_DEPENDENCIES", None))
