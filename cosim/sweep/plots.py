"""Summary plots of a sweep: a metric against one axis, one line per value of another
axis, one panel per combination of the remaining axes; Monte Carlo (seed) axes are
averaged (mean line, min-max band, each seed as a dot). Only cases with status "ok"."""
from __future__ import annotations

import math
from itertools import product
from pathlib import Path
from typing import Optional

from ..analysis.plots import metric_label, plain
from ..core.scenario import slug

MAX_PANELS = 12


def _number(v) -> Optional[float]:
    if isinstance(v, bool) or v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def default_specs(sweep, rows: list) -> list:
    """(metric, x, lines): the headline metrics against the non-seed axis with the most
    values, one line per value of the next one."""
    from .spec import DEFAULT_PLOT_METRICS
    present = {k for r in rows if r.get("status") == "ok" for k, v in r.items() if _number(v) is not None}
    metrics = [m for m in DEFAULT_PLOT_METRICS if m in present]
    if not metrics:
        from ..core.metric_kinds import HEADLINE
        metrics = [k for keys in HEADLINE.values() for k in keys if k in present][:3]
    plain = sorted((a for a in sweep.axes if not a.is_seed and len(a.values) > 1),
                   key=lambda a: -len(a.values))
    if plain:
        x = plain[0].name
        lines = plain[1].name if len(plain) > 1 else None
    else:
        x, lines = sweep.axes[0].name, None
    return [(m, x, lines) for m in metrics]


def _unit(axis) -> str:
    """The axis' unit; the steering_step axis is in s (the scenario's [steering] step)."""
    return axis.unit or ("s" if axis.name == "steering_step" else "")


def axis_label(axis) -> str:
    """A sweep axis in words with its unit: 'disturbances.sea_state' -> 'sea state'."""
    return plain(axis.name) + (f" [{_unit(axis)}]" if _unit(axis) else "")


def _value(axis, value) -> str:
    """'sea state = 3', 'steering step = 6 s': a line's or a panel's axis value in words."""
    shown = f"{value:g}" if isinstance(value, float) else str(value)
    unit = _unit(axis)
    return f"{plain(axis.name)} = {shown}" + (f" {unit}" if unit else "")


def plot_all(sweep, rows: list, out: Path) -> list:
    specs = [(p.metric, p.x, p.lines) for p in sweep.spec.plots] if sweep.spec.plots else default_specs(sweep, rows)
    written = []
    for metric, x, lines in specs:
        path = plot_metric(sweep, rows, metric, x, lines, out)
        if path is not None:
            written.append(path)
    return written


def plot_metric(sweep, rows: list, metric: str, x: str, lines: Optional[str], out: Path) -> Optional[Path]:
    """``metric`` against axis ``x``; one line per value of ``lines``; a panel per
    combination of the other non-seed axes; seed axes (other than x) averaged."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") == "ok" and _number(r.get(metric)) is not None]
    if not ok:
        return None
    axes = {a.name: a for a in sweep.axes}
    xa = axes[x]
    seeds = [a.name for a in sweep.axes if a.is_seed and a.name not in (x, lines)]
    others = [a.name for a in sweep.axes if a.name not in (x, lines) and a.name not in seeds]
    if lines is None and others:
        lines, others = others[0], others[1:]
    panels = list(product(*(axes[o].shown for o in others))) or [()]
    if len(panels) > MAX_PANELS:  # too many: fold the rest into the line labels
        panels, folded = [()], others
        others = []
    else:
        folded = []
    line_values = axes[lines].shown if lines else [None]
    numeric_x = xa.numeric
    positions = {v: (float(v) if numeric_x else i) for i, v in enumerate(xa.shown)}
    ncols = min(3, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.8 * nrows), squeeze=False, sharey=True)
    for k, panel in enumerate(panels):
        ax = grid[k // ncols][k % ncols]
        fixed = dict(zip(others, panel))
        in_panel = [r for r in ok if all(r.get(o) == v for o, v in fixed.items())]
        groups: dict = {}
        for r in in_panel:
            key = (r.get(lines) if lines else None,) + tuple(r.get(f) for f in folded)
            groups.setdefault(key, []).append(r)
        order = sorted(groups, key=lambda g: (line_values.index(g[0]) if g[0] in line_values else 0, str(g[1:])))
        for key in order:
            members = groups[key]
            by_x: dict = {}
            for r in members:
                if r.get(x) in positions:
                    by_x.setdefault(positions[r.get(x)], []).append(_number(r[metric]))
            xs = sorted(by_x)
            if not xs:
                continue
            mean = [sum(by_x[p]) / len(by_x[p]) for p in xs]
            label = ", ".join(([_value(axes[lines], key[0])] if lines else []) +
                              [_value(axes[f], v) for f, v in zip(folded, key[1:])]) or metric_label(metric)
            line, = ax.plot(xs, mean, marker="o", lw=1.4, label=label)
            if seeds and any(len(by_x[p]) > 1 for p in xs):
                ax.fill_between(xs, [min(by_x[p]) for p in xs], [max(by_x[p]) for p in xs],
                                color=line.get_color(), alpha=0.15, lw=0)
                for p in xs:
                    ax.plot([p] * len(by_x[p]), by_x[p], ".", ms=3, color=line.get_color(), alpha=0.5)
        if not numeric_x:
            ax.set_xticks(list(positions.values()), [str(v) for v in positions])
        ax.set_xlabel(axis_label(xa))
        if k % ncols == 0:
            ax.set_ylabel(metric_label(metric))
        ax.grid(True, alpha=0.3)
        if fixed:
            ax.set_title(", ".join(_value(axes[o], v) for o, v in fixed.items()), fontsize=8)
        if k == 0:
            ax.legend(fontsize=7, loc="best")
    for k in range(len(panels), nrows * ncols):
        grid[k // ncols][k % ncols].set_visible(False)
    note = (f"\nmean over {', '.join(plain(s) for s in seeds)} (band: min-max, dots: each)" if seeds else "")
    fig.suptitle(f"{sweep.name}: {metric_label(metric)} against {plain(x)}{note}", fontsize=9)
    fig.tight_layout()
    path = Path(out) / f"{sweep.name}_{slug(metric)}_vs_{slug(x)}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
