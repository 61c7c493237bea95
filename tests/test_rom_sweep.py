"""Sweeps (gmm.sweep, gmm.continuation): jumps and hysteresis of a hardening oscillator against
harmonic balance, force-response jumps, and the T-beam sweeps."""
from __future__ import annotations

import numpy as np
import pytest

from gmm.rom import PolyRom
from gmm.sweep import force_sweep, frequency_sweep, hysteresis

W, ZETA, GAMMA, G = 32.0, 0.004, 2.0e5, 0.1


def duffing(gamma=GAMMA) -> PolyRom:
    """x'' + 2 zeta W x' + W^2 x + gamma x^3 = w0 Omega^2 G cos(Omega t) as a one-mode PolyRom."""
    rom = PolyRom.linear("DUFFING", M0=np.eye(1), C=np.array([[2 * ZETA * W]]), K=np.array([[W**2]]),
                         g=np.array([G]), tip_lin=np.array([1.0]), slope=np.array([[1.0]]), omega=np.array([W]))
    from dataclasses import replace

    return replace(rom, Q3=np.full((1, 1, 1, 1), gamma))


# --------------------------------------------------------------------------- reference: harmonic balance
# The Duffing oscillator's response curve by a Galerkin balance with the odd harmonics 1..7 (the
# system is odd, so even harmonics vanish), solved point by point along a parameter that is
# monotone along the whole S-curve: the first harmonic's phase lag for frequency curves, its
# amplitude for force curves. The folds are the turning points of Omega (or w0) along it. This
# is independent of the shooting / arclength code under test. (One harmonic alone misplaces the
# upper fold at w0 = 0.002 m by 9e-3 rad/s, 3e-4 relative; harmonics 1, 3 vs 1..7 differ by 1e-8,
# 1..5 vs 1..7 by 5e-13.)

HARMONICS = (1, 3, 5, 7)
_N = 64
_TAU = 2 * np.pi * np.arange(_N) / _N
_COS = np.array([np.cos(k * _TAU) for k in HARMONICS])
_SIN = np.array([np.sin(k * _TAU) for k in HARMONICS])
_K = np.array(HARMONICS, float)


def balance_residual(a, b, omega, w0, gamma=GAMMA):
    """Galerkin residual of the Duffing equation for x = sum_k a_k cos(k tau) + b_k sin(k tau),
    tau = Omega t (scaled by 1/W^2)."""
    x = a @ _COS + b @ _SIN
    xd = omega * ((_K * b) @ _COS - (_K * a) @ _SIN)
    xdd = -omega**2 * ((_K**2 * a) @ _COS + (_K**2 * b) @ _SIN)
    r = xdd + 2 * ZETA * W * xd + W**2 * x + gamma * x**3 - w0 * omega**2 * G * np.cos(_TAU)
    return np.concatenate([_COS @ r, _SIN @ r]) * (2 / _N) / W**2


def balance_point(s, fixed, unknown, guess, gamma=GAMMA):
    """The balanced orbit at curve parameter s. unknown="omega" (w0 = fixed): s is the first
    harmonic's phase lag, u = (A, Omega, a3, b3, ...); unknown="w0" (Omega = fixed): s is its
    amplitude, u = (phase, w0, a3, b3, ...)."""
    from scipy.optimize import fsolve

    def F(u):
        A, phi = (u[0], s) if unknown == "omega" else (s, u[0])
        return balance_residual(np.concatenate([[A * np.cos(phi)], u[2::2]]),
                                np.concatenate([[A * np.sin(phi)], u[3::2]]),
                                *((u[1], fixed) if unknown == "omega" else (fixed, u[1])), gamma)

    u, info, _, _ = fsolve(F, guess, xtol=1e-13, full_output=True)
    assert np.max(np.abs(info["fvec"])) < 1e-13, (s, info["fvec"])
    return u


