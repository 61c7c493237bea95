"""Harmonic balance (gmm.hb, gmm.hb_continuation): exactness of the AFT and of the Jacobian, the
Duffing oscillator's exact backbone and fold formula, period doubling of a parametrically excited
oscillator, Hill's method against the monodromy along the HB orbit and against shooting, and HB
against shooting on the T-beam ROMs."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gmm import hb
from gmm import hb_continuation as hc
from gmm.rom import PolyRom

from .test_rom_sweep import G, GAMMA, W, ZETA, duffing, force_folds, frequency_folds


# --------------------------------------------------------------------------- the balance itself


def _random_coefficients(rom, H, scale, seed=0):
    rng = np.random.default_rng(seed)
    return scale * rng.normal(size=(2 * H + 1, rom.n)) / (1 + np.arange(2 * H + 1))[:, None]


@pytest.mark.parametrize("model", ["LAGRANGE", "CNDM"])
def test_aft_is_the_exact_harmonic_convolution(tbeam_case, model):
    """With 4H + 2 samples the cubic terms (M2:qq q'', Q3:qqq, H3:q'q'q) do not alias: the AFT
    residual equals the exact convolution of the spectra to round-off, for every tensor of the
    ROM (LAGRANGE has the configuration-dependent mass M1, M2)."""
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, model, 4)
    for H in (3, 7):
        c = _random_coefficients(rom, H, 0.02)
        R = hb.system(rom, H).evaluate(c, 32.1, 0.0008, jacobian=False).R
        Rc = hb.residual_convolution(rom, c, 32.1, 0.0008)
        assert np.max(np.abs(R - Rc)) < 1e-12 * np.max(np.abs(Rc))
        assert np.max(np.abs(R - hb.residual_fft(rom, c, 32.1, 0.0008))) < 1e-12 * np.max(np.abs(Rc))
    # with too few samples the cubic terms alias and the two differ: the comparison can fail
    E, E1, E2, P, _ = hb.basis(7, 2 * 7 + 2)
    c = _random_coefficients(rom, 7, 0.02)
    q, qd, qdd = E @ c, 32.1 * (E1 @ c), 32.1**2 * (E2 @ c)
    r, *_ = hb.time_terms(hb.tensors(rom), q, qd, qdd, -0.0008 * 32.1**2 * E[:, 1], tangents=False)
    assert np.max(np.abs(P @ r - hb.residual_convolution(rom, c, 32.1, 0.0008))) > 1e-6 * np.max(np.abs(P @ r))


@pytest.mark.parametrize("model,terms", [("LAGRANGE", "both"), ("CNDM", "both"), ("INDM", "quadratic"),
                                         ("CNDM", "cubic")])
def test_analytic_jacobian_matches_central_differences(tbeam_case, model, terms):
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, model, 3, terms)
    H, om, w0 = 4, 32.1, 0.0008
    sysm = hb.system(rom, H)
    c = _random_coefficients(rom, H, 0.02, seed=1)
    ev = sysm.evaluate(c, om, w0)

    def R(c_, om_=om, w0_=w0):
        return sysm.evaluate(c_, om_, w0_, jacobian=False).R.ravel()

    J = np.empty_like(ev.J)
    for i in range(c.size):
        d = np.zeros(c.size)
        d[i] = 1e-6
        J[:, i] = (R(c + d.reshape(c.shape)) - R(c - d.reshape(c.shape))) / 2e-6
    assert np.max(np.abs(J - ev.J)) < 1e-7 * np.max(np.abs(ev.J))
    d_om = (R(c, om + 1e-5) - R(c, om - 1e-5)) / 2e-5
    assert np.max(np.abs(d_om - ev.R_omega.ravel())) < 1e-7 * np.max(np.abs(d_om))
    d_w0 = (R(c, om, w0 + 1e-6) - R(c, om, w0 - 1e-6)) / 2e-6       # R is affine in w0
    assert np.max(np.abs(d_w0 - ev.R_w0.ravel())) < 1e-6 * np.max(np.abs(d_w0))


# --------------------------------------------------------------------------- Duffing


def _backbone_frequency(H, A, gamma=GAMMA):
    """Frequency of the free undamped Duffing orbit with x(0) = A, x'(0) = 0 by HB with H
    harmonics (cosines only: the orbit is even in t), by Newton on (a_0..a_H, Omega) with the
    amplitude condition sum_k a_k = A."""
    rom = replace(duffing(gamma), C=np.zeros((1, 1)))
    sysm = hb.system(rom, H)
    cos_rows = np.r_[0, np.arange(1, 2 * H + 1, 2)]
    a = np.zeros(H + 1)
    a[1] = A
    om = np.sqrt(W**2 + 0.75 * gamma * A**2)
    for _ in range(30):
        c = np.zeros((2 * H + 1, 1))
        c[cos_rows, 0] = a
        ev = sysm.evaluate(c, om, 0.0)
        F = np.r_[ev.R[cos_rows, 0], a.sum() - A]
        Jm = np.zeros((H + 2, H + 2))
        Jm[:H + 1, :H + 1] = ev.J[np.ix_(cos_rows, cos_rows)]
        Jm[:H + 1, H + 1] = ev.R_omega[cos_rows, 0]
        Jm[H + 1, :H + 1] = 1.0
        du = np.linalg.solve(Jm, -F)
        a, om = a + du[:-1], om + du[-1]
        if abs(du[-1]) < 1e-14 * om:
            break
    return om, hb.energy_ratio(rom, c, om)


def test_duffing_backbone_is_the_exact_elliptic_solution():
    """x'' + W^2 x + gamma x^3 = 0 from x(0) = A: x = A cn(w_A t, k), w_A^2 = W^2 + gamma A^2,
    k^2 = gamma A^2 / (2 w_A^2), so Omega = pi w_A / (2 K(k)). At gamma A^2 = W^2 (strongly
    nonlinear: Omega / W = 1.32) HB converges to it exponentially in H (measured: 3.9e-3 with
    one harmonic, then a factor ~50 per added odd harmonic, 1.4e-11 with H = 11), and the energy
    fraction in the top harmonic falls with the error."""
    from scipy.special import ellipk

    A = W / np.sqrt(GAMMA)
    wa = np.sqrt(W**2 + GAMMA * A**2)
    exact = np.pi * wa / (2 * ellipk(GAMMA * A**2 / (2 * wa**2)))
    errs, ratios = [], []
    for H in (1, 3, 5, 7, 9, 11):
        om, er = _backbone_frequency(H, A)
        errs.append(abs(om - exact) / exact)
        ratios.append(er)
    # one harmonic is the classic backbone Omega^2 = W^2 + 3/4 gamma A^2
    assert errs[0] == pytest.approx(abs(np.sqrt(W**2 + 0.75 * GAMMA * A**2) - exact) / exact, rel=1e-9)
    assert errs[0] > 3e-3
    assert all(e2 < 0.1 * e1 for e1, e2 in zip(errs[:-1], errs[1:]))
    assert errs[-1] < 1e-10
    assert all(r2 < r1 for r1, r2 in zip(ratios[:-1], ratios[1:]))


def _single_harmonic_folds(w0, gamma=GAMMA):
    """Folds of the one-harmonic Duffing balance p [(D + u p)^2 + d^2] = F^2 (p = a^2,
    D = W^2 - Omega^2, u = 3 gamma / 4, d = 2 zeta W Omega, F = w0 Omega^2 G): where this cubic
    in p has a double root, p = (-2D +- sqrt(D^2 - 3 d^2)) / (3u)."""
    from scipy.optimize import brentq

    u = 0.75 * gamma

    def f(om, sign):
        D, d = W**2 - om**2, 2 * ZETA * W * om
        disc = D**2 - 3 * d**2
        if disc < 0:
            return np.nan
        p = (-2 * D + sign * np.sqrt(disc)) / (3 * u)
        return p * ((D + u * p) ** 2 + d**2) - (w0 * om**2 * G) ** 2 if p > 0 else np.nan

    grid = np.linspace(W, 1.2 * W, 4001)
    roots = []
    for sign in (1, -1):
        v = np.array([f(o, sign) for o in grid])
        for i in range(len(grid) - 1):
            if np.isfinite(v[i]) and np.isfinite(v[i + 1]) and v[i] * v[i + 1] < 0:
                roots.append(brentq(f, grid[i], grid[i + 1], args=(sign,), xtol=1e-14))
    return sorted(roots)


def test_duffing_one_harmonic_folds_match_the_fold_formula():
    """With H = 1 the bordered solve puts the folds where the one-harmonic formula does, to
    round-off: the extended system is exact, not an interpolation along the curve."""
    rom = duffing()
    w0 = 0.002
    curve = hc.trace(rom, "omega", w0, 31.0, 35.0, settings=hb.HbSettings(harmonics=1, stability="hill"))
    folds = sorted(f["at"] for f in curve.folds)
    ref = _single_harmonic_folds(w0)
    assert len(folds) == 2 and len(ref) == 2
    assert all(f["exact"] for f in curve.folds)
    assert np.allclose(folds, ref, rtol=1e-11, atol=0)
    # Hill's method at the same H: a real exponent crosses 0 exactly where J is singular, so the
    # branch between the folds is unstable and outside stable (the monodromy along a one-harmonic
    # orbit, which is not an exact orbit of the ROM, would put the change elsewhere)
    st = curve.stable
    idx = [f["index"] for f in sorted(curve.folds, key=lambda f: f["index"])]
    assert st[:idx[0]].all() and st[idx[1] + 1:].all() and not st[idx[0] + 1:idx[1]].any()


def test_duffing_multi_harmonic_folds_and_sweeps_match_the_independent_balance():
    """With H by the energy test, the exact folds equal the odd-harmonic Galerkin reference of
    ``test_rom_sweep`` (fsolve along the phase, independent code) to 1e-9, and the HB sweeps
    jump there: the up-sweep down at the upper fold, the down-sweep up at the lower one."""
    rom = duffing()
    w0 = 0.002
    res, curve = hc.hb_sweeps(rom, "omega", w0, 31.5, 34.5, 61)
    jd, ju = frequency_folds(w0)
    assert sorted(f["at"] for f in curve.folds) == pytest.approx(sorted([jd, ju]), rel=1e-9)
    assert res["up"].jumps == pytest.approx((jd,), rel=1e-9) and res["down"].jumps == pytest.approx((ju,), rel=1e-9)
    assert [d["kind"] for d in res["up"].info["jump_details"]] == ["down"]
    assert [d["kind"] for d in res["down"].info["jump_details"]] == ["up"]
    assert all(res["up"].info["stable"]) and all(res["down"].info["stable"])
    assert res["up"].info["harmonics"] >= 3


def test_duffing_force_response_folds():
    """Continuation in w0 at fixed Omega above resonance: the force-response folds of the
    independent balance, to 1e-8."""
    rom = duffing()
    res, curve = hc.hb_sweeps(rom, "w0", 33.2, 0.0005, 0.008, 56)
    j_up, j_dn = force_folds(33.2, 0.002, 0.03)
    assert sorted(f["at"] for f in curve.folds) == pytest.approx(sorted([j_up, j_dn]), rel=1e-8)
    assert res["up"].jumps == pytest.approx((j_up,), rel=1e-8)
    assert res["down"].jumps == pytest.approx((j_dn,), rel=1e-8)


def test_parametric_resonance_is_a_period_doubling():
    """x'' + 2 zeta W x' + W^2 x - w0 Omega^2 cos(Omega t) (G + a x) + gamma x^3 = 0 (the base
    motion's parametric term A of the ROMs): near Omega = 2W the small forced orbit loses
    stability through a multiplier -1 at the two edges of the first instability tongue. HB
    classifies both as period doubling; the independent RK4 shooting monodromy at each located
    point has a real multiplier -1 to 1e-6, and the edges are where the one-term Mathieu balance
    (W^2 - Omega^2/4)^2 = (w0 a Omega^2 / 2)^2 - (zeta W Omega)^2 puts them, to the accuracy of
    that approximation (0.1 % of the tongue's width ~ 1.3 rad/s)."""
    from scipy.optimize import brentq

    from gmm.dynamics import integrate

    a, w0 = 5.0, 0.002
    rom = replace(duffing(), A=np.array([[a]]), g=np.array([1e-3]))
    curve = hc.trace(rom, "omega", w0, 62.0, 66.0)
    pd = [b for b in curve.bifurcations if b["kind"] == "period-doubling"]
    assert len(pd) == 2, curve.bifurcations
    for b in pd:
        p = curve.points[b["index"]]
        _, _, _, Phi = integrate(rom, p.omega, p.w0, p.x0, 0.0, 1, 4096, store=False, variational=True)
        mu = np.linalg.eigvals(Phi)
        assert np.min(np.abs(mu + 1.0)) < 1e-6

    def edge(om, sign):
        e, d = w0 * a * om**2 / 2, ZETA * W * om
        return W**2 - om**2 / 4 - sign * np.sqrt(max(e**2 - d**2, 0.0))

    ref = sorted(brentq(edge, 55.0, 75.0, args=(s,)) for s in (1, -1))
    got = sorted(b["at"] for b in pd)
    assert np.allclose(got, ref, atol=1e-3 * (ref[1] - ref[0]))
    # inside the tongue the orbit is unstable, outside stable
    mid = [p.stable for p in curve.points if got[0] + 0.05 < p.omega < got[1] - 0.05]
    assert mid and not any(mid)


# --------------------------------------------------------------------------- stability: Hill vs Floquet


def test_hill_monodromy_and_shooting_agree_along_the_tbeam_curve(tbeam_case):
    """At every point of the 4-mode CNDM response curve through its hysteresis zone (stable and
    unstable branches): Hill's method with eigenvector sorting, the monodromy along the HB orbit
    and shooting's Floquet multipliers (Newton from the HB state, RK4 variational equations)
    give the same stability verdict; the largest |mu| agree to 1e-5 (Hill vs monodromy) and 1e-4
    (vs shooting, whose RK4 orbit has its folds ~1e-6 rad/s elsewhere: next to a fold mu moves
    like the square root of the distance to it); all 2n of Hill's multipliers
    match the monodromy's to 1e-6 once its RK4 is fine enough for mode 4 (at the 256 steps per
    period of shooting RK4 damps mode 4's multiplier by ~1.3 %, see
    gmm.dynamics.steps_per_period)."""
    from gmm.dynamics import RomSettings, shoot
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, "CNDM", 4)
    curve = hc.trace(rom, "omega", 0.0008, 32.12, 32.2, settings=hb.HbSettings(stability="both"))
    assert len(curve.folds) == 2 and not curve.stable.all()
    fold_at = [f["index"] for f in curve.folds]
    settings = RomSettings()
    n_unstable = 0
    for i, p in enumerate(curve.points):
        if i in fold_at:                                    # a multiplier is exactly 1 there
            continue
        T = 2 * np.pi / p.omega
        mu_hill = np.exp(p.hill_exponents * T)
        assert (np.max(np.abs(mu_hill)) < 1 + 1e-9) == p.stable
        assert np.max(np.abs(mu_hill)) == pytest.approx(p.max_multiplier, abs=1e-5)
        orbit = shoot(rom, p.omega, p.w0, p.x0, settings)
        assert orbit.converged
        assert orbit.stable == p.stable
        assert orbit.max_multiplier == pytest.approx(p.max_multiplier, abs=1e-4)
        n_unstable += not p.stable
    assert n_unstable >= 5
    # all 2n multipliers, against the monodromy with RK4 fine enough for mode 4 (h omega_4 = 0.06)
    for p in curve.points[::max(len(curve.points) // 4, 1)]:
        mu_fine = np.linalg.eigvals(hb.monodromy(rom, p, steps=2048))
        mu_hill = np.exp(p.hill_exponents * 2 * np.pi / p.omega)
        assert np.sort(np.abs(mu_hill)) == pytest.approx(np.sort(np.abs(mu_fine)), abs=1e-6)


# --------------------------------------------------------------------------- HB vs shooting on the T-beam


def _compare_with_shooting(rom, w0, lo, hi, points):
    from gmm.dynamics import RomSettings
    from gmm.sweep import frequency_sweep

    res, curve = hc.hb_sweeps(rom, "omega", w0, lo, hi, points)
    out = {}
    for d in ("up", "down"):
        sh = frequency_sweep(rom, w0, lo, hi, points, d, settings=RomSettings(), progress=False)
        h = res[d]
        assert np.array_equal(h.values, sh.values)
        stable = np.array(sh.info["stable"])
        assert h.info["stable"] == sh.info["stable"]
        out[d] = {"amp": float(np.max(np.abs(h.amplitude - sh.amplitude)[stable] / sh.amplitude[stable])),
                  "jumps": (h.jumps, sh.jumps), "kinds": ([j["kind"] for j in h.info["jump_details"]],
                                                          [j["kind"] for j in sh.info["jump_details"]])}
    return out, curve


def test_hb_matches_shooting_through_the_cndm_hysteresis_zone(tbeam_case):
    """4-mode CNDM at w0 = 0.0008 m, 31 points up and down over 32.0..32.3 rad/s (the hysteresis
    zone 32.14..32.18 rad/s): amplitudes within 0.1 % (measured ~5e-6), jump frequencies within
    0.005 rad/s (measured ~4e-5: shooting interpolates its folds along its arclength steps),
    stability verdicts identical at every point."""
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, "CNDM", 4)
    out, curve = _compare_with_shooting(rom, 0.0008, 32.0, 32.3, 31)
    for d, o in out.items():
        assert o["amp"] < 1e-3, (d, o)
        assert len(o["jumps"][0]) == len(o["jumps"][1]) == 1
        assert abs(o["jumps"][0][0] - o["jumps"][1][0]) < 0.005
        assert o["kinds"][0] == o["kinds"][1]
    assert all(f["exact"] for f in curve.folds)


@pytest.mark.slow
@pytest.mark.parametrize("model,w0", [("CNDM", 0.0008), ("LAGRANGE", 0.0012), ("INDM", 0.0008)])
def test_hb_matches_shooting_on_the_reference_sweep(tbeam_case, model, w0):
    """The reference sweep of ``gmmval bench`` (4 modes, 100 points up and down over
    31.5..33.5 rad/s; w0 = 0.0008 m, LAGRANGE at 0.0012 m where it has a loop): amplitudes
    within 0.1 %, jumps within 0.005 rad/s, identical stability verdicts at every point."""
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, model, 4)
    out, _ = _compare_with_shooting(rom, w0, 31.5, 33.5, 100)
    for d, o in out.items():
        assert o["amp"] < 1e-3, (d, o)
        assert len(o["jumps"][0]) == len(o["jumps"][1])
        assert all(abs(a - b) < 0.005 for a, b in zip(*o["jumps"]))
        assert o["kinds"][0] == o["kinds"][1]


