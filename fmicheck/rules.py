"""The FMI 2.0 co-simulation calling sequence, from the importer's side: which call each
state allows, what state a call leads to, and how strongly the standard speaks.

Authority: FMI 2.0 (2.0.x), section 4.2.4 "State Machine of Calling Sequence from Master to
Slave" (the figure and the table of allowed calls per state), section 2.1.3 (status
returned by functions: after fmi2Error only fmi2FreeInstance, fmi2Reset or a restore by
fmi2SetFMUstate may follow), section 2.1.5 (instantiation) and section 2.1.6
(fmi2SetupExperiment: "if the environment tries to compute past stopTime the FMU has to
return fmi2Error"). The sets below are the table's columns, read as the Modelica
Reference-FMUs read them (their MASK_fmi2X constants in src/fmi2Functions.c).

Knows nothing of any particular FMU.
"""
from __future__ import annotations

# FMI 2.0 co-simulation states (section 4.2.4). stepInProgress / stepCanceled need an
# asynchronous fmi2DoStep (fmi2Pending), which no synchronous FMU reaches: not modelled.
INSTANTIATED = "instantiated"
INITIALIZATION = "initializationMode"
STEP_COMPLETE = "stepComplete"
STEP_FAILED = "stepFailed"
TERMINATED = "terminated"
ERROR = "error"
STATES = (INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR)

_LIVE = frozenset(STATES)  # every state of a living instance (FreeInstance, Reset, FMU state)
_AFTER_INIT_READ = frozenset({INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR})

# action -> states in which the standard allows it (section 4.2.4 table)
ALLOWED = {
    "SetupExperiment": frozenset({INSTANTIATED}),
    "EnterInitializationMode": frozenset({INSTANTIATED}),
    "ExitInitializationMode": frozenset({INITIALIZATION}),
    "DoStep": frozenset({STEP_COMPLETE}),
    "DoStepPastStopTime": frozenset({STEP_COMPLETE}),  # allowed by the table, refused by 2.1.6
    "Terminate": frozenset({STEP_COMPLETE, STEP_FAILED}),
    "Reset": _LIVE,
    "FreeInstance": _LIVE,
    "SetDebugLogging": _LIVE,
    "GetTypesPlatform": _LIVE,
    "GetVersion": _LIVE,
    # table notes 2, 7, 8: outputs in initialization mode; after a failure for debugging only
    "GetReal": _AFTER_INIT_READ, "GetInteger": _AFTER_INIT_READ,
    "GetBoolean": _AFTER_INIT_READ, "GetString": _AFTER_INIT_READ,
    # table notes 1, 3, 6: inputs and tunable parameters until stepping ends, fixed
    # parameters (initial exact/approx) only before initialization ends
    "SetInputs": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "SetTunableParameter": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "SetFixedParameter": frozenset({INSTANTIATED, INITIALIZATION}),
    "GetFMUstate": _LIVE, "SetFMUstate": _LIVE, "FreeFMUstate": _LIVE,
    "SerializeRoundTrip": _LIVE, "DeSerializeGarbage": _LIVE,
    "GetBooleanStatusTerminated": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "GetRealStatusLastSuccessfulTime": frozenset({STEP_COMPLETE, STEP_FAILED, TERMINATED}),
    "CancelStep": frozenset(),  # stepInProgress only
}
ACTIONS = tuple(ALLOWED)

# the calls the standard keeps open to a master after fmi2Error (section 2.1.3 and the
# table's "error" column): what an FMU does with any other call after an error is undefined
AFTER_ERROR = frozenset(a for a, states in ALLOWED.items() if ERROR in states)

STATUS_INQUIRIES = ("GetBooleanStatusTerminated", "GetRealStatusLastSuccessfulTime")

REQUIRED = "required by the standard"
UNDEFINED = "undefined by the standard"

SECTION = {
    "DoStepPastStopTime": "FMI 2.0 2.1.6 (fmi2SetupExperiment, stopTime)",
    "DeSerializeGarbage": "FMI 2.0 2.1.8 (bytes not made by fmi2SerializeFMUstate)",
    "GetBooleanStatusTerminated": "FMI 2.0 4.2.3 (fmi2Terminated)",
    "CancelStep": "FMI 2.0 4.2.3 / 4.2.4 (fmi2CancelStep only in stepInProgress)",
}