def balance_folds(fixed, unknown, u0, s_values, gamma=GAMMA):
    """Turning points [(Omega or w0, "max" | "min")] of the balanced response curve."""
    from scipy.optimize import minimize_scalar

    us, u = [], np.asarray(u0, float)
    for s in s_values:
        u = balance_point(s, fixed, unknown, u, gamma)
        us.append(u)
    p = np.array([u[1] for u in us])
    out = []
    for i in range(1, len(p) - 1):
        if (p[i] - p[i - 1]) * (p[i + 1] - p[i]) < 0:
            sign = -1.0 if p[i] > p[i - 1] else 1.0
            r = minimize_scalar(lambda s: sign * balance_point(s, fixed, unknown, us[i], gamma)[1],
                                bounds=(s_values[i - 1], s_values[i + 1]), method="bounded",
                                options={"xatol": 1e-10})
            out.append((float(sign * r.fun), "max" if sign < 0 else "min"))
    return out


def frequency_folds(w0, gamma=GAMMA):
    """The (maximum, minimum) of Omega along the frequency-response curve. Hardening (gamma > 0):
    the upper branch's turning point (jump down) and the lower branch's (jump up); softening: the
    lower branch's (jump up) and the upper branch's (jump down)."""
    from scipy.optimize import brentq

    phi0 = 0.05                                              # far below resonance: linear guess
    om = brentq(lambda o: 2 * ZETA * W * o / (W**2 - o**2) - np.tan(phi0), 1.0, W - 1e-9)
    u0 = np.concatenate([[w0 * G * om**2 / (W**2 - om**2), om], np.zeros(2 * len(HARMONICS) - 2)])
    folds = balance_folds(w0, "omega", u0, np.linspace(phi0, np.pi - phi0, 400), gamma)
    assert [k for _, k in folds] == ["max", "min"], folds
    return folds[0][0], folds[1][0]


def force_folds(omega, a_lo, a_hi):
    """(jump_up, jump_down) of the force-response curve at fixed Omega above resonance: the maximum
    of w0 along the curve (the lower branch ends) and the minimum (the upper branch ends)."""
    u0 = np.concatenate([[np.pi - 0.01, 1e-4], np.zeros(2 * len(HARMONICS) - 2)])
    folds = balance_folds(omega, "w0", u0, np.linspace(a_lo, a_hi, 400))
    assert [k for _, k in folds] == ["max", "min"], folds
    return folds[0][0], folds[1][0]


def test_duffing_frequency_sweep_jumps_match_harmonic_balance():
    """w0 = 0.002 m puts both folds inside 31.5..34.5 rad/s (the backbone reaches 33.6 rad/s at the
    peak amplitude ~0.026): the up-sweep jumps down at the upper fold, the down-sweep up at the
    lower one, both where the multi-harmonic balance puts them."""
    rom = duffing()
    w0 = 0.002
    up = frequency_sweep(rom, w0, 31.5, 34.5, 61, "up", progress=False)
    dn = frequency_sweep(rom, w0, 31.5, 34.5, 61, "down", progress=False)
    h = hysteresis(up, dn)
    jd, ju = frequency_folds(w0)
    assert h["character"] == "hardening"
    assert h["jump_down"] is not None and h["jump_up"] is not None
    # folds located by arclength continuation to ~1e-3 rad/s (tangent sign change, linear
    # interpolation), whatever the sweep step of 0.05 rad/s; RK4 at 256 steps per period adds ~1e-6
    assert h["jump_down"] == pytest.approx(jd, rel=1e-4)
    assert h["jump_up"] == pytest.approx(ju, rel=1e-4)
    assert h["width"] > 0.5
    # the jumps go the right way and land on stable orbits
    assert up.info["jump_details"][0]["kind"] == "down" and dn.info["jump_details"][0]["kind"] == "up"
    assert [d["reason"] for d in up.info["jump_details"] + dn.info["jump_details"]] == ["fold", "fold"]
    assert all(up.info["stable"]) and all(dn.info["stable"]) and not up.warnings and not dn.warnings
    # outside the hysteresis zone both sweeps agree; inside they are on different branches
    same = (up.values < ju - 0.05) | (up.values > jd + 0.05)
    dn_amp = dn.amplitude[::-1]
    assert np.allclose(up.amplitude[same], dn_amp[same], rtol=1e-8)
    inside = (up.values > ju + 0.05) & (up.values < jd - 0.05)
    assert inside.sum() >= 15 and np.all(up.amplitude[inside] > 1.5 * dn_amp[inside])


