"""A beam starting at an interior point of another (``start = "<beam>@<s>"``): the case reader
splits the carrying beam there, the GMM and the FE see a junction of collinear segments, and
the products name the case file's beams. The shipped F-tree (cases/ftree.toml) has its middle
arm at ``post@0.25``; the same frame with the post split by hand is its reference."""
import re

import numpy as np
import pytest

from fem.modal import fem_modal
from gmm.modes import modes_from_case
from validate.case import CaseError, load_case
from validate.cli import main

from .conftest import ROOT

FTREE = ROOT / "cases" / "ftree.toml"


def hand_split(tmp_path):
    """cases/ftree.toml with the post written as two beams meeting at the middle arm."""
    text = FTREE.read_text()
    post = re.search(r'\[\[beams\]\]\nname = "post".*?\n\n', text, re.S).group(0)
    split = post.replace('name = "post"', 'name = "post_lower"').replace("length = 0.4", "length = 0.25") + \
        post.replace('name = "post"', 'name = "post_upper"').replace("length = 0.4", "length = 0.15") \
            .replace('start = "base"', 'start = "post_lower.end"')
    text = text.replace(post, split).replace('start = "post@0.25"', 'start = "post_lower.end"') \
        .replace('start = "post.end"', 'start = "post_upper.end"')
    path = tmp_path / "ftree_split.toml"
    path.write_text(text)
    return load_case(path)


def test_shipped_ftree_has_the_arm_at_an_interior_point():
    case = load_case(FTREE)
    assert case.user_beams == ("post", "arm_mid", "arm_top")
    assert [b.name for b in case.beams] == ["post#1", "post", "arm_mid", "arm_top"]
    assert case.parts == {"post": (("post#1", 0.0), ("post", 0.25))}
    assert case.beam("arm_mid").start == "post#1.end" and case.beam("arm_top").start == "post.end"
    assert case.user_beam("post#1") == ("post", 0.0) and case.user_beam("arm_top") == ("arm_top", 0.0)


def test_interior_junction_equals_the_hand_split_frame(tmp_path):
    """The global modes of the F-tree with the arm at post@0.25 (and at post@62.5 %) are those of
    the hand-split frame: the frequencies to 1e-9 (measured: to round-off), and so are the
    ANCF model's (the same nodes: a segment end is a node)."""
    ref = hand_split(tmp_path)
    w_ref = modes_from_case(ref, 8).omega
    for at in ("0.25", "62.5%"):
        case = load_case(FTREE, [f'beams.1.start="post@{at}"'])
        w = modes_from_case(case, 8).omega
        assert np.max(np.abs(w / w_ref - 1)) < 1e-9, (at, w / w_ref - 1)
    fe, fe_ref = fem_modal(load_case(FTREE), n_modes=6), fem_modal(ref, n_modes=6)
    assert np.max(np.abs(fe.omega / fe_ref.omega - 1)) < 1e-9


def test_elements_per_beam_are_the_case_files_beams():
    """``[fem] elements_per_beam`` counts per beam of the case file; a split beam shares its count
    among its segments by length, and the command line names the case file's beams."""
    case = load_case(FTREE, ["fem.elements_per_beam=[16, 8, 8]"])
    from fem.mesh import element_counts

    counts = element_counts(case, case.fem)
    assert counts == (10, 6, 8, 8)                         # 16 x 0.25/0.4 and 16 x 0.15/0.4, rounded up
    assert case.per_user_beam(dict(zip([b.name for b in case.beams], counts))) == {"post": 16, "arm_mid": 8,
                                                                                  "arm_top": 8}


def test_fem_modal_names_the_case_files_beams(capsys):
    assert main(["fem-modal", str(FTREE), "--modes", "2"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert "post 22, arm_mid 8, arm_top 11 elements" in head and "#" not in head


@pytest.mark.parametrize("start, words", [
    ("post@0", "0 < s < 0.4 m"), ("post@0.4", "0 < s < 0.4 m"), ("post@100%", "0 < s < 0.4 m"),
    ("post@x", "an arc length in m or a percentage"), ("mast@0.1", "naming an existing beam (post, arm_mid, arm_top)"),
])
def test_a_bad_interior_point_is_one_line(start, words):
    with pytest.raises(CaseError) as err:
        load_case(FTREE, [f'beams.1.start="{start}"'])
    text = str(err.value)
    assert "beams.1.start" in text and words in text and "\n" not in text


def test_an_arm_along_the_post_is_rejected():
    """An arm leaving post@0.25 along the post (or back down it) would lie on the post."""
    for deg in ("90", "-90"):
        with pytest.raises(CaseError, match="same direction"):
            load_case(FTREE, [f"beams.1.direction_deg={deg}"])
