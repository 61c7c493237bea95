"""Modal analysis of the FE model: natural frequencies, mode shapes in the GMM's coordinates,
mesh convergence.

The model is linearized about the undeformed state by exudyn itself (mass matrix and the
analytic Jacobian of the elastic forces from its static solver, as ``ComputeODE2Eigenvalues``
does). The clamped coordinates are removed and the ANCF junction ties eliminated exactly
(:meth:`fem.build.FeModel.reduction`), and the lowest modes are found by shift-invert Lanczos
(``scipy.sparse.linalg.eigsh`` about sigma = 0) on the diagonally scaled pencil. That is
deliberate: a dense generalized eigensolver loses the low frequencies to round-off here (the
ratio of the stiffest element modes to omega_1^2 is ~1e9-1e13, more with stiffened axial
or shear terms) and returns omega_1 with errors of 1e-5 to 1e-2, while shift-invert keeps them
at the level of the assembled matrices.
"""
from __future__ import annotations

import time

import exudyn as exu
import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from validate.case import Case
from validate.results import BeamShape, ModalResult, Provenance

from .build import FeModel, build_model, exudyn_console
from .corotational.modal import corotational_modal
from .fields import beam_fields
from .mesh import element_counts, resolve_settings


def linear_matrices(model: FeModel, damping: bool = False):
    """Dense M, K (and D) of the model linearized about its initial state (all ODE2
    coordinates, constraints not applied)."""
    solver = exu.MainSolverStatic()
    sim = exu.SimulationSettings()
    # the static solver's initialization opens solution/ in the working directory otherwise
    sim.solution.file.write = False
    with exudyn_console(model.messages):
        solver.InitializeSolver(model.mbs, sim)
        n = solver.GetODE2size()
        solver.ComputeMassMatrix(model.mbs)
        M = np.array(solver.GetSystemMassMatrix())
        solver.ComputeJacobianODE2RHS(model.mbs, scalarFactor_ODE2=-1.0, scalarFactor_ODE2_t=0.0,
                                      scalarFactor_ODE1=0.0)
        K = np.array(solver.GetSystemJacobian())[:n, :n]
        if not damping:
            return M, K
        solver.ComputeJacobianODE2RHS(model.mbs, scalarFactor_ODE2=0.0, scalarFactor_ODE2_t=-1.0,
                                      scalarFactor_ODE1=0.0)
        D = np.array(solver.GetSystemJacobian())[:n, :n]
    return M, K, D


def solve_modes(model: FeModel, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """The lowest ``n_modes`` natural frequencies (rad/s) and mass-normalized mode shapes in
    all ODE2 coordinates, shape (ndof, n_modes).

    Raises
    ------
    RuntimeError
        If the reduced stiffness matrix is singular (a mechanism: the structure is not held).
    """
    M, K = linear_matrices(model)
    T = model.reduction()
    Kr = T.T @ sp.csr_matrix(0.5 * (K + K.T)) @ T
    Mr = T.T @ sp.csr_matrix(0.5 * (M + M.T)) @ T
    # equilibrate: rotations/slopes and displacements differ in stiffness by ~1e6
    d = 1.0 / np.sqrt(np.abs(Kr.diagonal()))
    Dg = sp.diags(d)
    Ks, Ms = (Dg @ Kr @ Dg).tocsc(), (Dg @ Mr @ Dg).tocsc()
    k = min(n_modes, Ks.shape[0] - 2)
    try:
        # a fixed start vector: ARPACK's default is random, which moves omega in the 14th digit run to run
        lam, V = spl.eigsh(Ks, k=k, M=Ms, sigma=0.0, which="LM", tol=1e-14, v0=np.ones(Ks.shape[0]))
    except RuntimeError as exc:       # singular factorization inside ARPACK's shift-invert
        raise RuntimeError(f"FE modal analysis: the stiffness matrix is singular ({exc}); the structure "
                           "is not held against rigid motion") from None
    order = np.argsort(lam)
    lam, V = lam[order], V[:, order]
    Phi = T @ (d[:, None] * V)
    # mass-normalize in the full coordinates (Phi^T M Phi = I)
    Phi = Phi / np.sqrt(np.einsum("ir,ij,jr->r", Phi, M, Phi))[None, :]
    return np.sqrt(np.abs(lam)), Phi


def sample_shapes(model: FeModel, Phi: np.ndarray, points: int = 41) -> tuple[BeamShape, ...]:
    """Mode shapes as transverse displacement v_i(x_i) along each beam's left normal at
    ``points`` equally spaced positions (the GMM's coordinates)."""
    out = []
    for bm in model.beams:
        x = np.linspace(0.0, bm.length, points)
        _, v = beam_fields(model, bm.name, Phi, x)      # (points, n_modes)
        out.append(BeamShape(bm.name, x, np.ascontiguousarray(v.T)))
    return tuple(out)


def fem_modal(case: Case, *, n_modes: int = 8, points: int = 41, **overrides) -> ModalResult:
    """Natural frequencies and mode shapes of the case's FE model.

    Parameters
    ----------
    case : Case
    n_modes : int
    points : int
        Samples per beam of the mode shapes.
    **overrides
        ``[fem]`` keys (e.g. ``element="beam2d"``, ``elements_per_beam=32``,
        ``axial_stiffness_factor=100``), validated like the case file.

    Returns
    -------
    ModalResult
        ``omega`` in rad/s; one :class:`BeamShape` per case beam (sign free); ``info`` with the
        mesh (element, elements per beam, coordinates, stiffness and inertia factors).
    """
    settings = resolve_settings(case, overrides)
    if settings.element == "corotational":           # its own compiled model (fem.corotational)
        return corotational_modal(case, settings, n_modes=n_modes, points=points)
    t0 = time.perf_counter()
    model = build_model(case, settings)
    omega, Phi = solve_modes(model, n_modes)
    shapes = sample_shapes(model, Phi, points)
    info = model.info()
    info["seconds"] = time.perf_counter() - t0
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model=f"fem-{model.element}",
                      settings={**_settings_dict(settings), "n_modes": n_modes, "points": points,
                                "elements_per_beam": list(element_counts(case, settings))})
    return ModalResult(omega=omega, shapes=shapes, provenance=prov, info=info)


