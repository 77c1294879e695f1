"""``nfad run``, ``list``, ``inspect`` and ``compare``."""
from __future__ import annotations

import contextlib
import sys
from pathlib import Path

from .common import (
    EXIT_COMPARE_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    SCENARIOS_HELP,
    ResultsFolder,
    fmus_folder,
    progress_bar,
    results_folder_notes,
    scenario_folders,
    scenario_path,
)


def add_parsers(sub, root: Path) -> None:
    run = sub.add_parser("run", help="run a scenario: results CSV, metadata JSON, metrics and plots")
    run.add_argument("scenario", help="a scenario file (.toml), an SSP 1.0 archive (.ssp), its .ssd or "
                                      "unpacked folder, an OSP configuration (OspSystemStructure.xml or its "
                                      "folder), or the name of a scenario in --scenarios")
    run.add_argument("--out", type=Path, default=None,
                     help="results folder (default results/<scenario> for a scenario file, results/<name>.ssp "
                          "or results/<name>.osp for an SSP or OSP run)")
    run.add_argument("--fmus", type=Path, default=None,
                     help="folder that {fmus} in the scenario refers to (default: $NFAD_FMUS, else fmus/ beside "
                          "the scenario's folder, else the installed project's fmus/)")
    run.add_argument("--scenarios", type=Path, default=None, help=SCENARIOS_HELP)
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
    _add_live_arguments(run)
    run.set_defaults(func=cmd_run)
    ls = sub.add_parser("list", help="list the scenarios and where they were found")
    ls.add_argument("--scenarios", type=Path, default=None, help=SCENARIOS_HELP)
    ls.set_defaults(func=cmd_list)
    ins = sub.add_parser("inspect", help="show an FMU's variables (units, start values, descriptions), identity "
                                         "and what a host machine needs")
    ins.add_argument("fmu", type=Path)
    ins.add_argument("--json", action="store_true", help="print it as one JSON object")
    ins.set_defaults(func=cmd_inspect)
    cmp_ = sub.add_parser("compare", help="tube comparison of two result CSVs, signal by signal (exit 1 if a "
                                          "signal leaves the tube)",
                          description="Compare two result CSVs (e.g. results/<a>/<a>.csv and a run with a "
                                      "swapped FMU) signal by signal: a signal passes when every point of the "
                                      "result lies within abs_tol + rel_tol * |reference| of the reference, "
                                      "allowing a shift of up to time_tol in time. Deviations are shown in the "
                                      "signal's unit (from the <name>.metadata.json beside each CSV).")
    cmp_.add_argument("reference", type=Path, help="the reference result CSV")
    cmp_.add_argument("result", type=Path, help="the result CSV to check")
    cmp_.add_argument("--signal", action="append", help="a column to compare (repeat; default: all common)")
    cmp_.add_argument("--abs-tol", type=_tolerance, default=1e-6, help="absolute tolerance, in each signal's unit")
    cmp_.add_argument("--rel-tol", type=_tolerance, default=0.0, help="tolerance relative to |reference|")
    cmp_.add_argument("--time-tol", type=_tolerance, default=0.0, help="allowed shift in time (s)")
    cmp_.set_defaults(func=cmd_compare)


def _add_live_arguments(run) -> None:
    """--real-time and --live (cosim.core.pacing, cosim.live)."""
    run.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None, metavar="FACTOR",
                     help="pace simulated time to wall time: 1 = real time (the default FACTOR), 10 = ten "
                          "times faster; overruns (steps that ended late) go to the metadata")
    run.add_argument("--live", action="store_true",
                     help="serve a web page while the run goes (plots, pause/resume/stop, set point); the "
                          "run waits for Start on the page; paced at --real-time (default 1)")
    run.add_argument("--port", type=int, default=8765, help="--live: the page's port (0 = a free one)")
    run.add_argument("--host", default="127.0.0.1", help="--live: the address to serve on (default 127.0.0.1)")
    run.add_argument("--setpoint", default=None, metavar="COMPONENT.VARIABLE",
                     help="--live: the heading set point (default: the input connected to nothing that the "
                          "scenario sets in an angle unit)")
    run.add_argument("--control", action="append", default=[], metavar="COMPONENT.VARIABLE",
                     help="--live: another variable the page can set (an unconnected input or a tunable "
                          "parameter, e.g. disturbances.wind_equivalent_rudder); repeatable")


