"""The global mode method on general trees: the T unchanged, closed forms and limits of the
L-frame, the Wittrick-Williams count, orthogonality with point masses, frame invariance."""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from gmm.frequency import find_roots as tee_roots
from gmm.modes import modes_from_case
from gmm.structure import TeeStructure
from gmm.tree import TreeStructure
from gmm.treefreq import find_roots, mode_count
from validate.case import load_case

from .conftest import ROOT, TBEAM
from .tree_support import chain_case, six_beam_case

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


# --------------------------------------------------------------------------- large trees


def _scan_grid(s, points=640):
    """The root scan's first blocks of beta1 (64 points per expected root spacing), as omegas."""
    step = np.pi / float(np.sum(s.l * s.beta_ratio())) / 64
    return s.omega_of_beta1(0.05 * step + step * np.arange(points))


def _large_trees(tmp_path):
    """A kinked 20-beam chain and a 25-beam tree with a 16-way junction and a second level."""
    star = ['[case]\nname = "star"\n[materials.steel]\nE = 200e9\ndensity = 7850.0\n'
            '[sections.strip]\nb = 0.012\nh = 0.002\n',
            '[[beams]]\nname = "b0"\nlength = 0.3\nmaterial = "steel"\nsection = "strip"\nstart = "base"\n'
            'direction_deg = 0.0\n']
    for i in range(1, 25):
        parent = (i - 1) // 3 if i > 3 and i % 2 else 0
        star.append(f'[[beams]]\nname = "b{i}"\nlength = {0.05 + 0.001 * i}\nmaterial = "steel"\n'
                    f'section = "strip"\nstart = "b{parent}.end"\ndirection_deg = {-80 + 160 * (i - 1) / 23:.3f}\n')
    (tmp_path / "star.toml").write_text("\n".join(star))
    return [chain_case(tmp_path / "chain.toml", 20, length=0.05, kink_deg=30.0, h=0.002), tmp_path / "star.toml"]


def test_mode_count_by_elimination_is_the_dense_count(six, tmp_path):
    """The Wittrick-Williams count by elimination along the tree (memory and time as the number
    of beams) equals the count by the eigenvalues of the dense reduced stiffness at every point
    of the first 15 root spacings of the scan, on every shipped tree, the six-beam tree, a
    kinked chain and a 25-beam tree."""
    from gmm.treefreq import _count_by_elimination, dense_mode_count

    cases = [TBEAM, LFRAME, YTREE, *_large_trees(tmp_path)]
    for case in [load_case(c) for c in cases] + [six]:
        s = TreeStructure.from_case(case)
        om = _scan_grid(s, 960)
        count, doubtful = _count_by_elimination(s, om)
        assert np.array_equal(count, dense_mode_count(s, om)), case.name
        assert not doubtful.any() and count[-1] >= 8


def test_sparse_determinant_and_null_space_are_the_dense_ones(tmp_path):
    """From SPARSE_FROM beams on, H is factorized sparse: the same sign and ln |det| along the
    scan, the same null vectors and singular values at the roots, as the dense H."""
    from gmm.frequency import scaled_null_space, scaled_signed_logdet
    from gmm.treefreq import H_matrix, SPARSE_FROM, bases_for, sparse_H, sparse_null_space, sparse_signed_logdet

    for file in _large_trees(tmp_path):
        s = TreeStructure.from_case(load_case(file))
        assert s.nb >= SPARSE_FROM
        om = _scan_grid(s, 200)
        sign, log = sparse_signed_logdet(s, om)
        dense_sign, dense_log = scaled_signed_logdet(s, om, bases_for, H_matrix)
        assert np.array_equal(sign, dense_sign) and np.max(np.abs(log - dense_log)) < 1e-9
        for omega, mult in find_roots(s, 8):
            kinds = bases_for(s, omega)
            vec, sv = sparse_null_space(sparse_H(s, np.array([omega]), kinds[None])[0], mult)
            dvec, dsv = scaled_null_space(H_matrix(s, omega, kinds), mult)
            cos = abs(vec[:, 0] @ dvec[:, 0]) / np.linalg.norm(vec[:, 0]) / np.linalg.norm(dvec[:, 0])
            assert cos > 1 - 1e-12
            assert sv[0] < 1e-14 and dsv[0] < 1e-14 and sv[1] == pytest.approx(dsv[1], rel=1e-6)


def test_300_beam_chain_is_a_cantilever_in_bounded_memory(tmp_path):
    """``gmmval modal`` of 300 collinear beams of 10 mm: the clamped-free cantilever of 3 m (beta_n l
    the roots of cos cosh = -1, 1.8751, 4.6941, 7.8548, ...), in a process under an address-space
    cap of 4 GB, which fails any allocation beyond it: a scan that holds its block of 577 omegas as
    dense 1800 x 1800 matrices asks for 13.9 GiB at once. (Its Python and numpy allocations peak at
    0.15 GB by tracemalloc; the resident size, 0.3-0.45 GB alone, reached 1.5 GB once inside a
    loaded parallel run, so it is no bound to test.)"""
    file = chain_case(tmp_path / "chain.toml", 300)
    code = ("import resource, sys; from validate.cli import main; "
            "resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30)); "
            f"sys.exit(main(['modal', {str(file)!r}, '--json']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    omega = np.array([m["omega"] for m in json.loads(r.stdout)["modes"]])
    case = load_case(file)
    b = case.beams[0]
    lam = np.array([brentq(lambda x: np.cos(x) * np.cosh(x) + 1, (n - 0.5) * np.pi - 0.6, (n - 0.5) * np.pi + 0.6)
                    for n in range(1, 9)])
    expected = lam**2 / 3.0**2 * np.sqrt(b.EI / b.rhoA)
    assert np.max(np.abs(omega / expected - 1)) < 1e-9


def test_more_beams_than_the_limit_is_one_line(tmp_path, capsys):
    from validate.case.structure import MAX_BEAMS
    from validate.cli import main

    assert main(["modal", str(chain_case(tmp_path / "c.toml", MAX_BEAMS + 1))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"beams: {MAX_BEAMS + 1} [[beams]] entries; expected at most {MAX_BEAMS}" in err[0], err
