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
processes with one thread each (default), or the Dask scheduler at an address. With
more cases than workers, each worker first loads the sweep's FMUs once (a warm-up), so
that its first case costs what its later ones cost. Each case writes its own CSV,
metadata, metrics and ``<case>.row.json`` in ``out/<case>/``;
the rows are gathered into ``out/<name>.table.csv`` (or ``.parquet``), with plots and
``out/<name>.sweep.json`` (what ran, where, how long). A failed case is a row with
status "failed" and its error; the others go on. Ctrl-C stops the running cases at their
next step (status "interrupted"), closes the cluster and writes the table of what
finished.
"""
from ..errors import SweepError
from .plan import Sweep, from_dict, load
from .runner import ISOLATIONS, RESOURCE, STOP_FILE, TABLE_FORMATS, Cluster, SweepResult, default_workers, run
from .spec import (
                   DEFAULT_FINALS,
                   DEFAULT_PLOT_METRICS,
                   MAX_CASES,
                   SPECIAL_AXES,
                   Axis,
                   Case,
                   PlotSpec,
                   SweepFile,
                   monte_carlo_seeds,
                   parse_axis,
)
from .table import read_table, table_columns, write_table

__all__ = ["DEFAULT_FINALS", "DEFAULT_PLOT_METRICS", "ISOLATIONS", "MAX_CASES", "RESOURCE", "SPECIAL_AXES",
           "STOP_FILE", "TABLE_FORMATS", "Axis", "Case", "Cluster", "PlotSpec", "Sweep", "SweepError",
           "SweepFile", "SweepResult", "default_workers", "from_dict", "load", "monte_carlo_seeds",
           "parse_axis", "read_table", "run", "table_columns", "write_table"]
