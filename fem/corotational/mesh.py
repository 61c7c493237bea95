"""Nodes, elements, supports and point masses of a planar frame of corotational beams.

Three coordinates per node, (x, y, theta) displacements from the reference state. Beams that
meet share the node at the junction (rigid at any angle: one rotation for all of them). Held
coordinates (clamps, pins) are removed from the unknowns; the remaining ones are numbered node
by node in reverse Cuthill-McKee order of the node graph, so that every matrix is banded with a
half bandwidth of a few nodes (a T of three beams: 2 nodes) whatever the order the beams were
given in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..mesh import BeamMesh
from .element import element_damping, element_mass

NCOORD = 3


@dataclass
class Mesh:
    """A frame of corotational elements, numbered for banded solves.

    Attributes
    ----------
    xy : ndarray (nn, 2)
        Reference node positions.
    conn : ndarray (ne, 2) of int
        Element nodes.
    ref : ndarray (ne, 3)
        l0, cos(beta0), sin(beta0) of every element.
    prop : ndarray (ne, 3)
        EA, EI and the local strain (1: shallow arch, 0: linear; see :mod:`.element`).
    rhoA, c : ndarray (ne,)
        Mass per length and the damping (13) coefficient per length.
    held : set of (node, k)
        Coordinates held at zero (k = 0 x, 1 y, 2 theta).
    point_masses : dict node -> kg
    point_inertias : dict node -> kg m^2
        Rotary inertia of the point masses about the plane's normal (on the node's rotation: a
        planar rigid body's kinetic energy 1/2 J theta_dot^2, exact at any rotation).
    beams : list of BeamMesh
    """

    xy: np.ndarray
    conn: np.ndarray
    ref: np.ndarray
    prop: np.ndarray
    rhoA: np.ndarray
    c: np.ndarray
    held: set = field(default_factory=set)
    point_masses: dict = field(default_factory=dict)
    point_inertias: dict = field(default_factory=dict)
    beams: list = field(default_factory=list)

    # ----------------------------------------------------------------- numbering
    def number(self) -> None:
        """Number the free coordinates (reverse Cuthill-McKee over nodes) and derive the
        element dof map ``edof`` (ne, 6; -1 for a held coordinate), ``n`` and the half
        bandwidth ``band``."""
        nn = len(self.xy)
        a, b = self.conn[:, 0], self.conn[:, 1]
        G = sp.coo_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(nn, nn)).tocsr()
        order = reverse_cuthill_mckee(G, symmetric_mode=True) if nn > 1 else np.arange(nn)
        dof = -np.ones((nn, NCOORD), dtype=np.int64)
        k = 0
        for node in order:
            for j in range(NCOORD):
                if (int(node), j) not in self.held:
                    dof[node, j] = k
                    k += 1
        self.dof = dof
        self.n = k
        self.edof = np.concatenate([dof[a], dof[b]], axis=1).astype(np.int64)
        band = 0
        for row in self.edof:
            live = row[row >= 0]
            if len(live):
                band = max(band, int(live.max() - live.min()))
        self.band = band

    @property
    def ne(self) -> int:
        return len(self.conn)

    def element_matrices(self, which: str) -> np.ndarray:
        """(ne, 6, 6) constant mass ("mass") or damping ("damping") matrices."""
        out = np.empty((self.ne, 6, 6))
        for e in range(self.ne):
            l0, c0, s0 = self.ref[e]
            out[e] = element_mass(l0, c0, s0, self.rhoA[e]) if which == "mass" else element_damping(l0, c0, s0, self.c[e])
        return out

    def point_mass_vector(self) -> np.ndarray:
        """(n,) diagonal mass of the point masses on the free translations and their rotary
        inertia on the free rotations."""
        m = np.zeros(self.n)
        for node, mass in self.point_masses.items():
            for j in (0, 1):
                if self.dof[node, j] >= 0:
                    m[self.dof[node, j]] += mass
        for node, inertia in self.point_inertias.items():
            if self.dof[node, 2] >= 0:
                m[self.dof[node, 2]] += inertia
        return m

    def translation(self, direction) -> np.ndarray:
        """(n,) every free translation moved by the unit vector ``direction`` (rotations 0)."""
        T = np.zeros(self.n)
        for j in (0, 1):
            live = self.dof[:, j] >= 0
            T[self.dof[live, j]] = direction[j]
        return T

    def beam(self, name: str) -> BeamMesh:
        for b in self.beams:
            if b.name == name:
                return b
        raise KeyError(name)

    def full(self, q: np.ndarray) -> np.ndarray:
        """(nn, 3) nodal displacements from the free coordinates q (n, ...); held ones 0."""
        out = np.zeros((len(self.xy), NCOORD) + q.shape[1:])
        live = self.dof >= 0
        out[live] = q[self.dof[live]]
        return out


def prolong(coarse: Mesh, fine: Mesh, Q: np.ndarray) -> np.ndarray:
    """States Q (N, coarse.n) of ``coarse`` carried onto ``fine``, a mesh of the same beams with every
    element subdivided: (N, fine.n). Each fine node is placed on the coarse element it lies on by
    that element's corotational kinematics -- the deformed chord, the cubic Hermite deflection
    from it of the ends' rotations relative to the chord, the rotation the chord's plus the
    deflection's slope -- so a large rotation of the element carries its interior nodes along
    rigidly (a linear interpolation in the reference frame would stretch the chord by O(theta^2)
    against the axial stiffness). The ends' states are copied; a start for Newton on ``fine``."""
    a, b, xi, node = [], [], [], []
    for bc in coarse.beams:
        bf = fine.beam(bc.name)
        e = np.clip(np.searchsorted(bc.s, bf.s, side="right") - 1, 0, len(bc.s) - 2)
        a.append(np.asarray(bc.nodes)[e])
        b.append(np.asarray(bc.nodes)[e + 1])
        xi.append((bf.s - bc.s[e]) / np.diff(bc.s)[e])
        node.append(np.asarray(bf.nodes))
    a, b, xi, node = (np.concatenate(v) for v in (a, b, xi, node))
    U = coarse.full(np.asarray(Q, float).T)                        # (nn, 3, N)
    Xa, Xb = coarse.xy[a][:, :, None], coarse.xy[b][:, :, None]
    xa, xb = Xa + U[a, :2], Xb + U[b, :2]
    d = xb - xa
    L = np.hypot(d[:, 0], d[:, 1])
    D0 = Xb - Xa
    beta = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(D0[:, 1], D0[:, 0])
    beta = (beta + np.pi) % (2 * np.pi) - np.pi                    # the chord's rotation
    pa, pb = U[a, 2] - beta, U[b, 2] - beta                        # the ends' rotations from the chord
    x = xi[:, None]
    w = L * ((x - 2 * x**2 + x**3) * pa + (x**3 - x**2) * pb)
    pos = xa + x[:, None] * d + w[:, None] * np.stack([-d[:, 1], d[:, 0]], 1) / L[:, None]
    out = np.zeros((len(fine.xy), NCOORD, U.shape[2]))
    out[node, :2] = pos - (Xa + x[:, None] * D0)
    out[node, 2] = beta + (1 - 4 * x + 3 * x**2) * pa + (3 * x**2 - 2 * x) * pb
    live = fine.dof >= 0
    q = np.zeros((fine.n, U.shape[2]))
    q[fine.dof[live]] = out[live]
    return q.T


