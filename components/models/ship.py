"""The ship plant: steering gear + yaw dynamics + planar kinematics.

One pure model (no FMI) that the ShipPlant FMU wraps. Inputs are held over a host
step; the state is integrated with classical RK4 on an internal grid of at most
``max_internal_step`` seconds, and the steering gear is solved exactly (see
``steering_gear.py``), so results depend on the host's communication step only
through how often the inputs change.

``rudder_hold_interval`` > 0 is the Simulink listing's wiring (docs/paper-choices.md, "The
two readings"): its Zero-Order Hold (SampleTime 8) sits after Integrator3, the servo, so
the yaw dynamics see the gear's output sampled at t0 + k * rudder_hold_interval and held
(``rudder_angle``) while the gear (``servo_angle``) keeps following the order. A host step
is split at every sample inside it, so the result does not depend on the host step.
"""
from __future__ import annotations

import math

from . import clarke
from .errors import ParameterError
from .protocol import step_work_refusal
from .ship_dynamics import NONLINEAR_TERMS, nomoto_yaw_acceleration_function
from .steering_gear import rudder_after, rudder_rate


def linearised_nomoto(K: float, T: float, alpha: float, nonlinear_term: str) -> tuple[float, float]:
    """(K, T) of the Nomoto model linearised at r = 0, nonlinear term included."""
    if nonlinear_term == "listing":  # T r' = K delta - (2 - K alpha) r + ...
        return K / (2.0 - K * alpha), T / (2.0 - K * alpha)
    if nonlinear_term == "text":  # T r' = K delta - K alpha r - ...  (eq. 39)
        if K * alpha <= 0.0:
            return math.inf, math.inf  # refused by ShipPlant.validate()
        return 1.0 / alpha, T / (K * alpha)
    return K, T


DEG = math.pi / 180.0
PLANT_MODELS = ("nomoto", "state_space")
KT_SOURCES = ("given", "clarke")
SHIP_PRESETS = ("custom",) + tuple(clarke.PRESETS)

_FULL = clarke.YUPENG_FULL_LOAD

