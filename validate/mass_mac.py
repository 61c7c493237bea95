"""The mass-weighted MAC: mode shapes compared in the structure's kinetic-energy inner product.

The plain MAC (:func:`validate.results.mac`) treats every transverse sample alike. Modes of a
tree of beams are orthogonal only in the mass inner product of the whole structure,

    <a, b>_M = sum_beams int rho_i A_i v_a v_b dx + sum_children m_c (d_a . e_c)(d_b . e_c),

where the second sum is the rigid motion of each child beam along its own axis e_c, carried by the end displacement
d = v_p(l_p) n_p of its parent (mass m_c = rho_c A_c l_c; chen2022's junction term of the T-beam). Without it two
orthogonal modes with a large junction motion (the T-beam's first two) can have a plain MAC far from 0; with it the
off-diagonal terms measure a real mix-up. Euler-Bernoulli, linear kinematics; the trapezoid rule on the sample points.
"""
from __future__ import annotations

import numpy as np

from .results import ModalResult


def beam_frames(case) -> dict:
    """Start point p0, axis e and left normal n of every beam in the undeformed structure (the
    beams' directions in degrees from +x, counter-clockwise; parents come before children)."""
    frames, ends = {}, {}
    for b in case.beams:
        a = np.radians(b.direction_deg)
        e, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        p0 = np.zeros(2) if b.parent is None else ends[b.parent]
        frames[b.name] = (p0, e, n)
        ends[b.name] = p0 + b.length * e
    return frames


def _trapezoid_weights(x: np.ndarray) -> np.ndarray:
    half = np.diff(x) / 2
    return np.r_[half, 0.0] + np.r_[0.0, half]


def energy_coordinates(case, modal: ModalResult) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates and weights of the mass inner product: (Y, w) with Y (n_modes, m) and the
    diagonal weights w (m,) such that <a, b>_M = sum_k w_k Y_ak Y_bk, the case's beams in order."""
    names = [b.name for b in case.beams]
    by_name = {b.name: b for b in case.beams}
    shapes = {s.beam: s for s in modal.shapes}
    frames = beam_frames(case)
    cols, weights = [], []
    for name in names:
        s = shapes[name]
        cols.append(s.v)
        weights.append(by_name[name].rhoA * _trapezoid_weights(s.x))
    for name in names:
        b = by_name[name]
        if b.parent is None:
            continue
        e_c, n_p = frames[name][1], frames[b.parent][2]
        tip = shapes[b.parent].v[:, -1]                       # v_p(l_p) of every mode
        cols.append((tip * float(np.dot(n_p, e_c)))[:, None])
        weights.append(np.array([b.rhoA * b.length]))
    return np.concatenate(cols, axis=1), np.concatenate(weights)


def mass_mac(case, a: ModalResult, b: ModalResult) -> np.ndarray:
    """MAC_M,ij = <a_i, b_j>_M^2 / (<a_i, a_i>_M <b_j, b_j>_M) of mode i of ``a`` and mode j of
    ``b`` (``b`` interpolated onto ``a``'s sample points where they differ)."""
    ya, wa = energy_coordinates(case, a)
    va, vb = aligned_shapes(a, b)
    n_samples = va.shape[1]
    yb = np.concatenate([vb, energy_coordinates(case, b)[0][:, n_samples:]], axis=1) \
        if ya.shape[1] > n_samples else vb
    g = (ya * wa) @ yb.T
    na = np.einsum("ik,k,ik->i", ya, wa, ya)
    nb = np.einsum("ik,k,ik->i", yb, wa, yb)
    return g ** 2 / np.outer(na, nb)


def aligned_shapes(a: ModalResult, b: ModalResult) -> tuple[np.ndarray, np.ndarray]:
    """Shape vectors of ``a`` and ``b`` on ``a``'s sample points, beams matched by name
    (``b`` linearly interpolated where its points differ)."""
    va, vb = [], []
    for sa in a.shapes:
        sb = next((s for s in b.shapes if s.beam == sa.beam), None)
        if sb is None:
            raise ValueError(f"beam {sa.beam!r} has no shape in {b.provenance.model}")
        va.append(sa.v)
        if sb.x.shape == sa.x.shape and np.allclose(sb.x, sa.x):
            vb.append(sb.v)
        else:
            vb.append(np.array([np.interp(sa.x, sb.x, row) for row in sb.v]))
    return np.concatenate(va, axis=1), np.concatenate(vb, axis=1)
