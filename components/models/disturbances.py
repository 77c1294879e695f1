"""Wind, wave and current disturbances of the course-keeping loop, as one model.

Follows :mod:`components.models.protocol`. All attributes are SI, angles in radians.
Directions are compass angles, clockwise from north: ``wind_direction`` and
``wave_direction`` are where the wind / waves come FROM (meteorological), while
``current_direction`` is where the current flows TOWARDS (oceanographic), as usual.

Paper mapping (MSc paper, section 2.3 and chapter 5, Simulink listing "backstep56"):

* ``wind_model = "equivalent_rudder"`` (default, chapter 5): constant equivalent rudder
  (text 0.95 deg, listing "stationary wind1" 3*3.14/180 rad) plus gusts as
  band-limited white noise (listing "random wind1": Cov 1e-4, Ts 0.5), both added to
  the rudder at the plant input -> ``disturbance_rudder``.
* ``wind_model = "force_model"``: eq. 23 loads from the relative wind plus eq. 24 gust
  moment (std ``sigma_N``, held for ``gust_sample_time``); the yaw moment becomes an
  equivalent rudder ``N / |N_delta|`` (eq. 36 with ``k = 0.375 rho L`` by default).
* ``wave_model = "filter"`` (default, eq. 54-55): the 2nd-order wave filter driven by
  band-limited white noise (listing: Cov 1e-5, Ts 0.5); its output is
  ``heading_disturbance``, added to the measured heading as in the listing ("Sum8").
  ``wave_filter_tuning = "sea_state"`` (an option; the paper's filter ignores the sea state)
  moves eq. 55's coefficients to the sea state's H13 along the ITTC spectrum (wave_filter.py).
* ``wave_model = "spectral"`` (eq. 26-36): equal-energy components of the ITTC or
  China coastal spectrum; elevation, yaw moment (eq. 35) and its equivalent rudder
  (eq. 36), which is added to ``disturbance_rudder``.
* Current (eq. 25): loads from the current relative to the heading and the velocity
  components (outputs for kinematic plants); the moment's equivalent rudder is added
  to ``disturbance_rudder`` only with ``current_moment_in_rudder`` (off by default, so
  that a plant using the velocity does not count the current twice).

Random streams: ``gust_seed`` (default ``seed``) drives the gusts, ``wave_seed``
(default ``seed + 1``) drives the wave-filter noise or the spectral phases. The listing
uses the same seed (23341) for both; set ``gust_seed = wave_seed`` to reproduce that
(identical standard-normal sequences). Noise runs on its own clock from the
``t0`` of :meth:`initialize`, so results do not depend on the host step.

The sea during a run: ``sea_state`` and ``significant_wave_height`` (Table 2.1 -> H13) are
tunable; a change is seen by the next :meth:`advance`, which re-derives the wave model from
the step's start on (``SpectralWaves.retune``: the ITTC components' frequencies and
amplitudes, eq. 33-34; ``WaveFilter.retune``: the ``"sea_state"`` filter's coefficients).
Nothing is re-drawn: the spectral phases and the noise streams are the ones drawn from the
seeds at initialization, and the components' phases / the filter's state run on from
their values at the change, so the same change at the same tick gives the same run. With
the China coastal spectrum a ``wind_speed`` change does the same (eq. 32). A change the
chosen wave model does not use is reported by :meth:`step_warning` (logged by the FMU).

Default windage areas (the paper gives none) are estimates for the 189 m ship:
lateral ~ 189 m x 8 m freeboard + 30 m x 15 m superstructure ~ 2000 m^2, frontal
~ 27.8 m x 8 m + 20 m x 12 m ~ 450 m^2. With them the force model at the chapter-5
condition (Beaufort 6 = 12.3 m/s from 100 deg, course 50 deg, 17.5 kn) gives a mean
equivalent rudder of -0.94 deg, i.e. the text's 0.95 deg in magnitude (the sign follows
this module's convention: positive = yaw to starboard).
"""
from __future__ import annotations

import math

