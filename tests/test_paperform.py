"""The paper's ROM (39): structure of every coefficient family against Appendix B (as re-derived
in gmm/paper_form.md), its linear part, quadrature convergence, and its exact relation to the
independent Lagrangian model."""
import numpy as np
import pytest

from gmm.linear import damping_matrix, participation
from gmm.paperform import lagrange_difference, paper_coefficients, paper_rom, paper_terms
from gmm.residuals import residual, residual_comparison

N = 4


@pytest.fixture(scope="module")
def modes(tbeam_case):
    from gmm.modes import modes_from_case

    return modes_from_case(tbeam_case, N)


@pytest.fixture(scope="module")
def co(modes, tbeam_case):
    return {v: paper_coefficients(modes, tbeam_case, v) for v in ("CNDM", "INDM")}


@pytest.fixture(scope="module")
def ends(modes):
    s = modes.structure
    L1, L0 = np.array([s.l[0]]), np.array([0.0])
    return {"phi1": modes.phi(0, L1, 0)[:, 0], "dphi1": modes.phi(0, L1, 1)[:, 0],
            "d3phi2_0": modes.phi(1, L0, 3)[:, 0], "d3phi3_0": modes.phi(2, L0, 3)[:, 0]}


def rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def _by_origin(terms, family, origin):
    return sum((t.value for t in terms if t.family == family and t.origin == origin), 0.0)


# ----------------------------------------------------------------------------- linear part


@pytest.mark.parametrize("variant", ["CNDM", "INDM"])
def test_linear_part_is_the_linear_model(co, modes, tbeam_case, variant):
    """(39) linearized: M_s = 1, K_s = omega_s^2 (orthogonality (33), (34) of the global modes,
    here obtained from the projection and the linear parts of (24), (25)), mu and g as gmm.linear."""
    c = co[variant]
    assert rel(c["M"], np.eye(N)) < 1e-10
    assert rel(c["K"], np.diag(modes.omega**2)) < 1e-10
    assert rel(c["mu"], damping_matrix(modes, tbeam_case.damping.c)) < 1e-13
    assert rel(c["g"], participation(modes)) < 1e-13


def test_horizontal_shear_is_minus_omega2_g(modes, ends):
    """sigma_j = E2I2 phi2j'''(0) - E3I3 phi3j'''(0) (the horizontal junction force per q_j in (14))
    equals -omega_j^2 g_j: the shear at the root carries the inertia of the vertical beams.
    Independent of the coefficient code (mode functions and participation only)."""
    EI = modes.structure.EI
    sigma = EI[1] * ends["d3phi2_0"] - EI[2] * ends["d3phi3_0"]
    assert rel(sigma, -modes.omega**2 * participation(modes)) < 1e-9


# ----------------------------------------------------------------------------- structure of the families


def test_indm_drops_exactly_the_boundary_terms(modes, tbeam_case, co):
    """INDM = CNDM without the terms from the nonlinear boundary and matching conditions."""
    _, terms = paper_terms(modes, tbeam_case, "CNDM")
    for fam in "abcdehp":
        bc = _by_origin(terms, fam, "bc")
        scale = np.abs(co["CNDM"][fam]).max()
        assert np.abs(co["CNDM"][fam] - bc - co["INDM"][fam]).max() <= 1e-13 * scale, fam
    # d (q'q') comes only from the vertical force condition (25): all underlined in Appendix B
    assert np.abs(co["INDM"]["d"]).max() == 0.0 and np.abs(co["CNDM"]["d"]).max() > 0
    # a and h have no boundary-condition part (h's printed underlined terms are the (26) ones, see doc)
    assert rel(co["CNDM"]["a"], co["INDM"]["a"]) == 0.0
    assert rel(co["CNDM"]["h"], co["INDM"]["h"]) == 0.0


def test_boundary_terms_that_vanish_for_global_modes(modes, tbeam_case, co):
    """The nonlinear parts of the moment condition (24) and of the free-end conditions (18)-(21)
    give nothing: phi'' = phi''' = 0 at free ends, equal slopes and moment balance at the junction."""
    _, terms = paper_terms(modes, tbeam_case, "CNDM")
    scale = np.abs(co["CNDM"]["e"]).max()
    for eq in ("(24)", "(18)-(21)"):
        t = [x for x in terms if x.equation == eq]
        assert len(t) == 1 and np.abs(t[0].value).max() < 1e-9 * scale


