"""Running a sweep's cases on Dask: the cluster, the cases in flight, Ctrl-C, the result."""
from __future__ import annotations

import json
import os
import sys
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import SweepError
from .plan import Sweep
from .spec import DEFAULT_FINALS
from .table import write_table

RESOURCE = "nfad_case"  # a worker with this resource (= 1) runs one case at a time
STOP_FILE = ".nfad-sweep-stop"
TABLE_FORMATS = ("csv", "parquet")
ISOLATIONS = ("worker", "subprocess")


@dataclass
class SweepResult:
    rows: list
    table: Optional[Path]
    plots: list
    summary: Path
    interrupted: bool
    timings: dict

    @property
    def failed(self) -> list:
        return [r for r in self.rows if r["status"] == "failed"]

    @property
    def counts(self) -> dict:
        counts: dict = {}
        for r in self.rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return counts


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


class Cluster:
    """A Dask client for the sweep: a LocalCluster of ``workers`` processes with one
    thread each (default), or the scheduler at ``scheduler``. On the LocalCluster a worker
    that dies (an FMU crash) fails its case at once (``allowed-failures`` 0), and each
    worker has the resource ``nfad_case = 1`` (never two cases at once in one
    interpreter); :func:`run` keeps one case in flight per worker, so that a dead worker
    loses only the case it was running. ``start_s`` is the start-up time (the cluster,
    and the worker plugin importing the master's modules)."""

    def __init__(self, workers: Optional[int] = None, scheduler: Optional[str] = None, verbose: bool = False):
        import logging
        import signal
        import threading

        import dask
        from distributed import Client, LocalCluster
        started = time.perf_counter()
        self.cluster = None
        self.scheduler = scheduler
        # the sweep reports failed cases itself: Dask's own messages (a worker restarted
        # after a crash, ...) only with --verbose
        self._logger = logging.getLogger("distributed")
        self._level = self._logger.level
        self._logger.setLevel(logging.INFO if verbose else logging.CRITICAL)
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="30s")
            except (OSError, TimeoutError, ValueError) as error:
                raise SweepError(f"--scheduler {scheduler}: cannot connect: {type(error).__name__}: "
                                 f"{error}") from None
        else:
            n = workers or default_workers()
            main = threading.current_thread() is threading.main_thread()
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
            try:
                with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                                      "distributed.scheduler.worker-saturation": 1.0}):
                    self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                dashboard_address=None, resources={RESOURCE: 1},
                                                # no dashboard; its HTTP server on a free port
                                                scheduler_kwargs={"dashboard": False,
                                                                  "dashboard_address": "127.0.0.1:0"},
                                                silence_logs=logging.INFO if verbose else logging.CRITICAL,
                                                # the nannies' config for every worker they start:
                                                # without Dask's statistical profiler, which samples
                                                # a worker's stack every 10 ms for the dashboard (off
                                                # here); measured 0.32 against 0.18 s of worker CPU
                                                # besides 3.7 s of cases (8 course_change cases of
                                                # 300 s on 1 worker, 3 runs each, interleaved)
                                                config={"distributed.worker.profile.enabled": False})
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
            self.client = Client(self.cluster)
        from .worker import CaseWorker
        try:
            self.client.register_plugin(CaseWorker(ignore_sigint=self.cluster is not None))
        except Exception as error:  # noqa: BLE001 - e.g. a remote worker without this project
            self.close()
            raise SweepError(f"the Dask workers cannot run sweep cases (is this project installed in their "
                             f"Python environment?): {type(error).__name__}: {error}") from None
        self.start_s = time.perf_counter() - started

    def workers(self) -> dict:
        if "n_workers" in _parameters(self.client.scheduler_info):
            return self.client.scheduler_info(n_workers=-1)["workers"]  # newer distributed: 5 by default
        return self.client.scheduler_info()["workers"]

    def describe(self) -> dict:
        workers = self.workers()
        info = {"scheduler": self.client.scheduler.address, "local": self.cluster is not None,
                "workers": len(workers), "threads": sum(w.get("nthreads", 1) for w in workers.values())}
        try:
            info["allowed_failures"] = self.client.run_on_scheduler(
                lambda dask_scheduler: dask_scheduler.allowed_failures)
        except Exception:  # noqa: BLE001 - informative only
            info["allowed_failures"] = None
        return info

    def close(self) -> None:
        if self.cluster is None:  # a cluster we did not start: leave its workers as they were
            try:
                from .worker import CaseWorker
                self.client.unregister_worker_plugin(CaseWorker.name)
            except Exception:  # noqa: BLE001
                pass
        try:
            self.client.close(timeout=10)
        except Exception:  # noqa: BLE001
            pass
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=10)
            except Exception:  # noqa: BLE001
                pass
            self.cluster = None
        self._logger.setLevel(self._level)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _parameters(function) -> set:
    import inspect
    try:
        return set(inspect.signature(function).parameters)
    except (TypeError, ValueError):
        return set()


