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
])
def test_bad_input_is_one_line(args, expected, capsys, tmp_path):
    from tests.conftest import TBEAM

    code = main(["fe-frc", str(TBEAM), "--out", str(tmp_path), "--no-progress", *args])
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
