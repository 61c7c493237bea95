"""Case files of any planar tree: [[masses]] and every class of bad tree, each a one-line error."""
import subprocess
import sys

import pytest

from validate.case import CaseError, load_case

from .conftest import ROOT, TBEAM

LFRAME = ROOT / "cases" / "lframe.toml"
YTREE = ROOT / "cases" / "ytree.toml"


def test_shipped_tree_cases_load():
    lf = load_case(LFRAME)
    assert [b.name for b in lf.beams] == ["beam1", "beam2"]
    assert [(m.beam, m.mass, m.rotary_inertia) for m in lf.masses] == [("beam2", 0.02, 0.0)]
    yt = load_case(YTREE)
    assert len(yt.beams) == 4 and {b.start for b in yt.beams} == {"base", "trunk.end", "upper.end"}
    assert [(m.at, m.mass, m.rotary_inertia) for m in yt.masses] == [("upper.end", 0.01, 5e-7), ("twig.end", 0.005, 0.0)]


def test_masses_at_one_end_add_up():
    from validate.case.topology import end_masses

    c = load_case(LFRAME, ['masses=[{at = "beam2.end", mass = 0.02}, {at = "beam2.end", mass = 0.01, '
                           'rotary_inertia = 1e-6}, {at = "beam1.end", mass = 0.5}]'])
    m, J = end_masses(c.beams, c.masses)
    assert m == [0.5, pytest.approx(0.03)] and J == [0.0, 1e-6]


@pytest.mark.parametrize("path, override, words", [
    # a cycle: beam 1 starts at the end of beam 2, which starts at the end of beam 1
    (TBEAM, ["beams.0.start=beam2.end"], ["beams.0.start", "cycle", "a tree of beams"]),
    (TBEAM, ["beams.2.name=beam2"], ["beams.2.name", "'beam2'", "not used by another beam"]),
    (TBEAM, ["beams.2.start=beam9.end"], ["beams.2.start", "beam9.end", "existing beam"]),
    (TBEAM, ["beams.2.start=beam1"], ["beams.2.start", "'beam1'", "'base', '<beam>.end' or '<beam>@<s>'"]),
    (LFRAME, ['masses.0.at=beam7.end'], ["masses.0.at", "beam7.end", "existing beam (beam1, beam2)"]),
    (LFRAME, ['masses.0.at=base'], ["masses.0.at", "'base'", "'<beam>.end'"]),
    (TBEAM, ["beams.1.length=0"], ["beams.1.length", "0.0", "positive"]),
    # two beams leaving the junction in the same direction ...
    (TBEAM, ["beams.2.direction_deg=-90"], ["beams.2.direction_deg", "beam3 and beam2", "same direction",
                                            "'beam1.end'"]),
    # ... the same modulo 360 deg ...
    (TBEAM, ["beams.2.direction_deg=270"], ["same direction", "'beam1.end'"]),
    # ... a child folded back onto its parent ...
    (TBEAM, ["beams.2.direction_deg=180"], ["beams.2.direction_deg", "beam1 (backwards)", "same direction"]),
    # ... and two beams from the base along one line
    (TBEAM, ["beams.2.start=base", "beams.2.direction_deg=0"], ["beam3 and beam1", "'base'", "same direction"]),
    (LFRAME, ["masses.0.mass=-0.01"], ["masses.0.mass", "-0.01", ">= 0"]),
    (LFRAME, ["masses.0.rotary_inertia=-1e-6"], ["masses.0.rotary_inertia", "-1e-06", ">= 0"]),
    (LFRAME, ["masses.0.radius=0.01"], ["masses.0.radius", "unknown key"]),
])
def test_bad_trees(path, override, words):
    with pytest.raises(CaseError) as e:
        load_case(path, override)
    msg = str(e.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


@pytest.mark.parametrize("override", ["masses.0.mass=-1", "beams.1.direction_deg=180", "beams.1.name=beam1"])
def test_cli_bad_tree_is_one_line_exit_2(override):
    r = subprocess.run([sys.executable, "-m", "validate.cli", "modal", str(LFRAME), "--set", override],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and str(LFRAME) in r.stderr