def run(sweep: Sweep, fmus=None, out=None, *, workers: Optional[int] = None, scheduler: Optional[str] = None,
        cluster: Optional[Cluster] = None, table_format: str = "csv", isolation: str = "worker",
        plots: bool = True, progress: bool = True, runner: Optional[str] = None, verbose: bool = False,
        grace: float = 20.0) -> SweepResult:
    """Run every case of ``sweep`` on Dask (see :class:`Cluster`; ``cluster`` reuses one);
    write the table, the plots and the summary JSON. A failed case is a row, the others
    go on; Ctrl-C (KeyboardInterrupt) stops the running cases, closes the cluster and
    returns the rows gathered so far (``interrupted`` True). ``runner`` ("module:function")
    replaces :func:`cosim.sweep.case.run_case` (tests inject failures with it)."""
    from . import case as sweep_case
    if table_format not in TABLE_FORMATS:
        raise SweepError(f"table format {table_format!r}: expected one of {', '.join(TABLE_FORMATS)}")
    if isolation not in ISOLATIONS:
        raise SweepError(f"isolation {isolation!r}: expected one of {', '.join(ISOLATIONS)}")
    fmus = Path(fmus).resolve() if fmus is not None else (sweep.base.folder().parent / "fmus").resolve()
    out = Path(out if out is not None else Path("results") / sweep.name).resolve()
    sweep.check(fmus)
    cases = sweep.cases()
    out.mkdir(parents=True, exist_ok=True)
    stop_file = out / STOP_FILE
    stop_file.unlink(missing_ok=True)
    specs = case_specs(sweep, fmus, out, cases, stop_file=stop_file, runner=runner)
    for spec in specs:  # results of an earlier sweep into the same folder would mislead
        folder, name = Path(spec["out"]), spec["scenario"]["name"]
        for suffix in (".csv", ".metadata.json", ".metrics.json"):
            (folder / f"{name}{suffix}").unlink(missing_ok=True)
        (folder / f"{spec['label']}{sweep_case.ROW_SUFFIX}").unlink(missing_ok=True)
    rows: list = [None] * len(specs)
    timings = {"started": time.time()}
    t0, cpu0 = time.perf_counter(), time.process_time()
    interrupted = False
    own = cluster is None
    info: dict = {}
    bar = None
    closer = None  # the thread closing our cluster while the table and plots are written
    failing = False
    try:
        if own:
            cluster = Cluster(workers=workers, scheduler=scheduler, verbose=verbose)
        timings["cluster_start_s"] = cluster.start_s if own else 0.0
        info = cluster.describe()
        if isolation == "worker" and (info.get("allowed_failures") or 0) > 0:
            print(f"note: the scheduler's allowed-failures is {info['allowed_failures']}: a case that crashes "
                  f"its worker is retried on up to {info['allowed_failures']} more workers before it is reported "
                  f"failed (start the scheduler with DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0)",
                  file=sys.stderr)
        bar = _bar(len(specs), sweep.name, progress)
        tw = time.perf_counter()
        try:
            timings["warm_up"] = _warm_up(cluster, specs, isolation)
        finally:
            timings["warm_up_s"] = time.perf_counter() - tw  # every worker warmed at once
        t1, cpu1 = time.perf_counter(), time.process_time()
        try:
            _execute(cluster, specs, rows, isolation, bar, timings["started"])
        finally:
            timings["cases_s"] = time.perf_counter() - t1  # first submission to last row
            timings["cases_coordinator_cpu_s"] = time.process_time() - cpu1
    except KeyboardInterrupt:
        interrupted = True
        if bar is not None:
            bar.write("interrupted: stopping the running cases (Ctrl-C again to stop at once) ...",
                      file=sys.stderr)
        stop_file.touch()
        if cluster is not None:
            _drain(cluster, rows, grace)
    except BaseException:
        failing = True
        raise
    finally:
        if bar is not None:
            bar.close()
        if own and cluster is not None:
            if failing:
                cluster.close()
            else:
                # closing the workers (about 0.2-1 s: each process exits) needs no CPU of
                # this process: it goes on while the table and the plots are written
                closer = threading.Thread(target=_timed, args=(cluster.close, timings, "close_s"),
                                          name="nfad-sweep-close")
                closer.start()
        stop_file.unlink(missing_ok=True)
    try:
        timings["run_s"] = time.perf_counter() - t0
        for spec in specs:
            i = spec["index"]
            if rows[i] is None:
                rows[i] = sweep_case.base_row(spec)
                rows[i]["status"] = "not_run"
                rows[i]["error"] = "the sweep was interrupted before this case ran" if interrupted else None
        t2 = time.perf_counter()
        table = write_table(rows, sweep, out, table_format)
        timings["table_s"] = time.perf_counter() - t2
        written = []
        if plots:
            from . import plots as sweep_plots
            written = _timed(sweep_plots.plot_all, timings, "plots_s", sweep, rows, out)
    finally:
        if closer is not None:
            closer.join()
    timings["total_s"] = time.perf_counter() - t0
    timings["coordinator_cpu_s"] = time.process_time() - cpu0
    summary = out / f"{sweep.name}.sweep.json"
    result = SweepResult(rows=rows, table=table, plots=written, summary=summary, interrupted=interrupted,
                         timings=timings)
    summary.write_text(json.dumps({
        "sweep": sweep.name, "sweep_file": str(sweep.path) if sweep.path else None,
        "base_scenario": str(sweep.base.source), "status": "interrupted" if interrupted else "completed",
        "counts": result.counts, "cases": len(rows), "axes": {a.name: a.shown for a in sweep.axes},
        "fmus": str(fmus), "isolation": isolation, "cluster": info, "table": str(table),
        "plots": [str(p) for p in written], "timings": timings,
        "sweep_definition": sweep.spec.model_dump(mode="json"),
    }, indent=2, default=str) + "\n")
    return result