# name, kind, unit, start, description [, extra]
VARIABLES = [
    # structure of the plant
    dict(name="plant_model", kind="parameter", type="string", start="nomoto", variability="fixed",
         choices=PLANT_MODELS,
         description="Yaw dynamics: 'nomoto' = first-order Nomoto response model with nonlinear term "
                     "(eq. 37-42); 'state_space' = 2-DOF linear (v, r) model from Clarke's regressions (eq. 11-14)"),
    dict(name="nonlinear_term", kind="parameter", type="string", start="listing", variability="fixed",
         choices=NONLINEAR_TERMS,
         description="Nomoto nonlinear term: 'listing' = Simulink Fcn2 (alpha-1/K) r + beta r^2 added to the "
                     "rudder; 'text' = eq. 39-42, H(r) = alpha r + beta r^3; 'linear' = eq. 37"),
    dict(name="kt_source", kind="parameter", type="string", start="given", variability="fixed",
         choices=KT_SOURCES,
         description="Where K and T come from: 'given' = parameters K and T; 'clarke' = Clarke's regressions "
                     "from the ship particulars (eq. 9-21)"),
    dict(name="ship_preset", kind="parameter", type="string", start="custom", variability="fixed",
         choices=SHIP_PRESETS,
         description="Ship particulars: 'custom' = the particulars parameters below; 'yupeng_full_load' or "
                     "'yupeng_ballast' = Table 3.1 (overrides them)"),
    # Nomoto parameters (Yupeng, paper 3.2.1)
    dict(name="K", kind="parameter", unit="1/s", start=0.08,
         description="Nomoto gain K (eq. 41), used when kt_source = 'given'"),
    dict(name="T", kind="parameter", unit="s", start=39.09,
         description="Nomoto time constant T (eq. 41), used when kt_source = 'given'"),
    dict(name="alpha", kind="parameter", unit="1", start=0.98,
         description="Coefficient alpha of the nonlinear term H(r) (eq. 38)"),
    dict(name="beta", kind="parameter", start=4.1,
         description="Coefficient beta of the nonlinear term (eq. 38); its unit depends on the reading: "
                     "s^2 for the text's r^3, s for the listing's r^2 (so none is declared)"),
    # particulars (Table 3.1, full load)
    dict(name="length", kind="parameter", unit="m", start=_FULL.length, variability="fixed",
         description="Length between perpendiculars L"),
    dict(name="breadth", kind="parameter", unit="m", start=_FULL.breadth, variability="fixed",
         description="Breadth B"),
    dict(name="draft", kind="parameter", unit="m", start=_FULL.draft, variability="fixed",
         description="Draft d"),
    dict(name="block_coefficient", kind="parameter", unit="1", start=_FULL.block_coefficient,
         variability="fixed", description="Block coefficient Cb"),
    dict(name="displacement", kind="parameter", unit="t", start=_FULL.displacement, variability="fixed",
         description="Displacement (mass) in tonnes"),
    dict(name="xc", kind="parameter", unit="m", start=_FULL.xc, variability="fixed",
         description="Longitudinal centre of gravity from midships (forward positive)"),
    dict(name="rudder_area", kind="parameter", unit="m2", start=_FULL.rudder_area, variability="fixed",
         description="Rudder area A_delta"),
    dict(name="speed", kind="parameter", unit="m/s", start=_FULL.speed, variability="fixed",
         description="Ship speed V (Clarke's regressions and the kinematics); 17.5 kn full load"),
    # steering gear
    dict(name="rudder_limit", kind="parameter", unit="rad", start=35.0 * DEG,
         description="Rudder angle limit (text 3.2.1: 35 deg; Simulink listing: 25 deg)"),
    dict(name="rudder_rate_limit", kind="parameter", unit="rad/s", start=5.0 * DEG,
         description="Rudder rate limit of the steering gear (5 deg/s)"),
    dict(name="servo_time_constant", kind="parameter", unit="s", start=1.0,
         description="Steering gear time constant: 1 s = listing's servo sat(delta_c - delta); "
                     "0 = ideal rate limiter"),
    dict(name="rudder_hold_interval", kind="parameter", unit="s", start=0.0, variability="fixed",
         description="0 (text reading) = the ship sees the steering gear's output continuously; > 0 (Simulink "
                     "listing: Integrator3 -> Zero-Order Hold, SampleTime 8) = the ship sees the gear's output "
                     "sampled at t0 + k * rudder_hold_interval and held until the next sample (rudder_angle); "
                     "the gear itself (servo_angle) keeps following rudder_order"),
    # initial state
    dict(name="initial_heading", kind="parameter", unit="rad", start=0.0, variability="fixed",
         description="Heading at the start time (clockwise from north)"),
    dict(name="initial_yaw_rate", kind="parameter", unit="rad/s", start=0.0, variability="fixed",
         description="Yaw rate at the start time"),
    dict(name="initial_rudder_angle", kind="parameter", unit="rad", start=0.0, variability="fixed",
         description="Rudder angle at the start time"),
    dict(name="initial_north", kind="parameter", unit="m", start=0.0, variability="fixed",
         description="North position at the start time"),
    dict(name="initial_east", kind="parameter", unit="m", start=0.0, variability="fixed",
         description="East position at the start time"),
    dict(name="max_internal_step", kind="parameter", unit="s", start=0.05, variability="fixed",
         description="Largest internal integration step (RK4); host steps are split into equal parts"),
    # inputs
    dict(name="rudder_order", kind="input", unit="rad", start=0.0,
         description="Rudder order from the autopilot (limited to +-rudder_limit)"),
    dict(name="disturbance_rudder", kind="input", unit="rad", start=0.0,
         description="Equivalent disturbance rudder angle from wind, waves and current (added to the rudder)"),
    dict(name="heading_disturbance", kind="input", unit="rad", start=0.0,
         description="Wave-induced heading disturbance added to the measured heading (chapter 5)"),
    dict(name="current_velocity_north", kind="input", unit="m/s", start=0.0,
         description="Current velocity, north component (drifts the position, eq. 25 / 2.3.2)"),
    dict(name="current_velocity_east", kind="input", unit="m/s", start=0.0,
         description="Current velocity, east component"),
    # outputs
    dict(name="heading", kind="output", unit="rad", start=0.0,
         description="True heading psi, clockwise from north, continuous (not wrapped)"),
    dict(name="heading_measured", kind="output", unit="rad", start=0.0,
         description="Measured heading = heading + heading_disturbance (what the compass reads)"),
    dict(name="yaw_rate", kind="output", unit="rad/s", start=0.0, description="Yaw rate r"),
    dict(name="rudder_angle", kind="output", unit="rad", start=0.0,
         description="Actual rudder angle after the steering gear"),
    dict(name="rudder_rate", kind="output", unit="rad/s", start=0.0,
         description="Actual rudder rate of the steering gear"),
    dict(name="servo_angle", kind="output", unit="rad", start=0.0,
         description="Steering gear output (the listing's Integrator3); equals rudder_angle unless "
                     "rudder_hold_interval > 0"),
    dict(name="rudder_hold_samples", kind="output", type="integer", start=0,
         description="Samples taken by the zero-order hold so far (t0 included; 0 when "
                     "rudder_hold_interval = 0)"),
    dict(name="sway_velocity", kind="output", unit="m/s", start=0.0,
         description="Sway velocity v (state-space model; 0 for the Nomoto model)"),
    dict(name="position_north", kind="output", unit="m", start=0.0, description="North position"),
    dict(name="position_east", kind="output", unit="m", start=0.0, description="East position"),
    dict(name="nomoto_K", kind="calculated", unit="1/s", start=0.08, variability="tunable",
         description="Nomoto K in use (given, or |K| from Clarke's regressions)"),
    dict(name="nomoto_T", kind="calculated", unit="s", start=39.09, variability="tunable",
         description="Nomoto T in use (given, or from Clarke's regressions)"),
    dict(name="linearised_K", kind="calculated", unit="1/s", start=0.08, variability="tunable",
         description="Gain of the plant linearised at r = 0, nonlinear term included: the K a controller "
                     "really faces ('listing': K/(2 - K alpha); 'text': 1/alpha; 'linear': K; "
                     "state_space: eq. 21)"),
    dict(name="linearised_T", kind="calculated", unit="s", start=39.09, variability="tunable",
         description="Time constant of the plant linearised at r = 0 ('listing': T/(2 - K alpha); "
                     "'text': T/(K alpha); 'linear': T; state_space: eq. 21)"),
]

