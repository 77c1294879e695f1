"""The sweep table: one row per case (CSV or Parquet), and reading it back."""
from __future__ import annotations

from pathlib import Path

from .plan import Sweep


def table_columns(rows: list, sweep: Sweep) -> list:
    head = ["case", "index", *[a.name for a in sweep.axes], "status", "error"]
    tail = ["time_reached_s", "wall_time_s", "cpu_time_s", "case_process_s", "worker", "csv", "metadata"]
    middle = [k for k in dict.fromkeys(k for r in rows for k in r) if k not in head and k not in tail]
    present = {k for r in rows for k in r}
    return head + middle + [k for k in tail if k in present]


def _column_values(rows: list, column: str) -> list:
    values = [r.get(column) for r in rows]
    kinds = {type(v) for v in values if v is not None}
    if kinds and kinds <= {int, float} and float in kinds:
        return [None if v is None else float(v) for v in values]
    if len(kinds) > 1:
        return [None if v is None else str(v) for v in values]
    return values


def write_table(rows: list, sweep: Sweep, out: Path, table_format: str = "csv") -> Path:
    """One row per case: ``out/<name>.table.csv`` or ``.parquet``."""
    columns = table_columns(rows, sweep)
    data = {c: _column_values(rows, c) for c in columns}
    if table_format == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.table(data)
        table = table.replace_schema_metadata({"nfad_sweep": sweep.name,
                                               "sweep_file": str(sweep.path or ""),
                                               "base_scenario": str(sweep.base.source or "")})
        path = out / f"{sweep.name}.table.parquet"
        pq.write_table(table, path)
        return path
    import csv
    path = out / f"{sweep.name}.table.csv"
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for i in range(len(rows)):
            writer.writerow(["" if data[c][i] is None else repr(data[c][i]) if isinstance(data[c][i], float)
                             else data[c][i] for c in columns])
    return path


def read_table(path) -> list:
    """The rows of a sweep table (CSV or Parquet) as dicts (numbers as numbers, empty
    cells as None)."""
    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pylist()
    import csv
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))

    def parse(text):
        if text == "":
            return None
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return text
    return [{k: (parse(v) if k not in ("case", "error", "status", "worker", "csv", "metadata") else
                 (v if v != "" else None)) for k, v in r.items()} for r in rows]
