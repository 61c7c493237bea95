"""ROM dynamics (gmm.dynamics, gmm.odekernel): Jacobians, monodromy, linear limit of every model,
step convergence, harmonics symmetry, credibility warnings, the FE start state."""
from __future__ import annotations


import numpy as np
import pytest

from validate.case import RomSettings
from gmm.dynamics import (compiled, integrate, linear_guess, orbit_state, poincare_section,
                          rom_response, shoot)
from gmm.linear import frequency_response
from gmm.models import MODELS, build_rom
from gmm.odekernel import rhs


@pytest.fixture(scope="module")
def lag4(tbeam_case):
    return build_rom(tbeam_case, "LAGRANGE", 4)


def _available(case, model, n=4, terms="both"):
    return build_rom(case, model, n, terms)


def test_jacobian_matches_finite_differences(tbeam_case):
    rng = np.random.default_rng(11)
    for model in ("LAGRANGE", "CNDM"):
        rom = _available(tbeam_case, model)
        crom = compiled(rom)
        y = np.concatenate([rng.normal(size=4) * [0.03, 0.005, 0.002, 0.0005], rng.normal(size=4) * [1, .3, .2, .1]])
        _, J = rhs(crom, y, 4.0, jac=True)
        Jfd = np.empty_like(J)
        for i in range(8):
            e = np.zeros(8)
            e[i] = 1e-6 * max(abs(y[i]), 1e-3)
            Jfd[:, i] = (rhs(crom, y + e, 4.0)[0][4:] - rhs(crom, y - e, 4.0)[0][4:]) / (2 * e[i])
        assert np.abs(J - Jfd).max() < 1e-7 * np.abs(J).max(), model


def test_monodromy_is_the_derivative_of_the_period_map(lag4):
    om, w0 = 32.2, 0.0008
    x = linear_guess(lag4, om, w0) * 1.5
    _, _, P, Phi = integrate(lag4, om, w0, x, 0.0, 1, 256, store=False, variational=True)
    Pfd = np.empty_like(Phi)
    for i in range(8):
        e = np.zeros(8)
        e[i] = 1e-7 * max(abs(x[i]), 1e-4)
        Pfd[:, i] = (integrate(lag4, om, w0, x + e, 0.0, 1, 256, store=False)[2]
                     - integrate(lag4, om, w0, x - e, 0.0, 1, 256, store=False)[2]) / (2 * e[i])
    assert np.abs(Phi - Pfd).max() < 1e-6 * np.abs(Phi).max()


def test_liouville_for_the_linear_model(tbeam_case):
    """det Phi = exp(-tr(mu) T) for M0 = I, a check of the variational equations' damping part.
    Fine steps: RK4 damps the highest mode numerically (h omega_4 = 0.44 at 256 steps per period
    costs ~1 % of its amplitude per period, more than mu does); at 4096 steps that is ~1e-8."""
    rom = build_rom(tbeam_case, "LINEAR", 4)
    om = 32.0
    T = 2 * np.pi / om
    orbit = shoot(rom, om, 1e-4, linear_guess(rom, om, 1e-4), RomSettings(steps_per_period=4096))
    det = np.prod(orbit.multipliers).real
    assert det == pytest.approx(np.exp(-np.trace(rom.C) * T), rel=1e-6)


@pytest.mark.parametrize("omega", [31.0, 32.0, 32.06, 32.34, 33.0])
def test_linear_limit_every_model(tbeam_case, omega):
    """w0 = 1e-6 m: every model's steady amplitude equals the linear frequency response of the
    global modes (gmm.linear.frequency_response) within 0.5 % (acceptance); it is in fact within
    1e-4 (RK4 at 256 steps per period, and the O(w0) nonlinear corrections, are far below)."""
    from gmm.modes import modes_from_case

    modes = modes_from_case(tbeam_case, 4)
    ref = abs(frequency_response(modes, tbeam_case.damping.c, omega, 1e-6))[0]
    assert set(MODELS) == {"LINEAR", "LAGRANGE", "CNDM", "INDM"}
    for model in MODELS:
        rom = build_rom(tbeam_case, model, 4)
        res = rom_response(rom, omega, 1e-6)
        assert res.info["stable"] and res.ended == "converged"
        assert abs(res.amplitude / ref - 1) < 1e-4, (model, res.amplitude, ref)


