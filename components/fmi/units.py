"""Unit definitions written into every modelDescription (FMI 2.0 UnitDefinitions).

Each unit: SI base-unit exponents, the factor to the base unit, and optional display
units (display value = factor * value + offset, FMI 2.0 section 2.2.2).
"""
import math

DEG_PER_RAD = 180.0 / math.pi
KNOTS_PER_MS = 3600.0 / 1852.0

# name -> (base unit exponents, factor to base, {display unit: factor})
UNITS = {
    "1": ({}, 1.0, {}),
    "rad": ({"rad": 1}, 1.0, {"deg": DEG_PER_RAD}),
    "rad/s": ({"rad": 1, "s": -1}, 1.0, {"deg/s": DEG_PER_RAD}),
    "rad2.s": ({"rad": 2, "s": 1}, 1.0, {"deg2.s": DEG_PER_RAD ** 2}),
    "deg2": ({"rad": 2}, 1.0 / DEG_PER_RAD ** 2, {}),
    "s": ({"s": 1}, 1.0, {}),
    "s2": ({"s": 2}, 1.0, {}),
    "1/s": ({"s": -1}, 1.0, {}),
    "1/s2": ({"s": -2}, 1.0, {}),
    "kg/m2": ({"kg": 1, "m": -2}, 1.0, {}),
    "1/deg": ({"rad": -1}, DEG_PER_RAD, {}),
    "s/deg": ({"s": 1, "rad": -1}, DEG_PER_RAD, {}),
    "m": ({"m": 1}, 1.0, {}),
    "m2": ({"m": 2}, 1.0, {}),
    "m/s": ({"m": 1, "s": -1}, 1.0, {"kn": KNOTS_PER_MS}),
    "t": ({"kg": 1}, 1000.0, {}),
    "kg/m3": ({"kg": 1, "m": -3}, 1.0, {}),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0, {}),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0, {}),
    "m2.s": ({"m": 2, "s": 1}, 1.0, {}),
    "m2/s": ({"m": 2, "s": -1}, 1.0, {}),
    "rad/s2": ({"rad": 1, "s": -2}, 1.0, {"deg/s2": DEG_PER_RAD}),
    "1/m": ({"m": -1}, 1.0, {}),
    "kg": ({"kg": 1}, 1.0, {}),
    "N.m.s": ({"kg": 1, "m": 2, "s": -1}, 1.0, {}),
}

# the display unit preferred for each unit, if any
DEFAULT_DISPLAY = {"rad": "deg", "rad/s": "deg/s", "rad2.s": "deg2.s", "rad/s2": "deg/s2"}
