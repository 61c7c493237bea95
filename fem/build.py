"""Exudyn model of a planar tree of beams, built from a :class:`validate.case.Case`.

Every beam is a chain of elements from its start to its end:

- ``"ancf"``: ``ObjectANCFCable2D`` on ``NodePoint2DSlope1`` nodes (position r and slope r').
  Euler-Bernoulli, extensible, geometrically exact. A slope node cannot be shared by beams
  meeting at an angle, so a beam leaving the end of another starts on a node of its own, tied to
  the parent's end node by three constraints: equal position (two linear equations) and the
  child's tangent parallel to the parent's tangent turned by the angle alpha between the beams,
  r_c' x (R(alpha) r_p') = 0 (one bilinear equation, :func:`_slope_tie`). The tie is rigid for
  rotations of any size and leaves each beam's axial strain at the junction free. (Tying the
  whole slope vector, r_c' = R r_p', would be linear but also force the three beams' axial
  strains to be equal there: an over-constraint whose energy vanishes only like the element
  length and pulls the observed order of convergence of the frequencies from 4 down to ~1-2
  on fine meshes with the physical EA.)
- ``"beam2d"``: ``ObjectBeamGeometricallyExact2D`` on ``NodeRigidBody2D`` nodes (x, y, theta),
  Simo-Reissner (shear deformable, rotary inertia). Beams meeting at a junction share its node:
  the same displacement and rotation for all of them. Every node keeps reference angle 0 (only
  the change of rotation enters the strains).

A beam starting at ``"base"`` is clamped there: position and direction of its start are held,
the position along the base motion optionally prescribed as ws(t) (see :mod:`fem.transient`).
Beam2D holds x, y and theta. ANCF holds the position and the slope component along the beam's
normal, n . r' = 0, which fixes the tangent's direction for any deformation but leaves the
axial strain at the root free (holding the whole slope would force it to zero there: the same
kind of over-constraint as a slope-vector tie, see below). A force-driven case
(``[excitation] kind = "force"``) holds the base; each point force is a load on the end node of
its beam (:func:`_add_point_forces`).

The distributed viscous damping (13) of the case, -c v_dot per unit length on the transverse
velocity v_dot = n . (d_dot - d_base_dot) of each beam relative to the base, is discretized
with the element's own interpolation (``[fem] damping_matrix = "consistent"``, default): per
element the matrix c int N^T N dx of the transverse field (cubic Hermite on n . d and n . d' for
ANCF, linear on n . d for Beam2D) mapped onto the element's nodes and the base node, one
``ObjectGenericODE2`` with only a damping matrix per element (see :func:`_consistent_damping`).
``"lumped"``: at every node a coordinate damper (``ObjectConnectorCoordinateSpringDamper``, zero
stiffness) of c times the node's share of the beam length on the node's coordinate along the
beam's normal, relative to the base node -- a trapezoid rule, whose modal damping converges at
2nd order only (mu_11 0.28 % high at 16 elements per 0.3 m) and which needs beams parallel to x
or y. Either way only the transverse direction is damped, not the axial one: the vertical
motion of beams 2 and 3 of the T carries a large share of mode 1's kinetic energy and (13)
leaves it undamped.
"""
from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass, field
from typing import Any

import exudyn as exu
import numpy as np
import scipy.sparse as sp
from exudyn import itemInterface as ii

from validate.case import Case, CaseError, FemSettings
from validate.case.topology import end_masses

from .mesh import BeamMesh, element_counts

#: coordinates per node
NODE_COORDINATES = {"ancf": 4, "beam2d": 3}


