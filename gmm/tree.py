"""A planar tree of Euler-Bernoulli beams with point masses, as the GMM sees it.

Beams are numbered parents first (for the paper's T in its numbering: beam 1, 2, 3). Each beam
i has its own frame: axis a_i at the absolute angle theta_i (counter-clockwise from +x) and the
left normal n_i (a_i turned by +90 deg); its transverse displacement v_i(x) is measured along
n_i and, the beams being inextensible, its axial displacement is, to first order, one rigid
translation u_i along a_i (section 2 of chen2022, generalized). A beam leaving the end of its
parent p at the junction angle alpha_i = theta_i - theta_p sees the junction displacement
(u_p, v_p(l_p)) of the parent's frame as

    u_i    =  cos(alpha_i) u_p + sin(alpha_i) v_p(l_p),
    v_i(0) = -sin(alpha_i) u_p + cos(alpha_i) v_p(l_p),                               (22)

(for the T: u2 = -v1(l1), v2(0) = u1(l1), the nonlinear matching condition (22) of the paper).
A beam from the base is clamped: u = v = v' = 0 at its start. Point masses m_i and rotary
inertias J_i sit at beam ends (junctions or free tips).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.case import Case, CaseError, tee_roles
from validate.case.topology import cos_sin_deg, end_masses, tree_order

from .structure import Wavenumbers


@dataclass(frozen=True)
class TreeStructure(Wavenumbers):
    """Geometry, section properties and point masses of a tree of beams, parents first.

    Attributes
    ----------
    l, rho, EI : ndarray (B,)
        Lengths (m), mass per length rho_i A_i (kg/m), bending stiffness E_i I_i (N m^2).
    names : tuple of str
        Case beam names in this order.
    parent : tuple of int
        Index of each beam's parent, -1 for a beam from the base.
    theta_deg : ndarray (B,)
        Absolute direction of each beam axis, deg.
    m_end, J_end : ndarray (B,)
        Point mass (kg) and rotary inertia (kg m^2) at each beam's end.
    along_deg : float
        Direction of the base motion, deg (the axis of the case's ``[excitation] along``).
    response : int
        Beam whose free end is the response point (the case's ``[response] beam``; without one,
        the T's beam 2 or the last beam).
    tee : bool
        The structure is the paper's T (beam 1 from the base, beams 2 and 3 leaving its end at
        -90 and +90 deg, no point masses): the only one the paper-form ROMs apply to.
    """

    l: np.ndarray
    rho: np.ndarray
    EI: np.ndarray
    names: tuple
    parent: tuple
    theta_deg: np.ndarray
    m_end: np.ndarray
    J_end: np.ndarray
    along_deg: float = 0.0
    response: int = 1
    tee: bool = False

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_case(cls, case: Case) -> "TreeStructure":
        """The case's beams, in the paper's numbering for the T, parents first otherwise."""
        try:
            order = list(tee_roles(case).order)
            tee = not any(pm.mass > 0 or pm.rotary_inertia > 0 for pm in case.masses)
        except CaseError:
            order, tee = tree_order(case.beams), False
        for b in case.beams:
            if b.start == "hub":
                raise CaseError(f"{case.path}: beams: beam {b.name!r} starts at 'hub'; the global modes of a "
                                "tree need beams from 'base' or '<beam>.end'")
        beams = [case.beams[i] for i in order]
        names = tuple(b.name for b in beams)
        m, J = end_masses(beams, case.masses)
        along_deg = case.excitation.direction_deg if case.excitation is not None else beams[0].direction_deg
        if case.response is not None:
            response = names.index(case.response.beam)
        else:
            response = 1 if tee else len(beams) - 1
        return cls(l=np.array([b.length for b in beams]), rho=np.array([b.rhoA for b in beams]),
                   EI=np.array([b.EI for b in beams]), names=names,
                   parent=tuple(-1 if b.parent is None else names.index(b.parent) for b in beams),
                   theta_deg=np.array([b.direction_deg for b in beams]), m_end=np.array(m), J_end=np.array(J),
                   along_deg=along_deg, response=response, tee=tee)

    @classmethod
    def from_tee(cls, s) -> "TreeStructure":
        """The tree of a :class:`gmm.structure.TeeStructure` (beam 1 along +x, beams 2 and 3 at
        -90 and +90 deg, base motion along beam 1)."""
        return cls(l=np.asarray(s.l, float), rho=np.asarray(s.rho, float), EI=np.asarray(s.EI, float),
                   names=tuple(s.names), parent=(-1, 0, 0), theta_deg=np.array([0.0, -90.0, 90.0]),
                   m_end=np.zeros(3), J_end=np.zeros(3), along_deg=0.0, response=1, tee=True)

    # ------------------------------------------------------------------ topology

    @property
    def nb(self) -> int:
        """Number of beams B."""
        return len(self.l)

    def children(self, i: int) -> list[int]:
        return [c for c, p in enumerate(self.parent) if p == i]

    def alpha_deg(self, i: int) -> float:
        """Junction angle theta_i - theta_parent (deg); the absolute angle for a beam from the base."""
        p = self.parent[i]
        return float(self.theta_deg[i] - (self.theta_deg[p] if p >= 0 else 0.0))

    def junction(self, i: int) -> tuple[float, float]:
        """(cos alpha_i, sin alpha_i) of (22), exact at multiples of 90 deg."""
        return cos_sin_deg(self.alpha_deg(i))

    def axis(self, i: int) -> np.ndarray:
        return np.array(cos_sin_deg(float(self.theta_deg[i])))

    def normal(self, i: int) -> np.ndarray:
        c, s = cos_sin_deg(float(self.theta_deg[i]))
        return np.array([-s, c])

    def base_projection(self) -> tuple[np.ndarray, np.ndarray]:
        """(e . a_i, e . n_i) for every beam, e the unit base-motion direction."""
        pa = np.array([cos_sin_deg(self.along_deg - t)[0] for t in self.theta_deg])
        pn = np.array([cos_sin_deg(self.along_deg - t)[1] for t in self.theta_deg])
        return pa, pn

    # ------------------------------------------------------------------ the T's junction mass

    @property
    def m23(self) -> float:
        """The T's rho2 l2 + rho3 l3 (the rigid vertical mass carried by the junction), kg."""
        if not self.tee:
            raise ValueError("m23 is defined for the paper's T only")
        return float(self.rho[1] * self.l[1] + self.rho[2] * self.l[2])
