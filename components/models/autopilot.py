"""NFAD fuzzy-PID course-keeping autopilot (paper chapters 4-5), a pure model.

Signal path at a steering instant t_k (all angles in radians unless said otherwise)::

    e   = wrap(heading_setpoint - heading_measured)            to (-pi, pi]
    s   = tanh(w1 e)            in modes nf, nfad (4.3: g(e))   else s = e
    ds  = (s_k - s_{k-1}) / Ts  (derivative_source = "error_difference")
        = g'(e) * (-yaw_rate)   (derivative_source = "yaw_rate", constant setpoint)
    fuzzy inputs (modes fuzzy_pid, nf, nd, nfad; 4.2.2):
        e_q  = clip(deg(s) * error_quantization, -6, 6)        Ke = 0.2 per degree
        ec_q = clip(deg(ds) * rate_quantization, -1, 1)        Kec = 1 per deg/s
        (dKp, dKi, dKd) = Mamdani(tables 4.1-4.3)(e_q, ec_q), centroid
    gains: Kx0 from eq. 46 (gain_source = "gain_shaping") or kp/ki/kd ("direct");
        "relative": Kx = Kx0 (1 + authority_x dKx / max|dKx|)   (max|dKx| = 30, 0.9, 30)
        "raw":      Kx = Kx0 + dKx                                (the paper, literally)
    u   = Kp s + I + Kd ds,   I_k = I_{k-1} + Ki_{k-1} s_{k-1} Ts  (forward Euler)
    d   = tanh(w2 u)            in modes nd, nfad (4.3: h(u))   else d = u
    rudder_order = clip(d, -rudder_limit, rudder_limit), held until t_{k+1}

Steering instants are t_k = t0 + k * steering_step (from the integer k, never
accumulated); the order at t0 is computed in initialize(). An instant is acted on at the
end of the first host step that ends at or after it (within 1e-6 * steering_step); an
instant acted on after it was due is counted in ``late_steering_instants``. A host step
spanning several instants acts on each of them in turn (same held inputs). With
steering_step = 0 every host step end is an instant and the host step is the PID dt.
The inputs used at an instant are those held over the host step that ends there
(protocol: inputs are held over a step).

Choices where the paper is silent (see also docs of the parameters in VARIABLES):
* Default base gains are the Simulink listing's (gain_source = "direct"): with them the
  closed loop reproduces the paper's chapter-5 numbers (J 4275 vs 4430 at 8 s, 5211 vs
  6128 at 6 s, measured). Eq. 46 with the plant's K = 0.08, T = 39.09 and rho = 2 gives a
  bang-bang limit cycle at a 6 or 8 s steering step (discrete loop poles 1.06 / 1.23).
* The fuzzy inputs are the error after g(e) (the text: "the course error and its rate,
  which has been processed by nonlinear function, as inputs"), in degrees.
* Fuzzy outputs scale the gains "relative" by default with authority 0.5: read raw,
  dKi (up to ~0.8) dwarfs Ki0 (~0.004, eq. 46) and dKp/dKd (up to ~27) rival Kp0 ~6;
  the loop then limit-cycles. "relative" keeps each gain within Kx0 (1 +- 0.5 * 0.89).
* The integrator integrates Ki*s (the gain before the integrator, ki_placement =
  "inside"), so a scheduled Ki change does not rescale the accumulated integral;
  ki_placement = "outside" gives I = Ki * integral of s dt.
* At the first instant there is no previous sample: the difference derivative is 0.
* The order before t0 is taken as 0 (amidships) for rudder_travel and
  rudder_order_changes. An unchanged order at an instant still counts as a steering
  operation (it is a steering instant); rudder_order_changes counts real changes.
* No anti-windup by default (the paper has none); anti_windup = "conditional" stops
  integrating while the order is at the rudder limit and the integral pushes outward;
  "integral_separation" integrates only while |e| <= integral_band (5 deg), so the
  integral does not wind up during a course change (with Ki/Kp = 0.001 1/s what it
  gathers in the turn is released with a 1000 s time constant: the standing error).
* Without g(e) the error difference is taken across the +-pi wrap (a course change
  through south does not kick the derivative).
"""
import math
import numbers

from .errors import ParameterError
from .fuzzy_gains import DEFAULT_RESOLUTION, OUTPUT_RANGES, FuzzyGainScheduler
from .pid_design import LISTING_GAINS
from .protocol import step_work_refusal