def test_quadratic_stiffness_closed_form(co, modes):
    """CNDM: c_sjk = omega_j^2 g_j A1_ks (field part (14) plus (25) part, integrated by parts), so it
    is symmetric in (s, k); INDM keeps only sigma_j int phi1s phi1k'', which is not."""
    c, A1, g = co["CNDM"]["c"], co["CNDM"]["A1"], co["CNDM"]["g"]
    assert rel(c, np.einsum("j,ks->sjk", modes.omega**2 * g, A1)) < 1e-10
    assert rel(c, np.transpose(c, (2, 1, 0))) < 1e-10
    ci = co["INDM"]["c"]
    assert rel(ci, np.transpose(ci, (2, 1, 0))) > 0.1


def test_parametric_term_symmetric_and_negative(co, modes):
    """a_sj = -rho1 int (l1 - x) phi1s' phi1j' (by parts of (14)'s -rho1 ws'' ((x1 - l1) v1')'):
    symmetric and negative definite (under ws'' > 0 the axial inertia of beam 1 outboard of x1
    compresses it and softens it)."""
    a = co["CNDM"]["a"]
    assert rel(a, a.T) < 1e-10
    assert np.all(np.linalg.eigvalsh(0.5 * (a + a.T)) < 0)
    x, w = modes.quadrature(0, 40, 6)
    d = modes.phi(0, x, 1)
    a_ref = -modes.structure.rho[0] * np.einsum("i,si,ji->sj", w * (modes.structure.l[0] - x), d, d)
    assert rel(a, a_ref) < 1e-11


def test_vertical_inertia_has_lagrangian_structure(co, ends):
    """b_sjk = phi1k(l1) B_sj (field, (15)-(16)) + phi1s(l1) B_jk ((25)), d_sjk = phi1s(l1) B_jk with
    one symmetric B: the equations of T = v1'(l1) q.B.q' (vertical motion of beams 2, 3), so the
    CNDM's M1 is symmetric in (s, r) -- and the INDM's is not (it misses the reaction on beam 1)."""
    c = co["CNDM"]
    B = c["d"][np.argmax(np.abs(ends["phi1"]))] / ends["phi1"][np.argmax(np.abs(ends["phi1"]))]
    assert rel(B, B.T) < 1e-12
    assert rel(c["b"], np.einsum("k,sj->sjk", ends["phi1"], B) + np.einsum("s,jk->sjk", ends["phi1"], B)) < 1e-10
    M1 = np.transpose(c["b"], (0, 2, 1))
    assert rel(M1, np.transpose(M1, (1, 0, 2))) < 1e-10
    M1i = np.transpose(co["INDM"]["b"], (0, 2, 1))
    assert rel(M1i, np.transpose(M1i, (1, 0, 2))) > 0.1


def test_cubic_stiffness_is_the_weak_form(co, modes):
    """CNDM: the field term int phi_s EI (v'(v'v'')')' plus the (25) term equals the weak form
    d/dq_s 1/2 int EI (v' v'')^2, computed here independently from phi' and phi'' only. The INDM's
    does not (it lacks the E1I1 (v1' v1''^2 + v1'^2 v1''')(l1) phi1s(l1) term)."""
    s = modes.structure
    e_weak = 0.0
    for i in range(3):
        x, w = modes.quadrature(i, 40, 6)
        d1, d2 = modes.phi(i, x, 1), modes.phi(i, x, 2)
        # v'v'' (phi_s' v'' + v' phi_s'') -> s, (j k r)
        e_weak = e_weak + s.EI[i] * (np.einsum("i,ji,ki,ri,si->sjkr", w, d1, d2, d2, d1)
                                     + np.einsum("i,ji,ki,ri,si->sjkr", w, d1, d2, d1, d2))

    def sym(e):
        from itertools import permutations
        return sum(np.transpose(e, (0,) + p) for p in permutations((1, 2, 3))) / 6

    assert rel(sym(co["CNDM"]["e"]), sym(e_weak)) < 1e-9
    assert rel(sym(co["INDM"]["e"]), sym(e_weak)) > 1e-3


