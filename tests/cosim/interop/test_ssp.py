"""SSP 1.0 export and import: the course_change loop exported and run by ecos (through
ecospy's SSP loader) and by our master from the same archive."""
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim import cli
from cosim.core import scenario as scenario_mod
from cosim.core import simulation
from cosim.core.recorder import read_csv
from cosim.interop import ssp
from tests.support import REPO
from tests.support.interop import step_ecos

ecospy = pytest.importorskip("ecospy")

STOP = 300.0


def run_ecos(archive, names, stop=STOP, h=0.1):
    return step_ecos(ecospy.EcosSimulation(step_size=h, ssp_path=str(archive)), names, stop, h,
                     ssp.PARAMETER_SET)


def test_course_change_exported_runs_the_same_in_ecos_and_in_our_master(fmus, tmp_path):
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml").model_copy(update={"stop_time": STOP})
    archive, skipped = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    assert skipped == []
    with zipfile.ZipFile(archive) as z:
        names = set(z.namelist())
    assert {"SystemStructure.ssd", "resources/ShipPlant.fmu", "resources/autopilot.ssv"} <= names
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "ours").result_csv)
    signals = ["ship.heading", "autopilot.rudder_order"]
    theirs = run_ecos(archive, signals)
    for i, name in enumerate(signals):
        assert np.max(np.abs(theirs[:, i] - ours[name])) < 1e-9, name
    back = simulation.run(ssp.load(archive), out=tmp_path / "back")
    again = read_csv(back.result_csv)
    assert np.array_equal(again["ship.heading"], ours["ship.heading"])  # bit-identical round trip


def test_unit_conversions_and_step_hints_survive(fmus, tmp_path):
    """The swap case with the C ship in degrees: LinearTransformation on the connections;
    a 0.5 s autopilot step as StepSizeHint. With the default output_visibility the same
    run differs from ecos by 2.8e-3 rad (ecos shows the autopilot's new order 0.4 s
    earlier, right after its step); with 'after_step' they agree."""
    sc = scenario_mod.load(REPO / "scenarios" / "swap.toml")
    case = sc.with_variant(next(v for v in sc.variants if v.label == "C ship"))
    data = case.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["stop_time"] = STOP
    data["components"]["autopilot"]["step"] = 0.5
    data["steering"]["step"] = 0.0  # the autopilot acts at each of its own steps
    data["output_visibility"] = "after_step"  # ecos's multi-rate semantics (libcosim's is the default)
    case = scenario_mod.from_dict(data, "swap C ship", sc.source)
    archive, skipped = ssp.export(case, fmus, tmp_path / "swap.ssp")
    assert skipped == []
    text = zipfile.ZipFile(archive).read("SystemStructure.ssd").decode()
    assert "LinearTransformation" in text and 'StepSizeHint value="0.5"' in text
    imported = ssp.load(archive)
    assert imported.components["autopilot"].step == 0.5
    ours = read_csv(simulation.run(case, fmus=fmus, out=tmp_path / "ours").result_csv)
    theirs = run_ecos(archive, ["ship.psi_deg"])
    deviation = np.max(np.abs(np.radians(theirs[:, 0]) - ours["heading"]))
    print(f"swap with a 0.5 s autopilot: ecos vs cosim heading deviation {deviation:.3g} rad")
    assert deviation < 1e-9


def test_cli_exports_and_runs_an_ssp(fmus, tmp_path):
    archive = tmp_path / "steering.ssp"
    assert cli.main(["export-ssp", "steering_step", "--variant", "8 s", "--fmus", str(fmus),
                     "--out", str(archive)]) == 0
    assert cli.main(["run", str(archive), "--out", str(tmp_path / "run"), "-q", "--no-plots"]) == 0
    assert cli.main(["export-ssp", "steering_step", "--variant", "9 s", "--fmus", str(fmus)]) == 2


