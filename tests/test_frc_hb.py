"""The report's frequency responses by harmonic balance: the run layer's HB sweeps, the hysteresis
zones of their traced curves, and the stable orbits a ROM has at a point.

Everything here is ROM-only (no FE run): the T-beam's 4-mode sweeps at w0 = 0.0008 m over the
case's sweep range by HB take about a second each.
"""
import numpy as np
import pytest

from validate.cache import Cache
from validate.curves import from_sweep
from validate.runs import Runs

W0 = 0.0008


@pytest.fixture(scope="module")
def runs(tbeam_case, tmp_path_factory):
    return Runs(tbeam_case, Cache(tmp_path_factory.mktemp("hbcache")))


@pytest.fixture(scope="module")
def sweeps(tbeam_case, runs):
    lo, hi = tbeam_case.excitation.sweep
    return {m: [runs.rom_sweep(m, W0, lo, hi, 41, d, 4) for d in ("up", "down")]
            for m in ("LAGRANGE", "CNDM", "INDM")}


def hysteresis_zones(sweeps, w0):
    """Per model, the interval between the outermost folds of its traced curve at w0."""
    out = {}
    for m, ss in sweeps.items():
        zone = from_sweep(next(s for s in ss if np.isclose(s.fixed, w0))).hysteresis
        if zone is not None:
            out[m] = zone
    return out


def stable(runs, case, model, omega):
    """The amplitudes of the stable orbits of the 4-mode ROM at omega, each corrected by Newton at
    fixed omega from the traced curve (:func:`gmm.hb_continuation.solutions_at`), and the
    stability of every orbit there, by amplitude."""
    from gmm import hb_continuation as hc
    from gmm.models import build_rom

    lo, hi = case.excitation.sweep
    rom = build_rom(case, model, 4)
    sols = sorted(hc.solutions_at(rom, hc.trace(rom, "omega", W0, lo, hi), omega), key=lambda s: s.amplitude)
    return [s.amplitude for s in sols if s.point.stable], {"stable": [bool(s.point.stable) for s in sols]}


def test_report_sweeps_are_hb_with_the_traced_curve(sweeps):
    for ss in sweeps.values():
        for s in ss:
            assert s.info["method"] == "hb" and len(s.info["curve"]["values"]) > 41


def test_hysteresis_zones_bend_as_the_models_do(sweeps):
    """CNDM hardens (its zone lies above the LAGRANGE peak), INDM softens (below it), LAGRANGE has
    no jump at w0 = 0.0008 m (tests/test_studies.py shows the same by shooting)."""
    zones = hysteresis_zones(sweeps, W0)
    assert "LAGRANGE" not in zones
    c = sweeps["LAGRANGE"][0].info["curve"]
    peak = c["values"][int(np.argmax(c["amplitude"]))]
    (ca, cb), (ia, ib) = zones["CNDM"], zones["INDM"]
    assert peak < ca < cb and ia < ib < peak
    # each zone is bounded by the up sweep's jump at one end and the down sweep's at the other
    for m, (a, b) in zones.items():
        up, down = sweeps[m]
        assert sorted([*up.jumps, *down.jumps]) == pytest.approx([a, b], abs=1e-9)


def test_two_stable_orbits_inside_a_zone_one_outside(sweeps, runs, tbeam_case):
    """Inside INDM's zone its HB curve has two stable orbits and an unstable one between them: the
    up sweep follows one stable orbit, the down sweep the other (read off the same curve at a grid
    value inside the zone, so equal to the Newton-corrected orbits there); outside, one orbit."""
    a, b = hysteresis_zones(sweeps, W0)["INDM"]
    up, down = sweeps["INDM"]
    k = next(i for i, om in enumerate(up.values) if a + 0.1 * (b - a) < om < b - 0.1 * (b - a))
    om = up.values[k]
    br, o = stable(runs, tbeam_case, "INDM", om)
    assert len(br) == 2 and o["stable"] == [True, False, True]
    j = int(np.argmin(np.abs(down.values - om)))
    assert sorted([up.amplitude[k], down.amplitude[j]]) == pytest.approx(br, rel=1e-6)
    assert len(stable(runs, tbeam_case, "INDM", 33.0)[0]) == 1
    assert len(stable(runs, tbeam_case, "LAGRANGE", om)[0]) == 1


def test_shooting_orbit_is_one_of_the_hb_orbits(sweeps, runs, tbeam_case):
    """The orbit the report compares (shooting from the linear orbit) is one of the HB orbits at
    that point, to the HB-vs-shooting agreement of tests/test_hb.py (0.1 %)."""
    a, b = hysteresis_zones(sweeps, W0)["INDM"]
    om = 0.5 * (a + b)
    orbit = runs.rom_response("INDM", om, W0, 4)
    br, _ = stable(runs, tbeam_case, "INDM", om)
    assert len(br) == 2 and min(abs(x / orbit.amplitude - 1) for x in br) < 1e-3
