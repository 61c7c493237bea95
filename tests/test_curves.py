"""Response curves compared over their length (validate/curves.py), on curves whose answer is
known: the backbone of a Duffing oscillator's harmonic balance, A(Omega) from the exact
one-harmonic amplitude equation, traced as a closed-form parametric curve (Omega as a function of
A: both branches and the folds between them)."""
import numpy as np
import pytest

from validate.curves import compare_curve, errors, headline, pair_folds
from validate.results import Provenance, ResponseCurve


def duffing(gamma: float, f: float = 0.02, zeta: float = 0.01, n: int = 400) -> ResponseCurve:
    """x'' + 2 zeta x' + x + gamma x^3 = f cos(Omega t), one harmonic: for each amplitude A,
    (1 + 3/4 gamma A^2 - Omega^2)^2 + (2 zeta Omega)^2 = (f / A)^2, solved for Omega^2 on both
    roots; stability: the stable orbits are those on which dA/dOmega has the sign of the
    backbone's side (the branch between the folds, where Omega runs backwards, is unstable)."""
    A = np.linspace(0.2 * f, 0.999 * f / (2 * zeta), n)
    w = []
    for sign in (-1, 1):
        # Omega^4 - 2 b Omega^2 + b^2 + 4 zeta^2 Omega^2 - (f/A)^2 = 0 with b = 1 + 3/4 gamma A^2
        b = 1 + 0.75 * gamma * A**2
        p = 2 * b - 4 * zeta**2
        disc = p**2 / 4 - (b**2 - (f / A) ** 2)
        w.append(np.sqrt(p / 2 + sign * np.sqrt(np.maximum(disc, 0))))
    om = np.concatenate([w[0], w[1][::-1]])
    amp = np.concatenate([A, A[::-1]])
    keep = np.isfinite(om)            # the lower root exists only above the amplitude of Omega = 0
    om, amp = om[keep], amp[keep]
    d = np.gradient(om)
    turn = np.nonzero(np.diff(np.sign(d)))[0]
    folds = tuple({"at": float(om[i]), "amplitude": float(amp[i]), "kind": "fold", "exact": True}
                  for i in turn if 0 < i < len(om) - 2 and abs(d[i]) > 0)
    stable = d > 0
    if len(folds) >= 2 or gamma <= 0:
        stable = np.ones(len(om), bool)
        if len(folds) >= 2:
            i0, i1 = sorted(int(np.argmin(np.abs(om - f_["at"]) + np.abs(amp - f_["amplitude"]))) for f_ in folds[:2])
            stable[i0 + 1:i1] = False
    k = int(np.argmax(amp))
    return ResponseCurve(parameter="omega", fixed=f, values=om, amplitude=amp, mean=np.zeros_like(om),
                         stable=stable, provenance=Provenance("test", "", "duffing"),
                         max_slope=np.full(len(om), 0.1), folds=folds,
                         peak={"at": float(om[k]), "amplitude": float(amp[k]), "exact": True}, ended="left the range")


def test_a_curve_against_itself_agrees_exactly():
    c = duffing(0.0)
    r = compare_curve("M", c, c, 0.5)
    assert r.peak_error == 0 and r.peak_shift == 0 and abs(r.max_error) < 1e-12
    assert not r.folds and not r.false_folds and not r.missed_folds
    assert "no jump, as the FE" in r.sentence


def test_a_scaled_curve_is_off_by_its_scale_everywhere():
    """A model whose amplitude is 1.03 x the FE's at every Omega: the peak +3 %, and |A/A_FE - 1|
    = 3 % at every compared orbit."""
    fe = duffing(0.0)
    m = ResponseCurve(**{**fe.__dict__, "amplitude": 1.03 * fe.amplitude,
                         "peak": {**fe.peak, "amplitude": 1.03 * fe.peak["amplitude"]}})
    r = compare_curve("M", m, fe, 0.5)
    assert r.peak_error == pytest.approx(0.03, rel=1e-12)
    assert r.max_error == pytest.approx(0.03, abs=1e-9) or r.max_error == pytest.approx(1 / 1.03 - 1, abs=1e-9)
    assert r.compared > 100


