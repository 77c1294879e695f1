"""Our FMUs in a threaded C host (tests/chost/threads.c): every thread dlopens an FMU's
binary, all threads reach their first fmi2Instantiate at once (a barrier), then each runs
instantiate / one input / initialize / 500 steps of 0.1 s / terminate / free three times.

Before the process-wide initialization lock of fmi_shim/status_shim.c, ShipPlant and
NfadAutopilot first instantiated from two threads segfaulted (3 of 3 runs, both threads
in Py_InitializeEx). Every thread's output must equal, to the last bit, the same FMU run
alone in a single-threaded process: the instances share one interpreter and nothing else.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import fmpy
import pytest

HERE = Path(__file__).resolve().parent
REPS, STEPS = 3, 500
# (output read after the last step, input set before initialization, its value)
PROBES = {"ShipPlant": ("heading", "rudder_order", 0.1),
          "NfadAutopilot": ("rudder_order", "heading_setpoint", 0.5)}
LINE = re.compile(r"thread (\d+) fmu (\S+) rep (\d+) status (\d+) value (\S+)")


@pytest.fixture(scope="module")
def threads_host(tmp_path_factory):
    out = tmp_path_factory.mktemp("threads") / "threads"
    subprocess.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(out),
                    str(HERE / "threads.c"), "-ldl", "-lpthread"], check=True, capture_output=True, text=True)
    return out


def fmu_args(extracted, name):
    folder, model_id, guid = extracted[name]
    output, input_, value = PROBES[name]
    vrs = {v.name: v.valueReference for v in fmpy.read_model_description(str(folder)).modelVariables}
    return [str(folder), model_id, guid, str(vrs[output]), str(vrs[input_]), repr(value)]


def run_threads(host, n_threads, fmu_list, extracted, reps=REPS, steps=STEPS, prefix=(), env=None):
    args = [*prefix, str(host), str(n_threads), str(reps), str(steps)]
    for name in fmu_list:
        args += fmu_args(extracted, name)
    run = subprocess.run(args, capture_output=True, text=True, timeout=900,
                         env=env or {"PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, f"exit {run.returncode}\n{run.stdout[-2000:]}\n{run.stderr[-3000:]}"
    assert run.stdout.rstrip().endswith("END")
    results = [LINE.fullmatch(line).groups() for line in run.stdout.splitlines() if line.startswith("thread")]
    assert len(results) == n_threads * reps, run.stdout
    return (results, run.stderr) if prefix else results


@pytest.fixture(scope="module")
def alone(threads_host, extracted):
    """{FMU: output after the last step}, each FMU alone in a single-threaded process."""
    values = {}
    for name in PROBES:
        results = run_threads(threads_host, 1, [name], extracted)
        assert {r[3] for r in results} == {"0"}
        values[name] = results[0][4]
        assert float(values[name]) != 0.0  # the input moved the output: a comparison that can fail
    return values


def check(results, alone):
    for thread, name, rep, status, value in results:
        assert status == "0", f"thread {thread} ({name}) repetition {rep}: worst status {status}"
        assert value == alone[name], f"thread {thread} ({name}) repetition {rep}: {value} != {alone[name]}"


@pytest.mark.parametrize("attempt", range(3))
def test_two_different_fmus_first_instantiated_at_once_from_two_threads_run_as_they_do_alone(
        threads_host, extracted, alone, attempt):
    results = run_threads(threads_host, 2, ["ShipPlant", "NfadAutopilot"], extracted)
    assert {r[1] for r in results} == {"ShipPlant", "NfadAutopilot"}
    check(results, alone)


def test_two_different_fmus_in_four_threads_run_as_they_do_alone(threads_host, extracted, alone):
    check(run_threads(threads_host, 4, ["ShipPlant", "NfadAutopilot"], extracted), alone)


@pytest.mark.parametrize("name", sorted(PROBES))
def test_instances_of_one_fmu_in_four_threads_run_as_they_do_alone(threads_host, extracted, alone, name):
    results = run_threads(threads_host, 4, [name], extracted)
    assert {r[1] for r in results} == {name}
    check(results, alone)


def test_under_valgrind_two_different_fmus_started_at_once_make_no_invalid_read_or_write(
        threads_host, extracted):
    """One repetition of 20 steps per thread (~90 s under valgrind on the loaded machine);
    PYTHONMALLOC=malloc so that valgrind sees Python's allocations. Only invalid accesses
    count, as in test_c_master.py: libpython itself reports uninitialised values."""
    if shutil.which("valgrind") is None:
        pytest.fail("valgrind is needed (tools/setup.sh installs Debian's valgrind)")
    supp = Path(__file__).with_name("valgrind.supp")
    results, log = run_threads(threads_host, 2, ["ShipPlant", "NfadAutopilot"], extracted, reps=1, steps=20,
                               prefix=("valgrind", f"--suppressions={supp}", "--errors-for-leak-kinds=none"),
                               env={"PATH": "/usr/bin:/bin", "PYTHONMALLOC": "malloc"})
    assert {r[3] for r in results} == {"0"}
    assert "ERROR SUMMARY" in log
    invalid = re.findall(r"Invalid (?:read|write|free)[^\n]*\n(?:==\d+==[^\n]*\n){1,4}", log)
    assert invalid == [], "\n".join(invalid)
