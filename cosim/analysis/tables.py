"""A study's Markdown table: cases as columns, metrics as rows (in words, with their unit;
the CSV beside it keeps the keys), reference values beside."""
from __future__ import annotations

import math

from .plots import metric_label


def _fmt(value, key: str = "") -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "never" if key.startswith("settling_time") else "-"
        return f"{value:.4g}"
    return str(value)


def markdown_table(rows: list, keys: list, references: dict) -> str:
    """Cases as columns, metrics as rows (wall time last); reference values (e.g. the
    paper's) beside. A settling time that is nan reads "never" (outside the band at the end)."""
    cases = [r["case"] for r in rows]
    header = "| metric | " + " | ".join(cases) + (" | reference |" if references else " |")
    lines = [header, "|" + "---|" * (len(cases) + 1 + (1 if references else 0))]
    for key in [k for k in keys if k not in ("case", "wall_time_s")] + [k for k in keys if k == "wall_time_s"]:
        cells = [_fmt(r.get(key, float("nan")), key) for r in rows]
        line = f"| {metric_label(key)} | " + " | ".join(cells) + " |"
        if references:
            ref = [f"{c}: {_fmt(references[c][key], key)}" for c in cases if key in references.get(c, {})]
            line += f" {'; '.join(ref) or '-'} |"
        lines.append(line)
    return "\n".join(lines)
