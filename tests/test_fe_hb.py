"""The FE harmonic balance of the corotational model (fem/corotational/hb.py) and its response
curves by the shared continuation (fem/corotational/frc.py, validate/continuation.py).

Checked on a coarse T-beam mesh (4, 4, 3 elements: 33 coordinates, seconds per curve): the
analytic Jacobian against finite differences, the AFT against twice the samples, the linear
limit against the FE's own linear frequency response, the orbit against the time-domain FE
(shooting with the transient's generalized-alpha steps at h, h/2, h/4, extrapolated in h) with
its Floquet multipliers, the folds of the 1.2 mm curve located exactly with a zero exponent
there, and the command line. The T-beam's own mesh is in the slow tests.
"""
import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from fem import FemSolveError
from fem.corotational import frc, hb
from fem.corotational.mesh import prolong
from fem.corotational.modal import solve_modes
from validate.case import load_case
from validate.compare import velocity_amplitude, whole_period_harmonics
from validate.fe_hb import audit_text, uncertainty_text
from validate.report import fe_orbits

from .conftest import ROOT, TBEAM

COARSE = ["fem.elements_per_beam=[4,4,3]"]


@pytest.fixture(scope="module")
def coarse():
    return frc.case_model(load_case(TBEAM, COARSE))


@pytest.fixture(scope="module")
def omega1(coarse):
    return float(solve_modes(coarse, 1)[0][0])


def test_jacobian_is_the_derivative_of_the_residual(coarse):
    """dR/dx against central differences at a perturbed large orbit (H = 3, 0.8 mm x 10): to 1e-7
    of its largest entry; dR/dOmega and dR/dw0 at a converged orbit, where R ~ 0 leaves the
    differences free of cancellation, to 1e-6."""
    system = hb.FeHbSystem(coarse, 3)
    om, w0 = 32.0, 8e-3
    rng = np.random.default_rng(0)
    lin = system.linear(om, w0)
    x = lin + 1e-3 * np.abs(lin).max() * rng.standard_normal(system.size)
    J = system.evaluate(x, om, w0).J.toarray()
    h = 1e-7 * np.abs(x).max()
    fd = np.empty_like(J)
    for j in range(system.size):
        e = np.zeros(system.size)
        e[j] = h
        fd[:, j] = (system.evaluate(x + e, om, w0, jacobian=False).R - system.evaluate(x - e, om, w0, jacobian=False).R) / (2 * h)
    assert np.abs(J - fd).max() < 1e-7 * np.abs(J).max()
    x, ok, *_ = hb.newton(system, system.linear(31.9, 8e-4), 31.9, 8e-4)
    assert ok
    ev = system.evaluate(x, 31.9, 8e-4)
    d = 1e-5
    fd_om = (system.evaluate(x, 31.9 + d, 8e-4, jacobian=False).R - system.evaluate(x, 31.9 - d, 8e-4, jacobian=False).R) / (2 * d)
    fd_w0 = (system.evaluate(x, 31.9, 8e-4 * (1 + d), jacobian=False).R
             - system.evaluate(x, 31.9, 8e-4 * (1 - d), jacobian=False).R) / (2 * d * 8e-4)
    assert np.abs(ev.R_omega - fd_om).max() < 1e-6 * np.abs(ev.R_omega).max()
    assert np.abs(ev.R_w0 - fd_w0).max() < 1e-6 * np.abs(ev.R_w0).max()


def test_twice_the_samples_change_nothing(coarse, omega1):
    """Aliasing: at a large orbit near the resonance (0.8 mm, slopes ~0.3 rad) the balance with 2N
    samples per period differs from the N-sample one by the round-off of the internal forces only
    (< 1e-7 of the base load: the axial forces are 1e3 times it), and its solution has the same
    amplitude to 1e-10."""
    o = frc.orbit(coarse, omega1 * 0.9995, 8e-4)
    assert o.converged and o.amplitude > 0.08
    base = hb.FeHbSystem(coarse, o.H)
    fine = hb.FeHbSystem(coarse, o.H, 2 * base.N)
    x = base.unknowns(o.c)
    r1 = base.evaluate(x, o.omega, o.w0, jacobian=False)
    r2 = fine.evaluate(x, o.omega, o.w0, jacobian=False)
    assert np.abs(r2.R - r1.R).max() < 1e-7 * r1.load_scale
    x2, ok, *_ = hb.newton(fine, x, o.omega, o.w0)
    assert ok and hb.tip_amplitude(coarse, fine.coefficients(x2))[0] == pytest.approx(o.amplitude, rel=1e-10)


