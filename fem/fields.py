"""Between nodal coordinates and beam fields: axial u(x) and transverse v(x) along each beam.

The GMM side describes a beam by its axial displacement u and its transverse displacement v
along the left normal n (axis a turned by +90 deg), in the base frame, as functions of the
reference arc length x. The FE nodes carry

- ANCF: displacement d = u a + v n and slope displacement d' = u' a + v' n (the slope is
  r' = (1 + u') a + v' n); elements interpolate d with cubic Hermite functions.
- Beam2D: displacement d = u a + v n and the rotation of the cross section, which starts equal
  to the rotation of the tangent, theta = atan2(v', 1 + u') (no shear strain at t0); elements
  interpolate d linearly.
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from validate.results import InitialState

from .build import FeModel


def hermite(xi: np.ndarray, le: float) -> np.ndarray:
    """Cubic Hermite shape functions (m, 4) on an element of length le: r(xi) = S1 r_a + S2 r'_a
    + S3 r_b + S4 r'_b."""
    xi2, xi3 = xi * xi, xi * xi * xi
    return np.stack([1 - 3 * xi2 + 2 * xi3, le * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, le * (xi3 - xi2)], axis=-1)


def beam_displacements(model: FeModel, beam: str, q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Displacement (m, 2, ...) of the beam axis at reference arc lengths ``x`` from nodal
    coordinates ``q`` (ndof, ...) (columns of q, e.g. mode shapes, are carried along), with the
    element's own interpolation."""
    bm = model.beam(beam)
    x = np.clip(np.asarray(x, float), 0.0, bm.length)
    idx = model.node_indices(bm.nodes)                     # (n+1, ncoord)
    ne = bm.n_elements
    le = bm.length / ne
    e = np.minimum((x / le).astype(int), ne - 1)
    xi = x / le - e
    qn = q[idx]                                             # (n+1, ncoord, ...)
    ext = (slice(None), None) + (None,) * (q.ndim - 1)      # broadcast (m,) over (m, 2, ...)
    if model.element == "ancf":
        S = hermite(xi, le)                                # (m, 4)
        a, b = qn[e], qn[e + 1]
        return (S[:, 0][ext] * a[:, 0:2] + S[:, 1][ext] * a[:, 2:4]
                + S[:, 2][ext] * b[:, 0:2] + S[:, 3][ext] * b[:, 2:4])
    return (1 - xi)[ext] * qn[e, 0:2] + xi[ext] * qn[e + 1, 0:2]


def beam_fields(model: FeModel, beam: str, q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v): displacement along the beam's axis and left normal at ``x``, relative to the base
    node (whose displacement is subtracted)."""
    bm = model.beam(beam)
    d = beam_displacements(model, beam, q, x)
    base = q[model.node_indices([model.base_nodes[0]])[0][:2]]
    d = d - base[None]
    return np.einsum("k,mk...->m...", bm.axis, d), np.einsum("k,mk...->m...", bm.normal, d)


def _spline(x, y):
    return CubicSpline(np.asarray(x, float), np.asarray(y, float), bc_type="not-a-knot")


def states_by_beam(state: InitialState, names) -> dict:
    """The state's fields per beam name; ``ValueError`` if a beam of ``names`` has none."""
    by_name = {b.beam: b for b in state.beams}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise ValueError(f"initial state has no field for beam(s) {', '.join(missing)}; it describes "
                         + ", ".join(by_name))
    return by_name


def fields_at(st, s: np.ndarray) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """(u, v, u', v') and their rates' (u_dot, v_dot, u_dot', v_dot') of one beam's sampled state
    ``st`` at arc lengths ``s``, by not-a-knot cubic splines in x (absent rates are zero):
    ((u, v, ud, vd), (u', v', ud', vd'))."""
    zeros = np.zeros_like(np.asarray(st.x, float))
    sp = {k: _spline(st.x, getattr(st, k) if getattr(st, k) is not None else zeros)
          for k in ("u", "v", "u_dot", "v_dot")}
    keys = ("u", "v", "u_dot", "v_dot")
    return tuple(sp[k](s) for k in keys), tuple(sp[k](s, 1) for k in keys)


def coordinates_from_state(model: FeModel, state: InitialState, base_shift: np.ndarray | None = None,
                           base_velocity: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Nodal coordinates and velocities (ndof,) of an :class:`InitialState`.

    Each beam's sampled u, v (and rates) are interpolated by cubic splines in x and mapped to
    position ref + u a + v n and slope (1 + u') a + v' n (rotation atan2(v', 1 + u') for
    Beam2D). ``base_shift``/``base_velocity`` (2,) are added to every node: the base's own
    displacement and velocity when the model works in the inertial frame ("prescribed").
    Junction nodes take the parent beam's values; ANCF tied nodes are set from their parent's
    coordinates through the tie, so the constraints hold exactly at t0.

    Raises
    ------
    ValueError
        If the state does not describe every beam of the model.
    """
    nd = model.ndof
    q, qd = np.zeros(nd), np.zeros(nd)
    shift = np.zeros(2) if base_shift is None else np.asarray(base_shift, float)
    vel = np.zeros(2) if base_velocity is None else np.asarray(base_velocity, float)
    by_name = states_by_beam(state, [bm.name for bm in model.beams])
    done: set[int] = set()
    for bm in model.beams:
        s = bm.s
        (u, v, ud, vd), (up, vp, udp, vdp) = fields_at(by_name[bm.name], s)
        a, n = bm.axis, bm.normal
        disp = u[:, None] * a + v[:, None] * n + shift
        velo = ud[:, None] * a + vd[:, None] * n + vel
        idx = model.node_indices(bm.nodes)
        for k, node in enumerate(bm.nodes):
            if node in done or node in model.base_nodes:
                continue
            i = idx[k]
            q[i[:2]], qd[i[:2]] = disp[k], velo[k]
            if model.element == "ancf":
                q[i[2:]] = up[k] * a + vp[k] * n
                qd[i[2:]] = udp[k] * a + vdp[k] * n
            else:
                c1, c2 = 1.0 + up[k], vp[k]
                q[i[2]] = np.arctan2(c2, c1)
                qd[i[2]] = (c1 * vdp[k] - c2 * udp[k]) / (c1 * c1 + c2 * c2)
            done.add(node)
    for node in model.base_nodes:
        i = model.node_indices([node])[0]
        q[i[:2]], qd[i[:2]] = shift, vel
    for child, parent, A in model.ties:
        ic, ip = model.node_indices([child])[0], model.node_indices([parent])[0]
        q[ic], qd[ic] = A @ q[ip], A @ qd[ip]
    return q, qd
