"""The L-shaped beam-mass structure tuned to a 2:1 internal resonance (cases/lframe_2to1.toml):
the GMM's omega_2 / omega_1 is 2 to 0.2 %, the FE model agrees, the detuned variant of its
comments is 2.05, and its vertical base motion drives mode 2 (the one excited near omega_2)."""
import numpy as np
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


def _rom_branches(rom, parameter, fixed, lo, hi):
    """The ROM's Omega-periodic curve on the Omega / 2 basis and the period-2 branches switched
    onto at its period doublings (validate.continuation.subharmonic_branches): curves of HbPoint."""
    from gmm import hb
    from gmm.hb_continuation import RomProblem, trace
    from validate import continuation as cn

    om, w0 = (lo, fixed) if parameter == "omega" else (fixed, lo)
    curve = trace(rom, parameter, fixed, lo, hi, c0=fourier.embed(hb.solve(rom, om, w0).c, 2), nu=2)
    return curve, cn.subharmonic_branches(RomProblem(rom, parameter, fixed, hi - lo, None, nu=2), curve, (lo, hi))


def _q(p, mode):
    """Amplitude of a period-2 orbit's modal coordinate at Omega / 2 (mode 0) or Omega (mode 1)."""
    import numpy as np

    k = 1 if mode == 0 else 3
    return float(np.hypot(p.c[k, mode], p.c[k + 1, mode]))


def test_period_doubled_orbit_saturates_mode_2():
    """Above the threshold, at Omega = omega_2: the period-2 orbit by harmonic balance on
    harmonics of Omega / 2 (gmm.hb, nu = 2), reached by branch switching at the period doubling
    (the null vector of the Jacobian there, validate.continuation.switch_branch). Mode 2
    saturates: while w0 goes from 2 to 8 times the threshold, its amplitude stays at the
    multiple-scales threshold value 5.559e-5 within 0.3 % (measured -0.06, -0.11, -0.21 %: the
    next order of the expansion grows with the forcing), while mode 1 at Omega / 2 grows; the
    period-2 orbit is stable and the period-1 orbit, judged on the same basis, is not. The ROM's
    own time integration from the period-2 state stays on it."""
    import numpy as np

    from gmm import hb
    from gmm.dynamics import rom_response
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    _, (branch,) = _rom_branches(rom, "w0", omega, 0.5 * th.w0, 10 * th.w0)
    mode1 = []
    for f in (2.0, 4.0, 8.0):
        w0 = f * th.w0
        near = min(branch.points, key=lambda p: abs(p.w0 - w0))
        c, ok, *_ = hb.newton(rom, near.c, omega, w0, nu=2)
        assert ok
        assert _q(hb.HbPoint(omega, w0, c, ok, 0, 0), 1) == pytest.approx(th.amplitude_j, rel=3e-3)   # saturated
        mode1.append(np.hypot(c[1, 0], c[2, 0]))
        lam, _ = hb.hill(rom, c, omega, w0, nu=2)
        assert np.max(np.abs(np.exp(lam * 4 * np.pi / omega))) < 1                           # stable
        c1, ok, *_ = hb.newton(rom, hb.linear_coefficients(rom, omega, w0, 4), omega, w0)
        lam1, _ = hb.hill(rom, fourier.embed(c1, 2), omega, w0, nu=2)
        assert np.max(np.abs(np.exp(lam1 * 4 * np.pi / omega))) > 1                          # unstable
    assert mode1[0] > 0.5 * th.amplitude_j and mode1[0] < mode1[1] < mode1[2]
    x = hb.state_at(c, omega / 2)                          # the last one, at t = 0
    tr = rom_response(rom, omega, w0, q0=x[:rom.n], qd0=x[rom.n:], method="transient", max_time=200 * 2 * np.pi / omega)
    tip = tr.channels["tip"]                               # its last 4 periods: two of the period-2 orbit
    assert 0.5 * (tip.max() - tip.min()) == pytest.approx(hb.tip_amplitude(rom, c)[0], rel=1e-3)


def test_force_response_on_the_period_two_branch_shows_saturation():
    """The force-response curve at Omega = omega_2 on the Omega / 2 basis: the Omega-periodic
    orbit loses stability by period doubling at the multiple-scales threshold (within 1e-3) and
    stays Omega-periodic past it (its Omega / 2 rows zero: the trace does not slip onto the new
    branch); the period-2 branch switched onto there starts at it, is stable up to ten times the
    threshold, mode 2 stays within 0.3 % of its threshold amplitude (the saturation) and mode 1
    grows monotonically from 0."""
    import numpy as np

    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    curve, branches = _rom_branches(rom, "w0", omega, 0.5 * th.w0, 10 * th.w0)
    (pd,) = [b for b in curve.bifurcations if b["kind"] == "period-doubling"]
    assert pd["at"] == pytest.approx(th.w0, rel=1e-3)
    assert max(np.linalg.norm(fourier.subharmonic(p.c, 2)) / np.linalg.norm(p.c) for p in curve.points) < 1e-6
    (up,) = branches
    assert up.ended == "left the range" and len(up.points) > 5 and up.points[0].w0 == pd["at"]
    q1 = np.array([_q(p, 0) for p in up.points])
    q2 = np.array([_q(p, 1) for p in up.points])
    assert all(p.stable for p in up.points[1:])
    assert np.max(np.abs(q2 / th.amplitude_j - 1)) < 3e-3 and q1[0] < 1e-3 * th.amplitude_j and np.all(np.diff(q1) > 0)


