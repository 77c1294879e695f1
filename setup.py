"""The one compiled part of the master: cosim/core/native_batch.c (see cosim/core/batch.py).

Optional: without a C compiler the build leaves it out and every run takes the Python
path (same results, slower). No fused multiply-add, so that its arithmetic is Python's
to the bit: -ffp-contract=off for gcc and clang; MSVC does not contract by default
(/fp:precise)."""
import sys

from setuptools import Extension, setup

flags = [] if sys.platform == "win32" else ["-ffp-contract=off", "-O2"]
setup(ext_modules=[Extension("cosim.core.native_batch", ["cosim/core/native_batch.c"], optional=True,
                             extra_compile_args=flags)])
