"""The soak benchmark's own logic (a short run; the 10^6-step soak is
benchmarks/soak.py, not a test): it measures memory, prints the table and fails on
growth above the limit."""
import subprocess
import sys

from tests.support import REPO


def run(fmus_dir, *args):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "soak.py"), "--fmus", str(fmus_dir), *args],
                          capture_output=True, text=True, timeout=300)


def test_a_short_soak_passes_and_reports_memory(fmus_dir):
    r = run(fmus_dir, "--steps", "3000", "--samples", "3")
    assert r.returncode == 0, r.stderr
    assert "baseline, after warm-up" in r.stdout and "RSS" in r.stdout and "limit 10 %" in r.stdout


def test_the_soak_fails_when_growth_exceeds_the_limit(fmus_dir):
    r = run(fmus_dir, "--steps", "3000", "--samples", "3", "--max-growth", "-100")  # always exceeded
    assert r.returncode == 1 and "FAIL: memory grew" in r.stderr, (r.returncode, r.stdout, r.stderr)
