"""Compile the FMI status shim and install it into pythonfmu-built FMUs.

Only the standard library is used, so the project's build script can import
``compile_shim`` and ``install_shim`` without extra dependencies.

Layout of a shimmed FMU (``<id>`` = CoSimulation modelIdentifier)::

    binaries/linux64/<id>.so                 <- the shim (status_shim.c)
    binaries/linux64/pythonfmu-export.so     <- pythonfmu's original binary
    binaries/linux64/guid.txt                <- the GUID the binary belongs to
    binaries/linux64/libpython.txt           <- optional, see install_shim()
    binaries/win64/<id>.dll                  <- the shim, cross-compiled (mingw-w64)
    binaries/win64/pythonfmu-export.dll      <- pythonfmu's original DLL
    binaries/win64/guid.txt
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Optional, Union

SHIM_SOURCE = Path(__file__).resolve().with_name("status_shim.c")
INNER_NAME = "pythonfmu-export.so"
PLATFORM_DIR = "binaries/linux64"
WIN_INNER_NAME = "pythonfmu-export.dll"
WIN_PLATFORM_DIR = "binaries/win64"
MINGW_CC = "x86_64-w64-mingw32-gcc"

PathLike = Union[str, "os.PathLike[str]"]


def compile_shim(out_path: PathLike, cc: Optional[str] = None) -> Path:
    """Compile ``status_shim.c`` (next to this file) into a shared library.

    Args:
        out_path: Where to write the shared object (parent dirs are created).
        cc: C compiler to use; defaults to ``$CC`` or ``gcc``.

    Returns:
        The absolute path of the compiled library.

    Raises:
        RuntimeError: if the compiler fails or prints any warning.
    """
    out = Path(out_path).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    compiler = cc or os.environ.get("CC") or "gcc"
    # -z nodelete: the shim's globals (inner handle, instance count) must survive a
    # host that dlcloses and reloads the binary between instantiations (ecos does;
    # with the globals reset its second fmi2FreeInstance segfaulted, issue 10);
    # -ffp-contract=off: the fast stepper's time checks in C must compute the doubles
    # the glue's Python computes (no fused multiply-add on a target that has one)
    cmd = [
        compiler, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-Wall", "-Wextra",
        "-fvisibility=hidden", "-Wl,-z,nodelete", "-o", str(out), str(SHIM_SOURCE),
        "-ldl", "-lpthread",
    ]
    return _run_compiler(cmd, out)


def _run_compiler(cmd: list[str], out: Path) -> Path:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or proc.stderr.strip():
        raise RuntimeError(
            f"compiling the FMI status shim failed ({' '.join(cmd)}):\n"
            f"{proc.stdout}{proc.stderr}"
        )
    return out


def compile_shim_win64(out_path: PathLike, cc: Optional[str] = None) -> Optional[Path]:
    """Cross-compile the shim for win64 with mingw-w64 (Debian: gcc-mingw-w64-x86-64).

    Returns the DLL's path, or None when no mingw-w64 compiler is installed.
    ``-static-libgcc``: the DLL needs only KERNEL32.dll and msvcrt.dll, which every
    Windows has. Raises RuntimeError if the compiler fails or warns.
    """
    compiler = cc or shutil.which(MINGW_CC)
    if compiler is None:
        return None
    out = Path(out_path).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [compiler, "-shared", "-O2", "-s", "-Wall", "-Wextra", "-static-libgcc",
           "-o", str(out), str(SHIM_SOURCE)]
    return _run_compiler(cmd, out)


def _model_identifier(model_description: bytes) -> str:
    root = ET.fromstring(model_description)
    cs = root.find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise ValueError("modelDescription.xml has no CoSimulation modelIdentifier")
    return cs.get("modelIdentifier")


def install_shim(
    fmu_path: PathLike,
    shim_so_path: PathLike,
    libpython: Optional[str] = None,
    shim_dll_path: Optional[PathLike] = None,
) -> str:
    """Install the compiled shim into a pythonfmu FMU, rewriting it in place.

    ``binaries/linux64/<id>.so`` (pythonfmu's binary) is moved to
    ``binaries/linux64/pythonfmu-export.so`` and the shim is stored as
    ``binaries/linux64/<id>.so``.  Running it again on an already shimmed FMU
    only replaces the shim (the inner library is kept).

    Args:
        fmu_path: The ``.fmu`` file to modify.
        shim_so_path: The library produced by :func:`compile_shim`.
        libpython: Optional libpython file name or path written to
            ``binaries/linux64/libpython.txt``; the shim dlopens it (globally)
            when the host process has no Python interpreter loaded.
        shim_dll_path: The win64 DLL from :func:`compile_shim_win64`; installed the
            same way into ``binaries/win64`` (pythonfmu's DLL becomes
            ``pythonfmu-export.dll``). None leaves binaries/win64 as it is.

    Returns:
        The FMU's modelIdentifier.
    """
    fmu = Path(fmu_path)
    platforms = [(PLATFORM_DIR, ".so", INNER_NAME, Path(shim_so_path).read_bytes())]
    if shim_dll_path is not None:
        platforms.append((WIN_PLATFORM_DIR, ".dll", WIN_INNER_NAME, Path(shim_dll_path).read_bytes()))
    with zipfile.ZipFile(fmu) as zin:
        infos = zin.infolist()
        names = {i.filename for i in infos}
        model_id = _model_identifier(zin.read("modelDescription.xml"))
        guid = ET.fromstring(zin.read("modelDescription.xml")).get("guid", "")
        lp_name = f"{PLATFORM_DIR}/libpython.txt"
        plan = {}  # platform dir -> (own name, inner name, already shimmed, shim bytes)
        for folder, ext, inner, data in platforms:
            own_name, inner_name = f"{folder}/{model_id}{ext}", f"{folder}/{inner}"
            already = inner_name in names
            if not already and own_name not in names:
                raise ValueError(f"{fmu} has no {own_name}")
            plan[folder] = (own_name, inner_name, already, data)
        replaced = {own for own, _, _, _ in plan.values()} | {f"{f}/guid.txt" for f in plan}

        fd, tmp = tempfile.mkstemp(suffix=".fmu", dir=str(fmu.parent))
        os.close(fd)
        try:
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
                for info in infos:
                    name = info.filename
                    if name in replaced:
                        folder = name.rsplit("/", 1)[0]
                        own_name, inner_name, already, _ = plan[folder]
                        if name == own_name and not already:  # pythonfmu's binary becomes the inner
                            new = zipfile.ZipInfo(inner_name, info.date_time)
                            new.external_attr = info.external_attr or (0o755 << 16)
                            new.compress_type = zipfile.ZIP_DEFLATED
                            zout.writestr(new, zin.read(info))
                        continue
                    if name == lp_name and libpython is not None:
                        continue
                    zout.writestr(info, zin.read(info))
                for folder, (own_name, _, _, data) in plan.items():
                    shim_info = zipfile.ZipInfo(own_name, (2024, 1, 1, 0, 0, 0))
                    shim_info.external_attr = 0o755 << 16
                    shim_info.compress_type = zipfile.ZIP_DEFLATED
                    zout.writestr(shim_info, data)
                    # the GUID this binary belongs to: the shim refuses an instantiation with another
                    guid_info = zipfile.ZipInfo(f"{folder}/guid.txt", (2024, 1, 1, 0, 0, 0))
                    guid_info.external_attr = 0o644 << 16
                    zout.writestr(guid_info, guid + "\n")
                if libpython is not None:
                    lp_info = zipfile.ZipInfo(lp_name, (2024, 1, 1, 0, 0, 0))
                    lp_info.external_attr = 0o644 << 16
                    zout.writestr(lp_info, libpython + "\n")
            shutil.copymode(fmu, tmp)
            os.replace(tmp, fmu)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    return model_id