def test_harmonic_count_follows_the_amplitude_and_converges(tbeam_case):
    """The energy test raises H where the orbit is large (the resonance peak) and the amplitude
    there changes by < 1e-5 relative when H is raised by 4 beyond the chosen one."""
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, "CNDM", 4)
    settings = hb.HbSettings()
    p_far = hb.solve(rom, 31.5, 0.0008, settings=settings)
    res, curve = hc.hb_sweeps(rom, "omega", 0.0008, 32.0, 32.3, 16)
    top = max(curve.points, key=lambda p: hb.tip_amplitude(rom, p.c)[0])
    assert top.H > p_far.H
    assert top.energy_ratio < settings.energy_tol
    c, ok, _, _ = hb.newton(rom, hb.resize(top.c, top.H + 4), top.omega, top.w0)
    assert ok
    a0, a1 = hb.tip_amplitude(rom, top.c)[0], hb.tip_amplitude(rom, c)[0]
    assert abs(a1 - a0) < 1e-5 * a1
    assert res["up"].info["harmonics"] == curve.H


def test_linear_rom_hb_is_the_frequency_response(tbeam_case):
    from gmm.linear import frequency_response
    from gmm.models import build_rom
    from gmm.modes import modes_from_case

    rom = build_rom(tbeam_case, "LINEAR", 3)
    res, curve = hc.hb_sweeps(rom, "omega", 0.0008, 31.8, 32.4, 25, ("up",))
    ref = np.abs(frequency_response(modes_from_case(tbeam_case, 3), tbeam_case.damping.c, res["up"].values, 0.0008))
    assert not res["up"].jumps and not curve.folds
    assert np.allclose(res["up"].amplitude, ref, rtol=1e-9)