def test_step_refinement_of_a_large_orbit(lag4):
    """Near the peak at w0 = 0.0008 m (tip ~ 0.12 m): 256 vs 1024 RK4 steps per period agree to
    1e-5 in amplitude (RK4: the error falls ~16x per doubling)."""
    a = [rom_response(lag4, 32.05, 0.0008, settings=RomSettings(steps_per_period=s)).amplitude
         for s in (256, 1024)]
    assert a[0] > 0.1
    assert abs(a[0] / a[1] - 1) < 1e-5


def test_shooting_orbit_is_an_orbit_of_the_time_integration(lag4):
    res = rom_response(lag4, 32.4, 0.0008)
    x = np.concatenate([res.info["q0"], res.info["qd0"]])
    _, Y, y_end, _ = integrate(lag4, 32.4, 0.0008, x, 0.0, 30, 256)
    assert np.abs(y_end - x).max() < 1e-8 * np.abs(x).max()
    pts = poincare_section(res)
    assert len(pts) == res.periods + 1 and np.ptp(pts[:, 0]) < 1e-12
    # plain time integration from the linear orbit settles on the same orbit
    x_lin = linear_guess(lag4, 32.4, 0.0008)
    integ = rom_response(lag4, 32.4, 0.0008, q0=x_lin[:4], qd0=x_lin[4:], method="transient", steady_tol=1e-9)
    assert integ.amplitude == pytest.approx(res.amplitude, rel=1e-5)


def test_harmonics_and_terms(tbeam_case):
    """Cubic terms alone keep the equations of motion odd in (q, ws): the modal coordinates carry
    only odd harmonics (Fig. 12's claim, exactly). The response point v2(l2) = phi2(l2).q + u1(l1)
    still shows 0 and 2 x Omega through the junction shift u1(l1), quadratic in q, and nothing
    else. With quadratic terms in the equations q itself has 0 and 2 x Omega (Figs. 10, 11)."""
    from validate.signals import harmonics

    def q_harm(r):
        return harmonics(r.t, r.channels["q1"], r.omega, r.periods)

    both = rom_response(build_rom(tbeam_case, "LAGRANGE", 4, "both"), 32.34, 0.0008)
    quad = rom_response(build_rom(tbeam_case, "LAGRANGE", 4, "quadratic"), 32.34, 0.0008)
    cubic_rom = build_rom(tbeam_case, "LAGRANGE", 4, "cubic")
    cubic = rom_response(cubic_rom, 32.34, 0.0008)
    h = q_harm(cubic)
    assert h[0] < 1e-10 * h[1] and h[2] < 1e-10 * h[1] and h[3] > 1e-5 * h[1]
    shift = np.einsum("mj,jk,mk->m", np.column_stack([cubic.channels[f"q{j}"] for j in range(1, 5)]),
                      cubic_rom.tip_quad, np.column_stack([cubic.channels[f"q{j}"] for j in range(1, 5)]))
    hs = harmonics(cubic.t, shift, cubic.omega, cubic.periods)
    assert cubic.harmonics[2] == pytest.approx(hs[2], rel=1e-8)
    for r in (both, quad):
        hq = q_harm(r)
        assert hq[2] > 1e-3 * hq[1] and hq[0] > 1e-4 * hq[1]
    # spectrum entries match signals.harmonics
    spec = both.info["spectrum"]
    assert spec["amplitude"][1] == pytest.approx(both.harmonics[1], rel=1e-12)


def test_credible_range_warning(lag4, tbeam_case):
    small = rom_response(lag4, 32.4, 0.0008)
    assert small.info["max_slope"] < 0.5 and not small.warnings
    big = rom_response(lag4, 32.1, 0.002)
    assert big.info["max_slope"] > 0.5
    assert any("credible" in w for w in big.warnings)


