"""Broken, hostile and lying FMUs: each refused with a message naming the file or the
component, never a crash; ``nfad inspect`` exits 2 without a traceback; and an archive
with '../' or absolute entries writes nothing outside the extraction folder.

How the master touches an FMU: ``model_description.read`` (build and inspect) only
reads ``modelDescription.xml`` from the zip; ``Instance`` extracts the whole archive
with ``fmpy.extract`` into a ``tempfile.mkdtemp`` folder, which refuses absolute and
drive-letter entries and lets ``zipfile`` strip '..' from the others.
"""
from __future__ import annotations

import random
import re
import zipfile
from pathlib import Path

import pytest

from cosim.core import model_description, simulation
from cosim.core import system as system_mod
from cosim.core.instance import FmuCallError, Instance
from cosim.core.model_description import FmuError
from cosim.core.scenario import ScenarioError, from_dict
from tests.support.cli import nfad, nfad_inline
from tests.support.scenarios import ship_alone_dict, write_toml


# ---------------------------------------------------------------------------- makers
def rewrite(source: Path, target: Path, md=None, drop=lambda name: False, extra=()) -> Path:
    """A copy of the FMU ``source``: modelDescription text changed by ``md``, entries
    dropped, (name, bytes) entries added."""
    with zipfile.ZipFile(source) as a, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as b:
        for info in a.infolist():
            if drop(info.filename):
                continue
            data = a.read(info)
            if info.filename == "modelDescription.xml" and md is not None:
                data = md(data.decode()).encode()
            b.writestr(info, data)
        for name, data in extra:
            b.writestr(zipfile.ZipInfo(name), data)
    return target


def broken(kind: str, folder: Path, good: Path) -> Path:
    path = folder / f"{kind}.fmu"
    if kind == "directory":
        path.mkdir()
        with zipfile.ZipFile(good) as zf:  # an extracted FMU: still not an FMU file
            zf.extractall(path)
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "random_bytes":
        path.write_bytes(random.Random(1).randbytes(4096))
    elif kind == "truncated_zip":
        path.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif kind == "zip_without_model_description":
        rewrite(good, path, drop=lambda n: n == "modelDescription.xml")
    elif kind == "model_description_not_xml":
        rewrite(good, path, md=lambda s: "this is { not < xml")
    elif kind == "model_description_binary":
        rewrite(good, path, drop=lambda n: n == "modelDescription.xml",
                extra=[("modelDescription.xml", random.Random(2).randbytes(300))])
    elif kind == "fmi_version_missing":
        rewrite(good, path, md=lambda s: s.replace('fmiVersion="2.0"', "", 1))
    elif kind == "fmi_3":
        rewrite(good, path, md=lambda s: s.replace('fmiVersion="2.0"', 'fmiVersion="3.0"', 1))
    elif kind == "schema_invalid":
        rewrite(good, path, md=lambda s: s.replace("<ModelVariables>", "<ModelVariables><Bogus/>", 1))
    elif kind == "model_exchange_only":
        rewrite(good, path, md=lambda s: re.sub(r"<CoSimulation\b[^>]*?(/>|>.*?</CoSimulation>)",
                                                '<ModelExchange modelIdentifier="ShipPlant"/>', s,
                                                count=1, flags=re.S))
    else:
        raise ValueError(kind)
    return path


BROKEN = ["directory", "empty", "random_bytes", "truncated_zip", "zip_without_model_description",
          "model_description_not_xml", "model_description_binary", "fmi_version_missing", "fmi_3",
          "schema_invalid", "model_exchange_only"]


@pytest.fixture
def good(fmus_dir) -> Path:
    return fmus_dir / "ShipPlant.fmu"


def scenario_with(fmu: Path, name: str = "bad", stop_time: float = 0.3, component: str = "ship"):
    data = ship_alone_dict(stop_time=stop_time, name=name)
    data["components"] = {component: {"fmu": str(fmu)}}
    data["logging"] = {"variables": [f"{component}.heading"]}
    return data


# ---------------------------------------------------------------------------- broken files
@pytest.mark.parametrize("kind", BROKEN)
def test_a_broken_fmu_is_refused_naming_the_file(kind, tmp_path, good, fmus_dir):
    path = broken(kind, tmp_path, good)
    with pytest.raises(FmuError) as info:
        model_description.read(path)
    assert str(path) in str(info.value), str(info.value)
    # in a scenario: a ScenarioError naming the scenario, the component key and the file
    data = scenario_with(path, component="hull")
    with pytest.raises(ScenarioError) as info:
        system_mod.build(from_dict(data, "bad.toml", tmp_path / "bad.toml"), fmus_dir)
    text = str(info.value)
    assert "components.hull.fmu" in text and str(path) in text, text