def test_frequency_response_api(tbeam_case):
    """One call from a case to a SweepResult, with the whole curve for plotting."""
    r = hc.frequency_response(tbeam_case, "LAGRANGE", 0.0008, (31.9, 32.3), 9, direction="down", modes=2)
    assert r.direction == "down" and r.values[0] == pytest.approx(32.3) and len(r.amplitude) == 9
    assert r.info["method"] == "hb" and len(r.info["curve"]["values"]) >= 9
    assert set(r.info["curve"]) >= {"values", "amplitude", "stable"}
    f = hc.force_response(tbeam_case, "LINEAR", 32.2, (0.0002, 0.001), 5, modes=2)
    assert f.parameter == "w0" and np.allclose(f.amplitude / f.values, f.amplitude[0] / f.values[0], rtol=1e-9)


@pytest.mark.parametrize("terms", ["quadratic", "cubic"])
def test_terms_toggles_match_shooting(tbeam_case, terms):
    """The ROM with only its quadratic (M1, Q2, D2, A) or only its cubic (M2, Q3, H3) terms
    (Figs. 10-12): the HB orbit at one point near resonance is shooting's to 1e-5 in amplitude
    and mean, with the same stability verdict."""
    from gmm.dynamics import rom_response
    from gmm.models import build_rom

    rom = build_rom(tbeam_case, "CNDM", 3, terms)
    p = hc.start_by_homotopy(rom, 32.05, 0.0008)
    assert p.converged
    amp, mean = hb.tip_amplitude(rom, p.c)
    r = rom_response(rom, 32.05, 0.0008, q0=p.x0[:3], qd0=p.x0[3:])
    assert amp == pytest.approx(r.amplitude, rel=1e-5)
    assert mean == pytest.approx(r.mean, rel=1e-4, abs=1e-9 * amp)
    assert p.stable == r.info["stable"]