@pytest.mark.parametrize("ratio", [0.98, 1.0, 1.01])
def test_linear_limit_is_the_linear_frequency_response(coarse, omega1, ratio):
    """w0 = 1e-6 m: the HB amplitude is |n . Q_tip| of (K0 - Omega^2 M + i Omega D) Q = w0 Omega^2 M T
    to 1e-6 (at the resonance the nonlinearity left is 2e-7)."""
    om = ratio * omega1
    o = frc.orbit(coarse, om, 1e-6)
    system = hb.FeHbSystem(coarse, 1)
    Q = np.linalg.solve(system.K0 - om**2 * system.M + 1j * om * system.D, 1e-6 * om**2 * system.MT)
    dofs, nrm = hb.response_dofs(coarse)
    assert o.amplitude == pytest.approx(abs(Q[dofs] @ nrm), rel=1e-6)


@pytest.fixture(scope="module")
def coarse_curve(coarse):
    """The 1.2 mm curve of the coarse mesh through its hysteresis zone."""
    return frc.response_curve(coarse, "omega", 0.0012, (31.95, 32.25))


def test_steady_orbit_response_is_the_linear_response_in_time(coarse, omega1):
    """The steady point's FE (:func:`fem.corotational.frc.orbit_response`) at w0 = 1e-6 m, 1.01
    omega_1: its "tip" and "tip_vel" over two whole periods are Re(Q e^(i Omega t)) and its time
    derivative of the linear response Q (phase included: the report's orbit and phase errors
    compare it with the ROMs at equal excitation phase) to 2e-5 and 4e-5 of their amplitudes (the 2
    Omega content the quadratic geometric terms leave at this amplitude is 9e-6 of it, twice that in
    the velocity); amplitude and first harmonic |Q| to 1e-6; a stable orbit with its harmonics and
    multiplier recorded."""
    om = 1.01 * omega1
    r = frc.orbit_response(load_case(TBEAM, COARSE), om, 1e-6)
    system = hb.FeHbSystem(coarse, 1)
    Q = np.linalg.solve(system.K0 - om**2 * system.M + 1j * om * system.D, 1e-6 * om**2 * system.MT)
    dofs, nrm = hb.response_dofs(coarse)
    q = Q[dofs] @ nrm
    assert r.t[0] == 0 and r.t[-1] == pytest.approx(r.periods * 2 * np.pi / om, rel=1e-12) and r.periods == 2
    assert np.max(np.abs(r.channels["tip"] - np.real(q * np.exp(1j * om * r.t)))) < 2e-5 * abs(q)
    assert np.max(np.abs(r.channels["tip_vel"] - np.real(1j * om * q * np.exp(1j * om * r.t)))) < 4e-5 * om * abs(q)
    assert r.amplitude == pytest.approx(abs(q), rel=1e-6) and r.harmonics[1] == pytest.approx(abs(q), rel=1e-6)
    assert whole_period_harmonics(r.t, r.channels["tip"], om, r.periods)[1] == pytest.approx(abs(q), rel=1e-6)
    assert velocity_amplitude(r) == pytest.approx(om * abs(q), rel=1e-4)
    assert r.ended == "converged" and r.info["stable"] and 0 < r.info["max_multiplier"] < 1 and r.info["H"] >= 3


def test_unstable_or_missing_steady_orbit_is_said(monkeypatch):
    """An FE orbit that Hill's method finds unstable ends "unstable" with a warning, and the
    report's steady table says UNSTABLE beside it; an orbit Newton does not find raises the solver
    error that names Omega, w0 and the residual (the report's "not computed")."""
    case = load_case(TBEAM, COARSE)
    real = frc.orbit
    monkeypatch.setattr(frc, "orbit", lambda *a, **k: replace(real(*a, **k), stable=False))
    r = frc.orbit_response(case, 31.0, 1e-4)
    assert r.ended == "unstable" and not r.info["stable"] and "unstable" in r.warnings[0]
    table = pd.DataFrame([{"point": "p", "model": "FE", "ended": r.ended, "H": r.info["H"],
                           "max_multiplier": r.info["max_multiplier"]}])
    said = fe_orbits(SimpleNamespace(tables={"steady_state": table}))["p"]
    assert not said["stable"] and said["text"].startswith("FE: UNSTABLE orbit by harmonic balance")
    monkeypatch.setattr(frc, "orbit", lambda *a, **k: replace(real(*a, **k), converged=False, residual=0.5))
    with pytest.raises(FemSolveError, match=r"Omega = 31 rad/s, w0 = 0.0001: .*residual 5.00e-01"):
        frc.orbit_response(case, 31.0, 1e-4)