from . import current as current_mod
from . import wave_filter as wave_filter_mod
from . import waves as waves_mod
from . import wind as wind_mod
from .errors import ParameterError
from .noise import BandLimitedWhiteNoise
from .protocol import step_work_refusal
from .wave_filter import WaveFilter

KNOT = 1852.0 / 3600.0

WIND_MODELS = ("equivalent_rudder", "force_model", "off")
WAVE_MODELS = ("filter", "spectral", "off")
WAVE_FREQUENCIES = ("encounter", "absolute")
WAVE_FILTER_TUNINGS = ("fixed", "sea_state")

_P, _I, _O = "parameter", "input", "output"

VARIABLES = [
    # --- wind
    dict(name="wind_model", kind=_P, unit="", start="equivalent_rudder",
         description="'equivalent_rudder' (chapter 5), 'force_model' (eq. 23-24) or 'off'"),
    dict(name="wind_equivalent_rudder", kind=_P, unit="rad", start=math.radians(-0.95),
         description="mean-wind equivalent rudder angle (text 0.95 deg for Beaufort 6 from 100 deg at "
                     "course 50 deg, no sign given; -0.95 deg = the sign the force model gives for that "
                     "wind in this convention; listing +3*3.14/180)"),
    dict(name="gust_covariance", kind=_P, unit="rad2.s", start=1e-4,
         description="gust noise power Cov of the band-limited white noise (sample var Cov/Ts)"),
    dict(name="gust_sample_time", kind=_P, unit="s", start=0.5,
         description="gust noise sample (hold) time Ts"),
    dict(name="wind_speed", kind=_P, unit="m/s", start=wind_mod.beaufort_wind_speed(6),
         description="true wind speed V_T (default Beaufort 6 midpoint, 12.3 m/s)"),
    dict(name="wind_direction", kind=_P, unit="rad", start=math.radians(100.0),
         description="direction the wind comes FROM, clockwise from north"),
    # --- waves
    dict(name="wave_model", kind=_P, unit="", start="filter",
         description="'filter' (eq. 54-55), 'spectral' (eq. 26-36) or 'off'"),
    dict(name="wave_filter_numerator", kind=_P, unit="", start="s",
         description="'s' (text eq. 55: Kw s/(...)) or 'constant' (listing: Kw/(...))"),
    dict(name="wave_noise_covariance", kind=_P, unit="1/s", start=1e-5,
         description="noise power Cov of the wave-filter input noise"),
    dict(name="wave_sample_time", kind=_P, unit="s", start=0.5,
         description="wave-filter input noise sample (hold) time Ts"),
    dict(name="wave_gain", kind=_P, unit="", start=0.4198,
         description="wave filter gain Kw (numerator coefficient)"),
    dict(name="wave_damping_coefficient", kind=_P, unit="1/s", start=0.3638,
         description="s^1 coefficient of the wave filter denominator (2 zeta w0)"),
    dict(name="wave_stiffness_coefficient", kind=_P, unit="1/s2", start=0.3675,
         description="s^0 coefficient of the wave filter denominator (w0^2)"),
    dict(name="wave_filter_tuning", kind=_P, unit="", start="fixed",
         description="'fixed' (eq. 55's coefficients as given; sea_state unused) or 'sea_state' (the "
                     "coefficients are eq. 55's at the ITTC H13 peaking at sqrt(wave_stiffness_coefficient), "
                     "4.29 m, moved to the sea state's H13 along the ITTC spectrum: w0 ~ H13^-1/2, "
                     "Kw ~ H13^3/4, output std ~ H13)"),
    dict(name="wave_spectrum", kind=_P, unit="", start="ittc",
         description="'ittc' single-parameter or 'china_coastal' (eq. 32, uses wind_speed)"),
    dict(name="sea_state", kind=_P, unit="", start=4, min=0, max=9,
         description="sea state class 0-9 (table 2.1, class-midpoint H13; class 9: 10 m); tunable: a "
                     "change takes effect at the next step (ITTC spectral components or the "
                     "'sea_state' wave filter re-derived, phases and noise kept)"),
    dict(name="significant_wave_height", kind=_P, unit="m", start=-1.0,
         description="H13 override for the ITTC spectrum and the 'sea_state' wave filter; negative (-1) = "
                     "from sea_state; tunable like sea_state"),
    dict(name="wave_direction", kind=_P, unit="rad", start=0.0,
         description="direction the waves come FROM, clockwise from north"),
    dict(name="wave_components", kind=_P, unit="", start=50,
         description="number N of equal-energy regular wave components (eq. 33-34)"),
    dict(name="wave_frequency", kind=_P, unit="", start="encounter",
         description="'encounter' (w - w^2 U cos(gamma)/g) or 'absolute' (text eq. 34)"),
    # --- current
    dict(name="current_speed", kind=_P, unit="m/s", start=0.0,
         description="current speed V_C"),
    dict(name="current_direction", kind=_P, unit="rad", start=0.0,
         description="direction the current flows TOWARDS, clockwise from north"),
    dict(name="current_moment_in_rudder", kind=_P, unit="", start=False, variability="fixed",
         description="add the eq. 25 current yaw moment (as an equivalent rudder) to disturbance_rudder; "
                     "off by default: a uniform current drifts a ship (current_velocity_* -> the plant's "
                     "kinematics) without turning it, and counting both would count the current twice"),
    # --- randomness
    dict(name="seed", kind=_P, unit="", start=23341,
         description="master seed (listing: 23341)"),
    dict(name="gust_seed", kind=_P, unit="", start=-1,
         description="seed of the gust noise; -1 = seed"),
    dict(name="wave_seed", kind=_P, unit="", start=-1,
         description="seed of the wave noise / spectral phases; -1 = seed + 1"),
    # --- ship
    dict(name="ship_length", kind=_P, unit="m", start=189.0,
         description="length between perpendiculars / waterline L"),
    dict(name="ship_breadth", kind=_P, unit="m", start=27.8, description="breadth B"),
    dict(name="ship_draft", kind=_P, unit="m", start=11.0, description="draft d"),
    dict(name="ship_speed", kind=_P, unit="m/s", start=17.5 * KNOT,
         description="ship speed V (17.5 kn); used for relative wind, encounter, eq. 36"),
    dict(name="rudder_area", kind=_P, unit="m2", start=38.0, description="rudder area A_r"),
    dict(name="rudder_moment_constant", kind=_P, unit="kg/m2", start=-1.0,
         description="eq. 36 constant k (N_r = 2 k A_r V^2 delta); -1 = 0.375 rho_water L"),
    dict(name="lateral_windage_area", kind=_P, unit="m2", start=2000.0,
         description="lateral projected area above water A_y = S_w (estimate, see docs)"),
    dict(name="frontal_windage_area", kind=_P, unit="m2", start=450.0,
         description="frontal projected area above water A_x (estimate, see docs)"),
    dict(name="rho_water", kind=_P, unit="kg/m3", start=1025.0, description="sea water density"),
    dict(name="rho_air", kind=_P, unit="kg/m3", start=1.225, description="air density"),
    # --- inputs
    dict(name="heading", kind=_I, unit="rad", start=0.0,
         description="ship heading psi, clockwise from north"),
    # --- outputs
    dict(name="disturbance_rudder", kind=_O, unit="rad", start=0.0,
         description="total equivalent rudder: wind + spectral waves + current (add to rudder)"),
    dict(name="heading_disturbance", kind=_O, unit="rad", start=0.0,
         description="wave-filter output, added to the measured heading (0 unless 'filter')"),
    dict(name="wind_rudder", kind=_O, unit="rad", start=0.0,
         description="wind part of disturbance_rudder (constant + gust, or force model)"),
    dict(name="wave_rudder", kind=_O, unit="rad", start=0.0,
         description="spectral-wave part of disturbance_rudder (eq. 36)"),
    dict(name="current_rudder", kind=_O, unit="rad", start=0.0,
         description="current part of disturbance_rudder"),
    dict(name="true_wind_speed", kind=_O, unit="m/s", start=0.0,
         description="true wind speed V_T (the parameter wind_speed, as a connectable signal)"),
    dict(name="true_wind_direction", kind=_O, unit="rad", start=0.0,
         description="direction the true wind comes FROM, clockwise from north (parameter wind_direction)"),
    dict(name="relative_wind_speed", kind=_O, unit="m/s", start=0.0,
         description="apparent wind speed V_r at the moving ship"),
    dict(name="relative_wind_angle", kind=_O, unit="rad", start=0.0,
         description="apparent wind comes from this angle, clockwise from the bow"),
    dict(name="wave_elevation", kind=_O, unit="m", start=0.0,
         description="wave elevation at the ship (spectral model; 0 otherwise)"),
    dict(name="wind_yaw_moment", kind=_O, unit="N.m", start=0.0,
         description="wind yaw moment (force model: eq. 23 + gust; else wind_rudder*|N_delta|)"),
    dict(name="wave_yaw_moment", kind=_O, unit="N.m", start=0.0,
         description="wave yaw moment eq. 35 (spectral model; 0 otherwise)"),
    dict(name="current_yaw_moment", kind=_O, unit="N.m", start=0.0,
         description="current yaw moment eq. 25"),
    dict(name="wind_force_x", kind=_O, unit="N", start=0.0,
         description="wind surge force eq. 23 (force model; 0 otherwise)"),
    dict(name="wind_force_y", kind=_O, unit="N", start=0.0,
         description="wind sway force eq. 23, + to starboard (force model; 0 otherwise)"),
    dict(name="current_force_x", kind=_O, unit="N", start=0.0, description="current surge force eq. 25"),
    dict(name="current_force_y", kind=_O, unit="N", start=0.0,
         description="current sway force eq. 25, + to starboard"),
    dict(name="current_velocity_north", kind=_O, unit="m/s", start=0.0,
         description="current velocity, north component"),
    dict(name="current_velocity_east", kind=_O, unit="m/s", start=0.0,
         description="current velocity, east component"),
]