def modal_damping(case: Case, *, n_modes: int = 8, points: int = 41, **overrides) -> tuple[ModalResult, np.ndarray]:
    """Natural modes and the modal damping matrix mu = Phi^T D Phi (mass-normalized modes) of
    the FE model's damping (13) -- the FE counterpart of the GMM's mu_sj = c sum_i int phi_is
    phi_ij. Signs follow the returned shapes.

    Returns
    -------
    (ModalResult, mu) : mu of shape (n_modes, n_modes), 1/s
    """
    settings = resolve_settings(case, overrides)
    if settings.element == "corotational":
        return corotational_modal(case, settings, n_modes=n_modes, points=points, damping=True)
    model = build_model(case, settings)
    omega, Phi = solve_modes(model, n_modes)
    _, _, D = linear_matrices(model, damping=True)
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model=f"fem-{model.element}",
                      settings={**_settings_dict(settings), "damping_matrix": settings.damping_matrix,
                                "n_modes": n_modes, "elements_per_beam": list(element_counts(case, settings))})
    res = ModalResult(omega=omega, shapes=sample_shapes(model, Phi, points), provenance=prov, info=model.info())
    return res, Phi.T @ D @ Phi


def _settings_dict(settings) -> dict:
    keys = ["element", "element_length", "axial_stiffness_factor"]
    if settings.element == "beam2d":
        keys += ["shear_stiffness_factor", "rotary_inertia_factor"]
    return {k: getattr(settings, k) for k in keys}


def mesh_convergence(case: Case, *, n_modes: int = 8, start=None, tol: float | None = None,
                     max_doublings: int = 6, **overrides):
    """Frequencies under mesh refinement: element counts doubled until no omega changes by more
    than ``tol`` (relative) from the previous mesh, or ``max_doublings`` is reached.

    Parameters
    ----------
    start : int or sequence of int, optional
        Elements per beam of the first mesh (default: the case's mesh).
    tol : float, optional
        Default ``[fem] mesh_tolerance``.

    Returns
    -------
    pandas.DataFrame
        One row per mesh: ``elements`` (per beam, as a string), ``coordinates``, ``omega_1..n``
        (rad/s), ``max_change`` (largest relative change from the previous row), ``converged``
        and, from the third row on, ``richardson_order`` (observed order of convergence of the
        mode with the largest change, from three meshes) and ``order_1..n`` (the observed order
        of every mode, log2 of the ratio of its last two changes; NaN where they differ in sign,
        i.e. at round-off).
    """
    settings = resolve_settings(case, overrides)
    tol = settings.mesh_tolerance if tol is None else tol
    if start is None:
        counts = np.array(element_counts(case, settings))
    else:
        counts = np.broadcast_to(np.atleast_1d(np.asarray(start, int)), (len(case.beams),)).copy()
    rows, prev, prev2 = [], None, None
    for step in range(max_doublings + 1):
        res = fem_modal(case, n_modes=n_modes, points=3, **{**overrides, "elements_per_beam": counts.tolist()})
        om = res.omega
        row = {"elements": "/".join(str(c) for c in counts), "coordinates": res.info["coordinates"]}
        row.update({f"omega_{r + 1}": float(w) for r, w in enumerate(om)})
        change = np.nan if prev is None else float(np.max(np.abs(om / prev - 1.0)))
        row["max_change"] = change
        row["richardson_order"] = np.nan
        row.update({f"order_{r + 1}": np.nan for r in range(len(om))})
        if prev2 is not None:
            d1, d2 = prev - prev2, om - prev
            r = int(np.argmax(np.abs(d2 / om)))
            if d2[r] != 0 and d1[r] / d2[r] > 0:
                row["richardson_order"] = float(np.log2(d1[r] / d2[r]))
            for k in range(len(om)):
                if d2[k] != 0 and d1[k] / d2[k] > 0:
                    row[f"order_{k + 1}"] = float(np.log2(d1[k] / d2[k]))
        row["converged"] = bool(change < tol) if prev is not None else False
        rows.append(row)
        if row["converged"]:
            break
        prev2, prev = prev, om
        counts = counts * 2
    return pd.DataFrame(rows)


