"""The FMI glue, written once for every FMU (in the spirit of the Modelica
Reference-FMUs' shared framework): variable tables -> pythonfmu variables, units and
ModelStructure in the modelDescription, parameter validation, error-to-status
mapping, safe logging and FMU state serialisation.

Only ``slave.py`` imports pythonfmu; the models never do.
"""
