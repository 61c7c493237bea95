"""What the FE frequency-response curve reads off its runs (validate.fe_frc): distinct orbits per
Omega, the hysteresis zone with its jump brackets or the evidence of a single branch, the peak by a
parabola; and the command's input errors. The FE runs themselves are fe_sweep's (tests/test_fe_sweep.py)."""
import numpy as np
import pandas as pd
import pytest

from validate.cli import main
from validate.fe_frc import distinct_orbits, fe_hysteresis, peak_estimate
from validate.fe_sweep import _same_orbit


def frame(rows):
    return pd.DataFrame([{"omega": om, "start_model": m, "start_amplitude": s, "fe_amplitude": a,
                          "remaining": 1e-4 if ok else 0.05, "ended": "converged" if ok else "max_time"}
                         for om, m, s, a, ok in rows])


def test_a_jump_between_two_grid_points_and_the_zone_brackets():
    """Two starts at every Omega; between 32.0 and 32.1 they end on two orbits (upper and lower)."""
    rows = []
    for om in (31.9, 32.0, 32.05, 32.1, 32.2):
        both = 32.0 <= om <= 32.1
        rows += [(om, "LAGRANGE", 0.02, 0.020, True), (om, "CNDM", 0.08, 0.080 if both else 0.0201, True)]
    orbits = distinct_orbits(frame(rows))
    assert [len(o["orbits"]) for o in orbits] == [1, 2, 2, 2, 1]
    h = fe_hysteresis(orbits)
    assert h["zone"] == [32.0, 32.1]
    assert h["lower_jump_between"] == [31.9, 32.0] and h["upper_jump_between"] == [32.1, 32.2]
    assert h["width_min"] == pytest.approx(0.1) and h["width_max"] == pytest.approx(0.3)


def test_one_branch_is_shown_only_where_far_apart_starts_settled_on_one_orbit():
    rows = [(31.9, "LAGRANGE", 0.02, 0.0300, True), (31.9, "INDM", 0.10, 0.0302, True),   # one orbit
            (32.0, "LAGRANGE", 0.05, 0.0600, True), (32.0, "INDM", 0.12, 0.0900, False),  # not settled
            (32.1, "LAGRANGE", 0.03, 0.0400, True)]                                         # one start
    h = fe_hysteresis(distinct_orbits(frame(rows)))
    assert h["zone"] is None
    assert h["single_branch_tested_at"] == [31.9] and h["undecided_at"] == [32.0]


def test_peak_by_a_parabola_through_the_three_highest_points():
    om = np.linspace(31.9, 32.2, 7)
    a = 0.1 - 0.4 * (om - 32.03) ** 2            # vertex 0.1 at 32.03, between grid points: a smooth top
    h = peak_estimate(frame([(o, "LAGRANGE", x, x, True) for o, x in zip(om, a)]))
    assert h["omega"] == pytest.approx(32.05) and h["vertex_omega"] == pytest.approx(32.03, abs=1e-9)
    assert h["vertex_amplitude"] == pytest.approx(0.1, rel=1e-12) and h["grid_uncertainty"] > 0
    # a steep side (a bent top): only the bracket, no parabola
    b = peak_estimate(frame([(32.0, "L", 0.1, 0.100, True), (32.01, "L", 0.1, 0.101, True), (32.02, "L", 0.1, 0.08, True)]))
    assert "vertex_amplitude" not in b and b["neighbours"] == [32.0, 32.02]


def test_coinciding_starts_merge_distinct_ones_do_not():
    class R:
        def __init__(self, a, m):
            self.amplitude, self.mean = a, m
    assert _same_orbit(R(0.100, 0.001), R(0.1005, 0.001), 0.01)
    assert not _same_orbit(R(0.100, 0.001), R(0.12, 0.001), 0.01)
    assert not _same_orbit(R(0.100, 0.001), R(0.1005, 0.004), 0.01)
    assert not _same_orbit(R(0.100, 0.001), R(0.100, 0.001), 0.0)


@pytest.mark.parametrize("args, expected", [
    (["--w0", "abc"], "--w0 abc: expected a comma list"),
    (["--omega-range", "32.6", "31.6"], "--omega-range 32.6 31.6: expected 0 < LO < HI"),
    (["--points", "1"], "--points 1: expected an integer in 2..1000"),
    (["--t-max", "-5"], "--t-max -5.0: expected a positive simulated time"),
    (["--mesh-points", "-1"], "--mesh-points -1: expected an integer in 0..200"),
    (["--mesh-points", "3", "--element", "ancf"], "--mesh-points 3: the mesh study solves corotational orbits"),
])
def test_bad_input_is_one_line(args, expected, capsys, tmp_path):
    from tests.conftest import TBEAM

    code = main(["fe-frc", str(TBEAM), "--method", "transient", "--out", str(tmp_path), "--no-progress", *args])
    err = capsys.readouterr().err
    assert code == 2 and expected in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args, expected", [
    (["--order-modes", "20"], "--order-modes 20: expected an integer in 0..12"),
    (["--force-omega", "-1"], "--force-omega -1.0: expected a positive frequency"),
])
def test_bad_order_study_input_is_one_line(args, expected, capsys, tmp_path):
    test_bad_input_is_one_line(args, expected, capsys, tmp_path)


def test_a_bent_top_names_its_steep_side():
    from validate.fe_frc import steep_side

    bent = peak_estimate(frame([(32.0, "L", 0.1, 0.100, True), (32.01, "L", 0.1, 0.101, True),
                                (32.02, "L", 0.1, 0.08, True)]))
    assert steep_side(bent) == 32.02
    smooth = peak_estimate(frame([(o, "L", 0.1, 0.1 - 0.4 * (o - 32.03) ** 2, True) for o in np.linspace(31.9, 32.2, 7)]))
    assert steep_side(smooth) is None
    edge = peak_estimate(frame([(32.0, "L", 0.1, 0.09, True), (32.01, "L", 0.1, 0.101, True)]))
    assert steep_side(edge) is None                          # the top at the grid's end: no neighbours


def test_period_error_of_the_generalized_alpha_step():
    """The period elongation from the amplification matrix: for rho_inf = 1 (the trapezoidal rule)
    exactly omega h / (2 arctan(omega h / 2)) - 1; second order for every rho_inf; and what a direct
    time-stepping of the scheme on x'' + omega^2 x = 0 measures (zero crossings over 400 periods)."""
    from fem.corotational.dynamics import alpha_parameters
    from validate.fe_judge import period_error

    for wh in (0.008, 0.05, 0.3):
        assert period_error(wh, 1.0) == pytest.approx(wh / (2 * np.arctan(wh / 2)) - 1, rel=1e-8)
    for rho in (0.5, 0.9):
        assert period_error(0.008, rho) / period_error(0.004, rho) == pytest.approx(4.0, rel=1e-3)
    # the step of the FE runs, exaggerated 10x so the shift is measurable in a short loop
    rho, w, h = 0.9, 32.06, 2.5e-3
    am, af, g, b = alpha_parameters(rho)
    d, v = 1.0, 0.0
    a = -w * w * d
    n = int(400 * 2 * np.pi / w / h)
    xs = np.empty(n + 1)
    xs[0] = d
    for k in range(n):
        # solve (1 - am) a1 + am a + w^2 ((1 - af) d1 + af d) = 0 with d1 = d + h v + h^2 ((1/2 - b) a + b a1)
        pred = d + h * v + h * h * (0.5 - b) * a
        a1 = -(am * a + w * w * ((1 - af) * pred + af * d)) / ((1 - am) + w * w * (1 - af) * b * h * h)
        d, v, a = pred + b * h * h * a1, v + h * ((1 - g) * a + g * a1), a1
        xs[k + 1] = d
    s = np.sign(xs)
    k = np.nonzero(s[:-1] != s[1:])[0]
    t = (k + xs[k] / (xs[k] - xs[k + 1])) * h          # zero crossings, linearly interpolated
    T_num = 2 * np.mean(np.diff(t))
    assert T_num / (2 * np.pi / w) - 1 == pytest.approx(period_error(w * h, rho), rel=1e-3)


