"""The win64 shim: cross-compiled with Debian's mingw-w64 into every FMU's binaries/win64
beside pythonfmu's own DLL (a PE check), and run under Debian's wine against a stand-in
of pythonfmu's DLL (tests/chost/win64/standin_inner.c): no Windows CPython can be had
here (fmi-pitfalls item 29), so the real pythonfmu-export.dll, which imports
python3.dll, is never run. docs/fmus.md says what was and was not tested."""
from __future__ import annotations

import re
import shutil
import subprocess
import urllib.parse
import zipfile
from pathlib import Path

import pytest

from fmi_shim.install import MINGW_CC, compile_shim_win64

HERE = Path(__file__).resolve().parent
WINE = next((p for p in ("/usr/lib/wine/wine64", shutil.which("wine64") or "", shutil.which("wine") or "")
             if p and Path(p).exists()), None)
FMI2_FUNCTIONS = 34


def objdump(path: Path) -> str:
    return subprocess.run([MINGW_CC.replace("gcc", "objdump"), "-p", str(path)],
                          capture_output=True, text=True, check=True).stdout


@pytest.mark.parametrize("name", ["ShipPlant", "Disturbances", "NfadAutopilot"])
def test_every_fmu_carries_the_win64_shim_beside_pythonfmus_dll(built_fmus, tmp_path, name):
    if shutil.which(MINGW_CC) is None:
        pytest.fail(f"{MINGW_CC} is needed (tools/setup.sh installs gcc-mingw-w64-x86-64)")
    with zipfile.ZipFile(built_fmus[name]) as z:
        z.extractall(tmp_path, [n for n in z.namelist() if n.startswith("binaries/win64/")])
        guid = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    folder = tmp_path / "binaries" / "win64"
    shim, inner = folder / f"{name}.dll", folder / "pythonfmu-export.dll"
    assert (folder / "guid.txt").read_text().strip() == guid
    dump = objdump(shim)
    assert "file format pei-x86-64" in dump
    exports = set(re.findall(r"\]\s+(fmi2\w+)", dump))
    assert len(exports) == FMI2_FUNCTIONS
    assert set(re.findall(r"DLL Name: (\S+)", dump)) == {"KERNEL32.dll", "msvcrt.dll"}
    inner_dump = objdump(inner)  # pythonfmu's own, untouched: it needs python3.dll
    assert "python3.dll" in re.findall(r"DLL Name: (\S+)", inner_dump)


@pytest.fixture(scope="module")
def wine_fmu(tmp_path_factory):
    """An FMU folder under "Ålesund" with the win64 shim and the stand-in inner DLL."""
    if shutil.which(MINGW_CC) is None:
        pytest.fail(f"{MINGW_CC} is needed (tools/setup.sh installs gcc-mingw-w64-x86-64)")
    root = tmp_path_factory.mktemp("win64")
    folder = root / "Ålesund" / "Standin"
    (folder / "resources").mkdir(parents=True)
    binaries = folder / "binaries" / "win64"
    compile_shim_win64(binaries / "Standin.dll")
    for source, out, flags in [("standin_inner.c", binaries / "pythonfmu-export.dll", ["-shared"]),
                               ("win_host.c", root / "win_host.exe", [])]:
        subprocess.run([MINGW_CC, *flags, "-O2", "-Wall", "-Wextra", "-Wno-unused-parameter",
                        "-static-libgcc", "-o", str(out), str(HERE / "win64" / source)],
                       check=True, capture_output=True, text=True)
    (binaries / "guid.txt").write_text("{standin-guid}\n")
    return root, folder


def test_the_win64_shim_runs_under_wine_against_a_stand_in_of_pythonfmu(wine_fmu, tmp_path):
    if WINE is None:
        pytest.fail("wine is needed (tools/setup.sh installs Debian's wine64)")
    root, folder = wine_fmu
    # LANG: wine maps the UTF-8 argv (the folder "Ålesund") to the ANSI code page by the locale
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "WINEPREFIX": str(tmp_path / "prefix"), "LANG": "C.UTF-8",
           "WINEDEBUG": "-all"}
    windows_folder = "Z:" + str(folder).replace("/", "\\")
    uri = "file:///Z:" + urllib.parse.quote(str(folder / "resources"))
    try:
        run = subprocess.run([WINE, str(root / "win_host.exe"), windows_folder, "Standin",
                              "{standin-guid}", uri], capture_output=True, text=True, timeout=600, env=env)
    finally:  # the wineserver this test started, by its prefix
        subprocess.run([str(Path(WINE).with_name("wineserver")), "-k"], env=env, capture_output=True)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    lines = run.stdout.splitlines()
    rounds = "\n".join(lines).split("round ")[1:]
    assert len(rounds) == 2 and lines[-1] == "done"  # FreeLibrary and LoadLibrary again
    for text in rounds:
        out = dict(line.split(" ", 1) for line in text.splitlines()[1:] if " " in line and not line.startswith("log"))
        assert out["null_uri"] == "null" and out["instance"] == "yes"
        assert out["resources"] == f"Z:{folder}/resources"  # file:///Z:/...%C3%85lesund... decoded
        assert out["set_nan"] == "3"  # a logged error becomes fmi2Error
        assert out["step"] == "0" and out["x"] == "1"
        assert out["live_states_after_1000_gets"] == "1" and out["live_states_after_free"] == "0"
        assert out["pointer_after_free"] == "NULL"
        assert out["deserialize_garbage"] == "3" and out["deserialize_valid"] == "0"
        assert out["step_fatal"] == "4"
        assert out["after_fatal_get"] == out["after_fatal_step"] == out["after_fatal_terminate"] == "3"
        assert out["calls_into_inner_after_fatal"] == "0"
    # messages are literal text: '%%' unescaped once, '%s' never formatted
    assert "log [w] 3 refused x = nan (100% sure, %s stays text)" in lines
    assert "log [w] 4 Fatal py exception encountered: %s %s %s" in lines
