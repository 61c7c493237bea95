"""The energy-consistent (Lagrangian, assumed-modes) ROM of a tree of beams on the moving base.

Written out below for the paper's T; :func:`tree_fields` is the same construction for any
planar tree with point masses (each beam's base moves with its parent's end, both components
turned by the junction angle), and is what :func:`lagrange_rom` uses.

Kinematics (chen2022 section 2; the sign convention of README, "Case files"). With the global modes phi_ij,

    v1 = phi1 . q,   v2 = phi2 . q + u1(l1),   v3 = phi3 . q - u1(l1)          (35) + (22)
    u_i(x) = -1/2 int_0^x v_i'^2 dy = -1/2 q . S_i(x) . q,
    S_i(x)_jk = int_0^x phi_ij' phi_ik' dy                                        (7)

so the junction shift v2(0) = -v3(0) = u1(l1) of the nonlinear matching condition (22) is kept
(the global modes have phi2(0) = phi3(0) = 0). Every velocity component of the kinetic energy
(11) relative to the base is linear in q' with q-dependent coefficients, w = (P(x) + R(x) q) . q':
    ==========================  ==========  ==========
    component                   P           R
    ==========================  ==========  ==========
    beam 1 vertical   v1'       phi1        0
    beam 1 horizontal u1'       0           -S1(x1)
    beam 2 vertical   v1'(l1) - u2'  phi1(l1)  +S2(x2)
    beam 2 horizontal v2'       phi2        -S1(l1)
    beam 3 vertical   v1'(l1) + u3'  phi1(l1)  -S3(x3)
    beam 3 horizontal -v3'      -phi3       -S1(l1)
    ==========================  ==========  ==========

(primes on v, u here are time rates). Hence T = 1/2 q'.M(q).q' + ws' b(q).q' + 1/2 m ws'^2 with

    M(q) = sum int rho (P + R q)(P + R q)^T = M0 + M1:q + M2:qq,
    b(q) = sum_horizontal int rho (P + R q) = g + A q.

The cross term with ws' gives, after Lagrange, ws'' b(q) + ws' (A - A^T) q'; A is symmetric
(the S_i are), so the base excitation is ws''(t) (g + A q): g_s = int rho2 phi2s - int rho3 phi3s
(the right side of (39)) and A = -int_0^l1 [rho1 (l1 - y) + rho2 l2 + rho3 l3] phi1' phi1'^T dy,
the axial inertia load of everything outboard times the foreshortening of beam 1 (a parametric
term). The curvature to cubic order (8), kappa = v'' (1 + v'^2 / 2), makes V (10)

    V = 1/2 sum EI int v''^2 + 1/2 sum EI int (v' v'')^2 = 1/2 K:qq + 1/4 E4:qqqq,

with E4 fully symmetric; the shift is rigid and adds no strain. Lagrange's equations
d/dt dL/dq' - dL/dq = Q (damping (13) linearized: Q = -mu q', see below) are generated from the
tensors, never typed in:
    M(q) q'' + [dM/dq q'] q' - 1/2 q' dM/dq q' + mu q' + K q + E4:qqq + ws'' (g + A q) = 0,
    D2[s,j,k]   = M1[s,j,k] - 1/2 M1[j,k,s]                       (q'q' terms, from M1)
    H3[s,j,k,r] = 2 M2[s,j,k,r] - M2[j,k,s,r]                     (q'q'q terms, from M2)
    Q3 = E4, Q2 = 0: this model's quadratic nonlinearity is inertial (M1, D2) and parametric (A).

Damping: (13) with v2, v3 including the shift would add terms c q q q'; they are dropped (their
ratio to mu q' is of the order of the squared slopes, on a damping that is itself uncertain),
so C = mu of :func:`gmm.linear.damping_matrix`.

Fifth order (``order=5``, ``[rom] order = 5``). The inextensible beam has v' = sin(theta),
so the exact foreshortening is u' = -(1 - sqrt(1 - v'^2)) = -(v'^2/2 + v'^4/8 + v'^6/16 + ...)
and the exact curvature kappa = v'' / sqrt(1 - v'^2), kappa^2 = v''^2 (1 + v'^2 + v'^4 + ...).
The cubic model keeps v'^2/2 and v''^2 (1 + v'^2); order 5 keeps the next terms everywhere --
the foreshortening of every beam and of every junction shift (the quartic Qu4, Qv4 of
:func:`junction_shifts5`, the T's v2(0) = -v3(0) = u1(l1) = -1/2 q.S1.q - 1/8 S4_1:qqqq), and
1/2 EI v'^4 v''^2 -- and keeps T and V to sixth order in the amplitude: the velocities gain
R3 qqq . q', M(q) gains M3:qqq + M4:qqqq (:func:`mass_tensors5`), b(q) gains A3:qqq, V gains
1/6 E6:q^6, and Lagrange's equations the quintic forces of :func:`quintic_equations`. At this
order the damping (13) is kept on the full transverse velocity as the FE applies it, the
junction-shift rates included (:func:`damping_tensors`): C(q) q' with C(q) to fourth order (the
cubic model's mu drops terms that are linear in the amplitude relative to it, a few percent
of the dissipation along the T-beam's orbit at its peak). ``tests/test_rom_order5.py`` checks every
energy against the exact kinematics: the errors fall as A^4 (order 3) and A^6 (order 5) in V,
as A^1 and A^5 in the dissipation.

Every integral is a composite Gauss-Legendre sum, the nested ones (S_i(x)) by the cumulative
quadrature matrix of :func:`gmm.quadrature.cumulative_matrix`; all of it vectorized over the
quadrature points. The response point is v2(l2) = phi2(l2) . q + u1(l1): ``tip_quad = -S1(l1)/2``.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, permutations

import numpy as np

from .linear import channels, damping_matrix, point_forces, response_tip, slope_samples
from .modes import GlobalModes
from .quadrature import cumulative_matrix, gauss_legendre
from .rom import PolyRom
from validate.case.topology import cos_sin_deg

# --------------------------------------------------------------------------- generic pieces


@dataclass(frozen=True)
class VelocityField:
    """One velocity component w = (P(x) + R(x) q) . q' sampled at quadrature points.

    Attributes
    ----------
    weight : ndarray (m,)
        rho(x) times the quadrature weight.
    P : ndarray (m, n)
    R : ndarray (m, n, n)
        R[i, s, k]: coefficient of q'_s q_k at point i.
    horizontal : bool
        A component along the base motion (enters the ws' cross term of T).
    along : float, optional
        Cosine of the angle between this component and the base motion (overrides
        ``horizontal``: 1 if horizontal else 0), for beams at any angle.
    R3 : ndarray (m, n, n, n, n), optional
        Order 5 only: R3[i, s, a, b, c], the coefficient of q'_s q_a q_b q_c (symmetric in
        a, b, c), so that w = (P + R q + R3 qqq) . q'.
    """

    weight: np.ndarray
    P: np.ndarray
    R: np.ndarray
    horizontal: bool = False
    along: float | None = None
    R3: np.ndarray | None = None

    @property
    def base_factor(self) -> float:
        if self.along is not None:
            return float(self.along)
        return 1.0 if self.horizontal else 0.0


def sym_pairs(T: np.ndarray, axes: tuple[int, int]) -> np.ndarray:
    """Symmetrize T over two of its axes."""
    return 0.5 * (T + np.swapaxes(T, *axes))


def sym_all(T: np.ndarray, first: int = 0) -> np.ndarray:
    """Symmetrize T over all its axes from ``first`` on (mean over the permutations)."""
    head = tuple(range(first))
    perms = list(permutations(range(first, T.ndim)))
    return sum(np.transpose(T, head + p) for p in perms) / len(perms)


def mass_tensors(fields: list[VelocityField]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M0, M1, M2 of M(q) = sum_fields int rho (P + R q)(P + R q)^T.

    M1[s, r, k] = int rho (P_s R_rk + R_sk P_r); M2[s, r, j, k] = int rho R_sj R_rk, symmetrized
    in (j, k) (which makes it symmetric in (s, r) as well).
    """
    n = fields[0].P.shape[1]
    M0, M1, M2 = np.zeros((n, n)), np.zeros((n, n, n)), np.zeros((n, n, n, n))
    for f in fields:
        wP = f.weight[:, None] * f.P
        M0 += f.P.T @ wP
        PR = np.einsum("is,irk->srk", wP, f.R)
        M1 += PR + np.transpose(PR, (1, 0, 2))
        M2 += np.einsum("i,isj,irk->srjk", f.weight, f.R, f.R)
    return M0, M1, sym_pairs(M2, (2, 3))


