"""Sweeps: many cases of one scenario, one process per case, on Dask.

A sweep file (TOML) names a base scenario and axes; the cases are their cartesian
product. Layout (``docs/sweeps.md`` has the whole story)::

    name = "sea_state_steering"
    description = "J and heading RMS across sea states, 6 s and 8 s steering"
    base = "../sea_states.toml"   # a scenario file (relative to this file) or a scenario name
    # variant = "sea state 4"     # optional: start from one of the base's [[variants]]
    stop_time = 300.0             # optional: overrides the base's stop time (s)
    # steering_step = 8.0         # optional: overrides the base's steering step (s)
    # case_timeout = 600.0        # optional: wall-time limit of one case (s): then it fails
    # final_values = ["autopilot.energy_J"]   # logged columns whose last value goes to the table

    [parameters]                  # optional: set in every case ("component.variable" = value)
    "disturbances.wave_direction" = { value = 20, unit = "deg" }

    [axes]                        # at least one; the cases are the cartesian product
    steering_step = [6.0, 8.0]                             # the scenario's [steering] step
    "disturbances.sea_state" = [0, 2, 4, 6, 8]             # any parameter or input of any component
    "ship.rudder_limit" = { values = [25, 35], unit = "deg" }
    "autopilot.kp" = { start = 0.8, stop = 1.2, step = 0.2 }  # inclusive range
    "disturbances.seed" = { monte_carlo = 8, seed = 1 }    # 8 distinct seeds drawn from seed 1
    # variant = ["6 s", "8 s"]                             # the base's variants

    [[plots]]                     # optional (default: the headline metrics against the longest axis)
    metric = "J_deg2"
    x = "disturbances.sea_state"
    lines = "steering_step"

Everything is checked before any case runs: the file's keys and values (errors name the
file and the key), the base scenario with the sweep's overrides against the FMUs, and
every axis value against the variable it sets (unknown components and variables come
with close matches).

Running (``nfad sweep`` or :func:`run`): a ``distributed.LocalCluster`` of N worker
processes with one thread each (default), or the Dask scheduler at an address. Each
case writes its own CSV, metadata, metrics and ``<case>.row.json`` in ``out/<case>/``;
the rows are gathered into ``out/<name>.table.csv`` (or ``.parquet``), with plots and
``out/<name>.sweep.json`` (what ran, where, how long). A failed case is a row with
status "failed" and its error; the others go on. Ctrl-C stops the running cases at their
next step (status "interrupted"), closes the cluster and writes the table of what
finished.
"""
from __future__ import annotations

import sys
from pathlib import Path

# the API lives in cosim.sweep_core (pydantic, dask, ...): imported on first use, so that
# `nfad --help` (which imports this module for its subcommand) stays fast
_CORE_NAMES = ("SweepError", "SweepFile", "PlotSpec", "Axis", "Case", "Sweep", "SweepResult", "Cluster",
               "load", "from_dict", "run", "parse_axis", "monte_carlo_seeds", "write_table", "read_table",
               "table_columns", "default_workers", "SPECIAL_AXES", "RESOURCE", "STOP_FILE", "MAX_CASES",
               "DEFAULT_FINALS", "DEFAULT_PLOT_METRICS")
TABLE_FORMATS = ("csv", "parquet")
ISOLATIONS = ("worker", "subprocess")


def __getattr__(name):
    if name in _CORE_NAMES:
        from . import sweep_core
        return getattr(sweep_core, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ----------------------------------------------------------------------------- CLI
def _sweep_path(text: str, scenarios: Path) -> Path:
    path = Path(text)
    if path.is_file():
        return path
    for named in (scenarios / "sweeps" / f"{text}.toml", scenarios / f"{text}.toml"):
        if named.is_file():
            return named
    return path


def cmd_sweep(args) -> int:
    from .cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED
    from .scenario import ScenarioError
    from .sweep_core import SweepError, load, run
    try:
        sweep = load(_sweep_path(args.sweep, args.scenarios), scenarios=args.scenarios)
        if args.dry_run:
            fmus = Path(args.fmus).resolve() if args.fmus else sweep.base.folder().parent / "fmus"
            sweep.check(fmus)
            for case in sweep.cases():
                print(f"{case.label}  " + ", ".join(f"{k} = {v!r}" for k, v in case.values.items()))
            print(f"{sweep.n_cases} cases (checked against the FMUs in {fmus})")
            return EXIT_OK
        if args.workers is not None and args.workers < 1:
            raise SweepError(f"--workers {args.workers}: at least 1")
        result = run(sweep, fmus=args.fmus, out=args.out, workers=args.workers, scheduler=args.scheduler,
                     table_format=args.format, isolation=args.isolation, plots=not args.no_plots,
                     progress=not args.quiet, verbose=getattr(args, "verbose", False))
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # e.g. an --out that cannot be created
        print(f"error: {error.filename or ''}: {error.strerror or error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    counts = ", ".join(f"{n} {status}" for status, n in result.counts.items())
    t = result.timings
    print(f"{len(result.rows)} cases: {counts} in {t['run_s']:.1f} s (cluster start-up "
          f"{t.get('cluster_start_s', 0.0):.1f} s, cases {t.get('cases_s', 0.0):.1f} s)")
    print(f"table: {result.table}")
    for p in result.plots:
        print(f"plot: {p}")
    for row in result.failed[:20]:
        first = (row["error"] or "").splitlines()[0] if row["error"] else "(no message)"
        print(f"failed: {first if first.startswith(row['case']) else row['case'] + ': ' + first}",
              file=sys.stderr)
    if len(result.failed) > 20:
        print(f"... and {len(result.failed) - 20} more failed cases (see the table)", file=sys.stderr)
    if result.interrupted:
        return EXIT_INTERRUPTED
    return EXIT_RUN_FAILED if result.failed else EXIT_OK


def add_parser(sub, root: Path) -> None:
    p = sub.add_parser("sweep", help="run a sweep (cases = cartesian product of axes over a base scenario) "
                                     "in parallel on Dask; one table of metrics",
                       description="Run every case of a sweep file in its own process on Dask (a local "
                                   "cluster by default). Exit codes: 0 every case ok, 2 bad sweep or "
                                   "scenario, 3 at least one case failed (the table has every row), "
                                   "130 interrupted (the table has the finished rows).")
    p.add_argument("sweep", help="a sweep file (.toml), or the name of one in --scenarios/sweeps")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the CPUs available)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="use the Dask scheduler at ADDRESS (tcp://host:8786) instead of a local cluster")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/<sweep name>)")
    p.add_argument("--fmus", type=Path, default=None,
                   help="folder that {fmus} refers to (default: fmus/ beside the base scenario's folder)")
    p.add_argument("--format", choices=TABLE_FORMATS, default="csv", help="table format (default csv)")
    p.add_argument("--isolation", choices=ISOLATIONS, default="worker",
                   help="run each case in the worker process (default, faster) or in a fresh subprocess")
    p.add_argument("--scenarios", type=Path, default=root / "scenarios",
                   help="where named sweeps (sweeps/NAME.toml) and base scenarios are")
    p.add_argument("--dry-run", action="store_true", help="check the sweep against the FMUs and list the cases")
    p.add_argument("--no-plots", action="store_true", help="do not draw PNGs")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)
