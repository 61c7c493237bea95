"""A six-beam tree (a four-beam junction and a second level, oblique angles, point masses) for
the tree tests, written as a case file so that every model reads it the way a user's file is read."""
from pathlib import Path

SIX_BEAMS = '''
[case]
name = "tree6"

[materials.steel]
E = 200e9
density = 7850.0
nu = 0.31

[sections.strip]
b = 0.012
h = 0.002

[sections.thin]
b = 0.012
h = 0.0015

[[beams]]
name = "trunk"
length = 0.3
material = "steel"
section = "strip"
start = "base"
direction_deg = 0.0

[[beams]]
name = "left"
length = 0.2
material = "steel"
section = "strip"
start = "trunk.end"
direction_deg = 45.0

[[beams]]
name = "right"
length = 0.15
material = "steel"
section = "thin"
start = "trunk.end"
direction_deg = -30.0

[[beams]]
name = "back"
length = 0.1
material = "steel"
section = "thin"
start = "trunk.end"
direction_deg = 120.0

[[beams]]
name = "left_twig"
length = 0.12
material = "steel"
section = "thin"
start = "left.end"
direction_deg = 135.0

[[beams]]
name = "right_twig"
length = 0.1
material = "steel"
section = "thin"
start = "right.end"
direction_deg = -130.0

[[masses]]
at = "trunk.end"
mass = 0.01
rotary_inertia = 1e-6

[[masses]]
at = "left_twig.end"
mass = 0.004

[damping]
c = 0.02

[excitation]
along = "trunk"

[response]
beam = "left_twig"

[gmm]
modes = 8
'''


def six_beam_case(tmp_path: Path) -> Path:
    p = tmp_path / "tree6.toml"
    p.write_text(SIX_BEAMS)
    return p


def chain_case(path: Path, beams: int, length: float = 0.01, kink_deg: float = 0.0, h: float = 0.0005) -> Path:
    """A chain of ``beams`` steel beams of ``length`` each, every one from the end of the one
    before; every second beam turned by ``kink_deg`` (0: one straight cantilever of beams x
    length). A structure whose size is the number of beams, for the GMM's limits."""
    text = [f'[case]\nname = "chain{beams}"\n\n[materials.steel]\nE = 200e9\ndensity = 7850.0\n\n'
            f'[sections.strip]\nb = 0.012\nh = {h!r}\n']
    for i in range(beams):
        start = "base" if i == 0 else f"b{i - 1}.end"
        text.append(f'[[beams]]\nname = "b{i}"\nlength = {length!r}\nmaterial = "steel"\nsection = "strip"\n'
                    f'start = "{start}"\ndirection_deg = {kink_deg if i % 2 else 0.0!r}\n')
    path.write_text("\n".join(text) + '\n[damping]\nc = 0.02\n')
    return path


if __name__ == "__main__":
    # python -m tests.tree_support chain BEAMS FILE [KINK_DEG]: the chain the README measures
    import sys

    _, kind, beams, file, *kink = sys.argv
    assert kind == "chain", "usage: python -m tests.tree_support chain BEAMS FILE [KINK_DEG]"
    chain_case(Path(file), int(beams), kink_deg=float(kink[0]) if kink else 0.0)