@dataclass
class FeModel:
    """An assembled exudyn model of a case and what is needed to read it.

    Attributes
    ----------
    case, settings : Case, FemSettings
    element : str
    SC, mbs : exudyn SystemContainer and MainSystem
    beams : tuple of BeamMesh
        In the order of the case's ``[[beams]]``.
    base_nodes : tuple of int
        Clamped start nodes of the beams from the base.
    ties : tuple of (child node, parent node, A)
        ANCF junctions. A = blockdiag(I, R(alpha)): child coordinates = A @ parent coordinates
        is one state that satisfies the tie (used for initial states); the tie itself holds the
        positions equal and the slopes parallel (see the module docstring).
    along : ndarray (2,)
        Unit direction of the base motion (axis of ``[excitation] along``).
    base_motion : str or None
        "prescribed", "inertial", or None (held base: modal analysis, point forces).
    loads : list of int
        Mass-proportional loads, one per element ("inertial"), and force vector loads (one per
        point mass under "inertial", one per point force of a force-driven case).
    sensors : dict
        (node, "disp" | "vel") -> sensor number.
    """

    case: Case
    settings: FemSettings
    element: str
    SC: Any
    mbs: Any
    beams: tuple[BeamMesh, ...]
    base_nodes: tuple[int, ...]
    ties: tuple[tuple[int, int, np.ndarray], ...]
    along: np.ndarray
    base_motion: str | None
    loads: list[int] = field(default_factory=list)
    sensors: dict = field(default_factory=dict)
    dampers: list[tuple[int, int, float]] = field(default_factory=list)
    damping_objects: list[int] = field(default_factory=list)
    #: (load, vector, kind), set per step by :mod:`fem.transient`: "ws_ddot", load vector =
    #: vector x ws''(t) ("inertial"); "force", load vector = Re(vector x F exp(i Omega t)) with
    #: the complex vector a exp(i phase) d of a point force
    timed_loads: list[tuple[int, np.ndarray, str]] = field(default_factory=list)
    #: (GenericODE2 object, f_unit): force vector = f_unit x ws_dot(t), set per step (the base's
    #: share of the consistent damping in "prescribed" mode)
    timed_force: tuple[int, np.ndarray] | None = None
    motion: Any = None
    messages: list[str] = field(default_factory=list)
    #: (end node, mass, rotary inertia) of the case's [[masses]], summed per beam end
    point_masses: list[tuple[int, float, float]] = field(default_factory=list)

    @property
    def ncoord(self) -> int:
        """Coordinates per node."""
        return NODE_COORDINATES[self.element]

    @property
    def ndof(self) -> int:
        return self.mbs.systemData.ODE2Size()

    def beam(self, name: str) -> BeamMesh:
        for b in self.beams:
            if b.name == name:
                return b
        raise KeyError(name)

    def index(self, node: int) -> int:
        """First ODE2 coordinate of a node."""
        return self.mbs.GetNodeODE2Index(node)

    def node_indices(self, nodes) -> np.ndarray:
        """ODE2 indices (len(nodes), ncoord) of a list of nodes."""
        first = np.array([self.index(n) for n in nodes])
        return first[:, None] + np.arange(self.ncoord)[None, :]

    def reduction(self):
        """Sparse T (ndof, n_free) with q = T q_free: the clamped coordinates removed and the
        ties, linearized about the reference state, eliminated.

        An ANCF tie, linearized, holds the child's position displacement equal to the parent's
        and the change of the child's slope along its normal n_c equal to the change of the
        parent's slope along n_p (equal small rotations); the child's axial slope stays free.
        Exact for the linear modal analysis.
        """
        nd = self.ndof
        held = {int(i) for n in self.base_nodes for i in self.node_indices([n])[0][self.clamped_coordinates(n)]}
        dependent: dict[int, dict[int, float]] = {}       # coordinate -> {free coordinate: factor}
        for child, parent, A in self.ties:
            ic, ip = self.node_indices([child])[0], self.node_indices([parent])[0]
            for a in (0, 1):
                dependent[int(ic[a])] = {int(ip[a]): 1.0}
            n_c = A[2:, 2:] @ self._slope_normal(parent)
            n_p = self._slope_normal(parent)
            k = int(np.argmax(np.abs(n_c)))
            j = 1 - k
            row = {int(ip[2 + m]): float(n_p[m] / n_c[k]) for m in (0, 1) if n_p[m] != 0.0}
            if n_c[j] != 0.0:
                row[int(ic[2 + j])] = -float(n_c[j] / n_c[k])
            dependent[int(ic[2 + k])] = row
        free = [i for i in range(nd) if i not in held and i not in dependent]
        col = {i: k for k, i in enumerate(free)}
        rows, cols, vals = list(free), [col[i] for i in free], [1.0] * len(free)
        for i, row in dependent.items():
            for p, a in row.items():
                rows.append(i)
                cols.append(col[p])
                vals.append(a)
        return sp.csr_matrix((vals, (rows, cols)), shape=(nd, len(free)))

    def clamped_coordinates(self, node: int) -> list[int]:
        """Local coordinates of a base node held by its clamp (see the module docstring)."""
        if self.element == "beam2d":
            return [0, 1, 2]
        bm = next(b for b in self.beams if b.parent is None and b.nodes[0] == node)
        return [0, 1, 2 + int(_axis_index(bm.normal))]

    def _slope_normal(self, node: int) -> np.ndarray:
        """Left normal of the reference slope of the beam ending at ``node``."""
        for bm in self.beams:
            if bm.nodes[-1] == node:
                return bm.normal
        raise KeyError(node)

    def info(self) -> dict:
        """The mesh and model options, for provenance and printing."""
        s = self.settings
        out = {"element": self.element, "elements_per_beam": {b.name: b.n_elements for b in self.beams},
               "coordinates": self.ndof, "axial_stiffness_factor": s.axial_stiffness_factor,
               "damping_matrix": s.damping_matrix}
        if self.element == "beam2d":
            out.update(shear_stiffness_factor=s.shear_stiffness_factor, shear_correction=5.0 / 6.0,
                       rotary_inertia_factor=s.rotary_inertia_factor)
        return out