def test_axial_inertia_by_parts(co, modes):
    """h_sjkr = sum rho int phi_s (phi_r' J_jk)' (the paper's form, with the module's cumulative
    quadrature) equals -sum rho int phi_s' phi_r' J_jk (by parts: J(l) = 0, phi_s(0) = 0), with
    J(x) = -int_x^l int_0^theta phi_j' phi_k' dy dtheta computed here independently by a Gauss rule
    on every [x, l] and, inside it, on every [0, theta]."""
    s = modes.structure
    t, wt = np.polynomial.legendre.leggauss(30)
    h_ref = 0.0
    for i in range(3):
        L = s.l[i]
        x, w = modes.quadrature(i, 20, 4)
        th = x[:, None] + 0.5 * (L - x)[:, None] * (t[None, :] + 1)            # (m, 30) on [x, L]
        wth = 0.5 * (L - x)[:, None] * wt[None, :]
        y = 0.5 * th[..., None] * (t + 1)                                       # (m, 30, 30) on [0, theta]
        wy = 0.5 * th[..., None] * wt
        d = modes.phi(i, y.ravel(), 1).reshape(-1, *y.shape)
        J = -np.einsum("mt,mty,jmty,kmty->mjk", wth, wy, d, d)
        d1 = modes.phi(i, x, 1)
        h_ref = h_ref - s.rho[i] * np.einsum("m,sm,rm,mjk->sjkr", w, d1, d1, J)
    assert rel(co["CNDM"]["h"], h_ref) < 1e-10
    # p's axial part is the same tensor with its indices moved: p[s,j,k,r] = h[s,j,r,k]
    from gmm.paperform import paper_terms as _pt

    _, terms = _pt(modes, None, "INDM")
    p_ax = [x for x in terms if x.family == "p" and x.equation == "(14)-(16)"][0].value
    assert rel(p_ax, np.einsum("sjrk->sjkr", h_ref)) < 1e-10


@pytest.mark.parametrize("variant", ["CNDM", "INDM"])
def test_quadrature_converged(modes, variant):
    """Every family at 24 x 4 Gauss points per beam equals the 32 x 8 result to round-off."""
    a = paper_coefficients(modes, None, variant, points=24, panels=4)
    b = paper_coefficients(modes, None, variant, points=32, panels=8)
    for k in ("M", "K", "g", "a", "b", "c", "d", "e", "h", "p"):
        assert rel(a[k], b[k]) < 1e-10, k


def test_bad_options(modes):
    with pytest.raises(ValueError, match="variant"):
        paper_coefficients(modes, None, "XNDM")
    with pytest.raises(ValueError, match="junction_shift"):
        paper_coefficients(modes, None, "INDM", junction_shift=True)


def test_response_point(modes, tbeam_case):
    """output_shift adds u1(l1) = -1/2 q.A1.q to v2(l2), as the Lagrangian model's response."""
    from gmm.lagrange import lagrange_rom

    lag = lagrange_rom(modes, tbeam_case)
    with_shift = paper_rom(modes, tbeam_case, "CNDM")
    without = paper_rom(modes, tbeam_case, "CNDM", output_shift=False)
    assert rel(with_shift.tip_quad, lag.tip_quad) < 1e-12 and rel(with_shift.tip_lin, lag.tip_lin) < 1e-14
    assert np.all(without.tip_quad == 0)
    assert paper_rom(modes, tbeam_case, "CNDM", output_shift=False, junction_shift=True).info["output_shift"]


# ----------------------------------------------------------------------------- against the Lagrangian model


@pytest.fixture(scope="module")
def lag(modes, tbeam_case):
    from gmm.lagrange import lagrange_rom

    return lagrange_rom(modes, tbeam_case)


