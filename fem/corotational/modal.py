"""Modal analysis of the corotational model from the tangent at the reference state.

K = K_t(q = 0) (the corotational tangent at rest is the linear Euler-Bernoulli stiffness) and
the constant consistent mass M, clamped coordinates removed. The pencil is solved as
M phi = mu K phi with mu = 1 / omega^2 (scipy.linalg.eigh, both matrices diagonally scaled;
sparse shift-invert Lanczos for large meshes):
the low modes are then the *largest* eigenvalues, accurate relative to mu_max, while the
axial modes (omega^2 up to ~1e13 times omega_1^2 with a stiffened EA) are at the bottom where
their round-off does not matter. Deterministic (dense LAPACK, no random start vector).
"""
from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from validate.case import Case
from validate.results import BeamShape, ModalResult, Provenance

from .assembly import band_to_dense
from .fields import beam_transverse
from .model import CorotationalModel, build_corotational


def reference_matrices(model: CorotationalModel) -> tuple[np.ndarray, np.ndarray]:
    """Dense (K, M) of the free coordinates at the reference state."""
    _, Kb = model.asm.internal(np.zeros(model.mesh.n))
    return band_to_dense(Kb), band_to_dense(model.asm.Mb)


#: above this many coordinates the modes come from sparse shift-invert Lanczos instead
DENSE_LIMIT = 1500


def _band_to_sparse(Ab: np.ndarray):
    n, b1 = Ab.shape
    b = b1 - 1
    diags = [Ab[:, b]] + [Ab[d:, b - d] for d in range(1, b1)]
    L = sp.diags(diags, [0] + [-d for d in range(1, b1)], shape=(n, n), format="csr")
    return (L + sp.triu(L.T, 1)).tocsc()


def solve_modes(model: CorotationalModel, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n_modes`` natural frequencies (rad/s) and mass-normalized shapes (n, n_modes).

    Dense M phi = mu K phi up to :data:`DENSE_LIMIT` coordinates; beyond it shift-invert Lanczos
    about sigma = 0 on the diagonally scaled pencil (as :func:`fem.modal.solve_modes`), with a
    fixed start vector (deterministic).
    """
    n = model.mesh.n
    k = min(n_modes, n)
    if n > DENSE_LIMIT:
        _, Kb = model.asm.internal(np.zeros(n))
        K, M = _band_to_sparse(Kb), _band_to_sparse(model.asm.Mb)
        d = 1.0 / np.sqrt(np.abs(K.diagonal()))
        Dg = sp.diags(d)
        lam, V = spl.eigsh((Dg @ K @ Dg).tocsc(), k=k, M=(Dg @ M @ Dg).tocsc(), sigma=0.0, which="LM",
                           tol=1e-14, v0=np.ones(n))
        order = np.argsort(lam)
        mu, V = 1.0 / lam[order], V[:, order]
        Mfull = M
    else:
        K, M = reference_matrices(model)
        d = 1.0 / np.sqrt(np.abs(np.diag(K)))
        Ks, Ms = d[:, None] * K * d[None, :], d[:, None] * M * d[None, :]
        mu, V = sl.eigh(Ms, Ks, subset_by_index=[n - k, n - 1])
        order = np.argsort(-mu)
        mu, V = mu[order], V[:, order]
        Mfull = M
    Phi = d[:, None] * V
    Phi = Phi / np.sqrt(np.einsum("ir,ir->r", Phi, Mfull @ Phi))[None, :]
    # a deterministic sign: the largest coordinate of each shape positive
    sign = np.sign(Phi[np.argmax(np.abs(Phi), axis=0), np.arange(k)])
    return 1.0 / np.sqrt(mu), Phi * sign[None, :]


def corotational_modal(case: Case, settings, *, n_modes: int = 8, points: int = 41,
                       damping: bool = False):
    """Natural frequencies and mode shapes (v along each beam's left normal) of the case's
    corotational model; the same :class:`ModalResult` as :func:`fem.modal.fem_modal`. With
    ``damping``, also the modal damping matrix mu = Phi^T D Phi of (13) (mass-normalized
    modes), as :func:`fem.modal.modal_damping` returns it: (ModalResult, mu)."""
    t0 = time.perf_counter()
    model = build_corotational(case, settings)
    omega, Phi = solve_modes(model, n_modes)
    shapes = []
    for bm in model.beams:
        x = np.linspace(0.0, bm.length, points)
        shapes.append(BeamShape(bm.name, x, np.ascontiguousarray(beam_transverse(model, bm.name, Phi, x).T)))
    info = model.info()
    info["seconds"] = time.perf_counter() - t0
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem-corotational",
                      settings={"element": "corotational", "element_length": settings.element_length,
                                "axial_stiffness_factor": settings.axial_stiffness_factor, "n_modes": n_modes,
                                "points": points, "elements_per_beam": list(model.counts)})
    res = ModalResult(omega=omega, shapes=tuple(shapes), provenance=prov, info=info)
    if damping:
        D = band_to_dense(model.asm.Db)
        return res, Phi.T @ D @ Phi
    return res
