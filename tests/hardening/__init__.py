"""Hardening tests of the co-simulation master (cosim/): fuzzed scenarios, broken or
lying FMUs, instance isolation and determinism."""