def test_cli_rom_sweep_methods(capsys):
    """--method hb (the default) and --method shooting give the same jumps on the CNDM loop."""
    import json

    from validate.cli import main

    from .conftest import TBEAM

    out = {}
    for method in ("hb", "shooting"):
        assert main(["rom-sweep", str(TBEAM), "--model", "CNDM", "--modes", "4", "--w0", "0.0008",
                     "--omega-range", "32.12", "32.20", "--points", "5", "--json", "--no-progress",
                     "--method", method]) == 0
        out[method] = json.loads(capsys.readouterr().out)
        assert out[method]["method"] == method
    for d in ("up", "down"):
        assert out["hb"]["jumps"][d] == pytest.approx(out["shooting"]["jumps"][d], abs=5e-3)
    assert out["hb"]["sweeps"]["up"]["info"]["method"] == "hb"
    assert len(out["hb"]["sweeps"]["up"]["info"]["curve"]["values"]) > 5


def _one_to_one(W2):
    """x1'' + 2 zeta W x1' + W^2 x1 + gamma (x1^3 + x1 x2^2) = w0 Omega^2 G cos(Omega t),
    x2'' + 2 zeta W2 x2' + W2^2 x2 + gamma (x2^3 + x1^2 x2) = 0."""
    rom = PolyRom.linear("1:1", M0=np.eye(2), C=np.diag([2 * ZETA * W, 2 * ZETA * W2]), K=np.diag([W**2, W2**2]),
                         g=np.array([G, 0.0]), tip_lin=np.array([1.0, 0.0]), slope=np.eye(2), omega=np.array([W, W2]))
    Q3 = np.zeros((2, 2, 2, 2))
    Q3[0, 0, 0, 0] = Q3[0, 0, 1, 1] = Q3[1, 1, 1, 1] = Q3[1, 0, 0, 1] = GAMMA
    return replace(rom, Q3=Q3)


