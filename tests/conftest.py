"""Shared fixtures: the repository on sys.path, and the project's FMUs built once."""
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """Build every FMU with build_fmus.py into a fresh folder; {name: path}."""
    import build_fmus

    out = tmp_path_factory.mktemp("fmus")
    assert build_fmus.main(["--out", str(out)]) == 0, "build_fmus.py failed (see its output)"
    return {spec.name: out / f"{spec.name}.fmu" for spec in build_fmus.FMUS}
