"""Geometrically exact FE model of the slewing beam on a DC-motor-driven hub (exudyn).

Model
-----
- Beam: ``ObjectBeamGeometricallyExact2D`` (Simo-Reissner: extensible, shear deformable with
  kappa G A, kappa = 5/6, rotary inertia rho I) on ``NodeRigidBody2D`` nodes along +x.
- Hub: the beam's root node, its x and y held by coordinate constraints, so that the clamp is
  exact (the root cross-section turns with the hub) and the node's rotation coordinate is theta.
- Nonideal drive: an ``ObjectGenericODE2`` on (Q, x0, y0, theta), Q an electric-charge coordinate
  (``NodeGenericODE2``) whose rate is the armature current i = Q'. With mass diag(L, 0, 0, J) and
  the constant, non-symmetric damping matrix

        D = [[R, 0, 0, Kb Ng], [0]*4, [0]*4, [-Kt Ng, 0, 0, Ng^2 Cm]]

  its rows are exactly L i' + R i + Kb Ng theta' = U and J theta'' + Ng^2 Cm theta' - Ng Kt i =
  (beam moment), with U(t) a ``LoadCoordinate`` on Q. The current is thus a first-order state
  carried as the velocity of an ODE2 coordinate: exudyn's implicit generalized-alpha integrator
  treats it with the rest of the system and an exact Jacobian (linear, in C++), no Python in the
  loop except U(t). (The armature is first order in i; generalized-alpha integrates it to second
  order in the step, like everything else.)
- Ideal drive: theta(t) of the motor alone (:class:`validate.motor.MotorAlone`, exact)
  prescribed by a coordinate constraint with offset user functions theta(t), theta'(t); the
  constraint's Lagrange multiplier is the moment between hub and beam.

Outputs (:class:`validate.results.SlewingResponse`): theta and rates, the current, the
tip deflection in the hub frame v(L) = -sin(theta) X + cos(theta) Y, the root moment (nonideal:
J theta'' - (Ng Kt i - Ng^2 Cm theta'); ideal: the constraint moment), the deflection projected on
the unit-mean-square cantilever modes (cubic Hermite interpolation of v with v' = sin(phi - theta)
between nodes, Gauss quadrature), and the energies: beam kinetic and potential energy from
exudyn's per-element outputs, electrical and friction integrals by the trapezoidal rule on the
step grid.

With ``[fem] element = "corotational"`` :func:`run_fem` runs the corotational hub-beam of
:mod:`fem.corotational.hub` instead (same channels, :func:`slewing_channels`); any other element
keeps this Beam2D model.

This module does not import :mod:`gmm`: the cantilever mode shapes used for the projection are
handed in by the caller (``shapes``; :func:`validate.runs.simulate_slewing` passes those of
:mod:`gmm.slewing_modes`, the shapes ROM (b) is built on).
"""
from __future__ import annotations

import time
from typing import Callable

import exudyn as exu
import numpy as np
from exudyn.itemInterface import (CoordinateConstraint, LoadCoordinate, MarkerNodeCoordinate, NodeGenericODE2,
                                  NodePointGround, NodeRigidBody2D, ObjectBeamGeometricallyExact2D, ObjectGenericODE2,
                                  SensorBody, SensorNode, SensorObject)

from validate.case import Case, CaseError, SlewingRun
from validate.motor import MotorAlone, VoltageProfile, drive_from_case
from validate.results import Provenance, SlewingResponse

from . import FemSolveError
from .build import exudyn_console
from .corotational.hub import run_corotational
from .slewing_channels import NEWTON_MAX_ITERATIONS, settings_from_case, slewing_channels
from .transient import integrator_settings

# --------------------------------------------------------------------------- projection


# --------------------------------------------------------------------------- the model


def _prescribed_motion(motor: MotorAlone, step: float, t_end: float):
    """theta(t), theta'(t) of the motor alone for the constraint's user functions.

    The integrator asks at the step times: those values are tabulated once (exact: :meth:`validate.motor.MotorAlone.on_grid`);
    any other time falls back to the exact solution. Same numbers as calling the motor every
    time, at a fraction of the cost (one 5x5 matrix exponential per call otherwise).
    """
    n = int(round(t_end / step)) + 2
    ms = motor.on_grid(step, n)
    th, thd = ms.theta, ms.theta_dot

    def lookup(t, table, exact):
        k = int(round(t / step))
        if 0 <= k < n and abs(t - k * step) <= 1e-9 * step:
            return float(table[k])
        return exact(t)

    return (lambda t: lookup(t, th, motor.theta)), (lambda t: lookup(t, thd, motor.theta_dot))


