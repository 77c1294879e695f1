"""Running the ``nfad`` command line: in a subprocess, or in this process."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from . import REPO


def nfad(*args, cwd: Path | None = None, tmpdir: Path | None = None, timeout: float = 120):
    """``python -m cosim.cli ARGS`` from the repository; (returncode, stdout, stderr)."""
    env = dict(os.environ)
    if tmpdir is not None:
        env["TMPDIR"] = str(tmpdir)
    r = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd or REPO,
                       env=env, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


def nfad_inline(capsys, *args):
    """``cosim.cli.main(ARGS)`` in this process (faster than a subprocess): (returncode,
    stdout, stderr); an exception escaping main() is what a user would see as a
    traceback, so it is returned as 'Traceback ...' in stderr with returncode 1."""
    import traceback

    from cosim import cli
    capsys.readouterr()
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exit_:  # argparse
        code = exit_.code
    except Exception:  # noqa: BLE001 - that is the finding
        captured = capsys.readouterr()
        return 1, captured.out, captured.err + "Traceback (in-process)\n" + traceback.format_exc()
    captured = capsys.readouterr()
    return code, captured.out, captured.err