# --------------------------------------------------------------------------- helpers


@contextlib.contextmanager
def exudyn_console(lines: list | None = None):
    """Capture what exudyn prints on stdout (warnings, solver banners) into ``lines`` so that
    command output (e.g. ``--json``) stays clean; the text is kept for the result's info."""
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            yield buf
    finally:
        if lines is not None:
            lines.extend(ln.strip() for ln in buf.getvalue().splitlines()
                         if ln.strip() and set(ln.strip()) - set("*+"))


def _unit(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([math.cos(a), math.sin(a)])


def _axis_index(vec: np.ndarray) -> int | None:
    """0 or 1 if ``vec`` is the x or y direction (either sign), else None."""
    for k in (0, 1):
        if abs(abs(vec[k]) - 1.0) < 1e-12:
            return k
    return None


def _topological(case: Case) -> list[int]:
    """Beam indices with every parent before its children."""
    order, placed = [], set()
    while len(order) < len(case.beams):
        for i, b in enumerate(case.beams):
            if i not in placed and (b.parent is None or b.parent in placed):
                order.append(i)
                placed.add(b.name)
                placed.add(i)
    return order


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


# --------------------------------------------------------------------------- builder


def ancf_beam(mbs, b, pos: np.ndarray, axis: np.ndarray, settings: FemSettings,
              parent_end: int | None) -> tuple[list[int], list[int]]:
    """Add one beam of ANCF cable elements (``ObjectANCFCable2D`` on ``NodePoint2DSlope1``) at the
    node positions ``pos`` along ``axis``; returns its (nodes, elements). Its start node is its
    own also at a junction (``parent_end`` unused): a slope node cannot be shared by beams that
    meet at an angle, the caller ties it to the parent's end (:func:`_slope_tie`)."""
    nodes = [int(mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=[x, y, axis[0], axis[1]],
                                                  initialCoordinates=[0.0] * 4))) for x, y in pos]
    le = b.length / (len(pos) - 1)
    EA = b.EA * settings.axial_stiffness_factor
    elements = [int(mbs.AddObject(ii.ObjectANCFCable2D(nodeNumbers=[n0, n1], length=le, massPerLength=b.rhoA,
                                                       bendingStiffness=b.EI, axialStiffness=EA)))
                for n0, n1 in zip(nodes[:-1], nodes[1:])]
    return nodes, elements


