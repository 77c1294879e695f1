"""Shared fixtures: the repository on sys.path, the project's FMUs built once (and their folder),
the third-party C FMUs, a Dask cluster, and a spy on the FMI calls that reach an FMU."""
import shutil
import sys
from pathlib import Path

import pytest

if str(Path(__file__).resolve().parents[1]) not in sys.path:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmpy.fmi2 import FMU2Slave


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """Build every FMU with build_fmus.py into a fresh folder; {name: path}."""
    import build_fmus

    out = tmp_path_factory.mktemp("fmus")
    assert build_fmus.main(["--out", str(out)]) == 0, "build_fmus.py failed (see its output)"
    return {spec.name: out / f"{spec.name}.fmu" for spec in build_fmus.FMUS}


@pytest.fixture(scope="session")
def fmus_dir(built_fmus) -> Path:
    """The folder of the session's FMUs."""
    folder = Path(built_fmus["ShipPlant"]).parent
    assert all(Path(p).parent == folder for p in built_fmus.values())
    return folder


@pytest.fixture(scope="session")
def fmus(built_fmus) -> Path:
    """The folder of the session's FMUs (build_fmus.py also put the third-party C FMUs
    in its thirdparty/ subfolder)."""
    folder = built_fmus["ShipPlant"].parent
    assert (folder / "thirdparty" / "LinearNomotoShip.fmu").exists()
    return folder


@pytest.fixture(scope="session")
def c_fmus(tmp_path_factory) -> dict:
    """{"LinearNomotoShip": path, "PlainPidAutopilot": path}, built with gcc."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc is needed to build the third-party C FMUs")
    from tests.thirdparty.build import SOURCES, build_c_fmu
    out = tmp_path_factory.mktemp("c_fmus")
    return {p.stem: p for p in (build_c_fmu(src, out) for src in SOURCES)}


@pytest.fixture(scope="module")
def cluster():
    """One local Dask cluster (2 worker processes) shared by the tests of a module."""
    from cosim import sweep
    with sweep.Cluster(workers=2) as c:
        yield c


# ------------------------------------------------------------------ FMI calls reaching the FMUs
CALLS = ["setupExperiment", "enterInitializationMode", "exitInitializationMode", "doStep", "setReal",
         "setInteger", "setBoolean", "setString", "getReal", "getInteger", "getBoolean", "getString",
         "terminate", "freeInstance"]


class _Spy:
    """A C function of an FMU, called through and logged (the master calls the C
    functions directly with preallocated arrays, not only through fmpy's methods)."""

    def __init__(self, function, name: str, instance: str, log: list):
        self.function, self.name, self.instance, self.log = function, name, instance, log
        self.argnames = getattr(function, "argnames", None)
        self.argtypes, self.restype = function.argtypes, function.restype

    def __call__(self, *args):
        self.log.append((self.instance, self.name))
        return self.function(*args)


@pytest.fixture
def fmi_calls(monkeypatch):
    """Every call of the FMI functions in CALLS that reaches an FMU: [(instance name, method)]."""
    log = []
    original = FMU2Slave._loadFunctions

    def load_and_spy(self):
        original(self)
        for c_name, function in list(self._functions.items()):
            name = c_name[4].lower() + c_name[5:]  # fmi2SetReal -> setReal
            if name in CALLS:
                self._functions[c_name] = _Spy(function, name, self.instanceName, log)
    monkeypatch.setattr(FMU2Slave, "_loadFunctions", load_and_spy)
    return log
