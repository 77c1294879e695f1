"""The ``nfad`` parser and ``main``: the only place that turns exceptions into exit codes."""
from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from ..errors import ScenarioError, SimulationError
from . import check, export, run, sweep
from .common import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, EXIT_RUN_FAILED, FMU_HINT

COMMAND_GROUPS = (run, export, sweep, check)  # each has add_parsers(sub, root)


def parser() -> argparse.ArgumentParser:
    root = Path.cwd()
    p = argparse.ArgumentParser(prog="nfad", description=(
        "Run course-keeping scenarios (TOML files) over FMI 2.0 co-simulation FMUs. "
        "A scenario names its FMUs, parameters, connections, events and what to log; any FMU "
        "can be replaced by another through the scenario file alone."),
        epilog="exit codes: 0 ok, 1 comparison failed, 2 bad input, 3 run stopped on an FMU error "
               "(partial results written), 130 interrupted")
    p.add_argument("-v", "--verbose", action="store_true", help="show FMU log messages of every level")
    p.add_argument("--max-unpacked", metavar="SIZE", default=None,
                   help="the largest declared unpacked size of an FMU or SSP archive (bytes, or with k, M, G; "
                        "default 1G, or $NFAD_MAX_UNPACKED): a larger one is refused before it is unpacked")
    sub = p.add_subparsers(dest="command", required=True)
    for group in COMMAND_GROUPS:
        group.add_parsers(sub, root)
    return p


# exception -> exit code, first match wins (BrokenPipeError and KeyboardInterrupt come first)
EXIT_FOR = ((ScenarioError, EXIT_BAD_INPUT), (OSError, EXIT_BAD_INPUT), (SimulationError, EXIT_RUN_FAILED))


def _message(error: BaseException) -> str:
    if isinstance(error, OSError) and error.strerror:  # e.g. an --out that cannot be created
        return f"{error.filename or ''}: {error.strerror}"
    text = str(error)
    if "no such FMU file" in text:  # the model_description.read wording
        text += f"\n  ({FMU_HINT})"
    return text


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(message)s")
    if args.max_unpacked is not None:  # read by cosim.core.archive (also in sweep worker processes)
        os.environ["NFAD_MAX_UNPACKED"] = args.max_unpacked
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. `nfad list | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:
        for kind, code in EXIT_FOR:
            if isinstance(error, kind):
                print(f"error: {_message(error)}", file=sys.stderr)
                return code
        raise


if __name__ == "__main__":
    sys.exit(main())
