"""Disturbances.fmu: wind, waves and current for the course-keeping loop.

A thin slave over ``components.models.disturbances.Disturbances``; all FMI glue is in
``components.fmi``. ``build_fmus.py`` bundles the package under a unique name and
writes it into LIBRARY below (fmi-pitfalls item 1: FMUs share one interpreter).
"""
import importlib

from pythonfmu import Fmi2Slave

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "Disturbances")
glue = importlib.import_module(LIBRARY + ".fmi.slave")
disturbances = importlib.import_module(LIBRARY + ".models.disturbances")


class Disturbances(Fmi2Slave):  # directly: see components/fmi/slave.py
    description = ("Environmental disturbances of the NFAD course-keeping paper: constant wind as an "
                   "equivalent rudder plus band-limited white-noise gusts (chapter 5), wind forces "
                   "(eq. 23-24), the 2nd-order wave filter (eq. 54-55) or the spectral wave model "
                   "(eq. 26-36, Table 2.1), current (eq. 25). Seeded; every random process runs on its "
                   "own clock. SI units, angles in rad.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        glue.attach(self, disturbances.Disturbances)

    def do_step(self, current_time, step_size):
        return glue.do_step(self, current_time, step_size)


glue.install(Disturbances)
