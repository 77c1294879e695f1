"""The master's error for bad input, in a module of its own so that light modules (the
CLI's command modules) can use it without importing pydantic and fmpy."""


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the file and the key."""
