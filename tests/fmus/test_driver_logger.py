"""fmicheck's Driver and the host logger of the process. fmpy 0.3.32's logger proxy keeps
ONE process-wide target (the logger registered last), used by every fmpy instance in the
process: a Driver must never leave a logger there that dies with it, and its messages
must reach that Driver only."""
from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import fmpy
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmicheck.driver import Driver

ROOT = Path(__file__).resolve().parents[2]

# A Driver comes and goes, then an fmpy instance with fmpy's default callbacks has its
# call refused: the FMU logs an error through fmpy's proxy. With a per-Driver logger the
# proxy called the freed callback: segfault (exit -11) in 5 of 5 runs.
AFTER_A_DRIVER = textwrap.dedent("""
    import gc, shutil, sys
    import fmpy
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from fmicheck.driver import Driver

    fmu = sys.argv[1]
    driver = Driver(fmu, instance_name="gone")
    assert driver.do("GetReal")["status"] == 3
    driver.do("FreeInstance")
    driver.cleanup()
    del driver
    gc.collect()
    junk = [object() for _ in range(10000)]  # the freed memory gets reused
    md = fmpy.read_model_description(fmu)
    folder = fmpy.extract(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="after")
    slave.instantiate()
    try:
        slave.getReal([md.modelVariables[0].valueReference])
    except FMICallException as error:
        print("refused with status", error.status)
    slave.freeInstance()
    shutil.rmtree(folder)
    print("survived")
""")


@pytest.mark.parametrize("name", ["ShipPlant", "NfadAutopilot"])
def test_an_fmpy_instance_that_logs_after_a_driver_is_gone_does_not_crash_the_process(built_fmus, name):
    done = subprocess.run([sys.executable, "-c", AFTER_A_DRIVER, str(built_fmus[name])], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "refused with status 3" in done.stdout and "survived" in done.stdout
    # the message went where fmpy's default callbacks send it (its printer)
    assert "[ERROR] after: fmi2GetReal" in done.stdout


def test_each_driver_receives_its_own_messages_and_no_other_instances(built_fmus):
    fmu = built_fmus["ShipPlant"]
    first = Driver(fmu, instance_name="first")
    second = Driver(fmu, instance_name="second")  # registered last with fmpy's proxy
    md = fmpy.read_model_description(str(fmu))
    folder = fmpy.extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="third")
    try:
        record = first.do("GetReal")  # refused in instantiated: the FMU logs an error
        assert record["status"] == 3
        assert len(record["messages"]) == 1 and "fmi2GetReal" in record["messages"][0]
        assert second.messages == []
        slave.instantiate()  # fmpy's default callbacks
        with pytest.raises(FMICallException):
            slave.getReal([md.modelVariables[0].valueReference])
        assert second.messages == [] and first.messages == [(3, first.messages[0][1])]
        record = second.do("GetReal")
        assert record["status"] == 3 and len(record["messages"]) == 1
        assert len(first.messages) == 1
    finally:
        for driver in (first, second):
            driver.do("FreeInstance")
            driver.cleanup()
        try:
            if getattr(slave, "component", None) is not None:
                slave.freeInstance()
        finally:
            shutil.rmtree(folder, ignore_errors=True)