# Outputs that depend directly on inputs (FMI ModelStructure dependencies); every other
# output depends on the state only.
DIRECT_FEEDTHROUGH = {"heading_measured": ["heading_disturbance"], "rudder_rate": ["rudder_order"]}

# What each output and calculated parameter depends on at initialization (FMI 2.0
# ModelStructure/InitialUnknowns): the parameters and inputs that initialize() reads for it.
_KT = ["kt_source", "ship_preset", "length", "breadth", "draft", "block_coefficient", "displacement",
       "xc", "rudder_area", "speed"]
INITIAL_DEPENDENCIES = {
    "heading": ["initial_heading"],
    "heading_measured": ["initial_heading", "heading_disturbance"],
    "yaw_rate": ["initial_yaw_rate"],
    "rudder_angle": ["initial_rudder_angle"],
    "servo_angle": ["initial_rudder_angle"],  # the gear starts where the rudder is
    "rudder_hold_samples": ["rudder_hold_interval"],  # 0 or 1 sample at t0, by the interval
    "rudder_rate": ["initial_rudder_angle", "rudder_order", "rudder_limit", "rudder_rate_limit",
                    "servo_time_constant"],  # steering gear at t0
    "sway_velocity": [],
    "position_north": ["initial_north"],
    "position_east": ["initial_east"],
    "nomoto_K": ["K"] + _KT,
    "nomoto_T": ["T"] + _KT,
    "linearised_K": ["K", "alpha", "nonlinear_term", "plant_model"] + _KT,
    "linearised_T": ["K", "T", "alpha", "nonlinear_term", "plant_model"] + _KT,
}

_PARTICULARS = ("length", "breadth", "draft", "block_coefficient", "displacement", "xc",
                "rudder_area", "speed")


