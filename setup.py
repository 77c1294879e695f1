"""The one compiled part of the master: cosim/core/native_batch.c (see cosim/core/batch.py).

Optional: without a C compiler the build leaves it out and every run takes the Python
path (same results, slower). -ffp-contract=off: no fused multiply-add, so that its
arithmetic is Python's to the bit."""
from setuptools import Extension, setup

setup(ext_modules=[Extension("cosim.core.native_batch", ["cosim/core/native_batch.c"], optional=True,
                             extra_compile_args=["-ffp-contract=off", "-O2"])])