def check_cli_refuses(run, path: Path, tmp_path: Path, fmus_dir: Path) -> None:
    code, out, err = run("inspect", path)
    assert "Traceback" not in err and code == 2, (code, err[-800:])
    assert err.startswith("error: ") and str(path) in err, err
    scenario = write_toml(tmp_path / "bad.toml", scenario_with(path))
    code, out, err = run("run", scenario, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "out")
    assert "Traceback" not in err and code == 2, (code, err[-800:])
    assert "components.ship.fmu" in err and str(path) in err, err


@pytest.mark.parametrize("kind", BROKEN)
def test_nfad_inspect_and_run_on_a_broken_fmu_exit_2(kind, tmp_path, good, fmus_dir, capsys):
    """In this process (cosim.cli.main): an exception escaping main() is a traceback."""
    check_cli_refuses(lambda *a: nfad_inline(capsys, *a), broken(kind, tmp_path, good), tmp_path, fmus_dir)


@pytest.mark.parametrize("kind", ["directory", "random_bytes", "model_description_not_xml"])
def test_nfad_subprocess_on_a_broken_fmu_exits_2(kind, tmp_path, good, fmus_dir):
    """The same end to end, as a user runs it (python -m cosim.cli)."""
    check_cli_refuses(lambda *a: nfad(*a, tmpdir=tmp_path), broken(kind, tmp_path, good), tmp_path, fmus_dir)


# ---------------------------------------------------------------------------- zip slip
def hostile(good: Path, folder: Path, tag: str, absolute: bool) -> tuple[Path, list[Path]]:
    """ShipPlant with extra '../' entries (and an absolute one); the paths they aim at."""
    names = [f"../{tag}_up1.txt", f"../../{tag}_up2.txt", f"resources/../../{tag}_up3.txt",
             f"binaries/../../../../{tag}_up4.txt"]
    targets = [folder / f"{tag}_abs.txt"]
    if absolute:
        names.append(str(targets[0]))  # "/.../tag_abs.txt"
    path = rewrite(good, folder / f"{tag}.fmu", extra=[(n, b"evil") for n in names])
    return path, targets


def evil_files(root: Path, tag: str) -> list[Path]:
    return sorted(p for p in root.rglob(f"{tag}_*.txt"))


@pytest.fixture
def private_tmp(tmp_path, monkeypatch) -> Path:
    """tempfile.mkdtemp (the master's extraction folders) inside tmp_path/tmp."""
    import tempfile
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def test_dot_dot_entries_are_refused_before_anything_is_extracted(tmp_path, good, fmus_dir, private_tmp):
    """'../' entries: the FMU is refused when its modelDescription is read (naming the
    file and the entries); nothing is extracted anywhere."""
    path, _ = hostile(good, tmp_path, "slip", absolute=False)
    with pytest.raises(ScenarioError) as info:
        simulation.run(from_dict(scenario_with(path)), fmus=fmus_dir, out=tmp_path / "out")
    assert str(path) in str(info.value) and "unsafe entries" in str(info.value)
    assert evil_files(tmp_path, "slip") == []
    assert list(private_tmp.iterdir()) == []
    for up in ("slip_up1.txt", "slip_up2.txt", "slip_up3.txt", "slip_up4.txt"):
        assert not Path("/", up).exists() and not (Path("/tmp") / up).exists()


def test_an_absolute_entry_is_refused_and_nothing_is_written(tmp_path, good, fmus_dir, private_tmp):
    path, targets = hostile(good, tmp_path, "abs", absolute=True)
    with pytest.raises(ScenarioError) as info:
        simulation.run(from_dict(scenario_with(path)), fmus=fmus_dir, out=tmp_path / "out")
    text = str(info.value)
    assert str(path) in text and "unsafe entries" in text, text
    assert not any(t.exists() for t in targets)
    assert evil_files(tmp_path, "abs") == []
    assert list(private_tmp.iterdir()) == [], "the extraction folder was left behind"


def test_nfad_on_hostile_archives_writes_nothing_outside(tmp_path, good, fmus_dir):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    path, targets = hostile(good, tmp_path, "cli", absolute=True)
    code, out, err = nfad("inspect", path, tmpdir=tmp)  # reads modelDescription.xml only
    assert "Traceback" not in err and code in (0, 2), (code, err)
    scenario = write_toml(tmp_path / "hostile.toml", scenario_with(path))
    code, out, err = nfad("run", scenario, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "out",
                          tmpdir=tmp)
    assert "Traceback" not in err and code in (2, 3), (code, err)
    assert str(path) in err
    assert not any(t.exists() for t in targets)
    assert evil_files(tmp_path, "cli") == []
    assert list(tmp.iterdir()) == []


def test_an_absolute_entry_is_bad_input(tmp_path, good, fmus_dir):
    path, _ = hostile(good, tmp_path, "early", absolute=True)
    code, out, err = nfad("inspect", path, tmpdir=tmp_path)
    assert code == 2, (code, err)
    scenario = write_toml(tmp_path / "hostile.toml", scenario_with(path))
    code, out, err = nfad("run", scenario, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "out",
                          tmpdir=tmp_path)
    assert code == 2, (code, err)


