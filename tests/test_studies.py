"""The ROM studies (gmm.studies): small-amplitude agreement of CNDM, CNDM+shift, INDM and
the Lagrangian model with the scaling of their differences in w0, and the paper's section 6 findings
reproduced or refuted (spectra, jumps, mode count). The numbers are printed by ``gmmval study``;
gmm/paper_form.md quotes them."""
import json

import numpy as np
import pytest

from gmm.models import build_rom
from gmm.studies import (amplitude_scaling, fit_exponent, frequency_response, spectrum_study,
                              steady_amplitude_by_modes, sweep_jumps)

W0 = 0.0008          # the paper's base amplitude (Figs. 5, 9a, 10-12), m


@pytest.fixture(scope="module")
def settings(tbeam_case):
    return tbeam_case.rom


def test_fit_exponent_recovers_a_power_law():
    x = np.geomspace(1e-5, 1e-3, 5)
    assert fit_exponent(x, 3.0 * x**2.5) == pytest.approx(2.5, abs=1e-12)


# ----------------------------------------------------------------------------- small amplitude


@pytest.fixture(scope="module")
def scaling(tbeam_case):
    return amplitude_scaling(tbeam_case, w0_values=(1e-5, 4e-5, 1.6e-4))


def test_models_agree_at_small_amplitude_with_w0_squared_differences(scaling):
    """All models share the linear part exactly (test_paperform), so their steady amplitudes at
    Omega = 32.34 agree as w0 -> 0 and differ at relative order w0^2 (the first correction of the
    1 x Omega amplitude by quadratic and cubic terms). Fitted exponent 2 within 0.05 (the three w0
    values span 1.2 decades and stay far below the jump regime, where the expansion in w0 breaks
    down); at w0 = 1e-5 m the models agree to < 1e-5."""
    assert scaling["all_converged"]
    for m, d in scaling["models"].items():
        assert d["exponent_amplitude"] == pytest.approx(2.0, abs=0.05), m
        assert d["rel_amplitude"][0] < 1e-5, m


def test_quadratic_terms_differ_at_leading_order(scaling):
    """The mean offset (0 x Omega) is purely quadratic (~w0^2): its relative difference to the
    Lagrangian model stays constant as w0 -> 0 (exponent 0 within 0.05), at an O(1) share: the
    CNDM and the Lagrangian model share only the linear order. The CNDM and CNDM+shift have the same
    mean (the shift's inertia term is a time derivative), ~50 % off; the INDM is ~4x further off."""
    d = scaling["models"]
    for m in d:
        assert d[m]["exponent_mean"] == pytest.approx(0.0, abs=0.05), m
        assert d[m]["rel_mean"][0] > 0.2, m
    assert d["CNDM"]["rel_mean"][0] == pytest.approx(d["CNDM+shift"]["rel_mean"][0], rel=0.01)
    assert d["INDM"]["rel_mean"][0] > 3 * d["CNDM"]["rel_mean"][0]


def test_small_amplitude_nonlinear_coefficients(scaling):
    """(A / A_linear - 1) / w0^2 at Omega = 32.34 (above the resonance 32.06): positive = the
    response curve bends towards higher frequency. The paper's CNDM bends up (hardening); the
    Lagrangian model, the CNDM+shift and the INDM bend down. Restoring the inertia of the junction
    shift alone flips the CNDM's sign; the remaining CNDM+shift vs LAGRANGE gap is the truncation
    term eps (m23 - |g|^2) ws'' (paper_form.md section 6)."""
    k = scaling["nonlinear_coefficient"]
    assert k["CNDM"] > 0
    assert k["LAGRANGE"] < 0 and k["CNDM+shift"] < 0 and k["INDM"] < 0
    assert abs(k["INDM"]) > 2 * abs(k["LAGRANGE"])


# ----------------------------------------------------------------------------- spectra (Figs. 10-12)


@pytest.fixture(scope="module")
def spectra(tbeam_case):
    return spectrum_study(tbeam_case, models=("CNDM", "INDM"))


