#!/usr/bin/env python3
"""Monte Carlo tables of the paper's chapter-5 figures from `nfad sweep` tables.

Reads one or more sweep tables (CSV, written by ``nfad sweep``) with the csv module,
groups the rows by every axis except the seed axis, and prints one markdown table per
sweep: for each metric mean +- sd and [min, max] over the seeds, with the paper's
published value beside it where the paper gives one.

Metrics from the table itself (computed by the master's ``course_keeping`` metric):
J_deg2, steering_operations, integral_delta_sq_rad2s, rudder_travel_rad, overshoot_deg,
settling_time_s (into +-2 deg). Computed here from each case's result CSV (its path is
in the table's ``csv`` column; the heading column is ``ship.heading``), because the
sweep table has no column for them:

* ``settling_1deg_s``: time of the last sample with |heading - setpoint| > 1 deg, the
  next sample's time (the heading stays inside +-1 deg from then on); "never" when it
  is outside at the end.
* ``steady_error_deg``: mean of heading - setpoint over the last 20 % of the run
  (800 to 1000 s), signed (the same window as the master's ``steady_error_deg``).
* ``heading_sd_deg``: standard deviation of the heading over the second half of the run
  (500 to 1000 s): the wave and gust response without the standing offset, which
  ``heading_rms_deg`` (after settling into +-2 deg) mostly measures.

The J ratio J(8 s) / J(6 s) is taken per seed, pairing each "... 8 s" group with the
"... 6 s" group of the same other axis values (labels that differ only in 6 -> 8).

    python tools/paper_tables.py results/steering_step_mc/steering_step_mc.table.csv [...]
        [--setpoint-deg 50] [--seed-column disturbances.seed]
"""
from __future__ import annotations

import argparse
import csv
import math
import re
import statistics
import sys
from pathlib import Path

# The paper, chapter 5 (Fig. 5.2 / 5.3 and the text around them), by steering step.
PAPER = {
    6.0: {"J_deg2": 6127.88, "steering_operations": 167, "settling_time_s": 200.0},
    8.0: {"J_deg2": 4430.05, "steering_operations": 125, "settling_time_s": 200.0},
}
PAPER_RATIO = 4430.05 / 6127.88  # 0.723

METRICS = [  # (key, label, decimals)
    ("J_deg2", "J [deg^2]", 0),
    ("J_ratio", "J(8 s) / J(6 s), per seed", 3),
    ("steering_operations", "operations", 0),
    ("integral_delta_sq_rad2s", "integral of delta^2 dt [rad^2 s]", 2),
    ("rudder_travel_rad", "rudder travel [rad]", 2),
    ("overshoot_deg", "overshoot [deg]", 2),
    ("settling_time_s", "settling into +-2 deg [s]", 0),
    ("settling_1deg_s", "settling into +-1 deg [s]", 0),
    ("steady_error_deg", "steady error, 800-1000 s [deg]", 2),
    ("heading_sd_deg", "heading sd, 500-1000 s [deg]", 3),
]


class TableError(Exception):
    pass


def read_rows(path: Path) -> tuple[list[str], list[dict]]:
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            header = list(reader.fieldnames or [])
    except OSError as exc:
        raise TableError(f"{path}: cannot read the sweep table ({exc.strerror})") from None
    for needed in ("index", "status", "csv"):
        if needed not in header:
            raise TableError(f"{path}: no column {needed!r}: not a table written by nfad sweep")
    return header, rows


def axis_columns(header: list[str]) -> list[str]:
    """The sweep's axes: the columns between 'index' and 'status'."""
    return header[header.index("index") + 1:header.index("status")]


