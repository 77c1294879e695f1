"""Plain helpers shared by the tests (the fixtures are in tests/conftest.py)."""
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
