"""``nfad sweep``: run every case of a sweep file on Dask."""
from __future__ import annotations

import sys
from pathlib import Path

from .common import EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED, fmus_folder, scenario_folders, scenario_path

# the library's choices, repeated so that `nfad --help` does not import pydantic and dask;
# tests/cosim/cli checks that they are the library's
TABLE_FORMATS = ("csv", "parquet")
ISOLATIONS = ("worker", "subprocess")



def add_parsers(sub, root: Path) -> None:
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
    p.add_argument("--scenarios", type=Path, default=None,
                   help="where named sweeps (sweeps/NAME.toml) and base scenarios are (default: ./scenarios, "
                        "then $NFAD_SCENARIOS, then the installed project's scenarios/)")
    p.add_argument("--dry-run", action="store_true", help="check the sweep against the FMUs and list the cases")
    p.add_argument("--no-plots", action="store_true", help="do not draw PNGs")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def sweep_path(text: str, folders) -> Path:
    """``text`` if it is a file, else ``<folder>/sweeps/<text>.toml`` (else ``<folder>/<text>.toml``)
    in the first folder that has it; the error says where it looked."""
    from ..errors import ScenarioError
    try:
        return scenario_path(text, folders, sub="sweeps", what="sweep")
    except ScenarioError as first:
        try:
            return scenario_path(text, folders, what="sweep")
        except ScenarioError:
            raise first from None


def cmd_sweep(args) -> int:
    from ..errors import SweepError
    from ..sweep.plan import load
    from ..sweep.runner import run
    path = sweep_path(args.sweep, scenario_folders(args.scenarios))
    folders = scenario_folders(args.scenarios)
    sweep = load(path, scenarios=folders)  # a named base: beside the sweep file, then --scenarios / the usual folders
    fmus = fmus_folder(args.fmus, sweep.base.folder())
    if args.dry_run:
        sweep.check(fmus)
        for case in sweep.cases():
            print(f"{case.label}  " + ", ".join(f"{k} = {v!r}" for k, v in case.values.items()))
        print(f"{sweep.n_cases} cases (checked against the FMUs in {fmus})")
        return EXIT_OK
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers {args.workers}: at least 1")
    result = run(sweep, fmus=fmus, out=args.out, workers=args.workers, scheduler=args.scheduler,
                 table_format=args.format, isolation=args.isolation, plots=not args.no_plots,
                 progress=not args.quiet, verbose=getattr(args, "verbose", False))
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
