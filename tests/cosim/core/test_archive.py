"""Untrusted archives: a zip bomb in an FMU or an SSP archive is refused by its declared sizes
before anything is unpacked, naming the entry; the limits are raised by environment variables."""
import zipfile

import pytest

from cosim.core import archive, model_description
from cosim.errors import FmuError, ScenarioError
from tests.support.archives import with_bomb


@pytest.fixture
def plain_fmu(fmus):
    return fmus / "thirdparty" / "PlainPidAutopilot.fmu"


def test_a_zip_bomb_inside_an_fmu_is_refused_when_it_is_read_naming_the_entry(plain_fmu, tmp_path):
    bomb = with_bomb(plain_fmu, tmp_path / "Bomb.fmu")
    assert bomb.stat().st_size < plain_fmu.stat().st_size + 1_000_000  # small on disk
    with pytest.raises(FmuError) as error:
        model_description.read(bomb)
    text = str(error.value)
    assert str(bomb) in text and "'resources/bomb.bin'" in text and "compression ratio" in text
    assert "NFAD_MAX_RATIO" in text


def test_extraction_refuses_a_zip_bomb_before_writing_anything(plain_fmu, tmp_path):
    bomb = with_bomb(plain_fmu, tmp_path / "Bomb.fmu")
    target = tmp_path / "unpacked"
    with pytest.raises(ScenarioError, match="bomb.bin"):
        archive.extract(bomb, target)
    assert not target.exists()


def test_the_ratio_limit_is_raised_by_nfad_max_ratio(plain_fmu, tmp_path, monkeypatch):
    bomb = with_bomb(plain_fmu, tmp_path / "Bomb.fmu")
    monkeypatch.setenv("NFAD_MAX_RATIO", "1e9")
    assert model_description.read(bomb).model_identifier == "PlainPidAutopilot"


def test_the_total_size_limit_names_the_largest_entry_and_is_set_by_nfad_max_unpacked(plain_fmu, monkeypatch):
    monkeypatch.setenv("NFAD_MAX_UNPACKED", "10k")
    with pytest.raises(FmuError) as error:
        model_description.read(plain_fmu)
    assert "more than the limit of 10 kiB" in str(error.value) and "largest entry" in str(error.value)
    monkeypatch.setenv("NFAD_MAX_UNPACKED", "1M")
    assert model_description.read(plain_fmu).model_identifier == "PlainPidAutopilot"


def test_a_limit_that_is_not_a_number_is_refused_in_the_users_words(plain_fmu, monkeypatch):
    monkeypatch.setenv("NFAD_MAX_UNPACKED", "lots")
    with pytest.raises(ScenarioError, match=r"\$NFAD_MAX_UNPACKED = 'lots': expected a number"):
        model_description.read(plain_fmu)


def test_the_projects_fmus_are_far_inside_the_default_limits(fmus):
    for fmu in sorted(fmus.glob("**/*.fmu")):
        with zipfile.ZipFile(fmu) as z:
            archive.check(z, str(fmu))
            worst = max(e.file_size / max(e.compress_size, 1) for e in z.infolist())
        assert worst < archive.MAX_RATIO / 10, fmu


def test_entries_outside_the_folder_are_refused(tmp_path):
    evil = tmp_path / "evil.fmu"
    with zipfile.ZipFile(evil, "w") as z:
        z.writestr("../outside.txt", "x")
    with pytest.raises(FmuError, match="outside the extraction folder: ../outside.txt"):
        model_description.read(evil)
