"""cosim.analysis.plots (and the figure code of cosim.study, the sweep's labels): the structure
of the figures (axes, labels, lines, annotations, data ranges), never their pixels. The
figures are caught as they are saved."""
from __future__ import annotations

import copy
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cosim import study
from cosim.analysis import plots
from cosim.core import system
from cosim.core.columns import Columns
from cosim.core.recorder import read_csv
from cosim.core.scenario import ScenarioError, from_dict, load
from cosim.errors import UnitError
from cosim.sweep import plots as sweep_plots
from tests.support.scenarios import build_scenario, ship_alone_dict

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"


@pytest.fixture
def saved(monkeypatch):
    """{file name: figure} of every figure the plots save (saved for real, then kept open)."""
    figures = {}

    def keep(fig, path, plt):
        fig.savefig(path, dpi=40)
        figures[Path(path).name] = fig
        return Path(path)
    monkeypatch.setattr(plots, "_save", keep)
    yield figures
    import matplotlib.pyplot as plt
    plt.close("all")


def lines_of(ax) -> dict:
    """{legend label: Line2D} of an axes (the lines it draws with a label)."""
    return {line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")}


def course_change_columns(deg: bool = False) -> dict:
    """A 50 deg course change (first order, 60 s) with an 8 s held order and a lagging rudder."""
    t = np.arange(0.0, 400.0, 0.5)
    heading = math.radians(50.0) * (1.0 - np.exp(-t / 60.0))
    order = np.radians(20.0) * np.exp(-np.floor(t / 8.0) * 8.0 / 50.0)
    actual = np.radians(20.0) * np.exp(-np.clip(t - 2.0, 0, None) / 50.0)
    if deg:
        heading = np.degrees(heading)
    return {"time": t, "ship.heading": heading, "autopilot.rudder_order": order, "ship.rudder_angle": actual}


def course_scenario(**plots_table) -> object:
    data = ship_alone_dict(name="cc", description="a study of many cases")
    data["metrics"] = {"course_keeping": {"heading": "ship.heading", "rudder": "autopilot.rudder_order",
                                          "setpoint_deg": 50.0}}
    data["plots"] = {"rudder_angle": "ship.rudder_angle", **plots_table}
    return from_dict(data)


def turning_columns(direction: float = 1.0) -> dict:
    """A circle of radius 300 m entered at t = 10 s heading north, yaw rate 1 deg/s."""
    t = np.arange(0.0, 500.0, 0.5)
    r, rate, v = 300.0, math.radians(1.0), 300.0 * math.radians(1.0)
    turn = np.clip(t - 10.0, 0, None) * rate
    north = np.where(t < 10.0, v * (t - 10.0), r * np.sin(turn))
    east = np.where(t < 10.0, 0.0, direction * r * (1.0 - np.cos(turn)))
    return {"time": t, "ship.heading": direction * turn, "ship.position_north": north + v * 10.0,
            "ship.position_east": east, "ship.rudder_angle": np.where(t < 10.0, 0.0, direction * math.radians(35.0)),
            "ship.yaw_rate": np.where(t < 10.0, 0.0, direction * rate)}


def turning_scenario(rudder: bool = True):
    data = ship_alone_dict(name="tc", description="turning circle, starboard and port")
    data["logging"] = {"variables": ["ship.heading", "ship.rudder_angle", "ship.position_north",
                                     "ship.position_east"]}
    data["metrics"] = {"turning_circle": {"heading": "ship.heading", "north": "ship.position_north",
                                          "east": "ship.position_east", "length": 189.0, "execute_time": 10.0}}
    if rudder:
        data["plots"] = {"rudder_angle": "ship.rudder_angle"}
    return from_dict(data)


# --- units ---------------------------------------------------------------------------------

def test_a_column_is_drawn_converted_from_the_unit_it_was_logged_in_by_columns_in_unit(tmp_path, saved):
    columns = course_change_columns(deg=True)
    table = Columns(columns, {"ship.heading": "deg", "autopilot.rudder_order": "rad", "ship.rudder_angle": "rad"})
    plots.run_plots(course_scenario(), table, tmp_path)
    heading_ax, rudder_ax = saved["cc_course_keeping.png"].axes
    np.testing.assert_array_equal(lines_of(heading_ax)["heading"].get_ydata(), columns["ship.heading"])
    np.testing.assert_allclose(lines_of(rudder_ax)["rudder order"].get_ydata(),
                               np.degrees(columns["autopilot.rudder_order"]), rtol=1e-15)


def test_a_column_of_unknown_unit_is_drawn_as_si_and_one_of_another_quantity_is_refused(tmp_path, saved):
    plots.run_plots(course_scenario(), course_change_columns(), tmp_path)  # a plain dict: units unknown
    heading = lines_of(saved["cc_course_keeping.png"].axes[0])["heading"]
    assert max(heading.get_ydata()) == pytest.approx(50.0, abs=0.5)
    table = Columns(course_change_columns(), {"ship.heading": "m"})
    with pytest.raises(UnitError, match=r"plot: .*'ship.heading'"):
        plots.run_plots(course_scenario(), table, tmp_path)


def _figure_data(figures: dict) -> dict:
    """{(file, axes index, line label): (x, y)} of every labelled line of the figures."""
    return {(name, i, label): (np.asarray(line.get_xdata(), dtype=float), np.asarray(line.get_ydata(), dtype=float))
            for name, fig in figures.items() for i, ax in enumerate(fig.axes)
            for label, line in lines_of(ax).items()}


def test_the_swap_study_logging_heading_in_deg_draws_the_same_figures_as_logging_it_in_rad(
        tmp_path, saved, fmus_dir):
    base = load(SCENARIOS / "swap.toml").model_dump(mode="python", by_alias=True, exclude={"source"})
    base["stop_time"] = 40.0
    drawn = {}
    for unit in ("rad", "deg"):
        data = copy.deepcopy(base)
        for table in [data] + data["variants"]:
            if table.get("logging"):
                table["logging"]["variables"]["heading"]["unit"] = unit
        scenario = from_dict(data, f"swap.toml, heading in {unit}", SCENARIOS / "swap.toml")
        lines = study.run_study(scenario, fmus=fmus_dir, out=tmp_path / unit)
        heading_line, = [line for line in lines if line.startswith("  C ship: heading: inside the tube")]
        assert heading_line.endswith(f" {unit}")  # the deviation in the unit logged
        assert read_csv(tmp_path / unit / "swap_c_ship" / "swap_c_ship.csv").units["heading"] == unit
        drawn[unit] = _figure_data(saved)
        saved.clear()
    rad, deg = drawn["rad"], drawn["deg"]
    same = {key for key in rad if key[0] != "swap_deviation.png"}
    assert same and same <= deg.keys()
    assert {"swap_heading.png", "swap_rudder.png", "swap_c_ship_course_keeping.png"} <= {k[0] for k in same}
    for key in same:
        np.testing.assert_allclose(deg[key][1], rad[key][1], rtol=1e-12, atol=1e-12, err_msg=str(key))
    # the deviation plot is in the unit logged (the tube's abs_tol is in it too): deg = rad * 180 / pi
    def deviations(figures):
        return {k[2].split(" (")[0]: v[1] for k, v in figures.items()
                if k[:2] == ("swap_deviation.png", 0) and not k[2].startswith("tolerance")}
    dev_rad, dev_deg = deviations(rad), deviations(deg)
    assert dev_rad.keys() == dev_deg.keys() >= {"C ship", "C ship + C PID"}
    for label in ("C ship", "C ship + C PID"):
        big = dev_rad[label] > 1e-10
        np.testing.assert_allclose(dev_deg[label][big], np.degrees(dev_rad[label][big]), rtol=1e-6)


# --- one run -------------------------------------------------------------------------------

def test_a_course_keeping_figure_has_the_set_point_band_zoom_and_actual_rudder_and_order(tmp_path, saved):
    written = plots.run_plots(course_scenario(), course_change_columns(), tmp_path)
    assert [p.name for p in written] == ["cc_course_keeping.png"]
    fig = saved["cc_course_keeping.png"]
    heading_ax, rudder_ax = fig.axes
    assert heading_ax.get_ylabel() == "heading [deg]" and rudder_ax.get_ylabel() == "rudder [deg]"
    drawn = lines_of(heading_ax)
    assert set(drawn) == {"heading", "ordered course (50 deg)"}
    assert max(drawn["heading"].get_ydata()) == pytest.approx(50.0 * (1 - math.exp(-399.5 / 60)), rel=1e-6)
    band, = [p for p in heading_ax.patches if p.get_label() == "±2 deg band"]
    assert (band.get_y(), band.get_y() + band.get_height()) == pytest.approx((48.0, 52.0))
    zoom, = heading_ax.child_axes
    assert zoom.get_label() == "zoom"
    assert zoom.get_ylim() == pytest.approx((45.0, 55.0))
    assert zoom.get_xlim()[0] == pytest.approx(60.0 * math.log(10.0), abs=0.5)  # first within 5 deg
    rudder = lines_of(rudder_ax)
    assert set(rudder) == {"rudder angle (actual)", "rudder order"}
    assert max(rudder["rudder order"].get_ydata()) == pytest.approx(20.0)
    assert rudder["rudder order"].get_drawstyle() == "steps-post"
    assert fig._suptitle.get_text() == "a study of many cases: course keeping"


def test_a_figure_carries_the_title_it_is_given_not_the_studys(tmp_path, saved):
    plots.run_plots(turning_scenario(), turning_columns(), tmp_path, title="tc: port")
    assert saved["tc_turning_circle.png"]._suptitle.get_text().startswith("tc: port")
    assert saved["tc_track.png"].axes[0].get_title() == "tc: port: track"


def test_a_turning_circle_figure_has_a_rudder_panel_with_the_rudder_angle(tmp_path, saved):
    plots.run_plots(turning_scenario(), turning_columns(), tmp_path)
    heading_ax, rudder_ax = saved["tc_turning_circle.png"].axes
    rudder = lines_of(rudder_ax)["rudder angle (actual)"]
    assert max(rudder.get_ydata()) == pytest.approx(35.0)


def test_without_a_logged_rudder_there_is_no_rudder_panel_rather_than_an_empty_one(tmp_path, saved):
    plots.run_plots(turning_scenario(rudder=False), turning_columns(), tmp_path)
    axes = saved["tc_turning_circle.png"].axes
    assert len(axes) == 1 and all(ax.get_lines() for ax in axes)


def test_a_pullout_figure_shows_the_yaw_rate_the_release_and_the_rudder(tmp_path, saved):
    data = ship_alone_dict(name="po")
    data["metrics"] = {"pullout": {"heading": "ship.heading", "yaw_rate": "ship.yaw_rate", "release_time": 200.0}}
    data["plots"] = {"rudder_angle": "ship.rudder_angle"}
    plots.run_plots(from_dict(data), turning_columns(), tmp_path)
    heading_ax, yaw_ax, rudder_ax = saved["po_pullout.png"].axes
    assert yaw_ax.get_ylabel() == "yaw rate [deg/s]"
    assert max(lines_of(yaw_ax)["yaw rate"].get_ydata()) == pytest.approx(1.0)
    for ax in (heading_ax, yaw_ax, rudder_ax):
        assert lines_of(ax)["rudder released (t = 200 s)"].get_xdata()[0] == 200.0
    assert max(lines_of(rudder_ax)["rudder angle (actual)"].get_ydata()) == pytest.approx(35.0)


@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["starboard", "port"])
def test_a_turning_circle_track_has_start_and_execute_markers_and_advance_transfer_tactical_diameter(
        tmp_path, saved, direction):
    plots.run_plots(turning_scenario(), turning_columns(direction), tmp_path)
    ax = saved["tc_track.png"].axes[0]
    drawn = lines_of(ax)
    assert tuple(drawn["start (t = 0 s)"].get_xydata()[0]) == (0.0, 0.0)
    assert drawn["execute (t = 10 s)"].get_ydata()[0] == pytest.approx(300.0 * math.radians(1.0) * 10.0)
    texts = {t.get_gid(): t.get_text() for t in ax.texts if t.get_text()}
    # a circle of radius 300 m entered heading north: advance = transfer = 300 m, tactical diameter 600 m
    assert texts == {"advance": "advance 300 m", "transfer": "transfer 300 m",
                     "tactical diameter": "tactical diameter 600 m"}
    x90, = drawn["heading changed 90 deg"].get_xdata()
    assert x90 == pytest.approx(direction * 300.0, abs=1.0)  # east of the start for starboard, west for port
    arrows = [a for a in ax.texts if hasattr(a, "arrow_patch") and a.arrow_patch is not None]
    assert len(arrows) == 3