def _check_live_arguments(args, scenario) -> None:
    from ..errors import ScenarioError
    if (args.live or args.real_time is not None) and scenario.variants:
        raise ScenarioError(f"{scenario.source or scenario.name}: --live and --real-time run one scenario, and this "
                            f"is a study of {len(scenario.variants)} variants: give them a scenario file without "
                            f"[[variants]] (one variant's settings in a scenario of its own)")
    if not args.live:
        given = [flag for flag, value in (("--setpoint", args.setpoint), ("--control", args.control),
                                          ("--port", args.port != 8765), ("--host", args.host != "127.0.0.1"))
                 if value]
        if given:
            raise ScenarioError(f"{', '.join(given)}: only with --live")


def _live_simulation(scenario, args, fmus, out):
    from .. import live
    return live.simulation_for(scenario, fmus=fmus, out=out, real_time=args.real_time or 1.0,
                               setpoint=args.setpoint, controls=args.control, logging_on=args.fmu_logging)


def _serve_live(sim, args, update) -> None:
    from .. import live
    live.serve(sim, host=args.host, port=args.port, announce=lambda text: print(text, flush=True), progress=update)


def _load(args, cleanup: contextlib.ExitStack):
    """The scenario that ``nfad run`` was given: a TOML file, an SSP or an OSP configuration,
    with the command line's overrides applied (and validated again, naming the key)."""
    from ..core.scenario import from_dict, load
    from ..interop import osp, ssp
    path = scenario_path(args.scenario, scenario_folders(args.scenarios))
    step, stop_time = args.step, args.stop_time
    if path.suffix.lower() in (".ssp", ".ssd") or (
            path.is_dir() and not (path / "OspSystemStructure.xml").is_file()
            and (path / "SystemStructure.ssd").is_file()):
        # an SSP 1.0 archive, its .ssd, or its unpacked folder; an unpacked .ssp is removed after the run
        scenario = _with_known_metrics(cleanup.enter_context(ssp.loaded(path, step=step, stop_time=stop_time)),
                                       args)
        args.kind = "ssp"
    elif path.suffix == ".xml" or (path.is_dir() and (path / "OspSystemStructure.xml").is_file()):
        scenario = _with_known_metrics(osp.load(path, stop_time=stop_time, step=step), args)
        args.kind = "osp"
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


def _with_known_metrics(scenario, args):
    """An SSP or OSP run (which carries no metrics) with the [metrics] and steering step of the
    scenario of the same name (the one it was exported from), where every column those metrics
    use is logged; unchanged otherwise."""
    from ..core.scenario import load
    from ..errors import ScenarioError
    if scenario.metrics:
        return scenario
    for folder in scenario_folders(args.scenarios):
        named = folder / f"{scenario.name}.toml"
        if named.is_file():
            try:
                known = load(named)
            except ScenarioError:
                return scenario
            logged = {column for column, _, _ in scenario.logging.columns()}
            used = {value for spec in known.metrics.values() for value in spec.values() if isinstance(value, str)}
            if not known.metrics or not used <= logged:
                return scenario
            update = {"metrics": known.metrics}
            if scenario.steering is None and known.steering is not None:
                update["steering"] = known.steering.model_copy(update={"component": None, "parameter": None})
            return scenario.model_copy(update=update)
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
    with contextlib.ExitStack() as cleanup:
        args.kind = "toml"
        scenario = _load(args, cleanup)
        _check_live_arguments(args, scenario)
        out = args.out
        if out is None:  # each kind of run its own folder: an exported course_change is not the TOML run
            out = Path("results") / (scenario.name if args.kind == "toml" else f"{scenario.name}.{args.kind}")
        folder, notes = ResultsFolder(out, "nfad run"), []
        folder.start()
        try:
            code = _run(scenario, args, out, notes)
        finally:  # the folder keeps only this run's files, whatever the run's end (common.ResultsFolder)
            for line in results_folder_notes(*folder.finish()):
                print(line, file=sys.stdout if notes else sys.stderr)
        return code


def _run(scenario, args, out: Path, notes: list) -> int:
    """The run of ``cmd_run`` into ``out``; ``notes`` gets an entry once the report is printed."""
    from ..analysis import evaluate
    from ..core import simulation
    fmus = fmus_folder(args.fmus, scenario.folder())
    sim = _live_simulation(scenario, args, fmus, out) if args.live else simulation.Simulation(
        scenario, fmus=fmus, out=out, logging_on=args.fmu_logging, pacing=args.real_time)
    if sim.scenario.variants:
        code = _run_study(sim, args)
        notes.append("reported")
        return code
    update, done = progress_bar(sim.scenario.ticks, args.quiet)
    try:
        if args.live:
            _serve_live(sim, args, update)
        else:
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
    notes.append("reported")
    return EXIT_OK


