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