# --- a study -------------------------------------------------------------------------------

def test_the_steering_step_study_draws_the_papers_fig_5_2_and_5_3(tmp_path, saved):
    scenario = load(SCENARIOS / "steering_step.toml")
    base = course_change_columns()
    cases = []
    for k, variant in enumerate(scenario.variants):
        columns = dict(base, **{"ship.heading": base["ship.heading"] * (1 + 0.01 * k)})
        cases.append((scenario.with_variant(variant), variant.label, columns))
    written = plots.overlay_plots(scenario, cases, tmp_path)
    assert [p.name for p in written] == ["steering_step_fig5_2_heading.png", "steering_step_fig5_3_rudder.png"]
    heading = saved["steering_step_fig5_2_heading.png"]
    ax, = heading.axes
    assert ax.get_title().startswith("Fig. 5.2: Comparison of course between 8 s once and 6 s once")
    drawn = lines_of(ax)
    labels = [v.label for v in scenario.variants]
    assert set(labels) <= set(drawn) and "ordered course (50 deg)" in drawn
    styles = {(drawn[label].get_color(), drawn[label].get_linestyle()) for label in labels}
    assert len(styles) == len(labels)  # colour and line style: the 6 s and 8 s cases are told apart
    assert len({drawn[label].get_linestyle() for label in ("6 s", "8 s")}) == 2
    assert [p.get_label() for p in ax.patches] == ["±2 deg band"]
    assert [a.get_label() for a in ax.child_axes] == ["zoom"]
    rudder = saved["steering_step_fig5_3_rudder.png"]
    assert rudder._suptitle.get_text().startswith("Fig. 5.3")
    assert len(rudder.axes) == len(labels)
    for label, ax in zip(labels, rudder.axes):
        assert set(lines_of(ax)) == {f"{label}: rudder angle (actual)", f"{label}: rudder order"}