def test_steep_side_points_are_run_at_half_and_a_quarter_of_the_step_and_extrapolated(monkeypatch, tbeam_case):
    """step_refinement picks the orbits whose estimated step effect exceeds STEP_CHECK (and every
    force-response one, which has no slope), starts each from the ROM orbit of the run that ended
    on it, runs it at h/2 and h/4 and extrapolates A_h/4 + (A_h/4 - A_h/2)/3; the three levels give
    the observed order. The FE runs are stand-ins here: an amplitude with an O(h^2) step error."""
    from types import SimpleNamespace

    import validate.fe_sweep as fs
    from validate.fe_frc import FrcCurve, FrcSettings
    from validate.fe_judge import against_step_converged, period_error, step_refinement

    h = tbeam_case.fem.time_step
    exact = {32.06: 0.110, 32.2: 0.030, 32.05: 0.120}

    def fe_amp(om, step):                  # the FE's amplitude at a step: exact + c step^2
        return exact[om] * (1 + 4e-3 * (step / h) ** 2)

    runs_table = pd.DataFrame([
        {"omega": 32.06, "start_model": "INDM", "start_branch": "upper", "fe_amplitude": fe_amp(32.06, h),
         "start_amplitude": 0.06, "remaining": 1e-4, "ended": "converged"},
        {"omega": 32.06, "start_model": "LAGRANGE", "start_branch": "single", "fe_amplitude": fe_amp(32.06, h),
         "start_amplitude": 0.113, "remaining": 5e-4, "ended": "converged"},
        {"omega": 32.2, "start_model": "CNDM", "start_branch": "single", "fe_amplitude": fe_amp(32.2, h),
         "start_amplitude": 0.03, "remaining": 1e-4, "ended": "converged"}])
    curve = FrcCurve(w0=0.0008, runs=runs_table, roms=None, verdict={})
    pe = period_error(32.06 * h, tbeam_case.fem.spectral_radius)
    rows = [  # a steep point (sensitivity 1000: 0.54 %), a flat one (10: 0.005 %), a force point
        {"curve": "FRC w0=0.0008", "omega": 32.06, "w0": 0.0008, "fe_amplitude": fe_amp(32.06, h),
         "fe_slope": -1000 * fe_amp(32.06, h) / 32.06, "slope": 0.4},
        {"curve": "FRC w0=0.0008", "omega": 32.2, "w0": 0.0008, "fe_amplitude": fe_amp(32.2, h),
         "fe_slope": 10 * fe_amp(32.2, h) / 32.2, "slope": 0.2},
        {"curve": "force Omega=32.05", "omega": 32.05, "w0": 0.0008, "fe_amplitude": fe_amp(32.05, h), "slope": 0.4}]
    for r in rows:
        for o in ("order 3", "order 5", "exact"):
            r[f"{o}_amplitude"] = exact[r["omega"]]
            r[f"{o}_err"] = r[f"{o}_amplitude"] / r["fe_amplitude"] - 1
    asked = []
    import validate.fe_judge as fj

    monkeypatch.setattr(fj, "start_orbits", lambda runs, model, w0, om, n_modes: [("single", SimpleNamespace(model=model))])

    def fe_job(self, om, w0, res, t_max, overrides):
        asked.append((om, getattr(res, "model", "shooting"), overrides["time_step"] / h))
        return SimpleNamespace(om=om, step=overrides["time_step"], label="")

    def until_settled(runs, executor, jobs, specs, t_max, settle, desc):
        return [SimpleNamespace(amplitude=fe_amp(j.om, j.step), ended="converged",
                                info={"steady": {"remaining": 1e-4}}) for j in jobs], [False] * len(jobs)

    monkeypatch.setattr(fs, "run_until_settled", until_settled)
    from validate.runs import Runs

    monkeypatch.setattr(Runs, "fe_job", fe_job)
    step = step_refinement(tbeam_case, [curve], rows, FrcSettings(), runs=Runs(tbeam_case), executor=object())
    # the steep point, not the flat one; every force-response point (no slope to estimate with)
    assert [p["omega"] for p in step["points"]] == [32.06, 32.05]
    assert step["points"][0]["estimate"] == pytest.approx(1000 * pe) and np.isnan(step["points"][1]["estimate"])
    # the start nearest the orbit (not the settled-most run's); the force point's own start (LAGRANGE by shooting);
    # both at h/2 and h/4, handed to the executor together
    assert asked == [(32.06, "LAGRANGE", 0.5), (32.05, "shooting", 0.5), (32.06, "LAGRANGE", 0.25),
                     (32.05, "shooting", 0.25)]
    for p in step["points"]:
        assert p["step_converged"] and p["amplitude_converged"] == pytest.approx(exact[p["omega"]], rel=1e-12)
        # an exact O(h^2) error: both extrapolations agree, the order is resolved (0.3 % and 0.075 % changes
        # against 0.11 % and 0.02 % of settling noise) and is 2
        assert p["step_uncertainty"] == pytest.approx(0.0, abs=1e-12) and p["asymptotic_at_h"]
        assert p["observed_order"] == pytest.approx(2.0, abs=1e-9)
    assert step["order"]["observed_order"] == pytest.approx(2.0, abs=1e-9) and step["order"]["omega"] == 32.06
    assert step["ladder"] == {"points": 2, "converged": 2, "asymptotic_at_h": 2, "orders_resolved": 2,
                              "observed_order_median": pytest.approx(2.0), "max_step_uncertainty": pytest.approx(0.0)}
    summary = {"models": {o: {} for o in ("order 3", "order 5", "exact")}}
    out, sm = against_step_converged(rows, summary, step)
    assert [r["step_refined"] for r in out] == [True, False, True]
    assert out[0]["exact_err_converged"] == pytest.approx(0.0, abs=1e-12)
    assert out[0]["exact_err"] == pytest.approx(1 / 1.004 - 1)      # the FE at h was 0.4 % high
    # the flat point is judged as run (its estimate is small; its stand-in FE is 0.4 % off all the same)
    assert sm["refined_points"] == 2 and sm["models"]["exact"]["within_target_converged"] == 2
    assert "exact_err_converged" not in rows[0]                      # the cached rows are untouched


def _ladder_point(amp, **remaining):
    """A refined orbit as step_refinement hands it to step_ladder: amplitudes at h, h/2, h/4 (amp(s),
    s the step over h), settled, with the given remaining drifts (default 1e-4)."""
    p = {"fe_amplitude": amp(1.0), "remaining_h": remaining.get("h", 1e-4)}
    for tag, s in (("h2", 0.5), ("h4", 0.25)):
        p.update({f"amplitude_{tag}": amp(s), f"ended_{tag}": "converged", f"remaining_{tag}": remaining.get(tag, 1e-4)})
    return p


def test_step_ladder_takes_the_finest_pair_where_the_coarse_step_is_outside_its_asymptotic_range():
    """On a near-vertical side the step's effect at h is beyond Richardson's range: here a 4th-order
    term makes h -> h/2 a 3.9 % change (more than the same-orbit test's 1 %) while h/2 -> h/4 is
    0.23 %. The two finest levels give the step-converged value (within 0.07 %, the h^4 term's
    remainder); a two-level extrapolation from h would have taken none."""
    from validate.fe_judge import step_ladder

    a = 0.12
    lad = step_ladder(_ladder_point(lambda s: a * (1 - 0.04 * s ** 4)))
    assert not lad["same_orbit"] and lad["same_orbit_h4"] and lad["step_converged"]
    assert lad["amplitude_converged"] == pytest.approx(a, rel=7e-4)
    assert np.isnan(lad["step_uncertainty"]) and np.isnan(lad["observed_order"]) and not lad["asymptotic_at_h"]
    # the same 4th-order step error, but small enough to pass the same-orbit test at h: both pairs
    # extrapolate, the observed order (4) shows that h is outside the assumed order's range
    lad = step_ladder(_ladder_point(lambda s: a * (1 - 0.008 * s ** 4)))
    assert lad["same_orbit"] and lad["observed_order"] == pytest.approx(4.0, abs=1e-9) and not lad["asymptotic_at_h"]
    assert lad["step_uncertainty"] > 1e-3


