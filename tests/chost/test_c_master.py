"""The three FMUs together in one plain C process (tests/chost/master.c): the
course_change loop of scenarios/course_change.toml for its full 1000 s, freed in load
order and in reverse order, compared with our Python master's CSV; the same on
"another machine" (Debian's python3 + python3-numpy + python3-scipy only, no variable but
PATH); after an fmi2Fatal; at exit with instances alive; and under valgrind.

Tolerance: the C master repeats the Python master's Jacobi exchange exactly, so the
heading must agree to 1e-12 rad (measured: 0.0, both on this machine's build Python
3.11.7 and on Debian's 3.11.2 with Debian's numpy 1.24.2 / scipy 1.10.1)."""
from __future__ import annotations

import csv
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.chost.plan import read_rows, write_plan
from tests.support.another_machine import another_machine_available, run_on_another_machine

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "course_change.toml"
TOLERANCE = 1e-12  # rad


@pytest.fixture(scope="module")
def reference(built_fmus, tmp_path_factory):
    """Our master's course_change CSV: {column: [values per tick]}."""
    from cosim.core import simulation
    sim = simulation.run(str(SCENARIO), fmus=str(next(iter(built_fmus.values())).parent),
                         out=str(tmp_path_factory.mktemp("reference")))
    with open(sim.result_csv) as f:
        rows = list(csv.DictReader(f))
    return {key: [float(r[key]) for r in rows] for key in rows[0]}


def run_master(master, plan, env=None, timeout=600):
    return subprocess.run([str(master), str(plan)], capture_output=True, text=True, timeout=timeout,
                          env=env if env is not None else {"PATH": "/usr/bin:/bin"})


def compare(rows, columns, reference):
    """Largest |C master - Python master| of ship.heading over all ticks."""
    heading = [r[1 + columns.index("ship.heading")] for r in rows]
    assert len(heading) == len(reference["ship.heading"]) == 10001
    assert [r[0] for r in rows][-1] == reference["time"][-1] == 1000.0
    return max(abs(a - b) for a, b in zip(heading, reference["ship.heading"]))


@pytest.mark.parametrize("teardown", ["forward", "reverse"])
def test_the_three_fmus_run_course_change_in_one_c_process_and_free_in_either_order(
        c_programs, built_fmus, reference, tmp_path, teardown):
    plan, columns = write_plan(SCENARIO, next(iter(built_fmus.values())).parent, tmp_path, teardown)
    run = run_master(c_programs["master"], plan)
    assert run.returncode == 0, run.stderr[-3000:]
    assert f"freed and unloaded in {teardown} order" in run.stderr
    rows = read_rows(run.stdout)
    assert compare(rows, columns, reference) <= TOLERANCE
    assert abs(rows[-1][1] * 180 / 3.141592653589793 - 50.0) < 2.0  # the 50 deg course change


def test_on_another_machine_the_c_master_runs_course_change_with_debians_python_only(
        c_programs, built_fmus, reference, tmp_path):
    why = another_machine_available()
    if why:
        pytest.fail(f'"another machine" cannot be made: {why}')
    plan, columns = write_plan(SCENARIO, next(iter(built_fmus.values())).parent, tmp_path / "m", "forward")
    master = tmp_path / "master"
    shutil.copy(c_programs["master"], master)
    run = run_on_another_machine([str(master), str(plan)], tmp_path / "empty")
    assert run.returncode == 0, run.stderr[-3000:]
    rows = read_rows(run.stdout)
    assert compare(rows, columns, reference) <= TOLERANCE
    # it really ran on Debian's Python: the same binary, asked which libpython it mapped
    probe = run_on_another_machine(["sh", "-c", f"LD_DEBUG=files {master} {plan} 2>&1 >/dev/null | "
                                                "grep -o 'file=[^ ]*libpython[^ ]*' | sort -u"],
                                   tmp_path / "empty")
    assert "/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0" in probe.stdout, probe.stdout + probe.stderr


