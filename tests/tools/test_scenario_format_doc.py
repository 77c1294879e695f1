"""tools/scenario_format_doc.py: docs/scenario-format.md documents every key of the scenario
models (type, default, meaning, example) and is the tool's current output."""
import tomllib

from pydantic import Field

from cosim.core import scenario as sc
from tools import scenario_format_doc as doc


def test_every_key_of_the_scenario_models_is_documented_and_no_entry_is_stale():
    assert doc.problems() == []


def test_docs_scenario_format_md_is_the_tools_current_output():
    assert doc.OUT.read_text() == doc.render(), "run python tools/scenario_format_doc.py"


def test_a_key_added_to_a_model_is_reported_undocumented(monkeypatch):
    class Steering(sc.Steering):
        slew_limit: float = Field(1.0)
    monkeypatch.setattr(doc, "SECTIONS", [("[steering]", Steering, "steering")])
    monkeypatch.setattr(doc, "KEYS", {k: v for k, v in doc.KEYS.items() if k.startswith("Steering.")} |
                        {"Steering.gone": ("an old key", "gone = 1")})
    assert doc.problems() == [
        "undocumented key Steering.slew_limit (add it to KEYS in tools/scenario_format_doc.py)",
        "stale entry Steering.gone in KEYS: the models have no such key"]


def test_every_example_is_valid_toml_using_its_key():
    for name, (_, example) in doc.KEYS.items():
        data = tomllib.loads(example)
        key = name.split(".", 1)[1]
        assert key in example, name
        assert data, name


def test_the_document_shows_types_and_defaults_from_the_models():
    text = doc.OUT.read_text()
    assert '| `algorithm` | "jacobi" or "gauss_seidel" | `"jacobi"` |' in text
    assert "| `stop_time` | number | required |" in text
    assert "| `decimation` | integer | `1` |" in text
    assert "| `course_keeping` | `heading`, `rudder` |" in text


def test_a_metric_key_without_a_meaning_is_reported_undocumented(monkeypatch):
    monkeypatch.setattr(doc, "METRIC_KEY_TEXT", {k: v for k, v in doc.METRIC_KEY_TEXT.items() if k != "updates"})
    assert doc.problems() == [
        "undocumented metric key updates (add it to METRIC_KEY_TEXT in tools/scenario_format_doc.py)"]
    assert "(undocumented)" not in doc.OUT.read_text()
