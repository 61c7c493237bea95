"""The fifth-order Lagrangian ROM (gmm.lagrange, order=5): its energies against an independent
evaluation of the exact inextensible kinematics (errors scaling as the truncation predicts),
the linear and cubic parts unchanged, energy conservation, the compiled kernel and the harmonic
balance against the reference evaluations, HB against shooting, and the [rom] order key."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gmm.lagrange import energy, kinetic_energy, lagrange_rom, potential_energy
from gmm.quadrature import cumulative_matrix, gauss_legendre


@pytest.fixture(scope="module")
def modes4(tbeam_case):
    from gmm.modes import modes_from_case

    return modes_from_case(tbeam_case, 4)


@pytest.fixture(scope="module")
def roms(modes4, tbeam_case):
    return lagrange_rom(modes4, tbeam_case, order=3), lagrange_rom(modes4, tbeam_case, order=5)


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


# --------------------------------------------------------------------------- exact kinematics


def _exact(modes, c, q, qd, points=24, panels=4):
    """T, V and the dissipation D of the exact inextensible kinematics, by quadrature,
    independent of the tensor code: each beam's field in its own frame is
    U = a_i . q + U0_i - int_0^x (1 - sqrt(1 - v'^2)), V = phi_i . q + V0_i, with (U0, V0) the
    nonlinear part of the parent's end displacement turned by the junction angle; v'' / sqrt(1 -
    v'^2) the curvature; rates by the complex step along qd (exact to round-off). The quadrature
    is the ROM's (24 points x 4 panels), so that its own error (~1e-10 of T) cancels."""
    s = modes.structure
    h = 1e-30
    z = q + 1j * h * qd
    U0, V0 = [0j] * s.nb, [0j] * s.nb
    Ue, Ve = [None] * s.nb, [None] * s.nb
    T = V = D = 0.0
    for i in range(s.nb):
        L = s.l[i]
        x, w = gauss_legendre(0.0, L, points, panels)
        Cm = cumulative_matrix(0.0, L, points, panels)
        phi, d1, d2 = (modes.phi(i, x, k).T for k in (0, 1, 2))
        p = s.parent[i]
        if p >= 0:
            ca, sa = s.junction(i)
            U0[i], V0[i] = ca * Ue[p] + sa * Ve[p], -sa * Ue[p] + ca * Ve[p]
        sl = d1 @ z
        F = Cm @ (1.0 - np.sqrt(1.0 - sl**2))
        U = modes.axial[:, i] @ z + U0[i] - F
        Vt = phi @ z + V0[i]
        # the nonlinear part of the end displacement, for the children
        xe, we = gauss_legendre(0.0, L, points, panels)
        Ue[i] = U0[i] - (we @ (1.0 - np.sqrt(1.0 - sl**2)))
        Ve[i] = V0[i]
        Ud, Vd = U.imag / h, Vt.imag / h
        T += 0.5 * s.rho[i] * (w @ (Ud**2 + Vd**2))
        D += 0.5 * c * (w @ Vd**2)
        slr, cur = (d1 @ q), (d2 @ q)
        V += 0.5 * s.EI[i] * (w @ (cur**2 / (1.0 - slr**2)))
    return T, V, D


def _fit(amps, err):
    return np.polyfit(np.log(amps), np.log(err), 1)[0]


def test_energies_converge_to_the_exact_kinematics_at_their_truncation_order(roms, modes4, tbeam_case):
    """Along q = A q_hat (a mode-1 dominated shape, slopes 0.04 .. 0.18 rad) the relative errors
    against the exact inextensible kinematics scale as the truncation predicts:

    * potential energy (even in q): A^4 at order 3 (first dropped term 1/2 EI v'^4 v''^2),
      A^6 at order 5 (1/2 EI v'^6 v''^2);
    * dissipation of (13): A^1 at order 3 (its mu drops the junction-shift rate, whose cross term
      with the linear transverse velocity is linear in q), A^5 at order 5 (the shift's
      v'^6 / 16 rate against the linear velocity);
    * kinetic energy: order 5 gains at least two powers of A over order 3 (its errors mix odd
      terms, the junction-shift rates, and even ones, which beams 2 and 3 partly cancel).

    Fitted exponents within 0.2 of the prediction (the next terms shift the fit by ~A^2)."""
    r3, r5 = roms
    c = tbeam_case.damping.c
    qh = np.array([1.0, -0.12, 0.05, -0.01])
    qdh = np.array([1.0, 0.3, -0.2, 0.1]) * 30.0
    qh = qh / r3.max_slope(qh)                    # unit largest slope
    amps = np.array([0.04, 0.06, 0.09, 0.13, 0.18])
    errs = {3: [], 5: []}
    for A in amps:
        q = A * qh
        Te, Ve, De = _exact(modes4, c, q, qdh)
        for rom, key in ((r3, 3), (r5, 5)):
            T = kinetic_energy(rom, q, qdh)[0]
            V = potential_energy(rom, q)[0]
            D = 0.5 * qdh @ rom.damping(q) @ qdh
            errs[key].append([abs(T - Te) / Te, abs(V - Ve) / Ve, abs(D - De) / De])
    e3, e5 = np.array(errs[3]), np.array(errs[5])
    assert np.all(e5 < e3)
    assert abs(_fit(amps, e3[:, 1]) - 4.0) < 0.2
    assert abs(_fit(amps, e5[:, 1]) - 6.0) < 0.2
    assert abs(_fit(amps, e3[:, 2]) - 1.0) < 0.2
    assert abs(_fit(amps, e5[:, 2]) - 5.0) < 0.2
    assert _fit(amps, e5[:, 0] / e3[:, 0]) > 2.0
    assert e5[-1, 0] < 1e-5                       # 0.18 rad: T within 1e-5 of the exact kinematics


def test_linear_and_cubic_parts_unchanged(roms, modes4, tbeam_case):
    """Order 5 only adds terms: every tensor of the cubic model is the same to the bit, so the
    linear limit (M0, C, K, g) is that of the cubic model and of LINEAR; at w0 = 1e-7 m near the
    first resonance the order-5 response is the linear one to ~1e-8 (the nonlinear share scales
    as the squared amplitude)."""
    from gmm import hb
    from gmm.linear import linear_rom

    r3, r5 = roms
    for k in ("M0", "C", "K", "g", "A", "M1", "M2", "Q2", "Q3", "D2", "H3", "tip_lin", "tip_quad"):
        assert np.array_equal(getattr(r3, k), getattr(r5, k)), k
    lin = linear_rom(modes4, tbeam_case.damping.c)
    assert _rel(r5.K, lin.K) < 1e-12 and _rel(r5.C, lin.C) < 1e-12
    om = 0.99 * modes4.omega[0]
    a5 = hb.tip_amplitude(r5, hb.solve(r5, om, 1e-7, with_stability=False).c)[0]
    al = hb.tip_amplitude(lin, hb.solve(lin, om, 1e-7, with_stability=False).c)[0]
    assert abs(a5 - al) / al < 1e-6


def _conservation(modes, periods, steps, broken_periods):
    from gmm.dynamics import integrate

    rom = lagrange_rom(modes, c=0.0, order=5)
    assert not np.any(rom.C) and not np.any(rom.C2)

    def run(r, p):
        y0 = np.concatenate([[0.03, -0.004, 0.002, -0.0003], np.zeros(4)])
        _, Y, _, _ = integrate(r, float(r.omega[0]), 0.0, y0, 0.0, p, steps)
        return Y, energy(r, Y[:, :4], Y[:, 4:])

    Y, E = run(rom, periods)
    assert rom.max_slope(Y[:, :4]) > 0.4
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-6
    _, Eb = run(replace(rom, H5=np.zeros_like(rom.H5)), broken_periods)
    assert np.abs(Eb - Eb[0]).max() / Eb[0] > 100 * drift


@pytest.mark.slow
def test_energy_conserved_undamped_unforced_order5(modes4):
    """No damping, no forcing, a large start (slopes > 0.4 rad): 1/2 q'.M(q).q' + V(q) with the
    quartic mass and sextic potential constant to 1e-6 over 100 periods of mode 1 (RK4, 4096
    steps per period: ~150 s); dropping the quintic velocity terms H5 (a Lagrange-equation
    error) breaks it by orders of magnitude."""
    _conservation(modes4, 100, 4096, 10)


def test_energy_conserved_undamped_unforced_order5_short(modes4):
    """The same over 5 periods at 2048 steps per period (RK4's energy error, ~h^4, still far
    below 1e-6), for the default run."""
    _conservation(modes4, 5, 2048, 2)


def test_compiled_kernel_and_hb_match_the_reference(roms):
    """The numba right-hand side of order 5 against PolyRom.acceleration (einsums), its Jacobian
    against central differences; the AFT residual (8H + 2 samples) against the exact harmonic
    convolution (products to 5H), and the analytic HB Jacobian against differences."""
    from gmm import hb
    from gmm.dynamics import compiled
    from gmm.odekernel import rhs

    _, r5 = roms
    rng = np.random.default_rng(3)
    y = np.concatenate([rng.normal(size=4) * [0.03, 0.005, 0.002, 0.0005], rng.normal(size=4)])
    dy, J = rhs(compiled(r5), y, 2.5, True)
    assert _rel(dy[4:], r5.acceleration(y[:4], y[4:], 2.5)) < 1e-12
    e = 1e-6
    Jfd = np.column_stack([(rhs(compiled(r5), y + e * u, 2.5)[0][4:] - rhs(compiled(r5), y - e * u, 2.5)[0][4:])
                           / (2 * e) for u in np.eye(8)])
    assert _rel(J, Jfd) < 1e-7
    H = 4
    c = rng.normal(size=(2 * H + 1, 4)) * 0.02 / np.array([1, 3, 10, 30]) / (1 + np.arange(2 * H + 1))[:, None]
    ev = hb.system(r5, H).evaluate(c, 32.0, 0.0008)
    assert _rel(ev.R, hb.residual_convolution(r5, c, 32.0, 0.0008)) < 1e-12
    e = 1e-7
    cols = []
    for u in np.eye(c.size):
        du = e * u.reshape(c.shape)
        cols.append((hb.system(r5, H).evaluate(c + du, 32.0, 0.0008, jacobian=False).R
                     - hb.system(r5, H).evaluate(c - du, 32.0, 0.0008, jacobian=False).R).ravel() / (2 * e))
    assert _rel(ev.J, np.column_stack(cols)) < 1e-8


def test_hb_and_shooting_agree_at_order5(roms):
    """Below the peak (Omega = 32.0 rad/s, w0 = 0.8 mm) the order-5 orbit by harmonic balance
    and by shooting: the same amplitude to 1e-5 (the shooting's extrema of 256 samples per
    period: ~3e-6 here; tests/test_hb.py uses the same 1e-5 at order 3) and the same largest
    Floquet multiplier to 1e-5."""
    from gmm import hb
    from gmm.dynamics import rom_response

    _, r5 = roms
    p = hb.solve(r5, 32.0, 0.0008)
    sh = rom_response(r5, 32.0, 0.0008)
    assert p.converged and p.stable and sh.info["stable"]
    assert abs(hb.tip_amplitude(r5, p.c)[0] - sh.amplitude) / sh.amplitude < 1e-5
    assert abs(p.max_multiplier - sh.info["max_floquet_modulus"]) < 1e-5


def test_rom_order_key(tmp_path):
    """[rom] order reaches the model (and its hash); a value other than 3, 5 or "exact" is a
    one-line error naming the key; --order is --set rom.order=N."""
    import subprocess
    import sys

    from gmm.models import build_rom
    from validate.case import CaseError, load_case

    from .conftest import ROOT, TBEAM

    c5 = load_case(TBEAM, ["rom.order=5"])
    assert c5.rom.order == 5 and load_case(TBEAM).rom.order == 3
    assert build_rom(c5, "LAGRANGE", 2).order == 5 and build_rom(c5, "CNDM", 2).order == 3
    for bad in ("rom.order=4", "rom.order=seven", "rom.order=true"):
        with pytest.raises(CaseError, match=r"rom\.order.*3, 5 or \"exact\""):
            load_case(TBEAM, [bad])
    from gmm.kinematic import KinematicRom

    ce = load_case(TBEAM, ["rom.order=exact"])
    assert ce.rom.order == "exact" and ce.hash() not in (c5.hash(), load_case(TBEAM).hash())
    assert isinstance(build_rom(ce, "LAGRANGE", 2), KinematicRom) and build_rom(ce, "CNDM", 2).order == 3
    out = subprocess.run([sys.executable, "-m", "validate.cli", "rom-response", str(TBEAM), "--model", "LAGRANGE",
                          "--modes", "2", "--order", "5", "--omega", "30", "--w0", "0.0002"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "(order 5)" in out.stdout


# --------------------------------------------------------------------------- the exact-kinematics model


def test_kinematic_model_truncated_at_order3_is_the_cubic_rom(modes4, tbeam_case):
    """gmm.kinematic evaluates the residual from the displacement fields at the quadrature
    points (no tensors); with the foreshortening and curvature truncated as the cubic model's
    (and no damping: the cubic model's is the linear mu) it is the cubic Lagrangian ROM: the
    residual, its complex-step tangents against the analytic ones of gmm.hb, the mass matrix and
    the response point agree to round-off."""
    from gmm import hb
    from gmm.kinematic import kinematic_rom

    p = lagrange_rom(modes4, tbeam_case, order=3, c=0.0)
    k = kinematic_rom(modes4, tbeam_case, kinematics=3, c=0.0)
    rng = np.random.default_rng(5)
    q = rng.normal(size=(6, 4)) * [0.02, 0.004, 0.001, 0.0003]
    qd, qdd, wsdd = rng.normal(size=(6, 4)), 30 * rng.normal(size=(6, 4)), rng.normal(size=6)
    rp, Kp, Cp, Mp = hb.time_terms(hb.tensors(p), q, qd, qdd, wsdd)
    rk, Kk, Ck, Mk = k.time_terms(q, qd, qdd, wsdd)
    for a, b in ((rk, rp), (Kk, Kp), (Ck, Cp), (Mk, Mp)):
        assert _rel(a, b) < 1e-12
    assert _rel(k.tip(q), p.tip(q)) < 1e-12


def test_response_errors_scale_with_the_truncation_order(tbeam_case):
    """Along a force-response curve off resonance (Omega = 28 rad/s, 2 modes, undamped: the
    cubic model's damping would add an error linear in the amplitude), the steady amplitudes of
    the order-3 and order-5 models against the exact-kinematics model by harmonic balance: the
    relative error is the first dropped force term over the linear one, so it scales as
    slope^4 at order 3 and slope^6 at order 5. Fitted exponents within 0.3 (slopes 0.04 to
    0.14 rad: the next terms shift them by ~slope^2). 12 Gauss points x 2 panels per beam for
    all three models (the comparison needs the same rule, not a fine one)."""
    from gmm import hb
    from gmm.kinematic import kinematic_rom
    from gmm.modes import modes_from_case

    m = modes_from_case(tbeam_case, 2)
    quad = dict(points=12, panels=2)      # the same rule for all three (2 smooth modes: ample)
    roms = {3: lagrange_rom(m, order=3, c=0.0, **quad), 5: lagrange_rom(m, order=5, c=0.0, **quad),
            "exact": kinematic_rom(m, c=0.0, **quad)}
    st = hb.HbSettings(harmonics=5)
    slopes, errs = [], {3: [], 5: []}
    for w0 in (0.011, 0.022, 0.044):
        amp = {}
        for key, r in roms.items():
            p = hb.solve(r, 28.0, w0, settings=st, with_stability=False)
            assert p.converged
            amp[key] = hb.tip_amplitude(r, p.c)[0]
        slopes.append(roms["exact"].max_slope(hb._fine_basis(5, 128) @ p.c))
        for o in (3, 5):
            errs[o].append(abs(amp[o] / amp["exact"] - 1))
    assert 0.03 < slopes[0] and slopes[-1] < 0.2
    assert abs(_fit(slopes, errs[3]) - 4.0) < 0.3
    assert abs(_fit(slopes, errs[5]) - 6.0) < 0.3


@pytest.mark.slow
def test_peak_against_settled_fe():
    """At the T-beam's response peak, Omega = 32.05 rad/s, w0 = 0.8 mm,
    the corotational FE started on the order-5 orbit and run until settled (remaining <= 0.01 %),
    against the 8-mode ROMs by harmonic balance: the exact-kinematics model within 0.3 %; the
    cubic model is ~4 % high (what the issue reported), order 5 lands at the 0.3 % boundary."""
    from gmm import hb
    from gmm.kinematic import kinematic_rom
    from gmm.modes import modes_from_case
    from validate.case import load_case
    from validate.runs import fe_from_orbit, rom_start

    from .conftest import TBEAM

    case = load_case(TBEAM, ["rom.order=5", "fem.element=corotational", "fem.steady_tol=1e-4"])
    init, _ = rom_start(case, "LAGRANGE", 32.05, 0.0008)
    fe = fe_from_orbit(case, 32.05, 0.0008, init, 400.0)
    assert fe.ended == "converged"
    m = modes_from_case(case, 8)
    p5 = lagrange_rom(m, case, order=5)
    c = None
    for om in (31.9, 32.0, 32.03, 32.05):                # along the branch up to the peak
        c = hb.solve(p5, om, 0.0008, c0=c, with_stability=False).c
    k = kinematic_rom(m, case)
    pk = hb.solve(k, 32.05, 0.0008, c0=c, with_stability=False)
    assert pk.converged
    exact = hb.tip_amplitude(k, pk.c)[0]
    assert abs(exact / fe.amplitude - 1) < 0.003
    three = lagrange_rom(m, case, order=3)
    c3 = None
    for om in (31.9, 32.0, 32.03, 32.05):
        c3 = hb.solve(three, om, 0.0008, c0=c3, with_stability=False).c
    assert hb.tip_amplitude(three, c3)[0] / fe.amplitude - 1 > 0.03


def test_kinematic_time_integration_truncated_at_order3_is_the_cubic_rom(modes4, tbeam_case):
    """The numpy RK4 of the non-polynomial model (gmm.kinematic.integrate_rk4, which
    gmm.dynamics.integrate dispatches to) against the compiled kernel of the cubic ROM: with the
    kinematics truncated at order 3 and no damping the two are one model, so one period's end state
    and its monodromy (the complex step through the integration) agree to round-off."""
    from gmm import dynamics
    from gmm.kinematic import kinematic_rom

    quad = dict(points=12, panels=2)
    p = lagrange_rom(modes4, tbeam_case, order=3, c=0.0, **quad)
    k = kinematic_rom(modes4, tbeam_case, kinematics=3, c=0.0, **quad)
    y0 = np.r_[0.012, -0.0003, 0.0001, 0.0, 0.05, 0.02, -0.01, 0.0]
    runs = [dynamics.integrate(r, 32.0, 0.0008, y0, 0.1, 1, 256, variational=True) for r in (p, k)]
    (tp, Yp, yp, Pp), (tk, Yk, yk, Pk) = runs
    np.testing.assert_array_equal(tp, tk)
    assert _rel(Yk, Yp) < 1e-10 and _rel(yk, yp) < 1e-10
    assert _rel(Pk, Pp) < 1e-8


def test_exact_model_by_shooting_and_by_harmonic_balance_agree_at_the_peak(modes4, tbeam_case):
    """The exact-kinematics model at the T-beam's peak (32.05 rad/s, 0.8 mm, slope ~0.41 rad): its
    HB orbit (started from the order-5 curve) with Hill-free Floquet stability from the HB
    tangents, and its orbit by shooting (numpy RK4, monodromy by the complex step) from that orbit's
    start: the amplitudes within 2e-5 (the RK4 sampling of 256 steps per period), the largest
    Floquet multipliers within 1e-6, both stable."""
    from gmm import dynamics, hb
    from gmm import hb_continuation as hc
    from gmm.kinematic import kinematic_rom
    from validate.signals import extrema

    quad = dict(points=12, panels=2)
    p5 = lagrange_rom(modes4, tbeam_case, order=5, **quad)
    curve = hc.trace(p5, "omega", 0.0008, 31.9, 32.1, grid=np.linspace(31.9, 32.1, 9))
    c5 = hc.solutions_at(p5, curve, 32.05)[0].point.c
    k = kinematic_rom(modes4, tbeam_case, **quad)
    h = hb.solve(k, 32.05, 0.0008, c0=c5, settings=hb.HbSettings(harmonics=(len(c5) - 1) // 2))
    assert h.converged and h.stable
    o = dynamics.shoot(k, 32.05, 0.0008, h.x0)
    assert o.converged and o.stable
    lo, hi = extrema(k.tip(o.q), periodic=True)
    a_hb, a_sh = hb.tip_amplitude(k, h.c)[0], 0.5 * (hi - lo)
    assert 0.35 < hb.max_slope(k, h.c) < 0.45
    assert abs(a_sh / a_hb - 1) < 2e-5
    assert abs(np.abs(o.multipliers).max() - np.abs(h.multipliers).max()) < 1e-6
