"""Compile the FMI status shim and install it into pythonfmu-built FMUs.

Only the standard library is used, so the project's build script can import
``compile_shim`` and ``install_shim`` without extra dependencies.

Layout of a shimmed FMU (``<id>`` = CoSimulation modelIdentifier)::

    binaries/linux64/<id>.so                 <- the shim (status_shim.c)
    binaries/linux64/pythonfmu-export.so     <- pythonfmu's original binary
    binaries/linux64/libpython.txt           <- optional, see install_shim()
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
    cmd = [
        compiler, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra",
        "-fvisibility=hidden", "-o", str(out), str(SHIM_SOURCE),
        "-ldl", "-lpthread",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or proc.stderr.strip():
        raise RuntimeError(
            f"compiling the FMI status shim failed ({' '.join(cmd)}):\n"
            f"{proc.stdout}{proc.stderr}"
        )
    return out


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

    Returns:
        The FMU's modelIdentifier.
    """
    fmu = Path(fmu_path)
    shim_bytes = Path(shim_so_path).read_bytes()
    with zipfile.ZipFile(fmu) as zin:
        infos = zin.infolist()
        names = {i.filename for i in infos}
        model_id = _model_identifier(zin.read("modelDescription.xml"))
        own_name = f"{PLATFORM_DIR}/{model_id}.so"
        inner_name = f"{PLATFORM_DIR}/{INNER_NAME}"
        lp_name = f"{PLATFORM_DIR}/libpython.txt"
        guid_name = f"{PLATFORM_DIR}/guid.txt"
        guid = ET.fromstring(zin.read("modelDescription.xml")).get("guid", "")
        already = inner_name in names
        if not already and own_name not in names:
            raise ValueError(f"{fmu} has no {own_name}")

        fd, tmp = tempfile.mkstemp(suffix=".fmu", dir=str(fmu.parent))
        os.close(fd)
        try:
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
                for info in infos:
                    name = info.filename
                    if name == own_name:
                        if not already:  # pythonfmu's binary becomes the inner
                            data = zin.read(info)
                            new = zipfile.ZipInfo(inner_name, info.date_time)
                            new.external_attr = info.external_attr or (0o755 << 16)
                            new.compress_type = zipfile.ZIP_DEFLATED
                            zout.writestr(new, data)
                        continue
                    if name == lp_name and libpython is not None:
                        continue
                    if name == guid_name:
                        continue
                    zout.writestr(info, zin.read(info))
                shim_info = zipfile.ZipInfo(own_name, (2024, 1, 1, 0, 0, 0))
                shim_info.external_attr = 0o755 << 16
                shim_info.compress_type = zipfile.ZIP_DEFLATED
                zout.writestr(shim_info, shim_bytes)
                # the GUID this binary belongs to: the shim refuses an instantiation with another
                guid_info = zipfile.ZipInfo(guid_name, (2024, 1, 1, 0, 0, 0))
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
