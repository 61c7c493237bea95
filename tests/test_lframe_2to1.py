"""The L-shaped beam-mass structure tuned to a 2:1 internal resonance (cases/lframe_2to1.toml):
the GMM's omega_2 / omega_1 is 2 to 0.2 %, the FE model agrees, the detuned variant of its
comments is 2.05, and its vertical base motion drives mode 2 (the one excited near omega_2)."""
import pytest

from fem.modal import fem_modal
from gmm.linear import participation
from gmm.modes import modes_from_case
from validate import fourier
from validate.case import load_case
from validate.cli import main

from .conftest import ROOT

CASE = ROOT / "cases" / "lframe_2to1.toml"


def test_tuned_to_two_to_one_by_the_gmm_and_the_fe():
    case = load_case(CASE)
    w = modes_from_case(case, 3).omega
    assert abs(w[1] / w[0] / 2 - 1) < 2e-3                  # the design target: 0.2 %
    fe = fem_modal(case, n_modes=3).omega
    assert abs(fe[1] / fe[0] / 2 - 1) < 2e-3
    assert fe[:2] / w[:2] == pytest.approx(1.0, abs=1e-4)   # the FE's extensible beams: 4e-6 measured
    assert w[2] > 6 * w[1]                                  # mode 3 far from both: two interacting modes


def test_detuned_variant_and_the_direction_that_drives_mode_2():
    detuned = modes_from_case(load_case(CASE, ["masses.0.mass=0.0242"]), 2).omega
    assert detuned[1] / detuned[0] == pytest.approx(2.05, abs=0.005)
    vertical = participation(modes_from_case(load_case(CASE), 2))
    horizontal = participation(modes_from_case(load_case(CASE, ["excitation.along=0"]), 2))
    assert abs(vertical[1] / vertical[0]) > 2 and abs(horizontal[1] / horizontal[0]) < 0.5


def test_modal_prints_the_ratio_of_the_case_comment(capsys):
    assert main(["modal", str(CASE), "--modes", "2"]) == 0
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines() if ln.strip()[:1].isdigit()]
    w1, w2 = float(rows[0][1]), float(rows[1][1])
    assert (w1, w2) == (pytest.approx(35.6937, abs=1e-4), pytest.approx(71.4158, abs=1e-4))
    assert w2 / w1 == pytest.approx(2.0008, abs=1e-4)


def _first_period_doubling(curve) -> dict:
    pd = [b for b in curve.bifurcations if b["kind"] == "period_doubling"]
    assert pd, curve.bifurcations
    return min(pd, key=lambda b: b["at"])


def test_the_orbit_at_omega_2_loses_stability_by_period_doubling():
    """At Omega = omega_2 the Omega-periodic orbit of the force-response curve (w0 from 1e-11 m
    up) becomes unstable through a multiplier at -1: the onset of the 2:1 saturation, where mode
    1 takes energy at Omega / 2. The Lagrangian ROM puts it at w0 = 9.380e-8 m (tip amplitude
    0.158 mm) with 2, 4 and 8 modes alike: the two interacting modes set it. Detuned to 2.05, the
    orbit stays stable up to w0 = 1 um, ten times that: the instability is the internal
    resonance."""
    from gmm.hb_continuation import response_curve
    from gmm.models import build_rom

    case = load_case(CASE)
    w2 = modes_from_case(case, 2).omega[1]
    at = {n: _first_period_doubling(response_curve(build_rom(case, "LAGRANGE", n_modes=n), "w0", w2,
                                                   (1e-11, 2e-7))) for n in (2, 4, 8)}
    assert at[4]["at"] == pytest.approx(9.380e-8, rel=1e-3)
    assert at[4]["amplitude"] == pytest.approx(1.580e-4, rel=1e-3)
    assert at[2]["at"] == pytest.approx(at[4]["at"], rel=1e-4)
    assert at[8]["at"] == pytest.approx(at[4]["at"], rel=1e-4)
    detuned = load_case(CASE, ["masses.0.mass=0.0242"])
    curve = response_curve(build_rom(detuned, "LAGRANGE", n_modes=4), "w0", modes_from_case(detuned, 2).omega[1],
                           (1e-11, 1e-6))
    assert not curve.bifurcations and curve.stable.all()


