"""``nfad``: run scenarios, list them, inspect FMUs, compare results.

Exit codes: 0 success; 1 a comparison failed; 2 bad input (scenario, FMU, arguments);
3 the run stopped on an FMU error (partial results are written); 130 interrupted;
141 the output pipe was closed (e.g. `nfad list | head`).
"""
from __future__ import annotations

import argparse
import csv
import importlib
import logging
import sys
from pathlib import Path

# modules that add their own subcommand (add_parser(sub, root)); keep their imports light
_COMMAND_MODULES: tuple[str, ...] = ("osp", "sweep", "container", "cross_check")

EXIT_OK, EXIT_COMPARE_FAILED, EXIT_BAD_INPUT, EXIT_RUN_FAILED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _scenario_path(text: str, folder: Path) -> Path:
    path = Path(text)
    if path.is_file():
        return path
    named = folder / f"{text}.toml"
    return named if named.is_file() else path


def _progress(total_ticks: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(total=total_ticks, unit="step", desc="simulating", leave=False, mininterval=0.5)

    def update(tick, total):
        bar.update(tick - bar.n)
    return update, bar.close


def cmd_run(args) -> int:
    import contextlib
    from . import postprocess, simulation
    from .scenario import ScenarioError, from_dict, load

    path = _scenario_path(args.scenario, args.scenarios)
    step, stop_time = getattr(args, "step", None), getattr(args, "stop_time", None)
    with contextlib.ExitStack() as cleanup:  # an unpacked .ssp is removed after the run
        try:
            if path.suffix.lower() in (".ssp", ".ssd") or (
                    path.is_dir() and not (path / "OspSystemStructure.xml").is_file()
                    and (path / "SystemStructure.ssd").is_file()):
                from . import ssp  # an SSP 1.0 archive, its .ssd, or its unpacked folder
                scenario = cleanup.enter_context(ssp.loaded(path, step=step, stop_time=stop_time))
            elif path.suffix == ".xml" or (path.is_dir() and (path / "OspSystemStructure.xml").is_file()):
                from . import osp  # an OSP-IS configuration (OspSystemStructure.xml or its folder)
                scenario = osp.load(path, stop_time=stop_time, step=step)
            else:
                scenario = load(path)
                changes = {k: v for k, v in (("step", step), ("stop_time", stop_time)) if v is not None}
                if changes:  # validated again: an error names the key (and the file)
                    data = scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
                    data.update(changes)
                    given = " ".join(f"--{k.replace('_', '-')} {v:g}" for k, v in changes.items())
                    scenario = from_dict(data, f"{scenario.source or path} with {given}", scenario.source)
            if args.output_visibility is not None:
                scenario = scenario.model_copy(update={"output_visibility": args.output_visibility})
            sim = simulation.Simulation(scenario, fmus=args.fmus, out=args.out, logging_on=args.fmu_logging)
            if args.steering_step is not None:
                sim = postprocess.with_steering_step(sim, args.steering_step, args)
        except ScenarioError as error:
            print(f"error: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if sim.scenario.variants:
            return _run_study(sim, args)
        update, done = _progress(sim.scenario.ticks, args.quiet)
        try:
            sim.run(progress=update)
        except simulation.SimulationError as error:
            done()
            print(f"error: {error}", file=sys.stderr)
            return EXIT_RUN_FAILED
        except KeyboardInterrupt:
            done()
            print(f"interrupted at t = {sim.time:g} s; partial results: {sim.result_csv}", file=sys.stderr)
            return EXIT_INTERRUPTED
        done()
        report = postprocess.after_run(sim, plots=not args.no_plots)
        print(f"results in {sim.out}/ ({sim.metadata['rows']} rows, {sim.metadata['wall_time_s']:.1f} s)")
        for line in report:
            print(line)
        return EXIT_OK


def _run_study(sim, args) -> int:
    from . import postprocess, simulation
    from .scenario import ScenarioError
    bars = []

    def progress(label, total):
        update, done = _progress(total, args.quiet)
        bars.append(done)
        return update
    try:
        lines = postprocess.run_study(sim.scenario, sim.fmus, sim.out, progress=progress,
                                      plots=not args.no_plots)
    except (simulation.SimulationError, ScenarioError) as error:
        for done in bars:
            done()
        print(f"error: {error}", file=sys.stderr)
        return EXIT_RUN_FAILED if isinstance(error, simulation.SimulationError) else EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    for done in bars:
        done()
    print(f"results in {sim.out}/")
    for line in lines:
        print(line)
    return EXIT_OK


def run_export(args, write, default_out: str, hint=None) -> int:
    """The body of every export command: the scenario named by ``args.scenario`` (or its
    variant ``args.variant``), the FMU folder, ``write(scenario, fmus, out) ->
    (written, skipped)``, and the report; bad input (exit 2) names what is at fault."""
    from .scenario import ScenarioError, load
    try:
        scenario = load(_scenario_path(args.scenario, args.scenarios))
        if getattr(args, "variant", None) is not None:
            labels = [v.label for v in scenario.variants]
            if args.variant not in labels:
                raise ScenarioError(f"{scenario.source}: no variant {args.variant!r} (variants: {labels})")
            scenario = scenario.with_variant(scenario.variants[labels.index(args.variant)])
        fmus = args.fmus.resolve() if args.fmus else scenario.folder().parent / "fmus"
        written, skipped = write(scenario, fmus, args.out or Path(default_out.format(name=scenario.name)))
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # e.g. an --out that cannot be created or written
        print(f"error: {error.filename or ''}: {error.strerror or error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"wrote {written}" + (f" ({hint(written)})" if hint else ""))
    for item in skipped:
        print(f"  not exported: {item}")
    return EXIT_OK


def cmd_export_ssp(args) -> int:
    from . import ssp
    return run_export(args, ssp.export, "{name}.ssp")


def cmd_list(args) -> int:
    from .scenario import ScenarioError, load
    for path in sorted(args.scenarios.glob("*.toml")):
        try:
            print(f"{path.stem:24s} {load(path).description}")
        except (ScenarioError, ValueError, OverflowError) as error:
            print(f"{path.stem:24s} INVALID: {str(error).splitlines()[0]}")
    return EXIT_OK


def cmd_inspect(args) -> int:
    from .model_description import FmuError, read
    try:
        fmu = read(args.fmu)
    except FmuError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{fmu.model_name} ({fmu.model_identifier}), FMI {fmu.fmi_version}, {fmu.generation_tool}")
    print(f"guid {fmu.guid}\nsha256 {fmu.sha256}\ndefault step {fmu.default_step}")
    for causality in ("parameter", "calculatedParameter", "input", "output"):
        group = [v for v in fmu.variables.values() if v.causality == causality]
        if group:
            print(f"\n{causality}s:")
            for v in group:
                print(f"  {v.name:32s} {v.type:8s} {v.unit or '':8s} {v.variability:10s} {v.description[:70]}")
    return EXIT_OK


def cmd_compare(args) -> int:
    from .metrics import tube_compare
    import numpy as np

    def read(path):
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows:
            raise ValueError(f"{path}: no rows")
        return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    try:
        ref, other = read(args.reference), read(args.result)
    except (OSError, ValueError, KeyError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    signals = args.signal or [k for k in ref if k != "time" and k in other]
    if not signals:
        print(f"error: {args.reference} and {args.result} have no signal in common", file=sys.stderr)
        return EXIT_BAD_INPUT
    failed = False
    for name in signals:
        if name not in ref or name not in other:
            print(f"error: signal {name!r} is not in both files", file=sys.stderr)
            return EXIT_BAD_INPUT
        r = tube_compare(ref["time"], ref[name], other["time"], other[name], abs_tol=args.abs_tol,
                         rel_tol=args.rel_tol, time_tol=args.time_tol)
        failed |= not r["passed"]
        print(f"{'ok  ' if r['passed'] else 'FAIL'} {name:40s} max deviation {r['max_deviation']:.3g}")
    return EXIT_COMPARE_FAILED if failed else EXIT_OK


def parser() -> argparse.ArgumentParser:
    root = Path.cwd()
    p = argparse.ArgumentParser(prog="nfad", description=(
        "Run course-keeping scenarios (TOML files) over FMI 2.0 co-simulation FMUs. "
        "A scenario names its FMUs, parameters, connections, events and what to log; any FMU "
        "can be replaced by another through the scenario file alone."),
        epilog="exit codes: 0 ok, 1 comparison failed, 2 bad input, 3 run stopped on an FMU error "
               "(partial results written), 130 interrupted")
    p.add_argument("-v", "--verbose", action="store_true", help="show FMU log messages of every level")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario: results CSV, metadata JSON, metrics and plots")
    run.add_argument("scenario", help="a scenario file (.toml), an SSP 1.0 archive (.ssp), its .ssd or "
                                      "unpacked folder, an OSP configuration (OspSystemStructure.xml or its "
                                      "folder), or the name of a scenario in --scenarios")
    run.add_argument("--out", type=Path, default=None, help="results folder (default results/<scenario>)")
    run.add_argument("--fmus", type=Path, default=None,
                     help="folder that {fmus} in the scenario refers to (default: fmus/ beside scenarios/)")
    run.add_argument("--scenarios", type=Path, default=root / "scenarios", help="where named scenarios are")
    run.add_argument("--steering-step", type=float, default=None,
                     help="override the scenario's steering step (s)")
    run.add_argument("--step", type=float, default=None,
                     help="the base step (s): overrides a scenario's step, an SSP's FixedStepAlgorithm "
                          "(needed where an SSP gives none) or an OSP BaseStepSize")
    run.add_argument("--stop-time", type=float, default=None,
                     help="the stop time (s): overrides a scenario's stop_time or an SSP's/OSP's (needed "
                          "where it gives none, e.g. an OSP configuration without EndTime)")
    run.add_argument("--output-visibility", choices=("communication_point", "after_step"), default=None,
                     help="override when a slower component's outputs become visible: at its "
                          "communication points (default; libcosim too) or as soon as it has stepped (ecos)")
    run.add_argument("--no-plots", action="store_true", help="do not draw PNGs")
    run.add_argument("--fmu-logging", action="store_true", help="instantiate FMUs with loggingOn")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)
    exp = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs, parameter "
                                            "sets, unit transformations, OSP step annotations)")
    exp.add_argument("scenario", help="a scenario file, or the name of one in --scenarios")
    exp.add_argument("--variant", default=None, help="export this variant of a study")
    exp.add_argument("--out", type=Path, default=None, help="the .ssp file (default <scenario>.ssp)")
    exp.add_argument("--fmus", type=Path, default=None, help="folder that {fmus} refers to")
    exp.add_argument("--scenarios", type=Path, default=root / "scenarios")
    exp.set_defaults(func=cmd_export_ssp)
    ls = sub.add_parser("list", help="list the scenarios")
    ls.add_argument("--scenarios", type=Path, default=root / "scenarios")
    ls.set_defaults(func=cmd_list)
    ins = sub.add_parser("inspect", help="show an FMU's variables, units and identity")
    ins.add_argument("fmu", type=Path)
    ins.set_defaults(func=cmd_inspect)
    cmp_ = sub.add_parser("compare", help="tube comparison of two result CSVs, signal by signal")
    cmp_.add_argument("reference", type=Path)
    cmp_.add_argument("result", type=Path)
    cmp_.add_argument("--signal", action="append", help="a column to compare (default: all common)")
    cmp_.add_argument("--abs-tol", type=float, default=1e-6)
    cmp_.add_argument("--rel-tol", type=float, default=0.0)
    cmp_.add_argument("--time-tol", type=float, default=0.0)
    cmp_.set_defaults(func=cmd_compare)
    # commands defined in their own modules: each has add_parser(sub, root)
    for module in _COMMAND_MODULES:
        importlib.import_module(f".{module}", __package__).add_parser(sub, root)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(message)s")
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. `nfad list | head`: the reader left; no traceback
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + 13  # as a shell reports SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
