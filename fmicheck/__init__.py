"""fmicheck: behaviour checks of any FMI 2.0 co-simulation FMU, through fmpy and ctypes
only (it knows nothing of the FMUs it checks).

* ``rules``: the FMI 2.0 calling sequence (section 4.2.4 table, 2.1.3, 2.1.6) as sets of
  allowed states per call, and the importer's model of the instance's state;
* ``driver``: one instance driven by raw C calls, one abstract action at a time;
* ``child``: the child process that runs actions (a crash or a hang stays there);
* ``sequences``: the legal sequences, one probe per forbidden call in each state, a seeded
  random walk; ``Report`` with verdicts marked "required by the standard" or "undefined
  by the standard".

* ``static``: fmpy's validation, units on interface variables, a DefaultExperiment;
* ``behaviour``: outputs after initialization, communication-step independence,
  determinism, FMU state round trip, fmi2Reset, two instances, declared dependencies
  (run in the child ``isolated``);
* ``check``: ``check_fmu(path, quick)`` runs them all, each in a child process, into a
  ``report.FmuReport`` (terminal table, JSON, HTML): what ``nfad check`` prints.

``python -m fmicheck FMU...`` prints a summary of the call sequences; docs/check.md.
"""