def test_on_a_machine_without_a_usable_python_instantiate_returns_null_and_says_what_to_install(
        c_programs, built_fmus, tmp_path):
    why = another_machine_available()
    if why:
        pytest.fail(f'"another machine" cannot be made: {why}')
    plan, _ = write_plan(SCENARIO, next(iter(built_fmus.values())).parent, tmp_path / "m", "forward",
                         stop_time=1.0)
    libpython = Path("/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0")
    run = run_on_another_machine([str(c_programs["master"]), str(plan)], tmp_path / "empty",
                                 extra_mounts=[("/dev/null", str(libpython))])
    assert run.returncode == 3
    assert "fmi2Instantiate of disturbances failed" in run.stderr
    assert "no usable Python found" in run.stderr and "apt install python3 libpython3.11" in run.stderr
    assert "/usr/bin/python3: Python 3.11 without its shared library" in run.stderr


def test_after_a_fatal_error_the_other_fmus_run_on_and_the_process_exits_cleanly(
        c_programs, built_fmus, tmp_path):
    fmus = next(iter(built_fmus.values())).parent
    plan, _ = write_plan(SCENARIO, fmus, tmp_path, "forward", stop_time=20.0)
    # Disturbances (FMU 0) dies by fmi2Fatal at t = 10 s: fault_kind "fatal", fault_time 10
    from tests.support.another_machine import vr_of
    d = built_fmus["Disturbances"]
    extra = [f"string 0 {vr_of(d, 'fault_kind')} fatal", f"real 0 {vr_of(d, 'fault_time')} 10.0",
             "fatal 0 10.0"]
    plan.write_text(plan.read_text() + "\n".join(extra) + "\n")
    for _ in range(5):  # the exit crash it replaces was intermittent
        run = run_master(c_programs["master"], plan)
        assert run.returncode == 0, run.stderr[-3000:]
        assert "fatal as planned: disturbances at t = 10" in run.stderr
        assert len(read_rows(run.stdout)) == 201


def test_a_host_that_exits_with_its_instances_alive_exits_cleanly(c_programs, built_fmus, tmp_path):
    plan, _ = write_plan(SCENARIO, next(iter(built_fmus.values())).parent, tmp_path, "none", stop_time=5.0)
    for _ in range(5):
        run = run_master(c_programs["master"], plan)
        assert run.returncode == 0, run.stderr[-3000:]
        assert "exit with the instances alive" in run.stderr


def invalid_accesses(log: str) -> list[str]:
    return re.findall(r"Invalid (?:read|write|free)[^\n]*\n(?:==\d+==[^\n]*\n){1,4}", log)


@pytest.mark.parametrize("case", ["fatal_then_free", "alive_at_exit"])
def test_under_valgrind_the_c_master_makes_no_invalid_read_or_write(c_programs, built_fmus, tmp_path, case):
    """Short runs (1 s of course_change; ~20-50 s each under valgrind): after an
    fmi2Fatal with the instances freed in load order, and at exit with instances alive
    (the two cases that read freed memory in pythonfmu's finalizer). PYTHONMALLOC=malloc
    so that valgrind sees Python's allocations; valgrind.supp: one ld.so false positive."""
    if shutil.which("valgrind") is None:
        pytest.fail("valgrind is needed (tools/setup.sh installs Debian's valgrind)")
    fmus = next(iter(built_fmus.values())).parent
    plan, _ = write_plan(SCENARIO, fmus, tmp_path, "forward" if case == "fatal_then_free" else "none",
                         stop_time=1.0)
    if case == "fatal_then_free":
        from tests.support.another_machine import vr_of
        d = built_fmus["Disturbances"]
        plan.write_text(plan.read_text() + f"string 0 {vr_of(d, 'fault_kind')} fatal\n"
                        f"real 0 {vr_of(d, 'fault_time')} 0.5\nfatal 0 0.5\n")
    run = subprocess.run(
        ["valgrind", f"--suppressions={Path(__file__).with_name('valgrind.supp')}",
         "--errors-for-leak-kinds=none", str(c_programs["master"]), str(plan)],
        capture_output=True, text=True, timeout=900,
        env={"PATH": "/usr/bin:/bin", "PYTHONMALLOC": "malloc"})
    assert run.returncode == 0, run.stderr[-3000:]
    assert "ERROR SUMMARY" in run.stderr
    assert invalid_accesses(run.stderr) == [], "\n".join(invalid_accesses(run.stderr))
