"""tools/readme_figures.py: the README's generated blocks are marked and parse; a block's
generator makes its table from a real (small) run."""
import pytest

from tests.support import REPO
from tests.support.scenarios import ship_alone_dict, write_toml
from tools import readme_figures as rf


def test_the_readme_has_every_block_and_its_markers_parse():
    found = rf.blocks((REPO / "README.md").read_text())
    assert set(rf.BLOCKS) <= set(found)


@pytest.mark.parametrize("text, said", [
    ("<!-- readme_figures:a -->\nx\n", "no closing"),
    ("<!-- /readme_figures:a -->\n<!-- readme_figures:a -->\n", "no closing"),
    ("<!-- readme_figures:a -->\n<!-- readme_figures:b -->\n<!-- /readme_figures:b -->\n<!-- /readme_figures:a -->",
     "opens inside"),
    ("<!-- readme_figures:a -->\n<!-- /readme_figures:a -->\n<!-- /readme_figures:z -->", "without an opening"),
])
def test_broken_markers_are_refused_naming_the_block(text, said):
    with pytest.raises(ValueError, match=said):
        rf.blocks(text)


def test_replace_rewrites_only_the_blocks_body():
    text = "a\n<!-- readme_figures:t -->\nold\n<!-- /readme_figures:t -->\nb\n"
    new = rf.replace(text, "t", "new")
    assert new == "a\n<!-- readme_figures:t -->\nnew\n<!-- /readme_figures:t -->\nb\n"
    assert rf.replace(new, "t", "new") == new  # idempotent


def test_the_run_times_block_comes_from_a_real_run(tmp_path, fmus_dir):
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    write_toml(scenarios / "tiny.toml", ship_alone_dict(stop_time=2.0))
    run = rf.run_scenario("tiny", fmus_dir, tmp_path / "out", scenarios=scenarios)
    assert run["rows"] == 21 and run["wall_s"] > 0 and run["exit"] == 0
    block = rf.run_times_block([run], "test machine")
    assert f"| `tiny` | {run['wall_s']:.1f} s | 21 |" in block and "test machine" in block


def test_the_scenarios_block_takes_its_figures_from_the_runs_metrics(tmp_path):
    ck = {"J_deg2": 4466.6, "steering_operations": 126.0, "overshoot_deg": 2.0, "settling_time_s": 201.8,
          "rudder_travel_rad": 4.4}
    tc = {"tactical_diameter_L": 3.891, "advance_L": 2.887, "transfer_L": 2.037}
    zz = {"first_overshoot_deg": 2.886, "second_overshoot_deg": 3.377}
    po = {"residual_yaw_rate_deg_s": 0.0002, "residual_sign": 0.0}
    (tmp_path / "swap.table.csv").write_text("case,heading_max_deviation\nour FMUs,\nC ship,2.94e-07\nC PID,2.95e-07\n")
    runs = {
        "course_change": (None, tmp_path, {None: {"course_keeping": ck}}),
        "controller_comparison": (None, tmp_path, {k: {"course_keeping": ck} for k in ("pid", "nfad")}),
        "turning_circle": (None, tmp_path, {"starboard": {"turning_circle": tc}, "port": {"turning_circle": tc}}),
        "zigzag": (None, tmp_path, {"10/10": {"zigzag": zz}, "20/20": {"zigzag": zz}}),
        "pullout": (None, tmp_path, {"starboard": {"pullout": po}, "port": {"pullout": dict(po, residual_sign=1.0)}}),
        "sea_states": (None, tmp_path, {str(k): {"course_keeping": dict(ck, J_deg2=4000.0 + k)} for k in range(10)}),
        "swap": (None, tmp_path, {}),
    }
    block = rf.scenarios_block(runs)
    assert "J 4467 deg², 126 steering operations, overshoot 2.0 deg, inside +-2 deg after 202 s" in block
    assert "tactical diameter 3.89 L / 3.89 L, advance 2.89 L, transfer 2.04 L" in block
    assert "10/10: overshoots 2.9 / 3.4 deg" in block
    assert "not directionally stable" in block  # one side keeps turning
    assert "J 4000 deg² (0) to 4009 deg² (9)" in block
    assert "heading within 2.9e-07 rad of our FMUs" in block  # the largest of the cases
    assert len(block.splitlines()) == 2 + len(rf.SCENARIO_ROWS)
