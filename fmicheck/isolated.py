"""The child process of the static and behaviour checks: ``python -m fmicheck.isolated``
reads a job (JSON) on stdin: {"fmu": path, "checks": [name, ...], "quick": bool}, runs
the checks in order and writes one JSON line per event on stdout, flushed:

    {"check": name, "start": true}      a check begins
    {"check": name, "calling": "fmi2DoStep"}   an FMI call is about to be made
    {"check": name, "row": {...}}       a row of the report
    {"check": name, "done": true}       the check ended
    {"load_error": text}                the FMU cannot be instantiated at all (exit 2)

The parent (``fmicheck.check``) turns a crash or a hang into a row against the last call
announced, and runs the remaining checks in a new child.
"""
import json
import sys


def main() -> int:
    job = json.loads(sys.stdin.read())
    out = sys.stdout
    current = {"check": None}

    def emit(**record):
        out.write(json.dumps(dict(record, check=current["check"])) + "\n")
        out.flush()

    from fmicheck import behaviour, report, static
    from fmicheck.behaviour import Refused

    checks = dict(static.CHECKS, **behaviour.CHECKS)
    fmu = behaviour.Fmu(job["fmu"], emit)
    try:
        for name in job["checks"]:
            current["check"] = name
            emit(start=True)
            try:
                if name in behaviour.CHECKS and fmu.outputs:
                    fmu.fresh()  # before any check sets a value (behaviour.Fmu.fresh)
                rows = checks[name](fmu, quick=job.get("quick", False))
            except Refused as error:
                if error.call == "fmi2Instantiate" and fmu.count <= 1:
                    emit(load_error=str(error))
                    return 2
                strength = report.BEHAVIOUR if error.call == "fmi2DoStep" else report.REQUIRED
                rows = [report.row(name, "fail", strength, f"{error} (a call the state allows)",
                                   "FMI 2.0 2.1.3 (status), 4.2.4 (allowed calls)")]
            for r in rows:
                emit(row=r)
            emit(done=True)
    finally:
        fmu.close()
    current["check"] = None
    emit(finished=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