def richardson(omega_h: np.ndarray, omega_h2: np.ndarray, order: float) -> np.ndarray:
    """Richardson extrapolation to zero element size from meshes h and h/2 converging at
    ``order``: omega_0 = omega_h2 + (omega_h2 - omega_h) / (2^order - 1)."""
    return omega_h2 + (omega_h2 - omega_h) / (2.0**order - 1.0)


#: observed order of convergence of the frequencies under mesh refinement (mesh_convergence
#: measures it: cubic Hermite ANCF ~4, linear Simo-Reissner ~2)
ORDER = {"ancf": 4.0, "beam2d": 2.0, "corotational": 4.0}


def converged_frequencies(case: Case, *, n_modes: int = 8, **overrides) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frequencies on the case's mesh and on the mesh with twice the elements, and their
    Richardson extrapolation to zero element size (order :data:`ORDER` of the element).

    Returns
    -------
    (omega_h, omega_h2, omega_0) : ndarrays (n_modes,)
    """
    settings = resolve_settings(case, overrides)
    counts = np.array(element_counts(case, settings))
    a = fem_modal(case, n_modes=n_modes, points=3, **{**overrides, "elements_per_beam": counts.tolist()}).omega
    b = fem_modal(case, n_modes=n_modes, points=3, **{**overrides, "elements_per_beam": (2 * counts).tolist()}).omega
    return a, b, richardson(a, b, ORDER[settings.element])


def frequency_budget(case: Case, *, n_modes: int = 8, stiff: float = 100.0, **overrides):
    """Where the FE frequencies differ from an inextensible Euler-Bernoulli model, mode by mode.

    Each effect is taken out in turn on converged (Richardson-extrapolated) frequencies:
    the mesh (case mesh vs zero element size), the axial compliance (EA x ``stiff``), for
    "beam2d" also the shear compliance (kappa G A x ``stiff``) and the rotary inertia
    (rho I / ``stiff``). A stiffness scaled by ``stiff`` leaves 1/``stiff`` of its effect, which
    is removed by extrapolating linearly in 1/factor (the frequency shift of a small compliance
    is proportional to it).

    For "ancf" the decomposition is complete to ~1e-8 (omega_limit equals the GMM's
    inextensible Euler-Bernoulli frequencies, tests/test_fem_modal.py). For "beam2d" the
    stiffened eigenproblems (EA, kappa G A x 100 on ~600 linear elements per beam) are
    ill-conditioned: their frequencies carry round-off of ~1e-5 relative, so the columns of
    mode 1 (effects of a few 1e-5) are at the noise level there.

    Returns
    -------
    pandas.DataFrame
        Index mode 1..n; columns ``omega_mesh`` (case mesh, rad/s), ``mesh`` (its discretization
        error), ``axial``, [``shear``, ``rotary``] (shift of omega caused by each effect, rad/s),
        ``omega_limit`` (converged, all effects out) with
        omega_mesh = omega_limit + mesh + axial [+ shear + rotary].
    """
    settings = resolve_settings(case, overrides)
    base = {k: v for k, v in overrides.items()
            if k not in ("axial_stiffness_factor", "shear_stiffness_factor", "rotary_inertia_factor")}
    steps = [("axial", {"axial_stiffness_factor": stiff})]
    if settings.element == "beam2d":
        steps += [("shear", {"shear_stiffness_factor": stiff}), ("rotary", {"rotary_inertia_factor": 1.0 / stiff})]
    current: dict = {}
    omega_h, _, prev = converged_frequencies(case, n_modes=n_modes, **base)
    table = {"omega_mesh": omega_h, "mesh": omega_h - prev}
    for name, change in steps:
        current = {**current, **change}
        _, _, nxt = converged_frequencies(case, n_modes=n_modes, **base, **current)
        shift = (prev - nxt) * stiff / (stiff - 1.0)       # the full effect, extrapolated in 1/factor
        table[name] = shift
        prev = prev - shift
    table["omega_limit"] = prev
    return pd.DataFrame(table, index=pd.RangeIndex(1, n_modes + 1, name="mode"))
