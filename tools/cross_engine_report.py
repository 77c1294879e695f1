"""Run one scenario (default course_change) in our master and in other co-simulation
engines, and print, for each engine, the largest absolute deviation from our master on
every logged variable, plus wall times.

    .venv/bin/python tools/cross_engine_report.py [--stop-time 3000] [--scenario course_change]
                                                  [--fmus DIR] [--work DIR]

The engines (ecos, libcosim, the container FMU in fmpy and ecos) are in
cosim.interop.engines (ENGINES).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from cosim.core import scenario as scenario_mod  # noqa: E402
from cosim.interop.engines import compare  # noqa: E402 - the engines are in cosim.interop.engines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "course_change.toml"))
    p.add_argument("--stop-time", type=float, default=3000.0)
    p.add_argument("--fmus", type=Path, default=None,
                   help="FMU folder (default: a fresh build_fmus.py build in the work folder)")
    p.add_argument("--work", type=Path, default=None, help="where exports and results go (default: a temp dir)")
    args = p.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="cross_engine_"))
    work.mkdir(parents=True, exist_ok=True)
    fmus = args.fmus
    if fmus is None:
        import build_fmus
        fmus = work / "fmus"
        if build_fmus.main(["--out", str(fmus)]) != 0:
            print("error: build_fmus.py failed", file=sys.stderr)
            return 2
    sc = scenario_mod.load(args.scenario)
    sc = sc.model_copy(update={"stop_time": args.stop_time})
    table, walls = compare(sc, fmus.resolve(), work)
    names = list(table)
    columns = list(next(iter(table.values())))
    width = max(len(c) for c in columns)
    print(f"\n{sc.name}, {args.stop_time:g} s, step {sc.step:g} s: largest |engine - ours| per logged variable\n")
    print(f"| {'variable':{width}s} | " + " | ".join(f"{n:>14s}" for n in names) + " |")
    print(f"|{'-' * (width + 2)}|" + "|".join("-" * 16 for _ in names) + "|")
    for column in columns:
        print(f"| {column:{width}s} | " + " | ".join(f"{table[n][column]:14.3g}" for n in names) + " |")
    print("\nwall time (s, including export and FMU loading): " +
          ", ".join(f"{n} {w:.1f}" for n, w in walls.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
