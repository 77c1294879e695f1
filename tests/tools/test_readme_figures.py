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