def test_a_tube_comparison_deviation_of_3e_7_rad_is_visible_on_the_deviation_plot(tmp_path, saved):
    scenario = load(SCENARIOS / "swap.toml")
    t = np.arange(0.0, 600.0, 0.1)
    ref = {"time": t, "heading": np.sin(t / 100), "rudder": np.cos(t / 50), "rudder_order": np.cos(t / 50)}
    other = dict(ref, heading=ref["heading"] + 3e-7 * np.sin(t / 30), rudder=ref["rudder"] + 0.002)
    cases = [(None, "our FMUs", ref), (None, "C ship", other), (None, "C ship + C PID", dict(ref))]
    cases = [(c, label, Columns(columns, {"heading": "rad", "rudder": "rad"})) for c, label, columns in cases]
    path = plots.deviation_plot(scenario, cases, tmp_path)
    assert path.name == "swap_deviation.png"
    heading_ax, rudder_ax = saved["swap_deviation.png"].axes
    assert heading_ax.get_yscale() == "log" and heading_ax.get_ylabel() == "|heading - reference| [rad]"
    drawn = lines_of(heading_ax)
    assert max(drawn["C ship (largest 3e-07 rad)"].get_ydata()) == pytest.approx(3e-7, rel=1e-3)
    assert heading_ax.get_ylim()[0] < 3e-8  # the axis reaches well below the deviation
    assert heading_ax.get_ylim()[1] > 0.002  # and above the tolerance line (0.001), which is not on its edge
    assert "C ship + C PID (identical)" in drawn
    assert drawn["tolerance 0.001 rad"].get_ydata()[0] == 0.001
    assert max(lines_of(rudder_ax)["C ship (largest 0.002 rad)"].get_ydata()) == pytest.approx(0.002)