def test_the_fe_confirms_the_threshold_and_the_saturation():
    """The FE's force-response curve at Omega = omega_2 on the Omega / 2 basis
    (fem.corotational.frc.period_doubling: corotational harmonic balance, Hill's exponents on that
    basis, where the period-doubling exponent is real, not on the edge of Hill's strip), against
    the ROM's (gmm.hb_continuation.period_doubling).

    - Threshold: the FE's period doubling is the multiple-scales value within 0.1 % (measured
      +0.054 %; the ROM's harmonic balance -0.039 %: the multiple scales are first order in
      mu / omega_1 and sigma / omega_1, both ~6e-4).
    - Saturation: on the FE's period-2 branch, from 2 to 8 times the threshold, the tip's Omega
      component stays within 0.3 % (mode 2 saturated) and is the ROM's at equal w0 within 0.2 %
      (measured +0.07 %); its Omega / 2 component (mode 1) grows 2.5 times and is the ROM's
      within 0.5 % (measured +0.25 .. +0.06 %)."""
    import numpy as np

    from fem.corotational.frc import FeHbSettings, case_model
    from fem.corotational.frc import period_doubling as fe_period_doubling
    from gmm.hb_continuation import period_doubling
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    case = load_case(CASE)
    rom = build_rom(case, "LAGRANGE", n_modes=4)
    omega = rom.omega[1]
    th = subharmonic_threshold(rom, omega)
    span = (0.5 * th.w0, 8.5 * th.w0)
    fe = fe_period_doubling(case_model(case), "w0", omega, span, settings=FeHbSettings(harmonics=4, audit=False))
    ro = period_doubling(rom, "w0", omega, span)
    (pd,) = fe.bifurcations
    assert pd["w0"] == pytest.approx(th.w0, rel=1e-3) and ro.bifurcations[0]["w0"] == pytest.approx(th.w0, rel=1e-3)
    w0 = th.w0 * np.array([2.0, 2.8, 4.0, 5.6, 8.0])

    def at(curve, key):
        return np.interp(w0, curve.values, curve.info["components"][key])

    (fb,), (rb,) = fe.period_2, ro.period_2
    assert np.all(np.diff(fb.values) > 0) and np.all(fb.stable[1:])
    full, half = at(fb, "one"), at(fb, "half")
    assert np.ptp(full) / full[0] < 3e-3 and half[-1] > 2.5 * half[0]
    assert np.max(np.abs(full / at(rb, "one") - 1)) < 2e-3 and np.max(np.abs(half / at(rb, "half") - 1)) < 5e-3


def test_the_period_two_branch_spans_the_band_between_the_period_doublings():
    """At w0 = twice the threshold, in Omega: the ROM's Omega-periodic curve has two
    period-doubling points (71.38403 and 71.43435 rad/s), the band where the multiple-scales
    condition holds (its edges within 1e-4 rad/s, measured 1e-5); the period-2 branch switched
    onto at the lower one spans the band and comes back to the Omega-periodic curve at the upper
    one (mode 1 through 0 there), where the continuation ends it (it would go on as its own
    image shifted by one period), and it is not traced again from there."""
    import numpy as np
    from scipy.optimize import brentq

    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold
    from validate import continuation as cn

    rom = build_rom(load_case(CASE), "LAGRANGE", n_modes=4)
    w2 = rom.omega[1]
    th = subharmonic_threshold(rom, w2)
    w0 = 2 * th.w0
    curve, branches = _rom_branches(rom, "omega", w0, w2 - 0.3, w2 + 0.3)
    pd = sorted(b["at"] for b in curve.bifurcations if b["kind"] == "period-doubling")
    assert len(pd) == 2 and pd[0] < w2 < pd[1]
    edges = [brentq(lambda om: subharmonic_threshold(rom, om).w0 - w0, a, b)
             for a, b in ((w2 - 0.3, w2), (w2, w2 + 0.3))]
    assert np.allclose(pd, edges, atol=1e-4)
    (branch,) = branches
    assert branch.ended == cn.BACK_ON_PERIOD_ONE
    assert (branch.points[0].omega, branch.points[-1].omega) == (pd[0], pd[1])
    assert max(_q(p, 0) for p in branch.points) > th.amplitude_j > max(_q(branch.points[k], 0) for k in (0, -1)) * 1e3


