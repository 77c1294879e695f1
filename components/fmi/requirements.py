"""Checks, before anything else is imported, that the Python environment that loads
an FMU has the packages the FMU needs (listed in its resources/requirements.txt).

pythonfmu FMUs run in the host's Python interpreter: a missing package would
otherwise surface as a bare ImportError deep inside the model. Standard library only.
"""
import importlib.util
from pathlib import Path

# distribution name -> importable module
MODULE_OF = {"scikit-fuzzy": "skfuzzy", "pythonfmu": "pythonfmu"}


def requirements_file(script_file) -> Path:
    return Path(script_file).resolve().parent / "requirements.txt"


def missing(script_file) -> list[str]:
    path = requirements_file(script_file)
    if not path.is_file():
        return []
    lacking = []
    for line in path.read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        name = line
        for sep in ("==", ">=", "<=", "~=", ">", "<", "!=", "[", ";", " "):
            name = name.split(sep)[0]
        module = MODULE_OF.get(name.lower(), name.replace("-", "_").lower())
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            lacking.append(line)
    return lacking


def check(script_file, fmu_name: str) -> None:
    lacking = missing(script_file)
    if lacking:
        path = requirements_file(script_file)
        raise ImportError(
            f"{fmu_name}.fmu needs Python packages that the Python environment loading it lacks: "
            f"{', '.join(lacking)}. pythonfmu FMUs run in the host's Python; install them there with: "
            f"pip install -r {path}")
