"""The global mode method on general trees: the T unchanged, closed forms and limits of the
L-frame, the Wittrick-Williams count, orthogonality with point masses, frame invariance."""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from gmm.frequency import find_roots as tee_roots
from gmm.modes import compute_modes, modes_from_case
from gmm.structure import TeeStructure
from gmm.tree import TreeStructure
from gmm.treefreq import find_roots, mode_count
from validate.case import load_case

from .conftest import ROOT, TBEAM
from .tree_support import six_beam_case

LFRAME = ROOT / "cases" / "lframe.toml"
YTREE = ROOT / "cases" / "ytree.toml"

#: `gmmval modal cases/tbeam_chen2022.toml` before the tree generalization (rad/s, 6 decimals)
TBEAM_OMEGA = [32.063369, 94.228071, 199.556603, 579.922960, 737.900049, 1364.461274, 1847.388677, 2016.781480]


@pytest.fixture(scope="module")
def six(tmp_path_factory):
    return load_case(six_beam_case(tmp_path_factory.mktemp("tree6")))


def test_tbeam_frequencies_unchanged(tbeam_case):
    """The tree's H (18 x 18: axial translations and forces as unknowns) gives the T's roots as
    printed before, and those of the T's own 12 x 12 H of Appendix A to round-off."""
    tree = np.array([om for om, _ in find_roots(TreeStructure.from_case(tbeam_case), 8)])
    assert np.round(tree, 6).tolist() == TBEAM_OMEGA
    tee = np.array([om for om, _ in tee_roots(TeeStructure.from_case(tbeam_case), 8)])
    assert np.max(np.abs(tree / tee - 1)) < 1e-13
    assert np.round(modes_from_case(tbeam_case, 8).omega, 6).tolist() == TBEAM_OMEGA


