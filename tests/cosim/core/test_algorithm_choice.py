"""The coupling algorithm chosen per variant, or for the whole study from the command
line (``nfad run --algorithm``), without a file of its own."""
from __future__ import annotations

import json
import subprocess
import sys

from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.core.scenario import with_algorithm
from tests.support import REPO
from tests.support.scenarios import build_scenario, loop_dict, write_toml


def two_variants() -> dict:
    data = loop_dict(20.0)
    data["variants"] = [{"label": "jacobi"}, {"label": "gs", "algorithm": "gauss_seidel",
                                              "order": ["autopilot", "disturbances", "ship"]}]
    return data


def test_a_variant_sets_its_own_algorithm_and_order(fmus_dir, tmp_path):
    sc = build_scenario(two_variants())
    jacobi, gs = (sc.with_variant(v) for v in sc.variants)
    assert (jacobi.algorithm, gs.algorithm) == ("jacobi", "gauss_seidel")
    assert gs.order == ["autopilot", "disturbances", "ship"]
    runs = [read_csv(simulation.run(case, fmus=fmus_dir, out=tmp_path / case.name).result_csv)
            for case in (jacobi, gs)]
    # the coupling differs: the headings differ (the same loop, other exchange instants)
    assert abs(runs[0]["ship.heading"][-1] - runs[1]["ship.heading"][-1]) > 1e-9


def test_with_algorithm_overrides_the_scenario_and_every_variant(tmp_path):
    sc = with_algorithm(build_scenario(two_variants()), "gauss_seidel")
    assert sc.algorithm == "gauss_seidel" and sc.order == ["disturbances", "ship", "autopilot"]
    assert all(case.algorithm == "gauss_seidel" for case in map(sc.with_variant, sc.variants))
    plain = loop_dict(5.0)
    del plain["order"]
    assert with_algorithm(build_scenario(plain), "gauss_seidel").order == ["ship", "disturbances", "autopilot"]


def test_nfad_run_algorithm_runs_a_jacobi_file_gauss_seidel(fmus_dir, tmp_path):
    path = write_toml(tmp_path / "loop.toml", loop_dict(2.0))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(path), "--fmus", str(fmus_dir), "--out",
                        str(tmp_path / "out"), "--algorithm", "gauss_seidel", "--no-plots", "-q"],
                       cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "out" / "loop.metadata.json").read_text())
    assert meta["algorithm"] == "gauss_seidel" and meta["order"] == ["disturbances", "ship", "autopilot"]