@pytest.mark.parametrize("model", ["CNDM", "INDM"])
def test_spectra_peaks(spectra, model):
    """Omega = 32.34, w0 = 0.0008, 4 modes, response phi2(l2).q as the paper plots it. With both and
    with quadratic-only terms: peaks at 0, 1, 2, 3 x Omega (each > 1e-5 of the 1 x peak). Cubic only:
    the equations are odd in (q, ws), so the orbit has the half-period symmetry q(t + T/2) = -q(t)
    and the even harmonics vanish (< 1e-10, round-off), 3 x Omega stays (> 1e-4). Each orbit is
    stable and of period 1 (one Poincare point)."""
    d = spectra[model]
    for terms in ("both", "quadratic"):
        rel = d[terms]["paper_output"]["relative"]
        assert min(rel[0], rel[2], rel[3]) > 1e-5, terms
    rel = d["cubic"]["paper_output"]["relative"]
    assert rel[0] < 1e-10 and rel[2] < 1e-10 and rel[3] > 1e-4
    # the physical response (with the junction shift u1(l1), quadratic in q) has even harmonics anyway
    assert d["cubic"]["physical_output"]["relative"][2] > 1e-3
    for terms in ("both", "quadratic", "cubic"):
        e = d[terms]["paper_output"]
        assert e["stable"] and e["poincare_spread"] < 1e-9


# ----------------------------------------------------------------------------- jumps (Figs. 8, 9)


@pytest.fixture(scope="module")
def jumps(tbeam_case, settings):
    """4 modes, w0 = 0.0008, up and down sweeps over windows that contain each model's loop. Jump
    frequencies are those of the fold of the followed branch (gmm.sweep), independent of the step
    (the 241-point sweep of `gmmval study --only jumps` gives the same folds to 1e-4 rad/s)."""
    windows = {"CNDM": (32.0, 32.3, 16), "INDM": (31.5, 32.05, 23), "LAGRANGE": (31.9, 32.2, 16)}
    return {m: frequency_response(build_rom(tbeam_case, m, 4), W0, *w, settings) for m, w in windows.items()}


def test_cndm_hardening_indm_softening(jumps):
    """The paper: hardening jumps in both models. Found: the CNDM's loop is hardening (up-sweep
    drops at the upper fold, down-sweep rises at the lower one), the INDM's softening, both well
    outside the linear half-power band (~0.05 rad/s) of the resonance 32.06 rad/s."""
    c, i = jumps["CNDM"], jumps["INDM"]
    assert c["character"] == "hardening" and i["character"] == "softening"
    assert c["low"] > 32.10 and i["high"] < 32.0


def test_cndm_jumps_higher_but_narrower_than_indm(jumps):
    """The paper: the CNDM jumps at a higher frequency than the INDM (reproduced: both CNDM jumps lie
    above both INDM jumps) with a wider hysteresis zone (refuted: the INDM's loop is ~10x wider)."""
    c, i = jumps["CNDM"], jumps["INDM"]
    assert c["low"] > i["high"]
    assert i["width"] > 5 * c["width"]


def test_lagrange_has_no_jump_at_w0_0008(jumps):
    """The energy-consistent model does not jump at w0 = 0.0008 m (4 modes): no fold on either
    sweep, the up and the down sweep pass through the same orbits (no hysteresis: amplitudes equal
    to the shooting tolerance), and its peak stays within 0.03 rad/s of the linear one."""
    lag = jumps["LAGRANGE"]
    assert lag["character"] == "no jump" and not lag["jumps"]
    up, down = lag["up"], lag["down"]
    assert np.allclose(up.values, down.values[::-1])
    assert np.abs(up.amplitude - down.amplitude[::-1]).max() < 1e-6 * up.amplitude.max()
    assert abs(lag["peak_omega"] - 32.063) < 0.03


def test_sweep_jumps_classifies_both_bends():
    """sweep_jumps on synthetic sweep records: hardening and softening loops, widths."""
    class S:
        def __init__(self, details):
            self.info = {"jump_details": [{"at": a, "kind": k} for a, k in details]}
            self.jumps = tuple(a for a, _ in details)

    h = sweep_jumps(S([(32.18, "down")]), S([(32.14, "up")]))
    assert h["character"] == "hardening" and h["width"] == pytest.approx(0.04)
    s = sweep_jumps(S([(31.94, "up")]), S([(31.61, "down")]))
    assert s["character"] == "softening" and s["high"] == 31.94 and s["width"] == pytest.approx(0.33)
    assert sweep_jumps(S([]), S([]))["character"] == "no jump"


# ----------------------------------------------------------------------------- mode count (Figs. 4, 5)


@pytest.fixture(scope="module")
def by_modes(tbeam_case):
    return steady_amplitude_by_modes(tbeam_case, models=("LINEAR", "LAGRANGE", "CNDM", "INDM"), n_values=(2, 3, 4))


def test_linear_model_barely_changes_from_3_to_4_modes(by_modes):
    """Linear frequency response at Omega = 32.0, w0 = 0.0008: 0.055271 m (3 modes) vs 0.055269 m (4):
    a 4e-5 relative change, not the 'sudden increase' the paper reports. The ROM's linear orbit
    (RK4 shooting) reproduces the exact frequency response within 1e-4."""
    ex = by_modes["exact_linear"]
    assert ex[3] == pytest.approx(0.055271, abs=1e-6) and ex[4] == pytest.approx(0.055269, abs=1e-6)
    for n in (2, 3, 4):
        assert by_modes["LINEAR"][n]["amplitude"] == pytest.approx(ex[n], rel=1e-4)


