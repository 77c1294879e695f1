"""Studies: a scenario's ``[[variants]]``, the same scenario with changes, one run each, one
table (CSV and Markdown), a tube comparison with a reference variant, and plots."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Optional

from .analysis import metrics
from .analysis.evaluate import evaluate_run, headline
from .analysis.plots import against_plot, deviation_plot, overlay_plots, run_plots
from .analysis.tables import markdown_table
from .core.metric_kinds import HEADLINE
from .core.recorder import read_csv
from .core.scenario import Scenario
from .core.simulation import Simulation
from .errors import ScenarioError, SimulationError


class StudyReport(list):
    """The lines a study prints; ``compare_failed`` is True when a ``[compare]`` signal of
    a variant left the tube (``nfad run`` exits 1 then, as ``nfad compare`` does)."""
    compare_failed: bool = False


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: which variant was running (``label``, its ``sim`` with the
    partial CSV) and which had finished (``done``, their folders complete)."""

    def __init__(self, label: str, sim: Simulation, done: list):
        super().__init__(label)
        self.label, self.sim, self.done = label, sim, done


def _without(problem: str, source) -> str:
    """A problem's text without the file in front (it is put back by ScenarioError)."""
    return problem[len(source) + 2:] if source and problem.startswith(f"{source}: ") else problem


def run_study(scenario: Scenario, fmus, out: Path, progress=None, plots: bool = True) -> StudyReport:
    """Run every variant of the scenario; write a table (CSV and Markdown) and plots."""
    _check_figures(scenario)
    variant_cases = [scenario.with_variant(v) for v in scenario.variants]  # every variant checked before any runs
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, runs, lines, cases, results_of = [], [], StudyReport(), [], []
    for variant, case in zip(scenario.variants, variant_cases):
        sim = Simulation(case, fmus=fmus, out=out / case.name)
        try:
            sim.run(progress=progress(variant.label, case.ticks) if progress else None)
        except KeyboardInterrupt:
            raise StudyInterrupted(variant.label, sim, [v.label for v, _ in runs]) from None
        except ScenarioError as error:  # an FMU refused a value: name the variant that set it
            source = error.source or (str(scenario.source) if scenario.source else None)
            raise ScenarioError([f"variant {variant.label!r}: {_without(p, source)}" for p in error.problems],
                                source) from None
        except SimulationError as error:
            raise SimulationError(f"variant {variant.label!r}: {error}") from None
        columns = read_csv(sim.result_csv)
        results, _ = evaluate_run(case, columns, sim.out)
        row = {"case": variant.label, "wall_time_s": round(sim.metadata["wall_time_s"], 2)}
        row.update((key, value) for _, key, value in headline(results))
        rows.append(row)
        runs.append((variant, columns))
        cases.append((case, variant.label, columns))
        results_of.append(results)
    if scenario.compare is not None:
        lines += _compare_variants(scenario, runs, rows)
        lines.compare_failed = any(v is False for r in rows for k, v in r.items() if k.endswith("_in_tube"))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    table_csv = out / f"{scenario.name}.table.csv"
    with table_csv.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    table_md = out / f"{scenario.name}.table.md"
    table_md.write_text(markdown_table(rows, keys, scenario.references) + "\n")
    lines.append(f"table: {table_csv}")
    lines.append(table_md.read_text())
    if plots:
        lines += [f"plot: {p}" for p in _study_figures(scenario, cases, rows, out, results_of)]
    return lines


def _compare_variants(scenario: Scenario, runs: list, rows: list) -> list[str]:
    """Tube comparison of each variant's signals with the reference variant's."""
    spec = scenario.compare
    reference = dict((v.label, c) for v, c in runs)[spec.reference]
    lines = [f"tube comparison with '{spec.reference}' (abs_tol {spec.abs_tol:g} in each signal's unit, rel_tol "
             f"{spec.rel_tol:g}, time_tol {spec.time_tol:g}):"]
    for (variant, columns), row in zip(runs, rows):
        if variant.label == spec.reference:
            continue
        for signal in spec.signals:
            unit = reference.units.get(signal)  # the other case's column in the reference's unit
            theirs = columns.in_unit(signal, unit, assume=unit) if unit else columns[signal]
            result = metrics.tube_compare(reference["time"], reference[signal], columns["time"],
                                          theirs, spec.abs_tol, spec.rel_tol, spec.time_tol)
            row[f"{signal}_max_deviation"] = result["max_deviation"]
            row[f"{signal}_in_tube"] = bool(result["passed"])
            lines.append(f"  {variant.label}: {signal}: {'inside' if result['passed'] else 'OUTSIDE'} the "
                         f"tube, max deviation {result['max_deviation']:.3g}" + (f" {unit}" if unit else "")
                         + (f"; {int(result['n_nonfinite'])} point(s) NaN/inf where the reference is finite"
                            if result["n_nonfinite"] else ""))
    return lines


def _study_figures(scenario: Scenario, cases: list, rows: list, out: Path, results: Optional[list] = None) -> list[Path]:
    """The study's figures (overlays, deviation from the reference, metrics against a
    parameter) and each case's own, titled with the case's label, not the study's."""
    written = list(overlay_plots(scenario, cases, out))
    written += [p for p in (deviation_plot(scenario, cases, out),
                            against_plot(scenario, scenario.variants, rows, out)) if p is not None]
    for (case, label, columns), r in zip(cases, results or [None] * len(cases)):
        written += run_plots(case, columns, out / case.name, title=f"{scenario.name}: {label}", results=r)
    return written


def _check_figures(scenario: Scenario) -> None:
    """``[plots.against]`` names a parameter every variant sets and headline metrics of the
    scenario's metric kinds: checked before anything runs."""
    against = scenario.plots.against
    if against is None:
        return
    problems = []
    unset = [v.label for v in scenario.variants if against.parameter not in v.parameters]
    if unset:
        problems.append(f"plots.against.parameter: {against.parameter!r} is not set by the variant(s) "
                        f"{', '.join(repr(u) for u in unset)} (set it in each variant's parameters)")
    known = [k for kind in scenario.metrics for k in HEADLINE.get(kind, [])] + ["wall_time_s"]
    for key in against.metrics:
        if key not in known:
            problems.append(f"plots.against.metrics: {key!r} is not a metric of this study "
                            f"(known: {', '.join(known)})")
    if problems:
        raise ScenarioError(problems, scenario.source)
