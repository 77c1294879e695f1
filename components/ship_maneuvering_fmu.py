"""ShipManeuvering.fmu: steering gear + 3-DOF MMG maneuvering model (surge, sway, yaw)
with speed loss + kinematics.

A thin slave over ``components.models.maneuvering.ShipManeuvering``; all FMI glue is in
``components.fmi``, used exactly as ShipPlant.fmu uses it. ``build_fmus.py`` bundles the
package under a unique name and writes it into LIBRARY below (fmi-pitfalls item 1).
"""
import importlib

from pythonfmu import Fmi2Slave

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "ShipManeuvering")
glue = importlib.import_module(LIBRARY + ".fmi.slave")
maneuvering = importlib.import_module(LIBRARY + ".models.maneuvering")


class ShipManeuvering(Fmi2Slave):  # directly: see components/fmi/slave.py
    description = ("Yupeng maneuvering ship: 3-DOF MMG model (Yasukawa and Yoshimura 2015) for surge, "
                   "sway and yaw with speed loss; hull derivatives from Clarke's regressions (eq. 9) and "
                   "Kijima et al. 1990, propeller, MMG rudder, steering gear (rudder and rate limit), "
                   "wind and wave loads and current as inputs; two factors fitted to the turning trial "
                   "(Table 3.2). SI units, angles in rad.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        glue.attach(self, maneuvering.ShipManeuvering)

    def do_step(self, current_time, step_size):
        return glue.do_step(self, current_time, step_size)


glue.install(ShipManeuvering)
