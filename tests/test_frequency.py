"""The frequency equation (32), its roots and the global modes (31), (33), (34)."""
import numpy as np
import pytest

from gmm.frequency import H_matrix, clamped_clamped_count, find_roots, mode_count
from gmm.modes import compute_modes
from gmm.structure import TeeStructure

# Table 1 of chen2022 is printed to 0.01 rad/s and the paper's material constants are given to
# 3 digits; an exact evaluation of the stated parameters lands 0.03-0.10 % above its GMM column
# (mode 1: 32.0634 vs 32.03, i.e. the paper's own rounding/constants). 0.15 % bounds that with a
# margin, while a wrong condition in H moves at least one of the 8 roots by whole percents.
TABLE1_TOL_PCT = 0.15


def test_table1_gmm_column(tbeam_case, tbeam_modes):
    ref = np.array(tbeam_case.reference.frequencies_gmm)
    re = np.abs(tbeam_modes.omega - ref) / ref * 100
    assert re.max() < TABLE1_TOL_PCT, re


def test_orthogonality_and_rayleigh_quotient(tbeam_modes):
    M = tbeam_modes.mass_matrix()
    K = tbeam_modes.stiffness_matrix()
    dM, dK = np.diag(M), np.diag(K)
    offM = M - np.diag(dM)
    offK = K - np.diag(dK)
    assert np.abs(dM - 1).max() < 1e-12                       # normalized to M_r = 1 (33)
    assert (np.abs(offM) / np.sqrt(np.outer(dM, dM))).max() < 1e-8
    assert (np.abs(offK) / np.sqrt(np.outer(dK, dK))).max() < 1e-8
    assert np.abs(dK / dM / tbeam_modes.omega**2 - 1).max() < 1e-10


def test_quadrature_is_converged(tbeam_modes):
    """Doubling the Gauss points changes the modal matrices only at round-off."""
    for f in (tbeam_modes.mass_matrix, tbeam_modes.stiffness_matrix):
        a, b = f(24, 4), f(48, 8)
        assert np.abs(a - b).max() < 1e-12 * np.abs(a).max()


def test_roots_independent_of_scan_density(tbeam_case):
    s = TeeStructure.from_case(tbeam_case)
    coarse = np.array([om for om, _ in find_roots(s, 8, 32)])
    fine = np.array([om for om, _ in find_roots(s, 8, 64)])
    finer = np.array([om for om, _ in find_roots(s, 8, 128)])
    assert np.abs(fine / coarse - 1).max() < 1e-9
    assert np.abs(finer / fine - 1).max() < 1e-9


def test_each_root_confirmed_by_null_space_and_count(tbeam_case, tbeam_modes):
    s = TeeStructure.from_case(tbeam_case)
    assert (tbeam_modes.sigma < 1e-12).all()          # H(omega_r) singular...
    assert (tbeam_modes.sigma_next > 1e-3).all()      # ...with a one-dimensional null space
    for r, om in enumerate(tbeam_modes.omega):
        assert mode_count(s, om * (1 - 1e-9)) == r
        assert mode_count(s, om * (1 + 1e-9)) == r + 1


def test_residual_of_conditions_at_mode(tbeam_case, tbeam_modes):
    """The mode functions satisfy (28) and the field equation (30) themselves."""
    s = TeeStructure.from_case(tbeam_case)
    m = tbeam_modes
    l1, l2, l3 = s.l
    EI, rho = s.EI, s.rho
    for r in range(m.n):
        def phi(i, x, k):
            return m.phi(i, np.array([x]), k)[r, 0]
        scale = max(abs(phi(i, x, 0)) for i in range(3) for x in np.linspace(0, s.l[i], 9))
        w2 = m.omega[r] ** 2
        b = s.beta(m.omega[r])
        checks = [phi(0, 0, 0), phi(0, 0, 1) / b[0], phi(1, l2, 2) / b[1] ** 2, phi(1, l2, 3) / b[1] ** 3,
                  phi(2, l3, 2) / b[2] ** 2, phi(2, l3, 3) / b[2] ** 3, phi(1, 0, 0), phi(2, 0, 0),
                  (phi(0, l1, 1) - phi(1, 0, 1)) / b[0], (phi(1, 0, 1) - phi(2, 0, 1)) / b[0],
                  (EI[0] * phi(0, l1, 3) + s.m23 * w2 * phi(0, l1, 0)) / (EI[0] * b[0] ** 3),
                  (EI[0] * phi(0, l1, 2) - EI[1] * phi(1, 0, 2) - EI[2] * phi(2, 0, 2)) / (EI[0] * b[0] ** 2)]
        assert np.abs(checks).max() < 1e-10 * scale, (r, checks)
        for i in range(3):
            x = np.linspace(0, s.l[i], 7)
            res = EI[i] * m.phi(i, x, 4)[r] - w2 * rho[i] * m.phi(i, x, 0)[r]
            assert np.abs(res).max() < 1e-9 * w2 * rho[i] * scale