_STRING_CHOICES = {
    "wind_model": WIND_MODELS,
    "wave_model": WAVE_MODELS,
    "wave_filter_numerator": ("s", "constant"),
    "wave_spectrum": waves_mod.SPECTRA,
    "wave_frequency": WAVE_FREQUENCIES,
    "wave_filter_tuning": WAVE_FILTER_TUNINGS,
}
_INTEGERS = ("sea_state", "wave_components", "seed", "gust_seed", "wave_seed")
_NONNEGATIVE = ("gust_covariance", "wind_speed", "wave_noise_covariance", "current_speed",
                "lateral_windage_area", "frontal_windage_area", "ship_speed")
_POSITIVE = ("gust_sample_time", "wave_sample_time", "ship_length", "ship_breadth",
             "ship_draft", "rudder_area", "rho_water", "rho_air",
             "wave_damping_coefficient", "wave_stiffness_coefficient")
# Parameters that shape the random processes and wave models built in initialize():
# fixed (settable until initialization ends), so that tuning them later cannot be a
# silent no-op. The others are read at every step and stay tunable; the sea (sea_state,
# significant_wave_height, and wind_speed for the China coastal spectrum) re-derives the
# wave model at the next step (Disturbances._retune_waves).
_BUILT_AT_INITIALIZATION = (
    "wind_model", "gust_covariance", "gust_sample_time", "wave_model", "wave_filter_numerator",
    "wave_noise_covariance", "wave_sample_time", "wave_gain", "wave_damping_coefficient",
    "wave_stiffness_coefficient", "wave_filter_tuning", "wave_spectrum",
    "wave_components", "wave_frequency", "seed", "gust_seed", "wave_seed")
