"""Errors raised by the pure models."""


class ParameterError(ValueError):
    """A parameter or input value that the model refuses.

    ``name`` is the variable at fault (as the FMU exposes it), ``value`` the value
    that was refused and ``reason`` what was expected.
    """

    def __init__(self, name: str, value, reason: str):
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f"{name} = {value!r}: {reason}")