def beam2d_beam(mbs, b, pos: np.ndarray, axis: np.ndarray, settings: FemSettings,
                parent_end: int | None) -> tuple[list[int], list[int]]:
    """Add one beam of geometrically exact Simo-Reissner elements (``ObjectBeamGeometricallyExact2D``
    on ``NodeRigidBody2D``) at the node positions ``pos``; returns its (nodes, elements). At a
    junction it starts on the parent's end node ``parent_end``: one displacement and rotation for
    every beam there."""
    first = [parent_end] if parent_end is not None else []
    nodes = first + [int(mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[x, y, 0.0],
                                                        initialCoordinates=[0.0] * 3)))
                     for x, y in pos[len(first):]]
    le = b.length / (len(pos) - 1)
    rhoI = b.material.density * b.section.I * settings.rotary_inertia_factor
    elements = [int(mbs.AddObject(ii.ObjectBeamGeometricallyExact2D(
        nodeNumbers=[n0, n1], length=le, massPerLength=b.rhoA, crossSectionInertia=rhoI, bendingStiffness=b.EI,
        axialStiffness=b.EA * settings.axial_stiffness_factor, shearStiffness=b.GA * settings.shear_stiffness_factor)))
        for n0, n1 in zip(nodes[:-1], nodes[1:])]
    return nodes, elements


#: the exudyn builder of one beam per element type (the corotational element is built by
#: :mod:`fem.corotational.mesh`, not by exudyn)
BEAM_BUILDERS = {"ancf": ancf_beam, "beam2d": beam2d_beam}


def build_model(case: Case, settings: FemSettings | None = None, *, base_motion: str | None = None,
                motion=None, sensors: bool = False, point_forces: bool = False) -> FeModel:
    """Build and assemble the exudyn model of a case.

    Parameters
    ----------
    case : Case
    settings : FemSettings, optional
        Defaults to ``case.fem``.
    base_motion : {None, "prescribed", "inertial"}
        None holds the base (modal analysis). "prescribed" moves the clamped coordinate along
        the base motion by ``motion.ws(t)``; "inertial" holds the base and adds one
        mass-proportional load per element, set to -ws''(t) by :mod:`fem.transient`.
    motion : validate.signals.BaseMotion, optional
        Needed for "prescribed".
    sensors : bool
        Add internally stored displacement and velocity sensors at the base node and at the end
        of every beam.
    point_forces : bool
        Add the case's ``[[excitation.forces]]`` as loads at the end nodes of their beams, set to
        F Re(a exp(i phase) exp(i Omega t)) d by :mod:`fem.transient` (the transient of a
        force-driven case). Needs a held base (``base_motion`` None).

    Raises
    ------
    CaseError
        For a structure the builder does not support (a beam from "hub", damping on a beam not
        parallel to x or y, prescribed motion not along x or y).
    ValueError
        For ``point_forces`` on a case without point forces or with base motion.
    """
    settings = settings or case.fem
    if point_forces and (base_motion is not None or not case.force_driven):
        raise ValueError("point_forces needs a force-driven case ([excitation] kind = \"force\") on a held base "
                         f"(base_motion None, got {base_motion!r})")
    element = settings.element
    counts = element_counts(case, settings)
    for b in case.beams:
        if b.start == "hub":
            raise CaseError(f"{case.path}: beams: beam {b.name!r} starts at 'hub'; expected 'base' or "
                            "'<beam>.end' (the FE model of a hub is not supported yet)")
    direction = case.excitation.direction_deg if case.excitation is not None else case.beams[0].direction_deg
    along = _unit(direction)
    if base_motion == "prescribed" and _axis_index(along) is None:
        raise CaseError(f"{case.path}: excitation: base motion at {direction:g} deg from +x; expected a "
                        "direction parallel to x or y for fem.base_motion = 'prescribed' (use 'inertial')")
    c = case.damping.c

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ends: dict[str, int] = {}
    meshes: dict[int, BeamMesh] = {}
    base_nodes, ties = [], []
    lumped: dict[tuple[int, int], float] = {}

    for i in _topological(case):
        b = case.beams[i]
        ne = counts[i]
        axis = _unit(b.direction_deg)
        normal = np.array([-axis[1], axis[0]])
        if b.parent is None:
            origin = np.zeros(2)
        else:
            pm = meshes[case.beam_index(b.parent)]
            origin = pm.origin + pm.length * pm.axis
        s = np.linspace(0.0, b.length, ne + 1)
        pos = origin[None, :] + s[:, None] * axis[None, :]
        parent_end = ends[b.parent] if b.parent is not None else None
        nodes, elements = BEAM_BUILDERS[element](mbs, b, pos, axis, settings, parent_end)
        tied = element == "ancf" and b.parent is not None
        if b.parent is None:
            if element == "ancf" and _axis_index(normal) is None:
                raise CaseError(f"{case.path}: beams: beam {b.name!r} from the base at {b.direction_deg:g} deg; the "
                                "ANCF clamp holds one slope coordinate, expected a beam parallel to x or y "
                                "(or fem.element = 'beam2d')")
            base_nodes.append(nodes[0])
        elif tied:
            pm = meshes[case.beam_index(b.parent)]
            R = _rotation(math.atan2(axis[1], axis[0]) - math.atan2(pm.axis[1], pm.axis[0]))
            A = np.eye(4)
            A[2:, 2:] = R
            ties.append((nodes[0], ends[b.parent], A))
        if c > 0 and settings.damping_matrix == "lumped":
            _lump_damping(case, b, nodes, normal, c, lumped)
        meshes[i] = BeamMesh(name=b.name, origin=origin, axis=axis, normal=normal, length=b.length, s=s,
                             nodes=tuple(nodes), elements=tuple(elements), parent=b.parent, tied=tied)
        ends[b.name] = nodes[-1]

    model = FeModel(case=case, settings=settings, element=element, SC=SC, mbs=mbs,
                    beams=tuple(meshes[i] for i in range(len(case.beams))), base_nodes=tuple(base_nodes),
                    ties=tuple(ties), along=along, base_motion=base_motion, motion=motion)
    _add_supports(model, ii, motion)
    _add_ties(model)
    _add_damping(model, lumped)
    _add_point_masses(model, ii)
    if base_motion == "inertial":
        _add_inertial_loads(model)
    if point_forces:
        _add_point_forces(model)
    if sensors:
        _add_sensors(model)
    with exudyn_console(model.messages):
        mbs.Assemble()
    return model