def test_symmetry_breaking_is_a_branch_point():
    """Two oscillators with 1:1 internal resonance and symmetric cubic coupling (x1 x2^2, x1^2 x2),
    only the first forced: on its single-mode branch (x2 = 0) the second is parametrically
    excited by x1^2 and the branch loses stability through a multiplier +1 without a fold (a
    pitchfork). HB calls it a branch point, the independent shooting monodromy there has a
    multiplier 1 to 1e-6, x2 vanishes on the branch, and a sweep crossing it warns that the
    attractor beyond may be off the traced curve."""
    from gmm.dynamics import integrate

    rom = _one_to_one(32.3)
    curve = hc.trace(rom, "omega", 0.002, 31.0, 35.0)
    bp = [b for b in curve.bifurcations if b["kind"] == "branch point"]
    assert len(bp) >= 1
    p = curve.points[bp[0]["index"]]
    assert bp[0]["at"] < max(f["at"] for f in curve.folds)             # on the upper branch, before its fold
    assert np.max(np.abs(p.c[:, 1])) < 1e-12 * np.max(np.abs(p.c[:, 0]))
    _, _, _, Phi = integrate(rom, p.omega, p.w0, p.x0, 0.0, 1, 4096, store=False, variational=True)
    assert np.min(np.abs(np.linalg.eigvals(Phi) - 1.0)) < 1e-6
    res, _ = hc.hb_sweeps(rom, "omega", 0.002, 31.0, 35.0, 41, ("up",))
    assert [d["reason"] for d in res["up"].info["jump_details"]][0] == "loss of stability"
    assert any("off the traced curve" in w for w in res["up"].warnings)