def test_softening_duffing_jumps_the_other_way():
    """gamma < 0 bends the curve left: the up-sweep jumps UP at the lower branch's fold, the
    down-sweep DOWN at the upper branch's, lower in frequency; hysteresis() says "softening" and
    both folds sit where the multi-harmonic balance puts them."""
    rom = duffing(-GAMMA)
    w0 = 0.002
    up = frequency_sweep(rom, w0, 29.5, 32.5, 61, "up", progress=False)
    dn = frequency_sweep(rom, w0, 29.5, 32.5, 61, "down", progress=False)
    h = hysteresis(up, dn)
    f_max, f_min = frequency_folds(w0, -GAMMA)
    assert h["character"] == "softening"
    assert [d["kind"] for d in up.info["jump_details"]] == ["up"]
    assert [d["kind"] for d in dn.info["jump_details"]] == ["down"]
    assert h["jump_up"] == pytest.approx(f_max, rel=1e-4) and h["jump_down"] == pytest.approx(f_min, rel=1e-4)
    assert h["width"] > 0.5


def test_duffing_force_sweep_jumps():
    """At fixed Omega above the linear resonance a hardening oscillator jumps up when w0 rises
    and down, at a smaller w0, when it falls (Fig. 7's force-response curves), at the folds of the
    multi-harmonic balance."""
    rom = duffing()
    up = force_sweep(rom, 33.2, 0.0005, 0.008, 56, "up", progress=False)
    dn = force_sweep(rom, 33.2, 0.0005, 0.008, 56, "down", progress=False)
    j_up, j_dn = force_folds(33.2, 0.002, 0.03)
    assert up.parameter == "w0" and len(up.jumps) == 1 and len(dn.jumps) == 1
    assert up.info["jump_details"][0]["kind"] == "up" and dn.info["jump_details"][0]["kind"] == "down"
    # w0 steps of 1.4e-4 m; the arclength fold location is good to ~3e-4 relative here
    assert up.jumps[0] == pytest.approx(j_up, rel=1e-3)
    assert dn.jumps[0] == pytest.approx(j_dn, rel=1e-3)
    assert dn.jumps[0] < up.jumps[0]


def test_linear_sweep_has_no_jump_and_matches_the_frequency_response(tbeam_case):
    from gmm.linear import frequency_response
    from gmm.models import build_rom
    from gmm.modes import modes_from_case

    rom = build_rom(tbeam_case, "LINEAR", 3)
    s = frequency_sweep(rom, 0.0008, 31.8, 32.4, 25, "up", progress=False)
    ref = np.abs(frequency_response(modes_from_case(tbeam_case, 3), tbeam_case.damping.c, s.values, 0.0008))
    assert not s.jumps
    assert np.allclose(s.amplitude, ref, rtol=1e-5)