def test_step_ladder_gives_no_converged_value_when_the_finest_pair_lies_apart_or_a_run_did_not_settle():
    from validate.fe_judge import step_ladder

    jump = _ladder_point(lambda s: 0.12 if s > 0.3 else 0.10)           # h/4 on another orbit
    assert not step_ladder(jump)["step_converged"] and np.isnan(step_ladder(jump)["amplitude_converged"])
    unsettled = _ladder_point(lambda s: 0.12 * (1 + 1e-3 * s ** 2))
    unsettled["ended_h4"] = "t_max"
    lad = step_ladder(unsettled)
    assert lad["same_orbit"] and not lad["step_converged"] and np.isnan(lad["amplitude_converged"])
    assert lad["amplitude_converged_h2"] == pytest.approx(0.12, rel=1e-12)
    # the ROMs are then judged against the (h, h/2) extrapolation; where h/4 settled on another orbit,
    # against the FE as run
    from validate.fe_judge import against_step_converged

    rows = [{"curve": "c", "omega": om, "fe_amplitude": 0.12 * (1 + 1e-3), "slope": 0.3,
             **{f"{o}_amplitude": 0.12 for o in ("order 3", "order 5", "exact")}} for om in (1.0, 2.0)]
    pts = [{**unsettled, **lad, "curve": "c", "omega": 1.0, "fe_amplitude": rows[0]["fe_amplitude"]},
           {**jump, **step_ladder(jump), "curve": "c", "omega": 2.0, "fe_amplitude": rows[1]["fe_amplitude"]}]
    out, sm = against_step_converged(rows, {"models": {o: {} for o in ("order 3", "order 5", "exact")}},
                                     {"points": pts, "threshold": 1e-3})
    assert out[0]["fe_amplitude_converged"] == pytest.approx(0.12, rel=1e-12) and out[0]["step_refined"]
    assert out[1]["fe_amplitude_converged"] == rows[1]["fe_amplitude"] and not out[1]["step_refined"]


def test_step_ladder_reports_no_order_where_the_changes_are_within_the_settling_noise():
    """Changes of 0.03 % and 0.008 % against runs settled to 0.1 %: the ratio is noise, so no order
    is claimed; the finest pair still extrapolates, and h counts as asymptotic when the two
    extrapolations agree within the settling noise."""
    from validate.fe_judge import step_ladder

    lad = step_ladder(_ladder_point(lambda s: 0.1 * (1 + 4e-4 * s ** 2), h=1e-3, h2=1e-3, h4=1e-3))
    assert np.isnan(lad["observed_order"]) and lad["observed_order_raw"] == pytest.approx(2.0)
    assert lad["step_converged"] and lad["asymptotic_at_h"]


def test_start_orbits_are_cached_and_start_the_same_fe_runs(tbeam_case, tmp_path):
    """The ROM orbits the step refinement starts its FE runs from come from the cache the second
    time (no sweep), and an FE run started from a decoded orbit has the cache key of one started
    from a fresh orbit: its numbers, model and provenance survive the round trip."""
    from validate.cache import Cache
    from validate.fe_judge import start_orbits
    from validate.fe_sweep import rom_orbits
    from validate.runs import Runs

    runs = Runs(tbeam_case, Cache(tmp_path))
    om, w0 = 31.9, 0.0002
    fresh = rom_orbits(tbeam_case, "LAGRANGE", w0, [om], n_modes=4)[om]
    first = start_orbits(runs, "LAGRANGE", w0, om, 4)
    hits = runs.cache.stats.hits
    second = start_orbits(runs, "LAGRANGE", w0, om, 4)
    assert runs.cache.stats.hits == hits + 1 and runs.cache.stats.computed == 1
    over = {"element": "corotational", "time_step": 1.25e-4}
    keys = [[runs.fe_job(om, w0, r, 100.0, overrides=over).key.digest for _, r in got] for got in (fresh, first, second)]
    assert [b for b, _ in fresh] == [b for b, _ in second] == ["single"]
    assert keys[0] == keys[1] == keys[2]


def _first_settled(tol, om=32.05, lam_fast=0.988, lam_slow=0.9993, a_fast=0.03, a_slow=0.005, periods=10,
                   per=32, n_max=7000):
    """Where an FE run's loop (validate.signals.settled every ``periods`` periods) stops on a
    response whose amplitude relaxes at two rates, A_n = A*(1 + a_fast lam_fast^n + a_slow lam_slow^n):
    (periods run, the true remaining |A_n / A* - 1|, the fit's remaining)."""
    from validate.signals import settled

    T = 2 * np.pi / om
    t = np.arange(n_max * per + 1) * T / per
    n = t / T
    amp = 1 + a_fast * lam_fast ** n + a_slow * lam_slow ** n
    y = 0.1 * amp * np.cos(om * t)
    for k in range(periods, n_max, periods):
        m = k * per + 1
        s = settled(t[:m], y[:m], om, periods, tol)
        if s.converged:
            return k, abs(amp[m - 1] - 1), s.remaining
    raise AssertionError(f"not settled to {tol} in {n_max} periods")


def test_the_case_tolerance_stops_short_near_a_slow_mode_the_judge_tolerance_does_not():
    """Why the judge runs settle to JUDGE_TOL: a 3 % fast transient over a 0.5 % slow one
    (multipliers 0.988 and 0.9993 per period, as near the T-beam's bent peak) passes the settling
    test at 1e-3 while 0.45 % from its steady state -- more than the ROM-order target -- because
    the fit sees the fast decay; at JUDGE_TOL the run goes on until the slow mode shows, and stops
    within 1.5 JUDGE_TOL."""
    from validate.fe_judge import JUDGE_TOL
    from validate.order_study import TARGET

    k_loose, true_loose, fit_loose = _first_settled(1e-3)
    assert fit_loose < 1e-3 and true_loose > TARGET
    k_tight, true_tight, fit_tight = _first_settled(JUDGE_TOL)
    assert k_tight > 5 * k_loose and true_tight < 1.5 * JUDGE_TOL


