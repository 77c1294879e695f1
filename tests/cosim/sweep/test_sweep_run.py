"""Running sweeps on a local Dask cluster (2 worker processes, shared by the tests of this
module): the table, determinism against a case run alone, failed and crashed cases,
Parquet and CSV, Ctrl-C."""
from __future__ import annotations

import _thread
import json
import math
import threading
import time

import pytest

from cosim import cli, sweep
from cosim.analysis.evaluate import evaluate
from cosim.core import simulation
from cosim.core.metric_kinds import HEADLINE
from cosim.core.recorder import read_csv
from cosim.sweep.case import _clean
from tests.support.sweep import load, write_sweep

SMALL = """
name = "small"
base = "{BASE}"
stop_time = 60.0
[axes]
steering_step = [6.0, 8.0]
"autopilot.mode" = ["pid", "nfad"]
"""


def alone(s, case, fmus, folder) -> dict:
    """The same case run on its own with cosim.core.simulation, in this process."""
    scenario = s.case_scenario(case)
    sim = simulation.run(scenario, fmus=fmus, out=folder / case.label)
    columns = read_csv(sim.result_csv)
    metrics = evaluate(scenario, columns)["course_keeping"]
    out = {k: _clean(metrics[k]) for k in HEADLINE["course_keeping"]}
    out["autopilot.energy_J_final"] = _clean(columns["autopilot.energy_J"][-1])
    return out


def test_a_small_sweep_gives_one_row_per_case_equal_to_the_case_run_alone(tmp_path, fmus, cluster):
    s = sweep.load(write_sweep(tmp_path, SMALL))
    result = sweep.run(s, fmus=fmus, out=tmp_path / "out", cluster=cluster, progress=False)
    assert not result.interrupted and result.counts == {"ok": 4}
    assert result.table == tmp_path / "out" / "small.table.csv"
    rows = sweep.read_table(result.table)
    assert [(r["steering_step"], r["autopilot.mode"]) for r in rows] == \
        [(6.0, "pid"), (6.0, "nfad"), (8.0, "pid"), (8.0, "nfad")]
    assert {r["status"] for r in rows} == {"ok"}
    for row in rows:  # each case's own files stay in out/<case>/
        assert (tmp_path / "out" / row["case"]).is_dir()
        meta = json.loads(open(row["metadata"]).read())
        assert meta["status"] == "completed" and meta["time_reached"] == 60.0
        assert row["steering_operations"] == 60 // row["steering_step"] + 1
    cases = s.cases()
    for case, row, raw in zip(cases, rows, result.rows):
        expected = alone(s, case, fmus, tmp_path / "alone")
        for key, value in expected.items():  # bit-identical: same code, same floats
            assert raw[key] == value or (value is None and raw[key] is None), (case.label, key)
            assert row[key] == value or (value is None and row[key] is None), (case.label, key)
    assert rows[0]["J_deg2"] != rows[1]["J_deg2"]  # the axis matters
    # Parquet holds the same rows
    parquet = sweep.write_table(result.rows, s, tmp_path, "parquet")
    again = sweep.read_table(parquet)
    for a, b in zip(again, rows):
        assert a["J_deg2"] == b["J_deg2"] and a["case"] == b["case"] and a["autopilot.mode"] == b["autopilot.mode"]
    assert result.plots and all(p.is_file() for p in result.plots)
    summary = json.loads(result.summary.read_text())
    assert summary["counts"] == {"ok": 4} and summary["cluster"]["workers"] == 2
    # 4 cases on 2 workers: each worker loaded the FMUs before its cases (or had them already)
    warm = summary["timings"]["warm_up"]
    assert len(warm) == 2 and all(w["error"] is None for w in warm), warm
    assert all(0.0 < r["cpu_time_s"] <= r["wall_time_s"] + 0.01 for r in rows)


def test_a_case_the_fmu_refuses_fails_with_its_message_and_the_others_complete(tmp_path, fmus, cluster):
    s = sweep.load(write_sweep(tmp_path, SMALL.replace('"autopilot.mode" = ["pid", "nfad"]',
                                                       '"ship.T" = [39.09, -5.0]')))
    result = sweep.run(s, fmus=fmus, out=tmp_path / "out", cluster=cluster, table_format="parquet",
                       progress=False, plots=False)
    rows = sweep.read_table(result.table)
    assert result.table.suffix == ".parquet"
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "failed"]
    for row in rows:
        if row["status"] == "failed":
            assert "refused T = -5.0" in row["error"] and "ship" in row["error"]
            assert row["J_deg2"] is None
        else:
            assert row["error"] is None and row["J_deg2"] > 0


@pytest.mark.parametrize("isolation, words", [("worker", "worker process died"),
                                              ("subprocess", "killed by SIGSEGV")])
def test_a_crashing_case_is_reported_failed_and_the_others_complete(tmp_path, fmus, cluster, isolation, words):
    from tests.support.crashy import CRASH_VALUE
    s = sweep.load(write_sweep(tmp_path, SMALL.replace('"autopilot.mode" = ["pid", "nfad"]',
                                                       f'"autopilot.kd" = [{CRASH_VALUE}, 60.0]')
                               .replace("[6.0, 8.0]", "[8.0]")))
    result = sweep.run(s, fmus=fmus, out=tmp_path / "out", cluster=cluster, isolation=isolation,
                       runner="tests.support.crashy:run", progress=False, plots=False)
    crashed, fine = result.rows
    assert result.timings["warm_up"] == []  # as many workers as cases: no warm-up
    assert crashed["status"] == "failed" and words in crashed["error"], crashed
    assert 0.0 < crashed.get("time_reached_s", 0.0) < 60.0  # from its partial CSV
    assert fine["status"] == "ok" and fine["J_deg2"] > 0
    meta = json.loads(open(crashed["metadata"]).read())
    assert meta["status"] == "failed"


