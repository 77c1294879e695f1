"""cosim.study.run_study: an FMU's refusal of a variant's value names the variant; Ctrl-C
names the variant that was running, its partial CSV and the variants that finished."""
from __future__ import annotations

from pathlib import Path

import pytest

from cosim import study
from cosim.errors import ScenarioError
from tests.support.scenarios import build_scenario, ship_alone_dict


def two_variants(broken: dict | None = None):
    data = ship_alone_dict(stop_time=2.0)
    data["variants"] = [{"label": "fine"}, {"label": "broken", "parameters": broken or {"ship.K": 0.08}}]
    return build_scenario(data, "/somewhere/two.toml", Path("/somewhere/two.toml"))


def test_an_fmus_refusal_of_a_variants_value_names_the_variant(tmp_path, fmus_dir):
    with pytest.raises(ScenarioError) as info:
        study.run_study(two_variants({"ship.T": -1.0}), fmus_dir, tmp_path / "out", plots=False)
    text = str(info.value)
    assert text.startswith("/somewhere/two.toml: variant 'broken': ") and "T = -1" in text, text


def test_ctrl_c_in_a_study_names_the_running_variant_its_partial_csv_and_the_finished_ones(tmp_path, fmus_dir):
    def progress(label, total):
        def update(*_):
            if label == "broken":
                raise KeyboardInterrupt
        return update
    with pytest.raises(study.StudyInterrupted) as info:
        study.run_study(two_variants(), fmus_dir, tmp_path / "out", progress=progress, plots=False)
    stop = info.value
    assert stop.label == "broken" and stop.done == ["fine"]
    assert stop.sim.result_csv.exists() and stop.sim.result_csv.parent.name == "ship_alone_broken"
    assert isinstance(stop, KeyboardInterrupt)  # the CLI's exit 130 whatever catches it