def case_specs(sweep: Sweep, fmus: Path, out: Path, cases=None, stop_file=None, runner=None) -> list:
    """What a worker gets for each case (see :mod:`cosim.sweep.case`): ``cases``
    (default all of the sweep's) with the FMU folder, their folders under ``out``."""
    finals = sweep.spec.final_values
    if finals is None:
        logged = {c for c, _, _ in sweep.base.logging.columns()}
        finals = [c for c in DEFAULT_FINALS if c in logged]
    return [{"index": c.index, "label": c.label, "values": c.values, "scenario": c.data,
             "source": str(sweep.base.source) if sweep.base.source else None, "fmus": str(fmus),
             "out": str(Path(out) / c.label), "final_values": finals, "timeout": sweep.spec.case_timeout,
             "stop_file": None if stop_file is None else str(stop_file), "runner": runner}
            for c in (sweep.cases() if cases is None else cases)]


def _timed(function, timings: dict, key: str, *args):
    started = time.perf_counter()
    try:
        return function(*args)
    finally:
        timings[key] = time.perf_counter() - started


def _bar(total: int, name: str, progress: bool):
    from tqdm import tqdm
    return tqdm(total=total, unit="case", desc=name, disable=None if progress else True, mininterval=0.5,
                file=sys.stderr)