def _appendix_a(bl1, bl2, bl3, b1, l2, l3):
    """Appendix A of chen2022 for equal beams, typed from the paper as the test reference."""
    c, s, ch, sh = np.cos, np.sin, np.cosh, np.sinh
    H = np.zeros((12, 12))
    H[0, 0] = H[0, 2] = H[1, 1] = H[1, 3] = 1
    H[2, 4:8] = [-c(bl2), -s(bl2), ch(bl2), sh(bl2)]
    H[3, 4:8] = [s(bl2), -c(bl2), sh(bl2), ch(bl2)]
    H[4, 8:12] = [-c(bl3), -s(bl3), ch(bl3), sh(bl3)]
    H[5, 8:12] = [s(bl3), -c(bl3), sh(bl3), ch(bl3)]
    H[6, 4] = H[6, 6] = 1
    H[7, 8] = H[7, 10] = 1
    H[8, 5] = H[8, 7] = 1
    H[8, 9] = H[8, 11] = -1
    H[9, 0:4] = [-s(bl1), c(bl1), sh(bl1), ch(bl1)]
    H[9, 5] = H[9, 7] = -1
    k = b1 * (l2 + l3)
    H[10, 0:4] = [s(bl1) + k * c(bl1), -c(bl1) + k * s(bl1), sh(bl1) + k * ch(bl1), ch(bl1) + k * sh(bl1)]
    H[11, 0:4] = [-c(bl1), -s(bl1), ch(bl1), sh(bl1)]
    H[11, 4] = H[11, 8] = 1
    H[11, 6] = H[11, 10] = -1
    return H


@pytest.mark.parametrize("omega", [10.0, 32.0, 250.0, 1900.0])
def test_H_equals_appendix_A_for_equal_beams(tbeam_case, omega):
    s = TeeStructure.from_case(tbeam_case)
    H = H_matrix(s, omega, kinds=("paper",) * 3)
    b = s.beta(omega)
    ref = _appendix_a(b[0] * s.l[0], b[1] * s.l[1], b[2] * s.l[2], b[0], s.l[1], s.l[2])
    assert np.allclose(H, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())


def test_unequal_beams_modes_stay_orthogonal():
    """Beams differing in rho, EI and l: (33)/(34) still hold, roots stable under the scan."""
    s = TeeStructure(l=np.array([0.3, 0.25, 0.4]), rho=np.array([0.19, 0.35, 0.12]),
                     EI=np.array([1.6, 4.0, 0.7]))
    m = compute_modes(s, 8)
    M, K = m.mass_matrix(), m.stiffness_matrix()
    assert np.abs(M - np.eye(8)).max() < 1e-10
    assert np.abs(K / np.outer(m.omega, m.omega) - np.eye(8)).max() < 1e-8
    again = np.array([om for om, _ in find_roots(s, 8, 128)])
    assert np.abs(again / m.omega - 1).max() < 1e-9


def test_near_double_root_is_resolved():
    """A heavy, stiff beam 1 nearly clamps two equal branches: their modes split by 4e-4
    relative, far below a coarse scan step; both must be found, each with its own mode."""
    s = TeeStructure(l=np.array([0.3, 0.3, 0.3]), rho=np.array([18.84, 0.1884, 0.1884]),
                     EI=np.array([1.6e4, 1.6, 1.6]))
    fine = np.array([om for om, _ in find_roots(s, 6, 64)])
    coarse = np.array([om for om, _ in find_roots(s, 6, 8)])
    assert np.abs(coarse / fine - 1).max() < 1e-12
    assert 0 < (fine[1] - fine[0]) / fine[0] < 1e-3           # the pair is really close
    m = compute_modes(s, 6)
    assert np.abs(m.mass_matrix() - np.eye(6)).max() < 1e-9


def test_short_branches_tend_to_cantilever():
    """As l2 = l3 -> 0 the first frequency tends to 1.875104^2 sqrt(EI / (rho A l1^4)),
    the error shrinking in proportion to the branch length (its tip mass)."""
    rho, EI, l1 = 0.1884, 1.6, 0.3
    cant = 1.8751040687119611**2 * np.sqrt(EI / (rho * l1**4))
    errs = []
    for eps in (1e-2, 1e-3, 1e-4, 1e-6):
        s = TeeStructure(l=np.array([l1, eps, eps]), rho=np.full(3, rho), EI=np.full(3, EI))
        om = find_roots(s, 1)[0][0]
        errs.append(abs(om / cant - 1))
    assert errs[-1] < 2e-5
    assert errs[0] > errs[1] > errs[2] > errs[3]
    assert 5 < errs[1] / errs[2] < 20                          # first order in eps


def test_equal_branch_lengths(tbeam_case):
    """l2 = l3 (a symmetric T) works and has the antisymmetric mode: beam 1 at rest,
    v2 = -v3 as a clamped-free cantilever of length l2."""
    from validate.case import load_case
    from tests.conftest import TBEAM

    case = load_case(TBEAM, ["beams.2.length=0.3"])
    s = TeeStructure.from_case(case)
    m = compute_modes(s, 8)
    assert np.abs(m.mass_matrix() - np.eye(8)).max() < 1e-10
    cant = 1.8751040687119611**2 * np.sqrt(s.EI[1] / (s.rho[1] * s.l[1] ** 4))
    r = int(np.argmin(np.abs(m.omega - cant)))
    assert abs(m.omega[r] / cant - 1) < 1e-10
    x = np.linspace(0, s.l[1], 11)
    assert np.abs(m.phi(0, np.linspace(0, s.l[0], 11))[r]).max() < 1e-8
    assert np.allclose(m.phi(1, x)[r], -m.phi(2, x)[r], atol=1e-8)


def test_clamped_clamped_count_of_a_short_member_is_zero():
    """Wittrick-Williams' member count J0 below beta l = lam: the roots of cos cosh = 1 are 4.730
    and 7.853; a short member (lam down to 1e-6, where cosh cos rounds to 1 or above) has none."""
    lam = np.array([1e-6, 1.3625e-4, 1e-2, 0.5, 4.72, 4.74, 7.85, 7.86])
    assert clamped_clamped_count(lam).tolist() == [0, 0, 0, 0, 0, 1, 1, 2]
