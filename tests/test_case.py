"""Case files: loading, overrides and one test per class of bad input."""
import subprocess
import sys
from pathlib import Path

import pytest

from validate.case import CaseError, load_case, tee_roles

from .conftest import TBEAM


def write_variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    text = TBEAM.read_text()
    assert old in text, old
    p = tmp_path / "variant.toml"
    p.write_text(text.replace(old, new, count))
    return p


def test_loads_the_paper_case(tbeam_case):
    c = tbeam_case
    assert [b.name for b in c.beams] == ["beam1", "beam2", "beam3"]
    assert [b.length for b in c.beams] == [0.3, 0.3, 0.2]
    b1 = c.beams[0]
    assert b1.rhoA == pytest.approx(7850 * 0.012 * 0.002)
    assert b1.EI == pytest.approx(200e9 * 0.012 * 0.002**3 / 12)
    assert c.damping.c == 0.02
    assert c.excitation.w0[-1] == 0.0008 and 32.34 in c.excitation.omega
    assert c.response.beam == "beam2"
    assert len(c.reference.frequencies_gmm) == len(c.reference.frequencies_fem) == 8
    roles = tee_roles(c)
    assert roles.order == (0, 1, 2)


def test_dataclasses_are_frozen(tbeam_case):
    with pytest.raises(Exception):
        tbeam_case.beams[0].length = 1.0


def test_set_overrides(tbeam_case):
    c = load_case(TBEAM, ["beams.1.length=0.35", "damping.c=0.01"])
    assert c.beams[1].length == 0.35 and c.damping.c == 0.01
    assert c.hash() != tbeam_case.hash()
    assert load_case(TBEAM).hash() == tbeam_case.hash()


@pytest.mark.parametrize("override, words", [
    (["beams.1.length=0"], ["beams.1.length", "0.0", "positive"]),
    (["materials.steel.E=-2e11"], ["materials.steel.E", "-2", "positive"]),
    (["beams.0.length=abc"], ["beams.0.length", "'abc'", "a number"]),
    (["damping.cc=1"], ["damping.cc", "unknown key", "c, model"]),
    (["beams.7.length=1"], ["beams.7", "index", "0..2"]),
    (["beams.2.start=beam9.end"], ["beams.2.start", "beam9.end", "existing beam"]),
    (["beams.2.material=gold"], ["beams.2.material", "gold", "steel"]),
    (["damping.c"], ["damping.c", "KEY=VALUE"]),
    (["thresholds.freq_re_pct=1"], ["thresholds.freq_re_pct", "unknown threshold"]),
])
def test_bad_overrides(override, words):
    with pytest.raises(CaseError) as e:
        load_case(TBEAM, override)
    msg = str(e.value)
    assert msg.startswith(str(TBEAM)) and "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_missing_key(tmp_path):
    p = write_variant(tmp_path, 'length = 0.2\n', '')
    with pytest.raises(CaseError, match=r"beams\.2\.length: missing; expected this key"):
        load_case(p)


def test_unknown_top_level_table(tmp_path):
    p = write_variant(tmp_path, "[gmm]\n", "[gmmm]\nmodes = 3\n[gmm]\n")
    with pytest.raises(CaseError, match=r"gmmm: unknown key"):
        load_case(p)


def test_wrong_type_list(tmp_path):
    p = write_variant(tmp_path, "w0 = [0.0002, 0.0004, 0.0006, 0.0008]", 'w0 = "big"')
    with pytest.raises(CaseError, match=r"excitation\.w0: found 'big'; expected a list of numbers"):
        load_case(p)


def test_nonpositive_density(tmp_path):
    p = write_variant(tmp_path, "density = 7850.0", "density = 0")
    with pytest.raises(CaseError, match=r"materials\.steel\.density: found 0\.0; expected a positive number"):
        load_case(p)


def test_toml_syntax_error(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[case\nname = 1\n")
    with pytest.raises(CaseError, match=r"broken\.toml: TOML syntax error"):
        load_case(p)


def test_unsupported_topology_for_gmm():
    """An L-shape (beam 3 removed by pointing it at the base) loads but is not a T."""
    c = load_case(TBEAM, ["beams.2.start=base"])
    with pytest.raises(CaseError, match="not supported yet"):
        tee_roles(c)
    c = load_case(TBEAM, ["beams.2.direction_deg=45"])
    with pytest.raises(CaseError, match="not supported yet"):
        tee_roles(c)


def test_cycle_is_rejected():
    with pytest.raises(CaseError, match="cycle"):
        load_case(TBEAM, ["beams.0.start=beam2.end"])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "validate.cli", *args], capture_output=True, text=True)


def test_cli_user_error_is_one_line_exit_2():
    r = _cli("modal", str(TBEAM), "--set", "beams.1.length=-0.3")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "beams.1.length" in lines[0] and "positive" in lines[0]


def test_cli_topology_error_is_one_line():
    """Any tree is accepted now; a geometrically impossible one (beams 2 and 3 on top of each
    other) is the one-line error."""
    r = _cli("modal", str(TBEAM), "--set", "beams.2.direction_deg=-90")
    assert r.returncode == 2 and "same direction" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_cli_missing_file():
    r = _cli("modal", "no/such/case.toml")
    assert r.returncode == 2 and "cannot read" in r.stderr and "Traceback" not in r.stderr


def test_case_reference_lists_every_table_of_the_shipped_cases():
    """cases/README.md, the schema reference, names every table and key group a shipped case uses."""
    import tomllib

    root = Path(__file__).resolve().parents[1] / "cases"
    doc = (root / "README.md").read_text()
    for path in sorted(root.glob("*.toml")):
        data = tomllib.loads(path.read_text())
        for table, value in data.items():
            name = f"[[{table}]]" if isinstance(value, list) else f"[{table}]"
            if table in ("materials", "sections"):
                name = f"[{table}.<name>]"
            assert name in doc, f"{path.name}: {name} not in cases/README.md"
            sub = value[0] if isinstance(value, list) else value
            for key in sub if table in ("excitation", "slewing") else ():
                if isinstance(sub[key], dict) or isinstance(sub[key], list) and isinstance(sub[key][0], dict):
                    assert f"{table}.{key}" in doc, f"{path.name}: {table}.{key} not in cases/README.md"
