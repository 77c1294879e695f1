"""The PNGs of a run and of a study, in the words and units of a marine control engineer's
report (docs/figures.md). matplotlib is imported when a plot is drawn (Agg backend, no display).

* ``run_plots``: one figure per metric kind of a run (heading, yaw rate for a pull-out, the
  rudder: actual angle and order where both are logged), and the track of a manoeuvre with
  its start marker and, for a turning circle, the advance, transfer and tactical diameter.
* ``overlay_plots``: a study's heading of every case on one axes (colour and line style per
  case; the set point, the +-``band_deg`` band and a zoom near the set point), and its rudder
  (a panel per case, actual angle and order): the paper's Fig. 5.2 / 5.3 for steering_step.
* ``deviation_plot``: a tube comparison's |deviation| from the reference case on a log axis,
  with the tolerance, so a 3e-7 rad difference is as visible as a 0.1 rad one.
* ``against_plot``: a study's metrics against a parameter its cases set (sea_states).

Every logged column is read in the unit it was logged in and converted to the unit drawn by
``cosim.core.columns.Columns.in_unit``, the conversion the metrics use too: ``columns`` is
what ``cosim.core.recorder.read_csv`` gives (units from the run's metadata), so a heading
logged in deg is drawn as it is, not converted twice.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Optional

import numpy as np

from ..core.columns import Columns
from ..core.scenario import Scenario, slug
from ..errors import UnitError

STYLES = ("-", "--", "-.", ":")

# result keys -> plain words and unit (what a report's axis says); other keys: see metric_label
METRIC_LABELS = {
    "J_deg2": "rudder energy J = Σδ² [deg²]",
    "steering_operations": "steering operations",
    "rudder_changes": "rudder order changes",
    "integral_delta_sq_rad2s": "integral of rudder angle² [rad²·s]",
    "rudder_travel_rad": "rudder travel [rad]",
    "overshoot_deg": "overshoot [deg]",
    "rise_time_s": "rise time [s]",
    "settling_time_s": "settling time (±2 deg) [s]",
    "heading_rms_deg": "heading error RMS [deg]",
    "advance_m": "advance [m]", "transfer_m": "transfer [m]", "tactical_diameter_m": "tactical diameter [m]",
    "steady_turning_diameter_m": "steady turning diameter [m]",
    "residual_yaw_rate_deg_s": "residual yaw rate [deg/s]",
    "yaw_rate_at_release_deg_s": "yaw rate at release [deg/s]",
    "time_constant_s": "time constant [s]",
    "first_overshoot_deg": "first overshoot [deg]", "second_overshoot_deg": "second overshoot [deg]",
    "initial_turning_time_s": "initial turning time [s]", "time_to_check_yaw_s": "time to check yaw [s]",
    "period_s": "period [s]",
    "wall_time_s": "wall time [s]",
}
_SUFFIXES = (("_deg2", "deg²"), ("_rad2s", "rad²·s"), ("_deg_s", "deg/s"), ("_deg", "deg"), ("_rad", "rad"),
             ("_kn", "kn"), ("_m", "m"), ("_L", "ship lengths"), ("_s", "s"))


def metric_label(key: str) -> str:
    """A result key in words with its unit: 'J_deg2' -> 'rudder energy J = ... [deg²]'."""
    if key in METRIC_LABELS:
        return METRIC_LABELS[key]
    turned = re.fullmatch(r"time_to_(\d+)deg_s", key)
    if turned:
        return f"time to {turned.group(1)} deg heading change [s]"
    if key.endswith("_max_deviation"):
        return f"{plain(key[:-len('_max_deviation')])}: largest deviation from the reference"
    if key.endswith("_in_tube"):
        return f"{plain(key[:-len('_in_tube')])}: inside the tube"
    for suffix, unit in _SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return f"{key[:-len(suffix)].replace('_', ' ')} [{unit}]"
    return key.replace("_", " ")


def plain(name: str) -> str:
    """A column or 'component.variable' name in words: 'disturbances.sea_state' -> 'sea state'."""
    return name.rpartition(".")[2].replace("_", " ")


# --- units -------------------------------------------------------------------------------

# the unit each drawn quantity is taken in where a column's unit is not known (a CSV without
# its metadata, a plain dict): SI, what the project's FMUs declare
_ASSUMED = {"deg": "rad", "deg/s": "rad/s", "rad": "rad", "rad/s": "rad/s", "m": "m"}


def _table(columns) -> Columns:
    """``columns`` as a :class:`Columns` (a plain dict: units unknown)."""
    return columns if isinstance(columns, Columns) else Columns(columns)


def _drawn(columns: Columns, name: str, wanted: str) -> np.ndarray:
    """Column ``name`` in the unit drawn, by ``Columns.in_unit`` (the one conversion of
    metrics and plots); a column of unknown unit is taken in SI (``_ASSUMED``)."""
    try:
        return columns.in_unit(name, wanted, assume=_ASSUMED.get(wanted, wanted))
    except UnitError as error:
        raise UnitError(f"plot: {error}") from None


# --- helpers -----------------------------------------------------------------------------

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path, plt) -> Path:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _rudder_columns(scenario: Scenario, kind: str, spec: dict) -> tuple[Optional[str], Optional[str]]:
    """(actual rudder angle column, rudder order column) of a metric kind; None: not logged."""
    actual = scenario.plots.rudder_angle
    order = scenario.plots.rudder_order
    if kind == "course_keeping" and order is None:
        order = spec.get("rudder")
    if kind == "zigzag" and actual is None:
        actual = spec.get("rudder")
    if order == actual:
        order = None
    return actual, order


def _setpoint_band(ax, setpoint: float, band: float, t) -> None:
    ax.axhline(setpoint, ls="--", c="k", lw=0.8, label=f"ordered course ({setpoint:g} deg)")
    if band > 0:
        ax.axhspan(setpoint - band, setpoint + band, color="tab:green", alpha=0.12, lw=0,
                   label=f"±{band:g} deg band")


def _zoom(ax, plots, setpoint: float, traces: list) -> None:
    """An inset with the set point +- zoom_deg from the first entry into that range on."""
    zoom = plots.zoom_deg
    if not zoom:
        return
    starts = []
    for t, y, _ in traces:
        inside = np.nonzero(np.abs(y - setpoint) <= zoom)[0]
        if inside.size:
            starts.append(t[inside[0]])
    if not starts:
        return
    t0, t1 = min(starts), max(t[-1] for t, _, _ in traces)
    if not t1 > t0:
        return
    inset = ax.inset_axes([0.45, 0.08, 0.52, 0.5])
    for t, y, style in traces:
        inset.plot(t, y, **style)
    inset.axhline(setpoint, ls="--", c="k", lw=0.8)
    if plots.band_deg > 0:
        inset.axhspan(setpoint - plots.band_deg, setpoint + plots.band_deg, color="tab:green", alpha=0.12, lw=0)
    inset.set_xlim(t0, t1)
    inset.set_ylim(setpoint - zoom, setpoint + zoom)
    inset.set_title(f"zoom: set point ±{zoom:g} deg", fontsize=7)
    inset.tick_params(labelsize=7)
    inset.grid(True, alpha=0.3)
    inset.set_label("zoom")


# --- one run -----------------------------------------------------------------------------

def run_plots(scenario: Scenario, columns: dict, out: Path, title: Optional[str] = None,
              results: Optional[dict] = None) -> list[Path]:
    """A figure per metric kind (``<name>_<kind>.png``) and the track (``<name>_track.png``)
    of a run's ``columns`` (a :class:`Columns`: each converted from its unit); ``title``
    heads them (default: the scenario's description); ``results`` (what
    ``cosim.analysis.evaluate.evaluate`` gives) marks the metrics on the figures (settling
    and overshoot, zig-zag overshoots, times to 90/180/360 deg, the residual yaw rate) and
    states J and the steering operations; the files written."""
    plt = _pyplot()
    columns = _table(columns)
    results = results or {}
    out = Path(out)
    title = title or scenario.description or scenario.name
    written = []
    t = np.asarray(columns["time"], dtype=float)
    for kind, spec in scenario.metrics.items():
        if "heading" not in spec:
            continue
        actual, order = _rudder_columns(scenario, kind, spec)
        panels = ["heading"] + (["yaw_rate"] if "yaw_rate" in spec else []) + \
            (["rudder"] if actual or order else [])
        fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(9, 2.6 + 2.2 * len(panels)), squeeze=False)
        axes = dict(zip(panels, axes[:, 0]))
        heading = np.unwrap(_drawn(columns, spec["heading"], "deg"), period=360.0)  # a ship that wraps at 360
        ax = axes["heading"]
        ax.plot(t, heading, c="tab:blue", lw=1.2, label=plain(spec["heading"]))
        if "setpoint_deg" in spec:
            setpoint = float(spec["setpoint_deg"])
            _setpoint_band(ax, setpoint, scenario.plots.band_deg, t)
            _zoom(ax, scenario.plots, setpoint, [(t, heading, dict(c="tab:blue", lw=1.0))])
        if kind == "zigzag":
            a = float(spec["angle_deg"])
            for level, label in ((a, f"±{a:g} deg (zig-zag angle)"), (-a, None)):
                ax.axhline(level, ls=":", c="k", lw=0.8, label=label)
        ax.set_ylabel("heading [deg]")
        if "yaw_rate" in spec:
            ay = axes["yaw_rate"]
            ay.plot(t, _drawn(columns, spec["yaw_rate"], "deg/s"), c="tab:purple", lw=1.2,
                    label=plain(spec["yaw_rate"]))
            ay.axhline(0.0, c="k", lw=0.5)
            ay.set_ylabel("yaw rate [deg/s]")
        if "release_time" in spec:
            for name in panels:
                axes[name].axvline(float(spec["release_time"]), c="tab:red", ls="--", lw=0.8,
                                   label=f"rudder released (t = {float(spec['release_time']):g} s)")
        if "rudder" in axes:
            ar = axes["rudder"]
            if actual:
                ar.plot(t, _drawn(columns, actual, "deg"), c="tab:blue", lw=1.2, label="rudder angle (actual)")
            if order:
                ar.step(t, _drawn(columns, order, "deg"), where="post", c="tab:orange", ls="--", lw=1.0,
                        label="rudder order")
            ar.set_ylabel("rudder [deg]")
        _mark_metrics(axes, kind, spec, results.get(kind) or {}, t, heading)
        for name, ax in axes.items():
            ax.grid(True, alpha=0.3)
            if name == "heading" and ax.child_axes:  # the zoom is bottom right: keep the legend clear of it
                ax.legend(loc="lower left", bbox_to_anchor=(0.08, 0.02), fontsize=8)
            else:
                ax.legend(loc="best", fontsize=8)
        axes[panels[-1]].set_xlabel("time [s]")
        fig.suptitle(f"{title}: {KIND_WORDS.get(kind, kind.replace('_', ' '))}", fontsize=10)
        fig.tight_layout()
        written.append(_save(fig, out / f"{scenario.name}_{kind}.png", plt))
        if {"north", "east"} <= spec.keys():
            written.append(track_plot(scenario, columns, kind, spec, out, title))
    return written


KIND_WORDS = {"course_keeping": "course keeping", "turning_circle": "turning circle", "zigzag": "zig-zag test",
              "pullout": "pull-out test"}


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _mark_metrics(axes: dict, kind: str, spec: dict, r: dict, t, heading) -> None:
    """The metrics of ``r`` (one kind's results) drawn where they were measured."""
    ax = axes["heading"]
    box = dict(boxstyle="round,pad=0.3", fc="white", ec="0.7", alpha=0.9)
    if kind == "course_keeping":
        t_c = float(r.get("change_time_s", 0.0) or 0.0)
        setpoint = float(spec.get("setpoint_deg", 0.0))
        if _finite(r.get("settling_time_s")):
            ts = t_c + r["settling_time_s"]
            ax.axvline(ts, c="tab:green", ls=":", lw=1.2, label=f"settled into ±2 deg (t = {ts:.0f} s)")
        if _finite(r.get("overshoot_deg")) and r["overshoot_deg"] > 0 and _finite(r.get("peak_time_s")):
            sign = 1.0 if float(r.get("change_deg", 1.0) or 1.0) >= 0 else -1.0
            tp = t_c + r["peak_time_s"]
            ax.plot(tp, setpoint + sign * r["overshoot_deg"], "v", c="tab:red", ms=7,
                    label=f"overshoot {r['overshoot_deg']:.2f} deg (t = {tp:.0f} s)")
        where = axes.get("rudder", ax)
        parts = []
        if _finite(r.get("J_deg2")):
            parts.append(f"J = Σδ² = {r['J_deg2']:.0f} deg²")
        if _finite(r.get("steering_operations")):
            parts.append(f"{r['steering_operations']:.0f} steering operations")
        if parts:
            # top centre: the rudder is large only in the turn (left), the legend is at the right
            where.text(0.5, 0.96, ", ".join(parts), transform=where.transAxes, ha="center", va="top",
                       fontsize=8, bbox=box, gid="metrics")
    elif kind == "zigzag":
        a = float(spec["angle_deg"])
        side = float(r.get("side", 1.0) or 1.0) if _finite(r.get("side")) else 1.0
        psi0 = float(np.interp(r["first_execute_s"], t, heading)) if _finite(r.get("first_execute_s")) else 0.0
        for key, time_key, sign, label in (("first_overshoot_deg", "first_overshoot_time_s", side, "1st"),
                                          ("second_overshoot_deg", "second_overshoot_time_s", -side, "2nd")):
            if _finite(r.get(key)) and _finite(r.get(time_key)):
                y = psi0 + sign * (a + r[key])
                ax.plot(r[time_key], y, "v" if sign > 0 else "^", c="tab:red", ms=7,
                        label=f"{label} overshoot {r[key]:.1f} deg (t = {r[time_key]:.0f} s)")
    elif kind == "turning_circle":
        t0 = float(spec.get("execute_time", 0.0))
        psi0 = float(np.interp(t0, t, heading))
        turn = 1.0 if heading[-1] >= psi0 else -1.0
        for angle in (90, 180, 360):
            if _finite(r.get(f"time_to_{angle}deg_s")):
                ta = t0 + r[f"time_to_{angle}deg_s"]
                ax.plot(ta, psi0 + turn * angle, "o", ms=5, c="tab:red",
                        label=f"heading changed {angle} deg (t = {ta:.0f} s)")
    elif kind == "pullout" and "yaw_rate" in axes and _finite(r.get("residual_yaw_rate_deg_s")):
        axes["yaw_rate"].axhline(r["residual_yaw_rate_deg_s"], c="tab:red", ls=":", lw=1.0,
                                 label=f"residual yaw rate {r['residual_yaw_rate_deg_s']:.2g} deg/s (fit)")


def track_plot(scenario: Scenario, columns: dict, kind: str, spec: dict, out: Path, title: str) -> Path:
    """North against east with the start marker; for a turning circle the execute point, the
    advance, transfer (at 90 deg) and tactical diameter (at 180 deg) of ``metrics.turning_circle``."""
    plt = _pyplot()
    columns = _table(columns)
    t = np.asarray(columns["time"], dtype=float)
    north = _drawn(columns, spec["north"], "m")
    east = _drawn(columns, spec["east"], "m")
    fig, ax = plt.subplots(figsize=(9.5, 7))
    ax.plot(east, north, c="tab:blue", lw=1.2, label="track (midship)")
    ax.plot(east[0], north[0], "o", c="tab:green", ms=8, label=f"start (t = {t[0]:g} s)")
    ax.plot(east[-1], north[-1], "s", c="tab:red", ms=6, label=f"end (t = {t[-1]:g} s)")
    if kind == "turning_circle":
        _turning_annotations(ax, t, north, east, _drawn(columns, spec["heading"], "rad"), spec)
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    ax.set_title(f"{title}: track", fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(out) / f"{scenario.name}_track.png", plt)


def _turning_annotations(ax, t, north, east, heading, spec) -> None:
    from . import metrics
    box = dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85)
    t0 = float(spec.get("execute_time", 0.0))
    r = metrics.turning_circle(t, heading, north, east, float(spec["length"]), execute_time=t0)
    n0, e0, psi0 = (float(np.interp(t0, t, v)) for v in (north, east, np.unwrap(heading)))
    c, s = math.cos(psi0), math.sin(psi0)
    side = r["turn_direction"] or 1.0
    ax.plot(e0, n0, "^", c="k", ms=8, label=f"execute (t = {t0:g} s)")

    def point(x, y):  # along-track x, lateral y (towards the turn) -> (east, north)
        return e0 + x * s + y * side * c, n0 + x * c - y * side * s

    adv, tra, tac = r.get("advance_m", math.nan), r.get("transfer_m", math.nan), r.get("tactical_diameter_m", math.nan)
    if math.isfinite(adv) and math.isfinite(tra):
        (ea, na), (eb, nb) = point(0, 0), point(adv, 0)
        ax.annotate("", xy=(eb, nb), xytext=(ea, na), arrowprops=dict(arrowstyle="<->", color="tab:orange"))
        ax.text((ea + eb) / 2, (na + nb) / 2, f"advance {adv:.0f} m", bbox=box, color="tab:orange", fontsize=8,
                ha="right" if side > 0 else "left", va="center", gid="advance")
        (ea, na), (eb, nb) = point(adv, 0), point(adv, tra)
        ax.annotate("", xy=(eb, nb), xytext=(ea, na), arrowprops=dict(arrowstyle="<->", color="tab:purple"))
        ax.text((ea + eb) / 2, (na + nb) / 2, f"transfer {tra:.0f} m", bbox=box, color="tab:purple", fontsize=8,
                ha="center", va="bottom", gid="transfer")
        ax.plot(eb, nb, "o", c="tab:purple", ms=5, label="heading changed 90 deg")
    if math.isfinite(tac):
        x180 = float(np.interp(t0 + r.get("time_to_180deg_s", math.nan), t, (north - n0) * c + (east - e0) * s))
        (ea, na), (eb, nb) = point(x180, 0), point(x180, tac)
        ax.annotate("", xy=(eb, nb), xytext=(ea, na), arrowprops=dict(arrowstyle="<->", color="tab:brown"))
        ax.text((ea + eb) / 2, (na + nb) / 2, f"tactical diameter {tac:.0f} m", bbox=box, color="tab:brown", fontsize=8,
                ha="center", va="top", gid="tactical diameter")
        ax.plot(eb, nb, "o", c="tab:brown", ms=5, label="heading changed 180 deg")
        ax.plot(*zip(point(0, 0), point(x180, 0)), ls=":", c="grey", lw=0.8)