@pytest.mark.parametrize("shift", [True, False])
def test_exact_relation_to_lagrange(modes, tbeam_case, co, lag, shift):
    """r_LAGRANGE - r_CNDM = eps_s X (+ g_s u1'' without the shift) for ANY state, to round-off
    (paper_form.md section 6): the two independently coded models agree in every term up to the
    junction-force identity. Random states at three amplitudes spanning two decades."""
    rom = paper_rom(modes, tbeam_case, "CNDM", junction_shift=shift)
    rng = np.random.default_rng(7)
    scale = np.array([1.0, 30.0, 1000.0, 300.0])           # q, q', q'', ws'' of a 30 rad/s motion
    for amp in (1e-3, 1e-2, 1e-1):
        q, qd, qdd = (amp * scale[i] * rng.standard_normal((5, N)) for i in range(3))
        w = amp * scale[3] * rng.standard_normal(5)
        d = residual(lag, q, qd, qdd, w) - residual(rom, q, qd, qdd, w)
        pred = lagrange_difference(co["CNDM"], modes, q, qd, qdd, w, junction_shift=shift)
        assert np.abs(d).max() > 1e-6 * np.abs(residual(lag, q, qd, qdd, w)).max()   # not trivially equal
        assert rel(d, pred) < 1e-9


def test_linear_orbit_comparison(modes, tbeam_case, lag):
    """On the linear orbit at Omega = 32.34: the CNDM+shift differs from LAGRANGE by the truncation
    term eps (m23 - |g|^2) ws'' (a constant share, ~5 %, as w0 -> 0); the paper's CNDM and the INDM
    differ at quadratic order by O(1) shares. What remains after the exact predicted difference is
    round-off."""
    roms = {"LAGRANGE": lag, "CNDM": paper_rom(modes, tbeam_case, "CNDM"),
            "CNDM+shift": paper_rom(modes, tbeam_case, "CNDM", junction_shift=True),
            "INDM": paper_rom(modes, tbeam_case, "INDM")}
    r = residual_comparison(roms, "LAGRANGE", 32.34, [1e-6, 1e-5, 1e-4], modes=modes)["relative"]
    shift = np.array(r["CNDM+shift"])
    assert np.all(shift < 0.1) and np.ptp(shift) < 0.01        # a constant small share
    assert min(r["CNDM"]) > 0.5 and min(r["INDM"]) > 0.5
    assert max(r["CNDM - predicted"]) < 1e-8 and max(r["CNDM+shift - predicted"]) < 1e-8


def test_every_term_is_checked_by_the_exact_relation(modes, tbeam_case, lag):
    """The relation r_LAGRANGE - r_CNDM+shift = eps_s X (paper_form.md section 6) fails when any single
    non-zero term of any family is flipped in sign or changed by 0.1 %: the check is not blind to any
    term (terms that vanish identically for the global modes, (24) and (18)-(21), excepted)."""
    from gmm.paperform import rom_from_coefficients

    co = paper_coefficients(modes, tbeam_case, "CNDM", junction_shift=True)
    _, terms = paper_terms(modes, tbeam_case, "CNDM", junction_shift=True)
    rng = np.random.default_rng(11)
    scale = np.array([1.0, 30.0, 1000.0, 300.0])
    q, qd, qdd = (1e-2 * scale[i] * rng.standard_normal((4, N)) for i in range(3))
    w = 1e-2 * scale[3] * rng.standard_normal(4)
    pred = lagrange_difference(co, modes, q, qd, qdd, w, junction_shift=True)
    r_lag = residual(lag, q, qd, qdd, w)

    def mismatch(c):
        d = r_lag - residual(rom_from_coefficients(c, modes, "mutant"), q, qd, qdd, w)
        return rel(d, pred)

    base = mismatch(co)
    assert base < 1e-9
    checked = 0
    for t in terms:
        if np.abs(t.value).max() < 1e-6 * np.abs(co[t.family]).max():
            assert t.equation in ("(24)", "(18)-(21)"), t.label
            continue
        for factor in (-1.0, 1.001):
            mutant = dict(co)
            mutant[t.family] = co[t.family] + (factor - 1.0) * t.value
            assert mismatch(mutant) > max(100 * base, 1e-8), (t.family, t.equation, factor)
        checked += 1
    assert checked == len(terms) - 2
