"""Fault injection: two parameters that every one of our FMUs has, so that a host's
(or a master's, or a sweep's) handling of an FMU failing mid-run can be tested with
the real FMUs, through the scenario file alone.

``fault_time`` (s): the first ``fmi2DoStep`` that starts at or after this time fails
(negative: never, the default). ``fault_kind`` says how:

* ``error``: the step logs an error and fails: ``fmi2DoStep`` returns ``fmi2Error``
  (through the status shim, fmi_shim/status_shim.c);
* ``discard``: the step fails without an error message: ``fmi2Discard``;
* ``fatal``: an exception leaves the slave: pythonfmu returns ``fmi2Fatal``;
* ``abort``: the process that hosts the FMU is killed (SIGABRT), as a crashing native
  FMU would kill it: for testing process isolation (e.g. ``nfad sweep``). A
  pythonfmu FMU runs inside its host's process, so this kills the host.
"""
from __future__ import annotations

import os

KINDS = ("error", "discard", "fatal", "abort")

VARIABLES = [
    dict(name="fault_time", kind="parameter", unit="s", start=-1.0, variability="fixed",
         description="fault injection (testing hosts): the first doStep starting at or after this "
                     "time fails as fault_kind says; negative = never"),
    dict(name="fault_kind", kind="parameter", type="string", start="error", variability="fixed",
         choices=KINDS,
         description="fault injection: error (doStep returns fmi2Error), discard (fmi2Discard), "
                     "fatal (fmi2Fatal) or abort (the host process is killed)"),
]


class InjectedFault(RuntimeError):
    """Raised out of the slave for fault_kind 'fatal'."""


def table(model_class) -> list[dict]:
    """A model's VARIABLES plus the fault-injection parameters: what each FMU exposes."""
    return list(model_class.VARIABLES) + VARIABLES


def defaults(model) -> None:
    for entry in VARIABLES:
        setattr(model, entry["name"], entry["start"])


def due(model, current_time: float) -> bool:
    return 0.0 <= model.fault_time <= current_time + 1e-9 * max(1.0, abs(current_time))


def strike(model, instance: str, current_time: float, log_error) -> bool:
    """Fail the step as ``fault_kind`` says (returns the step's result, False)."""
    kind = model.fault_kind
    text = f"{instance}: injected fault ({kind}) at t = {current_time!r} s (fault_time = {model.fault_time!r} s)"
    if kind == "abort":
        # the FMI log would reach the host only after this call returns: write it directly
        os.write(2, f"{text}: aborting the process\n".encode())
        os.abort()
    if kind == "fatal":
        raise InjectedFault(text)
    if kind == "error":
        log_error(text)
    return False
