"""Untrusted SSP input: a zip bomb inside an .ssp archive is refused before anything is
unpacked, naming the entry; an SSD with an external entity or an entity-amplification bomb
is refused as not XML (and the entity's file is never read into the scenario)."""
import zipfile

import pytest

from cosim.errors import ScenarioError
from cosim.interop import ssp
from tests.support.archives import with_bomb
from tests.support.cli import nfad

SSD_HEAD = '<?xml version="1.0"?>\n'
SSD_ROOT = ('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'version="1.0" name="{name}"><ssd:System name="s">{text}</ssd:System></ssd:SystemStructureDescription>')
LAUGHS = "".join(f' <!ENTITY lol{i} "{("&lol" + str(i - 1) + ";") * 10}">\n' for i in range(1, 10))


def ssp_with_bomb(tmp_path):
    """A tiny .ssp (an SSD with an empty System) and the same with a zip bomb added."""
    plain = tmp_path / "plain.ssp"
    with zipfile.ZipFile(plain, "w") as z:
        z.writestr("SystemStructure.ssd", SSD_HEAD + SSD_ROOT.format(name="s", text=""))
    return plain, with_bomb(plain, tmp_path / "bomb.ssp")


def test_a_zip_bomb_inside_an_ssp_archive_is_refused_before_anything_is_unpacked(tmp_path):
    _, bomb = ssp_with_bomb(tmp_path)
    work = tmp_path / "work"
    with pytest.raises(ScenarioError) as error:
        ssp.load(bomb, work_dir=work)
    assert str(bomb) in str(error.value) and "'resources/bomb.bin'" in str(error.value)
    assert "nothing was unpacked" in str(error.value)
    assert not any(work.iterdir())


def test_nfad_run_of_a_zip_bomb_exits_2_naming_the_entry_and_max_unpacked_sets_the_limit(tmp_path):
    plain, bomb = ssp_with_bomb(tmp_path)
    code, _, err = nfad("run", bomb, "--out", tmp_path / "out", cwd=tmp_path)
    assert code == 2 and "resources/bomb.bin" in err and "zip bomb" in err, err
    code, _, err = nfad("--max-unpacked", "100", "run", plain, "--out", tmp_path / "out", cwd=tmp_path)
    assert code == 2 and "more than the limit of 100 bytes" in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("doctype, name, text, said", [
    ('<!DOCTYPE s [ <!ENTITY xxe SYSTEM "file:///etc/passwd"> ]>\n', "&xxe;", "", "external entity"),
    ('<!DOCTYPE s [ <!ENTITY xxe SYSTEM "file:///etc/passwd"> ]>\n', "s", "&xxe;", "not XML"),
    (f'<!DOCTYPE s [\n <!ENTITY lol0 "lollollollollollollollollollol">\n{LAUGHS}]>\n', "&lol9;", "", "amplification"),
])
def test_an_ssd_with_an_xml_attack_is_refused_as_not_xml(tmp_path, doctype, name, text, said):
    ssd = tmp_path / "SystemStructure.ssd"
    ssd.write_text(SSD_HEAD + doctype + SSD_ROOT.format(name=name, text=text))
    with pytest.raises(ScenarioError) as error:
        ssp.load(ssd, step=0.1, stop_time=1.0)
    assert str(ssd) in str(error.value) and said in str(error.value)
    assert "root:" not in str(error.value)