@pytest.fixture(scope="module")
def refined(coarse):
    case = coarse.case
    return frc.case_model(case, {"elements_per_beam": [2 * n for n in coarse.counts]})


def test_prolong_carries_modes_and_a_large_rigid_rotation(coarse, refined):
    """States carried onto twice the elements (fem.corotational.mesh.prolong): a small mode of the
    coarse mesh is the fine mesh's mode to MAC 1 - 1e-8 (the Hermite interpolation of the coarse
    elements); a rigid rotation by 0.6 rad is carried exactly (to round-off) on every coarse
    element off the clamp, where a linear interpolation in the reference frame would leave the
    interior nodes off by ~0.6^2 / 2 of the element's length."""
    _, Vc = solve_modes(coarse, 3)[:2]
    _, Vf = solve_modes(refined, 3)[:2]
    for k in range(3):
        a = prolong(coarse.mesh, refined.mesh, 1e-7 * Vc[None, :, k])[0]
        assert abs(a @ Vf[:, k]) / np.linalg.norm(a) / np.linalg.norm(Vf[:, k]) > 1 - 1e-8
    alpha = 0.6
    R = np.array([[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]])

    def rigid(mesh):
        u = np.zeros((len(mesh.xy), 3))
        u[:, :2] = mesh.xy @ R.T - mesh.xy
        u[:, 2] = alpha
        live = mesh.dof >= 0
        q = np.zeros(mesh.n)
        q[mesh.dof[live]] = u[live]
        return q

    q = prolong(coarse.mesh, refined.mesh, rigid(coarse.mesh)[None])[0]
    clamp = {n for n, _ in coarse.mesh.held}
    off = [d for b in refined.mesh.beams for node, xy in zip(b.nodes, refined.mesh.xy[list(b.nodes)])
           for d in refined.mesh.dof[node] if d >= 0 and min(np.linalg.norm(coarse.mesh.xy[list(clamp)] - xy, axis=1))
           > coarse.mesh.ref[0, 0] * (1 + 1e-9)]
    assert len(off) > refined.mesh.n // 2
    assert np.max(np.abs(q[off] - rigid(refined.mesh)[off])) < 1e-12


def test_mesh_audit_in_the_linear_limit_is_the_linear_response_on_the_finer_mesh(coarse, refined, omega1):
    """The mesh audit (every 8th point solved again on 2x the elements from the orbit carried onto
    them) of a curve at w0 = 1e-6 m is the change of the linear frequency response between the two
    meshes at the audited points: its largest change where |d ln A / d ln Omega| <= 100 to 1e-7
    (the nonlinearity left at 1e-6 m is ~1e-8), the steeper points' largest Omega shift to 1 %."""
    c = frc.response_curve(coarse, "omega", 1e-6, (0.97 * omega1, 1.03 * omega1),
                           settings=frc.FeHbSettings(audit=False, mesh_audit=2))
    au = c.info["mesh_audit"]
    well, shift = [], []
    for i in sorted(set(range(0, len(c.values), au["every"])) | {len(c.values) - 1}):
        om = float(c.values[i])
        a = [hb.tip_amplitude(m, hb.FeHbSystem(m, 3).coefficients(hb.FeHbSystem(m, 3).linear(om, 1e-6)))[0]
             for m in (coarse, refined)]
        change = abs(a[1] / a[0] - 1)
        (well if c.sensitivity[i] <= 100 else shift).append(change if c.sensitivity[i] <= 100
                                                             else change * om / c.sensitivity[i])
    assert au["factor"] == 2 and au["points"] == len(well) >= 3 and au["steep"]["points"] == len(shift) >= 3
    assert au["max_change"] == pytest.approx(max(well), abs=1e-7)
    assert au["steep"]["max_shift"] == pytest.approx(max(shift), rel=1e-2)