def _beam_on_hub(mbs, beam, nel: int):
    """Beam2D elements along +x from the hub node (node 0), whose x and y are held: the node's
    rotation coordinate is the hub angle theta and the root cross-section turns with it (exact
    clamp). Returns (nodes, elements, ground marker, the hub node's three coordinate markers)."""
    Le = beam.length / nel
    nodes = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[k * Le, 0.0, 0.0])) for k in range(nel + 1)]
    rhoI = beam.material.density * beam.section.I
    elems = [mbs.AddObject(ObjectBeamGeometricallyExact2D(
        nodeNumbers=[nodes[k], nodes[k + 1]], length=Le, massPerLength=beam.rhoA, crossSectionInertia=rhoI,
        bendingStiffness=beam.EI, axialStiffness=beam.EA, shearStiffness=beam.GA)) for k in range(nel)]
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    m_hub = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c)) for c in range(3)]
    for c in (0, 1):
        mbs.AddObject(CoordinateConstraint(markerNumbers=[m_ground, m_hub[c]]))
    return nodes, elems, m_ground, m_hub


def hub_beam_frequencies(case: Case, gear_ratio: float, elements: int | None = None, n: int = 4,
                         hub_inertia: float | None = None) -> np.ndarray:
    """Natural frequencies (rad/s) of the FE beam on a free hub of inertia J at rest (motor
    circuit open, no friction), the rigid rotation dropped; ``hub_inertia`` overrides
    J = I_shaft + Ng^2 I_motor. J -> infinity gives the clamped-free beam, J = 0 the hinged-free
    one: the linear limit of the hub-beam coupling that ROM (b) must share."""
    J = drive_from_case(case, gear_ratio).J if hub_inertia is None else float(hub_inertia)
    nel = elements or case.slewing.full.fem_elements
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, _, _, _ = _beam_on_hub(mbs, case.beams[0], nel)
    if J > 0:
        mbs.AddObject(ObjectGenericODE2(nodeNumbers=[nodes[0]], massMatrix=np.diag([0.0, 0.0, J]),
                                        stiffnessMatrix=np.zeros((3, 3)), dampingMatrix=np.zeros((3, 3))))
    mbs.Assemble()
    with exudyn_console():
        w2, _ = mbs.ComputeODE2Eigenvalues(numberOfEigenvalues=0, useSparseSolver=False)
    w = np.sqrt(np.clip(np.sort(np.real(w2)), 0.0, None))
    # the lowest is the rigid rotation of hub and beam (omega = 0, free hub)
    return w[1:n + 1]


