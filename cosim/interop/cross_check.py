"""The FMI cross-check layout: our FMUs as an exporting tool submits them to
https://github.com/modelica/fmi-cross-check (FMI-CROSS-CHECK-RULES.md, version 4.1).

    nfad export-cross-check --out xc --fmus fmus
    python -m fmpy.cross_check.validate_vendor_repo xc     # 0 problems

writes, per FMU, ``fmus/2.0/cs/linux64/<tool>/<tool version>/<Model>/`` (tool and version
from the FMU's generationTool, e.g. PythonFMU 0.7.0) with

- ``<Model>.fmu``: the FMU, unchanged;
- ``<Model>_in.csv``: input signals for every input (piecewise linear, breakpoints on
  whole seconds, so that any importer that samples them at its communication points
  and interpolates linearly, as the rules ask, feeds the same values);
- ``<Model>_ref.csv``: the reference, computed by running the FMU alone in fmpy with those
  inputs (this master couples FMUs and has no CSV input signals), at most 10 outputs,
  every other communication point (0.2 s: 501 rows; fmpy's report flags more than 1000);
- ``<Model>_ref.opt``: StartTime, StopTime, StepSize, RelTol (and OutputIntervalLength);
- ``README.md``: what the FMU is, the inputs, how the reference was computed, what a
  Python-based FMU needs on the importing side.

StepSize is the FMUs' DefaultExperiment step (0.1 s) and StopTime / StepSize = 1000:
fmpy's own cross-check runner passes only ``step_size`` (not fmpy's communication step
``output_interval``), so fmpy communicates at the DefaultExperiment step and doubles it
above 1000 steps; with these options it reproduces the reference exactly.
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

FMI_VERSION, FMI_TYPE, PLATFORM = "2.0", "cs", "linux64"
START, STOP, STEP, REL_TOL = 0.0, 100.0, 0.1, 1e-4
REF_EVERY = 2  # reference rows every 2 steps (0.2 s): 501 rows, under the 1000 a cross-check report flags
RAD_PER_DEG = math.pi / 180.0


def _ramps(points):
    """A piecewise linear signal through (time, value) points (held beyond them)."""
    times, values = zip(*points)

    def signal(t):
        import numpy as np
        return np.interp(t, times, values)
    return signal


@dataclass
class Case:
    """What one FMU gets: input signals (name -> function of time) and reference outputs."""
    model: str
    inputs: dict[str, Callable] = field(default_factory=dict)
    outputs: list[str] = field(default_factory=list)
    about: str = ""
    inputs_about: str = ""


def _heading_turn(t):  # a 50 deg course change in 80 s, smooth at both ends (rad)
    import numpy as np
    s = np.clip(np.asarray(t, dtype=float) / 80.0, 0.0, 1.0)
    return 50.0 * RAD_PER_DEG * (1.0 - np.cos(math.pi * s)) / 2.0


def _heading_turn_rate(t):
    import numpy as np
    t = np.asarray(t, dtype=float)
    rate = 50.0 * RAD_PER_DEG * math.pi / 160.0 * np.sin(math.pi * np.clip(t / 80.0, 0.0, 1.0))
    return np.where((t > 0.0) & (t < 80.0), rate, 0.0)


CASES = {
    "ShipPlant": Case(
        "ShipPlant",
        inputs={
            # open-loop +-10 deg rudder reversals (rate 5 deg/s), starting at 5 s
            "rudder_order": _ramps([(0, 0.0), (5, 0.0), (7, 10 * RAD_PER_DEG), (35, 10 * RAD_PER_DEG), (39, -10 * RAD_PER_DEG),
                                    (65, -10 * RAD_PER_DEG), (69, 10 * RAD_PER_DEG), (100, 10 * RAD_PER_DEG)]),
            "disturbance_rudder": _ramps([(0, -0.95 * RAD_PER_DEG), (100, -0.95 * RAD_PER_DEG)]),  # mean wind (chapter 5)
            "heading_disturbance": _ramps([(0, 0.0), (100, 0.0)]),
            "current_velocity_north": _ramps([(0, 0.0), (20, 0.0), (30, 0.5), (100, 0.5)]),
            "current_velocity_east": _ramps([(0, 0.0), (100, 0.0)]),
        },
        outputs=["heading", "heading_measured", "yaw_rate", "rudder_angle", "rudder_rate",
                 "position_north", "position_east", "sway_velocity"],  # all its outputs
        about="Nomoto ship (Yupeng, full load) with steering gear and planar kinematics",
        inputs_about="rudder order: 0, then +10 deg from 5-7 s, -10 deg from 35-39 s, +10 deg from 65-69 s "
                     "(ramps at the steering gear's 5 deg/s); mean-wind equivalent rudder -0.95 deg; "
                     "a current of 0.5 m/s northwards from 20-30 s on; no heading disturbance"),
    "Disturbances": Case(
        "Disturbances",
        inputs={"heading": lambda t: _heading_turn(t)},
        outputs=["disturbance_rudder", "heading_disturbance", "wind_rudder", "relative_wind_speed",
                 "relative_wind_angle", "wind_yaw_moment", "current_velocity_north", "current_velocity_east"],
        about="wind (mean equivalent rudder + gusts), wave filter (eq. 55) and current of the course-keeping "
              "paper's chapter 5; seeded noise (seed 23341)",
        inputs_about="ship heading: a 50 deg course change 0-80 s, (1 - cos(pi t / 80)) / 2, then held "
                     "(tabulated every second)"),
    "NfadAutopilot": Case(
        "NfadAutopilot",
        inputs={"heading_setpoint": _ramps([(0, 50 * RAD_PER_DEG), (100, 50 * RAD_PER_DEG)]),
                "heading_measured": lambda t: _heading_turn(t),
                "yaw_rate": lambda t: _heading_turn_rate(t)},
        outputs=["rudder_order", "heading_error", "pid_output", "kp_effective", "ki_effective", "kd_effective",
                 "energy_J", "rudder_order_integral_sq", "rudder_travel", "steering_operations"],
        about="NFAD fuzzy-PID autopilot (mode nfad), steering every 8 s",
        inputs_about="heading setpoint 50 deg; measured heading: a 50 deg course change 0-80 s, "
                     "(1 - cos(pi t / 80)) / 2, then held; yaw rate: its derivative (tabulated every second)"),
}


def _tool(md) -> tuple[str, str]:
    text = (md.generationTool or "unknown").strip()
    name, _, version = text.rpartition(" ")
    if not name:
        name, version = text, "unknown"
    return _folder_name(name, "generationTool"), _folder_name(version, "generationTool")


def _folder_name(text: str, what: str) -> str:
    """``text`` as one safe path part (letters, digits, '.', '_', '-'; never '.' or '..')."""
    clean = "".join(c if c.isalnum() or c in "._-" else "_" for c in text) or "unknown"
    if clean.strip(".") == "":
        raise ValueError(f"{what} {text!r} cannot name a folder")
    return clean


def _input_table(case: Case):
    import numpy as np
    t = np.arange(round((STOP - START)) + 1, dtype=float) + START  # every second
    names = list(case.inputs)
    table = np.zeros(len(t), dtype=[("time", "f8")] + [(n, "f8") for n in names])
    table["time"] = t
    for n in names:
        table[n] = case.inputs[n](t)
    return table


def write_csv(path: Path, table) -> None:
    """The rules' CSV: quoted names, C float literals, comma separated, no comments."""
    names = table.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    for row in table:
        lines.append(",".join(repr(float(row[n])) for n in names))
    path.write_text("\n".join(lines) + "\n")


