"""``nfad export-ssp``, ``export-osp``, ``export-container`` and ``export-cross-check``."""
from __future__ import annotations

import sys
from pathlib import Path

from .common import EXIT_BAD_INPUT, EXIT_OK, add_export_arguments, run_export

# the library's choices, repeated so that `nfad --help` does not import pydantic and fmpy
# (0.9 s instead of 0.2 s); tests/cosim/cli checks that they are the library's
EXCHANGES = ("step_end", "feedthrough", "file")  # cosim container EXCHANGES
BUILDERS = ("fmpy", "fmutool")  # cosim container BUILDERS
FMI_VERSIONS = (2, 3)  # cosim fmucontainer FMI_VERSIONS


def add_parsers(sub, root: Path) -> None:
    from ..interop.cross_check import CASES  # standard library only: `nfad --help` stays fast
    exp = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs, parameter "
                                            "sets, unit transformations, OSP step annotations)")
    add_export_arguments(exp, root, "the .ssp file (default <scenario>.ssp)")
    exp.set_defaults(func=cmd_export_ssp)
    exp = sub.add_parser("export-osp", help="write a scenario as an OSP configuration folder "
                                            "(OspSystemStructure.xml, FMUs with OspModelDescriptions, LogConfig.xml)")
    add_export_arguments(exp, root, "the folder to write (default <scenario>_osp)")
    exp.set_defaults(func=cmd_export_osp)
    p = sub.add_parser("export-container", help="write a scenario's closed loop as one co-simulation container "
                                                "FMU (fmpy.container_fmu: FMI 2.0; fmu-manipulation-toolbox: "
                                                "FMI 2.0 or 3.0)")
    add_export_arguments(p, root, "the .fmu file (default <scenario>_container.fmu)")
    p.add_argument("--builder", choices=BUILDERS, default=None,
                   help="who builds the container: fmpy (fmpy.container_fmu, FMI 2.0; the default) or fmutool "
                        "(fmu-manipulation-toolbox's fmucontainer, FMI 2.0 or 3.0; the default with --fmi 3)")
    p.add_argument("--fmi", type=int, choices=FMI_VERSIONS, default=None,
                   help="FMI version of the container (default 2; 3 needs --builder fmutool)")
    p.add_argument("--input", action="append", metavar="[NAME=]COMPONENT.VARIABLE",
                   help="expose this input (repeat; default: every input no connection feeds)")
    p.add_argument("--output", action="append", metavar="[NAME=]COMPONENT.VARIABLE",
                   help="expose this output (repeat; default: the scenario's logged variables)")
    p.add_argument("--exchange", choices=EXCHANGES, default=None,
                   help="fmpy builder: order of the connection copies after each internal step: step_end (the "
                        "default; as this master and ecos: outputs as at the end of the step), feedthrough "
                        "(outputs with direct feedthrough consistent with the inputs just copied), file (the "
                        "scenario's order)")
    p.add_argument("--parallel", action="store_true", help="step the components in parallel threads "
                                                           "(fmpy's parallelDoStep, the toolbox's -mt; not for "
                                                           "pythonfmu FMUs)")
    p.set_defaults(func=cmd_export_container)
    p = sub.add_parser("export-cross-check", help="write the FMUs in the FMI cross-check repository layout "
                                                  "(inputs, reference results, options, README) and validate it")
    p.add_argument("--out", type=Path, default=root / "cross-check", help="the vendor repository folder "
                                                                          "(default cross-check/)")
    p.add_argument("--fmus", type=Path, default=None,
                   help="folder of the built FMUs (default: $NFAD_FMUS, else ./fmus, else the project's fmus/)")
    p.add_argument("--model", action="append", choices=list(CASES), help="only this FMU (repeat)")
    p.add_argument("--tool", default=None, help="Tool_ID folder (default: from the FMU's generationTool)")
    p.add_argument("--tool-version", default=None, help="Tool_Version folder (default: from generationTool)")
    p.set_defaults(func=cmd_export_cross_check)


