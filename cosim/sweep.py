"""Sweeps: many cases of one scenario, one process per case, on Dask.

A sweep file (TOML) names a base scenario and axes; the cases are their cartesian
product. Layout (``docs/sweeps.md`` has the whole story)::

    name = "sea_state_steering"
    description = "J and heading RMS across sea states, 6 s and 8 s steering"
    base = "../sea_states.toml"   # a scenario file (relative to this file) or a scenario name
    # variant = "sea state 4"     # optional: start from one of the base's [[variants]]
    stop_time = 300.0             # optional: overrides the base's stop time (s)
    # steering_step = 8.0         # optional: overrides the base's steering step (s)
    # case_timeout = 600.0        # optional: wall-time limit of one case (s): then it fails
    # final_values = ["autopilot.energy_J"]   # logged columns whose last value goes to the table

    [parameters]                  # optional: set in every case ("component.variable" = value)
    "disturbances.wave_direction" = { value = 20, unit = "deg" }

    [axes]                        # at least one; the cases are the cartesian product
    steering_step = [6.0, 8.0]                             # the scenario's [steering] step
    "disturbances.sea_state" = [0, 2, 4, 6, 8]             # any parameter or input of any component
    "ship.rudder_limit" = { values = [25, 35], unit = "deg" }
    "autopilot.kp" = { start = 0.8, stop = 1.2, step = 0.2 }  # inclusive range
    "disturbances.seed" = { monte_carlo = 8, seed = 1 }    # 8 distinct seeds drawn from seed 1
    # variant = ["6 s", "8 s"]                             # the base's variants

    [[plots]]                     # optional (default: the headline metrics against the longest axis)
    metric = "J_deg2"
    x = "disturbances.sea_state"
    lines = "steering_step"

Everything is checked before any case runs: the file's keys and values (errors name the
file and the key), the base scenario with the sweep's overrides against the FMUs, and
every axis value against the variable it sets (unknown components and variables come
with close matches).

Running (``nfad sweep`` or :func:`run`): a ``distributed.LocalCluster`` of N worker
processes with one thread each (default), or the Dask scheduler at an address. Each
case writes its own CSV, metadata, metrics and ``<case>.row.json`` in ``out/<case>/``;
the rows are gathered into ``out/<name>.table.csv`` (or ``.parquet``), with plots and
``out/<name>.sweep.json`` (what ran, where, how long). A failed case is a row with
status "failed" and its error; the others go on. Ctrl-C stops the running cases at their
next step (status "interrupted"), closes the cluster and writes the table of what
finished.
"""
from __future__ import annotations

import sys
from pathlib import Path

# the API lives in cosim.sweep_core (pydantic, dask, ...): imported on first use, so that
# `nfad --help` (which imports this module for its subcommand) stays fast
_CORE_NAMES = ("SweepError", "SweepFile", "PlotSpec", "Axis", "Case", "Sweep", "SweepResult", "Cluster",
               "load", "from_dict", "run", "parse_axis", "monte_carlo_seeds", "write_table", "read_table",
               "table_columns", "default_workers", "SPECIAL_AXES", "RESOURCE", "STOP_FILE", "MAX_CASES",
               "DEFAULT_FINALS", "DEFAULT_PLOT_METRICS")
TABLE_FORMATS = ("csv", "parquet")
ISOLATIONS = ("worker", "subprocess")


def __getattr__(name):
    if name in _CORE_NAMES:
        from . import sweep_core
        return getattr(sweep_core, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
