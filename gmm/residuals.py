"""ROM equations on the steady orbit of the linear model: how two reduced models differ.

:func:`residual_comparison` evaluates every model's equations on the same states of the steady
orbit of the linear model (the states any two consistent models must agree on to leading order);
a model that agrees with the reference through quadratic order differs by O(w0) relative, one
whose quadratic terms differ keeps a constant ratio as w0 -> 0 (``gmm/paper_form.md``, section 6).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linear import participation
from .modes import GlobalModes, modes_from_case
from .paperform import lagrange_difference, paper_coefficients
from .rom import PolyRom, linear_steady

# --------------------------------------------------------------------------- equations on the linear orbit


@dataclass(frozen=True)
class LinearOrbit:
    """Samples of the steady orbit of the linear modal model, ws = w0 cos(Omega t)."""

    t: np.ndarray          # (m,)
    q: np.ndarray          # (m, n)
    qd: np.ndarray
    qdd: np.ndarray
    ws_ddot: np.ndarray    # (m,)


def linear_orbit(rom: PolyRom, Omega: float, w0: float, samples: int = 64) -> LinearOrbit:
    """One period of the linear orbit of ``rom``'s linear part: (K - Omega^2 M0 + i Omega C) Q =
    w0 Omega^2 g, q = Re(Q exp(i Omega t))."""
    Q = linear_steady(rom.K, rom.M0, rom.C, rom.g, Omega, w0)
    t = np.arange(samples) * (2 * np.pi / Omega / samples)
    e = np.exp(1j * Omega * t)[:, None]
    return LinearOrbit(t=t, q=(Q * e).real, qd=(1j * Omega * Q * e).real, qdd=(-Omega**2 * Q * e).real,
                       ws_ddot=-w0 * Omega**2 * np.cos(Omega * t))


def residual(rom: PolyRom, q, qd, qdd, ws_ddot) -> np.ndarray:
    """M(q) q'' + (all other terms) of a ROM for states of shape (m, n): its equations' residual."""
    q, qd, qdd = (np.atleast_2d(a) for a in (q, qd, qdd))
    ws_ddot = np.broadcast_to(np.asarray(ws_ddot, float), (len(q),))
    return np.array([rom.mass(a) @ c + rom.forces(a, b, w) for a, b, c, w in zip(q, qd, qdd, ws_ddot)])


def residual_comparison(roms: dict[str, PolyRom], reference: str, Omega: float, w0_values,
                        modes: GlobalModes | None = None, samples: int = 64) -> dict:
    """Equations of several ROMs evaluated on the same linear-orbit states.

    For each w0: the nonlinear residual of the reference (its linear part vanishes on the orbit)
    and, per model, the relative difference max|r_model - r_ref| / max|r_ref|. A model that agrees
    with the reference through quadratic order has a relative difference falling like w0; one that
    differs in its quadratic terms keeps a constant ratio as w0 -> 0.

    With ``modes``, the CNDM entries are also compared with the exact difference predicted by
    :func:`gmm.paperform.lagrange_difference` (``"<name> - predicted"``), which must vanish to
    round-off.
    """
    ref = roms[reference]
    co = paper_coefficients(modes) if modes is not None else None
    out = {"w0": list(map(float, w0_values)), "Omega": Omega, "reference": reference, "relative": {}}
    for w0 in w0_values:
        orb = linear_orbit(ref, Omega, w0, samples)
        r_ref = residual(ref, orb.q, orb.qd, orb.qdd, orb.ws_ddot)
        scale = np.abs(r_ref).max()
        for name, rom in roms.items():
            if name == reference:
                continue
            diff = r_ref - residual(rom, orb.q, orb.qd, orb.qdd, orb.ws_ddot)
            out["relative"].setdefault(name, []).append(float(np.abs(diff).max() / scale))
            if co is not None and name.startswith("CNDM"):
                shift = rom.info.get("junction_shift", False)
                pred = lagrange_difference(co, modes, orb.q, orb.qd, orb.qdd, orb.ws_ddot, junction_shift=shift)
                out["relative"].setdefault(f"{name} - predicted", []).append(
                    float(np.abs(diff - pred).max() / scale))
    return out


def parseval_table(case, n_max: int = 8) -> dict:
    """|g|^2 / m23 for n = 1..n_max (paper_form.md, section 6): the share of the horizontal
    base-acceleration inertia of beams 2, 3 that n modes carry in their root shear. The CNDM+shift
    and LAGRANGE differ by eps_s (m23 - |g|^2) ws'' on the linear orbit."""
    modes = modes_from_case(case, n_max)
    g = participation(modes)
    return {"m23": float(modes.structure.m23), "share": (np.cumsum(g**2) / modes.structure.m23).tolist()}
