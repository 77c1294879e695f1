"""Metrics of a run: course keeping (chapter 5 of the paper), turning circle, zig-zag and
pull-out manoeuvres (ITTC / IMO), and a tube comparison of a signal against a reference.

Pure functions over numpy arrays; nothing here knows about FMI or the components.

Conventions
-----------
* Inputs: time ``t`` in s (strictly increasing), angles in **radians**, yaw rate in
  rad/s, positions in m (``north``, ``east``; heading 0 = north, positive = clockwise
  = starboard).
* Outputs: plain ``dict`` of Python floats (plus ``bool`` where a verdict is asked for);
  every key carries its unit as a suffix (``_deg``, ``_s``, ``_m``, ``_L`` = ship lengths,
  ``_deg2``, ``_rad2s``, ``_kn``, ``_deg_s`` = deg/s). A value that does not exist
  (a threshold never crossed, a fit without data) is ``nan``; :func:`to_jsonable` turns
  those into ``None`` for strict JSON (``json.dumps`` writes ``NaN`` by default).
* Crossing times and the positions at them are interpolated linearly between samples.

References
----------
* [paper] "An improved control algorithm for ship course keeping based on nonlinear
  feedback and decoration", MSc, WMU 2018: Table 3.2 (turning circle trial of the
  Yu Peng: advance 686.48 m, transfer 398.36 m, turning circle diameter 633.36 m, times
  at 90/180/270/360/540 deg 126/228/345/472/697 s), section 3.2.2 (tactical diameters in
  ship lengths, L = 189 m), chapter 5 (J = sum_k delta(k)^2, steering every 6 s / 8 s,
  about 167 / 125 operations, settling in about 200 s).
* [ITTC] ITTC Recommended Procedures and Guidelines 7.5-04-02-01, "Full Scale
  Manoeuvring Trials" (turning circle 2.2.1, zig-zag 2.2.2, pull-out 2.2.6).
* [IMO] IMO Resolution MSC.137(76), "Standards for ship manoeuvrability", 4.2 (advance,
  tactical diameter, zig-zag executes, overshoot angles) and MSC/Circ.1053.

Note on the paper's "horizontal" and "longitudinal" tactical diameters (3.2.2): the
trial values 3.35 L and 3.63 L (L = 189 m) are 633 m and 686 m, i.e. the Table 3.2
"turning circle diameter" (633.36 m) and the advance (686.48 m). :func:`turning_circle`
therefore also reports the largest lateral and longitudinal excursions of the track
(``max_transfer_*``, ``max_advance_*``), which is what a track plot's extent shows.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["course_keeping", "turning_circle", "zigzag", "pullout", "tube_compare",
           "steering_instants", "wrap_angle", "to_jsonable"]

DEG_PER_RAD = 180.0 / math.pi
KNOT = 1852.0 / 3600.0  # m/s
NAN = float("nan")


# ----------------------------------------------------------------------------- helpers
def wrap_angle(a):
    """Wrap angles [rad] to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def to_jsonable(d):
    """A copy of a metrics dict for strict JSON: nan / inf -> None, numpy scalars -> Python."""
    out = {}
    for k, v in d.items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, float, np.integer, np.floating)):
            v = float(v)
            out[k] = v if math.isfinite(v) else None
        else:
            out[k] = v
    return out


def _as_time(t):
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2:
        raise ValueError("need at least two samples")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ValueError("time must be finite and strictly increasing")
    return t


def _as_signal(y, n, name):
    y = np.asarray(y, dtype=float)
    if y.ndim == 0:
        return np.full(n, float(y))
    y = y.ravel()
    if y.size != n:
        raise ValueError(f"{name} has {y.size} samples, time has {n}")
    return y


def _time_tol(t):
    return 1e-6 * float(np.min(np.diff(t)))


def _first_crossing(t, y, level, start=0, rising=True):
    """First time at or after index ``start`` where ``y`` reaches ``level`` (y >= level if
    rising, y <= level if falling), interpolated linearly; (time, index) or (nan, -1).
    The index is that of the first sample at/after the crossing."""
    seg = y[start:] if rising else -y[start:]
    lev = level if rising else -level
    hit = np.nonzero(seg >= lev)[0]
    if hit.size == 0:
        return NAN, -1
    i = start + int(hit[0])
    if i == 0 or (y[i - 1] >= level if rising else y[i - 1] <= level):
        return float(t[i]), i
    y0, y1 = y[i - 1], y[i]
    frac = 0.0 if y1 == y0 else (level - y0) / (y1 - y0)
    frac = min(max(frac, 0.0), 1.0)
    return float(t[i - 1] + frac * (t[i] - t[i - 1])), i


def _interp_at(t, y, tq):
    return float(np.interp(tq, t, y))


