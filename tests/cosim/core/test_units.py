"""cosim.core.units.conversion directly, and a unit conversion on a live connection
(our ShipPlant's heading in rad into the third-party C PID's course_meas_deg)."""
from __future__ import annotations

import math

import pytest

from cosim.core import simulation, system, units
from cosim.core.model_description import UnitDefinition
from tests.support.scenarios import build_scenario, loop_dict, pid_ship, read_columns, run

DEG = math.pi / 180.0


def conv(a, b, defs_a=None, defs_b=None):
    return units.conversion(a, defs_a or {}, b, defs_b or {}, "test")


def test_same_unit_is_the_identity():
    c = conv("rad", "rad")
    assert c is units.IDENTITY and c.identity and c(1.25) == 1.25
    assert conv(None, None).identity  # two undeclared ends: nothing to convert


def test_rad_deg_both_ways():
    to_deg, to_rad = conv("rad", "deg"), conv("deg", "rad")
    assert to_deg.factor == pytest.approx(180.0 / math.pi, rel=1e-15) and to_deg.offset == 0.0
    assert to_deg(math.pi) == pytest.approx(180.0, rel=1e-15)
    assert to_rad(90.0) == pytest.approx(math.pi / 2, rel=1e-15)
    assert to_rad(to_deg(0.7)) == pytest.approx(0.7, rel=1e-15)
    assert conv("rad/s", "deg/s")(1.0) == pytest.approx(180.0 / math.pi, rel=1e-15)
    assert conv("deg/s2", "rad/s2")(1.0) == pytest.approx(DEG, rel=1e-15)


def test_speeds():
    assert conv("kn", "m/s")(1.0) == pytest.approx(1852.0 / 3600.0, rel=1e-15)
    assert conv("m/s", "kn")(9.0028) == pytest.approx(17.5, rel=1e-4)
    assert conv("km/h", "m/s")(36.0) == pytest.approx(10.0, rel=1e-15)
    assert conv("knot", "km/h")(1.0) == pytest.approx(1.852, rel=1e-15)
    assert conv("kn", "knot").factor == pytest.approx(1.0, rel=1e-15)


def test_temperature_offset():
    assert conv("degC", "K")(0.0) == pytest.approx(273.15, rel=1e-15)
    assert conv("degC", "K")(100.0) == pytest.approx(373.15, rel=1e-15)
    assert conv("K", "degC")(0.0) == pytest.approx(-273.15, rel=1e-15)
    assert conv("K", "degC")(conv("degC", "K")(21.5)) == pytest.approx(21.5, rel=1e-12)


def test_other_scales():
    assert conv("nmi", "m")(1.0) == 1852.0
    assert conv("h", "s")(1.0) == 3600.0 and conv("s", "min")(90.0) == 1.5
    assert conv("kN.m", "N.m")(2.0) == 2000.0 and conv("t", "kg")(1.5) == 1500.0


def test_the_fmus_own_definition_wins_over_the_table():
    # an FMU that calls a unit "deg" but defines it as gradians (pi/200 rad)
    grad = {"deg": UnitDefinition("deg", (0, 0, 0, 0, 0, 0, 0, 1), math.pi / 200.0, 0.0)}
    assert units.conversion("rad", {}, "deg", grad, "x")(math.pi) == pytest.approx(200.0, rel=1e-15)
    # and a unit unknown to the table, defined by the FMU, is usable
    mine = {"cm/s": UnitDefinition("cm/s", (0, 1, -1, 0, 0, 0, 0, 0), 0.01, 0.0)}
    assert units.conversion("cm/s", mine, "kn", {}, "x")(100.0) == pytest.approx(3600.0 / 1852.0, rel=1e-15)


@pytest.mark.parametrize("a,b", [("rad", "m"), ("m/s", "rad/s"), ("K", "s"), ("N", "N.m"), ("1", "rad")])
def test_different_quantities_are_refused_naming_both(a, b):
    with pytest.raises(units.UnitError, match="different quantities") as info:
        units.conversion(a, {}, b, {}, "connections[3]: x.y -> z.w")
    text = str(info.value)
    assert "connections[3]: x.y -> z.w" in text and repr(a) in text and repr(b) in text


