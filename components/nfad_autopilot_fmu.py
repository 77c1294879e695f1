"""NfadAutopilot.fmu: fuzzy PID course-keeping autopilot with nonlinear feedback and
decoration (NFAD), acting once per steering step.

A thin slave over ``components.models.autopilot.NfadAutopilot``; all FMI glue is in
``components.fmi``. ``build_fmus.py`` bundles the package under a unique name and
writes it into LIBRARY below (fmi-pitfalls item 1: FMUs share one interpreter).
"""
import importlib

LIBRARY = "components"  # replaced by build_fmus.py with the bundled package's name

importlib.import_module(LIBRARY + ".fmi.requirements").check(__file__, "NfadAutopilot")
ModelSlave = importlib.import_module(LIBRARY + ".fmi.slave").ModelSlave
autopilot = importlib.import_module(LIBRARY + ".models.autopilot")


class NfadAutopilot(ModelSlave):
    model_class = autopilot.NfadAutopilot
    description = ("NFAD course-keeping autopilot of the paper: PID by closed-loop gain shaping "
                   "(eq. 45-46), fuzzy gain scheduling (Tables 4.1-4.3, Mamdani, centroid), nonlinear "
                   "feedback g(e) = tanh(w1 e) and decoration h(u) = tanh(w2 u) (4.3); the rudder order "
                   "changes only at steering instants (chapter 5). SI units, angles in rad.")