def simulate(fmu: Path, input_table, outputs: list[str]):
    """Run one FMU alone in fmpy as the reference is computed: communication step STEP."""
    import fmpy
    return fmpy.simulate_fmu(str(fmu), start_time=START, stop_time=STOP, step_size=STEP, output_interval=STEP,
                             input=input_table, output=outputs, validate=False)


def _readme(case: Case, md, tool: str, version: str) -> str:
    import fmpy
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    return f"""## {md.modelName} FMU

### Model Info
|Model Name|{md.modelName}|
|-|-|
|Description|{case.about}|
|FMI Version|{md.fmiVersion}|
|FMI Type|Co-Simulation|
|Platform|{PLATFORM}|
|Generation Tool|{md.generationTool}|
|GUID|{md.guid}|
|License|{md.license or "see the project"}|

### Inputs (`{md.modelName}_in.csv`)
{", ".join(f"`{n}`" for n in inputs) or "none"}: {case.inputs_about}. Linear interpolation between the rows.

### Reference (`{md.modelName}_ref.csv`)
Computed by running the FMU alone in FMPy {fmpy.__version__} (`simulate_fmu` with `step_size` and
`output_interval` = {STEP} s, which is FMPy's co-simulation communication step; inputs from
`{md.modelName}_in.csv`), from {START} s to {STOP} s, default parameters; written every
{REF_EVERY * STEP:g} s (OutputIntervalLength). The FMU's internal
integration does not depend on the communication step (fixed internal grid of at most 0.05 s),
inputs are sampled at the communication points.

### Requirements of the importing side
This FMU is generated by {tool} {version}: its binary runs an embedded Python interpreter. The
importing process needs a CPython 3.11 with the packages listed in the FMU's
`resources/requirements.txt` (numpy, scipy, networkx, scikit-fuzzy 0.5.0 as needed); from a
C host (no Python in the process) set `NFAD_FMU_LIBPYTHON`, `PYTHONHOME` and `PYTHONPATH` as
described in the project's docs/fmus.md. This deviates from rule 9.1.3 (no additional requirements).

### Contact
The nfad-course-keeping project (issue tracker of its repository).
"""