@pytest.mark.parametrize("override, key", [
    ("excitation.period_doubling.w0_range=[3e-7, 1e-7]", "excitation.period_doubling.w0_range"),
    ("excitation.period_doubling.omega=-1.0", "excitation.period_doubling.omega"),
    ("excitation.period_doubling.F=1e-3", "excitation.period_doubling.F"),
    ("excitation.period_doubling.omega_range=[72.0, 71.0]", "excitation.period_doubling.omega_range"),
])
def test_a_bad_period_doubling_study_is_a_one_line_error(override, key):
    """[excitation.period_doubling]: a reversed range, a negative Omega, a force level in a
    base-motion case, a reversed Omega range: one line naming the file and the key."""
    from validate.case import CaseError

    with pytest.raises(CaseError) as err:
        load_case(CASE, [override])
    text = str(err.value)
    assert "\n" not in text and key in text and "lframe_2to1.toml" in text


def test_the_study_reads_the_case_and_its_default_range():
    """The shipped study: the force response at omega_2 over w0_range and the frequency response
    at w0 = 2e-7 m over omega_range; without omega_range the sweep is the range."""
    study = load_case(CASE).excitation.period_doubling
    assert (study.omega, study.level, study.level_range, study.omega_range) == (71.4158, 2e-7, (2e-8, 8e-7), (71.1, 71.7))
    raw = load_case(CASE).raw
    from validate.case import build_case

    data = {**raw, "excitation": {**raw["excitation"], "period_doubling": {
        k: v for k, v in raw["excitation"]["period_doubling"].items() if k != "omega_range"}}}
    assert build_case(data, str(CASE)).excitation.period_doubling.omega_range == (69.5, 73.5)


def test_the_report_reads_the_study(capsys):
    """The report's tables and findings of the study (validate.subharmonic) from the ROMs' results,
    the Lagrangian ROM of 8 modes standing in for the FE: the reference's own errors are left
    out, a ROM with the same modes is 0 from it, LINEAR has no threshold and is named as missing
    the saturation, and the JSON entries carry type, omega, w0 and amplitude."""
    from gmm.hb_continuation import period_doubling
    from gmm.models import build_rom
    from validate import subharmonic

    case = load_case(CASE)
    study = case.excitation.period_doubling
    results = {}
    for label, model, n in (("FE", "LAGRANGE", 8), ("LAGRANGE 8 modes", "LAGRANGE", 8), ("LINEAR", "LINEAR", 4)):
        rom = build_rom(case, model, n_modes=n)
        results[(label, "w0")] = period_doubling(rom, "w0", study.omega, study.level_range)
        results[(label, "omega")] = period_doubling(rom, "omega", study.level, study.omega_range)
    th = subharmonic.threshold_table(results).set_index("model")
    assert th.loc["LAGRANGE 8 modes", "threshold_err_pct"] == pytest.approx(0, abs=1e-9)
    assert np.isnan(th.loc["FE", "threshold_err_pct"]) and np.isnan(th.loc["LINEAR", "w0_threshold"])
    sat = subharmonic.saturation_table(results)
    assert set(sat.model) == {"FE", "LAGRANGE 8 modes"} and list(sat.factor.unique()) == [2.0, 4.0, 8.0]
    found = subharmonic.findings(results)
    assert any(f.startswith("LINEAR: no period doubling") for f in found)
    assert "LINEAR misses it" in subharmonic.headline(results)
    (entry,) = subharmonic.bifurcations(results)["FE"][:1]
    assert set(entry) == {"type", "omega", "w0", "amplitude"} and entry["type"] == "period_doubling"


def test_fe_frc_period_doubling_needs_the_study(capsys):
    """``gmmval fe-frc --period-doubling`` on a case without [excitation.period_doubling]: exit 2
    with one line naming the file and the table."""
    assert main(["fe-frc", str(ROOT / "cases" / "lframe.toml"), "--period-doubling"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "lframe.toml" in err and "excitation.period_doubling" in err


@pytest.mark.slow
def test_fe_frc_period_doubling_json_carries_the_bifurcations(capsys, tmp_path):
    """``gmmval fe-frc cases/lframe_2to1.toml --period-doubling --modes 2 --json``: FE and ROM in w0
    and in Omega, each with its period doublings as {"type": "period_doubling", "omega", "w0",
    "amplitude"}, its period-2 branch with the Omega / 2 and Omega components per point; the FE's
    threshold within 0.2 % of the ROM's."""
    import json

    assert main(["fe-frc", str(CASE), "--period-doubling", "--modes", "2", "--json", "--no-progress",
                 "--cache", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    models = out["models"]
    assert set(models) == {"FE in w0", "FE in omega", "LAGRANGE 2 modes in w0", "LAGRANGE 2 modes in omega"}
    for name, m in models.items():
        assert m["bifurcations"] and all(set(b) == {"type", "omega", "w0", "amplitude"} and
                                         b["type"] == "period_doubling" for b in m["bifurcations"])
        assert len(m["bifurcations"]) == (1 if name.endswith("w0") else 2)
        (branch,) = m["period_2"]
        assert {"half", "one", "stable"} <= set(branch["points"][0])
    fe, rom = models["FE in w0"]["bifurcations"][0], models["LAGRANGE 2 modes in w0"]["bifurcations"][0]
    assert fe["w0"] == pytest.approx(rom["w0"], rel=2e-3)