def test_cli_exit_code_3_when_a_case_failed_and_the_table_has_every_row(tmp_path, fmus, capsys):
    path = write_sweep(tmp_path, SMALL.replace('"autopilot.mode" = ["pid", "nfad"]', '"ship.T" = [-5.0]')
                       .replace("[6.0, 8.0]", "[8.0]"))
    code = cli.main(["sweep", str(path), "--fmus", str(fmus), "--out", str(tmp_path / "out"), "--workers", "1",
                     "--no-plots", "-q"])
    captured = capsys.readouterr()
    assert code == cli.EXIT_RUN_FAILED
    assert "1 failed" in captured.out and "refused T = -5.0" in captured.err
    rows = sweep.read_table(tmp_path / "out" / "small.table.csv")
    assert len(rows) == 1 and rows[0]["status"] == "failed"
    # its own cluster was closed (while the table was written) before the command returned
    assert not any(t.name == "nfad-sweep-close" for t in threading.enumerate())
    timings = json.loads((tmp_path / "out" / "small.sweep.json").read_text())["timings"]
    assert timings["close_s"] > 0.0 and timings["total_s"] >= timings["run_s"]


def test_ctrl_c_keeps_the_finished_rows_and_stops_the_running_cases(tmp_path, fmus, cluster):
    """KeyboardInterrupt in the sweep's process (what Ctrl-C raises there) while long
    cases run: they stop at their next check, as 'interrupted'; the rest 'not_run'."""
    # The cases are far too long to finish (10^5 s is over a minute each), and Ctrl-C comes
    # when a case has written its first rows: no wall-clock race with the sweep's end.
    stop_time = 100000.0
    s = sweep.load(write_sweep(tmp_path, SMALL.replace("60.0", str(stop_time))))
    started, done = threading.Event(), threading.Event()

    def interrupt_once_a_case_runs():
        deadline = time.monotonic() + 300.0  # a sweep that never starts still gets its Ctrl-C
        while not done.is_set() and time.monotonic() < deadline:
            if any(len(p.read_bytes().splitlines()) > 2 for p in (tmp_path / "out").glob("*/*.csv")):
                break
            time.sleep(0.05)
        if not done.is_set():
            started.set()
            _thread.interrupt_main()

    watcher = threading.Thread(target=interrupt_once_a_case_runs, daemon=True)
    watcher.start()
    try:
        result = sweep.run(s, fmus=fmus, out=tmp_path / "out", cluster=cluster, progress=False, plots=False)
    finally:
        done.set()
        watcher.join()
    assert started.is_set()
    assert result.interrupted
    statuses = [r["status"] for r in result.rows]
    assert "interrupted" in statuses and set(statuses) <= {"ok", "interrupted", "not_run"}
    rows = sweep.read_table(result.table)
    assert len(rows) == 4
    for row in rows:
        if row["status"] == "interrupted":
            meta = json.loads(open(row["metadata"]).read())
            assert meta["status"] == "interrupted" and 0 < meta["time_reached"] < stop_time
    assert json.loads(result.summary.read_text())["status"] == "interrupted"
    assert not (tmp_path / "out" / sweep.STOP_FILE).exists()
    # the cluster is usable afterwards
    after = sweep.run(sweep.load(write_sweep(tmp_path, SMALL.replace("[6.0, 8.0]", "[8.0]")
                                             .replace('["pid", "nfad"]', '["pid"]'), "again.toml")),
                      fmus=fmus, out=tmp_path / "again", cluster=cluster, progress=False, plots=False)
    assert after.counts == {"ok": 1}
    assert math.isfinite(after.rows[0]["J_deg2"])


def test_a_sweep_on_a_scheduler_address(tmp_path, fmus):
    """--scheduler: any running Dask scheduler (here one of a LocalCluster started apart,
    whose workers are left as they were)."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"}) as other:
        s = sweep.load(write_sweep(tmp_path, SMALL.replace('["pid", "nfad"]', '["pid"]')))
        result = sweep.run(s, fmus=fmus, out=tmp_path / "out", scheduler=other.scheduler_address,
                           progress=False, plots=False)
        assert result.counts == {"ok": 2}
        info = json.loads(result.summary.read_text())["cluster"]
        assert info["local"] is False and info["scheduler"] == other.scheduler_address
        assert len(other.workers) == 1  # still running


def test_an_out_folder_that_cannot_be_made_is_bad_input(tmp_path, fmus, capsys):
    path = tmp_path / "t.toml"
    load(tmp_path, 'steering_step = [6.0, 8.0]')
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = cli.main(["sweep", str(path), "--fmus", str(fmus), "--out", str(blocker / "x"), "-q", "--workers", "1"])
    assert code == cli.EXIT_BAD_INPUT and "Traceback" not in capsys.readouterr().err


def _profiling() -> bool:
    import dask
    return dask.config.get("distributed.worker.profile.enabled")


def test_the_local_cluster_workers_run_without_dasks_profiler_also_after_a_restart(cluster):
    """Dask's statistical profiler (a stack sample every 10 ms, for a dashboard that is off)
    costs the cases CPU: the sweep's workers run without it, restarted ones too."""
    assert set(cluster.client.run(_profiling).values()) == {False}
    cluster.client.restart()
    assert set(cluster.client.run(_profiling).values()) == {False}
    assert len(cluster.workers()) == 2