def _add_ties(model: FeModel) -> None:
    """The ANCF junction ties: each child beam's own start node at its parent's end node (equal
    positions, and the bilinear slope tie of :func:`_slope_tie`)."""
    mbs = model.mbs
    for child, parent, A in model.ties:
        m_parent = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=parent))
        m_child = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=child))
        # equal positions; exudyn's form: scalingMarker1 @ q_child = scalingMarker0 @ q_parent
        mbs.AddObject(ii.ObjectConnectorCoordinateVector(markerNumbers=[m_parent, m_child], scalingMarker0=A[:2],
                                                         scalingMarker1=np.eye(4)[:2], offset=[0.0] * 2))
        a_p = model._slope_normal(parent) @ np.array([[0.0, -1.0], [1.0, 0.0]])   # reference slope of the parent
        _slope_tie(mbs, ii, m_parent, m_child, a_p, A[2:, 2:])


def _add_damping(model: FeModel, lumped: dict) -> None:
    """The damping (13): the lumped coordinate dampers to the base node, or the consistent
    element matrices (with the base's share under prescribed base motion)."""
    mbs, c = model.mbs, model.case.damping.c
    base_marker = {k: mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=model.base_nodes[0], coordinate=k))
                   for k in (0, 1)}
    for (node, k), d in sorted(lumped.items()):
        m = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=k))
        mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(markerNumbers=[base_marker[k], m],
                                                               stiffness=0.0, damping=d))
        model.dampers.append((node, k, d))
    if c > 0 and model.settings.damping_matrix == "consistent":
        f_units = {}
        for i, bm in enumerate(model.beams):
            objects, f_units[i] = _consistent_damping(model, ii, bm, c)
            model.damping_objects.extend(objects)
        if model.base_motion == "prescribed":
            _relative_damping_force(model, ii, f_units)


