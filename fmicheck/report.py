"""The report of ``fmicheck.check``: one row per check (verdict, strength, evidence, the
section of the standard), as a terminal table, JSON and an HTML page.

verdict: "pass", "fail" or "n/a" (the FMU does not declare the capability, or has
nothing the check needs). strength says how much a "fail" weighs:

* REQUIRED: the standard requires it; only these failures make the check fail (exit 1),
  unless the report is ``strict``;
* UNDEFINED: what the FMU did is not defined by the standard (see ``rules``);
* BEHAVIOUR: not a rule of the standard, but what a master expects of a co-simulation FMU
  (step independence, determinism, finite outputs); a ``strict`` report counts these
  failures as it counts the required ones (exit 1);
* RECOMMENDED: the modelDescription leaves out something a user needs (units, a
  DefaultExperiment).
"""
from __future__ import annotations

import html
import json
from dataclasses import asdict, dataclass, field

from .rules import REQUIRED, UNDEFINED

BEHAVIOUR = "expected behaviour, not a rule of the standard"
RECOMMENDED = "recommended, not required by the standard"
STRENGTHS = (REQUIRED, UNDEFINED, BEHAVIOUR, RECOMMENDED)


def row(check, verdict, strength, evidence, section, family="behaviour") -> dict:
    assert verdict in ("pass", "fail", "n/a"), verdict
    assert strength in STRENGTHS, strength
    return dict(check=check, family=family, verdict=verdict, strength=strength, evidence=evidence,
                section=section, seconds=None, details=[])


@dataclass
class FmuReport:
    fmu: str
    quick: bool = False
    rows: list = field(default_factory=list)
    load_error: str | None = None
    seconds: float = 0.0
    strict: bool = False  # behaviour failures count for the exit status too

    @property
    def counted(self) -> tuple:
        """The strengths whose failures fail the FMU (exit 1)."""
        return (REQUIRED, BEHAVIOUR) if self.strict else (REQUIRED,)

    def failures(self, counted_only=True):
        """The failing rows; ``counted_only``: only those that count for the exit status."""
        return [r for r in self.rows if r["verdict"] == "fail" and (not counted_only or r["strength"] in self.counted)]

    @property
    def exit_code(self) -> int:
        """0 nothing required fails (strict: nor any behaviour), 1 something does, 2 the FMU
        cannot be loaded."""
        if self.load_error is not None:
            return 2
        return 1 if self.failures() else 0

    def verdict(self, r) -> str:
        """A row's verdict as shown: FAIL for a failure that counts, fail:<strength> otherwise."""
        if r["verdict"] != "fail":
            return r["verdict"]
        if r["strength"] == REQUIRED:
            return "FAIL"
        return ("FAIL:" if r["strength"] in self.counted else "fail:") + _short(r["strength"])

    def summary(self) -> str:
        counts = {}
        for r in self.rows:
            key = r["verdict"] if r["verdict"] != "fail" else (
                f"{'FAIL' if r['strength'] in self.counted else 'fail'} ({_short(r['strength'])})")
            counts[key] = counts.get(key, 0) + 1
        parts = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
        head = f"{self.fmu}: " + (f"cannot be loaded: {self.load_error}" if self.load_error else
                                  f"{len(self.rows)} checks: {parts}")
        kind = ("quick" if self.quick else "full") + (" strict" if self.strict else "")
        return head + f"; {kind} check in {self.seconds:.1f} s; exit {self.exit_code}"

    def to_dict(self) -> dict:
        return dict(asdict(self), exit_code=self.exit_code, summary=self.summary())


def _short(strength: str) -> str:
    return {REQUIRED: "required", UNDEFINED: "undefined", BEHAVIOUR: "behaviour", RECOMMENDED: "recommended"}[strength]


def table(report: FmuReport, width=200) -> str:
    """The terminal table: one line per check; the evidence wrapped below a failing one."""
    lines = [report.fmu, f"  {'verdict':<16} {'check':<52} {'seconds':>7}  evidence"]
    for r in report.rows:
        verdict = report.verdict(r)
        seconds = "" if r["seconds"] is None else f"{r['seconds']:.1f}"
        evidence = r["evidence"]
        room = max(20, width - 82)
        lines.append(f"  {verdict:<16} {r['check'][:52]:<52} {seconds:>7}  {evidence[:room]}")
        if r["verdict"] == "fail" and len(evidence) > room:
            lines += [f"  {'':<16} {'':<52} {'':>7}  {evidence[i:i + room]}" for i in range(room, len(evidence), room)][:6]
    lines.append("  " + report.summary())
    return "\n".join(lines)


def to_json(reports) -> str:
    return json.dumps(dict(reports=[r.to_dict() for r in reports]), indent=1)


_STYLE = """body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;width:100%}
td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top;text-align:left;font-size:90%}
.pass{background:#e3f5e1}.fail{background:#f8d7d5}.soft{background:#fdf1d6}.na{color:#777}"""


def to_html(reports) -> str:
    """One page: a table per FMU, one row per check (verdict, strength, evidence, section)."""
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>fmicheck report</title>",
             f"<style>{_STYLE}</style></head><body><h1>FMI 2.0 co-simulation check</h1>",
             "<p>Only a failure <b>required by the standard</b> fails the FMU (exit 1); with --strict "
             "a failure of <b>expected behaviour</b> does too. The other strengths are reported for the "
             "user to judge (docs/check.md).</p>"]
    for report in reports:
        parts.append(f"<h2>{html.escape(report.fmu)}</h2><p>{html.escape(report.summary())}</p>")
        parts.append("<table><tr><th>check</th><th>family</th><th>verdict</th><th>strength</th>"
                     "<th>evidence</th><th>section of the standard</th><th>s</th></tr>")
        for r in report.rows:
            css = {"pass": "pass", "n/a": "na"}.get(r["verdict"], "fail" if r["strength"] in report.counted else "soft")
            seconds = "" if r["seconds"] is None else f"{r['seconds']:.1f}"
            parts.append(f"<tr class='{css}'>" + "".join(
                f"<td>{html.escape(str(x))}</td>" for x in (r["check"], r["family"], r["verdict"], r["strength"],
                                                             r["evidence"], r["section"], seconds)) + "</tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)