def test_neimark_sacker_on_the_coupled_branch():
    """The same two oscillators tuned exactly 1:1 (w0 = 0.002 m): from the branch point the
    coupled-mode branch (x2 != 0) is reached by :func:`switch_branch`, and along it stability
    changes through a complex pair of multipliers: HB calls these Neimark-Sacker points, and the
    independent shooting monodromy at each has a complex pair on the unit circle (|mu| = 1 to 1e-6,
    away from +-1)."""
    from gmm.dynamics import integrate

    rom = _one_to_one(W)
    curve = hc.trace(rom, "omega", 0.002, 30.0, 37.0)
    bp = [b for b in curve.bifurcations if b["kind"] == "branch point"]
    assert bp
    start = hc.switch_branch(rom, curve, bp[0])
    assert start is not None and np.max(np.abs(start.c[:, 1])) > 1e-3 * np.max(np.abs(start.c[:, 0]))
    ns = []
    for end in (30.0, 37.0):
        coupled = hc.trace(rom, "omega", 0.002, start.omega, end, c0=start.c)
        ns += [(coupled, b) for b in coupled.bifurcations if b["kind"] == "neimark-sacker"]
    assert ns
    for coupled, b in ns:
        p = coupled.points[b["index"]]
        _, _, _, Phi = integrate(rom, p.omega, p.w0, p.x0, 0.0, 1, 4096, store=False, variational=True)
        mu = np.linalg.eigvals(Phi)
        crit = mu[np.argmin(np.abs(np.abs(mu) - 1.0))]
        assert abs(abs(crit) - 1.0) < 1e-6 and abs(crit.imag) > 1e-3