MODES = ("pid", "fuzzy_pid", "nf", "nd", "nfad")
GAIN_SOURCES = ("gain_shaping", "direct")
FUZZY_SCALINGS = ("relative", "raw")
DERIVATIVE_SOURCES = ("error_difference", "yaw_rate")
ANTI_WINDUPS = ("none", "conditional", "integral_separation")
KI_PLACEMENTS = ("inside", "outside")

_FUZZY_MODES = ("fuzzy_pid", "nf", "nd", "nfad")


def _wrap(angle: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)

_G_MODES = ("nf", "nfad")  # nonlinear feedback g(e) on the controller input (Fig. 4.8)
_H_MODES = ("nd", "nfad")  # nonlinear decoration h(u) on the controller output (Fig. 4.9)
_DEG = 180.0 / math.pi
_DKMAX = (max(abs(v) for v in OUTPUT_RANGES["dKp"]),
          max(abs(v) for v in OUTPUT_RANGES["dKi"]),
          max(abs(v) for v in OUTPUT_RANGES["dKd"]))


def _p(name, type_, unit, start, description):
    return {"name": name, "kind": "parameter", "type": type_, "unit": unit,
            "start": start, "description": description}


def _i(name, unit, start, description):
    return {"name": name, "kind": "input", "type": "real", "unit": unit,
            "start": start, "description": description}


def _o(name, type_, unit, start, description):
    return {"name": name, "kind": "output", "type": type_, "unit": unit,
            "start": start, "description": description}


