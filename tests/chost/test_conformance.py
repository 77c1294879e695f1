"""C-level conformance of the shim (fmi_shim/status_shim.c), one check per C process
(tests/chost/conformance.c), plus the resource-location forms from Python hosts (fmpy
under a folder named "Ålesund") and a host that unloads and reloads the binary (ecos)."""
from __future__ import annotations

import subprocess
import urllib.parse
from pathlib import Path

import fmpy
import pytest

from tests.support.another_machine import vr_of

ENV = {"PATH": "/usr/bin:/bin"}  # the shim finds Python itself


def conformance(c_programs, extracted, name, *args, timeout=600):
    folder, model_id, guid = extracted[name]
    run = subprocess.run([str(c_programs["conformance"]), str(folder), model_id, guid, *map(str, args)],
                         capture_output=True, text=True, timeout=timeout, env=ENV)
    assert run.returncode == 0, run.stderr[-3000:]
    return dict(line.split(" ", 1) if " " in line else (line, "") for line in run.stdout.splitlines()), run


def uri_forms(resources: Path) -> dict[str, str]:
    path = str(resources)
    return {
        "file:/abs": f"file:{path}",
        "file:///abs": f"file://{path}",
        "file://localhost/abs": f"file://localhost{path}",
        "file://LocalHost/abs": f"file://LocalHost{path}",
        "trailing slash": f"file://{path}/",
        "every byte percent-encoded": "file://" + "".join(f"%{b:02X}" if chr(b) != "/" else "/"
                                                          for b in path.encode()),
        "plain absolute path": path,
    }


@pytest.mark.parametrize("form", list(uri_forms(Path("/x"))))
def test_every_resource_location_form_of_fmi2_and_rfc8089_instantiates(c_programs, extracted, form):
    resources = extracted["ShipPlant"][0] / "resources"
    out, _ = conformance(c_programs, extracted, "ShipPlant", "uri", uri_forms(resources)[form])
    assert "instance" in out and out["step"] == "0"


def test_a_percent_encoded_utf8_folder_name_instantiates(c_programs, extracted, tmp_path):
    import shutil
    folder = tmp_path / "Ålesund" / "ShipPlant"
    shutil.copytree(extracted["ShipPlant"][0], folder)
    uri = "file://" + urllib.parse.quote(str(folder / "resources"))
    assert "%C3%85lesund" in uri
    local = dict(extracted, ShipPlant=(folder,) + extracted["ShipPlant"][1:])
    out, _ = conformance(c_programs, local, "ShipPlant", "uri", uri)
    assert "instance" in out and out["step"] == "0"


@pytest.mark.parametrize("uri,message", [
    ("NULL", "the resource location is NULL"),
    ("file:///nonexistent/resources", "which does not exist"),
    ("http://example.org/resources", "is not a file URI"),
    ("file://elsewhere/tmp/resources", 'names the host "elsewhere"'),
    ("file:///tmp/re%zzsources", "bad percent-encoding"),
    ("file:///tmp/%00", "encodes a NUL byte"),
    ("relative/resources", "is not a file URI"),
])
def test_an_unusable_resource_location_gives_null_with_a_message(c_programs, extracted, uri, message):
    out, run = conformance(c_programs, extracted, "ShipPlant", "uri", uri)
    assert "null" in out
    assert message in run.stderr


def test_a_null_instance_name_gives_null_with_a_message(c_programs, extracted):
    out, run = conformance(c_programs, extracted, "ShipPlant", "null-name")
    assert "null" in out and "the instance name is NULL" in run.stderr


@pytest.mark.parametrize("name", ["ShipPlant", "Disturbances", "NfadAutopilot"])
def test_fmpy_simulates_every_fmu_extracted_under_a_folder_named_alesund(built_fmus, tmp_path, name):
    """fmpy writes the resource location percent-encoded (file:///.../%C3%85lesund/...):
    pythonfmu 0.7.0 alone segfaulted here, every time (issue 10)."""
    folder = tmp_path / "Ålesund"
    unzipped = fmpy.extract(str(built_fmus[name]), str(folder / name))
    result = fmpy.simulate_fmu(unzipped, stop_time=1.0, output_interval=0.1)
    assert len(result) == 11


def test_a_non_utf8_string_gives_fmi2error_and_leaves_the_instance_usable(c_programs, extracted, built_fmus):
    out, run = conformance(c_programs, extracted, "ShipPlant", "utf8", vr_of(built_fmus["ShipPlant"], "fault_kind"))
    bad = [v for k, v in (line.split(" ", 1) for line in run.stdout.splitlines()) if k == "bad"]
    assert bad == ["3", "3", "3", "3"]  # 0xFF, truncated, overlong, surrogate
    assert out["good"] == "0" and out["exit"] == "0" and out["step"] == "0"
    assert "is not valid UTF-8" in run.stderr


