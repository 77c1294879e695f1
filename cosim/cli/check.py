"""``nfad check FMU...``: test how any FMI 2.0 co-simulation FMU behaves before it is swapped
into a scenario (``fmicheck``: static, call-sequence and behaviour checks, each in a child
process). Exit 0 when nothing required by the standard fails, 1 when something does (with
--strict also a behaviour failure: step dependence, determinism, non-finite outputs); an FMU
that cannot be loaded at all raises ``FmuError`` (exit 2) after every other FMU is checked."""
from __future__ import annotations

from pathlib import Path

from .common import EXIT_COMPARE_FAILED, EXIT_OK


def add_parsers(sub, root: Path) -> None:
    p = sub.add_parser("check", help="check how FMI 2.0 co-simulation FMUs behave (static, call sequences, "
                                     "behaviour); a table, JSON and an HTML page")
    p.add_argument("fmus", nargs="+", type=Path, metavar="FMU")
    p.add_argument("--json", type=Path, default=None, help="write the report as JSON to this file")
    p.add_argument("--html", type=Path, default=None, help="write the report as index.html into this folder")
    p.add_argument("--quick", action="store_true",
                   help="static checks, the legal call sequences and the behaviour checks but the dependencies, "
                        "at two communication steps (no forbidden-call probes, resource-location forms or "
                        "random walk): a few seconds per FMU")
    p.add_argument("--recipe", action="append", default=[], metavar="STATE:NAME=VALUE,...",
                   help="start values that make the FMU's first doStep fail, so that the forbidden calls of "
                        "stepFailed (fmi2Discard) or error (fmi2Error) are probed too, e.g. "
                        "stepFailed:fault_time=0,fault_kind=discard")
    p.add_argument("--strict", action="store_true",
                   help="count failures of expected behaviour (results that depend on the communication step, "
                        "runs that are not bit-identical, non-finite outputs) as failures too: exit 1")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds one check may take before it is a hang")
    p.set_defaults(func=cmd_check)


def parse_recipes(texts) -> dict:
    from fmicheck import rules

    from ..errors import ScenarioError
    recipes = {}
    for text in texts:
        state, sep, pairs = text.partition(":")
        if not sep or state not in (rules.STEP_FAILED, rules.ERROR):
            raise ScenarioError(f"--recipe {text!r}: write {rules.STEP_FAILED}:NAME=VALUE,... or "
                                f"{rules.ERROR}:NAME=VALUE,...")
        bad = [p for p in pairs.split(",") if p and "=" not in p]
        if bad:
            raise ScenarioError(f"--recipe {text!r}: {bad[0]!r} is not NAME=VALUE")
        recipes[state] = dict(p.split("=", 1) for p in pairs.split(",") if p)
    return recipes


def cmd_check(args) -> int:
    from fmicheck.check import check_fmu
    from fmicheck.report import table, to_html, to_json

    from ..errors import FmuError
    recipes = parse_recipes(args.recipe)
    missing = [str(p) for p in args.fmus if not p.is_file()]
    if missing:
        raise FmuError([f"{m}: no such FMU file" for m in missing])
    reports = []
    for path in args.fmus:
        report = check_fmu(path, quick=args.quick, recipes=recipes, timeout=args.timeout, strict=args.strict)
        reports.append(report)
        print(table(report), flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(to_json(reports))
        print(f"wrote {args.json}")
    if args.html:
        args.html.mkdir(parents=True, exist_ok=True)
        (args.html / "index.html").write_text(to_html(reports), encoding="utf-8")
        print(f"wrote {args.html / 'index.html'}")
    unloadable = [r for r in reports if r.load_error is not None]
    if unloadable:
        raise FmuError([r.load_error for r in unloadable])
    return EXIT_COMPARE_FAILED if any(r.exit_code for r in reports) else EXIT_OK