def mass_tensors5(fields: list[VelocityField]) -> tuple[np.ndarray, np.ndarray]:
    """M3, M4 of M(q) = ... + M3:qqq + M4:qqqq, the fifth-order part of
    sum_fields int rho (P + R q + R3 qqq)(P + R q + R3 qqq)^T:
        M3[s, r, a, b, c]    = int rho (P_s R3_rabc + R3_sabc P_r),
        M4[s, r, a, b, c, d] = int rho (R_sa R3_rbcd + R3_sabc R_rd), symmetrized in (a, b, c, d).

    The (R3 qqq)(R3 qqq)^T part is of degree 6 in M (8 in the energy) and is dropped: the
    energies are kept to sixth order, the forces to fifth.
    """
    n = fields[0].P.shape[1]
    M3, M4 = np.zeros((n,) * 5), np.zeros((n,) * 6)
    for f in fields:
        if f.R3 is None:
            continue
        wP = f.weight[:, None] * f.P
        PR = np.einsum("is,irabc->srabc", wP, f.R3)
        M3 += PR + np.transpose(PR, (1, 0, 2, 3, 4))
        RR = np.einsum("i,isa,irbcd->srabcd", f.weight, f.R, f.R3)
        M4 += RR + np.transpose(RR, (1, 0, 3, 4, 5, 2))
    return M3, sym_all(M4, 2)


