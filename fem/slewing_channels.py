"""What both FE formulations of the slewing beam share: the run's mesh and integrator settings
and the channels of a :class:`validate.results.SlewingResponse` from the nodal histories (the
exudyn Beam2D model of :mod:`fem.slewing`, the corotational hub-beam of
:mod:`fem.corotational.hub`)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.case import Case, SlewingRun

from .fields import hermite

#: exudyn's default Newton iteration limit, kept for the slewing runs
NEWTON_MAX_ITERATIONS = 25


@dataclass(frozen=True)
class FeSlewingSettings:
    """Mesh and integrator of one FE slewing run."""

    elements: int
    step: float
    spectral_radius: float = 0.9
    newton_tolerance: float = 1e-12

    def as_dict(self) -> dict:
        return {"elements": self.elements, "step": self.step, "spectral_radius": self.spectral_radius,
                "newton_tolerance": self.newton_tolerance}


def settings_from_case(case: Case, run: SlewingRun, elements: int | None = None,
                       step: float | None = None) -> FeSlewingSettings:
    return FeSlewingSettings(elements=elements or run.fem_elements, step=step or run.fem_step,
                             spectral_radius=case.slewing.fem_spectral_radius,
                             newton_tolerance=case.slewing.fem_newton_tolerance)


def hermite_on(nodes_s, v, dv, s):
    """Cubic Hermite interpolation of (v, v') given at equally spaced ascending nodes, evaluated
    at s (the ANCF element's shape functions, :func:`fem.fields.hermite`)."""
    h = nodes_s[1] - nodes_s[0]
    k = np.clip(np.searchsorted(nodes_s, s, side="right") - 1, 0, len(nodes_s) - 2)
    S = hermite((s - nodes_s[k]) / h, h)                    # (m, 4): v_a, v'_a, v_b, v'_b
    return S[:, 0] * v[..., k] + S[:, 1] * dv[..., k] + S[:, 2] * v[..., k + 1] + S[:, 3] * dv[..., k + 1]


def slewing_channels(t, theta, thd, thdd, current, mroot, nodal, s_nodes, e_kin, e_pot, dr, U, shapes,
                     n_modes: int, L: float) -> tuple[dict, float]:
    """The channels of a :class:`validate.results.SlewingResponse` from an FE run on the step
    grid t (both FE formulations: Beam2D here, corotational in :mod:`fem.corotational.hub`).

    ``nodal`` (m, nodes, 3) are the nodal displacements (x, y, rotation) from the reference
    line along +x at ``s_nodes``; the tip deflection in the hub frame is v(L) = -sin(theta) X +
    cos(theta) Y, and the deflection (cubic Hermite in v with v' = sin(phi - theta), 8-point
    Gauss per element) is projected on ``shapes(n_modes, s / L)``. Electrical and friction
    energies are trapezoidal integrals on t, e_drive = int -M_root theta' dt the work of the hub
    on the beam. Returns (channels, the largest |v'|).
    """
    mo, J = dr.motor, dr.J
    nel = len(s_nodes) - 1
    Le = s_nodes[1] - s_nodes[0]
    X = s_nodes[None, :] + nodal[:, :, 0]
    Y = nodal[:, :, 1]
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    v = -s * X + c * Y
    dv = np.sin(nodal[:, :, 2] - theta[:, None])
    xg, wg = np.polynomial.legendre.leggauss(8)
    sq = ((s_nodes[:-1, None] + 0.5 * Le * (xg[None, :] + 1)).ravel())
    wq = np.tile(0.5 * Le * wg, nel)
    vq = hermite_on(s_nodes, v, dv, sq)                                         # (m, nq)
    phi = shapes(n_modes, sq / L)
    q = (vq * wq) @ phi.T / L                                                 # (m, n)

    def cumtrapz(y):
        return np.r_[0.0, np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))]

    u = U(t)
    ch = {"theta": theta, "theta_dot": thd, "theta_ddot": thdd, "current": current, "voltage": u,
          "tip": v[:, -1], "root_moment": mroot, **{f"q{k + 1}": q[:, k] for k in range(n_modes)},
          "e_input": cumtrapz(u * current), "e_resistive": cumtrapz(mo.resistance * current**2),
          "e_friction": cumtrapz(dr.friction * thd**2), "e_magnetic": 0.5 * mo.inductance * current**2,
          "e_hub": 0.5 * J * thd**2, "e_beam_kinetic": e_kin, "e_strain": e_pot,
          "e_drive": cumtrapz(-mroot * thd)}
    return ch, float(np.abs(dv).max())
