"""The FMI 2.0 co-simulation state machine of every slave, in one table.

FMI 2.0 (2.0.x) section 4.2.4, "State Machine of Calling Sequence from Master to Slave": for
each function, the states in which a master may call it; section 2.1.3 (after fmi2Error
only fmi2FreeInstance, fmi2Reset and the FMU-state functions are open to the master);
section 2.1.6 (fmi2SetupExperiment: "if the environment tries to compute past stopTime the
FMU has to return fmi2Error"). The sets are the table's columns as the Modelica
Reference-FMUs read them (``MASK_fmi2X`` in their src/fmi2Functions.c).

The slave (``slave.py``) asks ``refusal(call, state)`` at the start of every FMI call that
pythonfmu 0.7.0 routes to Python; a refused call logs an error (the status shim turns it
into fmi2Error) and changes nothing. The other rows are answered outside Python and are
listed so that the table is complete:

* pythonfmu's C++ layer: fmi2Reset (re-creates the slave object), fmi2FreeInstance,
  fmi2FreeFMUstate (drops the reference), fmi2Get{,Real,Integer,Boolean,String}Status,
  fmi2CancelStep (always fmi2Error), fmi2GetDirectionalDerivative and the input/output
  derivatives (not supported: fmi2Error);
* the status shim (fmi_shim/status_shim.c): fmi2GetTypesPlatform, fmi2GetVersion,
  fmi2SetDebugLogging;
* fmi2SerializedFMUstateSize / fmi2SerializeFMUstate / fmi2DeSerializeFMUstate reach
  Python as static methods of the slave class (no instance, so no state to check: they are
  allowed in every state of a living instance anyway).

stepInProgress and stepCanceled need an asynchronous fmi2DoStep; ours is synchronous
(canRunAsynchronuously = false), so those states never occur.
"""
from __future__ import annotations

import math

INSTANTIATED = "instantiated"
INITIALIZATION = "initializationMode"
STEP_COMPLETE = "stepComplete"
STEP_FAILED = "stepFailed"  # fmi2DoStep returned fmi2Discard
TERMINATED = "terminated"
ERROR = "error"  # fmi2DoStep failed with fmi2Error
STATES = (INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR)

_LIVE = frozenset(STATES)
_READ = frozenset({INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR})

ALLOWED = {
    "fmi2GetTypesPlatform": _LIVE,
    "fmi2GetVersion": _LIVE,
    "fmi2SetDebugLogging": _LIVE,
    "fmi2FreeInstance": _LIVE,
    "fmi2Reset": _LIVE,
    "fmi2SetupExperiment": frozenset({INSTANTIATED}),
    "fmi2EnterInitializationMode": frozenset({INSTANTIATED}),
    "fmi2ExitInitializationMode": frozenset({INITIALIZATION}),
    "fmi2Terminate": frozenset({STEP_COMPLETE, STEP_FAILED}),
    # table notes 2, 7, 8: outputs from initialization mode on; after a failed step the
    # values are for debugging only
    "fmi2GetReal": _READ, "fmi2GetInteger": _READ, "fmi2GetBoolean": _READ, "fmi2GetString": _READ,
    # table notes 1, 3, 6: before initialization ends any exact/approx variable; while
    # stepping only inputs and tunable parameters (the slave refuses fixed ones itself)
    "fmi2SetReal": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "fmi2SetInteger": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "fmi2SetBoolean": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "fmi2SetString": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "fmi2GetFMUstate": _LIVE, "fmi2SetFMUstate": _LIVE, "fmi2FreeFMUstate": _LIVE,
    "fmi2SerializedFMUstateSize": _LIVE, "fmi2SerializeFMUstate": _LIVE, "fmi2DeSerializeFMUstate": _LIVE,
    "fmi2DoStep": frozenset({STEP_COMPLETE}),
    "fmi2CancelStep": frozenset(),  # stepInProgress only
    "fmi2GetStatus": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "fmi2GetRealStatus": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "fmi2GetIntegerStatus": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "fmi2GetBooleanStatus": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "fmi2GetStringStatus": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
}

# states in which fixed parameters may still be set (table note 1 / 3: initial exact)
FIXED_SETTABLE = frozenset({INSTANTIATED, INITIALIZATION})

# relative slack on "past stopTime" (2.1.6): a last step that ends within 1e-9 of stopTime
# (relative, at least 1e-9 s) is the step that reaches it, computed in floating point
STOP_TIME_SLACK = 1e-9


def refusal(call: str, state: str):
    """None if FMI 2.0 allows ``call`` in ``state``, else the reason (for the log)."""
    allowed = ALLOWED[call]
    if state in allowed:
        return None
    where = ", ".join(s for s in STATES if s in allowed) or "no state of a synchronous slave"
    return (f"{call} is not allowed in state {state} (FMI 2.0 section 4.2.4; allowed in: {where})")


def stop_limit(stop_time) -> float:
    """The latest end of a step that does not go past ``stop_time`` (None: no limit)."""
    if stop_time is None:
        return math.inf
    return stop_time + STOP_TIME_SLACK * max(1.0, abs(stop_time))


def past_stop_time(end: float, stop_time) -> bool:
    return end > stop_limit(stop_time)