# --- a study -----------------------------------------------------------------------------

def _figure_file(scenario: Scenario, title: Optional[str], what: str) -> str:
    """'<name>_fig5_2_heading.png' for a title 'Fig. 5.2: ...', else '<name>_<what>.png'."""
    if title and title.lower().startswith("fig"):
        number = title.split(":")[0].split(None, 1)[-1].strip().replace(".", "_")
        return f"{scenario.name}_fig{slug(number)}_{what}.png"
    return f"{scenario.name}_{what}.png"


def overlay_plots(scenario: Scenario, runs: list, out: Path) -> list[Path]:
    """The heading of every case on one axes and the rudder of every case (a panel each,
    actual angle and order); ``runs`` [(case scenario, label, columns)], each case's
    columns a :class:`Columns`. Titles from ``[plots]`` (Fig. 5.2 / 5.3 for steering_step)."""
    plt = _pyplot()
    out = Path(out)
    cases = [(case, label, _table(columns), kind_spec) for case, label, columns in runs
             if (kind_spec := next(((k, s) for k, s in case.metrics.items() if "heading" in s), None))]
    if not cases:
        return []
    plots = scenario.plots
    written = []
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    def style(i):
        return dict(c=colours[i % len(colours)], ls=STYLES[i % len(STYLES)], lw=1.3)

    fig, ax = plt.subplots(figsize=(11.5, 5.5), layout="constrained")
    traces = []
    setpoint = None
    for i, (case, label, columns, (kind, spec)) in enumerate(cases):
        t = np.asarray(columns["time"], dtype=float)
        y = np.unwrap(_drawn(columns, spec["heading"], "deg"), period=360.0)
        ax.plot(t, y, label=label, **style(i))
        traces.append((t, y, style(i)))
        if "setpoint_deg" in spec:
            setpoint = float(spec["setpoint_deg"])
    if setpoint is not None:
        _setpoint_band(ax, setpoint, plots.band_deg, None)
        _zoom(ax, plots, setpoint, traces)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading [deg]")
    ax.grid(True, alpha=0.3)
    # outside the axes: inside, a legend of several cases hides the turn (the curves' steep part)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    heading_title = plots.heading_figure or f"{scenario.name}: heading of every case"
    ax.set_title(heading_title, fontsize=10)
    written.append(_save(fig, out / _figure_file(scenario, plots.heading_figure, "heading"), plt))

    rudders = [(c, label, columns, _rudder_columns(c, kind, spec))
               for c, label, columns, (kind, spec) in cases]
    rudders = [r for r in rudders if any(r[3])]
    if rudders:
        fig, axes = plt.subplots(len(rudders), 1, sharex=True, sharey=True, layout="constrained",
                                 figsize=(10, 1.2 + 2.2 * len(rudders)), squeeze=False)
        for i, ((case, label, columns, (actual, order)), ax) in enumerate(zip(rudders, axes[:, 0])):
            t = np.asarray(columns["time"], dtype=float)
            c = colours[[x[1] for x in cases].index(label) % len(colours)]
            if actual:
                ax.plot(t, _drawn(columns, actual, "deg"), c=c, lw=1.2, label=f"{label}: rudder angle (actual)")
            if order:
                ax.step(t, _drawn(columns, order, "deg"), where="post", c="k", ls="--", lw=0.8,
                        label=f"{label}: rudder order")
            ax.set_ylabel("rudder [deg]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(plots.rudder_figure or f"{scenario.name}: rudder of every case", fontsize=10)
        written.append(_save(fig, out / _figure_file(scenario, plots.rudder_figure, "rudder"), plt))
    return written


def deviation_plot(scenario: Scenario, runs: list, out: Path) -> Optional[Path]:
    """|signal - reference| of every case of ``[compare]``, on the reference's times, a panel
    per signal on a log axis, with the tube's abs_tol: ``<name>_deviation.png``."""
    spec = scenario.compare
    if spec is None:
        return None
    plt = _pyplot()
    by_label = {label: _table(columns) for _, label, columns in runs}
    ref = by_label[spec.reference]
    others = [label for _, label, _ in runs if label != spec.reference]
    fig, axes = plt.subplots(len(spec.signals), 1, sharex=True, figsize=(10, 1.5 + 2.6 * len(spec.signals)),
                             squeeze=False)
    tr = np.asarray(ref["time"], dtype=float)
    for signal, ax in zip(spec.signals, axes[:, 0]):
        unit = ref.units.get(signal) or ""
        yr = np.asarray(ref[signal], dtype=float)
        floor = spec.abs_tol * 1e-9
        for i, label in enumerate(others):
            columns = by_label[label]
            y = columns.in_unit(signal, unit, assume=unit) if unit else np.asarray(columns[signal], dtype=float)
            dev = np.abs(np.interp(tr, np.asarray(columns["time"], dtype=float), y) - yr)
            worst = float(np.max(dev)) if dev.size else math.nan
            ax.semilogy(tr, np.maximum(dev, floor), ls=STYLES[i % len(STYLES)], lw=1.1,
                        label=f"{label} (largest {worst:.2g} {unit})" if worst > 0 else f"{label} (identical)")
        ax.axhline(spec.abs_tol, c="tab:red", ls="--", lw=1.0, label=f"tolerance {spec.abs_tol:g} {unit}")
        ax.set_ylabel(f"|{plain(signal)} - reference|" + (f" [{unit}]" if unit else ""))
        top = max([spec.abs_tol] + [float(np.max(line.get_ydata())) for line in ax.get_lines()])
        ax.set_ylim(floor, top * 3.0)  # the tolerance line inside the axes, not on its edge
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{scenario.name}: deviation of each case from '{spec.reference}' "
                 f"(values below {floor:.0e} drawn at {floor:.0e})", fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(out) / f"{scenario.name}_deviation.png", plt)