def test_nonlinear_models_change_from_2_to_3_not_from_3_to_4(by_modes):
    """The nonlinear models at the same point: 3 -> 4 modes changes the amplitude by < 3 % (CNDM 1.7 %,
    INDM 0.3 %, LAGRANGE 0.05 %); the marked change comes from 2 -> 3 modes (mode 3, the horizontal
    swing of beams 2 and 3, carries 38 % of their horizontal participation |g|^2 / m23): at least 10x
    the 3 -> 4 change for every nonlinear model (CNDM -49 %, INDM -13 %, LAGRANGE +5 %)."""
    for m in ("LAGRANGE", "CNDM", "INDM"):
        a2, a3, a4 = (by_modes[m][n]["amplitude"] for n in (2, 3, 4))
        assert all(by_modes[m][n]["stable"] for n in (2, 3, 4)), m
        assert abs(a4 / a3 - 1) < 0.03, m
        assert abs(a3 / a2 - 1) > 10 * abs(a4 / a3 - 1), m
    assert abs(by_modes["CNDM"][3]["amplitude"] / by_modes["CNDM"][2]["amplitude"] - 1) > 0.3


def test_fig7_pairings_do_not_jump_up_to_w0_0016(tbeam_case, settings):
    """Fig. 7 shows force-response jumps of the INDM at Omega = 32.15 and of the CNDM at 32.66 rad/s.
    With 4 modes neither jumps for w0 <= 0.0016 m (twice the paper's largest w0): the INDM softens,
    so 32.15 lies on the far side of its resonance, and the CNDM's hardening loop ends near 32.18
    at w0 = 0.0008 and reaches 32.25 only with 6 modes. Up and down sweeps coincide; the responses
    stay small (< 60 mm, slopes < 0.2 rad), far from the credibility limit."""
    from gmm.sweep import force_sweep

    for model, om in (("INDM", 32.15), ("CNDM", 32.66)):
        rom = build_rom(tbeam_case, model, 4)
        up = force_sweep(rom, om, 0.0001, 0.0016, 16, "up", settings=settings, progress=False)
        down = force_sweep(rom, om, 0.0001, 0.0016, 16, "down", settings=settings, progress=False)
        assert sweep_jumps(up, down)["character"] == "no jump" and not up.jumps and not down.jumps, model
        assert np.abs(up.amplitude - down.amplitude[::-1]).max() < 1e-6 * up.amplitude.max(), model
        assert up.amplitude.max() < 0.06 and max(up.info["max_slope"]) < 0.2, model


# ----------------------------------------------------------------------------- CLI


def test_study_command_prints_and_caches(tmp_path, capsys):
    from validate.cli import main

    from .conftest import TBEAM

    args = ["study", str(TBEAM), "--only", "residuals", "--cache", str(tmp_path), "--no-progress",
            ]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "CNDM+shift - predicted" in first and "|g|^2/m23" in first
    assert list((tmp_path / "study").glob("*.entry"))
    assert main(args) == 0                      # from the cache: the same table
    assert capsys.readouterr().out == first
    assert main([*args, "--json"]) == 0         # the same results as one JSON document
    doc = json.loads(capsys.readouterr().out)
    assert list(doc) == ["residuals"]


def test_study_command_rejects_a_slewing_case(capsys):
    from pathlib import Path

    from validate.cli import main

    case = Path(__file__).resolve().parents[1] / "cases" / "slewing_balthazar_null.toml"
    assert main(["study", str(case), "--only", "residuals", "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert "T-beam case" in err and len(err.strip().splitlines()) == 1


# ----------------------------------------------------------------------------- slow: the full studies


@pytest.mark.slow
def test_mode_count_sweeps_and_convergence(tbeam_case):
    """Figs. 4, 5 (n = 1..6, w0 = 0.0008): the linear resonance stays at 32.06 rad/s for every n;
    from n = 3 on the character of each nonlinear model's response curve no longer changes."""
    from gmm.studies import mode_count_study

    r = mode_count_study(tbeam_case, progress=False)
    om = [r["LINEAR"][n]["peak_omega"] for n in range(1, 7)]
    assert np.ptp(om) < 0.005
    for m in ("CNDM", "INDM", "LAGRANGE"):
        assert len({r[m][n]["character"] for n in (3, 4, 5, 6)}) == 1, m
