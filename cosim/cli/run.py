"""``nfad run``, ``list``, ``inspect`` and ``compare``."""
from __future__ import annotations

import contextlib
import csv
import sys
from pathlib import Path

from .common import EXIT_COMPARE_FAILED, EXIT_INTERRUPTED, EXIT_OK, progress_bar, scenario_path


def add_parsers(sub, root: Path) -> None:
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
    run.add_argument("--algorithm", choices=("jacobi", "gauss_seidel"), default=None,
                     help="override the scenario's (and its variants') algorithm; gauss_seidel steps in "
                          "the scenario's order, else in the file order of the components")
    run.add_argument("--no-plots", action="store_true", help="do not draw PNGs")
    run.add_argument("--fmu-logging", action="store_true", help="instantiate FMUs with loggingOn")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)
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


def _load(args, cleanup: contextlib.ExitStack):
    """The scenario that ``nfad run`` was given: a TOML file, an SSP or an OSP configuration,
    with the command line's overrides applied (and validated again, naming the key)."""
    from ..core.scenario import from_dict, load
    from ..interop import osp, ssp
    path = scenario_path(args.scenario, args.scenarios)
    step, stop_time = args.step, args.stop_time
    if path.suffix.lower() in (".ssp", ".ssd") or (
            path.is_dir() and not (path / "OspSystemStructure.xml").is_file()
            and (path / "SystemStructure.ssd").is_file()):
        # an SSP 1.0 archive, its .ssd, or its unpacked folder; an unpacked .ssp is removed after the run
        scenario = cleanup.enter_context(ssp.loaded(path, step=step, stop_time=stop_time))
    elif path.suffix == ".xml" or (path.is_dir() and (path / "OspSystemStructure.xml").is_file()):
        scenario = osp.load(path, stop_time=stop_time, step=step)
    else:
        scenario = load(path)
        changes = {k: v for k, v in (("step", step), ("stop_time", stop_time)) if v is not None}
        if changes:
            data = scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
            data.update(changes)
            given = " ".join(f"--{k.replace('_', '-')} {v:g}" for k, v in changes.items())
            scenario = from_dict(data, f"{scenario.source or path} with {given}", scenario.source)
    if args.output_visibility is not None:
        scenario = scenario.model_copy(update={"output_visibility": args.output_visibility})
    if args.steering_step is not None:
        scenario = _with_steering_step(scenario, args.steering_step)
    if getattr(args, "algorithm", None) is not None:
        from ..core.scenario import with_algorithm
        scenario = with_algorithm(scenario, args.algorithm)
    return scenario


def _with_steering_step(scenario, step: float):
    from ..core.scenario import from_dict
    from ..errors import ScenarioError
    if scenario.steering is None:
        raise ScenarioError(f"{scenario.name}: --steering-step needs a [steering] section in the scenario")
    data = scenario.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["steering"]["step"] = step
    return from_dict(data, f"{scenario.source} (--steering-step {step})", scenario.source)


def cmd_run(args) -> int:
    from ..analysis import evaluate
    from ..core import simulation
    with contextlib.ExitStack() as cleanup:
        sim = simulation.Simulation(_load(args, cleanup), fmus=args.fmus, out=args.out,
                                    logging_on=args.fmu_logging)
        if sim.scenario.variants:
            return _run_study(sim, args)
        update, done = progress_bar(sim.scenario.ticks, args.quiet)
        try:
            sim.run(progress=update)
        except KeyboardInterrupt:
            done()
            print(f"interrupted at t = {sim.time:g} s; partial results: {sim.result_csv}", file=sys.stderr)
            return EXIT_INTERRUPTED
        finally:
            done()
        report = evaluate.after_run(sim, plots=not args.no_plots)
        print(f"results in {sim.out}/ ({sim.metadata['rows']} rows, {sim.metadata['wall_time_s']:.1f} s)")
        for line in report:
            print(line)
        return EXIT_OK


def _run_study(sim, args) -> int:
    from .. import study
    bars = []

    def progress(label, total):
        update, done = progress_bar(total, args.quiet)
        bars.append(done)
        return update
    try:
        lines = study.run_study(sim.scenario, sim.fmus, sim.out, progress=progress,
                                plots=not args.no_plots)
    finally:
        for done in bars:
            done()
    print(f"results in {sim.out}/")
    for line in lines:
        print(line)
    return EXIT_OK


def cmd_list(args) -> int:
    from ..core.scenario import load
    from ..errors import ScenarioError
    for path in sorted(args.scenarios.glob("*.toml")):
        try:
            print(f"{path.stem:24s} {load(path).description}")
        except (ScenarioError, ValueError, OverflowError) as error:
            print(f"{path.stem:24s} INVALID: {str(error).splitlines()[0]}")
    return EXIT_OK


def cmd_inspect(args) -> int:
    from ..core.model_description import read
    fmu = read(args.fmu)
    print(f"{fmu.model_name} ({fmu.model_identifier}), FMI {fmu.fmi_version}, {fmu.generation_tool}")
    print(f"guid {fmu.guid}\nsha256 {fmu.sha256}\ndefault step {fmu.default_step}")
    for causality in ("parameter", "calculatedParameter", "input", "output"):
        group = [v for v in fmu.variables.values() if v.causality == causality]
        if group:
            print(f"\n{causality}s:")
            for v in group:
                print(f"  {v.name:32s} {v.type:8s} {v.unit or '':8s} {v.variability:10s} {v.description[:70]}")
    return EXIT_OK


def _read_columns(path):
    import numpy as np

    from ..errors import ScenarioError
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ScenarioError(f"{path}: no rows")
    try:
        return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    except (ValueError, TypeError) as error:
        raise ScenarioError(f"{path}: {error}") from None


def cmd_compare(args) -> int:
    from ..analysis.metrics import tube_compare
    from ..errors import ScenarioError
    ref, other = _read_columns(args.reference), _read_columns(args.result)
    signals = args.signal or [k for k in ref if k != "time" and k in other]
    if not signals:
        raise ScenarioError(f"{args.reference} and {args.result} have no signal in common")
    failed = False
    for name in signals:
        if name not in ref or name not in other:
            raise ScenarioError(f"signal {name!r} is not in both files")
        r = tube_compare(ref["time"], ref[name], other["time"], other[name], abs_tol=args.abs_tol,
                         rel_tol=args.rel_tol, time_tol=args.time_tol)
        failed |= not r["passed"]
        print(f"{'ok  ' if r['passed'] else 'FAIL'} {name:40s} max deviation {r['max_deviation']:.3g}")
    return EXIT_COMPARE_FAILED if failed else EXIT_OK
