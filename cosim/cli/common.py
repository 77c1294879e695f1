"""What several commands share: exit codes, finding a named scenario, the progress bar,
and the body of every export command. The library is imported inside the functions, so
that ``nfad --help`` stays fast."""
from __future__ import annotations

import sys
from pathlib import Path

EXIT_OK, EXIT_COMPARE_FAILED, EXIT_BAD_INPUT, EXIT_RUN_FAILED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_BROKEN_PIPE = 128 + 13  # as a shell reports SIGPIPE


def scenario_path(text: str, folder: Path) -> Path:
    """``text`` if it is a file, else the scenario ``folder/<text>.toml`` if that exists."""
    path = Path(text)
    if path.is_file():
        return path
    named = folder / f"{text}.toml"
    return named if named.is_file() else path


def progress_bar(total_ticks: int, quiet: bool):
    """(update(tick, total) or None, close()): a tqdm bar on a terminal, nothing otherwise."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(total=total_ticks, unit="step", desc="simulating", leave=False, mininterval=0.5)

    def update(tick, total):
        bar.update(tick - bar.n)
    return update, bar.close


def add_export_arguments(p, root: Path, out_help: str) -> None:
    """The arguments every scenario export command takes."""
    p.add_argument("scenario", help="a scenario file, or the name of one in --scenarios")
    p.add_argument("--variant", default=None, help="export this variant of a study")
    p.add_argument("--out", type=Path, default=None, help=out_help)
    p.add_argument("--fmus", type=Path, default=None, help="folder that {fmus} refers to")
    p.add_argument("--scenarios", type=Path, default=root / "scenarios")


def run_export(args, write, default_out: str, hint=None) -> int:
    """The body of every export command: the scenario named by ``args.scenario`` (or its
    variant ``args.variant``), the FMU folder, ``write(scenario, fmus, out) ->
    (written, skipped)``, and the report. Bad input raises (``main`` makes it exit 2)."""
    from ..core.scenario import load
    from ..errors import ScenarioError
    scenario = load(scenario_path(args.scenario, args.scenarios))
    if getattr(args, "variant", None) is not None:
        labels = [v.label for v in scenario.variants]
        if args.variant not in labels:
            raise ScenarioError(f"{scenario.source}: no variant {args.variant!r} (variants: {labels})")
        scenario = scenario.with_variant(scenario.variants[labels.index(args.variant)])
    fmus = args.fmus.resolve() if args.fmus else scenario.folder().parent / "fmus"
    written, skipped = write(scenario, fmus, args.out or Path(default_out.format(name=scenario.name)))
    print(f"wrote {written}" + (f" ({hint(written)})" if hint else ""))
    for item in skipped:
        print(f"  not exported: {item}")
    return EXIT_OK