# ---------------------------------------------------------------------------- lies
ZERO_GUID = "{00000000-0000-0000-0000-000000000000}"


def with_guid(fmu: Path, target: Path) -> Path:
    return rewrite(fmu, target, md=lambda s: re.sub(r'guid="[^"]*"', f'guid="{ZERO_GUID}"', s, count=1))


def with_identifier(fmu: Path, target: Path, identifier: str) -> Path:
    return rewrite(fmu, target, md=lambda s: re.sub(r'(<CoSimulation\b[^>]*?modelIdentifier=)"[^"]*"',
                                                    rf'\1"{identifier}"', s, count=1, flags=re.S))


def pid_scenario(fmu: Path, stop_time: float = 1.0) -> dict:
    return {"name": "pid", "stop_time": stop_time, "step": 0.1,
            "components": {"pilot": {"fmu": str(fmu), "parameters": {"sample_period": 0.5}}},
            "logging": {"variables": ["pilot.rudder_cmd_deg"]}}


def test_the_c_autopilot_runs_as_shipped(c_fmus, tmp_path):
    sim = simulation.run(from_dict(pid_scenario(c_fmus["PlainPidAutopilot"])), out=tmp_path)
    assert sim.metadata["status"] == "completed"


def test_a_changed_guid_fails_instantiation_naming_the_component(c_fmus, tmp_path, private_tmp):
    """The C autopilot checks the GUID it is given against its own."""
    path = with_guid(c_fmus["PlainPidAutopilot"], tmp_path / "Liar.fmu")
    interface = model_description.read(path)
    assert interface.guid == ZERO_GUID
    with pytest.raises(FmuCallError) as info:
        Instance("pilot", interface, private_tmp / "work")
    text = str(info.value)
    assert "FMU instance 'pilot'" in text and "fmi2Instantiate" in text and "GUID" in text, text
    with pytest.raises(simulation.SimulationError) as info:
        simulation.run(from_dict(pid_scenario(path)), out=tmp_path / "out")
    text = str(info.value)
    assert "FMU instance 'pilot'" in text and "fmi2Instantiate" in text, text
    assert [p for p in private_tmp.iterdir() if p.name != "work"] == []
    scenario = write_toml(tmp_path / "liar.toml", pid_scenario(path))
    code, out, err = nfad("run", scenario, "-q", "--no-plots", "--out", tmp_path / "cli", tmpdir=private_tmp)
    assert "Traceback" not in err and code == 3 and "'pilot'" in err, (code, err)


def test_a_changed_guid_in_a_pythonfmu_fmu_is_detected(good, tmp_path, private_tmp):
    path = with_guid(good, tmp_path / "Liar.fmu")
    with pytest.raises(FmuCallError, match="'ship'"):
        Instance("ship", model_description.read(path), private_tmp / "work").close()


@pytest.mark.parametrize("how", ["identifier", "no_binaries"])
def test_a_missing_binary_stops_the_run_cleanly(how, good, tmp_path, fmus_dir, private_tmp):
    if how == "identifier":
        path = with_identifier(good, tmp_path / "Ghost.fmu", "NoSuchBinary")
    else:
        path = rewrite(good, tmp_path / "Ghost.fmu", drop=lambda n: n.startswith("binaries/"))
    with pytest.raises(ScenarioError) as info:  # refused before anything runs
        simulation.run(from_dict(scenario_with(path)), fmus=fmus_dir, out=tmp_path / "out")
    assert "binaries/linux64/" in str(info.value) and str(path) in str(info.value)
    assert list(private_tmp.iterdir()) == [], "the extraction folder was left behind"
    scenario = write_toml(tmp_path / "ghost.toml", scenario_with(path))
    code, out, err = nfad("run", scenario, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "cli",
                          tmpdir=private_tmp)
    assert "Traceback" not in err and code in (2, 3), (code, err)


@pytest.mark.parametrize("how", ["identifier", "no_binaries"])
def test_a_missing_binary_is_reported_naming_component_and_file(how, good, tmp_path, fmus_dir):
    if how == "identifier":
        path = with_identifier(good, tmp_path / "Ghost.fmu", "NoSuchBinary")
    else:
        path = rewrite(good, tmp_path / "Ghost.fmu", drop=lambda n: n.startswith("binaries/"))
    scenario = write_toml(tmp_path / "ghost.toml", scenario_with(path, component="hull"))
    code, out, err = nfad("run", scenario, "--fmus", fmus_dir, "-q", "--no-plots", "--out", tmp_path / "cli",
                          tmpdir=tmp_path)
    assert ("'hull'" in err or "components.hull" in err) and str(path) in err, err
    assert code == 2, (code, err)
