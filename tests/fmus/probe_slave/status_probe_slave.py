"""Probe slave for tests/fmus/test_status_shim.py (exercises fmi_shim).

Variables:
    k    (parameter, tunable)  gain; negative values are refused with an
                               fmi2Error log message and not applied.
    mode (parameter, tunable)  do_step behaviour: 0 ok, 1 log error and return
                               False, 2 return False silently, 3 raise an
                               exception whose text contains printf
                               conversions ('%s %s %n').
    An instance named "explode" fails in __init__ (ImportError).
    Mode 0 logs an fmi2OK message containing a literal '%' per step.
    y    (output, continuous)  integrates k over time in mode 0.
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


class StatusProbe(Fmi2Slave):

    author = "fmi_shim tests"
    description = "Probe slave for the FMI status shim"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        if self.instance_name == "explode":
            # construction failure: the message must reach the host during
            # fmi2Instantiate (pythonfmu passes it unescaped)
            raise ImportError("probe cannot import %s %n (instance 'explode')")
        self._k = 1.0
        self.mode = 0.0
        self.y = 0.0
        self.register_variable(
            Real("k", causality=Fmi2Causality.parameter,
                 variability=Fmi2Variability.tunable,
                 getter=lambda: self._k, setter=self._set_k))
        self.register_variable(
            Real("mode", causality=Fmi2Causality.parameter,
                 variability=Fmi2Variability.tunable))
        self.register_variable(
            Real("y", causality=Fmi2Causality.output,
                 variability=Fmi2Variability.continuous))

    def _set_k(self, value):
        if value < 0:
            # '%%' is the escaped form of a literal '%' (the C layer unescapes)
            self.log(f"invalid value for parameter k: {value!r} "
                     f"(must be >= 0, 100%% of negative values are refused)",
                     Fmi2Status.error)
            return
        self._k = float(value)

    def do_step(self, current_time, step_size):
        mode = int(round(self.mode))
        if mode == 1:
            self.log(f"mode 1: step at t={current_time} failed at 50%% progress",
                     Fmi2Status.error)
            return False
        if mode == 2:
            return False
        if mode == 3:
            raise RuntimeError("probe failure %s %s %n %d")
        self.y += self._k * step_size
        self.log(f"step to t={current_time + step_size} done (100%% ok)", Fmi2Status.ok)
        return True
