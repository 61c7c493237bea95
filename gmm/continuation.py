"""Pseudo-arclength continuation of periodic orbits through folds (the whole response curve,
stable and unstable branches).

Unknowns z = (x, lam): the orbit's state x = (q, q') at t = 0 and the parameter lam (Omega or
w0). Equations: the shooting residual P(x; lam) - x = 0 and the arclength condition
tau . (z - z_pred) = 0 in a scaled metric. The Jacobian [Phi - I, dP/dlam] uses the monodromy
matrix Phi of the variational equations; dP/dlam is a central difference (two integrations
without variational equations). Folds are where the lam-component of the tangent changes sign;
stability comes from the Floquet multipliers at every point.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from validate.signals import extrema

from .dynamics import RomSettings, integrate, shoot, steps_per_period
from .rom import PolyRom


@dataclass
class Branch:
    """Points of a traced response curve, in the order traced."""

    parameter: str
    fixed: float
    lam: list = field(default_factory=list)
    x: list = field(default_factory=list)
    stable: list = field(default_factory=list)
    max_multiplier: list = field(default_factory=list)
    tangent_lam: list = field(default_factory=list)
    folds: list = field(default_factory=list)      # lam at the turning points (interpolated)
    ended: str = ""

    def amplitudes(self, rom: PolyRom) -> tuple[np.ndarray, np.ndarray]:
        """(amplitude, mean) of the response point along the branch."""
        amp, mean = [], []
        settings = RomSettings()
        for lam, x in zip(self.lam, self.x):
            om, w0 = (lam, self.fixed) if self.parameter == "omega" else (self.fixed, lam)
            _, Y, _, _ = integrate(rom, om, w0, x, 0.0, 1, steps_per_period(rom, om, settings))
            lo, hi = extrema(rom.tip(Y[:-1, :rom.n]), periodic=True)
            amp.append(0.5 * (hi - lo))
            mean.append(0.5 * (hi + lo))
        return np.array(amp), np.array(mean)


def _om_w0(parameter, lam, fixed):
    return (lam, fixed) if parameter == "omega" else (fixed, lam)


def _residual(rom, parameter, fixed, x, lam, settings, variational=True):
    om, w0 = _om_w0(parameter, lam, fixed)
    steps = steps_per_period(rom, om, settings)
    _, _, y, Phi = integrate(rom, om, w0, x, 0.0, 1, steps, store=False, variational=variational)
    return y - x, Phi


def _dP_dlam(rom, parameter, fixed, x, lam, settings):
    d = 1e-6 * max(abs(lam), 1e-12)
    rp, _ = _residual(rom, parameter, fixed, x, lam + d, settings, False)
    rm, _ = _residual(rom, parameter, fixed, x, lam - d, settings, False)
    return (rp - rm) / (2 * d)


def trace(rom: PolyRom, parameter: str, fixed: float, lam0: float, x0, *, lam_min: float, lam_max: float,
          direction: int = 1, ds: float = 0.02, ds_min: float = 1e-5, ds_max: float = 0.2,
          max_points: int = 2000, settings: RomSettings | None = None, x_scale: float | None = None,
          lam_scale: float | None = None, stop_at: float | None = None, stop_on_fold: bool = False,
          stop_on_unstable: bool = False) -> Branch:
    """Trace the response curve from the orbit near x0 at lam0 until lam leaves
    [lam_min, lam_max] (or passes ``stop_at`` in the starting direction, or ``max_points``;
    or at the first fold / the first unstable point if asked: ``ended`` says which).

    The metric scales x by ``x_scale`` (default the scaled norm of the first orbit) and lam by
    ``lam_scale`` (default lam_max - lam_min); ``ds`` is in that metric.
    """
    settings = settings or RomSettings()
    om0, w00 = _om_w0(parameter, lam0, fixed)
    orbit = shoot(rom, om0, w00, x0, settings)
    br = Branch(parameter, fixed)
    if not orbit.converged:
        br.ended = "no orbit at the start"
        return br
    n2 = 2 * rom.n
    wq = np.ones(n2)
    wq[rom.n:] = 1.0 / om0
    xs = x_scale or float(np.linalg.norm(orbit.x * wq))
    ls = lam_scale or (lam_max - lam_min)
    W = np.concatenate([wq / xs, [1.0 / ls]])            # metric weights of z
    z = np.concatenate([orbit.x, [lam0]])
    R, Phi = _residual(rom, parameter, fixed, orbit.x, lam0, settings)
    Pl = _dP_dlam(rom, parameter, fixed, orbit.x, lam0, settings)
    dxdl = np.linalg.solve(Phi - np.eye(n2), -Pl)
    tau = np.concatenate([dxdl, [1.0]]) * direction
    tau /= np.linalg.norm(tau * W)

    def record(z, Phi, tau):
        mult = np.linalg.eigvals(Phi)
        br.lam.append(float(z[-1]))
        br.x.append(z[:-1].copy())
        m = float(np.max(np.abs(mult)))
        br.max_multiplier.append(m)
        br.stable.append(m < 1.0 + 1e-9)
        br.tangent_lam.append(float(tau[-1]))

    record(z, Phi, tau)
    for _ in range(max_points):
        ok = False
        while ds >= ds_min:
            zp = z + ds * tau / 1.0
            zc = zp.copy()
            for it in range(8):
                R, Phi = _residual(rom, parameter, fixed, zc[:-1], zc[-1], settings)
                Pl = _dP_dlam(rom, parameter, fixed, zc[:-1], zc[-1], settings)
                G = np.concatenate([R, [np.dot(tau * W * W, zc - zp)]])
                J = np.zeros((n2 + 1, n2 + 1))
                J[:n2, :n2] = Phi - np.eye(n2)
                J[:n2, n2] = Pl
                J[n2] = tau * W * W
                dz = np.linalg.solve(J, -G)
                zc = zc + dz
                if np.linalg.norm(dz * W) < 1e-10 and np.linalg.norm(R * wq) < 1e-9 * xs:
                    ok = True
                    break
            if ok:
                break
            ds *= 0.5
        if not ok:
            br.ended = "step too small"
            return br
        R, Phi = _residual(rom, parameter, fixed, zc[:-1], zc[-1], settings)
        J[:n2, :n2] = Phi - np.eye(n2)
        J[:n2, n2] = _dP_dlam(rom, parameter, fixed, zc[:-1], zc[-1], settings)
        J[n2] = tau * W * W
        tnew = np.linalg.solve(J, np.concatenate([np.zeros(n2), [1.0]]))
        tnew /= np.linalg.norm(tnew * W)
        if tnew[-1] * tau[-1] < 0:                                     # turning point between z and zc
            f = tau[-1] / (tau[-1] - tnew[-1])
            br.folds.append(float(z[-1] + f * (zc[-1] - z[-1])))
        z, tau = zc, tnew
        record(z, Phi, tau)
        if stop_on_fold and br.folds:
            br.ended = "fold"
            return br
        if stop_on_unstable and not br.stable[-1]:
            br.ended = "unstable"
            return br
        ds = min(ds * (1.5 if it <= 2 else 1.0 if it <= 4 else 0.5), ds_max)
        lam = z[-1]
        if lam < lam_min or lam > lam_max:
            br.ended = "left the range"
            return br
        if stop_at is not None and (lam - stop_at) * direction > 0:
            br.ended = "passed stop_at"
            return br
    br.ended = "max_points"
    return br