def run_fem(case: Case, gear_ratio: float, drive: str, run: SlewingRun, *,
            shapes: Callable[[int, np.ndarray], np.ndarray], elements: int | None = None,
            step: float | None = None, modes: int | None = None) -> SlewingResponse:
    """One FE slewing run.

    Parameters
    ----------
    case : a slewing case; gear_ratio : Ng; drive : "ideal" or "nonideal";
    run : the profile (t_end, output_step, fem_elements, fem_step, rom_modes);
    shapes : ``shapes(n, xi)``, the first n unit-mean-square clamped-free modes at xi = s / L,
        shape (n, len(xi)): the basis the deflection is projected on (ROM (b)'s modes);
    elements, step : override the profile's mesh and time step;
    modes : number of cantilever modes to project the deflection on (default: rom_modes, >= 2).
    """
    if case.fem.element == "corotational":       # the corotational formulation ([fem] element)
        return run_corotational(case, gear_ratio, drive, run, shapes=shapes, elements=elements, step=step,
                                modes=modes)

    if drive not in ("ideal", "nonideal"):
        raise ValueError(f"drive {drive!r}; expected 'ideal' or 'nonideal'")
    if case.hub.radius != 0.0:
        raise CaseError(f"{case.path}: hub.radius: found {case.hub.radius!r}; expected 0 for the FE model "
                        "(the beam root sits on the slewing axis; an offset root is not built yet)")
    st = settings_from_case(case, run, elements, step)
    beam = case.beams[0]
    dr = drive_from_case(case, gear_ratio)
    U = VoltageProfile(case.voltage)
    mo, ng, J = dr.motor, dr.gear_ratio, dr.J
    n_modes = max(2, modes or run.rom_modes)
    L, nel = beam.length, st.elements
    Le = L / nel
    ideal = drive == "ideal"

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, elems, m_ground, m_hub = _beam_on_hub(mbs, beam, nel)

    sensors = {}
    if ideal:
        motor = MotorAlone(dr, U)
        theta_of, theta_dot_of = _prescribed_motion(motor, st.step, run.t_end)
        prescribed = mbs.AddObject(CoordinateConstraint(
            markerNumbers=[m_ground, m_hub[2]],
            offsetUserFunction=lambda mbs_, t, item, off: theta_of(t),
            offsetUserFunction_t=lambda mbs_, t, item, off: theta_dot_of(t)))
        sensors["moment"] = mbs.AddSensor(SensorObject(objectNumber=prescribed, storeInternal=True,
                                                       outputVariableType=exu.OutputVariableType.Force))
    else:
        charge = mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                             initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
        M = np.diag([mo.inductance, 0.0, 0.0, J])
        D = np.zeros((4, 4))
        D[0, 0], D[0, 3] = mo.resistance, mo.back_emf_constant * ng
        D[3, 0], D[3, 3] = -mo.torque_constant * ng, dr.friction
        mbs.AddObject(ObjectGenericODE2(nodeNumbers=[charge, nodes[0]], massMatrix=M, dampingMatrix=D,
                                        stiffnessMatrix=np.zeros((4, 4))))
        m_q = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=charge, coordinate=0))
        mbs.AddLoad(LoadCoordinate(markerNumber=m_q, load=0.0, loadUserFunction=lambda mbs_, t, load: float(U(t))))
        sensors["charge"] = mbs.AddSensor(SensorNode(nodeNumber=charge, storeInternal=True,
                                                     outputVariableType=exu.OutputVariableType.Coordinates_t))
    ov = exu.OutputVariableType
    sensors["hub_v"] = mbs.AddSensor(SensorNode(nodeNumber=nodes[0], storeInternal=True, outputVariableType=ov.Coordinates_t))
    sensors["hub_a"] = mbs.AddSensor(SensorNode(nodeNumber=nodes[0], storeInternal=True, outputVariableType=ov.Coordinates_tt))
    sensors["nodes"] = [mbs.AddSensor(SensorNode(nodeNumber=nd, storeInternal=True, outputVariableType=ov.Coordinates))
                        for nd in nodes]
    sensors["kin"] = [mbs.AddSensor(SensorBody(bodyNumber=e, storeInternal=True, outputVariableType=ov.KineticEnergy))
                      for e in elems]
    sensors["pot"] = [mbs.AddSensor(SensorBody(bodyNumber=e, storeInternal=True, outputVariableType=ov.PotentialEnergy))
                      for e in elems]
    mbs.Assemble()

    steps = int(round(run.t_end / st.step))
    # full Newton on the increment (the residual test stalls at round-off against the stiff EA),
    # dense linear solves: the beam on the hub has ~50 coordinates
    ss = integrator_settings(st.spectral_radius, "increment", st.newton_tolerance, NEWTON_MAX_ITERATIONS,
                             0.0, steps * st.step, steps, sparse=False, modified_newton=False)
    t0 = time.perf_counter()
    try:
        with exudyn_console():       # exudyn's own warnings (memory allocation) stay off the console
            ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except exu.ExudynError as exc:   # SolverError on a Newton failure
        raise FemSolveError(f"FE slewing run {drive} Ng={gear_ratio:g} failed: {exc}; try a smaller "
                            "[slewing.<profile>] fem_step") from None
    wall = time.perf_counter() - t0
    if ok is False:
        raise FemSolveError(f"FE slewing run {drive} Ng={gear_ratio:g} did not finish; try a smaller "
                            "[slewing.<profile>] fem_step")

    get = mbs.GetSensorStoredData
    hv, ha = get(sensors["hub_v"]), get(sensors["hub_a"])
    t = hv[:, 0]
    nodal = np.stack([get(s)[:, 1:4] for s in sensors["nodes"]], axis=1)        # (m, nel+1, 3)
    theta = nodal[:, 0, 2]
    thd, thdd = hv[:, 3], ha[:, 3]
    if ideal:
        ms = motor(t)
        current = ms.current
        mroot = get(sensors["moment"])[:, 1]
    else:
        current = get(sensors["charge"])[:, 1]
        mroot = J * thdd - dr.torque(current, thd)
    e_kin = np.sum([get(s_)[:, 1] for s_ in sensors["kin"]], axis=0)
    e_pot = np.sum([get(s_)[:, 1] for s_ in sensors["pot"]], axis=0)
    ch, slope = slewing_channels(t, theta, thd, thdd, current, mroot, nodal, np.arange(nel + 1) * Le, e_kin, e_pot,
                                 dr, U, shapes, n_modes, L)
    every = int(round(run.output_step / st.step))
    ch = {k: np.asarray(val)[::every] for k, val in ch.items()}
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem",
                      settings={"drive": drive, "gear_ratio": gear_ratio, "t_end": run.t_end,
                                "output_step": run.output_step, **st.as_dict(), "element": "Beam2D"})
    return SlewingResponse(model="fem", drive=drive, gear_ratio=float(gear_ratio), t=t[::every], channels=ch,
                           provenance=prov, wall_time=wall,
                           info={"elements": nel, "step": st.step, "J": J, "max_slope": slope,
                                 "exudyn": exu.config.Version() if hasattr(exu, "config") else exu.GetVersionString()})
