"""What the sweep installs on the Dask workers (imports distributed, so it is kept out
of :mod:`cosim.sweep.case`, which case subprocesses import)."""
from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

# imported once per worker process when it starts (or restarts), not by its first case:
# the master's modules, and what the FMUs' Python imports at their first instantiation
# (components/models: numpy, scipy.linalg, scipy.special, skfuzzy; fmpy for the master).
# Issue 13: without the FMUs' imports each worker's first 300 s case paid them and 2
# workers gave 1.78x of 1. A module that is missing here is skipped: the FMU then uses
# its bundled copy (resources/site) and pays the import in its first case as before.
PRELOAD = ("cosim.core.simulation", "cosim.analysis.evaluate", "cosim.sweep.case")
WARM = ("fmpy", "fmpy.fmi2", "numpy", "scipy.linalg", "scipy.special", "skfuzzy")


class CaseWorker(WorkerPlugin):
    """Prepares a worker process for sweep cases, also a worker the nanny restarts
    after a crash: imports the master's modules (the process start-up cost is then part
    of the cluster start-up, not of the first case), and on the LocalCluster the sweep
    starts, ignores SIGINT. Ctrl-C in the terminal reaches the whole process group; the
    sweep's own process handles it (it stops the cases through the stop file and closes
    the cluster), so a worker must not die of it in the middle of an FMU call. (The
    LocalCluster is also started with SIGINT ignored, which its first worker processes
    inherit.)"""

    name = "nfad-sweep-case-worker"

    def __init__(self, ignore_sigint: bool = False):
        self.ignore_sigint = ignore_sigint

    def setup(self, worker):
        import importlib
        import signal
        import threading
        if self.ignore_sigint and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        for module in PRELOAD:
            importlib.import_module(module)
        for module in WARM:
            try:
                importlib.import_module(module)
            except ImportError:
                pass
