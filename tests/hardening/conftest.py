"""Fixtures for the hardening tests: the master's tests' FMU fixtures, reused
(``fmus_dir``: the built project FMUs; ``c_fmus``: the two third-party C FMUs), and a
helper that runs the ``nfad`` command line in a subprocess."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.master.conftest import REPO, c_fmus, fmus_dir  # noqa: F401  (fixtures, re-exported)


def nfad(*args, cwd: Path | None = None, tmpdir: Path | None = None, timeout: float = 120):
    """``python -m cosim.cli ARGS`` from the repository; (returncode, stdout, stderr)."""
    env = dict(os.environ)
    if tmpdir is not None:
        env["TMPDIR"] = str(tmpdir)
    r = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd or REPO,
                       env=env, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr
