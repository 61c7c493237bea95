"""The mass-weighted MAC (validate.mass_mac): the GMM global modes are orthogonal in the
structure's kinetic-energy inner product, so their mass-weighted self-MAC is the identity, while
the plain MAC of the transverse samples shows the large off-diagonal term the junction motion
leaves out."""
import numpy as np

from validate.case import load_case
from validate.compare import mac_matrix
from validate.mass_mac import energy_coordinates, mass_mac

from .report_support import TBEAM


def _gmm(case):
    from gmm.modes import modal_result

    return modal_result(case, 8, points=41)


def test_global_modes_are_mass_orthogonal():
    case = load_case(TBEAM)
    g = _gmm(case)
    mm, plain = mass_mac(case, g, g), mac_matrix(g, g)
    off = lambda m: np.max(m - np.diag(np.diag(m)))          # noqa: E731
    # orthogonality of the global modes (chen2022 section 4): the trapezoid rule on 41 points per
    # beam leaves ~1e-6
    assert np.allclose(np.diag(mm), 1.0) and off(mm) < 1e-4
    assert off(plain) > 0.3                                     # the plain MAC's 0.48 of modes 1 and 2
    print(f"GMM vs GMM: mass-weighted off-diagonal {off(mm):.2g}, plain {off(plain):.3g}")


def test_junction_term_is_the_outboard_mass():
    """The rigid coordinates are v1(l1) of every mode for beams 2 and 3 (perpendicular to beam 1),
    weighted by each beam's mass rho A l."""
    case = load_case(TBEAM)
    g = _gmm(case)
    y, w = energy_coordinates(case, g)
    kids = [b for b in case.beams if b.parent is not None]
    assert len(kids) == 2
    np.testing.assert_allclose(w[-2:], [b.rhoA * b.length for b in kids])
    tip1 = next(s for s in g.shapes if s.beam == case.beams[0].name).v[:, -1]
    np.testing.assert_allclose(np.abs(y[:, -1]), np.abs(tip1), rtol=1e-12)