def test_orbit_state_for_the_fe_start(lag4, tbeam_case):
    from gmm.modes import modes_from_case

    modes = modes_from_case(tbeam_case, 4)
    res = rom_response(lag4, 32.34, 0.0008)
    # with the ROM's own (second-order) kinematics the state reproduces the ROM's tip exactly
    st = orbit_state(modes, res, kinematics="second_order")
    assert st.t0 == res.info["t0"] == 0.0
    beam2 = st.beams[1]
    assert beam2.beam == modes.structure.names[1]
    assert beam2.v[-1] == pytest.approx(res.channels["tip"][0], rel=1e-10)
    assert beam2.v_dot[-1] == pytest.approx(res.channels["tip_vel"][0], rel=1e-10)
    # the exact foreshortening (the FE start) moves the junction shift u1(l1) only at 4th order in
    # the slopes: at slopes ~0.2 rad that is ~1e-5 of the tip displacement, not more
    ex = orbit_state(modes, res).beams[1]
    assert ex.v[-1] != beam2.v[-1]
    assert ex.v[-1] == pytest.approx(beam2.v[-1], rel=1e-4)


def test_response_result_round_trip(lag4):
    from validate.results import ResponseResult

    res = rom_response(lag4, 33.0, 0.0004)
    back = ResponseResult.from_dict(res.to_dict())
    assert back.amplitude == res.amplitude and np.array_equal(back.channels["q1"], res.channels["q1"])
    assert set(res.channels) >= {"tip", "tip_vel", "q1", "q4", "q1_dot", "q4_dot"}


def test_steady_state_outputs(tbeam_case):
    """The outputs of section 6 for the response point v2(l2, t) of one steady state (4-mode CNDM,
    w0 = 0.0008 m, Omega = 32.34 rad/s), each checked against an independent evaluation:
    time history over whole periods, amplitude (half peak-to-peak) and mean offset against a 64x
    finer re-integration of the same orbit, the phase portrait's velocity against the spectral
    derivative of the displacement, the Poincare section (stroboscopic: one point for a period-1
    orbit, and time integration's stroboscopic points closing in on it), the spectrum against an
    FFT of the record."""
    from validate.signals import extrema

    rom = _available(tbeam_case, "CNDM")
    om, w0 = 32.34, 0.0008
    res = rom_response(rom, om, w0)
    T = 2 * np.pi / om
    steps = res.info["steps_per_period"]
    t, tip = res.t, res.channels["tip"]
    # time history: uniform, whole periods, periodic
    assert len(t) == res.periods * steps + 1 and np.allclose(np.diff(t), T / steps, rtol=1e-12)
    assert t[-1] == pytest.approx(res.periods * T, rel=1e-12)
    assert abs(tip[-1] - tip[0]) < 1e-9 * np.abs(tip).max()
    # amplitude and mean offset: re-integrate the orbit at 64x the time resolution, raw extremes
    x = np.concatenate([res.info["q0"], res.info["qd0"]])
    _, Y, _, _ = integrate(rom, om, w0, x, 0.0, 1, 64 * steps)
    fine = rom.tip(Y[:, :rom.n])
    assert res.amplitude == pytest.approx(0.5 * (fine.max() - fine.min()), rel=1e-6)
    assert res.mean == pytest.approx(0.5 * (fine.max() + fine.min()), abs=1e-6 * res.amplitude)
    assert res.amplitude > 0.01 and abs(res.mean) > 1e-6       # a hardening orbit with an offset
    # phase portrait: tip_vel is d/dt tip (spectral derivative of the periodic record)
    one = tip[:steps]
    k = np.fft.rfftfreq(steps, d=1.0 / steps)
    deriv = np.fft.irfft(1j * k * om * np.fft.rfft(one), n=steps)
    vel = res.channels["tip_vel"][:steps]
    assert np.abs(deriv - vel).max() < 1e-5 * np.abs(vel).max()
    # Poincare section: a period-1 orbit shows one point, repeated every period
    pts = poincare_section(res)
    assert len(pts) == res.periods + 1 and np.ptp(pts, axis=0).max() < 1e-9 * np.abs(pts).max()
    assert res.info["poincare"][0] == pytest.approx(list(pts[0]), rel=1e-12)
    integ = rom_response(rom, om, w0, q0=0.9 * x[:rom.n], qd0=0.9 * x[rom.n:], method="transient",
                         settings=RomSettings(output_periods=8), max_time=300 * T)
    p_int = np.array(integ.info["poincare"])
    d = np.hypot(p_int[:, 0] - pts[0, 0], (p_int[:, 1] - pts[0, 1]) / om)
    # the stroboscopic points close in at the rate of the Floquet multipliers: |mu|^8 over 8 periods
    mod = np.hypot(*np.array(res.info["floquet_multipliers"]).T)
    assert d[-1] < d[0] < 0.1 * np.hypot(pts[0, 0], pts[0, 1] / om)
    assert 0.97 * mod.min() ** 8 < d[-1] / d[0] < 1.03 * mod.max() ** 8
    # spectrum: harmonics 0..3 x Omega against an FFT of one period
    F = np.fft.rfft(one) / steps
    fft_amp = np.concatenate([[abs(F[0])], 2 * np.abs(F[1:4])])
    assert [res.harmonics[j] for j in range(4)] == pytest.approx(list(fft_amp), rel=1e-9, abs=1e-15)
    spec = res.info["spectrum"]
    assert spec["order"][:4] == [0, 1, 2, 3] and spec["frequency"][2] == pytest.approx(2 * om)
    assert spec["amplitude"][:4] == pytest.approx(list(fft_amp), rel=1e-9, abs=1e-15)
    # quadratic terms: 0 and 2 x Omega present beside 1 and 3 x Omega (Figs. 10, 11)
    assert min(res.harmonics[j] for j in range(4)) > 1e-5 * res.harmonics[1]
    assert extrema(one, periodic=True)[1] == pytest.approx(fine.max(), rel=1e-6)