def _add_inertial_loads(model: FeModel) -> None:
    """One mass-proportional load per element and one force per point mass, all -ws''(t) along
    the base motion, set at every step by :mod:`fem.transient` (the base held: the inertial frame
    of the base)."""
    mbs = model.mbs
    vec = np.array([-model.along[0], -model.along[1], 0.0])        # -ws'' along the base motion
    for bm in model.beams:
        for e in bm.elements:
            mk = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=e))
            load = int(mbs.AddLoad(ii.LoadMassProportional(markerNumber=mk, loadVector=[0.0, 0.0, 0.0])))
            model.loads.append(load)
            model.timed_loads.append((load, vec, "ws_ddot"))
    for node, m, _ in model.point_masses:
        if m > 0:
            mk = mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=node))
            load = int(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, 0.0])))
            model.loads.append(load)
            model.timed_loads.append((load, m * vec, "ws_ddot"))


def _add_point_forces(model: FeModel) -> None:
    """One force vector load per point force of the case, on the position of its beam's end
    node, along the force's fixed direction d (the base is held: its frame is the inertial
    one). The load's complex vector per unit force level, a exp(i phase) d, is kept in
    ``timed_loads``; :mod:`fem.transient` sets Re(vector x F exp(i Omega t)) once per step, as
    for the inertial loads (one Python call per step, where a load user function would be
    called from C++ at every Newton iteration)."""
    mbs = model.mbs
    for f in model.case.excitation.forces:
        node = model.beam(f.beam).nodes[-1]
        mk = mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=node))
        load = int(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, 0.0])))
        dx, dy = f.direction
        model.loads.append(load)
        model.timed_loads.append((load, f.phasor * np.array([dx, dy, 0.0]), "force"))


def _add_sensors(model: FeModel) -> None:
    """Internally stored displacement and velocity sensors at the base node and every beam's end."""
    watch = [model.base_nodes[0]] + [bm.nodes[-1] for bm in model.beams]
    for node in dict.fromkeys(watch):
        for kind, var in (("disp", exu.OutputVariableType.Displacement), ("vel", exu.OutputVariableType.Velocity)):
            model.sensors[(node, kind)] = model.mbs.AddSensor(ii.SensorNode(
                nodeNumber=node, storeInternal=True, writeToFile=False, outputVariableType=var))


def _lump_damping(case: Case, b, nodes: list[int], normal: np.ndarray, c: float, lumped: dict) -> None:
    """Add beam ``b``'s lumped transverse damping (13) to ``lumped`` ((node, coordinate) -> damper
    coefficient): c times each node's share of the beam length (a trapezoid rule) on the node's
    coordinate along the beam's normal, which must be x or y."""
    k_dir = _axis_index(normal)
    if k_dir is None:
        raise CaseError(f"{case.path}: damping.c: beam {b.name!r} at {b.direction_deg:g} deg; the FE "
                        "model lumps the transverse damping (13) on x or y coordinates, expected beams "
                        "parallel to x or y (or damping.c = 0)")
    le = b.length / (len(nodes) - 1)
    share = np.full(len(nodes), le)
    share[0] = share[-1] = 0.5 * le
    for k, node in enumerate(nodes):
        if b.parent is None and k == 0:
            continue                            # the clamped node does not move relative to the base
        lumped[(node, k_dir)] = lumped.get((node, k_dir), 0.0) + c * share[k]


def _element_damping(element: str, c: float, le: float) -> np.ndarray:
    """c int N^T N dx of the transverse field on one element: cubic Hermite (v_a, v'_a, v_b,
    v'_b) for ANCF, linear (v_a, v_b) for Beam2D."""
    if element == "ancf":
        return c * le / 420.0 * np.array([[156.0, 22 * le, 54.0, -13 * le],
                                          [22 * le, 4 * le * le, 13 * le, -3 * le * le],
                                          [54.0, 13 * le, 156.0, -22 * le],
                                          [-13 * le, -3 * le * le, -22 * le, 4 * le * le]])
    return c * le / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])