def test_audit_point_whose_refined_solve_fails_is_said_not_counted(coarse, omega1, monkeypatch):
    """A refined solve that fails (every other one, :func:`fem.corotational.frc.audit_orbit`
    patched) leaves its point out of the audit's change and lists it under "failed"; the curve's
    uncertainty clause says how many points went unaudited, instead of reporting their change as none."""
    real, calls = frc.audit_orbit, []

    def every_other(system, x, p):
        calls.append(p.omega)
        x, ok = real(system, x, p)
        return x, ok and len(calls) % 2 == 1
    monkeypatch.setattr(frc, "audit_orbit", every_other)
    c = frc.response_curve(coarse, "omega", 1e-4, (0.99 * omega1, 1.01 * omega1))
    au = c.info["harmonic_audit"]
    assert len(calls) >= 4 and len(au["failed"]) == len(calls) // 2
    assert au["points"] + au["steep"]["points"] == len(calls) - len(calls) // 2
    assert [f["omega"] for f in au["failed"]] == calls[1::2]
    assert f"not audited (the refined solve failed): {len(calls) // 2} (+" in uncertainty_text(c)
    assert f"NOT audited at {len(calls) // 2} points" in audit_text(c)


def test_folds_are_located_exactly_with_a_zero_exponent(coarse, coarse_curve):
    """The 1.2 mm curve turns twice: both folds located exactly (the root of the tangent's Omega
    component), a Floquet exponent there within 1e-6 / T of zero, the branch between them
    unstable and the outer ones stable (the fold points themselves marginal); the peak is located on the curve above every traced point."""
    c = coarse_curve
    assert c.complete and len(c.folds) == 2 and all(f["exact"] for f in c.folds)
    lo, hi = c.hysteresis
    assert 32.0 < lo < hi < 32.25
    for f in c.folds:
        i = int(np.argmin(np.abs(c.values - f["at"]) + np.abs(c.amplitude - f["amplitude"])))
        mu = np.array([complex(*m) for m in c.info["multipliers"][i]])
        assert np.min(np.abs(np.abs(mu) - 1)) < 1e-6
    inner = (c.values > lo + 1e-4) & (c.values < hi - 1e-4)
    between = np.zeros(len(c.values), bool)
    idx = sorted(int(np.argmin(np.abs(c.values - f["at"]) + np.abs(c.amplitude - f["amplitude"]))) for f in c.folds)
    between[idx[0] + 1:idx[1]] = True
    assert not c.stable[between].any()
    # the fold points themselves are marginal (a multiplier 1 to ~1e-8, checked above): either label
    outer = ~between & ~inner
    outer[idx] = False
    assert c.stable[outer].all()
    assert c.peak["exact"] and c.peak["amplitude"] >= c.amplitude.max() * (1 - 1e-12)