def _time_mean(t, y):
    """Time-weighted (trapezoidal) mean of y over t; the sample itself for one sample."""
    if y.size == 0:
        return NAN
    if y.size == 1:
        return float(y[0])
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def _mean_from(t, y, t_from):
    """Time-weighted mean of y over [t_from, t[-1]], y interpolated at t_from."""
    if t_from >= t[-1]:
        return float(y[-1]) if t_from <= t[-1] + _time_tol(t) else NAN
    t_from = max(float(t_from), float(t[0]))
    i = int(np.searchsorted(t, t_from, side="right"))
    tt = np.concatenate([[t_from], t[i:]])
    yy = np.concatenate([[np.interp(t_from, t, y)], y[i:]])
    return _time_mean(tt, yy)


def _peak(t, y, i):
    """Parabolic refinement of a sampled maximum at index i; (time, value)."""
    if 0 < i < y.size - 1:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0.0 and abs(t[i + 1] - t[i] - (t[i] - t[i - 1])) <= 1e-9 * (t[i + 1] - t[i - 1]):
            p = 0.5 * (y0 - y2) / den  # in samples, |p| <= 0.5
            h = t[i] - t[i - 1]
            return float(t[i] + p * h), float(y1 - 0.25 * (y0 - y2) * p)
    return float(t[i]), float(y[i])


# ------------------------------------------------------------------- course keeping
def steering_instants(t, rudder, steering_step=None, change_tol=0.0):
    """The steering instants [s] of a run.

    * ``steering_step`` given: ``t[0] + k * steering_step`` for every k with the instant
      inside [t[0], t[-1]] (both ends included: 1000 s at 8 s gives 126 instants, the
      autopilot FMU's ``steering_operations`` with t = 0 counted; the paper says
      "about 125").
    * otherwise: derived from a **held rudder order** signal: t[0] and every sample time
      at which the logged order differs from the previous sample by more than
      ``change_tol`` [rad]. This finds only instants at which the order *changes*: an
      instant that repeats the previous order is invisible in the signal, so the count
      is a lower bound of the paper's operations. Do not use it on the actual
      (rate-limited) rudder angle, which changes at every sample while it moves.
    """
    t = _as_time(t)
    if steering_step is not None:
        step = float(steering_step)
        if not step > 0.0:
            raise ValueError("steering_step must be > 0")
        n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
        return t[0] + step * np.arange(n)
    r = _as_signal(rudder, t.size, "rudder")
    changed = np.abs(np.diff(r)) > float(change_tol)
    return np.concatenate([t[:1], t[1:][changed]])


def update_rows(updates, n=None) -> np.ndarray:
    """The rows at which an autopilot's update counter changed: the rows where it differs
    from the previous row, and row 0 if it is not 0 there (the counter is 0 before the
    run, so a first update at t0, counted at once, is row 0).

    Under FMI 2.0 an order computed in doStep(t_k, h) is visible from t_k + h on, so the
    row where the counter changed is the first one holding that update's order, whatever
    the autopilot's step. A counter of whole numbers that advances by more than 1 between
    two rows means updates were not logged (decimation, or a logging step coarser than the
    autopilot's): ValueError naming the time, since J would miss their orders."""
    c = np.asarray(updates, dtype=float).ravel()
    if n is not None and c.size != n:
        raise ValueError(f"updates: expected {n} samples, got {c.size}")
    if not np.all(np.isfinite(c)):
        raise ValueError("updates: the counter has non-finite values")
    previous = np.concatenate([[0.0], c[:-1]])
    jumps = c - previous
    if np.all(c == np.round(c)):
        skipped = np.nonzero(np.abs(jumps) > 1.0)[0]
        if skipped.size:
            i = int(skipped[0])
            raise ValueError(f"updates: the counter went from {previous[i]:g} to {c[i]:g} in one logged row "
                             f"(row {i}): updates between logged rows are missing; log every row "
                             f"(logging.decimation = 1) with a base step no longer than the autopilot's")
    return np.nonzero(jumps != 0.0)[0]