def test_multiple_scales_threshold_is_the_harmonic_balances_in_the_limit():
    """The period-doubling threshold of the method of multiple scales (gmm.multiple_scales, with
    the ROM's own tensors and modal damping) against the ROM's harmonic balance. At Omega =
    omega_2 (internal detuning sigma = 0.028 rad/s) they agree to 3.9e-4 (the MMS is first order
    in mu / omega_1 and sigma / omega_1, both ~6e-4). At Omega = 2 omega_1 (sigma = 0) the
    threshold amplitude goes to 0 with the damping, and the difference with it, quadratically:
    measured -2.2e-4, -6.6e-5, -1.7e-5 for c = 0.02, 0.01, 0.005 (the convergence table)."""
    from gmm.hb_continuation import response_curve
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    def both(c, at_two_omega_1):
        rom = build_rom(load_case(CASE, [f"damping.c={c}"]), "LAGRANGE", n_modes=4)
        omega = 2 * rom.omega[0] if at_two_omega_1 else rom.omega[1]
        mms = subharmonic_threshold(rom, omega)
        hb = _first_period_doubling(response_curve(rom, "w0", omega, (1e-3 * mms.w0, 3 * mms.w0)))
        return hb["at"] / mms.w0 - 1, mms

    err, mms = both(0.02, False)
    assert abs(err) < 1e-3 and mms.sigma == pytest.approx(0.0283, abs=1e-4)
    table = [abs(both(c, True)[0]) for c in (0.02, 0.01, 0.005)]
    assert table[0] < 5e-4 and table[2] < 5e-5
    assert table[0] / table[1] > 3 and table[1] / table[2] > 3          # second order in the damping


def _seeded(start, shape, sizes, solve):
    """The first period-2 orbit ``solve`` finds from the embedded period-1 orbit ``start`` plus a
    seed ``size`` x ``shape`` at Omega / 2 (rows 1 and 2 of the coefficients), for each size in
    ``sizes`` and 8 phases: from a seed too small or in the wrong phase Newton falls back onto the
    period-1 orbit. ``solve(trial)`` returns the orbit or None."""
    import numpy as np

    for size in sizes:
        for phase in np.linspace(0.0, np.pi, 8, endpoint=False):
            trial = start.copy()
            trial[1] += size * np.cos(phase) * shape
            trial[2] += size * np.sin(phase) * shape
            found = solve(trial)
            if found is not None:
                return found
    raise AssertionError("no period-2 orbit from any seed")


def _period_two(rom, start, omega, w0, a):
    """The ROM's period-2 orbit from ``start`` with a mode-1 seed of 8 to 1 times ``a``."""
    import numpy as np

    from gmm import hb

    def solve(trial):
        c, ok, *_ = hb.newton(rom, trial, omega, w0, nu=2)
        return c if ok and np.hypot(c[1, 0], c[2, 0]) > 1e-3 * a else None

    return _seeded(start, np.eye(rom.n)[0], (8 * a, 4 * a, 2 * a, a), solve)


def test_period_doubled_orbit_saturates_mode_2():
    """Above the threshold, at Omega = omega_2: the period-2 orbit by harmonic balance on
    harmonics of Omega / 2 (gmm.hb, nu = 2), from the period-1 orbit with a small mode-1 seed.
    Mode 2 saturates: while w0 goes from 2 to 8 times the threshold, its amplitude stays at the
    multiple-scales threshold value 5.559e-5 within 0.3 % (measured -0.06, -0.11, -0.21 %: the
    next order of the expansion grows with the forcing), while mode 1 at Omega / 2 grows; the period-2 orbit is stable and the period-1 orbit, judged on the same
    basis, is not. The ROM's own time integration from the period-2 state stays on it."""
    import numpy as np

    from gmm import hb
    from gmm.dynamics import rom_response
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    mode1 = []
    for f in (2.0, 4.0, 8.0):
        w0 = f * th.w0
        c1, ok, *_ = hb.newton(rom, hb.linear_coefficients(rom, omega, w0, 4), omega, w0)
        assert ok
        c = _period_two(rom, fourier.embed(c1, 2), omega, w0, th.amplitude_j)
        assert np.hypot(c[3, 1], c[4, 1]) == pytest.approx(th.amplitude_j, rel=3e-3)       # saturated
        mode1.append(np.hypot(c[1, 0], c[2, 0]))
        lam, _ = hb.hill(rom, c, omega, w0, nu=2)
        assert np.max(np.abs(np.exp(lam * 4 * np.pi / omega))) < 1                           # stable
        lam1, _ = hb.hill(rom, fourier.embed(c1, 2), omega, w0, nu=2)
        assert np.max(np.abs(np.exp(lam1 * 4 * np.pi / omega))) > 1                          # unstable
    assert mode1[0] > 0.5 * th.amplitude_j and mode1[0] < mode1[1] < mode1[2]
    x = hb.state_at(c, omega / 2)                          # the last one, at t = 0
    tr = rom_response(rom, omega, w0, q0=x[:rom.n], qd0=x[rom.n:], method="transient", max_time=200 * 2 * np.pi / omega)
    tip = tr.channels["tip"]                               # its last 4 periods: two of the period-2 orbit
    assert 0.5 * (tip.max() - tip.min()) == pytest.approx(hb.tip_amplitude(rom, c)[0], rel=1e-3)