@pytest.mark.parametrize("name", ["ShipPlant", "Disturbances", "NfadAutopilot"])
def test_get_fmu_state_into_one_pointer_50000_times_does_not_grow(c_programs, extracted, name):
    """fmi2GetFMUstate with a non-NULL *FMUstate frees the old state (pythonfmu alone:
    +65 to +167 MiB over 50 000 calls); measured with the shim: +0 to +64 KiB."""
    out, _ = conformance(c_programs, extracted, name, "states", 50000)
    assert out["failures"] == "0"
    growth = int(out["rss_end"]) - int(out["rss_warm"])  # KiB over the last 45 000 calls
    assert growth < 2048, f"RSS grew by {growth} KiB"
    assert out["set"] == "0" and out["free"] == "0"
    assert out["pointer_after_free"] == "NULL" and out["free_null"] == "0"


def test_instantiate_and_free_grow_no_more_than_pythonfmus_own_class_leak(c_programs, extracted):
    """Each instantiation makes pythonfmu re-execute the slave script and keep the new
    class alive (its findClass never releases the __mro__ list) plus one sys.path entry:
    about 8 KiB per cycle, measured 7.8 KiB (ShipPlant). The shim adds nothing (all its
    allocations are freed); this guards that bound, it does not hide the leak."""
    out, _ = conformance(c_programs, extracted, "ShipPlant", "cycles", 300)
    per_cycle = (int(out["rss_end"]) - int(out["rss_warm"])) / 270
    assert per_cycle < 12.0, f"{per_cycle:.1f} KiB per instantiate/free cycle"


def test_bad_serialized_states_give_fmi2error_and_leave_the_instance_usable(c_programs, extracted):
    out, run = conformance(c_programs, extracted, "NfadAutopilot", "deserialize")
    for case in ("garbage", "empty", "null", "truncated", "corrupted"):
        assert out[case] == "3", case
    assert out["valid"] == "0" and out["set_valid"] == "0" and out["step"] == "0"
    assert "CRC-32 mismatch" in run.stderr and "truncated" in run.stderr


def test_after_fmi2fatal_every_call_returns_fmi2error_without_entering_python(
        c_programs, extracted, built_fmus):
    fmu = built_fmus["Disturbances"]
    out, run = conformance(c_programs, extracted, "Disturbances", "fatal",
                           vr_of(fmu, "fault_kind"), vr_of(fmu, "fault_time"))
    assert out["step"] == "4"
    calls = [k for k in out if k == "after"]
    after = {line.split()[1]: line.split()[2] for line in run.stdout.splitlines() if line.startswith("after")}
    assert after == dict.fromkeys(["get_real", "set_real", "do_step", "get_state", "reset", "setup",
                                   "terminate"], "3") and calls
    # each refusal is the shim's own message: nothing reached pythonfmu
    assert out["dead_messages"] == "7"
    assert run.stderr.count("instance is dead after an earlier fatal error") == 7


def test_a_host_that_unloads_and_reloads_the_binary_between_instances_keeps_working(c_programs, extracted):
    for _ in range(3):
        out, _ = conformance(c_programs, extracted, "ShipPlant", "reload")
        assert out["step_a"] == "0" and out["step_b"] == "0" and "freed" in out


def test_ecos_runs_two_instances_of_one_fmu(built_fmus, tmp_path):
    """ecos dlcloses and reloads an FMU's binary between instantiations (fmi-pitfalls
    item 22): with the shim's globals reset, the second free segfaulted. In a subprocess:
    a crash must fail this test, not the suite."""
    pytest.importorskip("ecospy")
    script = tmp_path / "two.py"
    script.write_text(f"""
import ecospy
s = ecospy.EcosSimulationStructure()
s.add_model("a", {str(built_fmus['ShipPlant'])!r}, 0.1)
s.add_model("b", {str(built_fmus['ShipPlant'])!r}, 0.1)
sim = ecospy.EcosSimulation(structure=s, step_size=0.1)
sim.init()
sim.step(10)
print("heading", sim.get_real("a::heading"), sim.get_real("b::heading"))
sim.terminate() if hasattr(sim, "terminate") else None
del sim
print("done")
""")
    import sys
    for _ in range(3):
        run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, run.stderr[-3000:]
        assert "done" in run.stdout
