"""ShipPlant.fmu: steering gear + Nomoto / state-space yaw dynamics + kinematics.

A thin slave over ``components.models.ship.ShipPlant``; all FMI glue is in
``components.fmi``. ``build_fmus.py`` bundles the package under a unique name and
writes it into LIBRARY below (fmi-pitfalls item 1: FMUs share one interpreter).
"""
import importlib

from pythonfmu import Fmi2Slave

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "ShipPlant")
glue = importlib.import_module(LIBRARY + ".fmi.slave")
ship = importlib.import_module(LIBRARY + ".models.ship")


class ShipPlant(Fmi2Slave):  # directly: see components/fmi/slave.py
    description = ("Yupeng ship plant of the NFAD course-keeping paper: nonlinear first-order Nomoto "
                   "response model (eq. 37-42) or 2-DOF state-space model (eq. 11-14), K and T from "
                   "Clarke's regressions (eq. 9-21), steering gear (rudder and rate limit), planar "
                   "kinematics. SI units, angles in rad.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        glue.attach(self, ship.ShipPlant)

    def do_step(self, current_time, step_size):
        return glue.do_step(self, current_time, step_size)


glue.install(ShipPlant)
