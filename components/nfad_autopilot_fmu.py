"""NfadAutopilot.fmu: fuzzy PID course-keeping autopilot with nonlinear feedback and
decoration (NFAD), acting once per steering step.

A thin slave over ``components.models.autopilot.NfadAutopilot``; all FMI glue is in
``components.fmi``. ``build_fmus.py`` bundles the package under a unique name and
writes it into LIBRARY below (fmi-pitfalls item 1: FMUs share one interpreter).
"""
import importlib

from pythonfmu import Fmi2Slave

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "NfadAutopilot")
glue = importlib.import_module(LIBRARY + ".fmi.slave")
autopilot = importlib.import_module(LIBRARY + ".models.autopilot")


class NfadAutopilot(Fmi2Slave):  # directly: see components/fmi/slave.py
    description = ("NFAD course-keeping autopilot of the paper: PID by closed-loop gain shaping "
                   "(eq. 45-46), fuzzy gain scheduling (Tables 4.1-4.3, Mamdani, centroid), nonlinear "
                   "feedback g(e) = tanh(w1 e) and decoration h(u) = tanh(w2 u) (4.3); the rudder order "
                   "changes only at steering instants (chapter 5). SI units, angles in rad.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        glue.attach(self, autopilot.NfadAutopilot)

    def do_step(self, current_time, step_size):
        return glue.do_step(self, current_time, step_size)


glue.install(NfadAutopilot)