def test_tbeam_force_response_matches_shooting(tbeam_case):
    """Continuation in w0 on a T-beam ROM (LAGRANGE, 3 modes, Omega = 32.3 rad/s, w0 up to
    1.4 mm: the force-response curve of Fig. 7's kind): HB amplitudes and means are shooting's to
    1e-5, same verdicts."""
    from gmm.dynamics import RomSettings
    from gmm.models import build_rom
    from gmm.sweep import force_sweep

    rom = build_rom(tbeam_case, "LAGRANGE", 3)
    res, _ = hc.hb_sweeps(rom, "w0", 32.3, 0.0002, 0.0014, 7, ("up",))
    sh = force_sweep(rom, 32.3, 0.0002, 0.0014, 7, "up", settings=RomSettings(), progress=False)
    h = res["up"]
    assert np.allclose(h.amplitude, sh.amplitude, rtol=1e-5)
    assert np.allclose(h.mean, sh.mean, rtol=1e-4, atol=1e-9)
    assert h.info["stable"] == sh.info["stable"] and h.jumps == sh.jumps == ()


def test_a_harmonic_dropped_between_two_grid_values_keeps_the_grid_points(tbeam_case):
    """Regression: where the traced curve leaves the resonance the top harmonic is dropped after an
    arclength step; the grid values that step passed are then interpolated between the last point
    and the new one on the smaller basis (they were on two sizes: a broadcast error). The T-beam's
    cubic ROM with 8 modes at w0 = 0.8 mm on the grid of the FE response curve (42 values, dense
    at the peak) does both; every grid value gets its point."""
    from gmm.lagrange import lagrange_rom
    from gmm.modes import modes_from_case

    grid = np.r_[np.linspace(31.6, 32.6, 25), np.linspace(32.028333, 32.088333, 13), 32.059762, 32.060476,
                 32.06119, 32.061904, 32.062619]
    grid = np.unique(np.round(grid, 6))
    rom = lagrange_rom(modes_from_case(tbeam_case, 8), tbeam_case, order=3)
    curve = hc.trace(rom, "omega", 0.0008, 31.55, 32.65, grid=grid)
    assert curve.ended == "left the range"
    Hs = [p.H for p in curve.points]
    assert max(Hs) > Hs[-1]                               # a harmonic was dropped on the way out
    reached = {round(p.omega, 6) for p, g in zip(curve.points, curve.on_grid) if g}
    assert set(np.round(grid, 6)) <= reached


