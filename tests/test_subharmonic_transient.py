"""The period doubling of the L-frame tuned to omega_2 = 2 omega_1 (cases/lframe_2to1.toml) in the
time domain: corotational FE transients at Omega = omega_2 from rest with a small mode-1 seed.

Above the threshold w0* (tests/test_lframe_2to1.py) the seed grows at the Floquet exponent of the
Omega-periodic orbit, mode 2 saturates and the tip's spectrum gets a line at Omega / 2 (mode 1),
the FE harmonic balance's period-2 orbit; below it the seed dies out and the line with it. The
amplitudes are read by :func:`validate.signals.spectrum` over whole pairs of periods.
"""
import numpy as np
import pytest

from fem.corotational.frc import FeHbSettings, case_model, orbit, period_doubling
from fem.corotational.hb import FeHbSystem, hill_exponents, tip_coefficients
from gmm.models import build_rom
from gmm.multiple_scales import subharmonic_threshold
from validate import fourier
from validate.cache import Cache
from validate.continuation import Factor
from validate.case import load_case
from validate.runs import Runs
from validate.signals import spectrum

from .conftest import ROOT

CASE = ROOT / "cases" / "lframe_2to1.toml"
#: generalized coordinate of the mode-1 seed: a tip displacement of 5.6 um, 0.7 % of the saturated
#: Omega / 2 component at 4 w0* and 9 times the one the start from rest excites by itself there
SEED = 1e-6
#: spectral window: 20 periods, Omega / 2 on bin 10 and Omega on bin 20
WINDOW = 20


def test_spectrum_reads_the_lines_of_a_period_two_signal():
    """A mean and cosines at Omega / 2, Omega and 2 Omega on a grid of 64 steps per period: each
    amplitude on its bin to round-off and nothing between them, over 2 and 6 periods alike (the
    record starts mid-period: only the last periods count)."""
    omega, m = 71.4, 64
    t = np.arange(21 * m + 17) * (2 * np.pi / omega / m)
    lines = {0.5: 3e-4, 1.0: 1.5e-4, 2.0: 2e-6}
    y = 1e-5 + sum(a * np.cos(k * omega * t + k) for k, a in lines.items())
    for periods in (2, 6):
        w, amp = spectrum(t, y, omega, periods)
        assert len(w) == periods * m // 2 + 1 and w[1] == pytest.approx(omega / periods, rel=1e-12)
        bins = {int(round(k * periods)): a for k, a in lines.items()} | {0: 1e-5}
        expect = np.zeros(len(w))
        expect[list(bins)] = list(bins.values())
        assert np.max(np.abs(amp - expect)) < 1e-15
    for bad in (3, 0, 2.5):
        with pytest.raises(ValueError):
            spectrum(t, y, omega, bad)
    with pytest.raises(ValueError):
        spectrum(t, y, omega, 24)                      # longer than the record