def test_a_broken_archive_is_refused_with_its_name(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_bytes(b"not a zip")
    with pytest.raises(scenario_mod.ScenarioError, match="bad.ssp"):
        ssp.load(bad)
    evil = tmp_path / "evil.ssp"
    with zipfile.ZipFile(evil, "w") as z:
        z.writestr("../outside.txt", "x")
    with pytest.raises(scenario_mod.ScenarioError, match="outside"):
        ssp.load(evil, work_dir=tmp_path / "work")
    assert not (tmp_path / "outside.txt").exists()


# ----------------------------------------------------------------------------- review fixes

def _own_fmus(fmus, folder):
    folder.mkdir()
    for fmu in fmus.glob("*.fmu"):
        shutil.copyfile(fmu, folder / fmu.name)
    return folder


def test_two_fmus_with_one_file_name_are_kept_apart(fmus, tmp_path):
    from cosim.core import model_description
    alt = tmp_path / "alt"
    alt.mkdir()
    shutil.copyfile(fmus / "Disturbances.fmu", alt / "ShipPlant.fmu")  # another model, the same file name
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    data = sc.model_dump(mode="python", by_alias=True, exclude={"source"})
    data["stop_time"] = 20.0
    data["components"]["disturbances"]["fmu"] = str(alt / "ShipPlant.fmu")
    sc = scenario_mod.from_dict(data, "two ShipPlant.fmu", sc.source)
    archive, _ = ssp.export(sc, fmus, tmp_path / "two.ssp")
    names = set(zipfile.ZipFile(archive).namelist())
    first = sc.order[0] if sc.order else next(iter(sc.components))
    clashing = "disturbances" if first == "ship" else "ship"  # the second one met is renamed
    assert {"resources/ShipPlant.fmu", f"resources/{clashing}.fmu"} <= names
    back = ssp.load(archive, work_dir=tmp_path / "unpacked")
    models = {c: model_description.read(back.components[c].fmu).model_name for c in ("ship", "disturbances")}
    assert models == {"ship": model_description.read(fmus / "ShipPlant.fmu").model_name,
                      "disturbances": model_description.read(fmus / "Disturbances.fmu").model_name}
    assert models["ship"] != models["disturbances"]
    ours = read_csv(simulation.run(sc, fmus=fmus, out=tmp_path / "ours").result_csv)
    again = read_csv(simulation.run(back, out=tmp_path / "back").result_csv)
    assert np.array_equal(again["ship.heading"], ours["ship.heading"])


def test_an_archive_onto_a_component_fmu_is_refused(fmus, tmp_path):
    own = _own_fmus(fmus, tmp_path / "fmus")
    before = (own / "ShipPlant.fmu").read_bytes()
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml")
    with pytest.raises(scenario_mod.ScenarioError, match=r"ShipPlant.fmu: is the FMU of component 'ship'"):
        ssp.export(sc, own, own / "ShipPlant.fmu")
    assert (own / "ShipPlant.fmu").read_bytes() == before


def test_unpacked_archives_do_not_outlive_their_use(fmus, tmp_path, monkeypatch):
    import subprocess
    import sys
    import tempfile
    sc = scenario_mod.load(REPO / "scenarios" / "course_change.toml").model_copy(update={"stop_time": 10.0})
    archive, _ = ssp.export(sc, fmus, tmp_path / "cc.ssp")
    temp = tmp_path / "tmp"
    temp.mkdir()
    # a library caller without work_dir: the folder lasts until the interpreter exits
    script = ("import sys; from cosim.interop import ssp; sc = ssp.load(sys.argv[1]); "
              "from pathlib import Path; print(Path(sc.components['ship'].fmu).parent.parent); "
              "assert Path(sc.components['ship'].fmu).is_file()")
    done = subprocess.run([sys.executable, "-c", script, str(archive)], capture_output=True, text=True,
                          cwd=REPO, env={**__import__("os").environ, "TMPDIR": str(temp)})
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()).name.startswith("cosim_ssp_") and not Path(done.stdout.strip()).exists()
    # a failed load removes it at once; nfad run removes it after the run
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    with pytest.raises(scenario_mod.ScenarioError):
        ssp.load(archive, stop_time=0.05)  # not a whole number of steps
    assert list(temp.glob("cosim_ssp_*")) == []
    assert cli.main(["run", str(archive), "--out", str(tmp_path / "run"), "-q", "--no-plots"]) == 0
    assert list(temp.glob("cosim_ssp_*")) == []
    with ssp.loaded(archive) as loaded:
        folder = Path(loaded.components["ship"].fmu).parent.parent
        assert folder.is_dir()
    assert not folder.exists()
    kept = ssp.load(archive, work_dir=tmp_path / "work")  # the caller's folder is kept
    assert Path(kept.components["ship"].fmu).is_file() and (tmp_path / "work" / "SystemStructure.ssd").is_file()


def test_nfad_export_refuses_the_summed_swap_with_the_reason_and_writes_nothing(fmus, tmp_path, capsys):
    """swap_summed's 'the master adds the noise' sums two outputs into the autopilot's
    input: SSP 1.0 and this OSP-IS export have no form for it (exit 2, the connection named)."""
    variant = ["--variant", "the master adds the noise", "--fmus", str(fmus)]
    assert cli.main(["export-ssp", "swap_summed", *variant, "--out", str(tmp_path / "s.ssp")]) == 2
    err = capsys.readouterr().err
    assert "connections[2] (ship.psi_deg + disturbances.heading_disturbance -> autopilot.heading_measured)" in err
    assert "SSP 1.0 connects one output to each input connector and has no sum block" in err
    assert cli.main(["export-osp", "swap_summed", *variant, "--out", str(tmp_path / "s_osp")]) == 2
    assert "not the Sum function" in capsys.readouterr().err
    assert not (tmp_path / "s.ssp").exists() and not (tmp_path / "s_osp" / "OspSystemStructure.xml").exists()
    assert cli.main(["export-ssp", "swap_summed", "--variant", "the ship adds the noise", "--fmus", str(fmus),
                     "--out", str(tmp_path / "ok.ssp")]) == 0  # the other variant has no sum
