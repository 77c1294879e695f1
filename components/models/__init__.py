"""Pure physics and control models: plain Python + numpy, no FMI inside.

Every model follows one small protocol (see ``protocol.py``) so that one shared
FMI layer (``components.fmi``) can wrap any of them.
"""