@pytest.fixture(scope="module")
def lframe():
    """The case, Omega = omega_2, the threshold w0* (multiple scales) and the FE's HB system on
    harmonics of Omega / 2."""
    case = load_case(CASE)
    rom = build_rom(case, "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    model = case_model(case)
    return case, omega, subharmonic_threshold(rom, omega).w0, model, FeHbSystem(model, 8, nu=2)


def _period_one(lframe, w0):
    """The FE HB's Omega-periodic orbit at w0: its tip Omega amplitude and its largest Floquet
    exponent against a perturbation at Omega / 2 (1/s)."""
    _, omega, _, model, s2 = lframe
    c = fourier.embed(orbit(model, omega, w0, FeHbSettings(harmonics=4)).c, 2)
    lam = hill_exponents(s2, omega, Factor(s2.evaluate(s2.unknowns(c), omega, w0).J))
    tc = tip_coefficients(model, c)
    return float(np.hypot(tc[3], tc[4])), float(np.max(lam.real))


def _run(lframe, tmp_path, factor_w0, periods, steps_per_period):
    """The seeded FE transient at factor_w0 w0* over whole periods, on a step that divides T, read
    as its spectrum (validate.runs.SeededSpectrum)."""
    case, omega, w0, *_ = lframe
    T = 2 * np.pi / omega
    runs = Runs(case, Cache(tmp_path, enabled=False))
    job = runs.fe_seeded_job(omega, factor_w0 * w0, [SEED], periods, n_modes=4, window=WINDOW,
                             overrides={"element": "corotational", "time_step": T / steps_per_period})
    return runs.resolve(job)


def _lines(r, windows_back: int = 0):
    """Tip amplitudes at Omega / 2 and Omega over the WINDOW periods that end ``windows_back``
    windows before the end of the run."""
    env = r["envelope"]
    k = len(env["t"]) - 1 - windows_back
    return env["half"][k], env["one"][k]


def test_the_seed_grows_at_the_floquet_exponent_above_the_threshold_and_decays_below(lframe, tmp_path):
    """From rest, mode 2 builds up at its modal damping (~70 s to 3/4 of its orbit at 4 w0*), and
    the mode-1 seed grows or decays at the Floquet exponent of the period-1 orbit mode 2 has
    reached: at 4 w0* its growth rate over 120 periods (10.6 s) ending at 100 s is the FE HB's
    exponent at the w0 whose orbit has the record's Omega amplitude within 1 % (measured 0.04 %:
    mode 2 changes by ~0.5 %/s against the seed's 5 %/s growth, and the reading is quasi-static),
    and below the settled orbit's 0.080 1/s. At w0* / 2 every exponent is negative and the seed
    decays (to 0.3 in 50 s). 176 steps per period: the rate is read against the record's own
    Omega amplitude, which carries the step's detuning (at 352 the same agreement, 0.01 %)."""
    _, _, w0, *_ = lframe
    above = _run(lframe, tmp_path, 4.0, 1140, 176)
    assert above["ended"] == "max_time" and above["start"] == "rest + mode-1 seed"
    (h1, f1), (h2, f2) = _lines(above, 6), _lines(above)
    rate = np.log(h2 / h1) / (6 * WINDOW * 2 * np.pi / above["omega"])
    full, settled_rate = _period_one(lframe, 4 * w0)
    _, quasi_static = _period_one(lframe, 4 * w0 * np.sqrt(f1 * f2) / full)
    assert rate == pytest.approx(quasi_static, rel=1e-2) and 0 < rate < settled_rate
    below = _run(lframe, tmp_path, 0.5, 570, 176)
    assert _lines(below)[0] < 0.5 * _lines(below, 570 // WINDOW - 1)[0] and _period_one(lframe, 0.5 * w0)[1] < 0


def _fe_period_two(lframe, f):
    """Tip amplitudes at Omega / 2 and Omega of the FE HB's period-2 orbit at f w0*: on the branch
    switched onto at the period doubling of the force-response curve
    (fem.corotational.frc.period_doubling)."""
    _, omega, w0, model, _ = lframe
    (branch,) = period_doubling(model, "w0", omega, (0.5 * w0, 1.25 * f * w0),
                                settings=FeHbSettings(harmonics=4, audit=False)).period_2
    return np.array([np.interp(f * w0, branch.values, branch.info["components"][k]) for k in ("half", "one")])


@pytest.mark.slow
def test_the_omega_half_line_is_the_period_two_orbits_above_the_threshold_and_absent_below(lframe, tmp_path):
    """At 4 w0*, 12500 periods (1100 s) at T / 352 (the case's 2.5e-4 s made a divisor of T): the
    seed grows, overshoots to twice its final size at ~175 s and settles through a beat that
    decays at the period-2 orbit's slowest exponent (-0.0073 1/s), to +-0.1 % at the end. The
    tip's Omega / 2 and Omega lines (mode 1 at Omega / 2, mode 2 saturated at a quarter of its
    period-1 value) are then the FE HB's period-2 orbit within 1.5 % and 1 % (measured +0.92 %,
    +0.48 %): the integrator's O(h^2) frequency error detunes the 2:1 resonance, whose
    saturated amplitudes depend on the detuning. At T / 176 (800 s) the differences are four
    times that (second order; measured +3.3 %, +2.1 %), and the Richardson extrapolation of the
    two is the HB's within 0.3 % (measured +0.12 %, -0.06 %). The steady-state judge never stops
    the runs: the Omega / 2 content alternates the per-period Omega coefficients it fits. At w0* /
    2 (220 s) the seed's line, 7 % of the settled Omega line at the start, is below 0.5 % of it
    (measured 0.17 %)."""
    ref = _fe_period_two(lframe, 4.0)
    fine, coarse = _run(lframe, tmp_path, 4.0, 12500, 352), _run(lframe, tmp_path, 4.0, 9100, 176)
    assert fine["ended"] == coarse["ended"] == "max_time"
    err_fine, err_coarse = np.array(_lines(fine)) / ref - 1, np.array(_lines(coarse)) / ref - 1
    assert abs(err_fine[0]) < 1.5e-2 and abs(err_fine[1]) < 1e-2
    assert np.all((err_coarse / err_fine > 3) & (err_coarse / err_fine < 5.5))
    assert np.max(np.abs((4 * err_fine - err_coarse) / 3)) < 3e-3
    below = _run(lframe, tmp_path, 0.5, 2500, 352)
    half, full = _lines(below)
    assert below["ended"] == "max_time" and half < 5e-3 * full