def test_points_in_doubt_and_the_force_curve_are_judged_again_settled_to_the_judge_tolerance(monkeypatch, tbeam_case):
    """settling_judge runs again every credible point (a refined one at h/4 from its step study's
    start, any other at h from the start nearest its orbit) and every force-response point, each
    with [fem] steady_tol = JUDGE_TOL, and marks those where order 5 or exact is farther than
    JUDGE_DOUBT from the step-converged FE; against_judged puts the settled ones in place of the
    step-converged FE, an unsettled one leaves it. The FE runs are stand-ins."""
    from types import SimpleNamespace

    import validate.fe_judge as fj
    from validate.fe_frc import FrcCurve, FrcSettings
    from validate.fe_judge import JUDGE_DOUBT, JUDGE_TOL, against_judged, settling_judge
    from validate.runs import Runs

    h = tbeam_case.fem.time_step
    truth = {32.06: 0.1100, 32.1: 0.0700, 32.2: 0.0300, 32.3: 0.0200, 32.05: 0.0990}

    def row(curve, om, fe, e5, ex, slope=0.4):
        r = {"curve": curve, "omega": om, "w0": 0.0008, "fe_amplitude": fe, "fe_amplitude_converged": fe,
             "slope": slope, "order 5_err_converged": e5, "exact_err_converged": ex}
        for o, e in (("order 3", 0.01), ("order 5", e5), ("exact", ex)):
            r[f"{o}_amplitude"] = fe * (1 + e)
        return r

    rows = [row("FRC w0=0.0008", 32.06, 0.1115, 0.0, -0.005),                 # refined, in doubt (exact)
            row("FRC w0=0.0008", 32.1, 0.0702, 2 * JUDGE_DOUBT, 0.0),          # not refined, in doubt (order 5)
            row("FRC w0=0.0008", 32.2, 0.0303, 0.0, 0.5 * JUDGE_DOUBT),        # not in doubt, 1 % off
            row("FRC w0=0.0008", 32.3, 0.0210, 0.05, 0.05, slope=0.6),         # in doubt but not credible
            row("force Omega=32.05", 32.05, 0.0994, 0.0, 0.0)]                # the audit curve
    step = {"points": [{"curve": "FRC w0=0.0008", "omega": 32.06, "fe_amplitude": 0.1115, "start": "LAGRANGE single"}]}
    runs_table = pd.DataFrame([
        {"omega": 32.1, "start_model": "CNDM", "start_branch": "single", "fe_amplitude": 0.0702,
         "start_amplitude": 0.075, "ended": "converged"},
        {"omega": 32.1, "start_model": "INDM", "start_branch": "lower", "fe_amplitude": 0.0702,
         "start_amplitude": 0.030, "ended": "converged"},
        {"omega": 32.2, "start_model": "LAGRANGE", "start_branch": "single", "fe_amplitude": 0.0303,
         "start_amplitude": 0.031, "ended": "converged"}])
    curve = FrcCurve(w0=0.0008, runs=runs_table, roms=None, verdict={})
    monkeypatch.setattr(fj, "start_orbits", lambda runs, model, w0, om, n_modes: [("single", SimpleNamespace(model=model))])
    monkeypatch.setattr(fj, "_start_orbits", lambda case, runs, pts, settings: {
        (p["w0"], p["omega"], p["start"]): SimpleNamespace(model=p["start"].split()[0]) for p in pts})
    asked = []

    def fe_job(self, om, w0, res, duration, overrides):
        asked.append((om, res.model, overrides["time_step"] / h, overrides["steady_tol"], duration))
        return SimpleNamespace(key=SimpleNamespace(settings={"omega": om, **overrides}), task=SimpleNamespace(om=om),
                               decode=None, label="FE")

    monkeypatch.setattr(Runs, "fe_job", fe_job)

    from validate.fe_sweep import KEPT_PERIODS

    class Stand:                                   # the 32.1 run does not settle in its time
        def run(self, cache, jobs, desc):
            assert all(j.task.periods == KEPT_PERIODS for j in jobs)
            assert all(j.key.settings["kept_periods"] == KEPT_PERIODS for j in jobs)
            om = [j.task.run.om for j in jobs]
            return [SimpleNamespace(amplitude=truth[w], ended="max_time" if w == 32.1 else "converged",
                                    sim_time=900.0, info={"steady": {"remaining": 5e-5}}) for w in om]

    settings = FrcSettings()
    judge = settling_judge(tbeam_case, [curve], rows, step, settings, runs=Runs(tbeam_case), executor=Stand())
    # every credible point and the force point (not the one beyond the credible slope)
    assert asked == [(32.06, "LAGRANGE", 0.25, JUDGE_TOL, settings.settle_t_max),
                     (32.1, "CNDM", 1.0, JUDGE_TOL, settings.settle_t_max),
                     (32.2, "LAGRANGE", 1.0, JUDGE_TOL, settings.settle_t_max),
                     (32.05, "LAGRANGE", 1.0, JUDGE_TOL, settings.settle_t_max)]
    assert [p["in_doubt"] for p in judge["points"]] == [True, True, False, False]
    au = judge["audit"]
    assert (au["points"], au["in_doubt"], au["settled"], au["not_in_doubt_settled"]) == (4, 2, 3, 2)
    assert au["max_abs_shift"] == pytest.approx(1 - 0.1100 / 0.1115, rel=1e-9)
    # a point not in doubt whose FE was 1 % off: the audit shows it
    assert au["max_abs_shift_not_in_doubt"] == pytest.approx(1 - 0.0300 / 0.0303, rel=1e-9)
    summary = {"models": {o: {} for o in ("order 3", "order 5", "exact")}}
    out, sm = against_judged(rows, summary, judge)
    assert [r["judged"] for r in out] == [True, False, True, False, True]
    assert out[0]["fe_amplitude_judged"] == 0.1100 and out[1]["fe_amplitude_judged"] == 0.0702
    assert out[0]["exact_err_judged"] == pytest.approx(0.1115 * 0.995 / 0.1100 - 1)
    # credible: 4 points; against the judged FE order 5 is off by 1.4 % at 32.06, 1 % at 32.2 and 0.4 % at the
    # force point, by 0.2 % at 32.1 (kept as step-converged)
    assert sm["judged_points"] == 3 and sm["models"]["order 5"]["within_target_judged"] == 1
    assert sm["models"]["exact"]["worst_judged"]["omega"] == 32.2       # +1.05 % (32.06: +0.86 %)
    assert "judged" not in rows[0]


def test_every_judged_point_gets_its_fe_orbit_by_shooting_from_the_judge_start_and_step(monkeypatch, tbeam_case):
    """shooting_judge solves the FE orbit at each judge point from the judge run's start at its
    step (a cached job of its own), compares it with the settled judge runs, and against_orbits
    puts the stable ones in place of the judged FE; an unstable orbit or a failure leaves the
    judged FE. The solver is a stand-in."""
    from types import SimpleNamespace

    import validate.fe_judge as fj
    from validate.executor import Failed
    from validate.fe_frc import FrcSettings
    from validate.fe_judge import against_orbits, shooting_judge

    h = tbeam_case.fem.time_step
    pts = [{"curve": "FRC w0=0.0008", "omega": 32.06, "w0": 0.0008, "fe_amplitude": 0.1150, "start": "LAGRANGE single",
            "factor": 0.25, "amplitude_judge": 0.1140, "ended_judge": "converged"},
           {"curve": "FRC w0=0.0008", "omega": 32.07, "w0": 0.0008, "fe_amplitude": 0.1000, "start": "LAGRANGE single",
            "factor": 0.25, "amplitude_judge": 0.1010, "ended_judge": "max_time"},
           {"curve": "FRC w0=0.0012", "omega": 32.08, "w0": 0.0012, "fe_amplitude": 0.1390, "start": "LAGRANGE upper",
            "factor": 1.0, "amplitude_judge": 0.1391, "ended_judge": "max_time"},
           {"curve": "force Omega=32.05", "omega": 32.05, "w0": 0.0008, "fe_amplitude": 0.1201, "start": "LAGRANGE force",
            "factor": 1.0, "amplitude_judge": 0.1201, "ended_judge": "converged"}]
    monkeypatch.setattr(fj, "_start_orbits", lambda case, runs, p, settings: {
        (q["w0"], q["omega"], q["start"]): SimpleNamespace(start=q["start"]) for q in p})
    asked = []

    def job(runs, p, start):
        asked.append((p["omega"], start.start, runs.case.fem.time_step * p["factor"] / h))
        return SimpleNamespace(omega=p["omega"])

    monkeypatch.setattr(fj, "orbit_job", job)
    found = {32.06: (0.1135, True), 32.07: (0.1005, True), 32.08: (0.1395, False)}

    class Stand:
        def run(self, cache, jobs, desc):
            return [SimpleNamespace(amplitude=found[j.omega][0], stable=found[j.omega][1], slowest=0.9994,
                                    slow_modes=19, iterations=5, info={}) if j.omega in found else Failed("FE orbit", "ShootingError: no", RuntimeError("no"))
                    for j in jobs]

    from validate.runs import Runs

    got = shooting_judge(tbeam_case, {"points": pts}, FrcSettings(), runs=Runs(tbeam_case), executor=Stand())
    assert asked == [(32.06, "LAGRANGE single", 0.25), (32.07, "LAGRANGE single", 0.25),
                     (32.08, "LAGRANGE upper", 1.0), (32.05, "LAGRANGE force", 1.0)]
    p = got["points"]
    assert p[0]["shift_orbit"] == pytest.approx(0.1135 / 0.1140 - 1) and np.isnan(p[1]["shift_orbit"])
    assert p[3]["ended_orbit"].startswith("failed") and not p[3]["stable"]
    au = got["audit"]
    assert (au["points"], au["converged"], au["stable"], au["judge_settled"]) == (4, 3, 2, 1)
    rows = [{"curve": q["curve"], "omega": q["omega"], "w0": q["w0"], "fe_amplitude": q["fe_amplitude"],
             "fe_amplitude_judged": q["amplitude_judge"], "slope": 0.4,
             **{f"{o}_amplitude": 0.1138 for o in ("order 3", "order 5", "exact")}} for q in pts]
    out, sm = against_orbits(rows, {"models": {o: {} for o in ("order 3", "order 5", "exact")}}, got)
    assert [r["orbit"] for r in out] == [True, True, False, False]
    assert [r["fe_amplitude_orbit"] for r in out] == [0.1135, 0.1005, 0.1391, 0.1201]
    assert out[0]["exact_err_orbit"] == pytest.approx(0.1138 / 0.1135 - 1) and sm["orbit_points"] == 2


