"""Unpacking untrusted zip archives (FMUs, SSP archives) with limits checked before anything
is written: a zip bomb is refused by its central directory, naming the entry.

Limits (docs/master.md "Untrusted archives"), each raised by an environment variable:

* the declared uncompressed size of all entries: ``MAX_UNPACKED`` = 1 GiB
  (``NFAD_MAX_UNPACKED``, bytes, or with a suffix k, M, G: ``NFAD_MAX_UNPACKED=4G``;
  ``nfad --max-unpacked 4G`` sets it);
* the compression ratio of an entry larger than 1 MiB unpacked: ``MAX_RATIO`` = 200
  (``NFAD_MAX_RATIO``). The project's FMUs measure at most 4.1 (their largest entry,
  the 0.9 MB pythonfmu-export.so, 3.2); a deflate bomb reaches about 1000;
* the number of entries: ``MAX_ENTRIES`` = 100000 (``NFAD_MAX_ENTRIES``).

The declared sizes can be trusted for the extraction: Python's zipfile stops reading an
entry at its declared size and checks its CRC, so an entry cannot unpack to more than it
declares.
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path

from ..errors import ScenarioError

MAX_UNPACKED = 1 << 30
MAX_RATIO = 200.0
RATIO_FROM = 1 << 20  # smaller entries may compress well (a table of zeros) and cannot hurt
MAX_ENTRIES = 100_000
_SUFFIX = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def _limit(variable: str, default: float, size: bool = False) -> float:
    text = os.environ.get(variable, "").strip()
    if not text:
        return default
    factor = 1
    if size and text[-1].lower() in _SUFFIX:
        text, factor = text[:-1], _SUFFIX[text[-1].lower()]
    try:
        value = float(text) * factor
    except ValueError:
        raise ScenarioError(f"${variable} = {os.environ[variable]!r}: expected a number"
                            + (" (bytes, or with k, M, G)" if size else "")) from None
    if not value > 0:
        raise ScenarioError(f"${variable} = {os.environ[variable]!r}: must be positive")
    return value


def _size(n: float) -> str:
    for unit, factor in (("GiB", 1 << 30), ("MiB", 1 << 20), ("kiB", 1 << 10)):
        if n >= factor:
            return f"{n / factor:.3g} {unit}"
    return f"{int(n)} bytes"


def check(archive: zipfile.ZipFile, where: str) -> None:
    """Refuse an archive whose entries would be written outside the folder, or whose declared
    sizes exceed the limits above (ScenarioError naming ``where`` and the entry)."""
    entries = archive.infolist()
    max_entries = _limit("NFAD_MAX_ENTRIES", MAX_ENTRIES)
    if len(entries) > max_entries:
        raise ScenarioError(f"{where}: {len(entries)} entries, more than the limit of {int(max_entries)} "
                            f"(raise it with NFAD_MAX_ENTRIES if the archive is trusted)")
    unsafe = [e.filename for e in entries if e.filename.startswith(("/", "\\"))
              or ".." in e.filename.replace("\\", "/").split("/") or (len(e.filename) > 1 and e.filename[1] == ":")]
    if unsafe:
        raise ScenarioError(f"{where}: unsafe entries that would be written outside the extraction folder: "
                            f"{', '.join(unsafe[:5])}")
    max_ratio = _limit("NFAD_MAX_RATIO", MAX_RATIO)
    for e in entries:
        ratio = e.file_size / max(e.compress_size, 1)
        if e.file_size > RATIO_FROM and ratio > max_ratio:
            raise ScenarioError(f"{where}: entry {e.filename!r} declares {_size(e.file_size)} unpacked from "
                                f"{_size(e.compress_size)} (compression ratio {ratio:.0f}, limit {max_ratio:g}): "
                                f"refused as a possible zip bomb, nothing was unpacked (raise the limit with "
                                f"NFAD_MAX_RATIO if the archive is trusted)")
    total, max_total = sum(e.file_size for e in entries), _limit("NFAD_MAX_UNPACKED", MAX_UNPACKED, size=True)
    if total > max_total:
        largest = max(entries, key=lambda e: e.file_size)
        raise ScenarioError(f"{where}: declares {_size(total)} unpacked, more than the limit of {_size(max_total)} "
                            f"(largest entry {largest.filename!r}, {_size(largest.file_size)}): refused, nothing "
                            f"was unpacked (raise the limit with NFAD_MAX_UNPACKED or nfad --max-unpacked if the "
                            f"archive is trusted)")


def extract(path, folder, where: str = "") -> Path:
    """Unpack the zip archive ``path`` into ``folder`` after :func:`check`; the folder."""
    folder = Path(folder)
    try:
        with zipfile.ZipFile(path) as archive:
            check(archive, where or str(path))
            folder.mkdir(parents=True, exist_ok=True)
            archive.extractall(folder)
    except zipfile.BadZipFile as error:
        raise ScenarioError(f"{where or path}: not a zip archive: {error}") from None
    return folder