def test_the_sea_states_study_draws_its_metrics_against_the_sea_state(tmp_path, saved):
    scenario = load(SCENARIOS / "sea_states.toml")
    rows = [{"case": v.label, "J_deg2": 100.0 + 10 * k, "steering_operations": 125, "heading_rms_deg": 0.1 * k,
             "overshoot_deg": 1.0} for k, v in enumerate(scenario.variants)]
    path = plots.against_plot(scenario, scenario.variants, rows, tmp_path)
    assert path.name == "sea_states_vs_sea_state_table_2_1.png"
    axes = saved[path.name].axes
    assert [ax.get_ylabel() for ax in axes] == [
        "rudder energy J = Σδ² [deg²]", "steering operations", "heading error RMS [deg]",
        "overshoot [deg]"]
    assert axes[-1].get_xlabel() == "sea state (Table 2.1)"
    line, = axes[0].get_lines()
    assert list(line.get_xdata()) == list(range(10)) and list(line.get_ydata()) == [100.0 + 10 * k for k in range(10)]


def test_a_study_titles_each_cases_figure_with_its_label(tmp_path, saved):
    scenario = turning_scenario()
    cases = []
    for label, direction in (("starboard", 1.0), ("port", -1.0)):
        case = scenario.model_copy(update={"name": f"tc_{label}"})
        (tmp_path / case.name).mkdir()
        cases.append((case, label, turning_columns(direction)))
    study._study_figures(scenario, cases, [{}, {}], tmp_path)
    assert saved["tc_port_turning_circle.png"]._suptitle.get_text() == "tc: port: turning circle"
    assert "starboard and port" not in saved["tc_port_track.png"].axes[0].get_title()
    assert set(lines_of(saved["tc_heading.png"].axes[0])) == {"starboard", "port"}


