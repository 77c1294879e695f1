"""steering_step's two readings through the nfad CLI and the built FMUs: in the listing's
variants the ship sees the servo output held for the steering step while the autopilot's
order changes every host step; in the text's the order is held."""
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
NFAD = Path(sys.executable).with_name("nfad")


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(rows[0])}


@pytest.fixture(scope="module")
def steering_run(fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("steering")
    done = subprocess.run([str(NFAD), "run", str(REPO / "scenarios" / "steering_step.toml"), "--fmus", str(fmus),
                           "--out", str(out), "--stop-time", "120", "-q", "--no-plots"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize("ts", [6, 8])
def test_listing_variant_holds_the_servo_output_and_changes_the_order_every_host_step(steering_run, ts):
    c = columns(steering_run / f"steering_step_listing_{ts}_s" / f"steering_step_listing_{ts}_s.csv")
    t, rudder, order = c["time"], c["ship.rudder_angle"], c["autopilot.rudder_order"]
    instant = np.isclose(t / ts, np.round(t / ts), atol=1e-9)
    changed = np.nonzero(np.diff(rudder) != 0.0)[0] + 1
    assert changed.size >= 5 and np.all(instant[changed])  # the ship's rudder moves only at k*ts
    limit = np.radians(25)  # the listing's Saturation3
    assert np.max(np.abs(order)) <= limit + 1e-12
    free = (np.abs(order[1:]) < limit * (1 - 1e-9)) & (np.abs(order[:-1]) < limit * (1 - 1e-9))
    assert np.count_nonzero(free) > 500
    assert np.all(np.diff(order)[free] != 0.0)  # continuous PID: a new order every host step


def test_text_variant_holds_the_order_between_steering_instants(steering_run):
    c = columns(steering_run / "steering_step_8_s" / "steering_step_8_s.csv")
    t, order, rudder = c["time"], c["autopilot.rudder_order"], c["ship.rudder_angle"]
    changed = np.nonzero(np.diff(order) != 0.0)[0] + 1
    assert changed.size >= 5 and np.allclose(t[changed] / 8.0, np.round(t[changed] / 8.0), atol=1e-9)
    assert np.count_nonzero(np.diff(rudder) != 0.0) > changed.size  # the gear moves toward it