def _run_study(sim, args) -> int:
    from .. import study
    bars = []

    def progress(label, total):  # one bar at a time: the previous case's is closed (and cleared) first
        while bars:
            bars.pop()()
        update, done = progress_bar(total, args.quiet, desc=label)
        bars.append(done)
        return update
    try:
        lines = study.run_study(sim.scenario, sim.fmus, sim.out, progress=progress,
                                plots=not args.no_plots)
    except study.StudyInterrupted as stop:
        for done in bars:
            done()
        bars.clear()
        finished = f"finished variants (complete): {', '.join(map(repr, stop.done))}; " if stop.done else ""
        print(f"interrupted in variant {stop.label!r} at t = {stop.sim.time:g} s; {finished}partial results: "
              f"{stop.sim.result_csv}; all in {sim.out}/ (no table: the study did not finish)", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        for done in bars:
            done()
    print(f"results in {sim.out}/")
    for line in lines:
        print(line)
    if lines.compare_failed:
        print("a [compare] signal left the tube (exit 1)", file=sys.stderr)
        return EXIT_COMPARE_FAILED
    return EXIT_OK


def cmd_list(args) -> int:
    from ..core.scenario import load
    from ..errors import ScenarioError
    seen = set()
    for folder in scenario_folders(args.scenarios):
        paths = sorted(folder.glob("*.toml")) if folder.is_dir() else []
        print(f"{folder}: " + (f"{len(paths)} scenarios" if paths else
                               "no such folder" if not folder.is_dir() else "no scenarios (*.toml)"))
        for path in paths:
            shadowed = " (hidden by the one above of that name)" if path.stem in seen else ""
            seen.add(path.stem)
            try:
                print(f"  {path.stem:24s} {load(path).description}{shadowed}")
            except (ScenarioError, ValueError, OverflowError) as error:
                print(f"  {path.stem:24s} INVALID: {str(error).splitlines()[0]}{shadowed}")
    return EXIT_OK


def _requirements(path: Path):
    """The FMU's resources/requirements.json (what a host machine needs), or None."""
    import json
    import zipfile
    try:
        with zipfile.ZipFile(path) as archive:
            if "resources/requirements.json" not in archive.namelist():
                return None
            info = archive.getinfo("resources/requirements.json")
            if info.file_size > 1 << 20:
                return {"error": f"resources/requirements.json is {info.file_size} bytes (more than 1 MiB): not read"}
            return json.loads(archive.read(info))
    except (zipfile.BadZipFile, OSError, ValueError) as error:
        return {"error": f"resources/requirements.json is not readable JSON: {error}"}


def inspect_data(path: Path) -> dict:
    """What ``nfad inspect`` shows, as plain data (the --json output)."""
    from ..core.model_description import read
    fmu = read(path)
    return {
        "file": str(fmu.path), "model_name": fmu.model_name, "model_identifier": fmu.model_identifier,
        "fmi_version": fmu.fmi_version, "generation_tool": fmu.generation_tool, "guid": fmu.guid,
        "sha256": fmu.sha256, "default_step": fmu.default_step, "can_get_and_set_state": fmu.can_get_and_set_state,
        "variables": [{"name": v.name, "causality": v.causality, "variability": v.variability, "type": v.type,
                       "unit": v.unit, "start": v.start, "value_reference": v.value_reference,
                       "description": v.description} for v in fmu.variables.values()],
        "requirements": _requirements(path),
    }


def _host_lines(req: dict) -> list:
    """A requirements.json as a few lines: Python, packages, the Debian and pip commands."""
    if "error" in req:
        return [req["error"]]
    lines = []
    py = req.get("python") or {}
    if py:
        lines.append(f"Python: {py.get('implementation', 'CPython')} {py.get('minimum', '?')} to "
                     f"{py.get('maximum', '?')}" + (f"; {py['shared_library']}" if py.get("shared_library") else ""))
    packages = [p.get("requirement") or p.get("name") for p in req.get("host_packages", [])]
    if packages:
        lines.append(f"host packages: {', '.join(packages)}")
    for key in ("debian", "pip"):
        if req.get(key):
            lines.append(f"{key}: {req[key]}")
    bundled = [f"{b.get('name')} {b.get('version', '')}".strip() for b in req.get("bundled", [])]
    if bundled:
        lines.append(f"bundled in the FMU: {', '.join(bundled)}")
    return lines


def cmd_inspect(args) -> int:
    import json
    import shutil
    import textwrap
    data = inspect_data(args.fmu)
    if args.json:
        print(json.dumps(data, indent=2, default=str))
        return EXIT_OK
    print(f"{data['model_name']} ({data['model_identifier']}), FMI {data['fmi_version']}, {data['generation_tool']}")
    print(f"guid {data['guid']}\nsha256 {data['sha256']}\ndefault step {data['default_step']}")
    width = max(60, min(shutil.get_terminal_size((100, 24)).columns, 160))
    for causality in ("parameter", "calculatedParameter", "input", "output", "local"):
        group = [v for v in data["variables"] if v["causality"] == causality]
        if not group:
            continue
        print(f"\n{causality}s:")
        name_width = max(len(v["name"]) for v in group)
        for v in group:
            start = "" if v["start"] is None else f"start {v['start']}"
            print(f"  {v['name']:{name_width}s}  {v['type']:7s} {v['unit'] or '-':6s} {v['variability']:10s} {start}")
            if v["description"]:
                for line in textwrap.wrap(v["description"], width - 6):
                    print(f"      {line}")
    req = data["requirements"]
    print("\nwhat a host machine needs (resources/requirements.json):" if req else
          "\nwhat a host machine needs: not stated (no resources/requirements.json)")
    for line in _host_lines(req or {}) if req else []:
        for part in textwrap.wrap(line, width - 2, subsequent_indent="    "):
            print(f"  {part}")
    return EXIT_OK


def _tolerance(text: str) -> float:
    """A ``nfad compare`` tolerance: a finite number >= 0 (a negative one would make a
    tube no result can lie in)."""
    import argparse
    import math
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r}: a tolerance is a finite number >= 0")
    return value