def base(action: str) -> str:
    """"SetupExperiment:stop" -> "SetupExperiment" (a variant of one call)."""
    return action.split(":")[0]


def section(action: str) -> str:
    return SECTION.get(base(action), "FMI 2.0 4.2.4 (table of allowed calls per state)")


class Model:
    """The state an importer expects an FMU instance to be in, after each call and its
    actual status. A call the FMU rightly refuses has no effect (the Reference-FMUs'
    reading); any fmi2Error "taints" the instance until fmi2Reset or fmi2SetFMUstate
    (section 2.1.3): from then on only AFTER_ERROR calls have defined outcomes."""

    def __init__(self):
        self.state = INSTANTIATED
        self.tainted = False
        self.experiment = False  # fmi2SetupExperiment called (2.1.6: before initialization)
        self.last_step_ok = False
        self.snapshots: list[dict] = []  # FMU states held by the importer, newest last

    def copy_state(self) -> dict:
        return dict(state=self.state, tainted=self.tainted, experiment=self.experiment,
                    last_step_ok=self.last_step_ok)

    def restore(self, snap: dict) -> None:
        for key, value in snap.items():
            setattr(self, key, value)

    def allowed(self, action: str) -> bool:
        return self.state in ALLOWED[base(action)]

    def expectation(self, action: str) -> tuple[bool, str]:
        """(should the FMU accept the call, how strongly the standard says so)."""
        action = base(action)
        if action == "DoStepPastStopTime":
            return False, (UNDEFINED if self.tainted else REQUIRED)
        if action in ("DeSerializeGarbage",):
            return False, UNDEFINED
        if action == "EnterInitializationMode" and self.allowed(action) and not self.experiment:
            return True, UNDEFINED  # 2.1.6: fmi2SetupExperiment must come first
        if action == "DoStep" and self.allowed(action):
            return True, UNDEFINED  # a step may fail for the model's own reasons
        if action in STATUS_INQUIRIES and self.allowed(action):
            return True, UNDEFINED  # 4.2.3: an FMU need not provide every status kind
        if self.tainted:
            if action in AFTER_ERROR and self.allowed(action) and action in (
                    "Reset", "FreeInstance", "GetFMUstate", "SetFMUstate", "FreeFMUstate"):
                return True, REQUIRED
            return self.allowed(action), UNDEFINED
        return self.allowed(action), REQUIRED

    def after(self, action: str, status: int, accepted: bool) -> None:
        """Advance by one call whose status was ``status``."""
        action = base(action)
        if status == 3:
            self.tainted = True
        if action == "DoStep" and status == 3 and self.allowed(action):
            self.state, self.last_step_ok = ERROR, False  # the step itself failed
            return
        if not accepted:
            return  # a refused call has no effect
        if action == "SetupExperiment":
            self.experiment = True
        elif action == "EnterInitializationMode":
            self.state = INITIALIZATION
        elif action == "ExitInitializationMode":
            self.state = STEP_COMPLETE
        elif action in ("DoStep", "DoStepPastStopTime"):
            self.state = {0: STEP_COMPLETE, 1: STEP_COMPLETE, 2: STEP_FAILED}.get(status, ERROR)
            self.last_step_ok = status in (0, 1)
        elif action == "Terminate":
            self.state = TERMINATED
        elif action == "Reset":
            self.state, self.tainted, self.experiment, self.last_step_ok = INSTANTIATED, False, False, False
        elif action == "SetFMUstate" and self.snapshots:
            self.restore(self.snapshots[-1])
        elif action == "GetFMUstate":
            self.snapshots.append(self.copy_state())
        elif action == "FreeFMUstate" and self.snapshots:
            self.snapshots.pop()
        elif action == "SerializeRoundTrip" and self.snapshots:
            self.snapshots.append(dict(self.snapshots[-1]))


def accepted(action: str, status: int) -> bool:
    """Did the FMU accept (carry out) the call? fmi2OK / fmi2Warning; for fmi2DoStep also
    fmi2Discard (the step was attempted; the slave is then in stepFailed)."""
    action = base(action)
    if status in (0, 1):
        return True
    return status == 2 and action in ("DoStep", "DoStepPastStopTime")
