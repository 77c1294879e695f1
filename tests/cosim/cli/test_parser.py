"""The ``nfad`` parser: it is built without importing the library's heavy dependencies, and
the choices it repeats are the library's."""
from __future__ import annotations

import subprocess
import sys

from cosim.cli import export as export_commands
from cosim.cli import sweep as sweep_commands
from cosim.interop import container
from cosim.sweep import runner
from tests.support import REPO


def test_the_choices_the_parser_repeats_are_the_librarys():
    assert export_commands.EXCHANGES == container.EXCHANGES
    assert sweep_commands.TABLE_FORMATS == runner.TABLE_FORMATS
    assert sweep_commands.ISOLATIONS == runner.ISOLATIONS


def test_building_the_parser_imports_neither_pydantic_nor_fmpy_nor_dask():
    code = ("import sys; from cosim.cli.main import parser; parser().parse_args(['list']); "
            "print(sorted(m for m in ('pydantic', 'fmpy', 'dask', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_python_dash_m_cosim_cli_is_nfad():
    out = subprocess.run([sys.executable, "-m", "cosim.cli", "--help"], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("usage: nfad")
    for command in ("run", "list", "inspect", "compare", "export-ssp", "export-osp", "export-container",
                    "export-cross-check", "sweep"):
        assert command in out.stdout
