"""A case runner for the tests (``runner="tests.support.crashy:run"``): a case whose
``autopilot.kd`` axis value is 13.0 dies of SIGSEGV in the middle of its run (at the
first progress report at or after step 50: progress comes between batches of base
steps, cosim/core/batch.py), as a crashing FMU would; every other case runs normally."""
import os
import signal

from cosim.sweep import case as sweep_case

CRASH_VALUE = 13.0


def run(spec):
    if spec["values"].get("autopilot.kd") == CRASH_VALUE:
        class Crash(sweep_case._Watch):
            def __call__(self, tick, total):
                if tick >= 50:
                    os.kill(os.getpid(), signal.SIGSEGV)
                super().__call__(tick, total)
        sweep_case._Watch = Crash  # this process dies with it
    return sweep_case.run_case(spec)
