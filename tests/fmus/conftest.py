"""Fixtures shared by the FMU tests (a module that defines its own ``logs`` uses that one)."""
from __future__ import annotations

import pytest

from tests.fmus import host


@pytest.fixture
def logs():
    """The FMUs' log messages of this test, captured through fmpy's process-wide logger."""
    host.capture_logs()
    host.MESSAGES.clear()
    yield host.MESSAGES
    host.restore_logs()