def test_a_failed_shooting_is_continued_from_the_nearest_solved_orbit_of_its_curve(monkeypatch, tbeam_case):
    """Where Newton fails from the ROM start, shooting_judge solves the point again from the orbit
    of the nearest solved point of the same curve at the same step, pass after pass: 32.062 from
    32.06; 32.064 fails from 32.06 too and is solved from 32.062 once that is; a point of another
    step or curve is no neighbour (32.063 at h, the force point stays failed with none). The
    solver is a stand-in."""
    from types import SimpleNamespace

    import validate.fe_judge as fj
    from validate.executor import Failed
    from validate.fe_frc import FrcSettings
    from validate.fe_judge import continuation_neighbour, shooting_judge
    from validate.runs import Runs

    def pt(om, factor=0.25, curve="FRC w0=0.0008"):
        return {"curve": curve, "omega": om, "w0": 0.0008, "fe_amplitude": 0.11, "start": "LAGRANGE single",
                "factor": factor, "amplitude_judge": 0.11, "ended_judge": "converged"}

    pts = [pt(32.06), pt(32.062), pt(32.064), pt(32.063, factor=1.0), pt(32.05, curve="force Omega=32.05")]
    monkeypatch.setattr(fj, "_start_orbits", lambda case, runs, p, settings: {
        (q["w0"], q["omega"], q["start"]): SimpleNamespace() for q in p})
    monkeypatch.setattr(fj, "orbit_job", lambda runs, p, start, extra=None, from_orbit=None: SimpleNamespace(
        omega=p["omega"], source=None if from_orbit is None else from_orbit.omega))
    solves = {(32.06, None), (32.062, 32.06), (32.064, 32.062)}
    asked = []

    class Stand:
        def run(self, cache, jobs, desc):
            asked.extend((j.omega, j.source) for j in jobs)
            return [SimpleNamespace(omega=j.omega, w0=0.0008, amplitude=j.omega / 300, stable=True, slowest=0.999,
                                    slow_modes=19, iterations=5,
                                    info={"continued_from": j.source and {"omega": j.source, "w0": 0.0008}})
                    if (j.omega, j.source) in solves else Failed("FE orbit", f"ShootingError: at {j.omega}",
                                                                  RuntimeError("no"))
                    for j in jobs]

    got = shooting_judge(tbeam_case, {"points": pts}, FrcSettings(), runs=Runs(tbeam_case), executor=Stand())
    assert asked == [(32.06, None), (32.062, None), (32.064, None), (32.063, None), (32.05, None),
                     (32.062, 32.06), (32.064, 32.06), (32.064, 32.062)]
    p = got["points"]
    assert [q["ended_orbit"] == "converged" for q in p] == [True, True, True, False, False]
    assert [q["continued_from"] for q in p[:3]] == ["", "Omega=32.06, w0=0.0008", "Omega=32.062, w0=0.0008"]
    assert "ShootingError: at 32.063" in p[3]["ended_orbit"] and "continued" not in p[3]["ended_orbit"]
    assert got["audit"]["continued"] == 2 and got["audit"]["converged"] == 3
    # a force-response point's neighbours are in w0
    force = [({**pt(32.05, curve="force Omega=32.05"), "w0": w}, w) for w in (0.0006, 0.001, 0.0012)]
    assert continuation_neighbour({**pt(32.05, curve="force Omega=32.05"), "w0": 0.0008}, force) == 0.001


def test_a_judge_run_keeps_the_last_periods_of_its_history_and_its_whole_run_amplitude():
    """RunTail: the result of the run it wraps with t and every channel cut to the last periods
    (the judge needs the settled amplitude, not 38 M steps of history), amplitude and info kept."""
    from dataclasses import dataclass

    from validate.fe_sweep import RunTail

    @dataclass(frozen=True)
    class Result:
        omega: float
        t: np.ndarray
        channels: dict
        amplitude: float
        info: dict

    om = 2 * np.pi                     # period 1 s
    t = np.linspace(0.0, 100.0, 100 * 50 + 1)

    def run():
        return Result(om, t, {"tip": np.sin(om * t), "ws": np.cos(om * t)}, 0.123, {"steady": {"remaining": 1e-5}})

    r = RunTail(run, 20)()
    assert r.t[0] == pytest.approx(80.0) and r.t[-1] == 100.0 and len(r.t) == 20 * 50 + 1
    assert np.array_equal(r.channels["tip"], np.sin(om * t[-len(r.t):])) and len(r.channels["ws"]) == len(r.t)
    assert r.amplitude == 0.123 and r.info["steady"] == {"remaining": 1e-5} and r.info["kept_periods"] == 20