def against_plot(scenario: Scenario, variants: list, rows: list, out: Path) -> Optional[Path]:
    """The study's metrics against ``[plots.against].parameter`` (the value each variant
    sets), a panel per metric: ``<name>_vs_<label>.png``."""
    against = scenario.plots.against
    if against is None:
        return None
    from ..core.metric_kinds import HEADLINE
    xs, picked = [], []
    for variant, row in zip(variants, rows):
        value = variant.parameters.get(against.parameter)
        value = getattr(value, "value", value)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            xs.append(float(value))
            picked.append(row)
    keys = against.metrics or [k for keys in HEADLINE.values() for k in keys]
    keys = [k for k in keys if any(isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool)
                                   and math.isfinite(r.get(k)) for r in picked)]
    if not xs or not keys:
        return None
    plt = _pyplot()
    label = against.label or plain(against.parameter)
    fig, axes = plt.subplots(len(keys), 1, sharex=True, figsize=(9, 1.2 + 2.2 * len(keys)), squeeze=False)
    order = np.argsort(xs)
    for key, ax in zip(keys, axes[:, 0]):
        ys = [picked[i].get(key) for i in order]
        ys = [float(y) if isinstance(y, (int, float)) else math.nan for y in ys]
        ax.plot([xs[i] for i in order], ys, "o-", lw=1.3)
        ax.set_ylabel(metric_label(key), fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel(label)
    fig.suptitle(f"{scenario.name}: metrics against {label}\n{scenario.description}", fontsize=10)
    fig.tight_layout()
    name = re.sub("_+", "_", slug(label)).strip("_")
    return _save(fig, Path(out) / f"{scenario.name}_vs_{name}.png", plt)