def _execute(cluster: Cluster, specs: list, rows: list, isolation: str, bar, since: float) -> list:
    """Submit the cases one per worker (a new one whenever one completes) and gather
    the rows as they complete.

    One case in flight per worker process: a worker that dies (an FMU crash) takes only
    the case it was running with it. A case whose worker died before the case had
    started (no metadata written since the sweep began) is submitted once more."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    from . import case as sweep_case
    function = sweep_case.run_spec if isolation == "worker" else sweep_case.run_in_subprocess
    workers = cluster.workers()
    slots = max(1, len(workers))
    restricted = bool(workers) and all(w.get("resources", {}).get(RESOURCE, 0) >= 1 for w in workers.values())
    if not restricted and any(w.get("nthreads", 1) > 1 for w in workers.values()) and isolation == "worker":
        print(f"warning: workers with several threads and without the resource {RESOURCE}=1: two cases may "
              f"share one interpreter (start workers with --nthreads 1 or --resources {RESOURCE}=1)",
              file=sys.stderr)
    token = uuid.uuid4().hex[:8]
    queue = list(reversed(specs))
    live: dict = {}
    attempts: dict = {}
    completed = as_completed()
    cluster.live = live
    resources = {RESOURCE: 1} if restricted else None

    def submit() -> None:
        if not queue:
            return
        spec = queue.pop()
        attempt = attempts[spec["index"]] = attempts.get(spec["index"], 0) + 1
        future = cluster.client.submit(function, spec, key=f"nfad-case-{token}-{spec['index']}-{attempt}",
                                       pure=False, retries=0, resources=resources)
        live[future.key] = (future, spec)
        completed.add(future)

    for _ in range(slots):
        submit()
    failed = 0
    for future in completed:
        _, spec = live.pop(future.key)
        ahead = future.status == "finished"
        if ahead:
            submit()  # its worker is free: the next case starts while this row is fetched
        try:
            row = future.result()
        except KilledWorker as error:
            if attempts[spec["index"]] == 1 and not _started(spec, since):
                queue.append(spec)  # it never ran: another case's crash took it along
                future.release()
                submit()
                continue
            row = sweep_case.died_row(spec, "the worker process died while running this case (a crash in an FMU, e.g. a "
                                  f"segmentation fault, or out of memory); Dask: {error}")
        except Exception as error:  # noqa: BLE001 - any other failure is this case's
            row = sweep_case.died_row(spec, f"{type(error).__name__}: {error}")
        future.release()
        rows[spec["index"]] = row
        failed += row["status"] != "ok"
        bar.update(1)
        if failed:
            bar.set_postfix(failed=failed, refresh=False)
        if not ahead:
            submit()


def _warm_up(cluster: Cluster, specs: list, isolation: str) -> list:
    """In worker isolation, with more cases than workers, every worker first loads the
    sweep's FMUs once (:func:`cosim.sweep.case.warm_up`, once per worker process and set
    of FMU files), all at the same time, before the first case is submitted: the first
    case of a worker then costs what the later ones cost (the imports of the FMUs'
    Python, the first instantiation), the table's case times compare, and no worker
    waits on another's warm-up. A warm-up that fails or kills its worker is ignored (the
    cases report their own errors). Returns what the warm-ups did. (With no more cases
    than workers no worker runs a later case: nothing to even out, no warm-up.)"""
    from distributed import wait

    from . import case as sweep_case
    workers = cluster.workers()
    if isolation != "worker" or len(specs) <= max(1, len(workers)):
        return []
    restricted = bool(workers) and all(w.get("resources", {}).get(RESOURCE, 0) >= 1 for w in workers.values())
    token = uuid.uuid4().hex[:8]
    # on that worker while it is there (if it died, another one: a second warm-up in one
    # process loads nothing again)
    warming = {address: cluster.client.submit(sweep_case.warm_up, specs[0], key=f"nfad-warm-{token}-{address}",
                                              pure=False, retries=0, workers=[address], allow_other_workers=True,
                                              resources={RESOURCE: 1} if restricted else None)
               for address in workers}
    try:
        # a hanging FMU: waited for as long as a case may run, then the cases go on
        wait(list(warming.values()), timeout=specs[0].get("timeout"))
    except TimeoutError:
        pass
    except BaseException:  # Ctrl-C: no warm-up left behind
        for future in warming.values():
            future.cancel()
        raise
    warmed = []
    for future in warming.values():
        if future.done():
            try:
                warmed.append(future.result())
            except Exception as error:  # noqa: BLE001 - KilledWorker too: the cases will tell
                warmed.append({"warmed": False, "error": f"{type(error).__name__}: {error}"})
        else:
            future.cancel()
            warmed.append({"warmed": False, "error": f"not done within the case time limit of "
                                                     f"{specs[0].get('timeout'):g} s"})
        future.release()
    return warmed


def _started(spec: dict, since: float) -> bool:
    """Did the case begin (its metadata written by this sweep)? Unknown (another file
    system): False."""
    path = Path(spec["out"]) / f"{spec['scenario']['name']}.metadata.json"
    try:
        return path.stat().st_mtime >= since - 1.0
    except OSError:
        return False


def _drain(cluster: Cluster, rows: list, grace: float) -> None:
    """After Ctrl-C: the running cases see the stop file and end 'interrupted' within
    about a second; wait for them (``grace`` s at most; a second Ctrl-C stops waiting)."""
    from distributed import wait
    live = getattr(cluster, "live", {})
    futures = [f for f, _ in live.values()]
    try:
        if futures:
            wait(futures, timeout=grace)
    except KeyboardInterrupt:
        pass
    except Exception:  # noqa: BLE001 - timeout
        pass
    for future, spec in live.values():
        if future.status == "finished":
            try:
                rows[spec["index"]] = future.result(timeout=1)
                continue
            except Exception:  # noqa: BLE001
                pass
        try:
            future.cancel()
        except Exception:  # noqa: BLE001
            pass
        if _started(spec, 0.0):
            from .case import base_row
            rows[spec["index"]] = row = base_row(spec)
            row.update(status="interrupted", error="the sweep was interrupted; the case was stopped with "
                                                   "its worker")