def test_a_false_hysteresis_zone_is_named_and_counted():
    """The FE linear (gamma = 0, no fold), the model hardening (gamma > 0, two folds): both folds
    are false jumps, and the model's upper branch inside its zone, compared with the FE's single
    branch there, makes the largest error, far above the peak's."""
    fe, m = duffing(0.0), duffing(0.02)
    r = compare_curve("M", m, fe, 0.5)
    assert len(r.folds) == 2 and sorted(r.false_folds) == sorted(r.folds) and not r.missed_folds and not r.fold_shifts
    assert abs(r.max_error) > 0.3
    assert r.max_error_at > fe.peak["at"]
    assert "false jumps at" in r.sentence
    # seen from the other side: the FE's zone the model misses
    r2 = compare_curve("M", fe, m, 0.5)
    assert sorted(r2.missed_folds) == sorted(f["at"] for f in m.folds) and not r2.false_folds


def test_shifted_zone_is_a_shift():
    """A slightly stiffer model: its folds paired with the FE's, shifted up in Omega; between each
    pair one curve has jumped and the other not, and that is measured by the shift, so the
    amplitude error left is the small one of the branches both have."""
    fe, m = duffing(0.02), duffing(0.021)
    r = compare_curve("M", m, fe, 0.5)
    assert len(r.fold_shifts) == 2 and not r.false_folds and not r.missed_folds
    assert all(d > 0 for _, d in r.fold_shifts)            # a stiffer model bends further
    assert abs(r.max_error) < 0.1
    assert not any(min(f, f + d) <= r.max_error_at <= max(f, f + d) for f, d in r.fold_shifts)


def test_pair_folds():
    assert pair_folds([1.0, 2.0], [1.1]) == (((1.1, pytest.approx(-0.1)),), (2.0,), ())
    assert pair_folds([], [1.0, 2.0]) == ((), (), (1.0, 2.0))


def test_headline_names_the_worst_model_at_its_worst_w0():
    fe0, fe1 = duffing(0.0), duffing(0.0, f=0.03)
    a0 = compare_curve("A", fe0, fe0, 0.5)
    a1 = compare_curve("A", duffing(0.02, f=0.03), fe1, 0.5)
    b0 = compare_curve("B", ResponseCurve(**{**fe0.__dict__, "amplitude": 1.01 * fe0.amplitude}), fe0, 0.5)
    h = headline([a0, a1, b0])
    assert h.startswith("Over the FE's response curve the worst model is A") and "the closest is B" in h
    assert "A gets the jumps wrong" in h



def parabolic_fold(s: np.ndarray, lam_f: float = 1.0, a_f: float = 1.0) -> ResponseCurve:
    """A curve turning at s = 0: lam = lam_f - s^2 / 4, A = a_f + s / 10; the branch s > 0 stable,
    the fold point itself (s = 0, marginal) and s < 0 labelled unstable."""
    lam, amp = lam_f - s**2 / 4, a_f + s / 10
    i = int(np.argmin(np.abs(s)))
    return ResponseCurve(parameter="omega", fixed=1.0, values=lam, amplitude=amp, mean=np.zeros_like(s),
                         stable=s > 0, provenance=Provenance("test", "", "fold"), max_slope=np.full(len(s), 0.1),
                         folds=({"at": float(lam[i]), "amplitude": float(amp[i]), "kind": "fold", "exact": True},),
                         peak=None, ended="left the range")