def _read_columns(path):
    """A result CSV as :class:`cosim.core.columns.Columns` (each column's unit from the
    <name>.metadata.json beside it; unknown without it)."""
    from ..core.recorder import read_csv
    from ..errors import ScenarioError
    try:
        columns = read_csv(path)
    except (ValueError, IndexError) as error:
        raise ScenarioError(f"{path}: not a result CSV ({error or 'empty'})") from None
    if not len(columns.get("time", ())):
        raise ScenarioError(f"{path}: no rows")
    if len(columns["time"]) < 2:
        raise ScenarioError(f"{path}: one row only (a tube comparison needs at least two rows)")
    import numpy as np
    time = np.asarray(columns["time"], dtype=float)
    if not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0.0):
        raise ScenarioError(f"{path}: its time column is not finite and strictly increasing")
    return columns


def cmd_compare(args) -> int:
    from ..analysis.metrics import tube_compare
    from ..errors import ScenarioError
    ref, other = _read_columns(args.reference), _read_columns(args.result)
    signals = args.signal or [k for k in ref if k != "time" and k in other]
    if not signals:
        raise ScenarioError(f"{args.reference} and {args.result} have no signal in common")
    missing = [name for name in signals if name not in ref or name not in other]
    if missing:
        raise ScenarioError(f"signal(s) {', '.join(map(repr, missing))} not in both files (common: "
                            f"{', '.join(k for k in ref if k != 'time' and k in other) or 'none'})")
    converted = {}  # a signal logged in another unit than the reference's: converted to the reference's
    for name in signals:
        unit, theirs = ref.units.get(name), other.units.get(name)
        if unit and theirs and unit != theirs:
            other[name] = other.in_unit(name, unit)
            converted[name] = theirs
    failed = False
    width = max(len(n) for n in signals)
    print(f"tube: abs_tol {args.abs_tol:g} (in each signal's unit) + rel_tol {args.rel_tol:g} * |reference|, "
          f"time_tol {args.time_tol:g} s")
    for name in signals:
        r = tube_compare(ref["time"], ref[name], other["time"], other[name], abs_tol=args.abs_tol,
                         rel_tol=args.rel_tol, time_tol=args.time_tol)
        failed |= not r["passed"]
        unit = ref.units.get(name) or other.units.get(name) or "(unit unknown)"
        note = f" (the result's {converted[name]} converted)" if name in converted else ""
        if r["n_nonfinite"]:
            note += f"; {int(r['n_nonfinite'])} point(s) NaN/inf where the reference is finite (outside the tube)"
        print(f"{'ok  ' if r['passed'] else 'FAIL'} {name:{width}s}  max deviation {r['max_deviation']:.3g} {unit}{note}")
    return EXIT_COMPARE_FAILED if failed else EXIT_OK
