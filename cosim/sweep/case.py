"""One case of a sweep, run in the current process (a Dask worker) or in a fresh
subprocess (``python -m cosim.sweep.case < spec.json``).

A case is a whole scenario (already expanded by :mod:`cosim.sweep`) plus where to
write it. :func:`run_case` never raises for a case that fails: it returns the table row
with ``status`` "failed" and the error message, so that the other cases go on. Only a
crash of the process itself (an FMU that segfaults) escapes it; :func:`run_in_subprocess`
turns that into a failed row too, and in the worker mode Dask reports the dead worker
(see :mod:`cosim.sweep`).

The spec (a JSON-able dict) has: ``index``, ``label``, ``values`` (axis -> value, for
the row), ``scenario`` (the scenario data), ``source`` (the base scenario file, for
relative FMU paths), ``fmus``, ``out`` (the case's folder), ``final_values`` (logged
columns whose last value goes to the row), ``timeout`` (s of wall time, or None),
``stop_file`` (the run stops as interrupted when this file appears) and optionally
``runner`` ("module:function" that runs the case instead of :func:`run_case`; tests use
it to inject failures).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import socket
import sys
import time
from pathlib import Path

ROW_SUFFIX = ".row.json"
WORK = "fmu_work"  # under a case's folder, while it runs


def _clean(value):
    """A JSON-able, table-friendly scalar (nan/inf -> None)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    return value if math.isfinite(value) else None


def base_row(spec: dict) -> dict:
    out = Path(spec["out"])
    return {"case": spec["label"], "index": spec["index"], **spec["values"], "status": "failed",
            "error": None, "csv": str(out / f"{spec['scenario']['name']}.csv"),
            "metadata": str(out / f"{spec['scenario']['name']}.metadata.json")}


class _Watch:
    """Progress callback of a case: stops it when the wall-time limit is exceeded
    (TimeoutError: the case fails) or when the sweep's stop file appears (Ctrl-C on the
    sweep: KeyboardInterrupt, the case ends 'interrupted')."""

    def __init__(self, timeout, stop_file):
        self.started = time.perf_counter()
        self.timeout = timeout
        self.stop_file = stop_file
        self.next_check = self.started + 0.5

    def __call__(self, tick, total):
        if tick % 16:
            return
        now = time.perf_counter()
        if self.timeout is not None and now - self.started > self.timeout:
            raise TimeoutError(f"case wall-time limit of {self.timeout:g} s exceeded "
                               f"(step {tick} of {total})")
        if self.stop_file and now >= self.next_check:
            self.next_check = now + 0.5
            if os.path.exists(self.stop_file):
                raise KeyboardInterrupt


def run_case(spec: dict) -> dict:
    """Run one case here; return its row (never raises for a failed case). The row's
    ``wall_time_s`` and ``cpu_time_s`` (CPU time of this thread, which makes every FMU
    call) cover the whole case: the scenario, the FMUs' extraction and instantiation,
    the run, the metrics and the files."""
    started, cpu_started = time.perf_counter(), time.thread_time()
    row = base_row(spec)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    sim = None
    try:
        from ..analysis.evaluate import evaluate_run, headline
        from ..core.recorder import read_csv
        from ..core.scenario import from_dict
        from ..core.simulation import Simulation
        source = Path(spec["source"]) if spec.get("source") else None
        scenario = from_dict(spec["scenario"], f"{spec['source']} (sweep case {spec['label']})", source)
        # the FMUs are extracted under the case's folder: if the process dies, died_row removes them
        sim = Simulation(scenario, fmus=spec["fmus"], out=spec["out"], work_dir=Path(spec["out"]) / WORK)
        sim.run(progress=_Watch(spec.get("timeout"), spec.get("stop_file")))
        columns = read_csv(sim.result_csv)
        results, _ = evaluate_run(scenario, columns, sim.out)
        row.update((key, _clean(value)) for _, key, value in headline(results))
        for column in spec.get("final_values") or []:
            if column in columns and len(columns[column]):
                row[f"{column}_final"] = _clean(columns[column][-1])
        row["status"] = "ok"
    except KeyboardInterrupt:
        row["status"] = "interrupted"
        row["error"] = "interrupted (the sweep was stopped)"
    except Exception as error:  # noqa: BLE001 - a failed case is a row, not a crash
        row["status"] = "failed"
        row["error"] = str(error).strip() or type(error).__name__
    if sim is not None:
        row["time_reached_s"] = _clean(sim.time)
    row["wall_time_s"] = time.perf_counter() - started
    row["cpu_time_s"] = time.thread_time() - cpu_started
    _write_row(spec, row)
    return row


# what warm_up loaded in this process: the FMU files (path, size, mtime) of a scenario
_WARM: set = set()


