"""The corotational model of a case: its mesh, constant matrices and the base motion's direction.

Beams are meshed from the base outwards (parents before children); a beam starting at the end
of another shares that beam's end node (a rigid junction at the angle of the case). A beam from
"base" is clamped at its start. The model is solved in the frame translating with the base
(:mod:`.dynamics`), so the clamp is held at zero and the base motion enters as the load
-ws_ddot M T.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from validate.case import Case, CaseError, FemSettings
from validate.case.topology import end_masses

from ..mesh import element_counts
from .assembly import Assembler
from .mesh import Mesh, MeshBuilder


@dataclass
class CorotationalModel:
    """Mesh and matrices of a case.

    Attributes
    ----------
    case, settings : Case, FemSettings
    mesh : Mesh
    asm : Assembler
    along : ndarray (2,)
        Unit direction of the base motion (axis of ``[excitation] along``).
    base_node : int
        The clamped start node of the first beam from the base.
    forces : ndarray (n,) of complex, optional
        A force-driven case's nodal load per unit force level: the load is
        Re(F forces exp(i Omega t)), each point force a_k exp(i phase_k) d_k on its node's
        translations (a fixed direction); None for base motion.
    """

    case: Case
    settings: FemSettings
    mesh: Mesh
    asm: Assembler
    along: np.ndarray
    base_node: int
    counts: tuple = ()
    messages: list = field(default_factory=list)
    forces: np.ndarray | None = None
    _MT: np.ndarray | None = field(default=None, repr=False, compare=False)

    def load(self, omega: float, w0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L, dL/dOmega, dL/dw0), complex (n,), of the load Re(L exp(i Omega t)) at level w0:
        the base motion's L = w0 Omega^2 M T in the translating frame, or the point forces'
        L = F forces."""
        if self.forces is not None:
            return w0 * self.forces, np.zeros_like(self.forces), self.forces
        if self._MT is None:
            self._MT = self.asm.mass_times(self.mesh.translation(self.along)).astype(complex)
        MT = self._MT
        return w0 * omega**2 * MT, 2 * w0 * omega * MT, omega**2 * MT

    @property
    def beams(self):
        return self.mesh.beams

    def beam(self, name: str):
        return self.mesh.beam(name)

    def info(self) -> dict:
        s = self.settings
        return {"element": "corotational", "elements_per_beam": {b.name: b.n_elements for b in self.mesh.beams},
                "coordinates": int(self.mesh.n), "half_bandwidth": int(self.mesh.band),
                "axial_stiffness_factor": s.axial_stiffness_factor, "damping_matrix": "consistent",
                "local_strain": "shallow_arch",
                "mass": "constant consistent (linear axial, cubic Hermite transverse)",
                "frame": "translating with the base"}


def _topological(case: Case) -> list[int]:
    order, placed = [], set()
    while len(order) < len(case.beams):
        progressed = False
        for i, b in enumerate(case.beams):
            if i not in order and (b.parent is None or b.parent in placed):
                order.append(i)
                placed.add(b.name)
                progressed = True
        if not progressed:
            raise CaseError(f"{case.path}: beams: the beams do not form a tree from the base")
    return order


def build_corotational(case: Case, settings: FemSettings | None = None) -> CorotationalModel:
    """Mesh a case's planar tree of beams with corotational elements.

    Raises
    ------
    CaseError
        For a beam from "hub" (not supported by this FE model yet).
    """
    settings = settings or case.fem
    counts = element_counts(case, settings)
    for b in case.beams:
        if b.start == "hub":
            raise CaseError(f"{case.path}: beams: beam {b.name!r} starts at 'hub'; expected 'base' or "
                            "'<beam>.end' (the corotational FE model of a hub is not supported yet)")
    c = case.damping.c if case.damping.model == "distributed_viscous" else 0.0
    mb = MeshBuilder()
    ends: dict[str, int] = {}
    parts = {}
    base_node = None
    for i in _topological(case):
        b = case.beams[i]
        start = None if b.parent is None else ends[b.parent]
        part = mb.add_beam(b.name, (0.0, 0.0), b.direction_deg, b.length, counts[i],
                           EA=b.EA * settings.axial_stiffness_factor, EI=b.EI, rhoA=b.rhoA, c=c, start_node=start)
        if b.parent is None:
            mb.clamp(part.nodes[0])
            base_node = part.nodes[0] if base_node is None else base_node
        ends[b.name] = part.nodes[-1]
        parts[i] = part
    # the case's [[masses]] at the end nodes of their beams (summed per end, as fem.build does)

    for i, (m, J) in enumerate(zip(*end_masses(case.beams, case.masses))):
        if m or J:
            mb.point_mass(ends[case.beams[i].name], m, J)
    mesh = mb.finish()
    mesh.beams = [parts[i] for i in range(len(case.beams))]     # the case's order
    a = math.radians(case.excitation.direction_deg if case.excitation is not None else case.beams[0].direction_deg)
    along = np.array([math.cos(a), math.sin(a)])
    forces = None
    if case.force_driven:
        forces = np.zeros(mesh.n, complex)
        for f in case.excitation.forces:
            node = ends[f.beam]
            for j, d in enumerate(f.direction):
                if mesh.dof[node, j] >= 0:
                    forces[mesh.dof[node, j]] += f.phasor * d
    return CorotationalModel(case=case, settings=settings, mesh=mesh, asm=Assembler(mesh), along=along,
                             base_node=int(base_node), counts=tuple(counts), forces=forces)
