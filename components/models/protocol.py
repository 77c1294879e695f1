"""The protocol every pure model follows (documentation and a typing aid).

A model holds its parameters, inputs and outputs as plain attributes in SI units
(angles in radians). The FMI layer sets parameters and inputs as attributes, then
calls these methods:

``validate()``
    Raise :class:`~components.models.errors.ParameterError` naming the attribute and
    value at fault if any parameter is invalid (NaN, out of range, unknown mode).
``initialize(t0)``
    (Re)build the internal state from the parameters and the current inputs, and
    compute every output for time ``t0`` (outputs are valid before the first step).
``advance(t, h)``
    Advance from ``t`` to ``t + h`` with the inputs held over the step, and update
    the outputs. The result must not depend on how the host splits time into steps
    beyond that (internal integration steps and random processes run on their own
    clocks).
``step_refusal(h) -> str | None`` (optional)
    Why a communication step of ``h`` seconds is refused before anything changes, or
    ``None``. Each model bounds the work of one step (:data:`MAX_STEP_WORK` internal
    integration steps, steering instants or noise samples, :func:`step_work_refusal`):
    a long step without a stopTime is legal, but the host must get an answer, not a hang.
    The glue refuses such a step with fmi2Error, "nothing changed", and the instance stays
    usable; ``advance`` raises :class:`~components.models.errors.ParameterError`.
``get_state() -> dict`` / ``set_state(dict)``
    The complete internal state (everything that is not a parameter or an input),
    JSON-serialisable, so that save / run on / restore / run again gives identical
    outputs.

Beside ``VARIABLES`` a model class declares its ModelStructure (FMI 2.0 section 2.2.8),
which the glue writes into the modelDescription:

``DIRECT_FEEDTHROUGH = {output: [inputs]}``
    The inputs an output follows within a step (Outputs dependencies); outputs not named
    depend on the state only.
``INITIAL_DEPENDENCIES = {unknown: [parameters and inputs]}``
    For every output and calculated parameter, what ``initialize(t0)`` makes it depend on
    (InitialUnknowns dependencies); tests/fmus/test_model_structure.py checks both
    directions by perturbation. ``None``: undeclared (a host then assumes everything).
"""
from __future__ import annotations

from typing import Protocol

# The most units of work (internal RK4 steps, steering instants, noise samples) one
# communication step may take. Measured CPU time per unit on the shared 2-core machine
# (Python 3.11): ShipPlant ~3 us per RK4 step, ShipManeuvering and NfadAutopilot ~30 us
# per RK4 step / steering instant; with 100 000 the longest accepted step took 8 s
# (ShipPlant), 17 s (NfadAutopilot) and 27 s (ShipManeuvering) of wall time at a load
# average of 10; with 20 000: 0.06 s, 0.91 s and 0.55 s of CPU (docs/fmus.md; ShipPlant
# measured again for its unrolled RK4, Python 3.11.7). Without a bound ShipPlant did not
# answer doStep(h = 1e6 s) within 60 s.
MAX_STEP_WORK = 20_000


def step_work_refusal(h: float, count: float, what: str, per: float) -> str | None:
    """The refusal of a step of h seconds that needs ``count`` ``what`` (one every ``per``
    seconds) when that is more than :data:`MAX_STEP_WORK`, else None."""
    if count <= MAX_STEP_WORK:
        return None
    return (f"the communication step h = {h:g} s needs {count:.3g} {what} of {per:g} s, more than "
            f"the {MAX_STEP_WORK} one step may take (docs/fmus.md); use steps of at most "
            f"{MAX_STEP_WORK * per:g} s")


class Model(Protocol):
    def validate(self) -> None: ...

    def initialize(self, t0: float) -> None: ...

    def advance(self, t: float, h: float) -> None: ...

    def get_state(self) -> dict: ...

    def set_state(self, state: dict) -> None: ...