def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def case_metrics(csv_path: Path, setpoint_deg: float, heading: str = "ship.heading") -> dict:
    """settling_1deg_s, steady_error_deg, heading_sd_deg from one case's result CSV."""
    try:
        with open(csv_path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            if heading not in header:
                raise TableError(f"{csv_path}: no column {heading!r} (log it in the scenario)")
            i_t, i_h = header.index("time"), header.index(heading)
            t, e = [], []
            for row in reader:
                t.append(float(row[i_t]))
                e.append(math.degrees(float(row[i_h])) - setpoint_deg)
    except OSError as exc:
        raise TableError(f"{csv_path}: cannot read the case result ({exc.strerror})") from None
    if len(t) < 2:
        raise TableError(f"{csv_path}: fewer than two samples")
    outside = [k for k, x in enumerate(e) if abs(x) > 1.0]
    if not outside:
        settle1 = 0.0
    elif outside[-1] == len(t) - 1:
        settle1 = math.nan  # outside at the end: never settles
    else:
        settle1 = t[outside[-1] + 1] - t[0]
    t0, t1 = t[0], t[-1]
    steady = [x for tk, x in zip(t, e) if tk >= t1 - 0.2 * (t1 - t0)]
    second = [x for tk, x in zip(t, e) if tk >= t0 + 0.5 * (t1 - t0)]
    return {"settling_1deg_s": settle1, "steady_error_deg": statistics.fmean(steady),
            "heading_sd_deg": statistics.pstdev(second)}


def _steering_step(label: str):
    m = re.search(r"(\d+(?:\.\d+)?) s\b", label)
    return float(m.group(1)) if m else None


def summarise(path: Path, setpoint_deg: float, seed_column: str | None) -> tuple[list, dict, str]:
    header, rows = read_rows(path)
    axes = axis_columns(header)
    seed_col = seed_column if seed_column else next((a for a in axes if "seed" in a), None)
    if seed_col is not None and seed_col not in axes:
        raise TableError(f"{path}: no axis {seed_col!r} (axes: {', '.join(axes)})")
    group_axes = [a for a in axes if a != seed_col]
    failed = [r["case"] for r in rows if r["status"] != "ok"]
    if failed:
        raise TableError(f"{path}: cases not ok: {', '.join(failed[:5])}{' ...' if len(failed) > 5 else ''}")
    groups: dict[tuple, dict] = {}  # group key -> seed -> metrics
    for r in rows:
        key = tuple(r[a] for a in group_axes)
        csv_path = Path(r["csv"])
        if not csv_path.is_absolute():
            csv_path = path.parent / csv_path
        values = {k: _float(r.get(k, "")) for k, _, _ in METRICS if k in r}
        values.update(case_metrics(csv_path, setpoint_deg))
        seed = r[seed_col] if seed_col else "-"  # without a seed axis: one case per group
        if seed in groups.get(key, {}):
            raise TableError(f"{path}: two cases with the same axis values {key} and no seed axis "
                             f"to tell them apart (use --seed-column)")
        groups.setdefault(key, {})[seed] = values
    # J ratio per seed: pair "... 8 ..." with "... 6 ..." groups
    for key, by_seed in groups.items():
        other = tuple(re.sub(r"\b8 s\b", "6 s", v) if v else v for v in key)
        if other != key and other in groups:
            for seed, values in by_seed.items():
                if seed in groups[other]:
                    values["J_ratio"] = values["J_deg2"] / groups[other][seed]["J_deg2"]
    return group_axes, groups, seed_col


def fmt_stats(xs: list[float], decimals: int) -> str:
    finite = [x for x in xs if math.isfinite(x)]
    never = len(xs) - len(finite)
    if not finite:
        return f"never ({never}/{len(xs)})" if never else "-"
    mean = statistics.fmean(finite)
    sd = statistics.stdev(finite) if len(finite) > 1 else 0.0
    f = f"{{:.{decimals}f}}"
    text = f"{f.format(mean)} ± {f.format(sd)} [{f.format(min(finite))}, {f.format(max(finite))}]"
    if len(finite) == 1:
        text = f.format(mean)
    if never:
        text += f", never {never}/{len(xs)}"
    return text


def markdown(path: Path, group_axes: list, groups: dict, seed_col: str) -> str:
    keys = list(groups)
    n = {len(v) for v in groups.values()}
    names = [" / ".join(f"{v}" for v in k) or "all" for k in keys]
    if seed_col is None:
        out = [f"{path.stem.replace('.table', '')}: one case per column (no seed axis)"]
    else:
        out = [f"{path.stem.replace('.table', '')}: mean ± sd [min, max] over "
               f"{'/'.join(str(x) for x in sorted(n))} values of {seed_col} per column"]
    steps = [next((s for s in (_steering_step(v) for v in k) if s is not None), None) for k in keys]
    show_paper = any(s in PAPER for s in steps)
    head = ["metric"] + names + (["paper (6 s / 8 s)"] if show_paper else [])
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    for metric, label, decimals in METRICS:
        cells = []
        for k in keys:
            xs = [v[metric] for v in groups[k].values() if metric in v]
            cells.append(fmt_stats(xs, decimals) if xs else "")
        if not any(cells):
            continue
        row = [label] + cells
        if show_paper:
            if metric == "J_ratio":
                row.append(f"{PAPER_RATIO:.3f}")
            elif metric in PAPER[6.0]:
                a, b = PAPER[6.0][metric], PAPER[8.0][metric]
                row.append(f"{a:g} / {b:g}" if metric != "settling_time_s" else "about 200")
            else:
                row.append("")
        out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tables", nargs="+", type=Path, help="sweep tables (CSV) written by nfad sweep")
    ap.add_argument("--setpoint-deg", type=float, default=50.0, help="heading order [deg] (default 50)")
    ap.add_argument("--seed-column", default=None,
                    help="the Monte Carlo axis (default: the axis whose name contains 'seed')")
    args = ap.parse_args(argv)
    try:
        for path in args.tables:
            group_axes, groups, seed_col = summarise(path, args.setpoint_deg, args.seed_column)
            print(markdown(path, group_axes, groups, seed_col))
            print()
    except TableError as exc:
        print(f"paper_tables: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
