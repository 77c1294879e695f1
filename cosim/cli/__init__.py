"""``nfad``: the command line (argparse only). Library modules never import this package.

Exit codes: 0 success; 1 a comparison failed; 2 bad input (scenario, FMU, arguments);
3 the run stopped on an FMU error (partial results are written); 130 interrupted;
141 the output pipe was closed (e.g. `nfad list | head`). ``main.EXIT_FOR`` is the one
table from exception to exit code.
"""
from .common import EXIT_BAD_INPUT, EXIT_COMPARE_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN_FAILED
from .main import main, parser

__all__ = ["main", "parser", "EXIT_OK", "EXIT_COMPARE_FAILED", "EXIT_BAD_INPUT", "EXIT_RUN_FAILED",
           "EXIT_INTERRUPTED"]