def test_monodromy_is_resolved_at_high_harmonic_content():
    """The Y-tree at w0 = 7 mm, order 5, where its curve period-doubles (H = 18: the tangents carry
    harmonics up to 72 Omega): the monodromy's critical multiplier with its default steps (8 per
    tangent sample) is the 16384-step one within 1e-5 (RK4, steps^-4: measured 3e-6), where the
    256 steps per period of the shooting path alone left 1.2e-3; and it is near -1 (a period
    doubling)."""
    from gmm.models import build_rom
    from validate.case import load_case

    from .conftest import ROOT

    rom = build_rom(load_case(ROOT / "cases" / "ytree.toml"), "LAGRANGE", n_modes=4, order=5)
    curve = hc.trace(rom, "omega", 0.007, 23.68, 25.2, peaks=False)
    (pd,) = [b for b in curve.bifurcations if b["kind"] == "period-doubling"]
    p = curve.points[pd["index"]]
    assert p.H >= 16 and pd["at"] == pytest.approx(24.2214, abs=1e-3)

    def critical(steps=None):
        mu = np.linalg.eigvals(hb.monodromy(rom, p, steps=steps))
        return mu[np.argmax(np.abs(mu))]

    fine, default, coarse = critical(16384), critical(), critical(256)
    assert abs(default - fine) < 1e-5 < 1e-4 < abs(coarse - fine)
    assert abs(fine + 1) < 1e-2
