"""What runs inside the FMUs: pure models (``models``), the shared FMI glue (``fmi``)
and one thin pythonfmu slave per FMU.

Inside this package every import is relative, so that ``build_fmus.py`` can bundle
it into each FMU under a unique, content-hashed name (see docs/fmus.md).
"""
