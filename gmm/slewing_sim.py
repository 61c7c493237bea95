"""Time integration of the slewing ROMs (a) and (b), ideal and nonideal, from a slewing case.

Both models are integrated with scipy's DOP853 piece by piece between the breakpoints of the
voltage (U is only continuous there, so each piece is smooth), to the case's ``rom_rtol``, and
sampled on the profile's output grid. The energy integrals (int U i, int R i^2,
int Ng^2 Cm theta'^2, int -M_root theta') are integrated as extra states, so the energy balance
of ROM (b) is limited by the integration tolerance only.

ideal: theta(t) is the motor alone (J theta'' + Ng^2 Cm theta' = Ng Kt i with the armature
equation), integrated with the beam but not loaded by it; nonideal: the hub equation carries
the beam (ROM b: the Lagrangian hub row; ROM a: the printed "+ G x1 + H x3").
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from validate.case import Case, SlewingRun
from validate.motor import Drive, VoltageProfile, drive_from_case
from validate.results import Provenance, SlewingResponse

from .slewing_paper import PaperRom
from .slewing_modes import CantileverModes
from .slewing_rom import HubBeamRom

_KERNELS: dict = {}


class RomSolveError(RuntimeError):
    """The integration of a slewing ROM failed (the step size collapsed)."""


def rom_b_from_case(case: Case, n: int) -> HubBeamRom:
    """ROM (b) tensors with n cantilever modes for the case's beam (cached per case and n)."""
    key = (case.hash(), n)
    if key not in _KERNELS:
        b = case.beams[0]
        _KERNELS[key] = HubBeamRom.build(n, b.length, b.rhoA, b.EI, case.hub.radius)
    return _KERNELS[key]


def rom_a_from_case(case: Case, gear_ratio: float) -> PaperRom:
    b = case.beams[0]
    return PaperRom.build(b.length, b.rhoA, b.EI, drive_from_case(case, gear_ratio), case.slewing.paper)


def deflection_scale(case: Case, drive: Drive) -> float:
    """Quasi-static tip deflection under the largest motor acceleration (m): the absolute
    tolerance of the modal states is set relative to it."""
    b, m = case.beams[0], case.motor
    alpha = drive.gear_ratio * m.torque_constant * case.voltage.u_max / (m.resistance * (drive.J + b.rhoA * b.length**3 / 3))
    return 11.0 * b.rhoA * alpha * b.length**5 / (120.0 * b.EI)


def _integrate(f, y0, run: SlewingRun, voltage: VoltageProfile, rtol: float, atol):
    """Integrate dy/dt = f(t, y) from 0 to run.t_end piecewise between voltage breakpoints,
    returning (t, Y) on the output grid."""
    n_out = int(round(run.t_end / run.output_step)) + 1
    t_out = np.linspace(0.0, run.t_end, n_out)
    cuts = np.unique(np.r_[0.0, [t for t in voltage.times if 0.0 < t < run.t_end], run.t_end])
    Y = np.empty((len(y0), n_out))
    y, nfev = np.asarray(y0, float), 0
    for a, b in zip(cuts[:-1], cuts[1:]):
        sel = (t_out >= a) & (t_out <= b)
        t_eval = np.unique(np.r_[t_out[sel], b])
        sol = solve_ivp(f, (a, b), y, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
        if not sol.success:
            raise RomSolveError(f"ROM integration failed on [{a:g}, {b:g}] s: {sol.message}; try a larger "
                                "[slewing] rom_rtol or a smaller output_step")
        keep = np.isin(sol.t, t_out[sel])
        Y[:, sel] = sol.y[:, keep]
        y, nfev = sol.y[:, -1], nfev + sol.nfev
    return t_out, Y, nfev


def simulate_rom_b(case: Case, gear_ratio: float, drive: str, run: SlewingRun,
                   n: int | None = None, variant: str = "full") -> SlewingResponse:
    """ROM (b) with n modes (default: the profile's ``rom_modes``), ideal or nonideal;
    ``variant`` drops nonlinear terms (:meth:`gmm.slewing_rom.HubBeamRom.reduced`)."""
    n = n or run.rom_modes
    rom = rom_b_from_case(case, n).reduced(variant)
    dr = drive_from_case(case, gear_ratio)
    U = VoltageProfile(case.voltage)
    mo, J, ideal = dr.motor, dr.J, drive == "ideal"
    # y = (theta, q, theta', q', i, e_in, e_R, e_fric, e_drive)
    iq, ithd, iqd, ii = slice(1, n + 1), n + 1, slice(n + 2, 2 * n + 2), 2 * n + 2

    def accel(y, t):
        thd, i = y[ithd], y[ii]
        return rom.evaluate(y[iq], y[iqd], thd, dr.torque(i, thd), J, ideal)

    def f(t, y):
        thd, qd, i = y[ithd], y[iqd], y[ii]
        u = float(U(t))
        thdd, qdd, mroot = accel(y, t)
        return np.r_[thd, qd, thdd, qdd, dr.current_rate(u, i, thd), u * i, mo.resistance * i * i,
                     dr.friction * thd * thd, -mroot * thd]

    y0 = np.zeros(2 * n + 7)
    qs = deflection_scale(case, dr)
    scale = np.r_[1e-3, np.full(n, qs), 1e-3, np.full(n, qs * rom.omega0[0]), 1e-3, np.full(4, 1e-9)]
    t0 = time.perf_counter()
    t, Y, nfev = _integrate(f, y0, run, U, case.slewing.rom_rtol, case.slewing.rom_rtol * scale)
    wall = time.perf_counter() - t0

    th, q, thd, qd, i = Y[0], Y[iq].T, Y[ithd], Y[iqd].T, Y[ii]
    derived = np.array([accel(Y[:, k], t[k]) for k in range(len(t))], dtype=object)
    thdd = np.array([d[0] for d in derived], float)
    mroot = np.array([d[2] for d in derived], float)
    e_beam = np.array([rom.kinetic(q[k], qd[k], thd[k], 0.0) for k in range(len(t))])
    e_strain = np.array([rom.strain(q[k]) for k in range(len(t))])
    ch = {"theta": th, "theta_dot": thd, "theta_ddot": thdd, "current": i, "voltage": U(t), "tip": q @ rom.tip,
          "root_moment": mroot, **{f"q{k + 1}": q[:, k] for k in range(n)},
          "e_input": Y[ii + 1], "e_resistive": Y[ii + 2], "e_friction": Y[ii + 3], "e_drive": Y[ii + 4],
          "e_magnetic": 0.5 * mo.inductance * i**2, "e_hub": 0.5 * J * thd**2, "e_beam_kinetic": e_beam,
          "e_strain": e_strain}
    slope = float(np.abs(q @ CantileverModes(n).phi(1.0, 1)[:, 0]).max()) / rom.L
    warnings = ()
    if slope > 0.5:
        warnings = (f"tip slope reaches {slope:.2f} rad: beyond the credible range of the cubic truncation",)
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="rom_b",
                      settings={"drive": drive, "gear_ratio": gear_ratio, "modes": n, "variant": variant,
                                "rtol": case.slewing.rom_rtol,
                                "t_end": run.t_end, "output_step": run.output_step})
    return SlewingResponse(model="rom_b", drive=drive, gear_ratio=float(gear_ratio), t=t, channels=ch,
                           provenance=prov, wall_time=wall, warnings=warnings,
                           info={"modes": n, "variant": variant, "nfev": int(nfev), "J": J, "max_tip_slope": float(slope),
                                 "omega0": rom.omega0.tolist()})