def test_sensitivity_along_the_tangent_is_d_ln_a_d_ln_omega(coarse_curve, tbeam_case):
    """A curve's sensitivity |d ln A / d ln Omega| along its own tangent
    (:func:`validate.continuation.sensitivity`) is the derivative of the orbits' amplitude: on the
    ROM's 1.2 mm curve within 1e-3 of the amplitudes of orbits solved at Omega (1 +- 1e-7) from
    every 4th point (inf at the folds); on the FE's within the error of the differences between
    neighbours (second order in the ~0.005 rad/s spacing: 0.5 % in the median, 5 % where the slope
    bends fastest), five points or more from a fold and from the peak, where those differences
    hold (nearer they err by up to 50 %, why the tangent is used)."""
    from gmm import hb
    from gmm.hb_continuation import trace
    from gmm.models import build_rom
    from validate.continuation import log_slope, sensitivity

    rom = build_rom(tbeam_case, "LAGRANGE", 4)
    curve = trace(rom, "omega", 0.0012, 31.95, 32.25)
    amp = lambda om, c: hb.tip_amplitude(rom, hb.solve(rom, om, 0.0012, c, with_stability=False).c)[0]  # noqa: E731
    sens = sensitivity(curve, [hb.tip_amplitude(rom, p.c)[0] for p in curve.points])
    assert np.sum(np.isinf(sens)) == len(curve.folds) == 2
    checked = 0
    for i in range(1, len(curve.points) - 1, 4):
        p = curve.points[i]
        if np.isfinite(sens[i]):
            d = 1e-7                        # beside a fold the difference's own error is (d / distance)^2
            ref = abs(np.log(amp(p.omega * (1 + d), p.c) / amp(p.omega * (1 - d), p.c))) / np.log((1 + d) / (1 - d))
            assert sens[i] == pytest.approx(ref, rel=1e-3), (p.omega, sens[i], ref)
            checked += 1
    assert checked >= 8

    c = coarse_curve
    near = lambda at, a: int(np.argmin(np.abs(c.values - at) + np.abs(c.amplitude - a)))     # noqa: E731
    folds = [near(f["at"], f["amplitude"]) for f in c.folds]
    assert len(folds) == 2 and np.all(np.isinf(c.sensitivity[folds]))
    events = folds + [near(c.peak["at"], c.peak["amplitude"])]
    smooth = np.array([min(abs(i - k) for k in events) >= 5 for i in range(len(c.values))])
    smooth[[0, -1]] = False                     # one-sided differences at the ends
    ratio = c.sensitivity[smooth] / log_slope(c.values, c.amplitude)[smooth]
    assert smooth.sum() > 30 and np.all(np.abs(ratio - 1) < 0.05), ratio
    assert np.median(np.abs(ratio - 1)) < 0.005


def test_verification_takes_both_sides_of_every_fold(coarse_curve):
    """The time-domain points of the 1.2 mm curve: on either side of each fold the nearest point
    whose largest multiplier is 0.9 of the damping's distance from 1 (the median over the stable
    points), one stable (|mu| < 1) and one unstable (|mu| > 1),
    each on its own side of the fold along the curve; the points a transient checks are stable
    ones, the first point and the peak's neighbour among them."""
    from validate import fe_hb

    c = coarse_curve
    sides = fe_hb.fold_sides(c)
    assert len(sides) == 2 * len(c.folds) == 4
    mu = c.max_multiplier
    _, ref = fe_hb.multiplier_gaps(c)
    assert 4e-3 < ref < 6e-3             # the damping's: exp(-c T / (2 rho A)) of the T-beam, 0.9948
    for f, (a, b) in zip(c.folds, zip(sides[::2], sides[1::2])):
        k = int(np.argmin(np.abs(c.values - f["at"]) + np.abs(c.amplitude - f["amplitude"])))
        assert a < k < b
        assert {bool(c.stable[a]), bool(c.stable[b])} == {True, False}
        for i in (a, b):
            assert abs(mu[i] - 1) >= fe_hb.FOLD_SIDE_GAP * ref and (mu[i] < 1) == bool(c.stable[i])
    picks = fe_hb.verification_points(c)
    assert set(sides) <= set(picks)
    attract = fe_hb.attracting_points(c)
    assert len(attract) == 5 and all(c.stable[i] for i in attract)
    assert {i for i in sides if c.stable[i]} <= set(attract) and picks[0] in attract


