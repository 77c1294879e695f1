"""The co-simulation master: runs scenario files (data) over FMI 2.0 co-simulation FMUs.

It speaks only FMI (through fmpy) and never imports ``components``: our FMUs and a
third party's are treated exactly the same way. Modules, one job each:
``model_description`` (what an FMU offers), ``units`` (conversions), ``scenario``
(loading and validating scenario files), ``system`` (components and checked
connections), ``instance`` (one running FMU), ``algorithms`` (how time advances),
``recorder`` (what is logged), ``simulation`` (the Python API), ``metrics``, ``plots``,
``cli``.
"""

__version__ = "0.1.0"