def test_a_coarse_curve_is_read_up_to_its_fold_as_a_square_root():
    """The same fold, as the FE a coarse curve (steps of 0.25 in s, the fold point among them) and as
    the model a dense one: the model's stable orbits between the FE's last regular point and its fold
    find the FE's branch (the fold point, labelled unstable, ends it), and there, where
    A - A_fold goes as the square root of lam_fold - lam, the FE read as that square root agrees
    to round-off, where the chord would be off by 0.6 %; elsewhere the chords of the coarse
    parabola leave 0.2 %."""
    fe = parabolic_fold(np.linspace(1.0, -1.0, 9))
    s = np.concatenate([np.linspace(1.0, 1e-3, 400), [0.0], np.linspace(-1e-3, -1.0, 400)])
    model = parabolic_fold(s)
    r = compare_curve("M", model, fe, 0.5)
    assert r.fold_shifts == ((1.0, 0.0),) and r.compared == 400 + 4       # the stable orbits of both
    assert 1e-3 < abs(r.max_error) < 2.5e-3
    om, err, _ = errors(model, fe)
    last = (s > 0) & (s < 0.25)
    near = np.isin(om, model.values[last])
    assert near.sum() == last.sum() and np.abs(err[near]).max() < 1e-12
    lam_a, a_a = 1 - 0.25**2 / 4, 1.025                                   # the chord to the fold (1, 1)
    chord = a_a + (1.0 - a_a) * (model.values[last] - lam_a) / (1 - lam_a)
    assert np.abs(model.amplitude[last] / chord - 1).max() > 5e-3


def test_curve_metrics_take_each_models_worst_level():
    """The registry's curve metrics (validate.compare.curve_metrics): per model the worst of its
    levels, in %, and its false plus missed jumps; a model with no curve has no value and says
    why. LAGRANGE is 1.03 x the FE at one level and exact at the other; CNDM hardens where the
    FE does not (two false jumps)."""
    from validate.compare import curve_metrics

    fe0, fe1 = duffing(0.0), duffing(0.0, f=0.03)
    scaled = ResponseCurve(**{**fe0.__dict__, "amplitude": 1.03 * fe0.amplitude,
                              "peak": {**fe0.peak, "amplitude": 1.03 * fe0.peak["amplitude"]}})
    found = [compare_curve("LAGRANGE", scaled, fe0, 0.5), compare_curve("LAGRANGE", fe1, fe1, 0.5),
             compare_curve("CNDM", duffing(0.02), fe0, 0.5)]
    m = {x.key: x for x in curve_metrics(found)}
    assert m["curve_peak_rel_err_pct_max_LAGRANGE"].value == pytest.approx(3.0, rel=1e-9)
    assert m["curve_amp_rel_err_pct_max_LAGRANGE"].value == pytest.approx(3.0, rel=1e-6)
    assert m["curve_false_jumps_max_LAGRANGE"].value == 0 and m["curve_false_jumps_max_CNDM"].value == 2
    assert m["curve_amp_rel_err_pct_max_CNDM"].value > 30
    assert m["curve_amp_rel_err_pct_max_INDM"].value is None and "no INDM response curve" in m[
        "curve_amp_rel_err_pct_max_INDM"].reason
    assert all(x.spec.group.startswith("response curve") for x in m.values())      # registered


def test_beyond_where_an_fe_curve_stopped_no_model_is_judged():
    """A softening FE curve that stopped early, just past its first fold on its way up to the upper branch, against
    the same curve traced whole: the model's orbits above the FE's last amplitude, and its fold beyond the FE's
    reach, are not judged (the FE's branches there are unknown); where both were traced they agree. Judged as if the
    FE had covered its range, the model's upper branch would be compared with the FE's lower one."""
    whole = duffing(-0.3)
    first = min(int(np.argmin(np.abs(whole.values - f["at"]) + np.abs(whole.amplitude - f["amplitude"])))
                for f in whole.folds)
    j = first + 20
    fe = ResponseCurve(**{**whole.__dict__, "values": whole.values[:j], "amplitude": whole.amplitude[:j],
                          "mean": whole.mean[:j], "stable": whole.stable[:j], "max_slope": whole.max_slope[:j],
                          "folds": (whole.folds[0],), "peak": None, "ended": "step too small"})
    r = compare_curve("M", whole, fe, 0.5)
    assert r.compared > 100 and abs(r.max_error) < 1e-9
    assert len(r.fold_shifts) == 1 and not r.false_folds and not r.missed_folds
    r_all = compare_curve("M", whole, ResponseCurve(**{**fe.__dict__, "ended": "left the range"}), 0.5)
    assert abs(r_all.max_error) > 1.0 and len(r_all.false_folds) == 1