def test_the_page_renders_the_step_study_and_the_judge_with_their_numbers(tbeam_case, tmp_path):
    """write_page with an order study, its step study and its judge (stand-in numbers through the
    real composition: summarize, step_ladder, against_step_converged, against_judged): the step
    section and the judge section are on the page with the judged values, and the judge's table
    is written."""
    import json

    from validate import order_study as osd
    from validate.fe_frc import FrcSettings
    from validate.fe_frc_page import write_page
    from validate.fe_judge import (against_judged, against_mesh, against_orbits, against_step_converged, mode_verdict,
                                   step_ladder)

    rows = []
    for curve, om, fe, slope in (("FRC w0=0.0008", 32.06, 0.1150, 0.40), ("FRC w0=0.0008", 32.3, 0.0200, 0.10),
                                 ("force Omega=32.05", 32.05, 0.0990, 0.34)):
        r = {"curve": curve, "omega": om, "w0": 0.0008, "fe_amplitude": fe, "fe_remaining": 5e-4, "slope": slope,
             "fe_slope": -5.0 if om == 32.06 else float("nan")}
        for o, e in (("order 3", 0.02), ("order 5", -0.004), ("exact", -0.006)):
            r[f"{o}_amplitude"], r[f"{o}_err"], r[f"{o}_stable"] = fe * (1 + e), e, True
            r[f"{o}_freq_err"] = 1e-5 if om == 32.06 else float("nan")
        rows.append(r)
    summary = osd.summarize(rows)
    p = _ladder_point(lambda s: 0.1150 * (1 + 4e-3 * s ** 2) / 1.004)
    p.update(curve="FRC w0=0.0008", omega=32.06, w0=0.0008, estimate=0.006, start="LAGRANGE single")
    p["fe_amplitude"] = 0.1150
    p.update(step_ladder(p))
    step = {"threshold": 1e-3, "time_step": tbeam_case.fem.time_step, "spectral_radius": 0.9, "order_assumed": 2,
            "period_error": 5.6e-6, "points": [p], "order": None,
            "ladder": {"points": 1, "converged": 1, "asymptotic_at_h": 1, "orders_resolved": 0,
                       "observed_order_median": None, "max_step_uncertainty": 1e-4}}
    rows, summary = against_step_converged(rows, summary, step)
    judge = {"tol": 1e-4, "doubt": 1e-3, "points": [
        {"curve": "FRC w0=0.0008", "omega": 32.06, "w0": 0.0008, "fe_amplitude": 0.1150,
         "fe_amplitude_converged": rows[0]["fe_amplitude_converged"], "in_doubt": True, "start": "LAGRANGE single",
         "factor": 0.25, "amplitude_judge": 0.11432, "ended_judge": "converged", "remaining_judge": 9e-5,
         "sim_time_judge": 1800.0, "shift": 0.11432 / rows[0]["fe_amplitude_converged"] - 1},
        {"curve": "force Omega=32.05", "omega": 32.05, "w0": 0.0008, "fe_amplitude": 0.0990,
         "fe_amplitude_converged": 0.0990, "in_doubt": True, "start": "LAGRANGE force", "factor": 1.0,
         "amplitude_judge": 0.09851, "ended_judge": "max_time", "remaining_judge": 3e-4, "sim_time_judge": 2400.0,
         "shift": float("nan")}],
        "audit": {"points": 2, "in_doubt": 2, "settled": 1, "max_abs_shift": 0.0059, "max_abs_shift_not_in_doubt": None,
                  "not_in_doubt_settled": 0}}
    rows, summary = against_judged(rows, summary, judge)
    orbits = {"points": [dict(judge["points"][0], amplitude_orbit=0.11411, stable=True, slowest=0.99942, slow_modes=19,
                              iterations=5, ended_orbit="converged", shift_orbit=0.11411 / 0.11432 - 1),
                         dict(judge["points"][1], amplitude_orbit=0.09861, stable=True, slowest=0.99470, slow_modes=10,
                              iterations=4, ended_orbit="converged", shift_orbit=float("nan"))],
              "audit": {"points": 2, "converged": 2, "stable": 2, "max_abs_shift_judge": 1 - 0.11411 / 0.11432,
                        "judge_settled": 1}}
    rows, summary = against_orbits(rows, summary, orbits)
    mesh = {"factors": [2, 4], "order_assumed": 2, "points": [
        dict(orbits["points"][0], sensitivity=1492.0, amplitude_m2=0.11354, amplitude_m4=0.11338, observed_order=2.15,
             amplitude_mesh=0.113327, mesh_uncertainty=4e-4, mesh_change=0.113327 / 0.11411 - 1)],
        "rom_modes": {"modes": [8, 12], "points": [{"curve": "FRC w0=0.0008", "omega": 32.06, "w0": 0.0008,
                                                    "fe_amplitude": 0.1150, "exact_n8": 0.11438, "exact_n12": 0.11426}]}}
    rows, summary = against_mesh(rows, summary, mesh)
    mesh["rom_modes"]["verdict"] = mode_verdict(mesh)
    v8, v12 = mesh["rom_modes"]["verdict"]
    assert (v8["modes"], v8["points"], v8["within_target"]) == (8, 1, 0)
    assert v12["max_abs_err"] == pytest.approx(0.11426 / 0.113327 - 1) and v12["worst"]["omega"] == 32.06
    orders = {"rows": rows, "summary": summary, "force_runs": [{"w0": 0.0008, "ended": "converged",
                                                                "amplitude": 0.099, "remaining": 5e-4}],
              "step": step, "judge": judge, "orbits": orbits, "mesh": mesh}
    out = write_page(tbeam_case, FrcSettings(), [], tmp_path, orders)
    html = (out / "index.html").read_text()
    assert "The FE's periodic orbits by shooting" in html and "114.110" in html and "0.99942" in html
    assert f"{100 * rows[0]['exact_err_orbit']:+.3f}" in html
    assert rows[2]["fe_amplitude_orbit"] == 0.09861 and rows[1]["orbit"] is False
    assert summary["orbit_points"] == 2
    assert list(pd.read_csv(out / "tables" / "fe_orbits.csv")["amplitude_orbit"]) == [0.11411, 0.09861]
    assert "The FE's mesh at the most sensitive orbits" in html and "113.327" in html and "1492" in html
    assert "exact, 12 modes" in html and "114.260" in html and f"{100 * (0.11426 / 0.113327 - 1):+.3f}" in html
    assert "exact with <b>12 modes</b> largest |e| " + f"{100 * (0.11426 / 0.113327 - 1):.3f}" in html
    assert summary["mesh_points"] == 1 and list(pd.read_csv(out / "tables" / "fe_mesh.csv")["amplitude_m4"]) == [0.11338]
    assert "The FE's time step on the steep sides" in html and "The judge's settling" in html
    assert "114.320" in html                                   # the judged amplitude, mm
    assert "max_time" in html                                  # the unsettled judge run, marked
    e5 = rows[0]["order 5_err_judged"]
    assert f"{100 * e5:+.3f}" in html and summary["models"]["order 5"]["within_target_judged"] == 1
    table = pd.read_csv(out / "tables" / "fe_judge.csv")
    assert list(table["ended_judge"]) == ["converged", "max_time"]
    assert json.loads((out / "summary.json").read_text())["rom_orders"]["judge"]["audit"]["settled"] == 1


def test_judge_status_without_a_page_is_one_line(capsys, tmp_path):
    """--judge-status reads the page in --out: none there is a user error, one line."""
    test_bad_input_is_one_line(["--judge-status"], "no fe-frc page with a ROM-order study there", capsys, tmp_path)


def test_judge_status_reads_the_committed_page_and_finds_nothing_in_an_empty_cache(capsys, tmp_path):
    """--judge-status on the committed T-beam page with an empty cache: the selection is made from
    the page's tables, nothing is computed (no start orbit is cached), none is found."""
    from tests.conftest import TBEAM

    code = main(["fe-frc", str(TBEAM), "--method", "transient", "--judge-status", "--cache", str(tmp_path / "cache")])
    out = capsys.readouterr().out
    assert code == 0 and "0 in the cache, 0 settled" in out
    assert not list((tmp_path / "cache").rglob("*.entry"))


def test_the_mesh_study_refines_the_most_sensitive_orbits_and_extrapolates(monkeypatch, tbeam_case):
    """mesh_study solves the orbits of the N stable judged points of largest |d ln A/d ln Omega| again
    on 2x and 4x the case's elements (from the same start, at the same step) and extrapolates the two
    finest at order 2: a stand-in amplitude A(k) = A_inf (1 + c / k^2) gives back A_inf and the
    observed order 2; against_mesh puts it in place. A finer mesh's solve that fails from the ROM
    start is continued from a neighbour's orbit on the same mesh. The solver is a stand-in."""
    from types import SimpleNamespace

    import validate.fe_judge as fj
    from validate.executor import Failed
    from validate.fe_frc import FrcSettings, case_elements
    from validate.fe_judge import against_mesh, mesh_study, sensitivity
    from validate.runs import Runs

    counts = case_elements(tbeam_case, "corotational")
    a_inf = {32.06: 0.1140, 32.07: 0.1000, 32.10: 0.0700}
    c = 0.0054

    def amp(om, k):
        return a_inf[om] * (1 + c / k ** 2)

    pts = [{"curve": "FRC w0=0.0008", "omega": om, "w0": 0.0008, "fe_amplitude": amp(om, 1), "start": "LAGRANGE single",
            "factor": 0.25, "amplitude_orbit": amp(om, 1), "ended_orbit": "converged", "stable": True}
           for om in (32.06, 32.07, 32.10)]
    rows = [{"curve": p["curve"], "omega": p["omega"], "w0": p["w0"], "fe_amplitude": p["fe_amplitude"],
             "fe_amplitude_orbit": p["amplitude_orbit"], "slope": 0.4, "fe_slope": s,
             **{f"{o}_amplitude": a_inf[p["omega"]] * 1.001 for o in ("order 3", "order 5", "exact")}}
            for p, s in zip(pts, (-3.4, -0.5, -2.0))]
    monkeypatch.setattr(fj, "_start_orbits", lambda case, runs, p, settings: {
        (q["w0"], q["omega"], q["start"]): SimpleNamespace() for q in p})
    asked = []

    def job(runs, p, start, extra=None, from_orbit=None):
        k = extra["elements_per_beam"][0] // counts[0]
        assert extra["elements_per_beam"] == [k * n for n in counts]
        # a continuation starts from an orbit of the same mesh (its coordinates)
        assert from_orbit is None or from_orbit.k == k
        asked.append((p["omega"], k, from_orbit and from_orbit.omega))
        return SimpleNamespace(omega=p["omega"], k=k, source=from_orbit and from_orbit.omega)

    monkeypatch.setattr(fj, "orbit_job", job)

    class Stand:
        # 32.06 on 2x the elements fails from its ROM start and solves from 32.10's 2x orbit; 32.07
        # on 2x fails from every start
        def run(self, cache, jobs, desc):
            return [Failed("FE orbit", "ShootingError: slow residual", RuntimeError("no"))
                    if (j.omega, j.k, j.source) == (32.06, 2, None) or (j.omega, j.k) == (32.07, 2) else
                    SimpleNamespace(omega=j.omega, w0=0.0008, k=j.k, amplitude=amp(j.omega, j.k), stable=True,
                                    info={"continued_from": j.source and {"omega": j.source, "w0": 0.0008}})
                    for j in jobs]

    got = mesh_study(tbeam_case, rows, {"points": pts}, FrcSettings(mesh_points=2), runs=Runs(tbeam_case),
                     executor=Stand())
    # the two most sensitive: 32.06 (|d ln A/d ln Omega| = 3.4 * 32.06 / 0.1146) and 32.10
    assert asked == [(32.06, 2, None), (32.1, 2, None), (32.06, 4, None), (32.1, 4, None), (32.06, 2, 32.1)]
    p = {q["omega"]: q for q in got["points"]}
    assert p[32.06]["continued_m2"] == "Omega=32.1, w0=0.0008" and p[32.06]["continued_m4"] == ""
    assert p[32.06]["mesh_levels"] == "1,2,4"
    # all three: 32.07's 2x fails from its start and from both neighbours' 2x orbits; its
    # extrapolation is the case's and the 4x mesh's at order 2 (exact for this A(k)), its
    # uncertainty the spread over the observed orders (all 2 here)
    asked.clear()
    every = mesh_study(tbeam_case, rows, {"points": pts}, FrcSettings(mesh_points=3), runs=Runs(tbeam_case),
                       executor=Stand())
    # (32.06's 2x is solved in the first pass of the continuation, then 32.07 is tried from it)
    assert [a for a in asked if a[0] == 32.07 and a[1] == 2] == [(32.07, 2, None), (32.07, 2, 32.1),
                                                                  (32.07, 2, 32.06)]
    q = {x["omega"]: x for x in every["points"]}[32.07]
    assert q["mesh_levels"] == "1,4" and np.isnan(q["observed_order"])
    assert q["amplitude_mesh"] == pytest.approx(a_inf[32.07], rel=1e-12)
    assert q["mesh_uncertainty"] == pytest.approx(0.0, abs=1e-12)
    assert p[32.06]["amplitude_mesh"] == pytest.approx(a_inf[32.06], rel=1e-12)
    assert p[32.06]["observed_order"] == pytest.approx(2.0, abs=1e-9)
    assert p[32.06]["mesh_uncertainty"] == pytest.approx(0.0, abs=1e-12)
    assert p[32.06]["mesh_change"] == pytest.approx(1 / (1 + c) - 1)
    out, sm = against_mesh(rows, {"models": {o: {} for o in ("order 3", "order 5", "exact")}}, got)
    assert [r["mesh_refined"] for r in out] == [True, False, True]
    assert out[0]["exact_err_mesh"] == pytest.approx(0.001) and out[1]["exact_err_mesh"] == pytest.approx(
        a_inf[32.07] * 1.001 / amp(32.07, 1) - 1)
    assert sm["mesh_points"] == 2
    # what the mesh left out: 32.07, judged by its orbit, beside the mesh's effect at the refined
    # points of least sensitivity (both here: -c / (1 + c))
    assert sm["unrefined_points"] == 1 and sm["unrefined_max_sensitivity"] == pytest.approx(sensitivity(rows[1]))
    assert sm["models"]["exact"]["max_abs_err_credible_unrefined"] == pytest.approx(
        abs(a_inf[32.07] * 1.001 / amp(32.07, 1) - 1))
    ls = sm["least_sensitive_refined"]
    assert ls["points"] == 2 and ls["max_abs_change"] == pytest.approx(c / (1 + c))
    assert mesh_study(tbeam_case, rows, {"points": pts}, FrcSettings(), runs=Runs(tbeam_case), executor=Stand())[
        "points"] == []


