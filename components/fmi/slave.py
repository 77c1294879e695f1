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

import math
import traceback

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from ..models.errors import ParameterError
from . import model_description
from .variables import normalise

_TYPES = {"real": Real, "integer": Integer, "string": String, "boolean": Boolean}
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output, "calculated": Fmi2Causality.calculatedParameter}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
                "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}
_DEFAULTS = {"real": math.nan, "integer": 0, "string": "", "boolean": False}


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
        self.specs = normalise(self.model.VARIABLES, model_class.__name__)
        self._spec_by_name = {s.name: s for s in self.specs}
        self._phase = "instantiated"  # -> "initialization" -> "stepping" | "failed"
        self._start_time = 0.0
        self._warned = set()
        self._inputs_changed = False
        for spec in self.specs:
            self.register_variable(self._variable(spec))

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
            if self._phase in ("stepping", "failed") and spec.variability == "fixed":
                self._refuse(spec.name, value, "is a fixed parameter: it can only be set before "
                                               "initialization ends")
                return
            previous = getattr(self.model, spec.name)
            setattr(self.model, spec.name, value)
            error = self._validation_error()
            if error is not None and (error.name == spec.name or self._phase == "stepping"):
                setattr(self.model, spec.name, previous)
                self._validation_error()  # restore the derived quantities
                self._refuse(error.name, error.value, error.reason)
                return
            if self._phase == "stepping" and hasattr(self.model, "on_parameters_changed"):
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
        except ParameterError as error:
            self.log_error(f"{self.instance_name}: {what}: {error}")
        except Exception:  # noqa: BLE001 - nothing may reach pythonfmu's C layer
            self._phase = "failed" if self._phase == "stepping" else self._phase
            self.log_error(f"{self.instance_name}: {what} failed:\n{traceback.format_exc()}")
        return failure

    # ------------------------------------------------------------------ FMI calls
    def setup_experiment(self, start_time=0.0, stop_time=None, tolerance=None):
        self._start_time = float(start_time)

    def enter_initialization_mode(self):
        self._phase = "initialization"

    def exit_initialization_mode(self):
        def initialize():
            self.model.initialize(self._start_time)
            self._phase = "stepping"
            for warning in getattr(self.model, "warnings", lambda: [])():
                self.log_warning(f"{self.instance_name}: {warning}")
        self._guarded("exit_initialization_mode", initialize)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._phase != "stepping":
            self.log_error(f"{self.instance_name}: do_step refused: the instance is "
                           f"{'failed after an earlier error' if self._phase == 'failed' else 'not initialized'}")
            return False
        if not (step_size > 0.0 and math.isfinite(step_size) and math.isfinite(current_time)):
            self.log_error(f"{self.instance_name}: do_step refused: communication step "
                           f"{step_size!r} at t = {current_time!r} must be finite and > 0")
            return False

        def step():
            check = getattr(self.model, "step_warning", None)
            warning = check(step_size) if check is not None else None
            if warning and warning not in self._warned:  # once per instance and message
                self._warned.add(warning)
                self.log_warning(f"{self.instance_name}: {warning}")
            self.model.advance(current_time, step_size)
            return True
        return bool(self._guarded(f"do_step at t = {current_time!r}", step, failure=False))

    def terminate(self):
        self._phase = "terminated"

    # pythonfmu raises on a wrong value reference or type; that must not become fatal
    def _get(self, kind, getter, vrs):
        result = self._guarded(f"get{kind}", lambda: getter(vrs))
        return result if result is not None else [_DEFAULTS[kind.lower()]] * len(vrs)

    def get_real(self, vrs):
        return self._get("Real", lambda v: Fmi2Slave.get_real(self, v), vrs)

    def get_integer(self, vrs):
        return self._get("Integer", lambda v: Fmi2Slave.get_integer(self, v), vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", lambda v: Fmi2Slave.get_boolean(self, v), vrs)

    def get_string(self, vrs):
        return self._get("String", lambda v: Fmi2Slave.get_string(self, v), vrs)

    def _put(self, kind, setter, vrs, values):
        for vr, value in zip(vrs, values):
            var = self.vars.get(vr)
            if var is None:
                self.log_error(f"{self.instance_name}: set{kind}: unknown value reference {vr}")
                continue
            if var.setter is None:
                self.log_error(f"{self.instance_name}: set{kind}: {var.name} is an output or a "
                               f"calculated parameter and cannot be set")
                continue
            self._guarded(f"set{kind} {var.name}", lambda vr=vr, value=value: setter([vr], [value]))
        if self._inputs_changed and self._phase == "stepping" and hasattr(self.model, "refresh_outputs"):
            self._guarded("refresh outputs after set" + kind, self.model.refresh_outputs)  # once per call
        self._inputs_changed = False

    def set_real(self, vrs, values):
        self._put("Real", lambda v, x: Fmi2Slave.set_real(self, v, x), vrs, values)

    def set_integer(self, vrs, values):
        self._put("Integer", lambda v, x: Fmi2Slave.set_integer(self, v, x), vrs, values)

    def set_boolean(self, vrs, values):
        self._put("Boolean", lambda v, x: Fmi2Slave.set_boolean(self, v, x), vrs, values)

    def set_string(self, vrs, values):
        self._put("String", lambda v, x: Fmi2Slave.set_string(self, v, x), vrs, values)

    # ------------------------------------------------------------------ FMU state
    def _get_fmu_state(self):
        def snapshot():
            values = {s.name: getattr(self.model, s.name) for s in self.specs
                      if s.kind in ("parameter", "input")}
            return {"values": values, "model": self.model.get_state(), "phase": self._phase,
                    "start_time": self._start_time}
        return self._guarded("getFMUstate", snapshot, failure={})

    def _set_fmu_state(self, state):
        def restore():
            for name, value in state["values"].items():
                setattr(self.model, name, value)
            self.model.set_state(state["model"])
            self._phase = state["phase"]
            self._start_time = state["start_time"]
        self._guarded("setFMUstate", restore)

    # ------------------------------------------------------------------ modelDescription
    def to_xml(self, model_options=dict()):
        root = Fmi2Slave.to_xml(self, model_options)
        return model_description.complete(root, self.specs,
                                          getattr(self.model, "DIRECT_FEEDTHROUGH", None))