def test_hardening_tbeam_sweep_has_jumps(tbeam_case):
    """The T-beam ROMs harden near the first resonance (LAGRANGE at w0 = 0.0012 m; the CNDM already
    at 0.0008 m): up-sweep jumps down at a higher frequency than the down-sweep jumps up.

    The hysteresis zones are narrow (an arclength trace of the whole curve puts the folds at
    32.0796 / 32.1366 rad/s for LAGRANGE and 32.1435 / 32.1770 rad/s for the CNDM), narrower than
    three sweep steps of 0.02 rad/s: a sweep that let Newton converge to whatever stable orbit is
    nearby would step across the lower fold onto the upper branch and miss the jump."""
    from gmm.dynamics import rom_response
    from gmm.models import build_rom

    cases = [("LAGRANGE", 0.0012, (32.0796, 32.1366)), ("CNDM", 0.0008, (32.1435, 32.1770))]
    for model, w0, (fold_lo, fold_hi) in cases:
        rom = build_rom(tbeam_case, model, 4)
        up = frequency_sweep(rom, w0, 31.96, 32.3, 18, "up", progress=False)
        dn = frequency_sweep(rom, w0, 31.96, 32.3, 18, "down", progress=False)
        h = hysteresis(up, dn)
        assert h["character"] == "hardening", model
        assert h["jump_down"] is not None and h["jump_up"] is not None, model
        assert h["jump_down"] > h["jump_up"] > rom.omega[0] - 0.01, model
        assert h["jump_down"] == pytest.approx(fold_hi, abs=2e-4), model
        assert h["jump_up"] == pytest.approx(fold_lo, abs=2e-4), model
        assert up.info["jump_details"][0]["amplitude_after"] < up.info["jump_details"][0]["amplitude_before"]
        assert dn.info["jump_details"][0]["amplitude_after"] > dn.info["jump_details"][0]["amplitude_before"]
        assert {d["reason"] for d in up.info["jump_details"] + dn.info["jump_details"]} == {"fold"}, model
        # inside the zone two stable orbits coexist: the up-sweep's (upper branch) and the down-sweep's
        k = int(np.argmin(np.abs(up.values - 0.5 * (fold_lo + fold_hi))))
        kd = len(dn.values) - 1 - k
        assert dn.values[kd] == up.values[k]
        assert up.info["stable"][k] and dn.info["stable"][kd]
        assert up.amplitude[k] > 1.3 * dn.amplitude[kd], model
    # the upper orbit is an attractor: time integration from a perturbed state returns to it
    x = np.array(up.info["x0"][k])
    n = rom.n
    T = 2 * np.pi / up.values[k]
    r = rom_response(rom, up.values[k], w0, q0=0.99 * x[:n], qd0=0.99 * x[n:], method="transient",
                     max_time=600 * T, steady_tol=1e-12)
    # the 1 % perturbation decays like |Floquet multiplier|^600 ~ 0.995^600 ~ 0.05
    assert r.amplitude == pytest.approx(up.amplitude[k], rel=1e-3)


def test_sweep_result_round_trip():
    from validate.results import SweepResult

    s = frequency_sweep(duffing(), 0.002, 31.5, 33.0, 8, "down", progress=False)
    back = SweepResult.from_dict(s.to_dict())
    assert back.direction == "down" and back.values[0] > back.values[-1]
    assert np.array_equal(back.amplitude, s.amplitude) and back.jumps == s.jumps


@pytest.mark.slow
def test_mode_count_study_cndm(tbeam_case):
    """Figs. 4/5: n = 1..6 modes, w0 = 0.0008 m (the slow full study; see gmm.sweep.mode_count_study)."""
    from gmm.sweep import mode_count_study

    out = mode_count_study(tbeam_case, "LAGRANGE", (1, 2, 3, 4, 5, 6), w0=0.0008, lo=31.5, hi=33.5, points=60,
                           progress=False)
    peaks = [out[n]["linear_peak"][0] for n in out]
    assert np.ptp(peaks) < 1e-3
    assert all(len(out[n]["up"].values) == 60 for n in out)


# --------------------------------------------------------------------------- gmmval rom-sweep


def test_cli_rom_sweep_json_reports_jumps(capsys, monkeypatch):
    """--json: both sweeps, the jump frequencies and the hysteresis loop (CNDM, 4 modes, w0 =
    0.0008 m, a window around its loop 32.1435..32.1770 rad/s); on a terminal the progress bar
    goes to stderr (in a pipe or a log there is none)."""
    import json
    import sys

    from validate.cli import main

    from .conftest import TBEAM

    argv = ["rom-sweep", str(TBEAM), "--model", "CNDM", "--modes", "4", "--w0", "0.0008",
            "--omega-range", "32.12", "32.20", "--points", "5", "--json"]
    assert main(argv) == 0
    assert capsys.readouterr().err == ""                                  # not a terminal: no bar
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(argv) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    h = out["hysteresis"]
    assert h["character"] == "hardening"
    assert h["jump_down"] == pytest.approx(32.1770, abs=2e-4) and h["jump_up"] == pytest.approx(32.1435, abs=2e-4)
    assert out["jumps"]["up"] == [h["jump_down"]] and out["jumps"]["down"] == [h["jump_up"]]
    assert len(out["sweeps"]["up"]["values"]) == 5 and out["credible"] and not out["warnings"]
    assert "sweep up" in cap.err and "pt" in cap.err                      # tqdm progress bar


