"""The master's errors, all in one place (this module imports nothing).

``CosimError`` is the root. ``ScenarioError`` is input that cannot run (a scenario, sweep,
SSP, OSP or container file, an FMU, a unit): it carries every problem found at once, each
naming the file and the key, and its message is formatted here only. ``SimulationError``
is a run that stopped (partial results are written). The CLI maps these to exit codes in
one table (``cosim.cli.main.EXIT_FOR``).
"""

STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}  # fmi2Status


class CosimError(Exception):
    """Every error the master raises on purpose."""


class ScenarioError(CosimError, ValueError):
    """Input that cannot run: every problem at once, one a line, each naming the file and the key.

    ``problems`` is one message or a list of them; ``source`` (a file) is put in front of
    each problem that does not already start with it.
    """

    def __init__(self, problems="", source=None):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        self.source = None if source is None else str(source)
        super().__init__("\n".join(
            p if self.source is None or p.startswith(self.source) else f"{self.source}: {p}"
            for p in self.problems))


class FmuError(ScenarioError):
    """An FMU that cannot be used: a missing or unreadable file, a bad modelDescription.xml."""


class UnitError(ScenarioError):
    """A unit that is unknown or does not convert to the variable's unit."""


class ContainerError(ScenarioError):
    """A scenario that a container FMU cannot express; the message names what."""


class SweepError(ScenarioError):
    """A sweep file that cannot run: the message names the file and the key."""


class SimulationError(CosimError, RuntimeError):
    """A run that stopped; the message names where, and where the partial results are."""


class FmuCallError(SimulationError):
    """An FMI call that returned Error or Fatal (or was refused after one)."""

    def __init__(self, instance: str, call: str, time: float, status: int, detail: str = ""):
        self.instance, self.call, self.time, self.status = instance, call, time, status
        text = f"FMU instance '{instance}': {call} at t = {time:g} s returned {STATUS.get(status, status)}"
        super().__init__(text + (f": {detail}" if detail else ""))
