"""The co-simulation master: runs scenario files (data) over FMI 2.0 co-simulation FMUs.

It speaks only FMI (through fmpy) and never imports ``components``: our FMUs and a third
party's are treated exactly the same way. One folder per concept; imports point down only
(``tests/test_layers.py`` checks it):

``errors``    every exception the master raises (imports nothing).
``core``      one run of one scenario: ``model_description`` (what an FMU offers), ``units``
              (conversions), ``scenario`` (the file, validated), ``metric_kinds`` (the keys
              of ``[metrics]``), ``system`` (the scenario checked against the FMUs),
              ``instance`` (one FMU, FMI's state rules), ``algorithms`` (how time
              advances), ``batch`` (the same steps, many per call, in compiled code:
              ``native_batch.c``), ``recorder`` (the CSV, written and read back), ``simulation``
              (the Python API; it holds the coupling). Imports only ``errors``.
``analysis``  a result CSV (read by ``core.recorder.read_csv``) -> ``metrics`` (paper and
              ITTC measures), ``evaluate`` (the scenario's metrics, ``metrics.json``),
              ``plots``, ``tables``. No FMI.
``interop``   other formats and tools: ``ssp`` (SSP 1.0), ``osp`` (OSP-IS), ``container``
              (one container FMU, and running it in fmpy or ecos), ``fmucontainer`` (the same
              built by fmu-manipulation-toolbox, FMI 2.0 or 3.0), ``cross_check`` (the FMI
              cross-check layout), ``engines`` (our scenarios run in ecos, libcosim and as a
              container, and their deviations from this master); ``_xml``, ``_common``
              are the readers' shared helpers. Never imports ``analysis``.
``study``     a scenario's ``[[variants]]``: one run each, one table.
``sweep``     a sweep file's cases on Dask: ``spec`` (the file), ``plan`` (loaded and
              checked), ``runner`` (the cluster), ``table``, ``case`` / ``worker`` (one case,
              in a worker or a subprocess), ``plots``.
``cli``       ``nfad`` (argparse only; nothing imports it): ``main`` (the exit-code table),
              ``run``, ``export``, ``sweep`` command groups.
"""

__version__ = "0.1.0"
