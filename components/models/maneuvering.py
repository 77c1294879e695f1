"""A 3-DOF (surge, sway, yaw) MMG maneuvering ship with speed loss: the pure model
that ShipManeuvering.fmu wraps (no FMI here; the protocol of ``protocol.py``).

Equations (Yasukawa & Yoshimura 2015, "YY2015", eq. 4-5), at midship, x forward,
y to starboard, r > 0 turning to starboard, positive rudder turns to starboard (as
ShipPlant), velocities through the water:

    (m + m_x) u' - (m + m_y) v r - x_G m r^2          = X_H + X_R + X_P + X_ext
    (m + m_y) v' + (m x_G - Y_r.) r' + (m + m_x) u r    = Y_H + Y_R + Y_ext
    (m x_G - N_v.) v' + (I_zG + x_G^2 m + J_z) r' + x_G m u r = N_H + N_R + N_ext

(the cross added masses Y_r., N_v. are Clarke's, the paper's eq. 6; YY2015 drops them).

* Hull (YY2015 eq. 7-8 with Kijima et al. 1990's terms), v' = v/U, r' = r L/U:
  X'_H = -R'_0 + X'_vv v'^2 + X'_vr v' r' + X'_rr r'^2 + X'_vvvv v'^4
  Y'_H = Y'_v v' + Y'_r r' + Y'_v|v| v'|v'| + Y'_r|r| r'|r'| + Y'_vvr v'^2 r' + Y'_vrr v' r'^2
  N'_H = N'_v v' + N'_r r' + N'_r|r| r'|r'| + N'_vvr v'^2 r' + N'_vrr v' r'^2
  (linear terms: Clarke, paper eq. 9; nonlinear: Kijima 1990; see maneuvering_coefficients).
* Propeller (YY2015 eq. 9-13): X_P = (1 - t_P) rho n^2 D_P^4 K_T(J_P),
  J_P = u (1 - w_P) / (n D_P), (1 - w_P) = (1 - w_P0)[1 + (1 - exp(-C1 |beta_P|))(C2 - 1)],
  beta_P = beta - x'_P r'. ``propulsion = "fixed_rpm"``: n constant, the value that
  balances the straight-course resistance at the approach speed (an engine at constant
  rpm, as in a turning trial); ``"fixed_thrust"``: the thrust stays at that value and n
  follows from it.
* Rudder (YY2015 eq. 14-24): X_R = -(1 - t_R) F_N sin d, Y_R = -(1 + a_H) F_N cos d,
  N_R = -(x_R + a_H x_H) F_N cos d, F_N = 0.5 rho A_R U_R^2 f_a sin a_R,
  f_a = 6.13 Lambda / (Lambda + 2.25), a_R = d - atan(v_R / u_R), v_R = U gamma_R beta_R,
  beta_R = beta - l'_R r', u_R = eps u (1 - w_P) sqrt(eta {1 + kappa (sqrt(1 + 8 K_T /
  (pi J_P^2)) - 1)}^2 + 1 - eta), eta = D_P / H_R.
* Steering gear: ShipPlant's (``steering_gear.py``): limit and rate, exact for a held
  order; the rudder seen by the flow is rudder_angle + disturbance_rudder.
* External loads: the Disturbances FMU's wind_force_x/y, wind_yaw_moment and
  wave_yaw_moment (inputs, N and N.m), and the current velocity (north/east, m/s):
  the hydrodynamics see the velocity through the water, the position moves with it
  plus the current (exact for a uniform steady current). The Disturbances FMU's
  current *forces* are not inputs here (they would count the current twice).

Calibration: two factors were fitted to the starboard turning trial (Table 3.2) by
least squares (``tools/maneuvering_calibration.py``, docs/maneuvering.md):
``yaw_damping_factor`` multiplies Kijima's nonlinear yaw damping N'_r|r| (the linear
derivatives, and so the straight-course stability, stay Clarke's), and
``rudder_lift_factor`` multiplies the rudder normal force F_N. Everything else comes
from the particulars or from YY2015's reference values. Table 3.2's "Turning Circle
Diameter" 633.36 m has two readings, hence two fits (``calibration``): the table's
label, the *steady* turning diameter (default: the trial's own times and speeds give a
steady diameter near 633 m but a tactical one near 750 m), or the text's "horizontal
tactical diameter 3.35 L".

Integration: classical RK4 on an internal grid of at most ``max_internal_step``;
host steps are split into equal parts, so results depend on the communication step
only through how often the inputs change.
"""
from __future__ import annotations