def base_tensor3(fields: list[VelocityField]) -> np.ndarray:
    """A3 of b(q) = g + A q + A3:qqq (order 5): sum_horizontal int rho R3."""
    n = fields[0].P.shape[1]
    A3 = np.zeros((n,) * 4)
    for f in fields:
        e = f.base_factor
        if e and f.R3 is not None:
            A3 += e * np.einsum("i,isabc->sabc", f.weight, f.R3)
    return A3


def base_tensors(fields: list[VelocityField]) -> tuple[np.ndarray, np.ndarray]:
    """g, A of b(q) = sum_horizontal int rho (P + R q) (the ws' cross term of T)."""
    n = fields[0].P.shape[1]
    g, A = np.zeros(n), np.zeros((n, n))
    for f in fields:
        e = f.base_factor
        if e:
            g += e * (f.weight @ f.P)
            A += e * np.einsum("i,isk->sk", f.weight, f.R)
    return g, A


def bending_tensors(EIw: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K and E4 of V = 1/2 int EI (v''^2 + (v' v'')^2) = 1/2 K:qq + 1/4 E4:qqqq (10).

    Parameters
    ----------
    EIw : ndarray (m,)
        EI times the quadrature weight at every point (all beams concatenated).
    d1, d2 : ndarray (m, n)
        phi' and phi'' of every mode at those points.
    """
    K = d2.T @ (EIw[:, None] * d2)
    B = 0.5 * (d1[:, :, None] * d2[:, None, :] + d2[:, :, None] * d1[:, None, :])   # v' v'' = q.B.q
    T = np.einsum("i,ijk,irs->jkrs", EIw, B, B)                                    # (1/2)(qBq)^2 = 1/2 T:qqqq
    return K, 2.0 * sym_all(T)


def bending_tensor6(EIw: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """E6 of the sixth-order bending energy 1/2 int EI v'^4 v''^2 = 1/6 E6:q^6 (order 5).

    The exact curvature of the inextensible beam (v' = sin theta) is kappa = v'' / sqrt(1 - v'^2),
    so kappa^2 = v''^2 (1 + v'^2 + v'^4 + ...): the cubic model keeps 1 + v'^2 (10), this term
    is the next. With T6 = int EI d1 d1 d1 d1 d2 d2 (symmetric in its first four and its last two
    axes), E6 = 3 sym(T6), the mean over the 15 placements of the two d2 axes.
    """
    T6 = np.einsum("i,ia,ib,ic,id,ie,if->abcdef", EIw, d1, d1, d1, d1, d2, d2, optimize=True)
    return 3.0 * _sym_placements(T6)


def _sym_placements(T6: np.ndarray) -> np.ndarray:
    """Full symmetrization of a 6-index tensor that is symmetric in its axes (0..3) and (4, 5):
    the mean over the 15 ways to place the last two axes among six."""
    out = np.zeros_like(T6)
    pairs = list(combinations(range(6), 2))
    for p in pairs:
        rest = [i for i in range(6) if i not in p]
        order = [0] * 6                       # order[target position] = source axis
        for src, dst in zip(range(4), rest):
            order[dst] = src
        order[p[0]], order[p[1]] = 4, 5
        out += np.transpose(T6, order)
    return out / len(pairs)


def quintic_equations(M3, M4, A3, E6) -> dict:
    """The fifth-order tensors of Lagrange's equations of T = 1/2 q'.M(q).q' with
    M(q) = ... + M3:qqq + M4:qqqq, V = ... + 1/6 E6:q^6 and the base term ws' A3:qqq . q'.

    With M_d symmetric in its d coordinate slots, d/dt dT/dq' - dT/dq gives for each degree d
    the velocity tensor G_d[s, j, k, ...] = d (M_d[s, k, j, ...] - 1/2 M_d[j, k, s, ...]),
    symmetrized in (j, k) (d = 1, 2 are D2 and H3): H4 = G_3, H5 = G_4; Q5 = E6; A3 must be
    fully symmetric (a gradient, the base motion then enters as ws'' A3:qqq alone)."""
    asym = max(np.abs(A3 - np.transpose(A3, p)).max() for p in ((1, 0, 2, 3), (2, 1, 0, 3), (3, 1, 2, 0)))
    if asym > 1e-10 * max(np.abs(A3).max(), 1e-300):
        raise ValueError(f"base-excitation tensor A3 is not symmetric (relative {asym:.1e})")
    H4 = 3.0 * (np.transpose(M3, (0, 2, 1, 3, 4)) - 0.5 * np.transpose(M3, (2, 0, 1, 3, 4)))
    H5 = 4.0 * (np.transpose(M4, (0, 2, 1, 3, 4, 5)) - 0.5 * np.transpose(M4, (2, 0, 1, 3, 4, 5)))
    return dict(M3=M3, M4=M4, A3=A3, Q5=E6, H4=sym_pairs(H4, (1, 2)), H5=sym_pairs(H5, (1, 2)))


def lagrange_equations(name: str, M0, M1, M2, K, E4, g, A, C, tip_lin, tip_quad, slope, omega,
                       higher: dict | None = None, drive: str = "base", second: dict | None = None,
                       **info) -> PolyRom:
    """Lagrange's equations of T = 1/2 q'.M(q).q' + ws' (g + A q).q', V = 1/2 K:qq + 1/4 E4:qqqq
    as a :class:`gmm.rom.PolyRom` (module docstring for the formulas).

    ``M1`` must be symmetric in its first two axes, ``M2`` in (0, 1) and (2, 3), ``A`` symmetric
    (else the ws' (A - A^T) q' term, which a PolyRom cannot hold, would be lost)."""
    asym = np.abs(A - A.T).max() / max(np.abs(A).max(), 1e-300)
    if asym > 1e-10:
        raise ValueError(f"base-excitation tensor A is not symmetric (relative {asym:.1e})")
    D2 = M1 - 0.5 * np.transpose(M1, (2, 0, 1))            # D2[s,j,k] = M1[s,j,k] - 1/2 M1[j,k,s]
    H3 = 2.0 * M2 - np.transpose(M2, (2, 0, 1, 3))         # H3[s,j,k,r] = 2 M2[s,j,k,r] - M2[j,k,s,r]
    n = len(g)
    return PolyRom(name=name, M0=M0, C=C, K=K, g=g, A=A, M1=M1, M2=M2, Q2=np.zeros((n, n, n)), Q3=E4,
                   D2=sym_pairs(D2, (1, 2)), H3=sym_pairs(H3, (1, 2)), tip_lin=tip_lin, tip_quad=tip_quad,
                   slope=slope, omega=omega, info=info, drive=drive, **(higher or {}), **(second or {}))


# --------------------------------------------------------------------------- the T-beam


@dataclass(frozen=True)
class _BeamRule:
    x: np.ndarray
    w: np.ndarray
    phi: np.ndarray        # (m, n)
    d1: np.ndarray
    d2: np.ndarray
    S: np.ndarray          # (m, n, n) int_0^x phi' phi'^T
    S_end: np.ndarray      # (n, n)    int_0^l phi' phi'^T
    S4: np.ndarray | None = None       # (m, n, n, n, n) int_0^x phi' phi' phi' phi' (order 5)
    S4_end: np.ndarray | None = None   # (n, n, n, n)


def _beam_rule(modes: GlobalModes, beam: int, points: int, panels: int, order: int = 3) -> _BeamRule:
    L = modes.structure.l[beam]
    x, w = gauss_legendre(0.0, L, points, panels)
    Cm = cumulative_matrix(0.0, L, points, panels)
    phi, d1, d2 = (modes.phi(beam, x, k).T for k in (0, 1, 2))
    dd = d1[:, :, None] * d1[:, None, :]
    S = np.einsum("ij,jab->iab", Cm, dd)
    S4 = S4_end = None
    if order == 5:
        d4 = np.einsum("ia,ib,ic,id->iabcd", d1, d1, d1, d1)
        S4 = (Cm @ d4.reshape(len(x), -1)).reshape(d4.shape)
        S4_end = np.einsum("i,iabcd->abcd", w, d4)
    return _BeamRule(x=x, w=w, phi=phi, d1=d1, d2=d2, S=S, S_end=np.einsum("i,iab->ab", w, dd), S4=S4, S4_end=S4_end)


def tbeam_fields(modes: GlobalModes, points: int = 24, panels: int = 4):
    """The six velocity components of the module docstring and the three beam rules."""
    s = modes.structure
    b1, b2, b3 = (_beam_rule(modes, i, points, panels) for i in range(3))
    n = modes.n
    a = modes.phi(0, np.array([s.l[0]]))[:, 0]                        # phi1(l1)
    zero = lambda r: np.zeros((len(r.x), n, n))                         # noqa: E731
    tile = lambda r, M: np.broadcast_to(M, (len(r.x), n, n))            # noqa: E731
    along = lambda r, v: np.broadcast_to(v, (len(r.x), n))              # noqa: E731
    fields = [
        VelocityField(s.rho[0] * b1.w, b1.phi, zero(b1)),
        VelocityField(s.rho[0] * b1.w, np.zeros_like(b1.phi), -b1.S, horizontal=True),
        VelocityField(s.rho[1] * b2.w, along(b2, a), b2.S),
        VelocityField(s.rho[1] * b2.w, b2.phi, -tile(b2, b1.S_end), horizontal=True),
        VelocityField(s.rho[2] * b3.w, along(b3, a), -b3.S),
        VelocityField(s.rho[2] * b3.w, -b3.phi, -tile(b3, b1.S_end), horizontal=True),
    ]
    return fields, (b1, b2, b3)


def junction_shifts(modes: GlobalModes, rules: list[_BeamRule]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Quadratic parts of each beam's start displacement in its own frame, parents first.

    With U_i(x) = u_i . q + q . (Qu_i - 1/2 S_i(x)) . q and V_i(x) = phi_i(x) . q + q . Qv_i . q,
    a beam from the base has Qu = Qv = 0 and a child c of p at the junction angle alpha_c
    inherits the parent's end displacement turned into its frame (22):
        Qu_c =  cos(alpha_c) (Qu_p - 1/2 S_p(l_p)) + sin(alpha_c) Qv_p,
        Qv_c = -sin(alpha_c) (Qu_p - 1/2 S_p(l_p)) + cos(alpha_c) Qv_p.

    For the T: Qu_2 = Qu_3 = 0, Qv_2 = -Qv_3 = -1/2 S_1(l1) (v2(0) = -v3(0) = u1(l1)).

    Returns
    -------
    Qu, Qv : lists of ndarray (n, n), one per beam
    """
    Qu, Qv, _, _ = junction_shifts5(modes, rules, order=3)
    return Qu, Qv


def junction_shifts5(modes: GlobalModes, rules: list[_BeamRule], order: int = 5):
    """:func:`junction_shifts` and, at order 5, the quartic parts Qu4_i, Qv4_i (n, n, n, n) of
    each beam's start displacement, from the exact foreshortening of the inextensible beam,
    u_i(x) = -int_0^x (1 - sqrt(1 - v_i'^2)) = -int_0^x (v_i'^2 / 2 + v_i'^4 / 8 + ...), i.e.
    -1/2 q.S_i(x).q - 1/8 S4_i(x):qqqq: the same recursion with S_p(l_p)/2 -> S4_p(l_p)/8.
    (Qu4, Qv4 are None at order 3.)"""
    s = modes.structure
    n = modes.n
    Qu: list = [None] * s.nb
    Qv: list = [None] * s.nb
    Qu4: list = [None] * s.nb
    Qv4: list = [None] * s.nb
    for i in range(s.nb):                    # parents come first in a TreeStructure
        p = s.parent[i]
        if p < 0:
            Qu[i], Qv[i] = np.zeros((n, n)), np.zeros((n, n))
            if order == 5:
                Qu4[i], Qv4[i] = np.zeros((n,) * 4), np.zeros((n,) * 4)
            continue
        ca, sa = s.junction(i)
        u_end = Qu[p] - 0.5 * rules[p].S_end
        Qu[i] = ca * u_end + sa * Qv[p]
        Qv[i] = -sa * u_end + ca * Qv[p]
        if order == 5:
            u4 = Qu4[p] - 0.125 * rules[p].S4_end
            Qu4[i] = ca * u4 + sa * Qv4[p]
            Qv4[i] = -sa * u4 + ca * Qv4[p]
    return Qu, Qv, (Qu4 if order == 5 else None), (Qv4 if order == 5 else None)


def tree_fields(modes: GlobalModes, points: int = 24, panels: int = 4, order: int = 3):
    """Velocity components of every beam and point mass of a tree, in each beam's own frame:

    ==============================  ===============  ========================  ==========
    component                       P                R                         base factor
    ==============================  ===============  ========================  ==========
    beam i axial      U_i'          u_i              2 Qu_i - S_i(x)           e . a_i
    beam i transverse V_i'          phi_i(x)         2 Qv_i                    e . n_i
    mass at end i, axial            u_i              2 Qu_i - S_i(l_i)         e . a_i
    mass at end i, transverse       phi_i(l_i)       2 Qv_i                    e . n_i
    rotary inertia at end i         phi_i'(l_i)      0                         0
    ==============================  ===============  ========================  ==========

    (:func:`junction_shifts` for Qu, Qv; primes here are time rates). At ``order = 5`` each
    component also carries R3 = 4 (Qu4_i - S4_i(x)/8) (axial) or 4 Qv4_i (transverse), the rate
    of the quartic foreshortening (:func:`junction_shifts5`). The kinetic energy of the
    speed |ws' e + U' a_i + V' n_i|^2 is frame-invariant, so the components of all beams add up
    in T. The rotation rate of a rotary inertia is kept to first order (phi_i'(l_i) . q'), which
    drops its q q q' q' terms (the beams' own rotary inertia is neglected altogether, as in
    Euler-Bernoulli theory). For the T the table is the module docstring's, sign for sign up to
    the sign of each component (which T does not see).

    Returns
    -------
    fields : list of VelocityField
    rules : list of _BeamRule, one per beam
    """
    s = modes.structure
    n = modes.n
    rules = [_beam_rule(modes, i, points, panels, order) for i in range(s.nb)]
    Qu, Qv, Qu4, Qv4 = junction_shifts5(modes, rules, order)
    five = order == 5
    pa, pn = s.base_projection()
    fields = []
    for i, r in enumerate(rules):
        m = len(r.x)
        u = modes.axial[:, i]
        ax3 = 4.0 * Qu4[i][None] - 0.5 * r.S4 if five else None
        tr3 = np.broadcast_to(4.0 * Qv4[i], (m,) + (n,) * 4) if five else None
        fields.append(VelocityField(s.rho[i] * r.w, np.broadcast_to(u, (m, n)), 2.0 * Qu[i][None] - r.S,
                                    along=pa[i], R3=ax3))
        fields.append(VelocityField(s.rho[i] * r.w, r.phi, np.broadcast_to(2.0 * Qv[i], (m, n, n)), along=pn[i],
                                    R3=tr3))
        if s.m_end[i]:
            fields += end_fields(modes, r, (Qu, Qv, Qu4, Qv4), i, s.m_end[i], (pa[i], pn[i]))
        if s.J_end[i]:
            slope = modes.phi(i, np.array([s.l[i]]), 1)[:, 0]
            fields.append(VelocityField(np.array([s.J_end[i]]), slope[None], np.zeros((1, n, n)), along=0.0))
    return fields, rules


def end_fields(modes: GlobalModes, rule: _BeamRule, shifts, i: int, weight: float, along) -> list[VelocityField]:
    """The axial and transverse velocity components of the end of beam i (a point mass's, or a
    point force's with weight 1), as rows of :func:`tree_fields`; ``shifts`` = (Qu, Qv, Qu4, Qv4)
    of :func:`junction_shifts5`, ``along`` the cosines (d . a_i, d . n_i) to a direction d."""
    Qu, Qv, Qu4, Qv4 = shifts
    five = Qu4 is not None
    u = modes.axial[:, i]
    tip = modes.phi(i, np.array([modes.structure.l[i]]))[:, 0]
    w = np.array([float(weight)])
    return [VelocityField(w, u[None], (2.0 * Qu[i] - rule.S_end)[None], along=along[0],
                          R3=(4.0 * Qu4[i] - 0.5 * rule.S4_end)[None] if five else None),
            VelocityField(w, tip[None], (2.0 * Qv[i])[None], along=along[1],
                          R3=(4.0 * Qv4[i])[None] if five else None)]


def force_tensors(modes: GlobalModes, forces, points: int = 24, panels: int = 4, order: int = 3):
    """f, B (, B3 at order 5) of the generalized force of fixed-direction point forces at beam ends,
    Q(q) = F(t) (f + B q + B3:qqq), for ``forces`` = [(beam index, weight a_k, direction deg)].

    A force F(t) a_k d_k at the end r_k(q) of beam i has the potential -F(t) a_k d_k . r_k(q), so
    Q_s = F(t) a_k d_k . dr_k/dq_s: the end's velocity components w = (P + R q + R3 qqq) . q' of
    :func:`end_fields` are the rows of dr_k/dq, and (f, B, B3) is the point's (g, A, A3) of
    :func:`base_tensors` with rho -> 1 and the cosines taken to d_k instead of the base motion.
    B is symmetric (the Hessian of d_k . r_k). The parent beams' foreshortening moves the point,
    so a force along a beam's axis also loads the modes parametrically, as ws'' A does.
    """
    s = modes.structure
    rules = [_beam_rule(modes, i, points, panels, order) for i in range(s.nb)]
    shifts = junction_shifts5(modes, rules, order)
    fields = []
    for i, weight, deg in forces:
        t = float(s.theta_deg[i])
        fields += end_fields(modes, rules[i], shifts, i, weight,
                             (cos_sin_deg(deg - t)[0], cos_sin_deg(deg - t)[1]))
    f, B = base_tensors(fields)
    return (f, B, base_tensor3(fields)) if order == 5 else (f, B, None)


def damping_tensors(modes: GlobalModes, rules: list[_BeamRule], Qv, Qv4, c: float) -> dict:
    """C1 .. C4 of the damping (13) on the full transverse velocity (order 5).

    (13) damps the transverse velocity of every beam relative to the base, which for a child
    beam includes the rate of its junction shift: V_i' = (phi_i + 2 Qv_i q + 4 Qv4_i qqq) . q'.
    Its dissipation function D = c/2 sum int V_i'^2 = 1/2 q'.C(q).q' is the kinetic-energy
    construction with rho -> c on the transverse components alone (:func:`mass_tensors`,
    :func:`mass_tensors5`), and the force is dD/dq' = C(q) q', C(q) = mu + C1:q + ... + C4:qqqq.
    The cubic model keeps mu alone (module docstring).
    """
    n = modes.n
    fields = []
    for i, r in enumerate(rules):
        m = len(r.x)
        fields.append(VelocityField(c * r.w, r.phi, np.broadcast_to(2.0 * Qv[i], (m, n, n)),
                                    R3=np.broadcast_to(4.0 * Qv4[i], (m,) + (n,) * 4)))
    _, C1, C2 = mass_tensors(fields)
    C3, C4 = mass_tensors5(fields)
    return dict(C1=C1, C2=C2, C3=C3, C4=C4)


def lagrange_rom(modes: GlobalModes, case=None, *, c: float | None = None, points: int | None = None,
                 panels: int | None = None, order: int | None = None) -> PolyRom:
    """The Lagrangian ROM ("LAGRANGE") of a tree of beams with the junction shifts (22)
    (:func:`tree_fields`); for the T the paper's structure with the shift of (22).

    Parameters
    ----------
    modes : GlobalModes
    case : validate.case.Case, optional
        Supplies the damping c of (13) (0 for ``model = "none"``) and the quadrature
        (``[gmm] quadrature_points``, ``panels``) unless given explicitly.
    c : float, optional
        Distributed viscous damping coefficient, N s/m^2.
    points, panels : int, optional
        Gauss points per panel and panels per beam.
    order : {3, 5}, optional
        Truncation of the forces in the amplitude (default the case's ``[rom] order``, else 3):
        3 is the cubic model of the module docstring; 5 expands the exact inextensible
        kinematics one order further -- the foreshortening to v'^4/8 beside v'^2/2 in every beam
        and in the junction shifts (:func:`junction_shifts5`), the curvature energy to
        1/2 EI v'^4 v''^2 (:func:`bending_tensor6`) -- and keeps the energies to sixth order:
        quartic and quintic forces (:func:`mass_tensors5`, :func:`quintic_equations`).

    The response point is the transverse displacement of the response beam's free end,
    V_r(l_r) = phi_r(l_r) . q + q . Qv_r . q (the T's v2(l2) = phi2(l2) . q + u1(l1)).
    """
    if c is None:
        c = 0.0 if case is None else case.damping.c
    points = points or (case.gmm.quadrature_points if case is not None else 24)
    panels = panels or (case.gmm.panels if case is not None else 4)
    if order is None:
        rs = getattr(case, "rom", None)
        order = getattr(rs, "order", 3) if rs is not None else 3
    if order not in (3, 5):
        raise ValueError(f"order {order!r}; expected 3 or 5")
    s = modes.structure
    fields, rules = tree_fields(modes, points, panels, order)
    M0, M1, M2 = mass_tensors(fields)
    g, A = base_tensors(fields)
    EIw = np.concatenate([s.EI[i] * r.w for i, r in enumerate(rules)])
    d1, d2 = np.concatenate([r.d1 for r in rules]), np.concatenate([r.d2 for r in rules])
    K, E4 = bending_tensors(EIw, d1, d2)
    _, Qv, _, Qv4 = junction_shifts5(modes, rules, order)
    A3 = base_tensor3(fields) if order == 5 else None
    forces = point_forces(modes, case)
    second = {}
    if forces:                 # the forces drive it instead of the base: g, A, A3 hold -(f, B, B3)
        cos, sin = channels(forces)
        g, A, A3 = (None if T is None else -T for T in force_tensors(modes, cos, points, panels, order))
        if sin is not None:    # out of phase: the sin(Omega t) channel
            g2, A2, A32 = (None if T is None else -T for T in force_tensors(modes, sin, points, panels, order))
            second = dict(g2=g2, A2=A2, A32=A32)
    higher = None
    if order == 5:
        higher = quintic_equations(*mass_tensors5(fields), A3, bending_tensor6(EIw, d1, d2))
        higher["tip_quart"] = Qv4[s.response]
        higher.update(damping_tensors(modes, rules, Qv, Qv4, c))
    name = "LAGRANGE" if order == 3 else "LAGRANGE5"
    return lagrange_equations(name, M0, M1, M2, K, E4, g, A, damping_matrix(modes, c, points, panels),
                              tip_lin=response_tip(modes), tip_quad=Qv[s.response], slope=slope_samples(modes),
                              omega=modes.omega, higher=higher, junction_shift=True, c=c,
                              quadrature=(points, panels), order=order, drive="force" if forces else "base",
                              second=second)


# --------------------------------------------------------------------------- energy


def kinetic_energy(rom: PolyRom, q, qd) -> np.ndarray:
    """1/2 q'.M(q).q' (relative motion only) for q, qd of shape (n,) or (m, n)."""
    q, qd = np.atleast_2d(q), np.atleast_2d(qd)
    M = rom.M0[None] + np.einsum("srk,mk->msr", rom.M1, q) + np.einsum("srjk,mj,mk->msr", rom.M2, q, q)
    if rom.order == 5:
        M = (M + np.einsum("srabc,ma,mb,mc->msr", rom.M3, q, q, q, optimize=True)
             + np.einsum("srabcd,ma,mb,mc,md->msr", rom.M4, q, q, q, q, optimize=True))
    return 0.5 * np.einsum("ms,msr,mr->m", qd, M, qd)


def potential_energy(rom: PolyRom, q) -> np.ndarray:
    """V(q) = 1/2 K:qq + 1/3 Q2:qqq + 1/4 Q3:qqqq (+ 1/6 Q5:q^6 at order 5) for a ROM whose
    Q2, Q3, Q5 are gradients of a potential (true of the Lagrangian model: Q2 = 0, Q3 = E4 and
    Q5 = E6 fully symmetric)."""
    q = np.atleast_2d(q)
    V = (0.5 * np.einsum("mj,jk,mk->m", q, rom.K, q) + np.einsum("sjk,ms,mj,mk->m", rom.Q2, q, q, q) / 3.0
         + 0.25 * np.einsum("sjkr,ms,mj,mk,mr->m", rom.Q3, q, q, q, q))
    if rom.order == 5:
        V = V + np.einsum("sabcde,ms,ma,mb,mc,md,me->m", rom.Q5, q, q, q, q, q, q, optimize=True) / 6.0
    return V


def energy(rom: PolyRom, q, qd) -> np.ndarray:
    """1/2 q'.M(q).q' + V(q): conserved by an undamped, unforced Lagrangian ROM."""
    return kinetic_energy(rom, q, qd) + potential_energy(rom, q)