for _v in VARIABLES:
    if _v["name"] in _BUILT_AT_INITIALIZATION:
        _v["variability"] = "fixed"
    if _v["name"] in _STRING_CHOICES:
        _v["choices"] = _STRING_CHOICES[_v["name"]]

_OUTPUTS = [v["name"] for v in VARIABLES if v["kind"] == _O]


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class Disturbances:
    """Wind + waves + current; see the module docstring and :data:`VARIABLES`."""

    VARIABLES = VARIABLES
    # every output is computed at the end of a step from the heading held over it: no
    # output depends directly on the input (no algebraic loop with the ship plant)
    DIRECT_FEEDTHROUGH: dict = {}
    INITIAL_DEPENDENCIES = None  # set below, from the groups of the module


    def _noise_sample_time(self) -> float:
        return min(self.gust_sample_time if self.wind_model != "off" else math.inf,
                   self.wave_sample_time if self.wave_model == "filter" else math.inf)

    def step_refusal(self, h: float):
        """A step needing more than MAX_STEP_WORK noise samples (protocol.py)."""
        shortest = self._noise_sample_time()
        return step_work_refusal(h, h / shortest, "noise samples", shortest)

    def step_warning(self, h: float):
        """A host step longer than a noise sample time changes what a plant sees; a change of
        the sea that the chosen wave model does not use (logged once per value, before the
        step length's)."""
        if self._built and self._unused_sea_change():
            return (f"sea_state = {int(self.sea_state)} (H13 {self.effective_significant_wave_height:g} m) has no "
                    f"effect with {self._sea_user()}")
        shortest = self._noise_sample_time()
        if h > shortest * (1 + 1e-9):
            return (f"the communication step {h:g} s is longer than the noise sample time "
                    f"{shortest:g} s: a plant then sees one noise sample held for the whole step, "
                    f"and the disturbance it integrates grows by about h/Ts = {h / shortest:.3g} "
                    f"(use a step <= {shortest:g} s)")
        return None

    def __init__(self, **values):
        for v in VARIABLES:
            setattr(self, v["name"], v["start"])
        names = {v["name"] for v in VARIABLES}
        for k, val in values.items():
            if k not in names:
                raise AttributeError(f"unknown variable {k!r}")
            setattr(self, k, val)
        self.time = 0.0
        self._built = False

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        for name, choices in _STRING_CHOICES.items():
            val = getattr(self, name)
            if val not in choices:
                raise ParameterError(name, val, f"expected one of {choices}")
        for name in _INTEGERS:
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, (int, float)) \
                    or not math.isfinite(val) or val != int(val):
                raise ParameterError(name, val, "expected an integer")
        for v in VARIABLES:
            if v["kind"] == _O or isinstance(v["start"], (str, bool)) or v["name"] in _INTEGERS:
                continue
            val = getattr(self, v["name"])
            if isinstance(val, bool) or not isinstance(val, (int, float)):
                raise ParameterError(v["name"], val, "expected a number")
            if not math.isfinite(val):
                raise ParameterError(v["name"], val, "must be finite (not NaN/inf)")
        for name in _NONNEGATIVE:
            if getattr(self, name) < 0:
                raise ParameterError(name, getattr(self, name), "must be >= 0")
        for name in _POSITIVE:
            if getattr(self, name) <= 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if not 0 <= self.sea_state <= 9:
            raise ParameterError("sea_state", self.sea_state, "sea state class must be 0..9")
        if not 1 <= self.wave_components <= 10000:
            raise ParameterError("wave_components", self.wave_components, "must be 1..10000")
        if self.seed < 0:
            raise ParameterError("seed", self.seed, "must be >= 0")
        for name in ("gust_seed", "wave_seed"):
            if getattr(self, name) < -1:
                raise ParameterError(name, getattr(self, name), "must be >= 0, or -1 for default")
        if self.rudder_moment_constant <= 0 and self.rudder_moment_constant != -1:
            raise ParameterError("rudder_moment_constant", self.rudder_moment_constant,
                                 "must be > 0, or -1 for 0.375 rho_water L")
        needs_speed = (self.wind_model == "force_model" or self.wave_model == "spectral"
                       or self.current_speed > 0)
        if needs_speed and self.ship_speed <= 0:
            raise ParameterError("ship_speed", self.ship_speed,
                                 "must be > 0 to convert moments to an equivalent rudder")

    # ------------------------------------------------------------------ helpers
    @property
    def effective_gust_seed(self) -> int:
        return int(self.seed) if self.gust_seed == -1 else int(self.gust_seed)

    @property
    def effective_wave_seed(self) -> int:
        return int(self.seed) + 1 if self.wave_seed == -1 else int(self.wave_seed)

    @property
    def effective_significant_wave_height(self) -> float:
        return waves_mod.significant_wave_height(
            int(self.sea_state),
            self.significant_wave_height if self.significant_wave_height >= 0 else None)

    @property
    def rudder_moment_derivative(self) -> float:
        """``2 k A_r V^2`` of eq. 36 [N m / rad] (default = Clarke's |N_delta|)."""
        k = (waves_mod.default_rudder_constant(self.rho_water, self.ship_length)
             if self.rudder_moment_constant == -1 else self.rudder_moment_constant)
        return 2.0 * k * self.rudder_area * self.ship_speed ** 2

    def _uses_h13(self) -> bool:
        return (self.wave_model == "spectral" and self.wave_spectrum == "ittc") or (
            self.wave_model == "filter" and self.wave_filter_tuning == "sea_state")

    def _sea(self):
        """What the wave model is built from, of the tunable parameters (None: nothing)."""
        if self._uses_h13():
            return self.effective_significant_wave_height
        if self.wave_model == "spectral":        # China coastal spectrum (eq. 32)
            return float(self.wind_speed)
        return None

    def _sea_user(self) -> str:
        if self.wave_model == "filter":
            return "wave_model = 'filter' and wave_filter_tuning = 'fixed' (eq. 55's coefficients)"
        if self.wave_model == "spectral":
            return "the China coastal spectrum (eq. 32: set by wind_speed)"
        return "wave_model = 'off'"

    def _unused_sea_change(self) -> bool:
        """sea_state / significant_wave_height changed but the wave model does not use them."""
        return not self._uses_h13() and self.effective_significant_wave_height != self._sea_at_build[1]

    def _filter_coefficients(self):
        if self.wave_filter_tuning == "sea_state":   # Fossen 2011 sec. 8.2.6 + ITTC, wave_filter.py
            return wave_filter_mod.sea_state_coefficients(
                self.effective_significant_wave_height, self.wave_gain, self.wave_damping_coefficient,
                self.wave_stiffness_coefficient)
        return self.wave_gain, self.wave_damping_coefficient, self.wave_stiffness_coefficient  # eq. 55

    def _retune_waves(self, t: float) -> None:
        """The sea changed since the last step (a tunable parameter set in stepComplete): the
        wave model is re-derived from ``t`` on (waves.SpectralWaves.retune, WaveFilter.retune)."""
        sea = self._sea()
        if self._spectral is not None:
            self._spectral.retune(t, self.effective_significant_wave_height, self.wind_speed)
        elif self._filter is not None:
            self._filter.retune(t, *self._filter_coefficients())
        self._sea_at_build = (sea, self.effective_significant_wave_height)

    def _build(self, t0: float) -> None:
        if self.wind_model == "force_model":   # unit-variance gusts scaled by sigma_N
            self._gust = BandLimitedWhiteNoise(self.gust_sample_time, self.gust_sample_time,
                                               self.effective_gust_seed, t0)
        else:
            self._gust = BandLimitedWhiteNoise(self.gust_covariance, self.gust_sample_time,
                                               self.effective_gust_seed, t0)
        self._filter = None
        self._spectral = None
        if self.wave_model == "filter":
            self._filter = WaveFilter(*self._filter_coefficients(),
                                      self.wave_filter_numerator, self.wave_noise_covariance,
                                      self.wave_sample_time, self.effective_wave_seed, t0)
        elif self.wave_model == "spectral":
            self._spectral = waves_mod.SpectralWaves(
                self.wave_spectrum, self.effective_significant_wave_height, self.wind_speed,
                int(self.wave_components), self.effective_wave_seed, "centroid",
                self.wave_frequency == "encounter")
            self._spectral.reset(t0)
        self._sea_at_build = (self._sea(), self.effective_significant_wave_height)
        self._built = True

    def _wave_gamma(self) -> float:
        """Wave propagation direction relative to the heading (0 = following seas)."""
        return _wrap(self.wave_direction + math.pi - self.heading)

    def _evaluate(self, t_step_start: float, t: float) -> None:
        n_delta = self.rudder_moment_derivative if self.ship_speed > 0 else math.inf
        psi = float(self.heading)
        # every output is set below, those a model does not produce to 0
        wind_force_x = wind_force_y = wind_yaw_moment = wind_rudder = 0.0
        wave_elevation = wave_yaw_moment = wave_rudder = heading_disturbance = 0.0
        current_force_x = current_force_y = current_yaw_moment = current_rudder = 0.0

        # wind (eq. 23-24 / chapter 5)
        vr, phi = wind_mod.relative_wind(self.wind_speed, self.wind_direction, psi, self.ship_speed)
        gust = self._gust
        gust_value = gust.value_at(t)
        if self.wind_model == "equivalent_rudder":
            wind_rudder = self.wind_equivalent_rudder + gust_value   # ch. 5: mean + white noise
            wind_yaw_moment = wind_rudder * n_delta if math.isfinite(n_delta) else 0.0
        elif self.wind_model == "force_model":
            wind_force_x, wind_force_y, N = wind_mod.wind_loads(
                vr, phi, self.rho_air, self.frontal_windage_area, self.lateral_windage_area,
                self.ship_length)                                                         # eq. 23
            sN = wind_mod.gust_moment_std(vr, phi, self.wind_speed, self.rho_air,
                                          self.lateral_windage_area, self.ship_length)  # eq. 24
            wind_yaw_moment = N + sN * gust.normal
            wind_rudder = wind_yaw_moment / n_delta                                      # eq. 36

        # waves
        if self._sea_at_build[0] is not None and self._sea() != self._sea_at_build[0]:
            self._retune_waves(t_step_start)
        if self._filter is not None:
            heading_disturbance = self._filter.output_at(t)                             # eq. 54
        elif self._spectral is not None:
            gamma = self._wave_gamma()
            self._spectral.set_conditions(t_step_start, gamma, self.ship_speed)
            wave_elevation = self._spectral.elevation(t)                                # eq. 34
            wave_yaw_moment = self._spectral.yaw_moment(t, gamma, self.ship_length, self.ship_breadth,
                                                        self.ship_draft, self.rho_water)  # eq. 35
            wave_rudder = wave_yaw_moment / n_delta                                      # eq. 36

        # current (eq. 25)
        vn, ve = current_mod.current_velocity_ned(self.current_speed, self.current_direction)
        if self.current_speed > 0:
            current_force_x, current_force_y, current_yaw_moment = current_mod.current_loads(
                self.current_speed, self.current_direction, psi, self.rho_water, self.ship_length,
                self.ship_breadth, self.ship_draft)
            current_rudder = current_yaw_moment / n_delta

        self.disturbance_rudder = float(wind_rudder + wave_rudder +
                                        (current_rudder if self.current_moment_in_rudder else 0.0))
        self.heading_disturbance = float(heading_disturbance)
        self.wind_rudder, self.wave_rudder, self.current_rudder = (
            float(wind_rudder), float(wave_rudder), float(current_rudder))
        self.true_wind_speed, self.true_wind_direction = float(self.wind_speed), float(self.wind_direction)
        self.relative_wind_speed, self.relative_wind_angle = float(vr), float(phi)
        self.wave_elevation = float(wave_elevation)
        self.wind_yaw_moment, self.wave_yaw_moment, self.current_yaw_moment = (
            float(wind_yaw_moment), float(wave_yaw_moment), float(current_yaw_moment))
        self.wind_force_x, self.wind_force_y = float(wind_force_x), float(wind_force_y)
        self.current_force_x, self.current_force_y = float(current_force_x), float(current_force_y)
        self.current_velocity_north, self.current_velocity_east = float(vn), float(ve)

    # ------------------------------------------------------------------ protocol
    def initialize(self, t0: float) -> None:
        self.validate()
        self.time = float(t0)
        self._build(self.time)
        self._evaluate(self.time, self.time)

    def advance(self, t: float, h: float) -> None:
        if not self._built:
            raise RuntimeError("initialize() must be called before advance()")
        if not (h >= 0) or not math.isfinite(h):
            raise ValueError(f"step h must be finite and >= 0, got {h!r}")
        self._evaluate(float(t), float(t) + float(h))
        self.time = float(t) + float(h)

    def get_state(self) -> dict:
        if not self._built:
            raise RuntimeError("initialize() must be called before get_state()")
        return {
            "time": self.time,
            "gust": self._gust.get_state(),
            "wave_filter": None if self._filter is None else self._filter.get_state(),
            "spectral": None if self._spectral is None else self._spectral.get_state(),
            "sea": list(self._sea_at_build),
            "outputs": {name: getattr(self, name) for name in _OUTPUTS},
        }

    def set_state(self, state: dict) -> None:
        if not self._built:
            self.validate()
            self._build(float(state["time"]))
        self.time = float(state["time"])
        self._gust.set_state(state["gust"])
        if self._filter is not None and state["wave_filter"] is not None:
            self._filter.set_state(state["wave_filter"])
        if self._spectral is not None and state["spectral"] is not None:
            self._spectral.set_state(state["spectral"])
        if "sea" in state:
            self._sea_at_build = tuple(state["sea"])
        for name, val in state["outputs"].items():
            setattr(self, name, float(val))