def test_the_committed_page_meets_the_bar_at_the_peak_and_on_the_response_curves(tbeam_case):
    """Issue 16's bar on the committed T-beam page (reports/tbeam_chen2022_fe_frc, its FE orbits,
    mesh study and 12-mode ROMs of ``gmmval fe-frc cases/tbeam_chen2022.toml --refine-page
    --mesh-points 24 --order-modes 12``): the exact-kinematics ROM within 0.3 % of the best FE
    the page has (mesh-converged where refined, the orbit by shooting elsewhere) at every point
    up to 0.5 rad, the peak (32.05 rad/s, 0.8 mm) among them; every mesh point extrapolated, its
    uncertainty a small part of the target; at the points it left out exact is further inside the
    target than the mesh moved the FE at the least sensitive refined points. A regenerated page
    that loses this fails here."""
    from tests.conftest import ROOT
    from validate.fe_frc_page import load_page
    from validate.order_study import CREDIBLE_SLOPE, TARGET

    settings, _, o = load_page(tbeam_case, ROOT / "reports" / "tbeam_chen2022_fe_frc")
    assert settings.order_modes == 12 and settings.mesh_points == 24
    credible = [r for r in o["rows"] if r["slope"] <= CREDIBLE_SLOPE]
    assert len(credible) == o["summary"]["credible_points"] > 100
    assert all(abs(r["exact_err_mesh"]) <= TARGET for r in credible)
    peak = [r for r in credible if r["omega"] == 32.05 and r["w0"] == 0.0008]
    assert peak and all(abs(r["exact_err_mesh"]) <= TARGET for r in peak)
    mesh = o["mesh"]["points"]
    assert len(mesh) == 24 and all(np.isfinite(p["amplitude_mesh"]) for p in mesh)
    assert max(p["mesh_uncertainty"] for p in mesh) < 0.1 * TARGET
    sm = o["summary"]
    margin = TARGET - sm["models"]["exact"]["max_abs_err_credible_unrefined"]
    assert sm["unrefined_points"] > 0 and margin > sm["least_sensitive_refined"]["max_abs_change"]


def test_a_written_page_reads_back_into_the_same_page(tbeam_case, tmp_path):
    """load_page on the committed T-beam page, then write_page with its figures kept: the same
    summary.json, the same tables and the same index.html (the page's numbers survive the round
    trip through its own files), the figures copied byte for byte."""
    import json

    from tests.conftest import ROOT
    from validate.fe_frc_page import load_page, write_page

    page = ROOT / "reports" / "tbeam_chen2022_fe_frc"
    settings, curves, orders = load_page(tbeam_case, page)
    assert [c.w0 for c in curves] == [0.0008, 0.0012] and settings.order_modes == 12
    out = write_page(tbeam_case, settings, curves, tmp_path, orders, keep_figures=page)
    old = json.loads((page / "summary.json").read_text())
    # a page written before the mesh study's setting existed reads back with its default
    old["settings"].setdefault("mesh_points", 0)
    assert json.loads((out / "summary.json").read_text()) == old
    for f in sorted((page / "tables").glob("*.csv")):
        assert pd.read_csv(out / "tables" / f.name).equals(pd.read_csv(f)), f.name
    for f in sorted((page / "figures").glob("fe_frc_w0_*.png")):
        assert (out / "figures" / f.name).read_bytes() == f.read_bytes()
    assert (out / "index.html").read_text() == (page / "index.html").read_text()


