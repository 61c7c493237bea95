"""The paper's reduced-order model (39) of the T-beam: CNDM and INDM (chen2022 section 4, Appendix B).

The derivation is written out in ``gmm/paper_form.md``; this module evaluates its result. With the
global modes (35), v_i = sum_j phi_ij q_j, every field equation (14)-(16) is weighted with phi_is and
integrated, the linear bending term E I v'''' is integrated by parts twice, and the boundary values
that appear are replaced by the boundary and matching conditions (17)-(25). Because every global mode
satisfies the linear conditions (28) exactly, what remains of a boundary condition is its nonlinear
part, weighted with phi_1s(l1) (vertical force (25)), phi_1s'(l1) (moment (24)) or the free-end
values (18)-(21): these are the paper's underlined terms. ``variant="CNDM"`` keeps them,
``variant="INDM"`` drops them. The result, in the notation of :mod:`gmm.rom`, is (39):
    q_s'' + omega_s^2 q_s + mu_sj q_j' + a_sj ws'' q_j + b_sjk q_j q_k'' + c_sjk q_j q_k
        + d_sjk q_j' q_k' + e_sjkr q_j q_k q_r + h_sjkr q_j' q_k' q_r + p_sjkr q_j q_k q_r''
        = -ws'' g_s,      g_s = rho2 int phi2s - rho3 int phi3s.

Every term of every family is kept separately (:func:`paper_terms`) with its origin, so the
derivation document and the tests can inspect them. Notation: A1 = int_0^l1 phi1' phi1'^T,
sigma_j = E2I2 phi2j'''(0) - E3I3 phi3j'''(0) (the horizontal shear of the vertical beams at the
junction per unit q_j; it equals -omega_j^2 g_j), m'_j = rho2 l2 phi2j'(0) + rho3 l3 phi3j'(0),
J_i(x) = int_li^x int_0^theta phi_i' phi_i'^T dy dtheta and S_i(x) = int_0^x phi_i' phi_i'^T dy
(cumulative quadrature).

The junction shift. The matching condition (22), v2(0) = -v3(0) = u1(l1) = -1/2 q.A1.q, cannot be
met by (35) (phi2(0) = phi3(0) = 0). The paper's form carries (22) only through the reaction it
produces, the horizontal junction force times the curvature of beam 1 in (14) and times the slope in
(25) (families c, p); the horizontal motion of beams 2 and 3 that (22) imposes is missing from the
inertia of (15)-(16). ``junction_shift=True`` restores it (v2 = phi2.q + u1(l1) in the inertia
terms: b, d += -g_s A1_jk), which makes the model agree with the Lagrangian one (:mod:`gmm.lagrange`)
up to a term that vanishes with the truncation (paper_form.md, section 6). Independently,
``output_shift`` decides whether the response point v2(l2) includes the kinematic shift u1(l1)
(``tip_quad = -A1/2``): True (default) reports the physical horizontal displacement of the tip
relative to the base, the quantity the FE model and the Lagrangian ROM report; False reports
phi2(l2).q, the quantity the paper plots.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linear import slope_samples
from .modes import GlobalModes
from .quadrature import cumulative_matrix, gauss_legendre
from .rom import PolyRom

VARIANTS = ("CNDM", "INDM")

#: family -> (PolyRom tensor, number of mode indices after s)
FAMILIES = ("mu", "a", "b", "c", "d", "e", "h", "p")


@dataclass(frozen=True)
class Term:
    """One term of (39): its family, its origin and its coefficients.

    origin : "field" (from (14)-(16): kept by both variants), "bc" (from the nonlinear boundary and
        matching conditions, the paper's underlined terms: CNDM only) or "shift" (the inertia of the
        junction shift (22), only with ``junction_shift=True``).
    equation : the paper's equation the term comes from, e.g. "(25)".
    """

    family: str
    origin: str
    equation: str
    label: str
    value: np.ndarray


@dataclass(frozen=True)
class _Beam:
    """Quadrature rule of one beam and the mode functions on it."""

    x: np.ndarray            # (m,)
    w: np.ndarray            # (m,)
    d: tuple                 # d[k]: (m, n), k-th derivative of every mode at the nodes, k = 0..4
    S: np.ndarray            # (m, n, n) int_0^x phi' phi'^T
    J: np.ndarray            # (m, n, n) int_l^x S dtheta
    root: np.ndarray         # (4, n) phi^(k)(0), k = 0..3
    end: np.ndarray          # (4, n) phi^(k)(l), k = 0..3
    length: float


def _beam(modes: GlobalModes, i: int, points: int, panels: int) -> _Beam:
    L = float(modes.structure.l[i])
    x, w = gauss_legendre(0.0, L, points, panels)
    C = cumulative_matrix(0.0, L, points, panels)
    d = tuple(modes.phi(i, x, k).T for k in range(5))
    S = np.einsum("ab,bjk->ajk", C, d[1][:, :, None] * d[1][:, None, :])
    # int_l^x = int_0^x - int_0^l
    J = np.einsum("ab,bjk->ajk", C, S) - np.einsum("b,bjk->jk", w, S)[None]
    ends = np.array([0.0, L])
    root = np.array([modes.phi(i, ends[:1], k)[:, 0] for k in range(4)])
    end = np.array([modes.phi(i, ends[1:], k)[:, 0] for k in range(4)])
    return _Beam(x=x, w=w, d=d, S=S, J=J, root=root, end=end, length=L)


def _nested(b: _Beam) -> np.ndarray:
    """int_0^l int_0^x phi' phi'^T dy dx (n, n)."""
    return np.einsum("i,ijk->jk", b.w, b.S)


def _nested_end(b: _Beam) -> np.ndarray:
    """int_0^l phi' phi'^T dx (n, n): for beam 1, u1(l1) = -1/2 q.A1.q."""
    return np.einsum("i,ij,ik->jk", b.w, b.d[1], b.d[1])


def _settings(case, c, points, panels):
    if c is None:
        c = 0.0 if case is None else case.damping.c
    points = points or (case.gmm.quadrature_points if case is not None else 24)
    panels = panels or (case.gmm.panels if case is not None else 4)
    return float(c), int(points), int(panels)


def linear_part(modes: GlobalModes, c: float, beams) -> dict[str, np.ndarray]:
    """M (33), K (34), mu and g of (39) from the projection.

    M_sj = sum_i int rho_i phi_is phi_ij + (rho2 l2 + rho3 l3) phi_1s(l1) phi_1j(l1): the last
    term is the linear part of the vertical force condition (25) weighted with phi_1s(l1);
    K_sj = sum_i int EI_i phi_is'' phi_ij'' after integrating EI v'''' by parts twice, the moment
    terms cancelling by the linear part of (24) and the slope condition (23).
    """
    s = modes.structure
    M = sum(s.rho[i] * (b.d[0].T * b.w) @ b.d[0] for i, b in enumerate(beams))
    M = M + s.m23 * np.outer(beams[0].end[0], beams[0].end[0])
    K = sum(s.EI[i] * (b.d[2].T * b.w) @ b.d[2] for i, b in enumerate(beams))
    mu = c * sum((b.d[0].T * b.w) @ b.d[0] for b in beams)
    g = s.rho[1] * beams[1].w @ beams[1].d[0] - s.rho[2] * beams[2].w @ beams[2].d[0]
    return {"M": M, "K": K, "mu": mu, "g": g}


def _field_terms(modes: GlobalModes, beams) -> list[Term]:
    """Terms of (39) from the nonlinear field equations (14)-(16) (kept by CNDM and INDM)."""
    s = modes.structure
    b1, b2, b3 = beams
    rho, EI = s.rho, s.EI
    out = []
    # (14): -rho1 ws'' [v1' + (x1 - l1) v1''], the axial inertia of beam 1 under the base acceleration
    a = -rho[0] * np.einsum("i,is,ij->sj", b1.w, b1.d[0], b1.d[1] + (b1.x - b1.length)[:, None] * b1.d[2])
    out.append(Term("a", "field", "(14)", "-rho1 int phi1s [phi1j' + (x1 - l1) phi1j'']", a))
    # (15), (16): rho2 v1''(l1) [v2' + (x2 - l2) v2''] - rho3 v1''(l1) [v3' + (x3 - l3) v3'']
    Bt = sum(sg * rho[i] * np.einsum("i,is,ij->sj", b.w, b.d[0], b.d[1] + (b.x - b.length)[:, None] * b.d[2])
             for i, b, sg in ((1, b2, 1.0), (2, b3, -1.0)))
    out.append(Term("b", "field", "(15),(16)",
                    "phi1k(l1) [rho2 int phi2s (phi2j' + (x2-l2) phi2j'') - rho3 int phi3s (...)]",
                    np.einsum("sj,k->sjk", Bt, b1.end[0])))
    # (14): [E2I2 v2'''(0) - E3I3 v3'''(0)] v1'': horizontal junction force (reaction of (22)) x curvature
    sigma = EI[1] * b2.root[3] - EI[2] * b3.root[3]
    I1 = np.einsum("i,is,ik->sk", b1.w, b1.d[0], b1.d[2])                     # int phi1s phi1k''
    out.append(Term("c", "field", "(14)", "sigma_j int phi1s phi1k''", np.einsum("j,sk->sjk", sigma, I1)))
    # (14)-(16): EI (v' (v' v'')')'
    e = 0.0
    for i, b in enumerate(beams):
        d1, d2, d3, d4 = b.d[1:]
        # (phi_r' F')' = phi_r'' F' + phi_r' F'' with F = phi_j' phi_k''
        F1 = d2[:, :, None] * d2[:, None, :] + d1[:, :, None] * d3[:, None, :]
        F2 = d3[:, :, None] * d2[:, None, :] + 2 * d2[:, :, None] * d3[:, None, :] + d1[:, :, None] * d4[:, None, :]
        e = e + EI[i] * (np.einsum("i,is,ir,ijk->sjkr", b.w, b.d[0], d2, F1)
                         + np.einsum("i,is,ir,ijk->sjkr", b.w, b.d[0], d1, F2))
    out.append(Term("e", "field", "(14)-(16)", "sum_i EIi int phi_is (phi_ir' (phi_ij' phi_ik'')')'", e))
    # (14)-(16): 1/2 rho (v' int_l^x int_0^theta d2/dt2 (v'^2))' -> h (q'q'q) and p (q q q'')
    h = sum(rho[i] * (np.einsum("i,is,ir,ijk->sjkr", b.w, b.d[0], b.d[2], b.J)
                      + np.einsum("i,is,ir,ijk->sjkr", b.w, b.d[0], b.d[1], b.S)) for i, b in enumerate(beams))
    out.append(Term("h", "field", "(14)-(16)", "sum_i rho_i int phi_is (phi_ir' J_i,jk)'", h))
    p_ax = np.einsum("sjrk->sjkr", h)          # p[s,j,k,r] = rho int phi_s (phi_k' J_jr)' = h[s,j,r,k]
    out.append(Term("p", "field", "(14)-(16)", "sum_i rho_i int phi_is (phi_ik' J_i,rj)'", p_ax))
    # (14): -(rho2 l2 v2'(0) + rho3 l3 v3'(0)) v1''(l1) v1'': vertical inertia of beams 2, 3 in the
    # horizontal junction force
    mprime = rho[1] * b2.length * b2.root[1] + rho[2] * b3.length * b3.root[1]
    out.append(Term("p", "field", "(14)", "-m'_j phi1r(l1) int phi1s phi1k''",
                    -np.einsum("j,r,sk->sjkr", mprime, b1.end[0], I1)))
    return out


def _bc_terms(modes: GlobalModes, beams) -> list[Term]:
    """Terms from the nonlinear parts of the boundary and matching conditions (the underlined ones)."""
    s = modes.structure
    b1, b2, b3 = beams
    rho, EI = s.rho, s.EI
    out = []
    # (25) vertical force at the junction, weighted with phi_1s(l1):
    #   rho2 int u2'' - rho3 int u3'': vertical inertia of the foreshortening of beams 2 and 3
    Bn = rho[1] * _nested(b2) - rho[2] * _nested(b3)                       # int_0^l int_0^x phi' phi'^T
    bd = np.einsum("s,jk->sjk", b1.end[0], Bn)
    out.append(Term("b", "bc", "(25)", "phi1s(l1) [rho2 int int phi2j' phi2k' - rho3 int int phi3j' phi3k']", bd))
    out.append(Term("d", "bc", "(25)", "phi1s(l1) [rho2 int int phi2j' phi2k' - rho3 int int phi3j' phi3k']", bd))
    #   -P v1'(l1): the horizontal junction force times the slope
    sigma = EI[1] * b2.root[3] - EI[2] * b3.root[3]
    out.append(Term("c", "bc", "(25)", "-sigma_j phi1k'(l1) phi1s(l1)",
                    -np.einsum("j,k,s->sjk", sigma, b1.end[1], b1.end[0])))
    mprime = rho[1] * b2.length * b2.root[1] + rho[2] * b3.length * b3.root[1]
    out.append(Term("p", "bc", "(25)", "m'_j phi1r(l1) phi1k'(l1) phi1s(l1)",
                    np.einsum("j,r,k,s->sjkr", mprime, b1.end[0], b1.end[1], b1.end[0])))
    #   E1I1 (v1' v1''^2 + v1'^2 v1''')(l1)
    E = b1.end
    e25 = -EI[0] * np.einsum("s,j,k,r->sjkr", E[0], E[1], E[2], E[2]) \
        - EI[0] * np.einsum("s,j,k,r->sjkr", E[0], E[1], E[1], E[3])
    out.append(Term("e", "bc", "(25)", "-E1I1 phi1s(l1) [phi1j' phi1k'' phi1r'' + phi1j' phi1k' phi1r'''](l1)", e25))
    # (24) moment at the junction, weighted with phi_1s'(l1): identically zero for the global modes
    # (equal slopes (23) and the linear moment balance), kept to show it
    e24 = EI[0] * np.einsum("s,j,k,r->sjkr", E[1], E[1], E[1], E[2])
    for i, b in ((1, b2), (2, b3)):
        R = b.root
        e24 = e24 - EI[i] * np.einsum("s,j,k,r->sjkr", E[1], R[1], R[1], R[2])
    out.append(Term("e", "bc", "(24)", "phi1s'(l1) [E1I1 phi1j' phi1k' phi1r''(l1) - sum EIi phi_ij' phi_ik' phi_ir''(0)]",
                    e24))
    # (18)-(21) free ends: identically zero (phi'' = phi''' = 0 there), kept to show it
    efree = 0.0
    for i, b in ((1, b2), (2, b3)):
        F = b.end
        efree = efree - EI[i] * (np.einsum("s,j,k,r->sjkr", F[0], F[1], F[2], F[2])
                                 + np.einsum("s,j,k,r->sjkr", F[0], F[1], F[1], F[3])) \
            + EI[i] * np.einsum("s,j,k,r->sjkr", F[1], F[1], F[1], F[2])
    out.append(Term("e", "bc", "(18)-(21)", "free-end shear and moment, nonlinear parts", efree))
    return out


