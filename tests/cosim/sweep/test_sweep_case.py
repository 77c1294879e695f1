"""One sweep case in this process (no Dask): its row's times, and the warm-up that loads a
sweep's FMUs once per worker process."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest

from cosim import sweep
from cosim.sweep import case as sweep_case
from cosim.sweep.runner import case_specs
from tests.support.sweep import load

AXES = 'steering_step = [6.0, 8.0]'


@pytest.fixture
def cold(monkeypatch):
    """This process as a fresh worker: nothing warmed yet."""
    monkeypatch.setattr(sweep_case, "_WARM", set())


def warm_folders() -> set:
    return set(Path(tempfile.gettempdir()).glob("nfad_sweep_warm_*"))


def test_a_case_row_has_its_cpu_time_which_its_wall_time_bounds(tmp_path, fmus):
    s = load(tmp_path, AXES, fmus)
    spec = case_specs(s, fmus, tmp_path / "out")[0]
    row = sweep_case.run_case(spec)
    assert row["status"] == "ok", row["error"]
    assert 0.0 < row["cpu_time_s"] <= row["wall_time_s"] + 0.01  # one thread's CPU within its wall time
    assert json.loads((tmp_path / "out" / spec["label"] / f"{spec['label']}.row.json").read_text())["cpu_time_s"] \
        == row["cpu_time_s"]
    assert "cpu_time_s" in sweep.table_columns([row], s)


def test_the_warm_up_loads_the_fmus_once_per_process_and_writes_nothing_where_results_go(tmp_path, fmus, cold):
    s = load(tmp_path, AXES, fmus)
    spec = case_specs(s, fmus, tmp_path / "out")[0]
    before = warm_folders()
    first = sweep_case.warm_up(spec)
    assert first["warmed"] is True and first["error"] is None, first
    assert first["cpu_time_s"] > 0.0
    again = sweep_case.warm_up(case_specs(s, fmus, tmp_path / "out")[1])  # another case, the same FMU files
    assert again["warmed"] is False and again["error"] is None
    assert not (tmp_path / "out").exists()  # nothing in the sweep's folder
    assert warm_folders() == before  # its temporary folder is gone
    row = sweep_case.run_case(spec)  # and the case runs as usual afterwards
    assert row["status"] == "ok"


def test_a_warm_up_that_fails_returns_its_error_and_warms_nothing(tmp_path, fmus, cold):
    s = load(tmp_path, AXES, fmus)
    spec = case_specs(s, tmp_path / "no_fmus_here", tmp_path / "out")[0]
    done = sweep_case.warm_up(spec)
    assert done["warmed"] is False and "no_fmus_here" in done["error"]
    assert sweep_case._WARM == set()
    # an FMU refusing the case's values: the warm-up says so, a later one tries again
    refused = load(tmp_path, '"ship.T" = [-5.0]', fmus)
    done = sweep_case.warm_up(case_specs(refused, fmus, tmp_path / "out")[0])
    assert done["warmed"] is False and "refused" in done["error"] and "ship" in done["error"]
    assert sweep_case.warm_up(spec | {"fmus": str(fmus)})["warmed"] is True