def test_unknown_unit_is_refused():
    with pytest.raises(units.UnitError, match="'furlong' is not defined") as info:
        conv("furlong", "m")
    assert "'furlong' -> 'm'" in str(info.value)


@pytest.mark.parametrize("a,b", [(None, "deg"), ("rad", None)])
def test_missing_unit_is_refused(a, b):
    with pytest.raises(units.UnitError, match="assume_unit"):
        conv(a, b)


def test_an_undeclared_unit_needs_assume_unit_on_the_connection(fmus_dir, c_fmus, monkeypatch):
    """A third-party input without a unit (the C PID's course_meas_deg with its unit
    removed from the description as read): refused unless the connection says what it means."""
    import dataclasses

    from cosim.core import model_description
    from cosim.core.scenario import ScenarioError
    real_read = model_description.read

    def read_without_unit(path):
        fmu = real_read(path)
        if fmu.model_identifier == "PlainPidAutopilot":
            v = fmu.variables["course_meas_deg"]
            fmu.variables["course_meas_deg"] = dataclasses.replace(v, unit=None)
        return fmu
    monkeypatch.setattr(system.model_description, "read", read_without_unit)
    data = pid_ship(c_fmus)
    with pytest.raises(ScenarioError) as info:
        system.build(build_scenario(data), fmus_dir)
    text = str(info.value)
    assert "ship.heading [rad] -> pid.course_meas_deg" in text and "assume_unit" in text
    data["connections"][0]["assume_unit"] = "deg"
    link = system.build(build_scenario(data), fmus_dir).links[0]
    assert link.convert.factor == pytest.approx(180.0 / math.pi, rel=1e-15)
    data["connections"][0]["assume_unit"] = "rad"
    assert system.build(build_scenario(data), fmus_dir).links[0].convert.identity


def test_rad_to_deg_on_a_connection_into_the_c_pid(fmus_dir, c_fmus, tmp_path):
    data = pid_ship(c_fmus)
    s = system.build(build_scenario(data), fmus_dir)
    into_pid, into_ship = s.links
    assert into_pid.convert.factor == pytest.approx(180.0 / math.pi, rel=1e-15)
    assert into_ship.convert.factor == pytest.approx(math.pi / 180.0, rel=1e-15)
    c = read_columns(run(data, fmus_dir, tmp_path).result_csv)
    # the PID reads degrees: its input is the ship's heading (rad) times 180/pi
    assert c["pid.course_meas_deg"][0] == pytest.approx(30.0, rel=1e-12)  # the initial heading
    # its first order (t0): kp (40 - 30) = 10 deg, into the ship as 10 deg in rad
    assert c["pid.rudder_cmd_deg"][0] == pytest.approx(10.0, rel=1e-12)
    assert c["ship.rudder_order"][1] == pytest.approx(math.radians(10.0), rel=1e-12)
    # Jacobi: the input at row k is the heading of row k-1 (held over the step), in degrees
    for k in range(1, len(c["time"])):
        assert c["pid.course_meas_deg"][k] == pytest.approx(math.degrees(c["ship.heading"][k - 1]), rel=1e-13)
    assert c["ship.heading"][-1] > math.radians(31.0)  # it turned towards 40 deg


def test_a_unit_without_base_units_is_a_name_only():
    name_only = {"km": UnitDefinition("km", None), "deg": UnitDefinition("deg", None)}
    assert units.conversion("km", name_only, "m", {}, "x").factor == 1000.0  # from the table
    assert units.conversion("deg", name_only, "rad", {}, "x").factor == pytest.approx(0.017453292519943295)
    with pytest.raises(units.UnitError):
        units.conversion("deg", name_only, "1", {}, "x")


def test_units_of_a_start_value_on_an_input_still_work(fmus_dir, tmp_path):
    data = loop_dict(1.0)
    data["events"] = []
    data["components"]["autopilot"]["parameters"]["heading_setpoint"] = {"value": 10.0, "unit": "deg"}
    sim = simulation.Simulation(build_scenario(data), fmus=fmus_dir, out=tmp_path)
    sim.initialize()
    try:
        assert sim.get("autopilot.heading_setpoint") == pytest.approx(math.radians(10.0))
    finally:
        sim.close()
