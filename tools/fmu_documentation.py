"""documentation/index.html of each FMU: what it models, every variable with its unit,
and the equations with the paper's references (the model modules' own docstrings)."""
from __future__ import annotations

import html
import importlib
from pathlib import Path

from components.fmi import fault
from components.fmi.variables import normalise

# per FMU: the model class and the modules whose docstrings hold its equations
MODULES = {
    "ShipPlant": ("components.models.ship", "ShipPlant",
                  ["components.models.ship_dynamics", "components.models.steering_gear",
                   "components.models.clarke", "components.models.ship"]),
    "Disturbances": ("components.models.disturbances", "Disturbances",
                     ["components.models.disturbances", "components.models.wind",
                      "components.models.waves", "components.models.wave_filter",
                      "components.models.noise", "components.models.current"]),
    "NfadAutopilot": ("components.models.autopilot", "NfadAutopilot",
                      ["components.models.autopilot", "components.models.fuzzy_gains",
                       "components.models.fuzzy_tables", "components.models.pid_design"]),
    "ShipManeuvering": ("components.models.maneuvering", "ShipManeuvering",
                        ["components.models.maneuvering", "components.models.maneuvering_coefficients",
                         "components.models.steering_gear", "components.models.clarke"]),
}

STYLE = ("body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
         "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2em .5em;"
         "vertical-align:top}th{background:#eee}pre{background:#f6f6f6;padding:1em;"
         "white-space:pre-wrap}")


def render(fmu_name: str, description: str) -> str:
    module_name, class_name, docs = MODULES[fmu_name]
    model = getattr(importlib.import_module(module_name), class_name)
    specs = normalise(fault.table(model), class_name)
    e = html.escape
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(fmu_name)}</title>"
             f"<style>{STYLE}</style></head><body>",
             f"<h1>{e(fmu_name)}.fmu</h1><p>{e(description)}</p>",
             "<p>FMI 2.0 co-simulation, built with pythonfmu 0.7.0 and the project's status shim. "
             "SI units; angles in rad (display unit deg). The FMU runs in the host's Python: "
             "install <code>resources/requirements.txt</code> there.</p>"]
    for kind, title in (("parameter", "Parameters"), ("calculated", "Calculated parameters"),
                        ("input", "Inputs"), ("output", "Outputs")):
        group = [s for s in specs if s.kind == kind]
        if not group:
            continue
        parts.append(f"<h2>{title}</h2><table><tr><th>name</th><th>type</th><th>unit</th>"
                     "<th>start</th><th>variability</th><th>description</th></tr>")
        for s in group:
            start = "" if kind == "calculated" else s.start
            choices = f" (one of: {', '.join(s.choices)})" if s.choices else ""
            parts.append(f"<tr><td><code>{e(s.name)}</code></td><td>{s.type}</td><td>{e(s.unit or '')}</td>"
                         f"<td>{e(repr(start) if isinstance(start, str) else str(start))}</td>"
                         f"<td>{s.fmi_variability}</td><td>{e(s.description + choices)}</td></tr>")
        parts.append("</table>")
    parts.append("<h2>Equations and the paper's references</h2>")
    for name in docs:
        doc = importlib.import_module(name).__doc__ or ""
        parts.append(f"<h3><code>{e(name)}</code></h3><pre>{e(doc.strip())}</pre>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write(fmu_name: str, description: str, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "index.html"
    path.write_text(render(fmu_name, description))
    return path