def export(fmus_folder, out, models: Optional[list[str]] = None, tool: Optional[str] = None,
           tool_version: Optional[str] = None) -> list[Path]:
    """Write the cross-check folders for ``models`` (default all three) under ``out``;
    return the model folders written."""
    import fmpy
    fmus_folder, out = Path(fmus_folder), Path(out)
    written = []
    for model in models or list(CASES):
        if model not in CASES:
            raise ValueError(f"no cross-check case for {model!r} (known: {', '.join(CASES)})")
        case = CASES[model]
        fmu = fmus_folder / f"{model}.fmu"
        if not fmu.is_file():
            raise FileNotFoundError(f"{fmu}: no such FMU (build them with build_fmus.py)")
        md = fmpy.read_model_description(str(fmu))
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        if sorted(inputs) != sorted(case.inputs):
            raise ValueError(f"{fmu}: inputs {sorted(inputs)} differ from the cross-check case's "
                             f"{sorted(case.inputs)}")
        missing = [n for n in case.outputs if n not in {v.name for v in md.modelVariables
                                                         if v.causality == "output"}]
        if missing:
            raise ValueError(f"{fmu}: no output {', '.join(missing)} for the reference")
        name, version = _tool(md)
        tool_id = _folder_name(tool, "--tool") if tool is not None else name
        tool_v = _folder_name(tool_version, "--tool-version") if tool_version is not None else version
        folder = out / "fmus" / FMI_VERSION / FMI_TYPE / PLATFORM / tool_id / tool_v / model
        if not folder.resolve().is_relative_to(out.resolve()):
            raise ValueError(f"{folder}: outside --out {out}")
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        shutil.copyfile(fmu, folder / f"{model}.fmu")
        table = _input_table(case) if inputs else None
        if table is not None:
            write_csv(folder / f"{model}_in.csv", table)
        result = simulate(folder / f"{model}.fmu", table, case.outputs)
        write_csv(folder / f"{model}_ref.csv", result[::REF_EVERY])
        (folder / f"{model}_ref.opt").write_text(
            f"StartTime, {START!r}\nStopTime, {STOP!r}\nStepSize, {STEP!r}\nRelTol, {REL_TOL!r}\n"
            f"OutputIntervalLength, {REF_EVERY * STEP!r}\n")
        (folder / "README.md").write_text(_readme(case, md, tool_id, tool_v))
        written.append(folder)
    return written


def validate(out) -> tuple[int, list[str]]:
    """fmpy's validator of a vendor repository: (number of FMUs validated, problems)."""
    from fmpy.cross_check.validate_vendor_repo import validate_repo
    fmu_count, _, problems = validate_repo(str(Path(out).resolve()))
    return fmu_count, problems