def test_a_plots_column_that_is_not_logged_is_refused_before_the_run(fmus_dir):
    data = ship_alone_dict()
    data["metrics"] = {"pullout": {"heading": "ship.heading", "yaw_rate": "ship.yaw_rate", "release_time": 5.0}}
    data["plots"] = {"rudder_angle": "ship.rudder_order"}
    with pytest.raises(ScenarioError, match=r"plots.rudder_angle: 'ship.rudder_order' is not a logged column"):
        system.build(build_scenario(data), fmus_dir)


# --- sweep labels --------------------------------------------------------------------------

def test_metric_and_axis_names_read_as_words():
    assert plots.metric_label("J_deg2") == "rudder energy J = Σδ² [deg²]"
    assert plots.metric_label("time_to_270deg_s") == "time to 270 deg heading change [s]"
    assert plots.metric_label("heading_max_deviation") == "heading: largest deviation from the reference"
    assert plots.plain("disturbances.sea_state") == "sea state"


def test_a_sweep_plot_labels_its_axes_and_lines_in_words(tmp_path, monkeypatch):
    figures = []
    import matplotlib.figure
    real = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda fig, *a, **k: (figures.append(fig), real(fig, *a, dpi=40))[1])

    def axis(name, values, unit=None):
        return SimpleNamespace(name=name, values=values, shown=values, unit=unit, is_seed=False, numeric=True)
    sweep = SimpleNamespace(name="sw", axes=[axis("disturbances.sea_state", [0, 3, 6]),
                                             axis("steering_step", [6.0, 8.0])])
    rows = [{"status": "ok", "disturbances.sea_state": s, "steering_step": h, "J_deg2": s * h}
            for s in (0, 3, 6) for h in (6.0, 8.0)]
    path = sweep_plots.plot_metric(sweep, rows, "J_deg2", "disturbances.sea_state", "steering_step", tmp_path)
    assert path.exists()
    ax = figures[0].axes[0]
    assert ax.get_xlabel() == "sea state" and ax.get_ylabel() == "rudder energy J = Σδ² [deg²]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["steering step = 6 s", "steering step = 8 s"]
    assert "J_deg2" not in figures[0]._suptitle.get_text() and "disturbances." not in figures[0]._suptitle.get_text()


