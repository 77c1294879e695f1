"""The FMI cross-check export: fmpy's validator of vendor repositories accepts it, and a
cross-checker re-simulating each FMU from its _in.csv with its _ref.opt (as
fmpy.cross_check does) reproduces its _ref.csv (measured: bit for bit)."""
import shutil

import fmpy
import numpy as np
import pytest
from fmpy.cross_check import validate_result
from fmpy.util import read_csv, read_ref_opt_file

from cosim import cli
from cosim.interop import cross_check

pytestmark = pytest.mark.filterwarnings("ignore:Please import:DeprecationWarning")  # fmpy.cross_check
MODELS = ["ShipPlant", "Disturbances", "NfadAutopilot"]


@pytest.fixture(scope="module")
def repo(fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("xc")
    folders = cross_check.export(fmus, out)
    assert [f.name for f in folders] == MODELS
    return out


def model_dir(repo, model):
    (folder,) = (repo / "fmus" / "2.0" / "cs" / "linux64").glob(f"*/*/{model}")
    return folder


def test_fmpy_vendor_repo_validator_finds_no_problem(repo):
    count, problems = cross_check.validate(repo)
    assert problems == []
    assert count == 3


@pytest.mark.parametrize("model", MODELS)
def test_each_model_folder_has_the_files_the_rules_ask_for(repo, model):
    folder = model_dir(repo, model)
    tool, version = folder.parent.parent.name, folder.parent.name
    assert (tool, version) == ("PythonFMU", "0.7.0")  # from the FMU's generationTool
    files = {p.name for p in folder.iterdir()}
    assert files == {f"{model}.fmu", f"{model}_in.csv", f"{model}_ref.csv", f"{model}_ref.opt", "README.md"}
    for name in files:
        limit = 10e6 if name.endswith(".fmu") else 1e6
        assert (folder / name).stat().st_size < limit, name
    md = fmpy.read_model_description(str(folder / f"{model}.fmu"), validate=True)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    opt = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    assert (opt["StartTime"], opt["StopTime"], opt["StepSize"]) == (0.0, 100.0, 0.1)
    assert float(md.defaultExperiment.stepSize) == opt["StepSize"]  # what fmpy's cross-check steps with
    header = (folder / f"{model}_in.csv").read_text().splitlines()[0]
    assert header == ",".join(f'"{n}"' for n in ["time"] + inputs)  # every input, quoted, in order
    ref = read_csv(str(folder / f"{model}_ref.csv"))
    assert set(ref.dtype.names[1:]) <= outputs and len(ref.dtype.names) - 1 <= 10
    assert ref["time"][0] == opt["StartTime"] and ref["time"][-1] == opt["StopTime"]
    assert len(ref) <= 1000 and opt["OutputIntervalLength"] == 0.2
    assert all(np.ptp(ref[n]) > 0 for n in ref.dtype.names[1:3])  # the inputs excite the model
    readme = (folder / "README.md").read_text()
    assert md.guid in readme and "requirements.txt" in readme


@pytest.mark.parametrize("model", MODELS)
def test_resimulating_from_the_input_file_reproduces_the_reference(repo, model):
    """What fmpy.cross_check's runner does: simulate_fmu with step_size and stop_time from
    the options, the input file, the reference's variables."""
    folder = model_dir(repo, model)
    opt = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    reference = read_csv(str(folder / f"{model}_ref.csv"))
    result = fmpy.simulate_fmu(str(folder / f"{model}.fmu"), validate=False, step_size=opt["StepSize"],
                               stop_time=opt["StopTime"], input=read_csv(str(folder / f"{model}_in.csv")),
                               output=list(reference.dtype.names[1:]))
    assert validate_result(result, reference, opt["StartTime"], opt["StopTime"]) is None
    every = round(opt["OutputIntervalLength"] / opt["StepSize"])
    assert np.array_equal(result["time"][::every], reference["time"])
    for name in reference.dtype.names[1:]:
        deviation = np.max(np.abs(result[name][::every] - reference[name]))
        assert deviation <= 1e-12 * max(1.0, np.max(np.abs(reference[name]))), (model, name, deviation)


def test_the_validator_would_report_a_broken_submission(repo, tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(repo, broken)
    folder = model_dir(broken, "ShipPlant")
    opt = folder / "ShipPlant_ref.opt"
    opt.write_text("\n".join(line for line in opt.read_text().splitlines() if not line.startswith("RelTol")))
    ref = folder / "ShipPlant_ref.csv"
    lines = ref.read_text().splitlines()
    ref.write_text("\n".join([lines[0] + ',"not_a_variable"'] + [line + ",0.0" for line in lines[1:]]))
    count, problems = cross_check.validate(broken)
    assert count == 3 and len(problems) == 2
    assert "ShipPlant_ref.opt" in problems[0] and "RelTol" in problems[0]
    assert "ShipPlant_ref.csv" in problems[1] and "not_a_variable" in problems[1]


def test_cli_exports_and_validates(fmus, tmp_path, capsys):
    out = tmp_path / "xc"
    assert cli.main(["export-cross-check", "--out", str(out), "--fmus", str(fmus), "--model", "ShipPlant"]) == 0
    assert "0 problems in 1 FMUs" in capsys.readouterr().out
    assert (model_dir(out, "ShipPlant") / "ShipPlant_ref.csv").is_file()
    assert cli.main(["export-cross-check", "--out", str(out), "--fmus", str(tmp_path / "none")]) == 2
    assert "no such FMU" in capsys.readouterr().err


def test_fmpy_cross_check_runner_passes_every_fmu(repo, tmp_path):
    """fmpy.cross_check's own runner (python -m fmpy.cross_check --simulate, without
    --result_dir, which needs plotly for its plots): every FMU valid and 100 % in the band."""
    from fmpy.cross_check.cross_check import cross_check as run_cross_check

    def simulate(options):  # as fmpy/cross_check/__main__.py: step_size, stop_time, input file
        signals = read_csv(options["input_filename"]) if "input_filename" in options else None
        return fmpy.simulate_fmu(filename=options["fmu_filename"], validate=False, step_size=options["step_size"],
                                 stop_time=options["stop_time"], input=signals,
                                 output=options["output_variable_names"])
    report = tmp_path / "report.html"
    run_cross_check(fmus_dir=str(repo / "fmus"), report=str(report), result_dir=None, simulate=simulate,
                    tool_name="FMPy", tool_version=fmpy.__version__, skip=lambda options: False, readme=None)
    html = report.read_text()
    assert html.count("<tr><td>") == 3
    assert html.count(">100 %<") == 3 and html.count("label label-danger") == 0