def test_cli_modal_tbeam_prints_the_same_numbers():
    r = subprocess.run([sys.executable, "-m", "validate.cli", "modal", str(TBEAM), "--json"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert [round(m["omega"], 6) for m in json.loads(r.stdout)["modes"]] == TBEAM_OMEGA


# --------------------------------------------------------------------------- the L-frame


def _lframe_det(omega, EI, rho, l1, l2, m):
    """Closed-form frequency determinant of the L-frame (beam 2 hanging at -90 deg from the end
    of beam 1, tip mass m), written by hand in the paper basis (cos, sin, cosh, sinh) of (31):
    Appendix A of chen2022 without beam 3, with the tip-mass conditions. Beam 2 and the mass
    move rigidly with v1(l1) along beam 2's axis (inextensible), hence the junction mass
    rho l2 + m. Rows: v1(0), v1'(0), v2(0), v2'(0) - v1'(l1), moments, vertical force, tip
    moment, tip shear."""
    b = (rho * omega**2 / EI) ** 0.25

    def P(x, k):
        c, s, ch, sh = np.cos(b * x), np.sin(b * x), np.cosh(b * x), np.sinh(b * x)
        return b**k * np.array([(c, s, ch, sh), (-s, c, sh, ch), (-c, -s, ch, sh), (s, -c, sh, ch)][k])

    z = np.zeros(4)
    rows = [
        (P(0, 0), z), (P(0, 1) / b, z), (z, P(0, 0)), (P(l1, 1) / b, -P(0, 1) / b),
        (P(l1, 2) / b**2, -P(0, 2) / b**2),
        ((EI * P(l1, 3) + (rho * l2 + m) * omega**2 * P(l1, 0)) / (EI * b**3), z),
        (z, P(l2, 2) / b**2),
        (z, (EI * P(l2, 3) + m * omega**2 * P(l2, 0)) / (EI * b**3)),
    ]
    H = np.array([np.concatenate(r) for r in rows])
    return np.linalg.det(H / np.abs(H).max(axis=1, keepdims=True))


def test_lframe_matches_its_closed_form_determinant():
    """Every GMM root of the L-frame is a root of the hand-written determinant (bracketed within
    1e-6 and refined to 1e-14), and the determinant has no other sign change up to omega_8."""
    case = load_case(LFRAME)
    b1 = case.beams[0]
    args = (b1.EI, b1.rhoA, 0.3, 0.3, 0.02)
    omega = modes_from_case(case, 8).omega
    for om in omega:
        root = brentq(_lframe_det, om * (1 - 1e-6), om * (1 + 1e-6), args=args, xtol=1e-14 * om)
        assert abs(root / om - 1) < 1e-11
    grid = np.linspace(1.0, omega[-1] * (1 + 1e-6), 8001)          # step 0.5 rad/s; roots >= 29 apart
    d = np.array([_lframe_det(w, *args) for w in grid])
    assert np.count_nonzero(np.sign(d[1:]) != np.sign(d[:-1])) == 8


def _clamped_free(n):
    """The first n roots of 1 + cos(lam) cosh(lam) = 0 (clamped-free beam)."""
    f = lambda lam: 1.0 + np.cos(lam) * np.cosh(lam)  # noqa: E731
    return np.array([brentq(f, (k + 0.5) * np.pi - 1.0, (k + 0.5) * np.pi + 1.0) for k in range(n)])


def _clamped_tip_mass(n, mu):
    """Roots of 1 + cos cosh + mu lam (cos sinh - sin cosh) = 0: a clamped-free beam with a tip
    mass mu rho l (the classical closed form; e.g. Blevins, Formulas for Natural Frequency and
    Mode Shape, 1979, table 8-8)."""
    f = lambda lam: 1 + np.cos(lam) * np.cosh(lam) + mu * lam * (np.cos(lam) * np.sinh(lam) - np.sin(lam) * np.cosh(lam))  # noqa: E731
    grid = np.linspace(0.05, (n + 1) * np.pi, 20000)
    v = f(grid)
    idx = np.flatnonzero(np.sign(v[1:]) != np.sign(v[:-1]))[:n]
    return np.array([brentq(f, grid[i], grid[i + 1]) for i in idx])


def test_lframe_cantilever_limit():
    """Tip mass -> 0 and beam 2 -> 0: beam 1 alone, beta l = 1.8751, 4.6941, 7.8548, 10.9955.
    What is left of beam 2 is a tip mass rho l2, which by first-order perturbation lowers
    omega_r by (rho l2 / rho l1) phi_r(l1)^2 / 2 = 2 l2 / l1 relative (phi_r(l1)^2 = 4 for a
    clamped-free mode normalized to int phi^2 = l1), i.e. beta l by l2 / l1: the error must be
    that, for every mode, as l2 shrinks."""
    lam = _clamped_free(4)
    assert np.round(lam, 4).tolist() == [1.8751, 4.6941, 7.8548, 10.9955]
    for l2 in (3e-4, 3e-5, 3e-6):
        case = load_case(LFRAME, [f"beams.1.length={l2}", "masses.0.mass=0"])
        s = TreeStructure.from_case(case)
        beta_l = s.beta(modes_from_case(case, 4).omega)[:, 0] * 0.3
        assert beta_l / lam - 1 == pytest.approx(np.full(4, -l2 / 0.3), rel=0.02)
    assert np.max(np.abs(beta_l - lam)) < 2e-4          # the printed digits, at l2 = 1e-5 l1


def test_lframe_tip_mass_cantilever_limit():
    """Beam 1 -> 0: beam 2 clamped with its 0.02 kg tip mass, the classical tip-mass equation."""
    case = load_case(LFRAME, ["beams.0.length=3e-5"])
    b2 = case.beams[1]
    lam = _clamped_tip_mass(4, 0.02 / (b2.rhoA * 0.3))
    s = TreeStructure.from_case(case)
    beta_l = s.beta(modes_from_case(case, 4).omega)[:, 1] * 0.3
    assert np.max(np.abs(beta_l / lam - 1)) < 1e-4


# --------------------------------------------------------------------------- any tree


@pytest.mark.parametrize("which", ["lframe", "ytree", "six"])
def test_roots_confirmed_and_modes_orthogonal(which, six):
    """Each root: the Wittrick-Williams count steps by one across it, H has one small singular
    value; the modes are orthonormal in the mass of (33) with the axial motion of every beam
    and the point masses, and K = diag(omega^2): only if H's mass terms and (33) agree."""
    case = {"lframe": lambda: load_case(LFRAME), "ytree": lambda: load_case(YTREE), "six": lambda: six}[which]()
    modes = modes_from_case(case, 8)
    s = modes.structure
    for r, om in enumerate(modes.omega):
        assert mode_count(s, om * (1 - 1e-9)) == r and mode_count(s, om * (1 + 1e-9)) == r + 1
    assert modes.sigma.max() < 1e-13 and modes.sigma_next.min() > 1e-3
    M, K = modes.mass_matrix(), modes.stiffness_matrix()
    assert np.max(np.abs(M - np.eye(8))) < 1e-9
    assert np.max(np.abs(K / np.outer(modes.omega, modes.omega) - np.eye(8))) < 1e-9
    coarse = np.array([om for om, _ in find_roots(s, 8, 16)])
    assert np.max(np.abs(coarse / modes.omega - 1)) < 1e-13


def test_rotated_tree_same_frequencies_and_participation():
    """Turning the whole Y-tree and its base motion by 30 deg changes nothing physical."""
    from gmm.linear import participation

    base = modes_from_case(load_case(YTREE), 6)
    turned_case = load_case(YTREE, [f"beams.{i}.direction_deg={d + 30}" for i, d in enumerate((0, 60, -45, 135))])
    turned = modes_from_case(turned_case, 6)
    assert np.max(np.abs(turned.omega / base.omega - 1)) < 1e-12
    assert np.max(np.abs(np.abs(participation(turned)) - np.abs(participation(base)))) < 1e-10 * np.abs(
        participation(base)).max()


def test_six_beam_modal_reports_its_time(tmp_path):
    """gmmval modal on a six-beam tree: 8 confirmed modes and the computing time in the JSON (the
    figure is measured by this command, not asserted: a loaded machine is slower)."""
    r = subprocess.run([sys.executable, "-m", "validate.cli", "modal", str(six_beam_case(tmp_path)), "--json"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["modes"]) == 8 and out["seconds"] > 0


def test_paper_form_roms_do_not_apply_beyond_the_tee():
    from gmm.models import NotApplicable, build_rom

    for model in ("CNDM", "INDM"):
        with pytest.raises(NotApplicable, match="does not apply to this structure"):
            build_rom(load_case(LFRAME), model)
    r = subprocess.run([sys.executable, "-m", "validate.cli", "rom-response", str(LFRAME), "--model", "CNDM",
                        "--omega", "29", "--w0", "1e-4"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "does not apply" in r.stderr and "Traceback" not in r.stderr
