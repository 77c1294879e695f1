"""What is recorded: chosen variables every ``decimation`` base steps (t0 and the
final time always) into a CSV written as the run goes, so a failed or interrupted run
leaves what it computed; and a run-metadata JSON."""
from __future__ import annotations

import csv
import json
import platform
import sys
import time as wallclock
from pathlib import Path

import numpy as np


class CsvRecorder:
    """Rows are flushed to disk every ``flush_every`` rows or ``flush_seconds`` of wall
    time, whichever comes first, and at close: a failed run (closed by the master)
    loses nothing; a killed process (SIGKILL, an FMU that aborts it) at most the rows of
    the last ``flush_seconds``."""

    def __init__(self, path: Path, columns: list[str], decimation: int = 1, flush_every: int = 200,
                 flush_seconds: float = 0.5):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.decimation = decimation
        self._file = self.path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(["time"] + columns)
        self._pending = 0
        self._flush_every = flush_every
        self._flush_seconds = flush_seconds
        self._flushed_at = wallclock.monotonic()
        self.rows = 0

    def wants(self, tick: int, final: bool) -> bool:
        return final or tick % self.decimation == 0

    def record(self, time: float, values: list) -> None:
        # csv writes a float as str(), which is repr(): the shortest text that reads back
        # to the same double
        self._writer.writerow([float(time), *values])
        self.rows += 1
        self._pending += 1
        if self._pending >= self._flush_every or wallclock.monotonic() - self._flushed_at > self._flush_seconds:
            self._file.flush()
            self._pending = 0
            self._flushed_at = wallclock.monotonic()

    def close(self) -> None:
        if not self._file.closed:
            self._file.flush()
            self._file.close()


def tool_versions() -> dict:
    versions = {"python": sys.version.split()[0], "platform": platform.platform()}
    for package in ("fmpy", "numpy", "pydantic"):
        try:
            versions[package] = __import__(package).__version__
        except Exception:  # noqa: BLE001
            versions[package] = None
    from .. import __version__
    versions["cosim"] = __version__
    return versions


def write_metadata(path: Path, metadata: dict) -> None:
    Path(path).write_text(json.dumps(metadata, indent=2, sort_keys=False, default=str) + "\n")


def read_csv(path: Path):
    """Every column of a result CSV as a float array (no rows gives empty arrays), as a
    :class:`cosim.core.columns.Columns` that knows each column's unit from the run's
    metadata beside the CSV (``<name>.metadata.json``; units unknown without it)."""
    from .columns import Columns, definitions_from_json
    path = Path(path)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    data = np.array([[float(x) for x in row] for row in body]) if body else np.zeros((0, len(header)))
    column_units, definitions = {}, {}
    meta = path.with_name(path.name[:-len(".csv")] + ".metadata.json") if path.name.endswith(".csv") else None
    if meta is not None and meta.is_file():
        try:
            metadata = json.loads(meta.read_text())
            column_units = metadata.get("column_units") or {}
            definitions = definitions_from_json(metadata.get("unit_definitions"))
        except (ValueError, KeyError, TypeError, AttributeError):
            column_units, definitions = {}, {}  # not our metadata: units unknown
    return Columns({name: data[:, i] for i, name in enumerate(header)},
                   {k: v for k, v in column_units.items() if k in header}, definitions)
