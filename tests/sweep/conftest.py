"""Fixtures of the sweep tests: the FMU folder (the session build) and one local Dask
cluster (2 worker processes) shared by the tests of a module."""
from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios" / "course_change.toml"


@pytest.fixture(scope="session")
def fmus(built_fmus) -> Path:
    return built_fmus["ShipPlant"].parent


@pytest.fixture(scope="module")
def cluster():
    from cosim import sweep
    with sweep.Cluster(workers=2) as c:
        yield c


def write_sweep(folder: Path, text: str, name: str = "t.toml") -> Path:
    path = folder / name
    path.write_text(text.replace("{BASE}", str(BASE)))
    return path
