"""Between the corotational model's nodal coordinates and beam fields u(x), v(x).

Nodes carry the displacement d = u a + v n relative to the base (a the beam's axis, n its left
normal) and the rotation theta of the cross section, which for an Euler-Bernoulli beam is the
rotation of the tangent, theta = atan2(v', 1 + u') -- the same map as the exudyn Beam2D nodes in
:func:`fem.fields.coordinates_from_state`.
"""
from __future__ import annotations

import numpy as np

from validate.results import InitialState

from ..fields import fields_at, states_by_beam
from .element import local_state


def _hermite(xi: np.ndarray, le: float) -> np.ndarray:
    xi2, xi3 = xi * xi, xi * xi * xi
    return np.stack([1 - 3 * xi2 + 2 * xi3, le * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, le * (xi3 - xi2)], axis=-1)


def beam_transverse(model, beam: str, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Linearized transverse displacement v(x) (m, ...) along the beam's left normal from free
    coordinates q (n, ...): the element's cubic Hermite field of n . d and theta (exact for the
    small displacements of mode shapes)."""
    bm = model.beam(beam)
    x = np.clip(np.asarray(x, float), 0.0, bm.length)
    full = model.mesh.full(q)                               # (nn, 3, ...)
    nodes = np.array(bm.nodes)
    ne = bm.n_elements
    le = bm.length / ne
    e = np.minimum((x / le).astype(int), ne - 1)
    xi = x / le - e
    vn = np.einsum("k,nk...->n...", bm.normal, full[nodes, :2])
    th = full[nodes, 2]
    S = _hermite(xi, le)
    ext = (slice(None),) + (None,) * (q.ndim - 1)
    return (S[:, 0][ext] * vn[e] + S[:, 1][ext] * th[e] + S[:, 2][ext] * vn[e + 1] + S[:, 3][ext] * th[e + 1])


def node_displacements(model, beam: str, q: np.ndarray) -> np.ndarray:
    """(nodes, 3) displacements and rotations of a beam's nodes."""
    return model.mesh.full(q)[np.array(model.beam(beam).nodes)]


def coordinates_from_state(model, state: InitialState) -> tuple[np.ndarray, np.ndarray]:
    """Free coordinates q and velocities v (n,) relative to the base of an
    :class:`InitialState`: u, v and their rates splined in x, d = u a + v n, theta =
    atan2(v', 1 + u'). A junction node takes the values of the first beam that reaches it (the
    parent, meshed first); the clamped node stays at zero.

    Raises
    ------
    ValueError
        If the state does not describe every beam of the model.
    """
    mesh = model.mesh
    by_name = states_by_beam(state, [bm.name for bm in mesh.beams])
    nn = len(mesh.xy)
    qn, vn = np.zeros((nn, 3)), np.zeros((nn, 3))
    done = set()
    order = sorted(range(len(mesh.beams)), key=lambda i: mesh.beams[i].elements[0])   # meshing order
    for i in order:
        bm = mesh.beams[i]
        s = bm.s
        (u, v, ud, vd), (up, vp, udp, vdp) = fields_at(by_name[bm.name], s)
        a, n = bm.axis, bm.normal
        c1, c2 = 1.0 + up, vp
        for k, node in enumerate(bm.nodes):
            if node in done:
                continue
            qn[node, :2] = u[k] * a + v[k] * n
            vn[node, :2] = ud[k] * a + vd[k] * n
            qn[node, 2] = np.arctan2(c2[k], c1[k])
            vn[node, 2] = (c1[k] * vdp[k] - c2[k] * udp[k]) / (c1[k] ** 2 + c2[k] ** 2)
            done.add(node)
    live = mesh.dof >= 0
    q, v = np.zeros(mesh.n), np.zeros(mesh.n)
    q[mesh.dof[live]] = qn[live]
    v[mesh.dof[live]] = vn[live]
    return q, v


def kinetic_energy_gap(model, q: np.ndarray, v: np.ndarray, gauss: int = 6) -> tuple[float, float]:
    """Kinetic energy of the constant-mass formulation, 1/2 v^T M v, and of the full
    corotational field of the same state (what the constant mass neglects).

    The full field of an element: x(xi) = x1 + xi (x2 - x1) + w_l(xi) e2, the chord's linear
    field plus the cubic local deflection w_l = H2(xi) th1l + H4(xi) th2l (Hermite functions on
    the current chord length l) along the corotated normal e2; its velocity is the central
    difference in tau of x(q + tau v), integrated with ``gauss`` points per element. At the
    reference state both energies are the same quadratic form.

    Returns
    -------
    (T_constant, T_field) : float
    """
    mesh = model.mesh
    T_const = 0.5 * float(v @ model.asm.mass_times(v))
    xg, wg = np.polynomial.legendre.leggauss(gauss)
    xi = 0.5 * (xg + 1.0)
    wg = 0.5 * wg
    eps = 1e-7 * max(1.0, float(np.abs(v).max())) ** -1

    def positions(qq):
        full = mesh.full(qq)
        out = np.empty((mesh.ne, gauss, 2))
        for e in range(mesh.ne):
            a, b = mesh.conn[e]
            p = np.r_[full[a], full[b]]
            l, c, s, u_l, t1, t2 = local_state(mesh.ref[e], p)
            x1 = mesh.xy[a] + full[a, :2]
            x2 = mesh.xy[b] + full[b, :2]
            H = _hermite(xi, l)                              # deflection over the current chord
            w = H[:, 1] * t1 + H[:, 3] * t2
            e2 = np.array([-s, c])
            out[e] = x1[None] + xi[:, None] * (x2 - x1)[None] + w[:, None] * e2[None]
        return out

    vel = (positions(q + eps * v) - positions(q - eps * v)) / (2.0 * eps)
    le = mesh.ref[:, 0]
    T_field = 0.5 * float(np.sum(mesh.rhoA[:, None] * le[:, None] * wg[None, :] * np.sum(vel * vel, axis=2)))
    for node, m in mesh.point_masses.items():
        d = mesh.dof[node, :2]
        T_field += 0.5 * m * float(sum(v[k] ** 2 for k in d if k >= 0))
    for node, J in mesh.point_inertias.items():
        k = mesh.dof[node, 2]
        T_field += 0.5 * J * float(v[k] ** 2) if k >= 0 else 0.0
    return T_const, T_field