# --------------------------------------------------------------------------- gmmval rom-response


def test_cli_rom_response_json_and_text(capsys):
    """--json carries the amplitude, mean, harmonics, channels (phase portrait), Poincare and
    Floquet data; a response whose slopes pass the credible 0.5 rad says so in the JSON (warnings,
    info.credible) and the text."""
    import json

    from validate.cli import main

    from .conftest import TBEAM

    assert main(["rom-response", str(TBEAM), "--model", "LAGRANGE", "--modes", "4", "--omega", "32.4",
                 "--w0", "0.0008", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["amplitude"] > 0 and {"0", "1", "2", "3"} <= set(out["harmonics"])
    assert {"tip", "tip_vel"} <= set(out["channels"]) and out["info"]["credible"] and not out["warnings"]
    assert out["info"]["stable"] and len(out["info"]["floquet_multipliers"]) == 8
    assert main(["rom-response", str(TBEAM), "--model", "LAGRANGE", "--omega", "32.1", "--w0", "0.002",
                 "--json"]) == 0
    cap = capsys.readouterr()
    big = json.loads(cap.out)
    assert not big["info"]["credible"] and big["info"]["max_slope"] > 0.5
    assert any("credible" in w for w in big["warnings"]) and "credible" in cap.err
    assert main(["rom-response", str(TBEAM), "--model", "LAGRANGE", "--omega", "32.1", "--w0", "0.002"]) == 0
    text = capsys.readouterr().out
    assert "BEYOND the credible 0.5 rad" in text and "WARNING" in text
    assert "mean offset" in text and "Poincare section" in text and "2 x Omega" in text


@pytest.mark.parametrize("argv, needle", [
    (["--omega", "-3", "--w0", "0.001"], "--omega -3.0: expected a positive number"),
    (["--omega", "32", "--w0", "abc"], "argument --w0: invalid float value: 'abc'"),
    (["--omega", "32", "--w0", "0.001", "--modes", "9"], "--modes 9: expected 1..8"),
    (["--omega", "32", "--w0", "0.001", "--terms", "quartic"], "argument --terms: invalid choice"),
])
def test_cli_rom_response_bad_input(capsys, argv, needle):
    from validate.cli import main

    from .conftest import TBEAM

    try:
        rc = main(["rom-response", str(TBEAM), "--model", "CNDM"] + argv)
    except SystemExit as exc:                                              # argparse's own errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