def _consistent_damping(model: FeModel, ii, bm: BeamMesh, c: float) -> tuple[list[int], np.ndarray]:
    """One damping-only ``ObjectGenericODE2`` per element of ``bm``: D = G^T C_e G, where the
    rows of G pick the element's transverse field values v = n . d and (ANCF) v' = n . d'.

    D acts on absolute velocities. (13) wants them relative to the base: when the base moves
    ("prescribed"), -D (q_dot - ws_dot T) = -D q_dot + ws_dot D T, with T every node translated
    along the base motion. The second vector, D T per unit ws_dot, is returned (over the beam's
    nodes, in their coordinates) and applied as a force set once per step
    (:func:`_relative_damping_force`). Coupling D to the base node instead would be exact too
    but fills the sparse Jacobian (1.5x the run time).

    Returns
    -------
    (objects, f_unit) : list of int, ndarray (n_nodes * ncoord,)
    """
    nc, n = model.ncoord, bm.normal
    le = bm.length / bm.n_elements
    Ce = _element_damping(model.element, c, le)
    rows = [(0, 0), (0, 2), (1, 0), (1, 2)] if model.element == "ancf" else [(0, 0), (1, 0)]
    G = np.zeros((len(rows), 2 * nc))
    for r, (j, first) in enumerate(rows):
        G[r, j * nc + first:j * nc + first + 2] = n
    D = G.T @ Ce @ G
    D[np.abs(D) < 1e-15 * np.abs(D).max()] = 0.0
    T = np.zeros(2 * nc)
    for j in (0, 1):
        T[j * nc:j * nc + 2] = model.along
    f_elem = D @ T
    f_unit = np.zeros(len(bm.nodes) * nc)
    zero = np.zeros_like(D)
    out = []
    for k, (a, b) in enumerate(zip(bm.nodes[:-1], bm.nodes[1:])):
        out.append(int(model.mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[a, b], massMatrix=zero,
                                                                stiffnessMatrix=zero, dampingMatrix=D))))
        f_unit[k * nc:(k + 2) * nc] += f_elem
    return out, f_unit


def _relative_damping_force(model: FeModel, ii, f_units: dict[int, np.ndarray]) -> None:
    """One force-only ``ObjectGenericODE2`` on every node whose damping needs the base's
    velocity: its force vector, ws_dot(t) times the sum of the beams' D T, is set by
    :mod:`fem.transient` once per step (one Python call, not one per element)."""
    nc = model.ncoord
    total: dict[int, np.ndarray] = {}
    for i, f in f_units.items():
        for k, node in enumerate(model.beams[i].nodes):
            total[node] = total.get(node, np.zeros(nc)) + f[k * nc:(k + 1) * nc]
    nodes = [node for node, f in total.items() if np.any(f != 0.0)]
    if not nodes:
        return
    f_unit = np.concatenate([total[node] for node in nodes])
    obj = model.mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=nodes, forceVector=[0.0] * len(f_unit)))
    model.timed_force = (int(obj), f_unit)


def _add_point_masses(model: FeModel, ii) -> None:
    """The case's ``[[masses]]`` at the end nodes of their beams.

    Beam2D: an ``ObjectRigidBody2D`` (mass m, inertia J) on the end node, exact for any motion.
    ANCF: an ``ObjectGenericODE2`` with the constant mass matrix diag(m, m) on the node's
    position and J n n^T on its slope coordinates: the rotation of a slope node is
    theta = atan2(r'_y, r'_x), whose rate is n . r_dot' to first order, so the rotary inertia
    is exact for the modal analysis and linearized in a transient (the point mass is exact).
    """
    m_end, J_end = end_masses(model.case.beams, model.case.masses)
    for bm, m, J in zip(model.beams, m_end, J_end):
        if m == 0.0 and J == 0.0:
            continue
        node = bm.nodes[-1]
        if model.element == "beam2d":
            model.mbs.AddObject(ii.ObjectRigidBody2D(nodeNumber=node, mass=m, inertia=J))
        else:
            if m > 0:
                model.mbs.AddObject(ii.ObjectMassPoint2D(nodeNumber=node, mass=m))
            if J > 0:
                M = np.zeros((4, 4))
                M[2:, 2:] = J * np.outer(bm.normal, bm.normal)
                model.mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[node], massMatrix=M,
                                                         stiffnessMatrix=np.zeros((4, 4)),
                                                         dampingMatrix=np.zeros((4, 4))))
        model.point_masses.append((node, m, J))


