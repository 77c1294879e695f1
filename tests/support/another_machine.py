""""Another machine" for the C-host tests: a mount namespace (unshare -m, as root) in which
the checkout, the build's virtual environment, every other worktree under /work and the
build's Python installation (/root/.pyenv) are empty folders, with no environment variable
but PATH; and the value-reference lookup those tests share."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy

from tests.support import REPO


def vr_of(fmu: Path, name: str) -> int:
    return next(v.valueReference for v in fmpy.read_model_description(str(fmu)).modelVariables
                if v.name == name)


# what "another machine" must not see: the build's Python and everything built with it
HIDDEN = ["/work", str(Path(sys.base_prefix).resolve().parents[1]) if "/.pyenv/" in sys.base_prefix
          else sys.base_prefix, str(REPO)]


def another_machine_available() -> str:
    """'' when the namespace can be made, else why not."""
    if os.geteuid() != 0:
        return "needs root (unshare -m and bind mounts)"
    if shutil.which("unshare") is None:
        return "needs unshare (util-linux)"
    if not Path("/usr/bin/python3").exists():
        return "needs Debian's python3"
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"unshare -m fails here: {probe.stderr.strip()}"
    return ""


def run_on_another_machine(argv: list[str], empty: Path, extra_mounts: list[tuple[str, str]] = (),
                           timeout: float = 600) -> subprocess.CompletedProcess:
    """Run argv with the build's Python, the checkout and /work hidden, env = PATH only."""
    empty.mkdir(parents=True, exist_ok=True)
    existing = [Path(h) for h in dict.fromkeys(HIDDEN) if Path(h).exists()]
    hidden = [str(h) for h in existing if not any(o != h and o in h.parents for o in existing)]
    mounts = [f"mount --bind {empty} {h}" for h in hidden]
    mounts += [f"mount --bind {a} {b}" for a, b in extra_mounts]
    checks = [f"test -z \"$(ls -A {h})\"" for h in hidden]  # really hidden
    script = " && ".join(mounts + checks + ['exec env -i PATH=/usr/bin:/bin "$@"'])
    return subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sh", *argv],
                          capture_output=True, text=True, timeout=timeout, cwd="/")
