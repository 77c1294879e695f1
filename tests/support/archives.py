"""Zip bombs for the untrusted-archive tests, built in the test and small on disk."""
import shutil
import zipfile

BOMB_MB = 64  # unpacked; deflated to about 64 kB


def with_bomb(src, dst, entry="resources/bomb.bin"):
    """``src`` (a zip archive, or None for a new one) copied to ``dst`` with one entry of
    BOMB_MB MiB of zeros added; ``dst``."""
    if src is not None:
        shutil.copy(src, dst)
    with zipfile.ZipFile(dst, "a", zipfile.ZIP_DEFLATED, compresslevel=9) as z:
        info = zipfile.ZipInfo(entry)
        info.compress_type = zipfile.ZIP_DEFLATED  # a ZipInfo is stored uncompressed by default
        with z.open(info, "w", force_zip64=True) as f:
            block = bytes(1 << 20)
            for _ in range(BOMB_MB):
                f.write(block)
    return dst
