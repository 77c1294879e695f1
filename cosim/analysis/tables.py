"""A study's Markdown table: cases as columns, metrics as rows, reference values beside."""
from __future__ import annotations

import math


def _fmt(value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.4g}"
    return str(value)



def markdown_table(rows: list, keys: list, references: dict) -> str:
    """Cases as columns, metrics as rows; reference values (e.g. the paper's) beside."""
    cases = [r["case"] for r in rows]
    header = "| metric | " + " | ".join(cases) + (" | reference |" if references else " |")
    lines = [header, "|" + "---|" * (len(cases) + 1 + (1 if references else 0))]
    for key in keys:
        if key == "case":
            continue
        cells = [_fmt(r.get(key, float("nan"))) for r in rows]
        line = f"| {key} | " + " | ".join(cells) + " |"
        if references:
            ref = [f"{c}: {_fmt(references[c][key])}" for c in cases if key in references.get(c, {})]
            line += f" {'; '.join(ref) or '-'} |"
        lines.append(line)
    return "\n".join(lines)