class NfadAutopilot:
    """Fuzzy-PID heading autopilot with nonlinear feedback g(e) and decoration h(u)."""

    DIRECT_FEEDTHROUGH: dict = {}  # the order is held; no output follows an input directly

    # What each output and calculated parameter depends on at initialization (FMI 2.0
    # ModelStructure/InitialUnknowns): the first steering instant is at the start time, so
    # the order and the gains there follow the inputs, the design and the fuzzy schedule;
    # the integral starts at zero (ki only through the scheduled ki_effective).
    _DESIGN = ["mode", "gain_source", "design_K", "fuzzy_resolution", "fuzzy_scaling", "derivative_source",
               "error_quantization", "rate_quantization", "w1", "heading_setpoint", "heading_measured", "yaw_rate"]
    _PID = _DESIGN + ["design_T", "kp", "kd", "rho", "fuzzy_kp_authority", "fuzzy_kd_authority"]
    _ORDER = _PID + ["w2", "rudder_limit"]  # decoration h(u) and the rudder limit after the PID
    INITIAL_DEPENDENCIES = {
        "kp_effective": _DESIGN + ["kp", "rho", "fuzzy_kp_authority"],
        "ki_effective": _DESIGN + ["ki", "epsilon", "fuzzy_ki_authority"],
        "kd_effective": _DESIGN + ["design_T", "kd", "fuzzy_kd_authority"],
        "pid_output": _PID,
        "rudder_order": _ORDER,
        "energy_J": _ORDER,
        "rudder_travel": _ORDER,
        "rudder_order_changes": ["heading_setpoint", "heading_measured", "yaw_rate"],  # 0 or 1 at t0
        "heading_error": ["heading_setpoint", "heading_measured"],
        "steering_operations": [],
        "late_steering_instants": [],
        "rudder_order_integral_sq": [],
    }

    VARIABLES = [
        # --- parameters
        _p("mode", "string", "", "nfad",
           "controller: pid | fuzzy_pid | nf (fuzzy PID + g(e)) | nd (fuzzy PID + h(u)) | nfad (both)"),
        _p("steering_step", "real", "s", 8.0,
           "steering interval: the order changes only every steering_step (chapter 5: 6 s or 8 s); 0 = every host step"),
        _p("gain_source", "string", "", "direct",
           "base PID gains: direct (kp, ki, kd; default = the Simulink listing's gains, which reproduce "
           "the paper's chapter-5 figures) | gain_shaping (eq. 46 from design_K, design_T, rho, epsilon; "
           "with K = 0.08 and an 8 s steering step this loop limit-cycles, docs/paper-choices.md)"),
        _p("design_K", "real", "1/s", 0.08, "Nomoto gain K used by eq. 45-46"),
        _p("design_T", "real", "s", 39.09, "Nomoto time constant T used by eq. 45-46"),
        _p("rho", "real", "1", 2.0, "proportional offset rho of eq. 46 (chapter 5: 2)"),
        _p("epsilon", "real", "1", 0.001, "integral factor epsilon of eq. 45-46 (the listing's I/P ratio)"),
        _p("kp", "real", "1", LISTING_GAINS.kp, "proportional gain when gain_source = direct (default: listing 1/(0.31*3))"),
        _p("ki", "real", "1/s", LISTING_GAINS.ki, "integral gain when gain_source = direct (default: listing 0.001/(0.31*3))"),
        _p("kd", "real", "s", LISTING_GAINS.kd, "derivative gain when gain_source = direct (default: listing 64.53/(0.31*3))"),
        _p("w1", "real", "1", 0.9, "g(e) = tanh(w1 e), e in rad (4.3; listing also 0.9)"),
        _p("w2", "real", "1", 0.8, "h(u) = tanh(w2 u), u in rad (4.3; listing 0.7)"),
        _p("fuzzy_scaling", "string", "", "relative",
           "how dK changes the gains: relative Kx = Kx0 (1 + authority dKx/max|dKx|) | raw Kx = Kx0 + dKx"),
        _p("fuzzy_kp_authority", "real", "1", 0.5, "relative scaling: largest fractional change of Kp (0..1)"),
        _p("fuzzy_ki_authority", "real", "1", 0.5, "relative scaling: largest fractional change of Ki (0..1)"),
        _p("fuzzy_kd_authority", "real", "1", 0.5, "relative scaling: largest fractional change of Kd (0..1)"),
        _p("error_quantization", "real", "1/deg", 0.2,
           "Ke: fuzzy input e = error in degrees * Ke, clipped to [-6, 6] (4.2.2: 6/30)"),
        _p("rate_quantization", "real", "s/deg", 1.0,
           "Kec: fuzzy input ec = error rate in deg/s * Kec, clipped to [-1, 1]"),
        _p("rudder_limit", "real", "rad", math.radians(35.0),
           "rudder order limit, applied after h(u) (text 35 deg; listing 25 deg)"),
        _p("derivative_source", "string", "", "error_difference",
           "PID derivative: error_difference (difference of g(e) over the steering step) | yaw_rate (-r, chain rule through g)"),
        _p("anti_windup", "string", "", "none",
           "integrator anti-windup: none (the paper) | conditional (do not integrate while the order is "
           "at the rudder limit and the integral would push it further) | integral_separation (integrate "
           "only while |e| <= integral_band: no integral builds up during a course change)"),
        _p("integral_band", "real", "rad", math.radians(5.0),
           "error band of anti_windup = integral_separation: the integral only runs while |e| <= this"),
        _p("ki_placement", "string", "", "inside",
           "where the integral gain sits: inside (I = integral of Ki s dt: a scheduled Ki change does not "
           "rescale the accumulated integral; Simulink's parallel PID block, the listing's PID Controller3, "
           "puts I before its integrator) | outside (I = Ki * integral of s dt: the literal Ki/s of eq. 45-46)"),
        _p("fuzzy_resolution", "integer", "", DEFAULT_RESOLUTION,
           "fuzzy universe grid intervals between adjacent set vertices"),
        # --- inputs
        _i("heading_setpoint", "rad", 0.0, "ordered heading psi_r"),
        _i("heading_measured", "rad", 0.0, "measured heading psi"),
        _i("yaw_rate", "rad/s", 0.0, "measured yaw rate r (used only when derivative_source = yaw_rate)"),
        # --- outputs
        _o("rudder_order", "real", "rad", 0.0,
           "rudder order after h(u) and the rudder limit, held between steering instants"),
        _o("steering_operations", "integer", "", 0,
           "steering instants so far (t0 included; an unchanged order counts)"),
        _o("rudder_order_changes", "integer", "", 0,
           "steering instants at which the order actually changed (order before t0 = 0)"),
        _o("late_steering_instants", "integer", "", 0,
           "steering instants acted on at a later host step end (no host step ended on them)"),
        _o("energy_J", "real", "deg2", 0.0,
           "paper's energy J = sum over steering instants of rudder_order^2 in degrees^2 (chapter 5)"),
        _o("rudder_order_integral_sq", "real", "rad2.s", 0.0,
           "time integral of rudder_order^2 (sampling-independent energy measure)"),
        _o("rudder_travel", "real", "rad", 0.0,
           "sum of |order_k - order_k-1| over steering instants (wear measure; order before t0 = 0)"),
        _o("heading_error", "real", "rad", 0.0, "wrap(heading_setpoint - heading_measured) at the latest step end"),
        _o("pid_output", "real", "rad", 0.0, "PID output u before h(u) and the limit, at the latest instant"),
        _o("kp_effective", "real", "1", 0.0, "Kp used at the latest steering instant"),
        _o("ki_effective", "real", "1/s", 0.0, "Ki used at the latest steering instant"),
        _o("kd_effective", "real", "s", 0.0, "Kd used at the latest steering instant"),
    ]

    _STATE_KEYS = ("t0", "next_k", "integral", "integral_rate", "prev_signal", "signal_integral",
                   "prev_error",
                   "rudder_order", "steering_operations", "rudder_order_changes",
                   "late_steering_instants", "energy_J", "rudder_order_integral_sq",
                   "rudder_travel", "heading_error", "pid_output", "kp_effective",
                   "ki_effective", "kd_effective")

    def __init__(self, **values):
        names = {v["name"] for v in self.VARIABLES}
        for v in self.VARIABLES:
            setattr(self, v["name"], v["start"])
        for k, val in values.items():
            if k not in names:
                raise TypeError(f"unknown variable {k!r}")
            setattr(self, k, val)
        self._scheduler = None
        self._t0 = 0.0
        self._next_k = 0
        self._integral = 0.0  # rad, the integral term of u
        self._integral_rate = 0.0  # rad/s, Ki s at the latest instant (forward Euler)
        self._prev_signal = None  # s at the latest instant (None before t0)
        self._signal_integral = 0.0  # rad s, integral of s dt (ki_placement = "outside")
        self._prev_error = 0.0  # e at the latest instant (integral separation)

    # ------------------------------------------------------------------ protocol
    def validate(self):
        def num(name, lo=None, hi=None, lo_open=False, nonzero=False):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise ParameterError(name, v, "must be a real number")
            v = float(v)
            if not math.isfinite(v):
                raise ParameterError(name, v, "must be finite")
            if lo is not None and (v < lo or (lo_open and v == lo)):
                raise ParameterError(name, v, f"must be {'>' if lo_open else '>='} {lo}")
            if hi is not None and v > hi:
                raise ParameterError(name, v, f"must be <= {hi}")
            if nonzero and v == 0.0:
                raise ParameterError(name, v, "must be non-zero")

        def choice(name, options):
            v = getattr(self, name)
            if not isinstance(v, str) or v not in options:
                raise ParameterError(name, v, f"must be one of {', '.join(options)}")

        choice("mode", MODES)
        choice("gain_source", GAIN_SOURCES)
        choice("fuzzy_scaling", FUZZY_SCALINGS)
        choice("derivative_source", DERIVATIVE_SOURCES)
        choice("anti_windup", ANTI_WINDUPS)
        choice("ki_placement", KI_PLACEMENTS)
        num("steering_step", lo=0.0)
        num("design_K", nonzero=True)  # eq. 45-46 divide by 3K
        num("design_T", lo=0.0, lo_open=True)
        num("rho")
        num("epsilon", lo=0.0)
        for name in ("kp", "ki", "kd"):
            num(name)
        num("w1", lo=0.0, lo_open=True)
        num("w2", lo=0.0, lo_open=True)
        for name in ("fuzzy_kp_authority", "fuzzy_ki_authority", "fuzzy_kd_authority"):
            num(name, lo=0.0, hi=1.0)  # <= 1 keeps every gain's sign (|dK|/max < 0.9)
        num("error_quantization", lo=0.0, lo_open=True)
        num("rate_quantization", lo=0.0, lo_open=True)
        num("rudder_limit", lo=0.0, lo_open=True)
        num("integral_band", lo=0.0, lo_open=True)
        r = self.fuzzy_resolution
        if isinstance(r, bool) or not isinstance(r, numbers.Integral) or not 1 <= r <= 10000:
            raise ParameterError("fuzzy_resolution", r, "must be an integer in 1..10000")

    def initialize(self, t0):
        self.validate()
        t0 = float(t0)
        if not math.isfinite(t0):
            raise ParameterError("t0", t0, "must be finite")
        self._ensure_scheduler()
        self._t0 = t0
        self._next_k = 0
        self._integral = 0.0
        self._integral_rate = 0.0
        self._prev_signal = None
        self._signal_integral = 0.0
        self._prev_error = 0.0
        self.rudder_order = 0.0
        self.steering_operations = 0
        self.rudder_order_changes = 0
        self.late_steering_instants = 0
        self.energy_J = 0.0
        self.rudder_order_integral_sq = 0.0
        self.rudder_travel = 0.0
        self.heading_error = self._error()
        # the first steering instant is t0: outputs valid before the first step
        self._act(self.steering_step if self.steering_step > 0 else 0.0)
        self._next_k = 1

    def step_refusal(self, h):
        """A step spanning more than MAX_STEP_WORK steering instants (protocol.py)."""
        ts = float(self.steering_step)
        return step_work_refusal(h, h / ts, "steering instants", ts) if ts > 0.0 else None

    def advance(self, t, h):
        h = float(h)
        if not (h >= 0.0 and math.isfinite(h)):
            raise ValueError(f"step size h must be finite and >= 0, got {h!r}")
        refusal = self.step_refusal(h)
        if refusal:
            raise ParameterError("step size", h, refusal)
        t_end = float(t) + h
        # the held order applied over the whole host step [t, t + h]
        self.rudder_order_integral_sq += self.rudder_order * self.rudder_order * h
        self.heading_error = self._error()
        ts = float(self.steering_step)
        if ts == 0.0:
            if h > 0.0:
                self._act(h)  # every host step end is an instant, dt = host step
            return
        tol = 1e-6 * ts  # hosts that accumulate time (t += h) drift by more than 1e-9 ts
        while True:
            t_k = self._t0 + self._next_k * ts  # from the integer count, never accumulated
            if t_k > t_end + tol:
                break
            if t_k < t_end - tol:
                self.late_steering_instants += 1  # acted on at this step end, after t_k
            self._act(ts)
            self._next_k += 1

    def get_state(self):
        return {
            "t0": self._t0,
            "next_k": self._next_k,
            "integral": self._integral,
            "integral_rate": self._integral_rate,
            "prev_signal": self._prev_signal,
            "signal_integral": self._signal_integral,
            "prev_error": self._prev_error,
            "rudder_order": self.rudder_order,
            "steering_operations": self.steering_operations,
            "rudder_order_changes": self.rudder_order_changes,
            "late_steering_instants": self.late_steering_instants,
            "energy_J": self.energy_J,
            "rudder_order_integral_sq": self.rudder_order_integral_sq,
            "rudder_travel": self.rudder_travel,
            "heading_error": self.heading_error,
            "pid_output": self.pid_output,
            "kp_effective": self.kp_effective,
            "ki_effective": self.ki_effective,
            "kd_effective": self.kd_effective,
        }

    def set_state(self, state):
        missing = [k for k in self._STATE_KEYS if k not in state]
        if missing:
            raise ValueError(f"state lacks {missing}")
        self._t0 = float(state["t0"])
        self._next_k = int(state["next_k"])
        self._integral = float(state["integral"])
        self._integral_rate = float(state["integral_rate"])
        p = state["prev_signal"]
        self._prev_signal = None if p is None else float(p)
        self._signal_integral = float(state["signal_integral"])
        self._prev_error = float(state["prev_error"])
        for k in ("steering_operations", "rudder_order_changes", "late_steering_instants"):
            setattr(self, k, int(state[k]))
        for k in ("rudder_order", "energy_J", "rudder_order_integral_sq", "rudder_travel",
                  "heading_error", "pid_output", "kp_effective", "ki_effective", "kd_effective"):
            setattr(self, k, float(state[k]))
        self._ensure_scheduler()

    def on_parameters_changed(self):
        """A tunable parameter changed during the run (e.g. mode pid -> nfad)."""
        self._ensure_scheduler()

    # ------------------------------------------------------------------ internals
    def _ensure_scheduler(self):
        if self.mode in _FUZZY_MODES:
            r = int(self.fuzzy_resolution)
            if self._scheduler is None or self._scheduler.resolution != r:
                self._scheduler = FuzzyGainScheduler(r)

    def _winding_up(self) -> bool:
        """Conditional integration: the held order is at the limit and the integral
        would push it further into it; integral separation: the error at the previous
        instant (the sample the forward-Euler step integrates) is outside the band."""
        if self.anti_windup == "integral_separation":
            return abs(self._prev_error) > float(self.integral_band)
        if self.anti_windup != "conditional":
            return False
        at_limit = abs(self.rudder_order) >= float(self.rudder_limit) * (1.0 - 1e-12)
        return at_limit and self._integral_rate * self.rudder_order > 0.0

    def _error(self):
        setpoint, measured = float(self.heading_setpoint), float(self.heading_measured)
        if not (math.isfinite(setpoint) and math.isfinite(measured)):
            name = "heading_setpoint" if not math.isfinite(setpoint) else "heading_measured"
            raise ParameterError(name, getattr(self, name), "must be finite")
        return _wrap(setpoint - measured)

    def base_gains(self):
        """(Kp0, Ki0, Kd0) before fuzzy scheduling."""
        if self.gain_source == "gain_shaping":
            k3 = 3.0 * float(self.design_K)
            return (1.0 / k3 + float(self.rho),  # eq. 46: 1/(3K) + rho
                    float(self.epsilon) / k3,  # eq. 46: epsilon/(3K)
                    float(self.design_T) / k3)  # eq. 46: T/(3K)
        return float(self.kp), float(self.ki), float(self.kd)

    def _act(self, dt):
        """One steering instant: compute and hold a new rudder order."""
        mode = self.mode
        e = self._error()
        self.heading_error = e
        w1 = float(self.w1)
        if mode in _G_MODES:
            s = math.tanh(w1 * e)  # 4.3: g(e) = tanh(w1 e)
            ds_de = w1 * (1.0 - s * s)
        else:
            s = e
            ds_de = 1.0
        if self.derivative_source == "yaw_rate":
            r = float(self.yaw_rate)
            if not math.isfinite(r):
                raise ParameterError("yaw_rate", r, "must be finite")
            ds = -ds_de * r  # de/dt = -r for a constant setpoint
        elif self._prev_signal is None or dt <= 0.0:
            ds = 0.0  # first instant: no previous sample
        elif mode in _G_MODES:
            ds = (s - self._prev_signal) / dt  # difference of g(e) over the steering step
        else:  # s = e is an angle: difference it across the +-pi wrap
            ds = _wrap(s - self._prev_signal) / dt
        if self._prev_signal is not None and dt > 0.0 and not self._winding_up():
            self._integral += self._integral_rate * dt  # forward Euler of Ki s
            self._signal_integral += self._prev_signal * dt  # forward Euler of s
        kp, ki, kd = self.base_gains()
        if mode in _FUZZY_MODES:
            e_q = s * _DEG * float(self.error_quantization)  # 4.2.2: Ke = 0.2 per degree
            ec_q = ds * _DEG * float(self.rate_quantization)  # 4.2.2: ec in deg/s
            dkp, dki, dkd = self._scheduler.evaluate(e_q, ec_q)  # tables 4.1-4.3, clipped
            if self.fuzzy_scaling == "relative":
                kp *= 1.0 + float(self.fuzzy_kp_authority) * dkp / _DKMAX[0]
                ki *= 1.0 + float(self.fuzzy_ki_authority) * dki / _DKMAX[1]
                kd *= 1.0 + float(self.fuzzy_kd_authority) * dkd / _DKMAX[2]
            else:
                kp += dkp
                ki += dki
                kd += dkd
        if self.ki_placement == "outside":
            self._integral = ki * self._signal_integral  # Ki * integral of s (eq. 45-46: Ki/s)
        u = kp * s + self._integral + kd * ds  # eq. 45-46 in discrete time
        self._integral_rate = ki * s
        self._prev_error = e
        self._prev_signal = s
        d = math.tanh(float(self.w2) * u) if mode in _H_MODES else u  # 4.3: h(u)
        lim = float(self.rudder_limit)
        d = min(max(d, -lim), lim)
        prev = self.rudder_order
        self.rudder_order = d
        self.pid_output = u
        self.kp_effective, self.ki_effective, self.kd_effective = kp, ki, kd
        self.steering_operations += 1
        if d != prev:
            self.rudder_order_changes += 1
        self.rudder_travel += abs(d - prev)
        self.energy_J += (d * _DEG) ** 2  # chapter 5: J = sum_k delta(k)^2, degrees


# The steering-instant grid and the fuzzy universes are built at initialization: those
# parameters are fixed (settable until initialization ends); the rest is read at every
# steering instant and stays tunable.
_CHOICES = {"mode": MODES, "gain_source": GAIN_SOURCES, "fuzzy_scaling": FUZZY_SCALINGS,
            "derivative_source": DERIVATIVE_SOURCES, "anti_windup": ANTI_WINDUPS,
            "ki_placement": KI_PLACEMENTS}
for _v in NfadAutopilot.VARIABLES:
    if _v["name"] in ("steering_step", "fuzzy_resolution"):
        _v["variability"] = "fixed"
    if _v["name"] in _CHOICES:
        _v["choices"] = _CHOICES[_v["name"]]
