"""Plan files for tests/chost/master.c from a scenario TOML: the FMUs (extracted), the
parameters and t0 events, the connections and the logged columns, in the scenario's
order. Only what the C master needs: Real links, Real/String settings, degrees
converted to radians as the Python master does (cosim/units.py)."""
from __future__ import annotations

import math
import tomllib
import zipfile
from pathlib import Path

import fmpy

UNITS = {None: 1.0, "rad": 1.0, "deg": math.pi / 180.0, "s": 1.0}


def extract(fmu: Path, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    for so in (folder / "binaries" / "linux64").glob("*.so"):
        so.chmod(0o755)
    return folder


def write_plan(scenario: Path, fmus: Path, work: Path, teardown: str = "reverse",
               stop_time: float | None = None, extra: list[str] = ()) -> tuple[Path, list[str]]:
    """Returns the plan file and the names of its columns ("ship.heading", ...)."""
    spec = tomllib.loads(scenario.read_text())
    names = list(spec.get("order") or spec["components"])
    index = {name: i for i, name in enumerate(names)}
    lines, variables = [], {}
    for name in names:
        fmu = Path(spec["components"][name]["fmu"].replace("{fmus}", str(fmus)))
        md = fmpy.read_model_description(str(fmu))
        variables[name] = {v.name: v for v in md.modelVariables}
        folder = extract(fmu, work / name)
        lines.append(f"fmu {folder} {md.coSimulation.modelIdentifier} {md.guid} {name}")

    def setting(dotted: str, value) -> str:
        component, variable = dotted.split(".", 1)
        v = variables[component][variable]
        if isinstance(value, dict):
            value = value["value"] * UNITS[value.get("unit")]
        if v.type == "String":
            return f"string {index[component]} {v.valueReference} {value}"
        return f"real {index[component]} {v.valueReference} {float(value)!r}"

    for name in names:
        for key, value in spec["components"][name].get("parameters", {}).items():
            lines.append(setting(f"{name}.{key}", value))
    steering = spec.get("steering")
    if steering:
        lines.append(setting(f"{steering['component']}.{steering['parameter']}", steering["step"]))
    for event in spec.get("events", []):
        if float(event["time"]) != 0.0:
            raise ValueError("the C master plays t0 events only")
        for dotted, value in event["set"].items():
            lines.append(setting(dotted, value))
    for link in spec["connections"]:
        (a, x), (b, y) = link["from"].split(".", 1), link["to"].split(".", 1)
        lines.append(f"link {index[a]} {variables[a][x].valueReference} "
                     f"{index[b]} {variables[b][y].valueReference}")
    columns = [dotted for dotted in spec["logging"]["variables"]  # the C master logs Reals
               if variables[dotted.split(".")[0]][dotted.split(".", 1)[1]].type == "Real"]
    for dotted in columns:
        component, variable = dotted.split(".", 1)
        lines.append(f"log {index[component]} {variables[component][variable].valueReference}")
    stop = float(stop_time if stop_time is not None else spec["stop_time"])
    step = float(spec["step"])
    lines.append(f"run {stop!r} {step!r} {round(stop / step)}")
    lines.append(f"teardown {teardown}")
    lines += list(extra)
    plan = work / "plan.txt"
    plan.write_text("\n".join(lines) + "\n")
    return plan, columns


def read_rows(stdout: str) -> list[list[float]]:
    return [[float(x) for x in line.split(",")] for line in stdout.splitlines() if line]
