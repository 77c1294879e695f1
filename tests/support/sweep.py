"""Writing sweep files for the tests (``{BASE}`` is the course_change scenario)."""
from __future__ import annotations

from pathlib import Path

import pytest

from cosim import sweep

from . import REPO

BASE = REPO / "scenarios" / "course_change.toml"


def write_sweep(folder: Path, text: str, name: str = "t.toml") -> Path:
    path = folder / name
    path.write_text(text.replace("{BASE}", str(BASE)))
    return path


GOOD = """
name = "t"
base = "{BASE}"
stop_time = 60.0
[axes]
%s
"""


def load(tmp_path, axes: str, fmus=None, extra: str = ""):
    """The sweep GOOD with these axes (and extra keys first), loaded (and checked against fmus)."""
    s = sweep.load(write_sweep(tmp_path, extra + GOOD % axes))
    if fmus is not None:
        s.check(fmus)
    return s


def problem(tmp_path, axes: str, fmus=None, extra: str = "") -> str:
    """The SweepError that load() raises; it must name the file."""
    with pytest.raises(sweep.SweepError) as error:
        load(tmp_path, axes, fmus, extra)
    text = str(error.value)
    assert str(tmp_path / "t.toml") in text, text  # names the file
    return text