import math

from . import clarke, ship
from . import maneuvering_coefficients as mc
from .errors import ParameterError
from .protocol import step_work_refusal
from .steering_gear import rudder_after, rudder_rate

DEG = math.pi / 180.0
KNOT = clarke.KNOT
LOADING_CONDITIONS = ("ballast", "full_load")
PROPULSION = ("fixed_rpm", "fixed_thrust")
_PRESET = {"ballast": clarke.YUPENG_BALLAST, "full_load": clarke.YUPENG_FULL_LOAD}

# Fitted to the starboard turning trial, Table 3.2 (tools/maneuvering_calibration.py), per
# reading of its "Turning Circle Diameter"; "none" = nothing fitted. yaw_damping_factor
# multiplies N'_r|r| = -0.0805 + 8.6092 (Cb B/L)^2 - 36.9816 (Cb B/L)^3 (Kijima 1990, as
# maneuvering_coefficients.py; ballast -0.0331).
FITTED = {
    "steady_diameter": dict(yaw_damping_factor=1.1609, rudder_lift_factor=0.6307),
    "tactical_diameter": dict(yaw_damping_factor=0.8421, rudder_lift_factor=0.6109),
    "none": dict(yaw_damping_factor=1.0, rudder_lift_factor=1.0),
}
CALIBRATIONS = tuple(FITTED)

_K = mc.KVLCC2


def _shipplant(*names) -> list[dict]:
    """ShipPlant's entries for the variables both ships share (same name, unit, meaning)."""
    table = {v["name"]: v for v in ship.VARIABLES}
    return [dict(table[name]) for name in names]