def test_cli_rom_sweep_csv_and_text(tmp_path, capsys):
    import pandas as pd

    from validate.cli import main

    from .conftest import TBEAM

    path = tmp_path / "sweep.csv"
    assert main(["rom-sweep", str(TBEAM), "--model", "LINEAR", "--modes", "2", "--w0", "0.0008",
                 "--omega-range", "31.8", "32.4", "--points", "4", "--csv", str(path), "--no-progress"]) == 0
    df = pd.read_csv(path)
    assert list(df["direction"]) == ["up"] * 4 + ["down"] * 4
    assert {"omega", "amplitude", "mean", "stable", "max_slope", "how"} <= set(df.columns)
    assert [p.name for p in tmp_path.iterdir()] == ["sweep.csv"]           # no temporary left behind
    text = capsys.readouterr().out
    assert "up-sweep: no jump" in text and "hysteresis: none (no jump either way)" in text


@pytest.mark.parametrize("argv, needle", [
    (["--omega-range", "33", "32", "--points", "5"], "--omega-range 33 32: expected 0 < LO < HI"),
    (["--omega-range", "32", "33", "--points", "1"], "--points 1: expected at least 2 points"),
    (["--omega-range", "32", "33", "--points", "5", "--csv", "/nonexistent/dir/x.csv"], "does not exist"),
    (["--omega-range", "32", "33", "--points", "5", "--direction", "sideways"], "argument --direction: invalid choice"),
    (["--omega-range", "32", "33", "--points", "5", "--json", "--csv", "x.csv"], "not allowed with argument"),
])
def test_cli_rom_sweep_bad_input(capsys, argv, needle):
    """Bad input: exit 2 and one line on stderr naming the option, the value and what was expected."""
    from validate.cli import main

    from .conftest import TBEAM

    try:
        rc = main(["rom-sweep", str(TBEAM), "--model", "LINEAR", "--w0", "0.0008"] + argv)
    except SystemExit as exc:                                              # argparse's own errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_cli_bench_reports_wall_time(monkeypatch, capsys):
    """gmmval bench times the reference sweep (here shortened to 4 points off resonance so the
    default run stays quick; the full 100-point figure is printed by `gmmval bench`) and reports the jumps."""
    import json

    from validate.cli import main
    from validate.commands import bench

    for key, value in {"points": 4, "lo": 32.4, "hi": 32.7}.items():
        monkeypatch.setitem(bench.BENCH, key, value)
    assert main(["bench", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "CNDM" and out["modes"] == 4 and out["points"] == 4 and not out["note"]
    assert 0 < out["cpu_time_s"] and 0 < out["wall_time_s"] < out["target_s"]
    assert out["jumps"] == {"up": [], "down": []} and out["hysteresis"]["character"] == "no jump"


def test_cli_force_response_curve(capsys):
    """--omega W --w0-range LO HI: a force-response curve (Fig. 7); for the linear model the
    amplitude is w0 |H(Omega)| of gmm.linear.frequency_response at every point; mixing the two
    kinds of sweep is one-line user error."""
    import json

    from gmm.linear import frequency_response
    from gmm.modes import modes_from_case
    from validate.case import load_case
    from validate.cli import main

    from .conftest import TBEAM

    assert main(["rom-sweep", str(TBEAM), "--model", "LINEAR", "--modes", "3", "--omega", "32.2",
                 "--w0-range", "0.0002", "0.001", "--points", "5", "--direction", "up", "--json", "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    up = out["sweeps"]["up"]
    assert out["parameter"] == "w0" and up["parameter"] == "w0" and out["jumps"] == {"up": []}
    case = load_case(TBEAM)
    H = abs(frequency_response(modes_from_case(case, 3), case.damping.c, 32.2, 1.0)[0])
    assert np.allclose(np.array(up["amplitude"]), H * np.array(up["values"]), rtol=1e-5)
    rc = main(["rom-sweep", str(TBEAM), "--model", "LINEAR", "--omega", "32.2", "--w0", "0.001",
               "--w0-range", "0.0002", "0.001", "--points", "5"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--w0-range" in err