def _also_unsaid(write, logging: bool):
    """``write`` whose list of what was not exported also names the scenario's logging (SSP
    has no form for it) and metrics (neither SSP nor OSP has): `nfad run` of the export logs
    every output and takes the metrics of the scenario of the same name, where it finds it."""
    def wrapped(scenario, fmus, out):
        written, skipped = write(scenario, fmus, out)
        skipped = list(skipped)
        if logging and scenario.logging.variables:
            skipped.append(f"logging ({len(scenario.logging.columns())} columns): SSP has no logging; "
                           f"`nfad run` of the archive logs every output as component.variable")
        if scenario.metrics:
            skipped = [item for item in skipped if not item.startswith("metrics")]  # said once, with the fix
            skipped.append(f"metrics ({', '.join(scenario.metrics)}): not part of the format; `nfad run` of it "
                           f"takes them from the scenario named {scenario.name!r} if it finds it "
                           f"(./scenarios, $NFAD_SCENARIOS, the project's) and their columns are logged")
        return written, skipped
    return wrapped


def cmd_export_ssp(args) -> int:
    from ..interop import ssp
    return run_export(args, _also_unsaid(ssp.export, logging=True), "{name}.ssp")


def cmd_export_osp(args) -> int:
    from ..interop import osp
    return run_export(args, _also_unsaid(osp.export, logging=False), "{name}_osp",
                      hint=lambda structure: f"run it: nfad run {structure.parent}")


def _exposure(items):
    """``--input``/``--output`` items ([NAME=]COMPONENT.VARIABLE) as the exporter's mapping."""
    if not items:
        return None
    mapping = {}
    for item in items:
        name, sep, dotted = item.partition("=")
        mapping[name if sep else item] = dotted if sep else item
    return mapping


def _refuse_overwriting_a_non_fmu(out) -> None:
    """``--out`` naming an existing folder or a file that is not an FMU (a zip holding a
    modelDescription.xml) is refused, as ``nfad run --out`` refuses a file: an earlier
    container is replaced, anything else kept."""
    import zipfile

    from ..errors import ContainerError
    if out is None or not Path(out).exists():
        return
    out = Path(out)
    if out.is_dir():
        raise ContainerError(f"--out {out}: is a folder; give the container's .fmu file name")
    try:
        with zipfile.ZipFile(out) as archive:
            if "modelDescription.xml" in archive.namelist():
                return
    except (zipfile.BadZipFile, OSError):
        pass
    raise ContainerError(f"--out {out}: exists and is not an FMU: not overwritten (remove it or give another name)")


def cmd_export_container(args) -> int:
    from ..errors import ContainerError
    _refuse_overwriting_a_non_fmu(args.out)
    builder = args.builder or ("fmutool" if args.fmi == 3 else "fmpy")
    if builder == "fmpy" and args.fmi == 3:
        raise ContainerError("--fmi 3: fmpy's container_fmu writes FMI 2.0 containers only; "
                             "use --builder fmutool (fmu-manipulation-toolbox) for FMI 3.0")
    if builder == "fmutool" and args.exchange is not None:
        raise ContainerError(f"--exchange {args.exchange}: is an option of fmpy's container runtime; "
                             f"fmu-manipulation-toolbox's copies every link at once (Jacobi), or in the "
                             f"scenario's order for algorithm 'gauss_seidel'")
    if builder == "fmutool":
        from ..interop import fmucontainer
        return run_export(args, lambda scenario, fmus, out: fmucontainer.export(
            scenario, fmus, out, inputs=_exposure(args.input), outputs=_exposure(args.output),
            fmi=args.fmi or 2, threads=args.parallel), "{name}_container.fmu",
            hint=lambda fmu: f"FMI {args.fmi or 2}.0, fmu-manipulation-toolbox")
    from ..interop import container
    return run_export(args, lambda scenario, fmus, out: container.export(
        scenario, fmus, out, inputs=_exposure(args.input), outputs=_exposure(args.output),
        parallel_do_step=args.parallel, exchange=args.exchange or "step_end"), "{name}_container.fmu")


def cmd_export_cross_check(args) -> int:
    from ..errors import ScenarioError
    from ..interop import cross_check
    from .common import fmus_folder
    fmus = fmus_folder(args.fmus, Path.cwd() / "scenarios")  # as nfad run: --fmus, $NFAD_FMUS, ./fmus, the project's
    try:
        folders = cross_check.export(fmus, args.out, models=args.model, tool=args.tool,
                                     tool_version=args.tool_version)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    for folder in folders:
        print(f"wrote {folder}")
    count, problems = cross_check.validate(args.out)
    print(f"fmpy.cross_check.validate_vendor_repo: {len(problems)} problems in {count} FMUs")
    for problem in problems:
        print(f"  {problem}", file=sys.stderr)
    if count < len(folders):
        print(f"error: the validator found {count} of the {len(folders)} FMUs written", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_BAD_INPUT if problems else EXIT_OK
