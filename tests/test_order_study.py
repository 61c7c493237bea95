"""The ROM-order study (validate.order_study): its FE points, its fits and summary, and the ROM side
checked by physics -- in the linear limit the three kinematic orders coincide; at the T-beam's
peak slope (0.41 rad) order 5 is an order of magnitude closer to the exact kinematics than order 3.
The FE side is fe_frc's (tests/test_fe_frc.py) and the judge run is tests/test_rom_order5.py's."""
import numpy as np
import pandas as pd
import pytest

from validate import order_study as osd
from validate.fe_frc import FrcCurve, distinct_orbits


def test_fit_recovers_a_power_law_and_needs_three_points():
    s = np.array([0.05, 0.1, 0.2, 0.3, 0.45, 0.6])
    assert osd.fit_exponent(s, 0.3 * s**4) == pytest.approx(4.0, abs=1e-9)      # 0.05 and 0.6 outside the window
    assert osd.fit_exponent(s, -0.02 * s**6) == pytest.approx(6.0, abs=1e-9)   # the sign does not matter
    assert osd.fit_exponent(s[:3], s[:3] ** 4) is None                          # only 0.1 and 0.2 in the window


def _row(curve, slope, e3, e5, ex):
    return {"curve": curve, "omega": 32.0, "w0": 0.0008, "fe_amplitude": 0.1, "fe_remaining": 1e-4, "slope": slope,
            "order 3_err": e3, "order 5_err": e5, "exact_err": ex}


def test_summary_counts_within_target_up_to_the_credible_slope():
    rows = [_row("FRC w0=0.0008", 0.2, 0.01, 0.002, 0.0005), _row("FRC w0=0.0008", 0.45, 0.05, -0.004, 0.001),
            _row("force Omega=32.05", 0.6, 0.2, 0.03, 0.002)]          # beyond 0.5 rad: not counted
    sm = osd.summarize(rows)
    assert sm["credible_points"] == 2 and sm["max_slope"] == 0.6
    m = sm["models"]
    assert m["order 5"]["within_target"] == 1 and m["exact"]["within_target"] == 2
    assert m["order 5"]["max_abs_err_credible"] == pytest.approx(0.004) and m["order 3"]["max_abs_err"] == 0.2
    assert m["order 3"]["worst"]["curve"] == "force Omega=32.05"


def test_frc_points_are_the_distinct_settled_orbits():
    runs = pd.DataFrame([{"omega": om, "start_model": m, "start_amplitude": s, "fe_amplitude": a, "remaining": r,
                          "ended": e} for om, m, s, a, r, e in [
        (32.0, "LAGRANGE", 0.05, 0.0600, 1e-4, "converged"), (32.0, "INDM", 0.12, 0.0601, 3e-4, "converged"),
        (32.1, "LAGRANGE", 0.03, 0.0400, 2e-4, "converged"), (32.1, "CNDM", 0.09, 0.0900, 1e-4, "converged"),
        (32.2, "LAGRANGE", 0.03, 0.0300, 0.05, "max_time")]])
    c = FrcCurve(w0=0.0008, runs=runs, roms=None, verdict={}, orbits=distinct_orbits(runs))
    pts = osd.frc_points([c])
    assert [(p.omega, round(p.amplitude, 5)) for p in pts] == [(32.0, 0.06005), (32.1, 0.04), (32.1, 0.09)]
    assert pts[0].remaining == 3e-4 and all(p.curve == "FRC w0=0.0008" for p in pts)