def test_orbit_agrees_with_the_time_domain_fe(coarse, coarse_curve, tmp_path):
    """At a point of the upper branch inside the zone: the corotational FE orbit by shooting
    (generalized-alpha, the transient runs' steps) at h, h/2 and h/4 from the HB orbit,
    Richardson-extrapolated in h (observed order ~2), equals the HB amplitude to 0.02 %; the
    largest Floquet multipliers agree to 1e-4 and so does the verdict."""
    from validate.cache import Cache
    from validate.fe_hb import time_domain
    from validate.runs import Runs

    c = coarse_curve
    lo, hi = c.hysteresis
    upper = [i for i in range(len(c.values)) if c.stable[i] and lo < c.values[i] < hi and c.amplitude[i] > 0.13]
    runs = Runs(load_case(TBEAM, COARSE), Cache(tmp_path))
    rows = time_domain(runs, c, [upper[len(upper) // 2]])
    r = rows[0]
    assert "error" not in r, r
    assert abs(r["difference"]) < 2e-4, r
    assert r["order"] is not None and 1.7 < r["order"] < 2.3, r
    assert r["stable_shooting"] == r["stable_hb"]
    assert r["multiplier_difference"] < 1e-4, r


@pytest.mark.slow
def test_multipliers_on_both_sides_of_a_fold_agree_with_shooting(coarse, coarse_curve, tmp_path):
    """Either side of the lower fold of the 1.2 mm curve (32.083 rad/s): the stable point and the
    unstable one (a real multiplier 1.005 > 1: the shooting's Newton converges on an unstable orbit
    too), each by shooting at h, h/2, h/4 from its HB orbit. The largest multiplier agrees with
    Hill's to 1e-4, and so does the verdict."""
    from validate.cache import Cache
    from validate.fe_hb import fold_sides, time_domain
    from validate.runs import Runs

    c = coarse_curve
    lower = min(c.folds, key=lambda f: f["at"])
    sides = [i for i in fold_sides(c) if abs(c.values[i] - lower["at"]) < 0.01]
    assert len(sides) == 2
    rows = time_domain(Runs(load_case(TBEAM, COARSE), Cache(tmp_path)), c, sides)
    assert {r["stable_hb"] for r in rows} == {True, False}
    for r in rows:
        assert "error" not in r, r
        assert r["stable_shooting"] == r["stable_hb"], r
        assert r["multiplier_difference"] < 1e-4, r


def test_fem_response_hb_prints_the_orbit_and_a_harmonic_table(capsys):
    from validate.cli import main

    rc = main(["fem-response", str(TBEAM), *sum((["--set", s] for s in COARSE), []), "--omega", "31.9", "--w0",
               "0.0008", "--method", "hb", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["method"] == "hb" and out["converged"] and out["stable"]
    assert out["amplitude"] > 0 and out["harmonics_used"] >= 3 and len(out["multipliers"]) >= 2
    rc = main(["fem-response", str(TBEAM), *sum((["--set", s] for s in COARSE), []), "--omega", "31.9", "--w0",
               "0.0008", "--method", "hb", "--harmonics", "3,5,7"])
    text = capsys.readouterr().out
    assert rc == 0 and "vs last H" in text and len([ln for ln in text.splitlines() if ln[:3].strip() in "357"]) >= 3


@pytest.mark.parametrize("argv,expected", [
    (["--method", "hb", "--harmonics", "x"], "--harmonics x: expected an integer"),
    (["--method", "hb", "--harmonics", "0,3"], "--harmonics 0,3: expected integers in 1..40"),
    (["--method", "hb", "--harmonics", "99"], "--harmonics 99: expected integers in 1..40"),
])
def test_fem_response_hb_bad_harmonics_is_one_line(argv, expected, capsys):
    from validate.cli import main

    rc = main(["fem-response", str(TBEAM), "--omega", "31.9", "--w0", "0.0008", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and expected in err and len(err.strip().splitlines()) == 1


def test_fe_frc_hb_json_has_the_curves(capsys, tmp_path, monkeypatch):
    """``fe-frc --json``: per w0 the points with stability, the folds, the peak; a bad --modes is
    one line."""
    from validate.cli import main

    monkeypatch.setenv("GMMVAL_CACHE", str(tmp_path / "cache"))
    base = ["fe-frc", str(TBEAM), *sum((["--set", s] for s in COARSE), []), "--w0", "0.0008",
            "--omega-range", "31.95", "32.05", "--no-progress"]
    rc = main(base + ["--json", "--csv", str(tmp_path / "pts.csv")])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and set(out) >= {"curves", "wall_time"}
    c = out["curves"]["0.0008"]
    assert set(c) >= {"points", "folds", "peak"} and len(c["points"]) > 5
    assert set(c["points"][0]) >= {"omega", "amplitude", "stable"}
    assert (tmp_path / "pts.csv").read_text().count("\n") == len(c["points"]) + 1
    rc = main(base + ["--modes", "0"])
    err = capsys.readouterr().err
    assert rc == 2 and "--modes 0: expected an integer in 1..12" in err


@pytest.mark.slow
def test_bench_fe_hb_times_the_curves_and_one_point_three_ways(capsys):
    """``bench --fe --fe-elements hb``: both T-beam curves traced (the 1.2 mm one through its two
    folds), and one point near the 0.8 mm peak by HB, shooting and the transient (the speed is the
    benchmark's output, not a test; their agreement is tested above, with the step error of the
    time domain extrapolated away). Slow: ~5 min."""
    from validate.cli import main

    assert main(["bench", "--fe", "--fe-elements", "hb", "--json"]) == 0
    h = json.loads(capsys.readouterr().out)["fe_hb"]
    assert [c["complete"] for c in h["curves"]] == [True, True]
    assert [c["folds"] for c in h["curves"]] == [0, 2]
    assert h["point_hb_amplitude"] > 0.1 and h["point_shooting_amplitude"] > 0.1
    assert h["ratio_shooting"] == pytest.approx(h["point_shooting_cpu_s"] / h["point_hb_cpu_s"])


def test_fe_frc_page_judges_every_order_over_the_curves(tmp_path, monkeypatch, capsys):
    """``fe-frc --out DIR``: the page DIR/<case>_fe_frc/ with the FE curve beside the Lagrangian ROM
    of order 3, 5 and exact and the force-response curve at the FE's peak, a findings line per
    order and curve, its figures, a summary line per order, and the levels printed as base motion."""
    from validate.cli import main

    monkeypatch.setenv("GMMVAL_CACHE", str(tmp_path / "cache"))
    rc = main(["fe-frc", str(TBEAM), *sum((["--set", s] for s in COARSE), []), "--w0", "0.0004",
               "--omega-range", "31.95", "32.15", "--modes", "2", "--out", str(tmp_path), "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0, out
    page = tmp_path / "tbeam_chen2022_fe_frc"
    html = (page / "index.html").read_text()
    for f in ("response_curves", "force_response", "error_vs_slope"):
        assert (page / "figures" / f"{f}.png").stat().st_size > 10_000
        assert f"figures/{f}.png" in html
    assert (page / "gmmval-output.json").exists()
    box = html[html.index('id="findings"'):html.index("</section>")]
    assert box.count("<li>w0 = 0.4 mm: ") == 3 and box.count("<li>force response: ") == 3
    assert "force response: exact at Ω = " in box and " mm)" in box
    lines = [ln for ln in out.splitlines() if ln.strip().startswith("LAGRANGE ")]
    assert len(lines) == 3 and "page written to" in out
    # the printed levels are the case's own (base motion), not a point force's
    assert "w0 = 0.0004 m" in out and "F = " not in out


#: the case's [fem] element against the corotational one of the HB at the same mesh: <= 7e-5 in the
#: reports' formulations tables, with a margin
ELEMENT = 2e-4


def test_every_reports_steady_fe_is_a_stable_hb_orbit_its_transients_confirm():
    """At every steady point of every shipped report the FE steady state is the corotational HB
    orbit (:func:`fem.corotational.frc.orbit_response`): stable, equal to a fresh solve, and
    confirmed in the time domain by the case's own element in the formulations table -- its
    transient from the ROM orbit lies within twice its own uncertainty (refinement plus the
    settling fit's remaining distance) plus :data:`ELEMENT` of the orbit. Prints the table (``-s``)."""
    seen = 0
    for path in sorted((ROOT / "cases").glob("*.toml")):
        case = load_case(path)
        summary = ROOT / "reports" / case.name / "summary.json"
        if case.slewing is not None or case.excitation is None or not summary.exists():
            continue
        s = json.loads(summary.read_text())
        own = {r["point"]: r for r in s["formulations"] if r["kind"] == "steady amplitude" and r["own"]}
        for r in s["steady_state"]:
            if r["model"] != "FE":
                continue
            fresh = frc.orbit_response(case, r["omega"], r["w0"])
            t = own[r["point"]]
            rel, u = r["amp"] / t["value"] - 1, t["uncertainty_pct"] / 100
            print(f"{case.name:14s} Omega {r['omega']:8.4f} w0 {r['w0']:.3g}: HB {1e3 * r['amp']:.6f} mm "
                  f"(H {r['H']:.0f}, |mu| {r['max_multiplier']:.5f}), {t['element']} transient "
                  f"{1e3 * t['value']:.6f} mm ({t['note']}, u {u:.1e}): {rel:+.2e}")
            assert r["ended"] == "converged" and fresh.ended == "converged"
            assert fresh.amplitude == pytest.approx(r["amp"], rel=1e-9)
            assert abs(rel) <= 2 * u + ELEMENT, (case.name, r["omega"], rel, u)
            seen += 1
    assert seen >= 9
