"""Global modes of a tree of beams: Phi_r(x) = [phi_1r(x1), phi_2r(x2), ...] (31)-(34).

Each mode r is the null vector of H(omega_r) (:mod:`gmm.treefreq`) in the well-conditioned
basis of each beam, with the rigid axial translation u_ir of every (inextensible) beam, scaled
to unit modal mass (33),

    M_r = sum_i [int_0^li rho_i phi_ir^2 dx + rho_i l_i u_ir^2]
          + sum_ends [m_i (u_ir^2 + phi_ir(l_i)^2) + J_i phi_ir'(l_i)^2] = 1,

the axial terms being, for the T, the paper's (rho2 l2 + rho3 l3) phi_1r(l1)^2 (u2 = -u3 =
-phi_1(l1)). The modal stiffness is (34), K_r = sum_i int_0^li E_i I_i phi_ir''^2 dx = omega_r^2.
Sign: the largest displacement of each mode (over all beams) is positive.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.case import Case, GmmSettings
from validate.results import BeamShape, ModalResult, Provenance

from .beamfunc import basis, to_paper
from .frequency import find_roots as tee_roots
from .quadrature import gauss_legendre
from .structure import TeeStructure
from .tree import TreeStructure
from .treefreq import PER_BEAM, find_roots, null_space


@dataclass(frozen=True)
class GlobalModes:
    """The first n global modes.

    Attributes
    ----------
    structure : TreeStructure
    omega : ndarray (n,)
        Natural frequencies, rad/s.
    multiplicity : ndarray (n,)
        Multiplicity of each root (1 unless two modes share a frequency).
    beta : ndarray (n, B)
        Wavenumbers beta_ir.
    kinds : tuple of tuple of str, (n, B)
        Basis of each beam and mode (see :mod:`gmm.beamfunc`).
    coef : ndarray (n, B, 4)
        Coefficients of phi_ir in that basis, normalized to M_r = 1.
    sigma : ndarray (n,)
        Smallest singular value of the scaled H(omega_r): the null-space confirmation.
    sigma_next : ndarray (n,)
        The next singular value (a simple root has it well above ``sigma``).
    axial : ndarray (n, B)
        Rigid axial translation u_ir of each beam along its own axis, same normalization.
    """

    structure: TreeStructure
    omega: np.ndarray
    multiplicity: np.ndarray
    beta: np.ndarray
    kinds: tuple
    coef: np.ndarray
    sigma: np.ndarray
    sigma_next: np.ndarray
    axial: np.ndarray

    @property
    def n(self) -> int:
        return len(self.omega)

    def phi(self, beam: int, x, k: int = 0) -> np.ndarray:
        """k-th x-derivative of phi_{beam+1, r}(x) for every mode r.

        Parameters
        ----------
        beam : int
            Index of the beam in ``structure`` (0, 1, 2 for the T's beams 1, 2, 3).
        x : array_like (m,)
            Positions along that beam, m.
        k : int
            Derivative order 0..4.

        Returns
        -------
        ndarray (n, m)
        """
        x = np.asarray(x, dtype=float)
        L = self.structure.l[beam]
        out = np.empty((self.n,) + x.shape)
        kinds = np.array([kk[beam] for kk in self.kinds])
        for kind in np.unique(kinds):
            r = np.flatnonzero(kinds == kind)
            B = basis(self.beta[r, beam][:, None], x[None, ...], k, str(kind), L)   # (nr, m, 4)
            out[r] = np.einsum("rmj,rj->rm", B, self.coef[r, beam])
        return out

    def quadrature(self, beam: int, n: int = 24, panels: int = 4):
        return gauss_legendre(0.0, self.structure.l[beam], n, panels)

    def mass_matrix(self, n: int = 24, panels: int = 4) -> np.ndarray:
        """M_rs of (33) with the rigid axial motion of every beam and the point masses, by
        composite Gauss-Legendre quadrature."""
        s = self.structure
        M = np.zeros((self.n, self.n))
        for i in range(s.nb):
            x, w = self.quadrature(i, n, panels)
            P = self.phi(i, x)
            u = self.axial[:, i]
            M += s.rho[i] * ((P * w) @ P.T + s.l[i] * np.outer(u, u))
            if s.m_end[i] or s.J_end[i]:
                end = np.array([s.l[i]])
                v, slope = self.phi(i, end)[:, 0], self.phi(i, end, 1)[:, 0]
                M += s.m_end[i] * (np.outer(u, u) + np.outer(v, v)) + s.J_end[i] * np.outer(slope, slope)
        return M

    def stiffness_matrix(self, n: int = 24, panels: int = 4) -> np.ndarray:
        """K_rs of (34), by composite Gauss-Legendre quadrature."""
        s = self.structure
        K = np.zeros((self.n, self.n))
        for i in range(s.nb):
            x, w = self.quadrature(i, n, panels)
            P = self.phi(i, x, 2)
            K += s.EI[i] * (P * w) @ P.T
        return K

    def paper_coefficients(self) -> np.ndarray:
        """(B1 C1 D1 G1 B2 ... G_B) of (31)-(32) for every mode, shape (n, 4B)."""
        nb = self.structure.nb
        out = np.empty((self.n, 4 * nb))
        for r in range(self.n):
            for i in range(nb):
                out[r, 4 * i: 4 * i + 4] = to_paper(self.coef[r, i], self.beta[r, i], self.kinds[r][i],
                                                    self.structure.l[i])
        return out

    def sample(self, points: int = 41) -> list[tuple[np.ndarray, np.ndarray]]:
        """(x_i, phi_i(x_i) for every mode) on ``points`` equally spaced points per beam."""
        out = []
        for i in range(self.structure.nb):
            x = np.linspace(0.0, self.structure.l[i], points)
            out.append((x, self.phi(i, x)))
        return out


def compute_modes(structure: TreeStructure | TeeStructure, n_modes: int,
                  settings: GmmSettings | None = None, roots: list | None = None) -> GlobalModes:
    """Natural frequencies and mass-normalized global modes (sections 3 of the paper).

    Parameters
    ----------
    structure : TreeStructure (or the T's TeeStructure, converted)
    n_modes : int
    settings : GmmSettings, optional
        Scan density and quadrature; defaults of :class:`validate.case.GmmSettings`.
    roots : list of (omega, multiplicity), optional
        The natural frequencies, when another frequency equation found them (the paper's T).
    """
    settings = settings or GmmSettings()
    if isinstance(structure, TeeStructure):
        roots = roots or tee_roots(structure, n_modes, settings.scan_points_per_root)
        structure = TreeStructure.from_tee(structure)
    nb = structure.nb
    roots = roots or find_roots(structure, n_modes, settings.scan_points_per_root)
    omega = np.array([om for om, _ in roots])
    mult = np.array([m for _, m in roots])
    beta = structure.beta(omega)
    kinds, sig, sig_next = [], np.empty(len(omega)), np.empty(len(omega))
    coef, axial = np.empty((len(omega), nb, 4)), np.empty((len(omega), nb))
    r = 0
    while r < len(omega):
        m = int(mult[r])
        kk = tuple("krylov" if b * L < 1.0 else "exp" for b, L in zip(beta[r], structure.l))
        vecs, sv = null_space(structure, omega[r], m, kk)
        for j in range(m):
            kinds.append(kk)
            per_beam = vecs[:, j].reshape(nb, PER_BEAM)
            coef[r + j], axial[r + j] = per_beam[:, :4], per_beam[:, 4]
            sig[r + j], sig_next[r + j] = sv[m - 1], sv[m]
        r += m
    axial[:, [i for i in range(nb) if structure.parent[i] < 0]] = 0.0    # clamped: exactly no axial motion
    raw = GlobalModes(structure, omega, mult, beta, tuple(kinds), coef, sig, sig_next, axial)
    return _normalize(raw, settings)


def _normalize(modes: GlobalModes, settings: GmmSettings) -> GlobalModes:
    """Mass-orthonormalize (within groups of equal frequency) and fix the sign."""
    M = modes.mass_matrix(settings.quadrature_points, settings.panels)
    coef, axial = modes.coef.copy(), modes.axial.copy()
    r = 0
    while r < modes.n:
        m = int(modes.multiplicity[r])
        g = slice(r, r + m)
        L = np.linalg.cholesky(M[g, g])
        T = np.linalg.inv(L).T          # columns: M-orthonormal combinations
        coef[g] = np.einsum("ab,aij->bij", T, coef[g])
        axial[g] = T.T @ axial[g]
        r += m
    out = GlobalModes(modes.structure, modes.omega, modes.multiplicity, modes.beta, modes.kinds, coef,
                      modes.sigma, modes.sigma_next, axial)
    # sign: the largest displacement over all beams is positive
    samples = np.concatenate([v for _, v in out.sample(201)], axis=1)
    idx = np.argmax(np.abs(samples), axis=1)
    sign = np.sign(samples[np.arange(out.n), idx])
    return GlobalModes(out.structure, out.omega, out.multiplicity, out.beta, out.kinds,
                       coef * sign[:, None, None], out.sigma, out.sigma_next, axial * sign[:, None])


def modes_from_case(case: Case, n_modes: int | None = None) -> GlobalModes:
    """Global modes of a case's tree of beams (``n_modes`` defaults to ``[gmm] modes``)."""
    tree = TreeStructure.from_case(case)
    n = n_modes or case.gmm.modes
    # the paper's T: its roots from the paper's 12 x 12 H (Appendix A), which stays well
    # conditioned for beam-length ratios down to 1e-6 where the tree's 18 x 18 H does not
    roots = tee_roots(TeeStructure.from_case(case), n, case.gmm.scan_points_per_root) if tree.tee else None
    return compute_modes(tree, n, case.gmm, roots)


def modal_result(case: Case, n_modes: int | None = None, points: int = 41):
    """The GMM's natural frequencies and mode shapes as the shared
    :class:`validate.results.ModalResult`, beams named as in the case."""
    modes = modes_from_case(case, n_modes)
    shapes = tuple(BeamShape(name, x, v) for name, (x, v) in zip(modes.structure.names, modes.sample(points)))
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="gmm",
                      settings={"modes": modes.n, "scan_points_per_root": case.gmm.scan_points_per_root})
    info = {"sigma_min": modes.sigma.tolist(), "sigma_next": modes.sigma_next.tolist(),
            "multiplicity": modes.multiplicity.tolist()}
    return ModalResult(omega=modes.omega, shapes=shapes, provenance=prov, info=info)