def test_a_metric_against_plot_of_a_parameter_no_variant_sets_is_refused_before_the_run(tmp_path):
    data = ship_alone_dict(name="ss")
    data["metrics"] = {"pullout": {"heading": "ship.heading", "yaw_rate": "ship.yaw_rate", "release_time": 5.0}}
    data["variants"] = [{"label": "a", "parameters": {"ship.K": 0.08}}, {"label": "b"}]
    data["plots"] = {"against": {"parameter": "ship.K", "metrics": ["residual_yaw_rate_deg_s", "J_deg2"]}}
    with pytest.raises(ScenarioError) as info:
        study.run_study(from_dict(data), fmus=None, out=tmp_path / "out")
    text = str(info.value)
    assert "plots.against.parameter: 'ship.K' is not set by the variant(s) 'b'" in text
    assert "plots.against.metrics: 'J_deg2' is not a metric of this study" in text
    assert not (tmp_path / "out").exists()


def test_without_metrics_the_plots_columns_are_not_needed(fmus_dir):
    """An imported or exported copy of a scenario drops its metrics and logging aliases: no figure, no check."""
    data = ship_alone_dict()
    data["plots"] = {"rudder_angle": "rudder"}
    assert system.build(build_scenario(data), fmus_dir).scenario.plots.rudder_angle == "rudder"


# --- the metrics drawn where they were measured -----------------------------------------------

def test_a_course_keeping_figure_marks_the_settling_time_and_overshoot_and_states_j(tmp_path, saved):
    from cosim.analysis.evaluate import evaluate
    scenario, columns = course_scenario(), course_change_columns()
    columns["ship.heading"] = columns["ship.heading"] * 1.04  # 2 deg past 50 deg: an overshoot
    results = evaluate(scenario, columns)
    plots.run_plots(scenario, columns, tmp_path, results=results)
    heading_ax, rudder_ax = saved["cc_course_keeping.png"].axes
    r = results["course_keeping"]
    drawn = lines_of(heading_ax)
    settled, = [v for k, v in drawn.items() if k.startswith("settled into ±2 deg")]
    assert settled.get_xdata()[0] == pytest.approx(r["settling_time_s"])
    peak, = [v for k, v in drawn.items() if k.startswith(f"overshoot {r['overshoot_deg']:.2f} deg")]
    assert peak.get_ydata()[0] == pytest.approx(50.0 + r["overshoot_deg"])
    text, = [t.get_text() for t in rudder_ax.texts if t.get_gid() == "metrics"]
    assert text == f"J = Σδ² = {r['J_deg2']:.0f} deg², {r['steering_operations']:.0f} steering operations"