def test_refine_page_adds_the_mesh_study_to_a_written_page(monkeypatch, tbeam_case, tmp_path):
    """refine_page on the committed T-beam page with stand-in solvers (the page's orbits for the
    shooting at its judged points; A(k) = A (1 - 0.005 (1 - 1 / k^2)) at k times the elements, A
    the page's orbit): the N most sensitive solved orbits of the page are the ones refined, each point's row
    judged against its extrapolation (order 5's error against it as its amplitude says), the rest
    of the page as written; the page written again carries the mesh section."""
    import shutil
    from types import SimpleNamespace

    import validate.fe_judge as fj
    from tests.conftest import ROOT
    from validate.fe_frc_page import load_page, refine_page, write_page
    from validate.fe_judge import sensitivity

    page = tmp_path / "reports" / "tbeam_chen2022_fe_frc"
    shutil.copytree(ROOT / "reports" / "tbeam_chen2022_fe_frc", page)
    _, _, before = load_page(tbeam_case, page)
    monkeypatch.setattr(fj, "_start_orbits", lambda case, runs, p, settings: {
        (q["w0"], q["omega"], q["start"]): SimpleNamespace() for q in p})
    monkeypatch.setattr(fj, "orbit_job", lambda runs, p, start, extra=None, from_orbit=None: SimpleNamespace(
        p=p, k=extra["elements_per_beam"][0] // fj.case_elements(tbeam_case, "corotational")[0]))
    monkeypatch.setattr(fj, "mode_study", lambda case, points, runs=None, omega_range=None, progress=True: {
        "modes": [8], "points": []})
    shot = []

    def shooting(case, judge, settings, **kw):
        # the page's own orbits stand in for the shooting, asked at the page's judged points
        shot.append([(p["curve"], p["omega"]) for p in judge["points"]])
        return before["orbits"]

    monkeypatch.setattr(fj, "shooting_judge", shooting)

    class Stand:
        def run(self, cache, jobs, desc):
            return [SimpleNamespace(amplitude=j.p["amplitude_orbit"] * (1 - 0.005 + 0.005 / j.k ** 2), stable=True,
                                    info={}) for j in jobs]

    settings, curves, orders = refine_page(tbeam_case, page, 3, executor=Stand())
    assert settings.mesh_points == 3
    assert shot == [[(p["curve"], p["omega"]) for p in before["judge"]["points"]]]
    pts = orders["mesh"]["points"]
    solved = [p for p in before["orbits"]["points"] if p["ended_orbit"] == "converged" and p["stable"]]
    sens = sorted((s for s in (sensitivity(r) for r in before["rows"] if r.get("orbit")) if np.isfinite(s)),
                  reverse=True)
    assert len(pts) == 3 and len(solved) > 3
    assert sorted(p["sensitivity"] for p in pts) == pytest.approx(sorted(sens[:3]))
    refined = [r for r in orders["rows"] if r["mesh_refined"]]
    assert len(refined) == 3 and orders["summary"]["mesh_points"] == 3
    for r in refined:
        p = next(q for q in pts if q["curve"] == r["curve"] and q["omega"] == r["omega"])
        assert p["amplitude_mesh"] == pytest.approx(p["amplitude_orbit"] * (1 - 0.005), rel=1e-9)
        assert p["mesh_change"] == pytest.approx(-0.005, rel=1e-9)
        assert r["order 5_err_mesh"] == pytest.approx(r["order 5_amplitude"] / p["amplitude_mesh"] - 1, rel=1e-9)
    assert [r["fe_amplitude_orbit"] for r in orders["rows"]] == pytest.approx(
        [r["fe_amplitude_orbit"] for r in before["rows"]], rel=1e-7)        # the table's 8 digits
    out = write_page(tbeam_case, settings, curves, tmp_path / "reports", orders, keep_figures=page)
    html = (out / "index.html").read_text()
    assert "The FE's mesh at the most sensitive orbits" in html and "The FE's periodic orbits by shooting" in html
    assert len(pd.read_csv(out / "tables" / "fe_mesh.csv")) == 3


def test_refine_page_with_other_modes_solves_the_rom_side_again_at_the_pages_fe_points(monkeypatch, tbeam_case,
                                                                                        tmp_path):
    """refine_page(order_modes=10) on the committed page (12 modes): the order study is asked at the
    FE orbits of the page's rows with 10 modes, and its new rows are judged against the page's step study and
    judge as they stand (the step-converged and judged FE amplitudes unchanged, the errors those
    of the new amplitudes); the page says 10 modes. The ROM solver and the FE stages after the
    judge are stand-ins."""
    import shutil

    import validate.fe_judge as fj
    import validate.order_study as osd
    from tests.conftest import ROOT
    from validate.fe_frc_page import load_page, refine_page

    page = tmp_path / "tbeam_chen2022_fe_frc"
    shutil.copytree(ROOT / "reports" / "tbeam_chen2022_fe_frc", page)
    _, _, before = load_page(tbeam_case, page)
    asked = []

    def study(runs, points, modes=8, progress=True):
        asked.append((modes, [(p.curve, p.omega, p.w0, p.amplitude) for p in points]))
        rows = [{"curve": p.curve, "omega": p.omega, "w0": p.w0, "fe_amplitude": p.amplitude,
                 "fe_remaining": p.remaining, "slope": r["slope"],
                 **{f"{o}_amplitude": p.amplitude * 1.002 for o in osd.ORDERS}}
                for p, r in zip(points, before["rows"])]
        for r in rows:
            for o in osd.ORDERS:
                r[f"{o}_err"] = r[f"{o}_amplitude"] / r["fe_amplitude"] - 1
        osd.frequency_errors(rows)
        return {"rows": rows, "summary": osd.summarize(rows)}

    monkeypatch.setattr(osd, "order_study", study)
    monkeypatch.setattr(fj, "shooting_judge", lambda case, judge, settings, **kw: before["orbits"])
    monkeypatch.setattr(fj, "mesh_stage", lambda case, study, settings, **kw: None)
    settings, _, orders = refine_page(tbeam_case, page, 1, order_modes=10)
    assert settings.order_modes == 10
    assert asked == [(10, [(r["curve"], r["omega"], r["w0"], r["fe_amplitude"]) for r in before["rows"]])]
    step = [(r, b) for r, b in zip(orders["rows"], before["rows"]) if b["step_refined"]]
    judged = [(r, b) for r, b in zip(orders["rows"], before["rows"]) if b["judged"]]
    assert step and judged
    for r, b in step:
        assert r["fe_amplitude_converged"] == pytest.approx(b["fe_amplitude_converged"], rel=1e-7)
        assert r["exact_err_converged"] == pytest.approx(r["exact_amplitude"] / r["fe_amplitude_converged"] - 1)
    for r, b in judged:
        assert r["fe_amplitude_judged"] == pytest.approx(b["fe_amplitude_judged"], rel=1e-7)
        assert r["order 5_err_judged"] == pytest.approx(r["order 5_amplitude"] / r["fe_amplitude_judged"] - 1)
    assert orders["summary"]["models"]["exact"]["within_target_judged"] >= 0
    # the page's own mode count asks for no ROM solve
    asked.clear()
    refine_page(tbeam_case, page, 1)
    assert asked == []


def test_refine_page_without_a_page_or_with_mesh_points_zero_is_one_line(capsys, tmp_path):
    """--refine-page needs a page in --out and --mesh-points N: either missing is one line."""
    test_bad_input_is_one_line(["--refine-page", "--mesh-points", "2"], "no fe-frc page with a ROM-order study there",
                               capsys, tmp_path)
    test_bad_input_is_one_line(["--refine-page"], "--refine-page: expected --mesh-points N", capsys, tmp_path)
    test_bad_input_is_one_line(["--refine-page", "--mesh-points", "2", "--order-modes", "0"],
                               "--order-modes 0: expected an integer in 1..12 with --refine-page", capsys, tmp_path)


def test_the_mode_study_traces_each_point_to_its_own_fe_orbit(monkeypatch, tbeam_case, tmp_path):
    """mode_study asks the order study's rom_errors for each point with that point's FE orbit as
    the target -- two orbits at one Omega of a hysteresis zone keep their own -- and files each
    returned row under its point, at every mode count. rom_errors is a stand-in."""
    import validate.order_study as osd
    from validate.cache import Cache
    from validate.fe_judge import mode_study
    from validate.runs import Runs

    asked = []

    def errors(case, orbits, n, progress, omega_range=None):
        assert omega_range == (31.6, 32.6)
        asked.append((n, [(o.omega, o.amplitude) for o in orbits]))
        return [{"exact_amplitude": o.amplitude * (1 + 1e-3 * n)} for o in orbits]

    monkeypatch.setattr(osd, "rom_errors", errors)
    pts = [{"curve": "FRC w0=0.0012", "omega": 32.11, "w0": 0.0012, "fe_amplitude": 0.14, "amplitude_orbit": 0.141},
           {"curve": "FRC w0=0.0012", "omega": 32.11, "w0": 0.0012, "fe_amplitude": 0.03, "amplitude_orbit": 0.031},
           {"curve": "force Omega=32.05", "omega": 32.05, "w0": 0.0008, "fe_amplitude": 0.12}]
    got = mode_study(tbeam_case, pts, runs=Runs(tbeam_case, Cache(tmp_path)), modes=(8, 12), omega_range=(31.6, 32.6),
                     progress=False)
    assert asked == [(8, [(32.11, 0.141), (32.11, 0.031)]), (12, [(32.11, 0.141), (32.11, 0.031)])]
    assert [q["fe_amplitude"] for q in got["points"]] == [0.14, 0.03]          # the force point is not traced
    assert got["points"][1]["exact_n12"] == pytest.approx(0.031 * 1.012)