def course_keeping(t, heading, rudder, setpoint, steering_times=None,
                   settle_band=math.radians(2.0), after=None, *, steering_step=None,
                   change_time=None, rise="0-100", integration="hold",
                   initial_rudder=0.0, change_tol=0.0, steady_fraction=0.2, updates=None):
    """Course-keeping metrics of a heading step (the paper's chapter 5: 50 deg change).

    Parameters: ``t`` [s]; ``heading``, ``rudder``, ``setpoint`` [rad] (``setpoint`` a
    scalar or one value per sample); ``steering_times`` [s] the steering instants k of the
    autopilot (or ``steering_step`` [s] to build them as t0 + k*step); ``settle_band``
    [rad]; ``after`` [s, absolute] start of the window of ``heading_rms_deg``.

    Energy and wear (over the whole run):

    * ``J_deg2``: J = sum_k delta(k)^2 over the steering instants, delta in degrees
      [deg^2] (paper, chapter 5: "J = int delta^2 dt ... J = sum_k delta^2(k) after
      discretization", 6127.88 at 6 s and 4430.05 at 8 s). delta(k) is the rudder sample
      at the instant, taken right-continuously (the first sample at or after t_k: a held
      order logged after the step that set it). The sum over *all* samples is not the
      paper's J (it scales with the logging step), so without ``steering_times`` /
      ``steering_step`` the instants are derived from the changes of the rudder signal,
      see :func:`steering_instants` (then ``rudder`` must be the held order).
      ``updates`` (an autopilot's update counter, one value per sample) takes precedence:
      the instants are then the rows where it changed (:func:`update_rows`), which is
      right for any autopilot whatever its step and when its orders become visible.
    * ``steering_operations``: number of steering instants in [t0, t_end] (t0 included).
    * ``rudder_changes``: instants at which delta(k) != delta(k-1) (beyond
      ``change_tol``), delta(-1) = ``initial_rudder`` (0 = amidships, as the autopilot).
    * ``integral_delta_sq_rad2s``: int delta^2 dt [rad^2 s]. ``integration="hold"``
      (default) is exact for a zero-order-held signal: sum_i delta_i^2 (t_{i+1} - t_i),
      each sample held until the next (the autopilot's ``rudder_order_integral_sq``);
      ``"trapezoid"`` for a continuous (actual rudder) signal.
    * ``rudder_travel_rad``: sum of |delta_i - delta_{i-1}| over all samples plus
      |delta_0 - initial_rudder| (``initial_rudder=None``: not counted) [rad].
    * ``rudder_rms_deg``: sqrt(integral_delta_sq / duration) [deg] (same integration).

    Step response (window: from the setpoint change to the next change or the end).
    The change time t_c is ``change_time``, else the first sample at which the setpoint
    array changes, else t0; the change is Delta = wrap(setpoint - heading(t_c)); the
    error e(t) = wrap(heading - setpoint) [rad] (so a course through north is fine):

    * ``change_time_s``, ``change_deg`` (signed Delta).
    * ``overshoot_deg``: max over the window of sign(Delta) * e, floored at 0: the largest
      excursion past the setpoint in the direction of the change; ``overshoot_pct`` the
      same as a percentage of |Delta|; ``peak_time_s`` from t_c (nan without overshoot).
    * ``rise_time_s``: ``rise="0-100"`` (default): time from t_c until the heading first
      reaches the new setpoint (zero band; nan if it never does, e.g. a first-order
      response). ``rise="10-90"``: time between the first crossings of 10 % and 90 % of
      Delta. Both are reported too: ``rise_time_0_100_s``, ``rise_time_10_90_s``.
    * ``settling_time_s``: from t_c to the last time the heading is outside the band
      |e| <= ``settle_band``, i.e. its last entry into the band, after which it stays
      inside until the end of the window (interpolated); 0 if it is never outside, nan
      if it is outside at the end of the window (never settles).
    * ``heading_rms_deg``: time-weighted RMS of e over t >= ``after`` if given, else over
      t >= t_c + settling time (nan if it never settles; the whole run if there is no
      change), up to the next set-point change (the window's end) [deg].
    * ``steady_error_deg``: time-weighted mean of e over the last ``steady_fraction``
      (20 %) of the run [deg], signed (heading - setpoint).

    Without a change (|Delta| < 1e-12 rad) the step-response keys are nan.
    """
    t = _as_time(t)
    n = t.size
    psi = _as_signal(heading, n, "heading")
    d = _as_signal(rudder, n, "rudder")
    sp = _as_signal(setpoint, n, "setpoint")
    tol = _time_tol(t)

    # --- energy and wear
    if updates is not None:
        idx = update_rows(updates, n)
        tk = t[idx]
    else:
        if steering_times is None:
            tk = steering_instants(t, d, steering_step=steering_step, change_tol=change_tol)
        else:
            tk = np.sort(np.asarray(steering_times, dtype=float).ravel())
            tk = tk[(tk >= t[0] - tol) & (tk <= t[-1] + tol)]
        idx = np.clip(np.searchsorted(t, tk - tol, side="left"), 0, n - 1)
    dk = d[idx]
    J = float(np.sum((dk * DEG_PER_RAD) ** 2))
    prev = np.concatenate([[0.0 if initial_rudder is None else float(initial_rudder)], dk[:-1]])
    changes_k = np.abs(dk - prev) > float(change_tol)
    if initial_rudder is None and dk.size:
        changes_k[0] = False
    dt = np.diff(t)
    if integration == "hold":
        integ = float(np.sum(d[:-1] ** 2 * dt))
    elif integration == "trapezoid":
        integ = float(np.trapezoid(d ** 2, t))
    else:
        raise ValueError("integration must be 'hold' or 'trapezoid'")
    travel = float(np.sum(np.abs(np.diff(d))))
    if initial_rudder is not None:
        travel += abs(float(d[0]) - float(initial_rudder))
    out = {
        "J_deg2": J,
        "steering_operations": float(tk.size),
        "rudder_changes": float(np.count_nonzero(changes_k)),
        "integral_delta_sq_rad2s": integ,
        "rudder_travel_rad": travel,
        "rudder_rms_deg": math.sqrt(integ / (t[-1] - t[0])) * DEG_PER_RAD,
    }

    # --- step response
    if change_time is not None:
        i_c = int(np.clip(np.searchsorted(t, float(change_time) - tol), 0, n - 1))
    else:
        ch = np.nonzero(np.abs(np.diff(sp)) > 0.0)[0]
        i_c = int(ch[0] + 1) if ch.size else 0
    t_c = float(t[i_c])
    later = np.nonzero(np.abs(np.diff(sp[i_c:])) > 0.0)[0]
    i_end = i_c + int(later[0]) + 1 if later.size else n  # exclusive
    tw, e = t[i_c:i_end], wrap_angle(psi[i_c:i_end] - sp[i_c:i_end])
    delta = float(wrap_angle(sp[i_c] - psi[i_c]))
    out.update(change_time_s=t_c, change_deg=delta * DEG_PER_RAD)
    keys = ("overshoot_deg", "overshoot_pct", "peak_time_s", "rise_time_s", "rise_time_0_100_s",
            "rise_time_10_90_s", "settling_time_s")
    if abs(delta) < 1e-12 or tw.size < 2:
        out.update({k: NAN for k in keys})
        settle = NAN
    else:
        s = math.copysign(1.0, delta)
        past = s * e
        i_pk = int(np.argmax(past))
        if past[i_pk] > 0.0:
            tp, vp = _peak(tw, past, i_pk)
            out["overshoot_deg"] = max(vp, 0.0) * DEG_PER_RAD
            out["peak_time_s"] = tp - t_c
        else:
            out["overshoot_deg"] = 0.0
            out["peak_time_s"] = NAN
        out["overshoot_pct"] = out["overshoot_deg"] / (abs(delta) * DEG_PER_RAD) * 100.0
        frac = 1.0 + e / delta  # 0 at the change, 1 on the new setpoint
        t100, _ = _first_crossing(tw, frac, 1.0)
        t10, _ = _first_crossing(tw, frac, 0.1)
        t90, _ = _first_crossing(tw, frac, 0.9)
        out["rise_time_0_100_s"] = t100 - t_c
        out["rise_time_10_90_s"] = t90 - t10
        if rise == "0-100":
            out["rise_time_s"] = out["rise_time_0_100_s"]
        elif rise == "10-90":
            out["rise_time_s"] = out["rise_time_10_90_s"]
        else:
            raise ValueError("rise must be '0-100' or '10-90'")
        band = float(settle_band)
        ae = np.abs(e)
        outside = np.nonzero(ae > band)[0]
        if outside.size == 0:
            settle = 0.0
        elif outside[-1] == ae.size - 1:
            settle = NAN
        else:
            j = int(outside[-1])
            a0, a1 = ae[j], ae[j + 1]
            fr = (a0 - band) / (a0 - a1) if a0 != a1 else 1.0
            settle = float(tw[j] + fr * (tw[j + 1] - tw[j])) - t_c
        out["settling_time_s"] = settle

    if after is not None:
        t_from = float(after)
    else:
        t_from = t_c + settle if abs(delta) >= 1e-12 else float(t[0])
    ea = wrap_angle(psi - sp)
    tr, er = t[:i_end], ea[:i_end]  # the window: up to the next set-point change
    out["heading_rms_deg"] = (math.sqrt(_mean_from(tr, er ** 2, t_from)) * DEG_PER_RAD
                              if math.isfinite(t_from) and tr.size >= 2 else NAN)
    out["steady_error_deg"] = _mean_from(
        t, ea, t[-1] - float(steady_fraction) * (t[-1] - t[0])) * DEG_PER_RAD
    return {k: float(v) for k, v in out.items()}