class ShipPlant:
    """Steering gear + yaw dynamics + kinematics; the protocol of ``protocol.py``."""

    VARIABLES = VARIABLES
    DIRECT_FEEDTHROUGH = DIRECT_FEEDTHROUGH
    INITIAL_DEPENDENCIES = INITIAL_DEPENDENCIES

    def __init__(self):
        for v in VARIABLES:
            setattr(self, v["name"], v["start"])
        self._x = [0.0] * 5  # v, r, psi, north, east
        self._speed = float(self.speed)
        self._delta = 0.0
        self._A = [[0.0, 0.0], [0.0, 0.0]]
        self._B = [0.0, 0.0]
        self._held = 0.0  # rudder the ship sees when rudder_hold_interval > 0
        self._t0 = 0.0
        self._next_k = 1  # index of the next hold sample t0 + k * rudder_hold_interval

    # ------------------------------------------------------------------ parameters
    def particulars(self) -> clarke.ShipParticulars:
        if self.ship_preset in clarke.PRESETS:
            return clarke.PRESETS[self.ship_preset]
        return clarke.ShipParticulars(**{n: float(getattr(self, n)) for n in _PARTICULARS})

    def validate(self) -> None:
        for name, choices in (("plant_model", PLANT_MODELS), ("nonlinear_term", NONLINEAR_TERMS),
                              ("kt_source", KT_SOURCES), ("ship_preset", SHIP_PRESETS)):
            value = getattr(self, name)
            if value not in choices:
                raise ParameterError(name, value, "must be one of " + ", ".join(repr(c) for c in choices))
        for v in VARIABLES:
            if v.get("type", "real") == "real":
                value = getattr(self, v["name"])
                if not math.isfinite(value):
                    raise ParameterError(v["name"], value, "must be a finite number")
        if self.kt_source == "given":
            if self.T <= 0.0:
                raise ParameterError("T", self.T, "the Nomoto time constant must be > 0")
            if self.K == 0.0:
                raise ParameterError("K", self.K, "the Nomoto gain must not be 0")
        for name in ("rudder_limit", "rudder_rate_limit"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if self.servo_time_constant < 0.0:
            raise ParameterError("servo_time_constant", self.servo_time_constant, "must be >= 0")
        if self.rudder_hold_interval < 0.0:
            raise ParameterError("rudder_hold_interval", self.rudder_hold_interval,
                                 "must be >= 0 (0 = no hold after the steering gear)")
        if self.max_internal_step <= 0.0:
            raise ParameterError("max_internal_step", self.max_internal_step, "must be > 0")
        if self.plant_model == "state_space" or self.kt_source == "clarke":
            self.particulars().validate()
        self._derive()
        if self.plant_model == "nomoto" and self.nonlinear_term == "listing" and \
                not 2.0 - self.nomoto_K * self.alpha > 0.0:
            raise ParameterError("alpha", self.alpha, "with the listing's term the linear damping "
                                 "2 - K alpha must be > 0 (else the ship is unstable)")
        if self.plant_model == "nomoto" and self.nonlinear_term == "text" and \
                not self.nomoto_K * self.alpha > 0.0:
            raise ParameterError("alpha", self.alpha, "with eq. 39 the linear damping K alpha must be > 0")
        if self.kt_source == "clarke" and not (self.nomoto_T > 0.0):
            raise ParameterError("ship particulars", self.nomoto_T,
                                 "Clarke's regressions give a non-positive T: the particulars describe an "
                                 "unstable or impossible ship")

    def _derive(self) -> None:
        """Quantities computed from the parameters (K, T in use; A, B)."""
        if self.kt_source == "clarke":
            ind = clarke.nomoto_indices(self.particulars())
            self.nomoto_K, self.nomoto_T = abs(float(ind.K)), float(ind.T)
        else:
            self.nomoto_K, self.nomoto_T = float(self.K), float(self.T)
        if self.plant_model == "state_space":
            A, B = clarke.state_space(self.particulars())
            # Clarke's N'delta < 0 turns to port for positive rudder; mirror to our convention.
            self._A, self._B = A.tolist(), (-B).tolist()
            ind = clarke.nomoto_indices(self.particulars())
            self.linearised_K, self.linearised_T = abs(float(ind.K)), float(ind.T)  # eq. 21
        else:
            self.linearised_K, self.linearised_T = linearised_nomoto(
                self.nomoto_K, self.nomoto_T, self.alpha, self.nonlinear_term)
        self._speed = float(self.particulars().speed)

    def warnings(self) -> list[str]:
        """Parameter combinations that are valid but probably not what the user wants."""
        found = []
        if self.plant_model == "nomoto" and self.nonlinear_term == "text" and \
                abs(self.alpha * self.nomoto_K - 1.0) > 0.5:
            found.append(
                f"nonlinear_term = 'text' with alpha = {self.alpha:g} and K = {self.nomoto_K:g}: eq. 39 "
                f"then has the linearised gain 1/alpha = {1 / self.alpha:.3g} 1/s and time constant "
                f"T/(K alpha) = {self.linearised_T:.3g} s (35 deg of rudder: "
                f"{math.degrees(self.linearised_K * 35 * DEG):.3g} deg/s); eq. 39 matches the linear "
                f"model only for alpha = 1/K = {1 / self.nomoto_K:.3g} (docs/paper-choices.md)")
        return found

    def on_parameters_changed(self) -> None:
        self._derive()

    # ------------------------------------------------------------------ dynamics
    def _rates(self):
        """The right-hand side for the inputs held over a step, specialised to the plant in use:
        ``f(v, r, psi, delta) -> (v', r', north', east')`` for a rudder angle ``delta`` (and
        psi' = r): the yaw dynamics of eq. 12 (state space) or eq. 37-42 (Nomoto), the planar
        kinematics with the current's drift (eq. 25 / 2.3.2)."""
        dist = self.disturbance_rudder
        U, current_north, current_east = self._speed, self.current_velocity_north, self.current_velocity_east
        cos, sin = math.cos, math.sin
        if self.plant_model == "state_space":
            (a11, a12), (a21, a22) = self._A
            b1, b2 = self._B

            def state_space(v, r, psi, delta):
                delta_total = delta + dist
                c, s = cos(psi), sin(psi)
                return (a11 * v + a12 * r + b1 * delta_total,  # eq. 12
                        a21 * v + a22 * r + b2 * delta_total,
                        U * c - v * s + current_north, U * s + v * c + current_east)
            return state_space
        yaw_acceleration = nomoto_yaw_acceleration_function(
            self.nomoto_K, self.nomoto_T, self.alpha, self.beta, self.nonlinear_term)  # eq. 37-42

        def nomoto(v, r, psi, delta):
            c, s = cos(psi), sin(psi)
            return (0.0, yaw_acceleration(r, delta + dist),
                    U * c - v * s + current_north, U * s + v * c + current_east)
        return nomoto

    def _order(self) -> float:
        return max(-self.rudder_limit, min(self.rudder_limit, self.rudder_order))

    def initialize(self, t0: float) -> None:
        self.validate()
        self._x = [0.0, float(self.initial_yaw_rate), float(self.initial_heading),
                   float(self.initial_north), float(self.initial_east)]
        self._delta = float(self.initial_rudder_angle)
        self._t0 = float(t0)
        self._next_k = 1
        self._held = self._delta  # the hold's sample at t0
        self.rudder_hold_samples = 1 if self.rudder_hold_interval > 0.0 else 0
        self._update_outputs()

    def step_refusal(self, h: float):
        """A step needing more than MAX_STEP_WORK RK4 steps and hold samples (protocol.py)."""
        ti = float(self.rudder_hold_interval)
        rate = 1.0 / self.max_internal_step + (1.0 / ti if ti > 0.0 else 0.0)  # per second
        return step_work_refusal(h, h * rate, "internal steps", 1.0 / rate)

    def advance(self, t: float, h: float) -> None:
        t, h = float(t), float(h)
        refusal = self.step_refusal(h)
        if refusal:
            raise ParameterError("step size", h, refusal)
        ti = float(self.rudder_hold_interval)
        if ti <= 0.0:
            self._integrate(h, held=None)
            self._update_outputs()
            return
        # Zero-order hold after the gear (listing): the ship sees the gear's output sampled at
        # t_k = t0 + k ti; the step is split at every sample inside it so each piece has one
        # held rudder. Instants within 1e-6 ti of the step end are taken at the end (hosts
        # that accumulate time drift by far less).
        tol = 1e-6 * ti
        t_end, now = t + h, t
        while True:
            t_k = self._t0 + self._next_k * ti  # from the integer count, never accumulated
            if t_k > t_end + tol:
                break
            seg = max(0.0, min(t_k, t_end) - now)
            if seg > 0.0:
                self._integrate(seg, held=self._held)
            now = max(now, min(t_k, t_end))
            self._held = self._delta  # sample the gear output at t_k
            self.rudder_hold_samples += 1
            self._next_k += 1
        if t_end - now > 0.0:
            self._integrate(t_end - now, held=self._held)
        self._update_outputs()

    def _integrate(self, h: float, held) -> None:
        """Advance the state by h with the order held; the dynamics see the gear's exact
        output (held is None) or the constant rudder ``held``."""
        if h <= 0.0:
            return
        n = max(1, math.ceil(h / self.max_internal_step - 1e-9))
        dt = h / n
        half, sixth = 0.5 * dt, dt / 6.0
        f = self._rates()
        order, rate_limit, time_constant = self._order(), self.rudder_rate_limit, self.servo_time_constant
        v, r, psi, north, east = self._x
        delta = self._delta
        for _ in range(n):  # classical RK4; the rudder is known exactly inside the step
            d_mid = rudder_after(delta, order, half, rate_limit, time_constant)
            d_end = rudder_after(delta, order, dt, rate_limit, time_constant)
            if held is None:
                s0, s_mid, s_end = delta, d_mid, d_end
            else:
                s0 = s_mid = s_end = held
            # the four stages, unrolled (tests/models/test_ship.py: the same bits as the vector
            # form x + c dt k): psi' = r, and no rate depends on north or east, so the stages
            # need only v, r and psi
            dv1, dr1, dn1, de1 = f(v, r, psi, s0)
            v2, r2, psi2 = v + half * dv1, r + half * dr1, psi + half * r
            dv2, dr2, dn2, de2 = f(v2, r2, psi2, s_mid)
            v3, r3, psi3 = v + half * dv2, r + half * dr2, psi + half * r2
            dv3, dr3, dn3, de3 = f(v3, r3, psi3, s_mid)
            v4, r4, psi4 = v + dt * dv3, r + dt * dr3, psi + dt * r3
            dv4, dr4, dn4, de4 = f(v4, r4, psi4, s_end)
            v, r, psi, north, east = (v + sixth * (dv1 + 2.0 * dv2 + 2.0 * dv3 + dv4),
                                      r + sixth * (dr1 + 2.0 * dr2 + 2.0 * dr3 + dr4),
                                      psi + sixth * (r + 2.0 * r2 + 2.0 * r3 + r4),
                                      north + sixth * (dn1 + 2.0 * dn2 + 2.0 * dn3 + dn4),
                                      east + sixth * (de1 + 2.0 * de2 + 2.0 * de3 + de4))
            delta = d_end
        self._x, self._delta = [v, r, psi, north, east], delta

    def refresh_outputs(self) -> None:
        """The outputs that follow the inputs within a step (DIRECT_FEEDTHROUGH), after the inputs
        were set; every other output depends on the state (and fixed parameters) only and was
        computed when the state last changed (initialize, advance, set_state)."""
        self.heading_measured = self.heading + self.heading_disturbance
        self.rudder_rate = rudder_rate(self._delta, self._order(), self.rudder_rate_limit, self.servo_time_constant)

    def _update_outputs(self) -> None:
        v, r, psi, north, east = self._x
        self.sway_velocity, self.yaw_rate, self.heading = float(v), float(r), float(psi)
        self.position_north, self.position_east = float(north), float(east)
        self.servo_angle = self._delta
        self.rudder_angle = self._held if self.rudder_hold_interval > 0.0 else self._delta
        self.refresh_outputs()

    # ------------------------------------------------------------------ state
    def get_state(self) -> dict:
        return {"x": [float(a) for a in self._x], "delta": float(self._delta),
                "held": float(self._held), "t0": self._t0, "next_k": self._next_k,
                "hold_samples": int(self.rudder_hold_samples)}

    def set_state(self, state: dict) -> None:
        self._x = [float(a) for a in state["x"]]
        self._delta = float(state["delta"])
        self._held = float(state.get("held", self._delta))
        self._t0 = float(state.get("t0", 0.0))
        self._next_k = int(state.get("next_k", 1))
        self.rudder_hold_samples = int(state.get("hold_samples", 0))
        self._derive()
        self._update_outputs()