def warm_up(spec: dict) -> dict:
    """Load each FMU of the case's scenario once in this process, without running it:
    the scenario and its system are built, every FMU is extracted, instantiated and
    initialized with the case's values, then freed, all in a temporary folder (nothing
    is written where the case's results go). What a process pays at its first
    instantiation of an FMU (the FMU's Python importing its modules, the scenario
    machinery's first use; measured 0.2-0.3 s for course_change's three FMUs) is then
    paid here, once per worker process and set of FMU files, not by the first case it
    runs. Never raises (a case that fails reports why); returns what it did."""
    import tempfile
    started, cpu_started = time.perf_counter(), time.thread_time()
    done = {"worker": f"{socket.gethostname()}:{os.getpid()}", "warmed": False, "error": None}
    folder = None
    try:
        from ..core.scenario import from_dict
        from ..core.simulation import Simulation
        source = Path(spec["source"]) if spec.get("source") else None
        scenario = from_dict(spec["scenario"], f"{spec['source']} (sweep case {spec['label']})", source)
        folder = Path(tempfile.mkdtemp(prefix="nfad_sweep_warm_"))
        sim = Simulation(scenario, fmus=spec["fmus"], out=folder, work_dir=folder / WORK)
        key = frozenset(_file_key(i.path) for i in sim.system.interfaces.values())
        if key not in _WARM:
            try:
                sim.initialize()
            finally:
                sim.close("stopped")
            _WARM.add(key)
            done["warmed"] = True
    except Exception as error:  # noqa: BLE001 - the cases report their own errors
        done["error"] = f"{type(error).__name__}: {error}"
    finally:
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
    done.update(wall_time_s=time.perf_counter() - started, cpu_time_s=time.thread_time() - cpu_started)
    return done


def _file_key(path) -> tuple:
    stat = Path(path).stat()
    return str(path), stat.st_size, stat.st_mtime_ns


def _write_row(spec: dict, row: dict) -> None:
    try:
        out = Path(spec["out"])
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{spec['label']}{ROW_SUFFIX}").write_text(json.dumps(row, indent=1) + "\n")
    except OSError:
        pass


def resolve_runner(name: str | None):
    """The function that runs a case: "module:function" (default :func:`run_case`)."""
    if not name:
        return run_case
    import importlib
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(module), function)


def run_spec(spec: dict) -> dict:
    """Entry point on a Dask worker (worker isolation): run the case in this process."""
    return resolve_runner(spec.get("runner"))(spec)


def _die_with_parent():
    """Linux: the case process gets SIGKILL when the worker that started it dies."""
    try:
        import ctypes
        import signal
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def run_in_subprocess(spec: dict) -> dict:
    """Entry point on a Dask worker (subprocess isolation): run the case in a fresh
    interpreter; a crash (signal) or an exit without a row becomes a failed row."""
    import signal
    import subprocess
    started = time.perf_counter()
    out = Path(spec["out"])
    out.mkdir(parents=True, exist_ok=True)
    row_file = out / f"{spec['label']}{ROW_SUFFIX}"
    row_file.unlink(missing_ok=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    timeout = spec.get("timeout")
    try:
        proc = subprocess.run([sys.executable, "-m", "cosim.sweep.case"], input=json.dumps(spec),
                              text=True, capture_output=True, env=env,
                              timeout=None if timeout is None else timeout + 30.0,
                              preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        code, stderr = proc.returncode, proc.stderr
    except subprocess.TimeoutExpired as expired:
        code, stderr = None, (expired.stderr or b"").decode("utf-8", "replace") \
            if isinstance(expired.stderr, bytes) else (expired.stderr or "")
    if code == 0 and row_file.is_file():
        row = json.loads(row_file.read_text())
        row["case_process_s"] = time.perf_counter() - started
        return row
    if code is None:
        error = f"the case process did not finish within {timeout:g} s + 30 s and was killed"
    elif code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        error = f"the case process was killed by {name} (a crash in an FMU?)"
    else:
        tail = " | ".join(stderr.strip().splitlines()[-3:])
        error = f"the case process exited with code {code} without a result: {tail}"
    row = died_row(spec, error)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()} (subprocess)"
    row["wall_time_s"] = time.perf_counter() - started
    _write_row(spec, row)
    return row



def died_row(spec: dict, error: str) -> dict:
    """The row of a case whose process died, with how far its CSV got; its metadata
    (left with status 'running') is set to 'failed' with the error."""
    row = base_row(spec)
    row["error"] = error
    row.update(partial_progress(row["csv"]))
    shutil.rmtree(Path(spec["out"]) / WORK, ignore_errors=True)  # the dead run's extracted FMUs
    try:
        path = Path(row["metadata"])
        metadata = json.loads(path.read_text())
        if metadata.get("status") == "running":
            metadata.update(status="failed", error=error)
            if "time_reached_s" in row:
                metadata["time_reached"] = row["time_reached_s"]
            path.write_text(json.dumps(metadata, indent=2) + "\n")
    except (OSError, ValueError):
        pass
    _write_row(spec, row)
    return row


def partial_progress(csv_path: str) -> dict:
    """How far a case that died got: the time of the last complete row of its CSV."""
    try:
        with open(csv_path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 65536))
            lines = f.read().decode("utf-8", "replace").splitlines()
        for line in reversed(lines[1:] if size <= 65536 else lines):
            first = line.split(",", 1)[0]
            try:
                return {"time_reached_s": float(first)}
            except ValueError:
                continue
    except OSError:
        pass
    return {}


def main() -> int:
    spec = json.loads(sys.stdin.read())
    resolve_runner(spec.get("runner"))(spec)
    return 0


if __name__ == "__main__":
    sys.exit(main())