class MeshBuilder:
    """Builds a :class:`Mesh` beam by beam.

    Examples
    --------
    >>> mb = MeshBuilder()
    >>> b = mb.add_beam("cantilever", (0, 0), 0.0, 1.0, 10, EA=1e6, EI=1.0, rhoA=1.0)
    >>> mb.clamp(b.nodes[0]); mesh = mb.finish()
    """

    def __init__(self):
        self.xy: list = []
        self.conn: list = []
        self.rows: list = []
        self.held: set = set()
        self.point_masses: dict = {}
        self.point_inertias: dict = {}
        self.beams: list = []

    def node(self, xy) -> int:
        self.xy.append(np.asarray(xy, float))
        return len(self.xy) - 1

    def add_beam(self, name: str, origin, direction_deg: float, length: float, n: int, *, EA: float, EI: float,
                 rhoA: float = 0.0, c: float = 0.0, start_node: int | None = None,
                 local_strain: str = "shallow_arch") -> BeamMesh:
        """A straight beam of ``n`` equal elements from ``origin`` at ``direction_deg`` (from +x,
        counter-clockwise); ``start_node`` shares an existing node (a rigid junction);
        ``local_strain`` "shallow_arch" or "linear" (:mod:`.element`)."""
        if local_strain not in ("shallow_arch", "linear"):
            raise ValueError(f"local_strain {local_strain!r}: expected 'shallow_arch' or 'linear'")
        arch = 1.0 if local_strain == "shallow_arch" else 0.0
        a = math.radians(direction_deg)
        axis = np.array([math.cos(a), math.sin(a)])
        normal = np.array([-axis[1], axis[0]])
        origin = np.asarray(origin, float) if start_node is None else self.xy[start_node]
        s = np.linspace(0.0, length, n + 1)
        nodes = [self.node(origin) if start_node is None else start_node]
        nodes += [self.node(origin + sk * axis) for sk in s[1:]]
        le = length / n
        first = len(self.conn)
        for k in range(n):
            self.conn.append((nodes[k], nodes[k + 1]))
            self.rows.append((le, axis[0], axis[1], EA, EI, arch, rhoA, c))
        part = BeamMesh(name=name, origin=origin.copy(), axis=axis, normal=normal, length=float(length), s=s,
                        nodes=tuple(nodes), elements=tuple(range(first, first + n)))
        self.beams.append(part)
        return part

    def clamp(self, node: int) -> None:
        self.held |= {(node, 0), (node, 1), (node, 2)}

    def pin(self, node: int) -> None:
        self.held |= {(node, 0), (node, 1)}

    def point_mass(self, node: int, mass: float, rotary_inertia: float = 0.0) -> None:
        self.point_masses[node] = self.point_masses.get(node, 0.0) + float(mass)
        if rotary_inertia:
            self.point_inertias[node] = self.point_inertias.get(node, 0.0) + float(rotary_inertia)

    def finish(self) -> Mesh:
        rows = np.array(self.rows, float)
        mesh = Mesh(xy=np.array(self.xy), conn=np.array(self.conn, dtype=np.int64), ref=rows[:, 0:3].copy(),
                    prop=rows[:, 3:6].copy(), rhoA=rows[:, 6].copy(), c=rows[:, 7].copy(), held=set(self.held),
                    point_masses=dict(self.point_masses), point_inertias=dict(self.point_inertias),
                    beams=list(self.beams))
        mesh.number()
        return mesh