def test_a_zig_zag_figure_marks_both_overshoots_at_their_peaks(tmp_path, saved):
    from cosim.analysis.evaluate import evaluate
    t = np.arange(0.0, 400.0, 0.5)
    heading = np.radians(27.0) * np.sin(2 * np.pi * (t - 10.0).clip(0) / 180.0)
    rudder = np.where(t < 10.0, 0.0, np.radians(20.0) * np.sign(np.cos(2 * np.pi * (t - 10.0) / 180.0 - 0.9)))
    data = ship_alone_dict(name="zz")
    data["metrics"] = {"zigzag": {"heading": "ship.heading", "rudder": "ship.rudder_angle", "angle_deg": 20.0}}
    scenario = from_dict(data)
    columns = {"time": t, "ship.heading": heading, "ship.rudder_angle": rudder}
    results = evaluate(scenario, columns)
    plots.run_plots(scenario, columns, tmp_path, results=results)
    drawn = lines_of(saved["zz_zigzag.png"].axes[0])
    r = results["zigzag"]
    first, = [v for k, v in drawn.items() if k.startswith("1st overshoot")]
    second, = [v for k, v in drawn.items() if k.startswith("2nd overshoot")]
    assert first.get_ydata()[0] == pytest.approx(20.0 + r["first_overshoot_deg"]) == pytest.approx(27.0, abs=0.05)
    assert second.get_ydata()[0] == pytest.approx(-20.0 - r["second_overshoot_deg"]) == pytest.approx(-27.0, abs=0.05)
    assert saved["zz_zigzag.png"]._suptitle.get_text().endswith(": zig-zag test")


def test_a_turning_circle_figure_marks_the_times_to_90_180_and_360_deg(tmp_path, saved):
    from cosim.analysis.evaluate import evaluate
    scenario, columns = turning_scenario(), turning_columns()
    results = evaluate(scenario, columns)
    plots.run_plots(scenario, columns, tmp_path, results=results)
    drawn = lines_of(saved["tc_turning_circle.png"].axes[0])
    for angle in (90, 180, 360):
        mark, = [v for k, v in drawn.items() if k.startswith(f"heading changed {angle} deg")]
        assert mark.get_xdata()[0] == pytest.approx(10.0 + angle, abs=0.01)  # 1 deg/s from t = 10 s
        assert mark.get_ydata()[0] == pytest.approx(angle)


def test_a_heading_that_wraps_at_360_deg_is_drawn_continuous(tmp_path, saved):
    columns = turning_columns()
    columns["ship.heading"] = np.mod(columns["ship.heading"], 2 * np.pi)
    plots.run_plots(turning_scenario(), columns, tmp_path)
    heading = lines_of(saved["tc_turning_circle.png"].axes[0])["heading"].get_ydata()
    assert np.max(np.abs(np.diff(heading))) < 1.0 and heading[-1] == pytest.approx(489.5, abs=0.01)


def test_a_studys_markdown_table_names_metrics_in_words_says_never_for_no_settling_and_puts_wall_time_last():
    from cosim.analysis.tables import markdown_table
    rows = [{"case": "6 s", "wall_time_s": 3.0, "J_deg2": 5610.4, "settling_time_s": math.nan, "heading_in_tube": True},
            {"case": "8 s", "wall_time_s": 2.0, "J_deg2": 4467.0, "settling_time_s": 201.8, "heading_in_tube": False}]
    text = markdown_table(rows, list(rows[0]), {"6 s": {"J_deg2": 6127.88}})
    lines = text.splitlines()
    assert lines[0] == "| metric | 6 s | 8 s | reference |"
    assert lines[2] == "| rudder energy J = Σδ² [deg²] | 5610 | 4467 | 6 s: 6128 |"
    assert lines[3] == "| settling time (±2 deg) [s] | never | 201.8 | - |"
    assert lines[4] == "| heading: inside the tube | yes | no | - |"
    assert lines[-1] == "| wall time [s] | 3 | 2 | - |"