# ------------------------------------------------------------------- turning circle
def _fit_circle(x, y):
    """Least-squares circle: algebraic (Kasa) start, geometric refinement (scipy)."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    (a0, a1, a2), *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = a0 / 2.0, a1 / 2.0
    r = math.sqrt(max(a2 + xc * xc + yc * yc, 0.0))
    try:
        from scipy.optimize import least_squares

        def res(p):
            return np.hypot(x - p[0], y - p[1]) - p[2]

        sol = least_squares(res, [xc, yc, r], method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if sol.success:
            xc, yc, r = sol.x
    except ImportError:  # pragma: no cover - scipy is a dependency
        pass
    rms = float(np.sqrt(np.mean((np.hypot(x - xc, y - yc) - abs(r)) ** 2)))
    return float(xc), float(yc), float(abs(r)), rms


def turning_circle(t, heading, north, east, length, execute_time=0.0, *,
                   angles_deg=(90.0, 180.0, 270.0, 360.0, 540.0), min_fit_arc_deg=90.0):
    """Turning-circle metrics ([ITTC] 2.2.1, [IMO] 4.2.3-4.2.4, [paper] Table 3.2).

    ``t`` [s], ``heading`` [rad] (wrapped or not: it is unwrapped), ``north``, ``east`` [m]
    (position of the reference point, midship), ``length`` L [m] (189 for the Yu Peng),
    ``execute_time`` [s] the rudder order ("execute"). Samples before it are ignored; the
    execute point, the original course psi0 and the position there are interpolated.
    With dpsi = psi - psi0 (unwrapped) the turn direction is the sign of dpsi at the end
    (``turn_direction`` +1 starboard, heading increasing; -1 port); along-track
    x = dN cos psi0 + dE sin psi0 and lateral y = (-dN sin psi0 + dE cos psi0) * direction
    (positive towards the turn, so a port turn is the mirror of a starboard one).

    * ``advance_m``: x at the first time |dpsi| = 90 deg ("distance travelled in the
      direction of the original course ... to the position at which the heading has
      changed 90 deg", [IMO] 4.2.3); ``transfer_m``: y there.
    * ``tactical_diameter_m``: y at |dpsi| = 180 deg ([IMO] 4.2.4).
    * ``steady_turning_diameter_m``: diameter of a least-squares circle fitted to the track
      (algebraic start, geometric refinement) from |dpsi| = 540 deg on if the run goes on
      for ``min_fit_arc_deg`` beyond 540 deg, else from 360 deg on under the same
      condition, else nan; ``steady_fit_from_deg``, ``steady_fit_arc_deg``,
      ``steady_fit_rms_m`` (radial residual) say which part was used.
    * ``time_to_<a>deg_s``: time from the execute to |dpsi| = a for a in 90, 180, 270,
      360, 540 (Table 3.2: 126, 228, 345, 472, 697 s); ``speed_at_<a>deg_kn`` the track
      speed there (finite differences of the positions; Table 3.2 lists them too).
    * ``max_advance_m`` / ``max_transfer_m``: largest x / y until |dpsi| = 360 deg (or
      the end): the extents of a track plot (see the module note on the paper's
      "longitudinal" and "horizontal" tactical diameters).
    * The same in ship lengths: ``advance_L``, ``transfer_L``, ``tactical_diameter_L``,
      ``steady_turning_diameter_L``, ``max_advance_L``, ``max_transfer_L``.

    A threshold never reached gives nan for the metrics that need it.
    """
    t = _as_time(t)
    n = t.size
    psi = np.unwrap(_as_signal(heading, n, "heading"))
    N = _as_signal(north, n, "north")
    E = _as_signal(east, n, "east")
    L = float(length)
    t0 = float(execute_time)
    if not (t[0] - _time_tol(t) <= t0 < t[-1]):
        raise ValueError("execute_time must lie inside the run")
    i0 = int(np.searchsorted(t, t0, side="right"))  # first sample strictly after t0
    tt = np.concatenate([[t0], t[i0:]])
    psi0, n0, e0 = (_interp_at(t, v, t0) for v in (psi, N, E))
    pp = np.concatenate([[psi0], psi[i0:]]) - psi0
    dn = np.concatenate([[n0], N[i0:]]) - n0
    de = np.concatenate([[e0], E[i0:]]) - e0
    vn, ve = np.gradient(np.concatenate([[n0], N[i0:]]), tt), np.gradient(np.concatenate([[e0], E[i0:]]), tt)
    speed = np.hypot(vn, ve)
    direction = float(np.sign(pp[-1]))
    out = {"turn_direction": direction}
    c, s = math.cos(psi0), math.sin(psi0)
    x = dn * c + de * s
    y = (-dn * s + de * c) * (direction if direction != 0.0 else 1.0)
    turn = pp * direction  # heading change towards the turn, rad

    at = {}
    for a in map(float, angles_deg):
        ta, i = _first_crossing(tt, turn, math.radians(a)) if direction != 0.0 else (NAN, -1)
        key = f"{a:g}"
        out[f"time_to_{key}deg_s"] = ta - t0 if i >= 0 else NAN
        if i >= 0:
            at[a] = (np.interp(ta, tt, x), np.interp(ta, tt, y))
            out[f"speed_at_{key}deg_kn"] = float(np.interp(ta, tt, speed)) / KNOT
        else:
            out[f"speed_at_{key}deg_kn"] = NAN
    out["advance_m"] = float(at[90.0][0]) if 90.0 in at else NAN
    out["transfer_m"] = float(at[90.0][1]) if 90.0 in at else NAN
    if 180.0 in at:
        out["tactical_diameter_m"] = float(at[180.0][1])
    else:
        t180, i = _first_crossing(tt, turn, math.pi) if direction != 0.0 else (NAN, -1)
        out["tactical_diameter_m"] = float(np.interp(t180, tt, y)) if i >= 0 else NAN

    # extents until 360 deg
    _, i360 = _first_crossing(tt, turn, 2.0 * math.pi) if direction != 0.0 else (NAN, -1)
    stop = i360 + 1 if i360 >= 0 else tt.size
    out["max_advance_m"] = float(np.max(x[:stop]))
    out["max_transfer_m"] = float(np.max(y[:stop]))

    # steady turning circle
    out.update(steady_turning_diameter_m=NAN, steady_fit_from_deg=NAN, steady_fit_arc_deg=NAN,
               steady_fit_rms_m=NAN)
    top = float(np.max(turn)) * DEG_PER_RAD if direction != 0.0 else 0.0
    for start in (540.0, 360.0):
        if top >= start + float(min_fit_arc_deg):
            m = turn >= math.radians(start)
            if np.count_nonzero(m) >= 5:
                _, _, r, rms = _fit_circle(dn[m], de[m])
                out.update(steady_turning_diameter_m=2.0 * r, steady_fit_from_deg=start,
                           steady_fit_arc_deg=top - start, steady_fit_rms_m=rms)
                break
    for k in ("advance", "transfer", "tactical_diameter", "steady_turning_diameter",
              "max_advance", "max_transfer"):
        out[f"{k}_L"] = out[f"{k}_m"] / L
    return {k: float(v) for k, v in out.items()}


# --------------------------------------------------------------------------- zig-zag
def zigzag(t, heading, rudder, angle_deg, *, heading_angle_deg=None, rudder_tol=None):
    """Zig-zag (Z-manoeuvre) metrics, delta/psi = ``angle_deg``/``heading_angle_deg``
    (10/10, 20/20; ``heading_angle_deg`` defaults to ``angle_deg``) ([ITTC] 2.2.2,
    [IMO] 4.2.6-4.2.8).

    ``t`` [s], ``heading``, ``rudder`` [rad]. The first execute t1 is the first sample at
    which |rudder| exceeds ``rudder_tol`` (default 1 % of the rudder angle); the original
    heading psi0 is the heading there and dpsi = psi - psi0 (unwrapped). The side s is
    the sign of dpsi when |dpsi| first reaches psi. The later executes are the heading
    crossings that trigger them (the rudder signal is only used for t1, so a slow
    steering gear does not shift them): 2nd execute when s*dpsi reaches +psi, 3rd when it
    reaches -psi after that, 4th at +psi again, 5th at -psi.

    * ``first_execute_s``, ``second_execute_s``, ``third_execute_s``,
      ``fourth_execute_s`` [s, absolute].
    * ``initial_turning_time_s`` = t2 - t1: the time to reach the execute heading.
    * ``first_overshoot_deg``: max of s*dpsi between the 2nd and 3rd executes minus psi
      (the additional heading deviation after the 2nd execute); ``second_overshoot_deg``:
      max of -s*dpsi between the 3rd and 4th executes (or the end) minus psi [deg]
      (peaks refined by a parabola through the three highest samples).
    * ``first_overshoot_time_s``, ``second_overshoot_time_s``: times of the peaks [s,
      absolute]; ``time_to_check_yaw_s``: from the 2nd execute to the first peak.
    * ``period_s``: the first full cycle, from the 2nd to the 4th execute (two consecutive
      executes to the same side: one period of the rudder square wave and of the heading
      oscillation; the half cycle from t1 is shorter because the ship starts on psi0).
    * ``side``: +1 first zig to starboard (heading increasing), -1 to port.
    """
    t = _as_time(t)
    n = t.size
    psi = np.unwrap(_as_signal(heading, n, "heading"))
    d = _as_signal(rudder, n, "rudder")
    dd = math.radians(float(angle_deg))
    pa = math.radians(float(angle_deg if heading_angle_deg is None else heading_angle_deg))
    tol = 0.01 * dd if rudder_tol is None else float(rudder_tol)
    keys = ("first_execute_s", "second_execute_s", "third_execute_s", "fourth_execute_s",
            "initial_turning_time_s", "first_overshoot_deg", "second_overshoot_deg",
            "time_to_check_yaw_s", "first_overshoot_time_s", "second_overshoot_time_s",
            "period_s", "side")
    out = {k: NAN for k in keys}
    on = np.nonzero(np.abs(d) > tol)[0]
    if on.size == 0:
        return out
    i1 = int(on[0])
    t1 = float(t[i1])
    out["first_execute_s"] = t1
    dpsi = psi[i1:] - psi[i1]
    tt = t[i1:]
    reach = np.nonzero(np.abs(dpsi) >= pa)[0]
    if reach.size == 0:
        return out
    side = float(np.sign(dpsi[reach[0]]))
    out["side"] = side
    z = side * dpsi
    t2, j2 = _first_crossing(tt, z, pa)
    out["second_execute_s"] = t2
    out["initial_turning_time_s"] = t2 - t1
    t3, j3 = _first_crossing(tt, z, -pa, start=j2, rising=False)
    t4, j4 = (_first_crossing(tt, z, pa, start=j3) if j3 >= 0 else (NAN, -1))
    out["third_execute_s"] = t3
    out["fourth_execute_s"] = t4
    end2 = j3 if j3 >= 0 else z.size
    k = j2 + int(np.argmax(z[j2:end2]))
    tp, vp = _peak(tt, z, k)
    out["first_overshoot_deg"] = (vp - pa) * DEG_PER_RAD
    out["first_overshoot_time_s"] = tp
    out["time_to_check_yaw_s"] = tp - t2
    if j3 >= 0:
        end3 = j4 if j4 >= 0 else z.size
        k = j3 + int(np.argmax(-z[j3:end3]))
        tp, vp = _peak(tt, -z, k)
        if j4 >= 0 or k < z.size - 1:  # a peak, not the end of a run cut short
            out["second_overshoot_deg"] = (vp - pa) * DEG_PER_RAD
            out["second_overshoot_time_s"] = tp
    if j4 >= 0:
        out["period_s"] = t4 - t2
    return {k: float(v) for k, v in out.items()}


# -------------------------------------------------------------------------- pull-out
def pullout(t, heading, yaw_rate, release_time, *, residual_tol=math.radians(0.01),
            tail_fraction=0.1):
    """Pull-out test ([ITTC] 2.2.6): after a steady turn the rudder is returned to
    midship at ``release_time`` [s] and the yaw rate decays; a stable ship returns to a
    zero rate of turn, an unstable one keeps a residual rate of turn.

    ``t`` [s], ``heading`` [rad], ``yaw_rate`` [rad/s] (None: differentiated from the
    unwrapped heading). Over t >= release_time the model
    r(t) = r_res + (r_rel - r_res) exp(-(t - t_rel) / T) is fitted by least squares
    (scipy ``curve_fit``; start from a log-linear fit).

    * ``residual_yaw_rate_deg_s``: r_res of the fit [deg/s]; ``residual_sign``: its sign
      (+1 starboard, -1 port, 0 if |r_res| < ``residual_tol`` [rad/s]).
    * ``time_constant_s``: T [s]; ``fit_rms_deg_s``: RMS of the residuals.
    * ``yaw_rate_at_release_deg_s``, ``final_yaw_rate_deg_s`` (time mean over the last
      ``tail_fraction`` of the post-release data), ``heading_change_after_release_deg``.
    """
    from scipy.optimize import curve_fit

    t = _as_time(t)
    n = t.size
    psi = np.unwrap(_as_signal(heading, n, "heading"))
    r = np.gradient(psi, t) if yaw_rate is None else _as_signal(yaw_rate, n, "yaw_rate")
    tr = float(release_time)
    m = t >= tr - _time_tol(t)
    tt, rr = t[m], r[m]
    out = {k: NAN for k in ("residual_yaw_rate_deg_s", "residual_sign", "time_constant_s",
                            "fit_rms_deg_s", "yaw_rate_at_release_deg_s",
                            "final_yaw_rate_deg_s", "heading_change_after_release_deg")}
    if tt.size < 4:
        return out
    out["yaw_rate_at_release_deg_s"] = _interp_at(t, r, tr) * DEG_PER_RAD
    out["heading_change_after_release_deg"] = (psi[-1] - _interp_at(t, psi, tr)) * DEG_PER_RAD
    mt = tt >= tt[-1] - float(tail_fraction) * (tt[-1] - tt[0])
    final = _time_mean(tt[mt], rr[mt])
    out["final_yaw_rate_deg_s"] = final * DEG_PER_RAD
    x = tt - tr
    scale = max(float(np.max(np.abs(rr))), 1e-12)

    def model(x, r_res, a, T):
        return r_res + a * np.exp(-x / T)

    # start: residual = tail mean, T from the log of the decaying part
    a0 = rr[0] - final
    T0 = (x[-1] - x[0]) / 5.0
    dec = (rr - final) / a0 if a0 != 0.0 else np.zeros_like(rr)
    ok = (dec > 0.05) & (dec < 0.95)
    if np.count_nonzero(ok) >= 3:
        slope = np.polyfit(x[ok], np.log(dec[ok]), 1)[0]
        if slope < 0.0:
            T0 = -1.0 / slope
    try:
        p, _ = curve_fit(lambda x, r_res, a, T: model(x, r_res * scale, a * scale, T),
                         x, rr, p0=[final / scale, a0 / scale, T0], maxfev=20000)
        r_res, a, T = p[0] * scale, p[1] * scale, p[2]
    except (RuntimeError, ValueError):
        return out
    out["residual_yaw_rate_deg_s"] = r_res * DEG_PER_RAD
    out["residual_sign"] = 0.0 if abs(r_res) < residual_tol else math.copysign(1.0, r_res)
    out["time_constant_s"] = float(T)
    out["fit_rms_deg_s"] = float(np.sqrt(np.mean((model(x, r_res, a, T) - rr) ** 2))) * DEG_PER_RAD
    return {k: float(v) for k, v in out.items()}


# ---------------------------------------------------------------------- tube compare
def _window_extreme(tr, v, lo_t, hi_t, fn):
    """fn (np.minimum / np.maximum) of the piecewise-linear v over [lo_t, hi_t] per row."""
    lo = np.searchsorted(tr, lo_t, side="left")
    hi = np.searchsorted(tr, hi_t, side="right")  # samples lo..hi-1 inside
    ends = fn(np.interp(lo_t, tr, v), np.interp(hi_t, tr, v))
    has = hi > lo
    res = ends.copy()
    if np.any(has):
        vv = np.concatenate([v, v[-1:]])
        idx = np.empty(2 * int(np.count_nonzero(has)), dtype=np.intp)
        idx[0::2], idx[1::2] = lo[has], hi[has]
        red = fn.reduceat(vv, idx)[0::2]
        res[has] = fn(ends[has], red)
    return res


def tube_compare(t_ref, y_ref, t, y, abs_tol, rel_tol=0.0, time_tol=0.0):
    """Tube comparison of a signal (t, y) against a reference (t_ref, y_ref), like the
    FMI Cross-Check / csv-compare tube.

    The signal is resampled (linear interpolation) onto the reference times. The tube
    half-width is w = ``abs_tol`` + ``rel_tol`` * |y_ref| (units of y); with
    ``time_tol`` [s] > 0 the tube is widened in time: at t_i the lower bound is the
    minimum of (y_ref - w) and the upper bound the maximum of (y_ref + w) over
    [t_i - time_tol, t_i + time_tol] (reference taken piecewise linear, clipped to its
    time range). A reference time outside the signal's time range has no value and
    counts as a violation, and so does a NaN or infinite signal value where the reference
    is finite (NaN compares False with every bound, so it is tested for explicitly).

    Returns ``passed`` (bool: no point outside the tube), ``max_deviation`` = max
    |y(t_i) - y_ref(t_i)| (units of y, inf if a point has no value or a non-finite
    value where the reference is finite), ``n_nonfinite`` (reference points where the
    signal is NaN/inf but the reference finite), ``max_excess`` = how
    far the worst point lies outside the tube (0 if passed), ``fraction_outside``
    (points outside / reference points), ``first_violation_time`` [s] (nan if passed),
    ``n_points``.
    """
    tr = _as_time(t_ref)
    yr = _as_signal(y_ref, tr.size, "y_ref")
    ts = _as_time(t)
    ys = _as_signal(y, ts.size, "y")
    eps = 1e-9 * max(1.0, float(tr[-1] - tr[0]))
    covered = (tr >= ts[0] - eps) & (tr <= ts[-1] + eps)
    yi = np.interp(tr, ts, ys)
    w = float(abs_tol) + float(rel_tol) * np.abs(yr)
    low, up = yr - w, yr + w
    tt = float(time_tol)
    if tt > 0.0:
        lo_t = np.clip(tr - tt, tr[0], tr[-1])
        hi_t = np.clip(tr + tt, tr[0], tr[-1])
        low = _window_extreme(tr, low, lo_t, hi_t, np.minimum)
        up = _window_extreme(tr, up, lo_t, hi_t, np.maximum)
    nonfinite = covered & ~np.isfinite(yi) & np.isfinite(yr)
    excess = np.maximum(low - yi, yi - up)
    excess = np.where(covered & ~nonfinite, excess, np.inf)
    bad = excess > 0.0
    dev = np.where(covered & ~nonfinite, np.abs(yi - yr), np.inf)
    return {
        "passed": bool(not np.any(bad)),
        "max_deviation": float(np.max(dev)),
        "max_excess": float(max(np.max(excess), 0.0)),
        "fraction_outside": float(np.count_nonzero(bad) / tr.size),
        "first_violation_time": float(tr[np.argmax(bad)]) if np.any(bad) else NAN,
        "n_points": float(tr.size),
        "n_nonfinite": float(np.count_nonzero(nonfinite)),
    }
