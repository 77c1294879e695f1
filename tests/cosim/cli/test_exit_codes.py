"""What ``nfad`` exits with, and what it leaves behind, when a run is stopped."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from tests.support import REPO
from tests.support.scenarios import loop_dict, read_rows, write_toml


def test_ctrl_c_stops_cleanly_between_steps(fmus_dir, tmp_path):
    """SIGINT must not reach the FMUs (they run in this interpreter: a KeyboardInterrupt
    inside one becomes fmi2Fatal); the run stops at a step boundary, exit 130."""
    scenario = write_toml(tmp_path / "long.toml", loop_dict(stop_time=3000.0))
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", str(scenario), "--fmus",
                                str(fmus_dir), "--out", str(out), "-q", "--no-plots"], cwd=str(REPO),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(REPO)})
    metadata = out / "loop.metadata.json"
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until it is stepping
        if metadata.exists() and (out / "loop.csv").exists() and (out / "loop.csv").stat().st_size > 2000:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    meta = json.loads(metadata.read_text())
    assert meta["status"] == "interrupted" and "Fatal" not in (meta["error"] or "")
    header, rows = read_rows(out / "loop.csv")
    assert rows and all(len(r) == len(header) for r in rows)
    assert len(rows) == meta["rows"]