def _slope_tie(mbs, ii, m_parent: int, m_child: int, a_p: np.ndarray, R: np.ndarray) -> int:
    """The rotational part of a rigid ANCF junction: c = r_c' x (R r_p') = 0.

    r' = reference slope + slope displacement (the markers' coordinates 2, 3 of each node);
    R turns the parent's reference slope a_p onto the child's, a_c = R a_p. The cross product
    vanishes exactly when the tangents keep the junction angle, for any rotation and any
    stretch of either beam. Evaluated in Python (exudyn has no built-in bilinear coordinate
    constraint): one call per Newton iteration, with its exact Jacobian.
    """
    a_p = np.asarray(a_p, float)
    a_c = R @ a_p
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])               # a x b = a @ J @ b
    JR, RtJt = J @ R, R.T @ J.T
    apx, apy, acx, acy = (float(v) for v in (*a_p, *a_c))
    r00, r01, r10, r11 = (float(v) for v in R.ravel())

    def slopes(q):
        px, py = apx + q[2], apy + q[3]
        cx, cy = acx + q[6], acy + q[7]
        return px, py, cx, cy

    def constraint(mbs_, t, item, q, q_t, velocity_level):
        if velocity_level:                                  # d/dt of c (index-2 solvers)
            px, py, cx, cy = slopes(q)
            rpx, rpy = r00 * px + r01 * py, r10 * px + r11 * py
            dpx, dpy = r00 * q_t[2] + r01 * q_t[3], r10 * q_t[2] + r11 * q_t[3]
            return [q_t[6] * rpy - q_t[7] * rpx + cx * dpy - cy * dpx]
        px, py, cx, cy = slopes(q)
        return [cx * (r10 * px + r11 * py) - cy * (r00 * px + r01 * py)]

    def jacobian(mbs_, t, item, q, q_t, velocity_level):
        px, py, cx, cy = slopes(q)
        dc = JR @ np.array([px, py])                        # dc / d r_c'
        dp = RtJt @ np.array([cx, cy])                      # dc / d r_p'
        return np.array([[0.0, 0.0, dp[0], dp[1], 0.0, 0.0, dc[0], dc[1]]])

    return int(mbs.AddObject(ii.ObjectConnectorCoordinateVector(
        markerNumbers=[m_parent, m_child], scalingMarker0=np.zeros((1, 1)),
        constraintUserFunction=constraint, jacobianUserFunction=jacobian)))


def _add_supports(model: FeModel, ii, motion) -> None:
    """Clamp every base node to ground; in "prescribed" mode the coordinate along the base
    motion follows ws(t) through the constraint's offset (and its time derivative for
    velocity-level use)."""
    mbs = model.mbs
    ground = mbs.AddNode(ii.NodePointGround())
    m_ground = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    k_along = _axis_index(model.along)
    sign = float(np.sign(model.along[k_along])) if k_along is not None else 1.0
    for node in model.base_nodes:
        for k in model.clamped_coordinates(node):
            m = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=k))
            if model.base_motion == "prescribed" and k == k_along:
                if motion is None:
                    raise ValueError("base_motion 'prescribed' needs a motion")
                w0, om = sign * motion.w0, motion.omega
                # exudyn calls these from C++ on every constraint evaluation: keep them minimal
                def offset(mbs_, t, item, value, w0=w0, om=om):
                    return w0 * math.cos(om * t)

                def offset_t(mbs_, t, item, value, w0=w0, om=om):
                    return -w0 * om * math.sin(om * t)

                mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[m_ground, m], offsetUserFunction=offset,
                                                           offsetUserFunction_t=offset_t))
            else:
                mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[m_ground, m]))
