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
from typing import Protocol


class Model(Protocol):
    def validate(self) -> None: ...

    def initialize(self, t0: float) -> None: ...

    def advance(self, t: float, h: float) -> None: ...

    def get_state(self) -> dict: ...

    def set_state(self, state: dict) -> None: ...