def _shift_terms(modes: GlobalModes, beams, g: np.ndarray) -> list[Term]:
    """Inertia of the junction shift (22) in (15)-(16): rho2 u1''(l1) - (-rho3 u1''(l1)) -> g_s u1''(l1),
    u1(l1) = -1/2 q.A1.q."""
    A1 = _nested_end(beams[0])
    t = -np.einsum("s,jk->sjk", g, A1)
    return [Term("b", "shift", "(22),(15),(16)", "-g_s A1_jk", t),
            Term("d", "shift", "(22),(15),(16)", "-g_s A1_jk", t)]


def paper_terms(modes: GlobalModes, case=None, variant: str = "CNDM", *, junction_shift: bool = False,
                c: float | None = None, points: int | None = None, panels: int | None = None):
    """All terms of (39), each with its family and origin (see :class:`Term`), and the linear part.

    Returns
    -------
    linear : dict with M, K, mu, g
    terms : list of Term (only those the variant keeps)
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant {variant!r}; expected one of {VARIANTS}")
    if junction_shift and variant != "CNDM":
        raise ValueError("junction_shift applies to the CNDM only (the INDM linearizes (22): v2(0) = 0)")
    c, points, panels = _settings(case, c, points, panels)
    beams = tuple(_beam(modes, i, points, panels) for i in range(3))
    linear = linear_part(modes, c, beams)
    terms = _field_terms(modes, beams)
    if variant == "CNDM":
        terms += _bc_terms(modes, beams)
        if junction_shift:
            terms += _shift_terms(modes, beams, linear["g"])
    return linear, terms


def paper_coefficients(modes: GlobalModes, case=None, variant: str = "CNDM", *, junction_shift: bool = False,
                       c: float | None = None, points: int | None = None,
                       panels: int | None = None) -> dict[str, np.ndarray]:
    """The coefficient families of (39) (Appendix B, as re-derived in paper_form.md).

    Returns
    -------
    dict with M (n, n), K (n, n), mu (n, n), g (n,), a (n, n) [s, j], b, c, d (n, n, n) [s, j, k],
    e, h, p (n, n, n, n) [s, j, k, r], indexed as in (39); A1 = int_0^l1 phi1' phi1'^T (the junction
    shift u1(l1) = -1/2 q.A1.q).
    """
    linear, terms = paper_terms(modes, case, variant, junction_shift=junction_shift, c=c, points=points,
                                panels=panels)
    n = modes.n
    shapes = {"a": (n, n), "b": (n, n, n), "c": (n, n, n), "d": (n, n, n), "e": (n,) * 4, "h": (n,) * 4,
              "p": (n,) * 4}
    out = {k: np.zeros(v) for k, v in shapes.items()}
    for t in terms:
        out[t.family] = out[t.family] + t.value
    c_, points_, panels_ = _settings(case, c, points, panels)
    b1 = _beam(modes, 0, points_, panels_)
    out.update(linear, A1=_nested_end(b1))
    return out


def paper_rom(modes: GlobalModes, case=None, variant: str = "CNDM", *, output_shift: bool = True,
              junction_shift: bool = False, c: float | None = None, points: int | None = None,
              panels: int | None = None) -> PolyRom:
    """The paper's ROM (39) as a :class:`gmm.rom.PolyRom`.

    Parameters
    ----------
    modes : GlobalModes
    case : validate.case.Case, optional
        Damping c (13) and quadrature settings unless given explicitly.
    variant : "CNDM" or "INDM"
        Keep (CNDM) or drop (INDM) the terms from the nonlinear boundary and matching conditions.
    output_shift : bool
        Response v2(l2) = phi2(l2).q + u1(l1) (True: the physical displacement, as FE and LAGRANGE
        report it) or phi2(l2).q (False: the paper's plotted quantity). Forced True with
        ``junction_shift``.
    junction_shift : bool
        Add the inertia of the junction shift (22) to (15)-(16) (CNDM only; not in the paper).
    """
    co = paper_coefficients(modes, case, variant, junction_shift=junction_shift, c=c, points=points,
                            panels=panels)
    c_, points_, panels_ = _settings(case, c, points, panels)
    shift_out = output_shift or junction_shift
    name = variant + ("+shift" if junction_shift else "")
    return rom_from_coefficients(co, modes, name, output_shift=shift_out,
                                 info={"variant": variant, "junction_shift": junction_shift,
                                       "output_shift": shift_out, "c": c_, "quadrature": (points_, panels_)})


def rom_from_coefficients(co: dict, modes: GlobalModes, name: str, *, output_shift: bool = True,
                          info: dict | None = None) -> PolyRom:
    """A :class:`gmm.rom.PolyRom` from the families of (39) (a dict as :func:`paper_coefficients`
    returns): M0 = M, C = mu, A = a, M1[s, k, j] = b_sjk, M2[s, r, j, k] = p_sjkr, Q2 = c, D2 = d,
    Q3 = e, H3 = h; response v2(l2) = phi2(l2).q (+ u1(l1) = -1/2 q.A1.q with ``output_shift``)."""
    tip_lin = modes.phi(1, np.array([modes.structure.l[1]]))[:, 0]
    tip_quad = -0.5 * co["A1"] if output_shift else np.zeros_like(co["A1"])
    return PolyRom(name=name, M0=co["M"], C=co["mu"], K=co["K"], g=co["g"], A=co["a"],
                   M1=np.transpose(co["b"], (0, 2, 1)), M2=np.transpose(co["p"], (0, 3, 1, 2)),
                   Q2=co["c"], Q3=co["e"], D2=co["d"], H3=co["h"], tip_lin=tip_lin, tip_quad=tip_quad,
                   slope=slope_samples(modes), omega=modes.omega, info=dict(info or {}))


def lagrange_difference(co: dict, modes: GlobalModes, q, qd, qdd, ws_ddot, *, junction_shift: bool = True):
    """LAGRANGE residual minus CNDM residual of (39) at a state, as the derivation predicts it.

    With the junction shift in the trial functions, the Lagrangian model is the weak form with the
    admissible test functions phi_s + (d u1(l1) / d q_s)(0, 1, -1), the CNDM the same weak form with
    phi_s (paper_form.md, section 6), so for every state

        r_LAGRANGE_s - r_CNDM+shift_s = eps_s X,     eps_s = d u1(l1) / d q_s = -(A1 q)_s,
        X = sum_j g_j (q_j'' + omega_j^2 q_j) + m23 (ws'' + u1''(l1)) + m23 v1'(l1) v1''(l1),

    X being the horizontal force balance of beams 2 and 3 (int (15) - int (16)) to the order it
    enters. Without the shift (the paper's expansion (35)) the CNDM also lacks g_s u1''(l1).

    Parameters
    ----------
    co : dict from :func:`paper_coefficients` (needs A1, g)
    q, qd, qdd : ndarray (..., n)
    ws_ddot : float or ndarray (...,)
    """
    q, qd, qdd = (np.asarray(a, float) for a in (q, qd, qdd))
    A1, g = co["A1"], co["g"]
    L1 = np.array([modes.structure.l[0]])
    e0, e1 = modes.phi(0, L1, 0)[:, 0], modes.phi(0, L1, 1)[:, 0]
    m23 = modes.structure.m23
    u_dd = -(np.einsum("...j,jk,...k->...", qd, A1, qd) + np.einsum("...j,jk,...k->...", q, A1, qdd))
    X = (qdd + modes.omega**2 * q) @ g + m23 * (np.asarray(ws_ddot) + u_dd) + m23 * (q @ e1) * (qdd @ e0)
    out = -(q @ A1) * X[..., None]
    if not junction_shift:
        out = out + u_dd[..., None] * g
    return out