def test_rom_side_linear_limit_and_the_peak(tbeam_case):
    """Judged against the exact model's own amplitudes (standing in for the FE): at w0 = 1e-6 m all
    three orders agree to 1e-6 (the linear limit unchanged); at the peak (32.05 rad/s, 0.8 mm, 4 modes,
    slope ~0.41 rad) order 3 is off by more than 3 %, order 5 by less than a tenth of that."""
    tiny = osd.FeOrbit("FRC w0=1e-06", 32.05, 1e-6, 1.0, 0.0)
    peak = osd.FeOrbit("FRC w0=0.0008", 32.05, 0.0008, 1.0, 0.0)
    ref = osd.rom_errors(tbeam_case, [tiny, peak], modes=4, progress=False)
    # the exact amplitudes become the judge: the errors are then against the exact kinematics
    pts = [osd.FeOrbit(p.curve, p.omega, p.w0, r["exact_amplitude"], 0.0) for p, r in zip((tiny, peak), ref)]
    lin, top = osd.rom_errors(tbeam_case, pts, modes=4, progress=False)
    assert abs(lin["exact_err"]) < 1e-12
    assert abs(lin["order 3_err"]) < 1e-6 and abs(lin["order 5_err"]) < 1e-6
    assert 0.35 < top["slope"] < 0.45
    assert top["order 3_err"] > 0.03 and abs(top["order 5_err"]) < 0.1 * top["order 3_err"]
    assert top["order 3_stable"] and top["order 5_stable"]


def test_rom_errors_rows_come_in_the_order_of_the_points_across_interleaved_curves(tbeam_case):
    """Points of two curves interleaved: each row is its point's (curve and Omega), with the
    amplitude the same point gives alone -- the curves are traced group by group, the rows paired
    back with the points (fe_judge.mode_study zips them)."""
    a = osd.FeOrbit("FRC w0=0.0008", 31.8, 0.0008, 0.02, 0.0)
    b = osd.FeOrbit("FRC w0=1e-06", 31.8, 1e-6, 2e-5, 0.0)
    c = osd.FeOrbit("FRC w0=0.0008", 31.85, 0.0008, 0.025, 0.0)
    rows = osd.rom_errors(tbeam_case, [a, b, c], modes=4, progress=False)
    assert [(r["curve"], r["omega"]) for r in rows] == [(p.curve, p.omega) for p in (a, b, c)]
    alone = osd.rom_errors(tbeam_case, [b], modes=4, progress=False)[0]
    assert rows[1]["exact_amplitude"] == pytest.approx(alone["exact_amplitude"], rel=1e-9)
    assert rows[1]["exact_amplitude"] < 1e-3 < rows[0]["exact_amplitude"]


def test_a_lower_branch_point_of_a_few_is_found_with_the_curves_range(tbeam_case):
    """The 1.2 mm curve's lower orbit at 32.11 rad/s (FE 79.6 mm, inside the hysteresis zone) with
    one point of the left flank: traced only over those points' Omegas the hardening curve climbs
    the upper branch and never reaches the lower one (past the upper fold, ~32.14), so the ROM row
    is the upper orbit (~145 mm); with the page's range (31.6, 32.6) the lower orbit, within 1 %
    of the FE (4 modes here)."""
    pts = [osd.FeOrbit("FRC w0=0.0012", 31.975, 0.0012, 0.066, 0.0),
           osd.FeOrbit("FRC w0=0.0012", 32.11, 0.0012, 0.0796, 0.0)]
    alone = osd.rom_errors(tbeam_case, pts, modes=4, progress=False)[1]
    ranged = osd.rom_errors(tbeam_case, pts, modes=4, progress=False, omega_range=(31.6, 32.6))[1]
    assert alone["exact_amplitude"] > 0.13
    assert abs(ranged["exact_err"]) < 0.01 and abs(ranged["order 5_err"]) < 0.01


def test_frequency_error_uses_the_fe_curves_local_slope():
    """On a straight FE curve A = 10 (Omega - 32) (m per rad/s) a ROM 1 mm high at Omega = 32.01 passes
    the FE amplitude 1e-4 rad/s earlier: -(1e-3) / 10 / 32.01."""
    rows = [{"curve": "FRC w0=0.0008", "omega": om, "w0": 0.0008, "fe_amplitude": 10 * (om - 32.0),
             **{f"{o}_amplitude": 10 * (om - 32.0) + (1e-3 if om == 32.01 else 0.0) for o in osd.ORDERS}}
            for om in (32.005, 32.01, 32.015)]
    osd.frequency_errors(rows)
    mid = rows[1]
    assert mid["fe_slope"] == pytest.approx(10.0)
    assert mid["exact_freq_err"] == pytest.approx(-1e-3 / 10 / 32.01)
    assert rows[0]["order 3_freq_err"] == 0.0