def simulate_rom_a(case: Case, gear_ratio: float, drive: str, run: SlewingRun) -> SlewingResponse:
    """ROM (a), the printed equations (1) (nonideal) or (2) (ideal), AS PRINTED (see
    :mod:`gmm.slewing_paper` for the reading of what the print leaves open)."""
    pr = rom_a_from_case(case, gear_ratio)
    dr = drive_from_case(case, gear_ratio)
    U = VoltageProfile(case.voltage)
    ideal, T, L = drive == "ideal", pr.T, pr.L

    def f(t, y):
        # dx/dt = (dx/dtau) / T; x7 = L_m i / K_b
        return pr.rhs(y, float(U(t)), ideal) / T

    qs = deflection_scale(case, dr) / L
    scale = np.r_[qs, qs, qs, qs, 1e-3, 1e-3 * T, 1e-3]
    t0 = time.perf_counter()
    t, Y, nfev = _integrate(f, np.zeros(7), run, U, case.slewing.rom_rtol, case.slewing.rom_rtol * scale)
    wall = time.perf_counter() - t0
    x1, x3, x6, x7 = Y[0], Y[2], Y[5], Y[6]
    hub = np.array([pr.rhs(Y[:, k], float(U(t[k])), ideal)[5] for k in range(len(t))])
    i = pr.current(x7)
    thd = x6 / T
    ch = {"theta": Y[4], "theta_dot": thd, "theta_ddot": hub / T**2, "current": i, "voltage": U(t),
          "tip": L * (pr.tip[0] * x1 + pr.tip[1] * x3), "root_moment": pr.root_moment(x1, x3),
          "q1": L * x1, "q2": L * x3, "e_magnetic": 0.5 * dr.motor.inductance * i**2, "e_hub": 0.5 * dr.J * thd**2}
    r = case.slewing.paper
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="rom_a",
                      settings={"drive": drive, "gear_ratio": gear_ratio, "rtol": case.slewing.rom_rtol,
                                "t_end": run.t_end, "output_step": run.output_step, "epsilon": r.epsilon,
                                "beta1_time_scale": r.beta1_time_scale, "f2": r.f2, "x8": r.x8,
                                "moment_modes": list(r.moment_modes), "voltage_gain": r.voltage_gain})
    return SlewingResponse(model="rom_a", drive=drive, gear_ratio=float(gear_ratio), t=t, channels=ch,
                           provenance=prov, wall_time=wall,
                           warnings=("ROM (a): the paper's printed coefficients, AS PRINTED (reading: "
                                     f"f2 by {r.f2}, x8 = {r.x8}, G/H from phi{r.moment_modes[0]}''(0), "
                                     f"phi{r.moment_modes[1]}''(0), U gain {r.voltage_gain})",),
                           info={"nfev": int(nfev), "T": T, "w": pr.w.tolist(), "g": {str(k): v for k, v in pr.g.items()},
                                 "G": pr.G, "H": pr.H, "gain": pr.gain})