def test_force_response_on_the_period_two_branch_shows_saturation():
    """The period-2 branch continued in w0 at Omega = omega_2 (gmm.hb_continuation.trace with
    nu = 2): up to ten times the threshold every orbit is stable, mode 2 stays within 0.3 % of
    its threshold amplitude (the saturation) and mode 1 grows monotonically; continued down, the
    branch reaches the period-1 branch (mode 1 at Omega / 2 through 0) at the multiple-scales
    threshold within 0.1 %: it is born at the period-doubling point."""
    import numpy as np

    from gmm import hb
    from gmm.hb_continuation import trace
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    w0 = 2 * th.w0
    c1, ok, *_ = hb.newton(rom, hb.linear_coefficients(rom, omega, w0, 4), omega, w0)
    c = _period_two(rom, fourier.embed(c1, 2), omega, w0, th.amplitude_j)
    up = trace(rom, "w0", omega, w0, 10 * th.w0, c0=c, nu=2, peaks=False)
    assert up.ended == "left the range" and len(up.points) > 5
    q1 = np.array([np.hypot(p.c[1, 0], p.c[2, 0]) for p in up.points])
    q2 = np.array([np.hypot(p.c[3, 1], p.c[4, 1]) for p in up.points])
    assert all(p.stable for p in up.points)
    assert np.max(np.abs(q2 / th.amplitude_j - 1)) < 3e-3 and np.all(np.diff(q1) > 0)
    down = trace(rom, "w0", omega, w0, 0.5 * th.w0, c0=c, nu=2, peaks=False)
    k = int(np.argmin([np.hypot(p.c[1, 0], p.c[2, 0]) for p in down.points]))
    assert np.hypot(down.points[k].c[1, 0], down.points[k].c[2, 0]) < 1e-3 * th.amplitude_j
    assert down.points[k].w0 == pytest.approx(th.w0, rel=1e-3)