# What each output depends on at initialization (FMI 2.0 ModelStructure/InitialUnknowns):
# initialize() evaluates every model at the start time with the heading input (eq. 23-36).
_WIND_TRUE = ["wind_speed", "wind_direction"]
_WIND_RELATIVE = _WIND_TRUE + ["heading", "ship_speed"]
# eq. 36 (k = 0.375 rho L by default)
_N_DELTA = ["rudder_area", "rudder_moment_constant", "ship_speed", "rho_water", "ship_length"]
_GUST = ["gust_covariance", "gust_sample_time", "gust_seed", "seed"]
_WIND_RUDDER = ["wind_model", "wind_equivalent_rudder", "lateral_windage_area", "rho_air", "ship_length"] \
    + _WIND_RELATIVE + _GUST + _N_DELTA
_WAVES = ["wave_model", "wave_spectrum", "sea_state", "significant_wave_height", "wind_speed",
          "wave_components", "wave_seed", "seed"]
_WAVE_MOMENT = _WAVES + ["wave_direction", "heading", "rho_water", "ship_length", "ship_breadth", "ship_draft"]
_CURRENT = ["current_speed", "current_direction"]
_CURRENT_MOMENT = _CURRENT + ["heading", "rho_water", "ship_length", "ship_draft"]
Disturbances.INITIAL_DEPENDENCIES = {
    "true_wind_speed": ["wind_speed"],
    "true_wind_direction": ["wind_direction"],
    "relative_wind_speed": _WIND_RELATIVE,
    "relative_wind_angle": _WIND_RELATIVE,
    "wind_force_x": ["wind_model", "frontal_windage_area", "rho_air"] + _WIND_RELATIVE,
    "wind_force_y": ["wind_model", "lateral_windage_area", "rho_air"] + _WIND_RELATIVE,
    "wind_yaw_moment": _WIND_RUDDER + ["rho_water"],
    "wind_rudder": _WIND_RUDDER,
    "wave_elevation": _WAVES,
    "wave_yaw_moment": _WAVE_MOMENT,
    "wave_rudder": _WAVE_MOMENT + _N_DELTA,
    "heading_disturbance": [],  # the wave filter starts at rest: 0 at the start time (eq. 54)
    "current_velocity_north": _CURRENT,
    "current_velocity_east": _CURRENT,
    "current_force_x": _CURRENT + ["heading", "rho_water", "ship_breadth", "ship_draft"],
    "current_force_y": _CURRENT_MOMENT,
    "current_yaw_moment": _CURRENT_MOMENT,
    "current_rudder": _CURRENT_MOMENT + _N_DELTA,
    "disturbance_rudder": _WIND_RUDDER + _WAVE_MOMENT + _CURRENT_MOMENT + _N_DELTA + ["current_moment_in_rudder"],
}