VARIABLES = [
    dict(name="loading_condition", kind="parameter", type="string", start="ballast", variability="fixed",
         choices=LOADING_CONDITIONS,
         description="Yupeng particulars of Table 3.1: 'ballast' (the turning trial's, 17.26 kn) or "
                     "'full_load' (17.5 kn)"),
    dict(name="length", kind="parameter", unit="m", start=189.0, variability="fixed", min=1.0,
         description="Length between perpendiculars L; the other particulars of the loading condition "
                     "are scaled geometrically with L/189 m (displacement with (L/189)^3, speed with "
                     "sqrt(L/189), Froude scaling)"),
    dict(name="linear_derivatives", kind="parameter", type="string", start="hull", variability="fixed",
         choices=mc.LINEAR_DERIVATIVES,
         description="Clarke's linear derivatives (eq. 9): 'hull' = without the eq. 10 rudder/propeller "
                     "corrections (the MMG rudder model supplies those forces); 'corrected' = with them "
                     "(counts the rudder's contribution twice, for comparison)"),
    dict(name="propulsion", kind="parameter", type="string", start="fixed_rpm", variability="fixed",
         choices=PROPULSION,
         description="'fixed_rpm': propeller speed constant at the self-propulsion point of the approach "
                     "speed (as in a trial); 'fixed_thrust': thrust constant at the straight-course "
                     "resistance of the approach speed"),
    dict(name="approach_speed", kind="parameter", unit="m/s", start=-1.0, variability="fixed",
         description="Initial surge speed and the speed the propulsion is set for; negative = the "
                     "loading condition's service speed (ballast 17.26 kn, full load 17.5 kn)"),
    dict(name="resistance_coefficient", kind="parameter", unit="1", start=-1.0, variability="fixed",
         description="R'_0 = R_0 / (0.5 rho L d U^2); negative = ITTC-1957 friction with form factor "
                     "1.2 and C_A = 0.0004 on Mumford's wetted surface"),
    dict(name="propeller_diameter", kind="parameter", unit="m", start=-1.0, variability="fixed",
         description="Propeller diameter D_P; negative = 5.6 m x L / 189 m (an estimate for the Yupeng: "
                     "the paper gives none)"),
    dict(name="rudder_aspect_ratio", kind="parameter", unit="1", start=1.5, variability="fixed", min=0.1,
         description="Rudder aspect ratio Lambda = H_R^2 / A_R (estimate); A_R is Table 3.1's"),
    dict(name="calibration", kind="parameter", type="string", start="steady_diameter", variability="fixed",
         choices=CALIBRATIONS,
         description="Which fit to the starboard trial (Table 3.2) sets the two factors below: "
                     "'steady_diameter' = its 633.36 m read as the steady turning diameter (the table's "
                     "label); 'tactical_diameter' = read as the tactical diameter (the text's 3.35 L); "
                     "'none' = both factors 1 (nothing fitted)"),
    dict(name="yaw_damping_factor", kind="parameter", unit="1", start=-1.0, variability="fixed", max=20.0,
         description="Factor on Kijima's nonlinear yaw damping N'_r|r|; negative = the value of the "
                     "chosen calibration (docs/maneuvering.md)"),
    dict(name="rudder_lift_factor", kind="parameter", unit="1", start=-1.0, variability="fixed", max=20.0,
         description="Factor on the rudder normal force F_N; negative = the value of the chosen calibration"),
    # steering gear, initial state and integration: ShipPlant's
    *_shipplant("rudder_limit", "rudder_rate_limit", "servo_time_constant", "initial_heading",
                "initial_north", "initial_east", "max_internal_step"),
    # inputs
    *_shipplant("rudder_order", "heading_disturbance"),
    dict(name="disturbance_rudder", kind="input", unit="rad", start=0.0,
         description="Equivalent disturbance rudder angle (Disturbances' disturbance_rudder), added to the "
                     "rudder angle the flow sees; leave 0 when the loads below are connected"),
    dict(name="wind_force_x", kind="input", unit="N", start=0.0,
         description="Wind surge force, forward positive (Disturbances' wind_force_x)"),
    dict(name="wind_force_y", kind="input", unit="N", start=0.0,
         description="Wind sway force, to starboard positive (Disturbances' wind_force_y)"),
    dict(name="wind_yaw_moment", kind="input", unit="N.m", start=0.0,
         description="Wind yaw moment, to starboard positive (Disturbances' wind_yaw_moment)"),
    dict(name="wave_yaw_moment", kind="input", unit="N.m", start=0.0,
         description="Wave yaw moment (Disturbances' wave_yaw_moment, eq. 35)"),
    dict(name="current_velocity_north", kind="input", unit="m/s", start=0.0,
         description="Current velocity, north component (the hydrodynamics see the velocity through "
                     "the water)"),
    dict(name="current_velocity_east", kind="input", unit="m/s", start=0.0,
         description="Current velocity, east component"),
    # outputs
    *_shipplant("heading", "heading_measured", "yaw_rate", "rudder_angle", "rudder_rate", "position_north",
                "position_east"),
    dict(name="surge_speed", kind="output", unit="m/s", start=0.0,
         description="Surge velocity u through the water (at midship)"),
    dict(name="sway_velocity", kind="output", unit="m/s", start=0.0,
         description="Sway velocity v through the water at midship, to starboard positive"),
    dict(name="speed", kind="output", unit="m/s", start=0.0,
         description="Speed through the water U = sqrt(u^2 + v^2)"),
    dict(name="drift_angle", kind="output", unit="rad", start=0.0,
         description="Drift angle beta = atan2(-v, u) at midship"),
    dict(name="propeller_speed", kind="output", unit="1/s", start=0.0,
         description="Propeller revolutions n (rev/s)"),
    dict(name="thrust", kind="output", unit="N", start=0.0, description="Effective thrust X_P"),
    dict(name="rudder_normal_force", kind="output", unit="N", start=0.0,
         description="Rudder normal force F_N"),
    dict(name="service_speed", kind="calculated", unit="m/s", start=17.26 * KNOT, variability="tunable",
         description="Approach speed in use"),
    dict(name="nomoto_K", kind="calculated", unit="1/s", start=0.0, variability="tunable",
         description="Nomoto K of the model linearised on the straight course at the approach speed"),
    dict(name="nomoto_T", kind="calculated", unit="s", start=0.0, variability="tunable",
         description="Nomoto T of the linearised model (eq. 21 applied to it)"),
]

