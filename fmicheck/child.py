"""The child process of a call sequence: ``python -m fmicheck.child`` reads a job (JSON) on
stdin, runs its actions on a fresh instance and writes one JSON line per action on
stdout, flushed, so that whatever it did before a crash or a hang reaches the parent.

Job: {"fmu": path, "runs": [{"start_values": {name: value}, "actions": [...]}, ...],
"logging": bool}; each run on a fresh instance, in order.
"""
import json
import sys


def main() -> int:
    job = json.loads(sys.stdin.read())
    out = sys.stdout

    def emit(record):
        out.write(json.dumps(record) + "\n")
        out.flush()

    from fmicheck.driver import Driver

    for run, spec in enumerate(job["runs"]):
        try:
            unzip = None
            if spec.get("unzip_under"):  # extract under a folder of this name (e.g. non-ASCII)
                import tempfile
                from pathlib import Path
                unzip = Path(tempfile.mkdtemp()) / spec["unzip_under"]
                import fmpy
                fmpy.extract(job["fmu"], str(unzip))
            driver = Driver(job["fmu"], spec.get("start_values"), logging_on=job.get("logging", False),
                            unzip_dir=unzip, instance_name=spec.get("instance_name", "fmicheck"),
                            resource_form=spec.get("resource_form", "file:///"))
        except Exception as error:  # noqa: BLE001 - reported to the parent as "cannot load"
            emit(dict(run=run, load_error=f"{type(error).__name__}: {error}"))
            return 2
        emit(dict(run=run, loaded=True))
        for action in spec["actions"]:
            emit(dict(run=run, starting=action))
            record = driver.do(action)
            record["run"] = run
            emit(record)
            if record.get("status") == 4:
                break  # FMI 2.0 2.1.3: no call after fmi2Fatal
        driver.cleanup()
    emit(dict(done=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
