"""python -m fmicheck [--random N] [--seed S] [--json FILE] FMU... : the call-sequence
checks of each FMU; exit 1 if a rule required by the standard fails."""
import argparse
import json
import sys

from . import sequences


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmicheck", description=__doc__)
    parser.add_argument("fmus", nargs="+")
    parser.add_argument("--random", type=int, default=10, help="random-walk sequences per FMU")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--length", type=int, default=25)
    parser.add_argument("--recipe", action="append", default=[], metavar="STATE:NAME=VALUE,...",
                        help="start values that bring the FMU into stepFailed / error")
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    recipes = {}
    for text in args.recipe:
        state, _, pairs = text.partition(":")
        recipes[state] = dict(p.split("=", 1) for p in pairs.split(",") if p)
    failed, out = False, {}
    for fmu in args.fmus:
        parts = dict(legal=sequences.check_legal(fmu), forbidden=sequences.check_forbidden(fmu, recipes),
                     random=sequences.check_random(fmu, args.random, args.seed, args.length))
        out[fmu] = {k: r.summary() for k, r in parts.items()}
        for kind, report in parts.items():
            print(f"{fmu} [{kind}]: {json.dumps(report.summary())}")
            for v in report.failures():
                print(f"  {v.sequence} #{v.index}: {v.action} in {v.state} -> {v.status}: {v.finding} "
                      f"({v.strength}; {v.section}) {v.messages[:1]}")
            failed |= bool(report.failures(required_only=True))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