# Outputs that depend directly on inputs (FMI ModelStructure; fmi-pitfalls item 25).
DIRECT_FEEDTHROUGH = {"heading_measured": ["heading_disturbance"], "rudder_rate": ["rudder_order"],
                      "rudder_normal_force": ["disturbance_rudder"]}


class ShipManeuvering:
    """Steering gear + MMG 3-DOF dynamics + kinematics."""

    VARIABLES = VARIABLES
    DIRECT_FEEDTHROUGH = DIRECT_FEEDTHROUGH

    def __init__(self):
        for v in VARIABLES:
            setattr(self, v["name"], v["start"])
        self._x = [0.0] * 6  # u, v, r, psi, north, east
        self._delta = 0.0
        self._derived = None

    # ------------------------------------------------------------------ parameters
    def particulars(self) -> clarke.ShipParticulars:
        if self.loading_condition not in _PRESET:
            raise ParameterError("loading_condition", self.loading_condition,
                                 "must be one of " + ", ".join(repr(c) for c in LOADING_CONDITIONS))
        base = _PRESET[self.loading_condition]
        s = float(self.length) / base.length
        speed = base.speed * math.sqrt(s) if self.approach_speed < 0.0 else float(self.approach_speed)
        return clarke.ShipParticulars(
            length=base.length * s, breadth=base.breadth * s, draft=base.draft * s,
            block_coefficient=base.block_coefficient, displacement=base.displacement * s ** 3,
            xc=base.xc * s, rudder_area=base.rudder_area * s * s, speed=speed)

    def validate(self) -> None:
        for name, choices in (("loading_condition", LOADING_CONDITIONS), ("propulsion", PROPULSION),
                              ("calibration", CALIBRATIONS),
                              ("linear_derivatives", mc.LINEAR_DERIVATIVES)):
            value = getattr(self, name)
            if value not in choices:
                raise ParameterError(name, value, "must be one of " + ", ".join(repr(c) for c in choices))
        for v in VARIABLES:
            if v.get("type", "real") == "real":
                value = getattr(self, v["name"])
                if not math.isfinite(value):
                    raise ParameterError(v["name"], value, "must be a finite number")
                if "min" in v and value < v["min"]:
                    raise ParameterError(v["name"], value, f"must be >= {v['min']}")
                if "max" in v and value > v["max"]:
                    raise ParameterError(v["name"], value, f"must be <= {v['max']}")
        if self.approach_speed == 0.0 or self.approach_speed > 30.0:
            raise ParameterError("approach_speed", self.approach_speed,
                                 "must be > 0 and <= 30 m/s (58 kn), or negative for the service speed")
        for name in ("yaw_damping_factor", "rudder_lift_factor"):
            if 0.0 <= getattr(self, name) < 0.05:
                raise ParameterError(name, getattr(self, name), "must be >= 0.05, or negative for the "
                                     "calibration's value")
        if self.resistance_coefficient == 0.0 or self.resistance_coefficient > 1.0:
            raise ParameterError("resistance_coefficient", self.resistance_coefficient,
                                 "must be > 0 and <= 1, or negative for the ITTC-1957 estimate")
        for name in ("rudder_limit", "rudder_rate_limit"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if self.rudder_limit > 60.0 * DEG:
            raise ParameterError("rudder_limit", self.rudder_limit, "must be <= 60 deg (1.047 rad)")
        if self.servo_time_constant < 0.0:
            raise ParameterError("servo_time_constant", self.servo_time_constant, "must be >= 0")
        if self.max_internal_step <= 0.0 or self.max_internal_step > 1.0:
            raise ParameterError("max_internal_step", self.max_internal_step, "must be > 0 and <= 1 s")
        if 0.0 <= self.propeller_diameter < 0.01 or self.propeller_diameter >= self.particulars().draft * 1.5:
            raise ParameterError("propeller_diameter", self.propeller_diameter,
                                 f"must be >= 0.01 m and smaller than 1.5 drafts "
                                 f"({1.5 * self.particulars().draft:.3g} m), or negative for the estimate")
        self._derive()

    def _derive(self) -> None:
        p = self.particulars()
        R0 = None if self.resistance_coefficient < 0.0 else float(self.resistance_coefficient)
        h = mc.hull_coefficients(p, self.linear_derivatives, R0)
        L, d, U0 = p.length, p.draft, p.speed
        rho = mc.RHO
        q = 0.5 * rho * L * d  # force scale without U^2
        m = h.m * q * L
        D = float(self.propeller_diameter) if self.propeller_diameter > 0.0 else 5.6 * L / 189.0
        A_R = p.rudder_area
        lam = float(self.rudder_aspect_ratio)
        H_R = math.sqrt(lam * A_R)
        f_alpha = 6.13 * lam / (lam + 2.25)
        # self-propulsion at the approach speed, straight course: X_P = R_0 (w_P = w_P0)
        R_0 = h.R_0 * q * U0 * U0
        thrust = R_0
        n = _revolutions(thrust, U0 * (1.0 - _K["w_P0"]), D, rho)
        M = dict(
            L=L, d=d, U0=U0, rho=rho, q=q, m=m, D=D, A_R=A_R, f_alpha=f_alpha,
            eta=min(1.0, D / H_R), n=n, thrust=thrust,
            m_x=h.m_x * q * L, m_y=h.m_y * q * L, J_z=h.J_z * q * L ** 3,
            Izz=h.I_zG * q * L ** 3, x_G=h.x_G * L, Y_rdot=h.Y_rdot * q * L * L, N_vdot=h.N_vdot * q * L * L,
            h=h, N_rar=h.N_rar * self.factor("yaw_damping_factor"), lift=self.factor("rudder_lift_factor"))
        a = m + M["m_y"]
        b = m * M["x_G"] - M["Y_rdot"]
        c = m * M["x_G"] - M["N_vdot"]
        e = M["Izz"] + M["x_G"] ** 2 * m + M["J_z"]
        M["det"] = a * e - b * c
        M["a"], M["b"], M["c"], M["e"] = a, b, c, e
        if not M["det"] > 0.0:
            raise ParameterError("length", self.length, "the particulars give a singular mass matrix")
        self._derived = M
        self.service_speed = U0
        self.nomoto_K, self.nomoto_T = self._linear_nomoto()

    def factor(self, name: str) -> float:
        """A calibration factor in use: the parameter, or the chosen calibration's value."""
        value = float(getattr(self, name))
        return FITTED[self.calibration][name] if value < 0.0 else value

    def _linear_nomoto(self) -> tuple[float, float]:
        """K and T (eq. 21) of the (v, r) dynamics linearised at the approach: central
        differences (gamma_R, C2 switch with the sign of the drift: the two sides average)."""
        U0 = self._derived["U0"]

        def f(v, r, dl):
            du, dv, dr, *_ = self._derivatives((U0, v, r, 0.0, 0.0, 0.0), dl, (0.0,) * 5)
            return dv, dr

        def slope(e, k):
            x = [0.0, 0.0, 0.0]
            x[k] = e
            plus = f(*x)
            x[k] = -e
            minus = f(*x)
            return [(a - b) / (2.0 * e) for a, b in zip(plus, minus)]

        (a11, a21), (a12, a22), (b11, b21) = slope(1e-4, 0), slope(1e-6, 1), slope(1e-4, 2)
        det = a11 * a22 - a12 * a21
        zero = b11 * a21 - b21 * a11
        if det == 0.0 or zero == 0.0:
            return math.nan, math.nan
        return zero / det, -(a11 + a22) / det - b21 / zero

    def warnings(self) -> list[str]:
        return []

    def on_parameters_changed(self) -> None:
        self._derive()

    # ------------------------------------------------------------------ dynamics
    def forces(self, u: float, v: float, r: float, delta: float) -> dict:
        """Hull, propeller and rudder forces [N, N.m] at the state, through the water."""
        M, h, K = self._derived, self._derived["h"], _K
        L, q, rho, D = M["L"], M["q"], M["rho"], M["D"]
        U2 = u * u + v * v
        U = math.sqrt(U2)
        if U < 1e-6:
            vp = rp = beta = 0.0
        else:
            vp, rp = v / U, r * L / U
            beta = math.atan2(-v, u)
        # hull (YY2015 eq. 7-8, Kijima 1990 terms)
        X_H = q * U2 * (-h.R_0 + h.X_vv * vp * vp + h.X_vr * vp * rp + h.X_rr * rp * rp
                        + h.X_vvvv * vp ** 4)
        Y_H = q * U2 * (h.Y_v * vp + h.Y_r * rp + h.Y_vav * vp * abs(vp) + h.Y_rar * rp * abs(rp)
                        + h.Y_vvr * vp * vp * rp + h.Y_vrr * vp * rp * rp)
        N_H = q * L * U2 * (h.N_v * vp + h.N_r * rp + M["N_rar"] * rp * abs(rp)
                            + h.N_vvr * vp * vp * rp + h.N_vrr * vp * rp * rp)
        # propeller (YY2015 eq. 9-13)
        beta_P = beta - K["x_P"] * rp
        C2 = K["C2_plus"] if beta_P > 0.0 else K["C2_minus"]
        one_w = (1.0 - K["w_P0"]) * (1.0 + (1.0 - math.exp(-K["C1"] * abs(beta_P))) * (C2 - 1.0))
        ua = max(u, 0.0) * one_w
        if self.propulsion == "fixed_rpm":
            n = M["n"]
        else:
            n = _revolutions(M["thrust"], ua, D, rho)
        J = ua / (n * D) if n > 0.0 else 0.0
        K_T = K["k0"] + K["k1"] * J + K["k2"] * J * J
        X_P = (1.0 - K["t_P"]) * rho * n * n * D ** 4 * K_T
        # rudder (YY2015 eq. 14-24)
        beta_R = beta - K["l_R"] * rp
        gamma = K["gamma_R_plus"] if beta_R > 0.0 else K["gamma_R_minus"]
        v_R = U * gamma * beta_R
        if J > 1e-9 and K_T > 0.0:
            slip = 1.0 + K["kappa"] * (math.sqrt(1.0 + 8.0 * K_T / (math.pi * J * J)) - 1.0)
        else:
            slip = 1.0 + K["kappa"] * (math.sqrt(1.0 + 8.0 * max(K_T, 0.0) / math.pi) - 1.0) if n > 0 else 1.0
        eta = M["eta"]
        u_R = K["epsilon"] * ua * math.sqrt(eta * slip * slip + 1.0 - eta)
        alpha_R = delta - math.atan2(v_R, u_R) if u_R > 0.0 else delta
        F_N = M["lift"] * 0.5 * rho * M["A_R"] * (u_R * u_R + v_R * v_R) * M["f_alpha"] * math.sin(alpha_R)
        cd, sd = math.cos(delta), math.sin(delta)
        X_R = -(1.0 - K["t_R"]) * F_N * sd
        Y_R = -(1.0 + K["a_H"]) * F_N * cd
        N_R = -(K["x_R"] + K["a_H"] * K["x_H"]) * L * F_N * cd
        return dict(X_H=X_H, Y_H=Y_H, N_H=N_H, X_P=X_P, X_R=X_R, Y_R=Y_R, N_R=N_R, F_N=F_N, n=n)

    def _derivatives(self, x, delta, ext):
        u, v, r, psi = x[0], x[1], x[2], x[3]
        Xw, Yw, Nw, cn, ce = ext[0], ext[1], ext[2], ext[3], ext[4]
        M = self._derived
        F = self.forces(u, v, r, delta)
        m, xG = M["m"], M["x_G"]
        X = F["X_H"] + F["X_R"] + F["X_P"] + Xw + (m + M["m_y"]) * v * r + xG * m * r * r
        Y = F["Y_H"] + F["Y_R"] + Yw - (m + M["m_x"]) * u * r
        N = F["N_H"] + F["N_R"] + Nw - xG * m * u * r
        du = X / (m + M["m_x"])
        dv = (M["e"] * Y - M["b"] * N) / M["det"]
        dr = (M["a"] * N - M["c"] * Y) / M["det"]
        c, s = math.cos(psi), math.sin(psi)
        return (du, dv, dr, r, u * c - v * s + cn, u * s + v * c + ce)

    def _external(self) -> tuple:
        return (float(self.wind_force_x), float(self.wind_force_y),
                float(self.wind_yaw_moment) + float(self.wave_yaw_moment),
                float(self.current_velocity_north), float(self.current_velocity_east))

    def _order(self) -> float:
        return max(-self.rudder_limit, min(self.rudder_limit, self.rudder_order))

    def _rudder(self, delta0: float, dt: float) -> float:
        return rudder_after(delta0, self._order(), dt, self.rudder_rate_limit, self.servo_time_constant)

    # ------------------------------------------------------------------ protocol
    def initialize(self, t0: float) -> None:
        self.validate()
        U0 = self._derived["U0"]
        self._x = [U0, 0.0, 0.0, float(self.initial_heading), float(self.initial_north),
                   float(self.initial_east)]
        self._delta = 0.0
        self._update_outputs()

    def step_refusal(self, h: float):
        """A step needing more than MAX_STEP_WORK RK4 steps (protocol.py)."""
        return step_work_refusal(h, h / self.max_internal_step, "internal steps", self.max_internal_step)

    def advance(self, t: float, h: float) -> None:
        refusal = self.step_refusal(h)
        if refusal:
            raise ParameterError("step size", h, refusal)
        n = max(1, math.ceil(h / self.max_internal_step - 1e-9))
        dt = h / n
        x, delta = tuple(self._x), self._delta
        half, sixth = 0.5 * dt, dt / 6.0
        ext = self._external()
        dist = float(self.disturbance_rudder)
        for _ in range(n):  # classical RK4; the rudder is known exactly inside the step
            d_mid = self._rudder(delta, half)
            d_end = self._rudder(delta, dt)
            k1 = self._derivatives(x, delta + dist, ext)
            k2 = self._derivatives([a + half * b for a, b in zip(x, k1)], d_mid + dist, ext)
            k3 = self._derivatives([a + half * b for a, b in zip(x, k2)], d_mid + dist, ext)
            k4 = self._derivatives([a + dt * b for a, b in zip(x, k3)], d_end + dist, ext)
            x = tuple(a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
            delta = d_end
        if not all(math.isfinite(a) for a in x):
            raise ParameterError("state", x, "the integration diverged (non-finite state); check the "
                                 "inputs and parameters")
        self._x, self._delta = list(x), delta
        self._update_outputs()

    def refresh_outputs(self) -> None:
        self._update_outputs()

    def _update_outputs(self) -> None:
        u, v, r, psi, north, east = (float(a) for a in self._x)
        self.surge_speed, self.sway_velocity, self.yaw_rate, self.heading = u, v, r, psi
        self.position_north, self.position_east = north, east
        self.speed = math.hypot(u, v)
        self.drift_angle = math.atan2(-v, u) if self.speed > 0.0 else 0.0
        self.heading_measured = psi + self.heading_disturbance
        self.rudder_angle = self._delta
        self.rudder_rate = rudder_rate(self._delta, self._order(), self.rudder_rate_limit,
                                       self.servo_time_constant)
        if self._derived is not None:
            F = self.forces(u, v, r, self._delta + float(self.disturbance_rudder))
            self.propeller_speed, self.thrust, self.rudder_normal_force = F["n"], F["X_P"], F["F_N"]

    # ------------------------------------------------------------------ state
    def get_state(self) -> dict:
        return {"x": [float(a) for a in self._x], "delta": float(self._delta)}

    def set_state(self, state: dict) -> None:
        self._x = [float(a) for a in state["x"]]
        self._delta = float(state["delta"])
        self._derive()
        self._update_outputs()


def _revolutions(thrust: float, ua: float, D: float, rho: float) -> float:
    """n > 0 with (1 - t_P) rho n^2 D^4 K_T(ua / (n D)) = thrust (a quadratic in n)."""
    k0, k1, k2 = _K["k0"], _K["k1"], _K["k2"]
    rhs = thrust / ((1.0 - _K["t_P"]) * rho)
    # k0 D^4 n^2 + k1 D^3 ua n + k2 D^2 ua^2 - rhs = 0
    A, B, C = k0 * D ** 4, k1 * D ** 3 * ua, k2 * D * D * ua * ua - rhs
    disc = B * B - 4.0 * A * C
    return (-B + math.sqrt(max(disc, 0.0))) / (2.0 * A)
