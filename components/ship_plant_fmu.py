"""ShipPlant.fmu: steering gear + Nomoto / state-space yaw dynamics + kinematics.

A thin slave over ``components.models.ship.ShipPlant``; all FMI glue is in
``components.fmi``. ``build_fmus.py`` bundles the package under a unique name and
writes it into LIBRARY below (fmi-pitfalls item 1: FMUs share one interpreter).
"""
import importlib

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "ShipPlant")
ModelSlave = importlib.import_module(LIBRARY + ".fmi.slave").ModelSlave
ship = importlib.import_module(LIBRARY + ".models.ship")


class ShipPlant(ModelSlave):
    model_class = ship.ShipPlant
    description = ("Yupeng ship plant of the NFAD course-keeping paper: nonlinear first-order Nomoto "
                   "response model (eq. 37-42) or 2-DOF state-space model (eq. 11-14), K and T from "
                   "Clarke's regressions (eq. 9-21), steering gear (rudder and rate limit), planar "
                   "kinematics. SI units, angles in rad.")