def test_the_fe_confirms_the_threshold_and_the_saturation():
    """The FE's harmonic balance (corotational, fem.corotational.hb with nu = 2) against the ROM's.

    - Threshold: the FE's Omega-periodic orbit, written on harmonics of Omega / 2 (where the
      period-doubling exponent is real, not on the edge of Hill's strip), loses stability at
      w0 = 9.389e-8 m: the multiple-scales value within 0.1 % (measured +0.054 %; the ROM's
      harmonic balance 9.380e-8).
    - Saturation: on the FE's period-2 branch, from 2 to 8 times the threshold, the tip's Omega
      component stays within 0.3 % (mode 2 saturated) and is the ROM's within 0.2 % (measured
      +0.07 %). Its Omega / 2 component (mode 1) grows 2.5 times and is the ROM's within 0.5 %
      (measured +0.25 .. +0.06 %)."""
    import numpy as np
    from scipy.optimize import brentq

    from fem.corotational.frc import FeHbSettings, case_model, orbit
    from fem.corotational.hb import FeHbSystem, factor, hill_exponents, newton, tip_coefficients
    from gmm import hb
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    case = load_case(CASE)
    rom = build_rom(case, "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    model = case_model(case)
    s2 = FeHbSystem(model, 8, nu=2)

    def growth(f):
        o = orbit(model, omega, f * th.w0, FeHbSettings(harmonics=4))
        x = s2.unknowns(fourier.embed(o.c, 2))
        return float(np.max(hill_exponents(s2, omega, factor(s2.evaluate(x, omega, f * th.w0).J)).real))

    assert brentq(growth, 0.8, 1.3, xtol=1e-5) == pytest.approx(1.0, abs=1e-3)

    def rom_tip(c):                              # the tip's Omega / 2 and Omega components
        z = 2 * np.fft.rfft(hb.tip_signal(rom, c)) / 512
        return abs(z[1]), abs(z[2])

    w0 = 2 * th.w0
    start = fourier.embed(orbit(model, omega, w0, FeHbSettings(harmonics=4)).c, 2)
    s1 = FeHbSystem(model, 4)
    shape = s1.coefficients(s1.linear(omega / 2, 1.0))[2]          # mode 1's shape: the response near omega / 2

    def solve(trial):
        x, ok, *_ = newton(s2, s2.unknowns(trial), omega, w0)
        tc = tip_coefficients(model, s2.coefficients(x))
        return x if ok and np.hypot(tc[1], tc[2]) > 1e-7 else None

    x = _seeded(start, shape / np.max(np.abs(shape)), (2.4e-3, 1.2e-3, 6e-4), solve)
    rows = []
    for f in (2.0, 2.8, 4.0, 5.6, 8.0):          # natural continuation in w0 from the previous orbit
        x, ok, *_ = newton(s2, x, omega, f * th.w0)
        assert ok
        tc = tip_coefficients(model, s2.coefficients(x))
        c1, _, *_ = hb.newton(rom, hb.linear_coefficients(rom, omega, f * th.w0, 4), omega, f * th.w0)
        rows.append((np.hypot(tc[1], tc[2]), np.hypot(tc[3], tc[4]),
                     *rom_tip(_period_two(rom, fourier.embed(c1, 2), omega, f * th.w0, th.amplitude_j))))
    half, full, rom_half, rom_full = np.array(rows).T
    assert np.ptp(full) / full[0] < 3e-3 and half[-1] > 2.5 * half[0]
    assert np.max(np.abs(full / rom_full - 1)) < 2e-3 and np.max(np.abs(half / rom_half - 1)) < 5e-3


def test_the_period_two_branch_spans_the_band_between_the_period_doublings():
    """At w0 = twice the threshold, in Omega: the ROM's Omega-periodic curve has two
    period-doubling points (71.38403 and 71.43435 rad/s), the band where the multiple-scales
    condition holds (its edges within 1e-4 rad/s, measured 1e-5); the period-2 branch continued in
    Omega from omega_2 both ways (nu = 2) meets the period-1 branch, mode 1 through 0, at those
    two points within 1e-4 rad/s."""
    import numpy as np
    from scipy.optimize import brentq

    from gmm import hb
    from gmm.hb_continuation import response_curve, trace
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    w2 = rom.omega[1]
    th = subharmonic_threshold(rom, w2)
    w0 = 2 * th.w0
    pd = sorted(b["at"] for b in response_curve(rom, "omega", w0, (w2 - 0.3, w2 + 0.3)).bifurcations
                if b["kind"] == "period_doubling")
    assert len(pd) == 2 and pd[0] < w2 < pd[1]
    edges = [brentq(lambda om: subharmonic_threshold(rom, om).w0 - w0, a, b)
             for a, b in ((w2 - 0.3, w2), (w2, w2 + 0.3))]
    assert np.allclose(pd, edges, atol=1e-4)
    c1, ok, *_ = hb.newton(rom, hb.linear_coefficients(rom, w2, w0, 4), w2, w0)
    c = _period_two(rom, fourier.embed(c1, 2), w2, w0, th.amplitude_j)
    for end, edge in ((w2 - 0.3, pd[0]), (w2 + 0.3, pd[1])):
        branch = trace(rom, "omega", w0, w2, end, c0=c, nu=2, peaks=False)
        q1 = [np.hypot(p.c[1, 0], p.c[2, 0]) for p in branch.points]
        k = int(np.argmin(q1))
        assert q1[k] < 1e-3 * th.amplitude_j and branch.points[k].omega == pytest.approx(edge, abs=1e-4)
