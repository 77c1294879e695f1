"""Helpers of the interop and engine tests: stepping an ecos simulation, the OSP cases, and
libcosim's schema check."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from cosim.core import scenario as scenario_mod
from cosim.interop import osp

from . import REPO

NS = {"s": osp.SYSTEM_NS, "m": osp.MODEL_NS}
STOP = 200.0


def step_ecos(sim, names, stop, h, parameter_set):
    """Initialize an ecospy simulation, step it to ``stop``, return the signals
    ('component.variable') at t0 and after every step, then free it."""
    rows = []
    try:
        sim.init(parameter_set=parameter_set)
        for k in range(round(stop / h) + 1):
            rows.append([sim.get_real(n.replace(".", "::")) for n in names])
            if k < round(stop / h):
                sim.step()
    finally:
        sim.terminate()
        sim.free()
    return np.array(rows)


def course_change(stop=STOP, **changes):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, **changes)
    return scenario_mod.from_dict(data, "course_change (test)", sc.source)


def with_current(stop=STOP):
    """course_change with a 1 m/s current: the current velocity (a LinearVelocity group
    connection in the OSP form) then moves the ship."""
    sc = course_change(stop)
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["components"]["disturbances"]["parameters"] = {"current_speed": 1.0, "current_direction": 1.0}
    return scenario_mod.from_dict(data, "course_change with current", sc.source)


def c_ship_case(stop=STOP, visibility="communication_point"):
    """The swap case with the C ship in degrees (unit conversions on five connections)
    and a 0.5 s autopilot (multi-rate; libcosim's output visibility by default)."""
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data.update(stop_time=stop, output_visibility=visibility, metrics={})
    data["components"]["autopilot"]["step"] = 0.5
    data["steering"]["step"] = 0.0
    data["logging"] = {"variables": ["ship.psi_deg", "ship.delta_deg", "autopilot.rudder_order"]}
    return scenario_mod.from_dict(data, "swap C ship 0.5 s", sc.source)


def model_variables(fmu: Path) -> dict:
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    return {v.get("name"): (v.get("causality"), next(iter(v)).get("unit")) for v in root.iter("ScalarVariable")}


def assert_libcosim_schema_accepts(structure: Path):
    """Validate against the OspSystemStructure XSD that libcosim itself validates with
    (0.1.1, embedded in libcosimc; strict OSP-IS 0.1 plus EndTime)."""
    pytest.importorskip("libcosimpy")
    etree = pytest.importorskip("lxml.etree")
    import libcosimpy
    binary = (Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so").read_bytes()
    found = re.search(rb"<\?xml[^>]*\?>\s*(?:<!--.*?-->\s*)?<xs:schema[^>]*OSPSystemStructure.*?</xs:schema>",
                      binary, re.S)
    assert found, "no OspSystemStructure schema found in libcosimc"
    schema = etree.XMLSchema(etree.fromstring(found.group(0)))
    assert schema.validate(etree.parse(str(structure))), schema.error_log
