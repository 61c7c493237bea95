"""FE steady states along Omega started from ROM orbits (validate.fe_sweep, ``gmmval fe-sweep``).

Default run (< 60 s): a coarse ANCF mesh (8/8/6 elements: omega_1 within 1e-7 of converged,
tests/test_fem_transient.py) and two Omegas far above the first resonance (32.66 and 33.0
rad/s, 24 and 37 half-power half-bandwidths from omega_1 = 32.063), where the LAGRANGE ROM and
the FE agree closely and a start on the ROM orbit leaves almost no transient; 2 s simulated per
run. Also: the exactly inextensible start state, the ROM's two stable orbits inside its
hysteresis zone, and the bistability verdict on constructed tables.

Slow: the measured finding at w0 = 0.0008 m near the first resonance (printed by `gmmval fe-sweep cases/tbeam_chen2022.toml --w0 0.0008 --omegas 32.15 --starts LAGRANGE,CNDM`).
"""
import json

import numpy as np

from validate.runs import Runs
import pandas as pd
import pytest

from validate.cli import main

from .conftest import TBEAM

COARSE = {"elements_per_beam": [8, 8, 6]}
W0 = 8e-4
FAR = [32.66, 33.0]


@pytest.fixture(scope="module")
def far_sweep(tbeam_case, tmp_path_factory):
    from validate.cache import Cache
    from validate.fe_sweep import fe_sweep

    root = tmp_path_factory.mktemp("fe-sweep-cache")
    cache = Cache(root)
    runs, roms = fe_sweep(tbeam_case, W0, FAR, ("LAGRANGE",), t_max=2.0, fem_overrides=COARSE, runs=Runs(tbeam_case, cache),
                          progress=False, rom_step=0.05)
    return runs, roms, root, cache


def test_table_structure(far_sweep):
    runs, roms, _, cache = far_sweep
    assert cache.stats.computed == 2 and cache.stats.hits == 0
    for col in ("omega", "start_model", "start_branch", "start_amplitude", "fe_amplitude", "fe_mean", "fe_limit",
                "remaining", "ended", "sim_time", "wall_time"):
        assert col in runs.columns, col
    assert sorted(runs["omega"]) == FAR
    # far from resonance the LAGRANGE ROM has one orbit per Omega
    assert list(runs["start_branch"]) == ["single", "single"]
    assert set(runs["ended"]) <= {"converged", "max_time"}
    assert np.all(runs["sim_time"] > 1.9) | np.all(runs["ended"] == "converged")
    assert np.all(runs["wall_time"] > 0)
    assert list(roms.columns) == ["omega", "model", "branch", "amplitude", "mean"]
    # the LAGRANGE ROM integrated from its own periodic orbit stays on it (shooting tolerance,
    # RK4 at the shooting's steps): its "transient" amplitude is the orbit's
    np.testing.assert_allclose(runs["LAGRANGE_transient"], runs["start_amplitude"], rtol=1e-5)


def test_fe_agrees_with_lagrange_start_far_from_resonance(far_sweep):
    """FE / LAGRANGE = 0.99965 at 32.34 rad/s (`gmmval fem-response cases/tbeam_chen2022.toml --omega 32.34 --w0 0.0008 --start rom`, default mesh, converged run); 24-37
    half-bandwidths from resonance the step's O(h^2) shift of omega_1 (~5e-6 relative) moves the
    amplitude by < 1e-4, and the coarse mesh's omega_1 error is 1e-7. What remains is the ROM's
    own truncation, of relative order (A/L)^2 below its 0.04 % at 32.34: 0.2 % is a bound with a
    5x margin. A start on the orbit leaves a transient below that after 2 s (multiplier ~0.995
    per period applied to a start mismatch of the same order)."""
    runs = far_sweep[0]
    ratio = runs["fe_amplitude"] / runs["start_amplitude"]
    assert np.all(np.abs(ratio - 1) < 2e-3), ratio.tolist()
    # the base-relative mean offset (the quadratic terms' signature) has the ROM's sign
    # (LAGRANGE: -1.2e-4 m at 32.34) and is a small fraction of the amplitude
    assert np.all(runs["fe_mean"] < 0) and np.all(np.abs(runs["fe_mean"]) < 0.02 * runs["fe_amplitude"])


def test_cached_rerun_and_cli(far_sweep, capsys):
    runs, _, root, _ = far_sweep
    rc = main(["fe-sweep", str(TBEAM), "--w0", str(W0), "--omegas", ",".join(map(str, FAR)), "--starts", "LAGRANGE",
               "--t-max", "2", "--set", "fem.elements_per_beam=[8,8,6]", "--cache", str(root), "--json",
               "--no-progress"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    # --set changes the case's model hash, so the CLI's entries are its own; run it twice
    assert out["cache"]["computed"] == 2
    rc = main(["fe-sweep", str(TBEAM), "--w0", str(W0), "--omegas", ",".join(map(str, FAR)), "--starts", "LAGRANGE",
               "--t-max", "2", "--set", "fem.elements_per_beam=[8,8,6]", "--cache", str(root), "--json",
               "--no-progress"])
    again = json.loads(capsys.readouterr().out)
    assert again["cache"] == {"hits": 2, "computed": 0, "corrupt": 0}
    assert again["runs"] == out["runs"]
    fe = pd.DataFrame(out["runs"])
    # the CLI's mesh override is the same mesh as the fixture's keyword override: the same
    # numbers up to the start orbit's shooting tolerance (~1e-9; measured 3e-11)
    np.testing.assert_allclose(np.sort(fe["fe_amplitude"]), np.sort(runs["fe_amplitude"]), rtol=1e-8)
    assert out["verdict"]["bistable"] in (False, None)
    assert all(abs(r["start_ratio"] - 1) < 2e-3 for r in out["rom"])


def test_cli_text_and_bad_input(far_sweep, capsys, tmp_path):
    root = far_sweep[2]
    csv = tmp_path / "runs.csv"
    args = ["fe-sweep", str(TBEAM), "--w0", str(W0), "--omegas", ",".join(map(str, FAR)), "--starts", "LAGRANGE",
            "--t-max", "2", "--set", "fem.elements_per_beam=[8,8,6]", "--cache", str(root), "--no-progress"]
    assert main(args + ["--csv", str(csv)]) == 0
    text = capsys.readouterr().out
    assert "verdict:" in text and "FE/ROM" in text and "LAGRANGE" in text
    assert len(pd.read_csv(csv)) == 2 and not list(tmp_path.glob(".fe-sweep-*"))
    for bad, word in ((["--omegas", "32,x"], "--omegas"), (["--omega-range", "33", "32", "--points", "3"], "--omega-range"),
                      (["--starts", "FOO"], "--starts"), (["--t-max", "-1"], "--t-max")):
        a = ["fe-sweep", str(TBEAM), "--w0", str(W0)] + (bad if "--omegas" in bad else ["--omegas", "33"] + bad)
        assert main(a) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0]


def test_inextensible_start_state_has_no_axial_strain(tbeam_case):
    """The FE start built from the ROM orbit at the LAGRANGE peak (slopes up to 0.43 rad): with
    the exact foreshortening every node's slope has |r'| = 1 and d|r'|/dt = 0 (to the splines'
    interpolation error, measured 1e-9 and 3e-7 1/s), while the second-order u = -1/2 int v'^2
    of (7) leaves |r'| - 1 ~ v'^4/8 (measured 3.7e-5 at this orbit's start phase: EA x strain =
    180 N on the 12 x 2 mm strip) and a strain rate 0.02 1/s -- the axial shock that made the
    FE's first Newton steps diverge on the default mesh."""
    from fem.build import build_model, resolve_settings
    from fem.transient import BaseMotion, _initial_coordinates
    from gmm.dynamics import orbit_state, rom_response
    from gmm.models import build_rom
    from gmm.modes import modes_from_case

    rom = build_rom(tbeam_case, "LAGRANGE", 4)
    res = rom_response(rom, 32.05, W0)
    assert res.amplitude > 0.1
    modes = modes_from_case(tbeam_case, 4)
    st = resolve_settings(tbeam_case, {})
    motion = BaseMotion(w0=W0, omega=32.05)
    model = build_model(tbeam_case, st, base_motion=st.base_motion, motion=motion, sensors=False)

    def max_strain(state):
        q, qd = _initial_coordinates(model, motion, state, state.t0)
        worst, worst_rate = 0.0, 0.0
        for bm in model.beams:
            idx = model.node_indices(bm.nodes)
            s = bm.axis[None, :] + q[idx[:, 2:4]]
            worst = max(worst, np.abs(np.linalg.norm(s, axis=1) - 1).max())
            worst_rate = max(worst_rate, np.abs(np.sum(s * qd[idx[:, 2:4]], axis=1)).max())
        return worst, worst_rate

    exact = max_strain(orbit_state(modes, res))
    second = max_strain(orbit_state(modes, res, kinematics="second_order"))
    assert second[0] > 1e-5 and second[1] > 1e-3, second
    assert exact[0] < 1e-8 and exact[1] < 1e-5, exact


def test_rom_orbits_both_branches_in_hysteresis_zone(tbeam_case):
    """CNDM, 4 modes, w0 = 0.0008: hysteresis zone 32.1435..32.1770 (traced folds: `gmmval rom-sweep cases/tbeam_chen2022.toml --model CNDM --w0 0.0008 --omega-range 32.0 32.3 --points 61`).
    Inside it the up- and down-sweep orbits coexist, both stable, the upper > 1.3x the lower;
    outside (32.3) one orbit."""
    from validate.fe_sweep import rom_orbits

    o = rom_orbits(tbeam_case, "CNDM", W0, [32.16, 32.3], step=0.02, pad=0.15)
    inside = o[32.16]
    assert [b for b, _ in inside] == ["lower", "upper"]
    (_, lo), (_, hi) = inside
    assert lo.info["stable"] and hi.info["stable"]
    assert hi.amplitude > 1.3 * lo.amplitude
    assert [b for b, _ in o[32.3]] == ["single"]


def _runs(rows):
    cols = ["omega", "start_model", "start_branch", "start_amplitude", "fe_amplitude", "fe_mean", "fe_limit",
            "remaining", "multiplier", "fit_residual", "ended", "sim_time", "wall_time", "cpu_time", "w0", "start_mean"]
    return pd.DataFrame([dict(zip(cols, r + ("max_time", 10.0, 10.0, 5.0, W0, 0.0))) for r in rows])


def test_bistability_verdict():
    from validate.fe_sweep import bistability

    T = 2 * np.pi / 32.1
    # two starts settled 30 % apart: bistable; two settled within 0.1 %: one orbit
    two = _runs([(32.1, "CNDM", "upper", 0.12, 0.118, -1e-3, 0.118, 1e-3, 0.99, 0.5),
                 (32.1, "LAGRANGE", "single", 0.07, 0.0801, -1e-3, 0.080, 1e-3, 0.99, 0.5),
                 (32.3, "CNDM", "single", 0.016, 0.0159, -1e-4, 0.0159, 1e-4, 0.99, 0.5),
                 (32.3, "LAGRANGE", "single", 0.017, 0.01591, -1e-4, 0.01591, 1e-4, 0.99, 0.5)])
    v = bistability(two)
    assert v["bistable"] is True and v["bistable_at"] == [32.1]
    assert v["fe_peak"]["omega"] == 32.1 and v["fe_peak"]["amplitude"] == 0.118
    one = two[two["omega"] == 32.3]
    assert bistability(one)["bistable"] is False
    assert bistability(one)["per_omega"][0]["state"] == "one orbit"
    # unsettled runs 10 s long with multiplier 0.996 per period: r = 0.996^(10/T) = 0.815. The
    # upper start 120 mm ending at 70 + 50 r mm heads for 70 mm, where the other run is: one
    # orbit on its way; ending at 118 mm it heads for 109 mm: two orbits or an unfinished run
    r = 0.996 ** (10.0 / T)
    rows = lambda end_hi: _runs([(32.1, "CNDM", "upper", 0.12, end_hi, 0, np.nan, 0.3, 0.996, 0.5),
                                 (32.1, "LAGRANGE", "single", 0.07, 0.07, 0, np.nan, 0.01, 0.996, 0.5)])
    conv = bistability(rows(0.07 + 0.05 * r))
    assert conv["bistable"] is False and conv["per_omega"][0]["state"] == "converging"
    assert conv["per_omega"][0]["heading_hi"] == pytest.approx(0.07)
    assert conv["per_omega"][0]["closure"] == pytest.approx(1 - r)
    und = bistability(rows(0.118))
    assert und["bistable"] is None and und["per_omega"][0]["state"] == "undecided"
    assert und["per_omega"][0]["heading_hi"] == pytest.approx((0.118 - 0.12 * r) / (1 - r))
    # the same run after 20 s at 0.110 (moved 8 %) where the LAGRANGE ROM from its start is at
    # 0.1115 (1.4 % off) and LAGRANGE has one orbit here: it tracks LAGRANGE; 5 % off: undecided
    roms = pd.DataFrame({"omega": [32.1], "model": ["LAGRANGE"], "branch": ["single"], "amplitude": [0.07],
                         "mean": [0.0]})
    slow = rows(0.110).assign(sim_time=20.0, LAGRANGE_transient=[0.1115, 0.07])
    assert bistability(slow, roms=roms)["per_omega"][0]["state"] == "tracks LAGRANGE"
    assert bistability(slow, roms=roms)["bistable"] is False
    assert bistability(slow)["bistable"] is None                    # without the ROM table: undecided
    off = slow.assign(LAGRANGE_transient=[0.1155, 0.07])
    assert bistability(off, roms=roms)["bistable"] is None


@pytest.mark.slow
def test_fe_has_one_orbit_inside_the_cndm_hysteresis_zone(tbeam_case, tmp_path):
    """The measured finding, at Omega = 32.15 rad/s, w0 = 0.0008 m, default
    mesh and step, 20 s per run (~5-15 min wall): inside the 4-mode CNDM's hysteresis zone
    (32.1435..32.1770) the CNDM has two stable orbits (51.9 and 122.6 mm); the FE started on
    either heads for the orbit the FE reaches from the LAGRANGE start, 39.5 mm, which is
    within 1 % of the LAGRANGE ROM (39.64 mm) -- so the FE has no second orbit here, and its
    response curve is the LAGRANGE one, not the CNDM's."""
    from validate.cache import Cache
    from validate.fe_sweep import bistability, fe_sweep

    runs, roms = fe_sweep(tbeam_case, W0, [32.15], ("LAGRANGE", "CNDM"), t_max=20.0, runs=Runs(tbeam_case, Cache(tmp_path)),
                          progress=False)
    assert len(runs) == 3 and not any(str(e).startswith("failed") for e in runs["ended"])
    lag = runs[runs["start_model"] == "LAGRANGE"].iloc[0]
    cndm = runs[runs["start_model"] == "CNDM"].sort_values("start_amplitude")
    # the LAGRANGE start is (nearly) the FE orbit: settled to < 0.5 %, within 1 % of the ROM
    # (measured -0.32 %: the step's O(h^2) shift of omega_1 and the ROM's truncation)
    assert lag["remaining"] < 5e-3
    assert abs(lag["fe_amplitude"] / lag["start_amplitude"] - 1) < 0.01
    # ... and far from both CNDM orbits (> 20 %: measured -24 % and -68 %)
    assert np.all(lag["fe_amplitude"] < 0.8 * cndm["start_amplitude"].to_numpy())
    # both CNDM starts move towards it (measured: 20 % and 11 % of the gap closed in 20 s), and
    # each follows the LAGRANGE ROM's transient from the same start (measured 0.6 % and 1.4 %;
    # that ROM lingers near 115 mm from the upper start, then collapses at 30-50 s)
    for _, r in cndm.iterrows():
        gap0, gap1 = r["start_amplitude"] - lag["fe_amplitude"], r["fe_amplitude"] - lag["fe_amplitude"]
        assert 0 < gap1 < 0.95 * gap0, (r["start_branch"], gap0, gap1)
        assert abs(r["fe_amplitude"] / r["LAGRANGE_transient"] - 1) < 0.02
    v = bistability(runs, roms=roms)
    assert v["bistable"] is False and v["per_omega"][0]["state"] in ("converging", "tracks LAGRANGE")


def test_unsettled_runs_run_again_longer_from_the_same_start(far_sweep):
    """``settle_t_max``: a run that ends unsettled at t_max runs again from its start for longer,
    as its own cache entry -- the row is the longer run's, the same numbers as a sweep asked for
    that duration outright; a settled run is not run again."""
    from validate.fe_sweep import fe_sweep

    runs0, _, _, cache = far_sweep
    assert set(runs0["ended"]) == {"max_time"}, "2 s is too short to settle: the premise of this test"
    before = cache.stats.computed
    kw = dict(fem_overrides=COARSE, progress=False, rom_step=0.05)
    from validate.case import load_case

    tb = load_case(TBEAM)
    longer, _ = fe_sweep(tb, W0, FAR, ("LAGRANGE",), t_max=2.0, settle_t_max=3.0, runs=Runs(tb, cache), **kw)
    assert cache.stats.computed - before == 2          # the 2 s runs were hits, the 3 s runs new
    assert list(longer["extended_from"]) == [2.0, 2.0]
    assert np.all(longer["sim_time"] > 2.5)
    direct, _ = fe_sweep(tb, W0, FAR, ("LAGRANGE",), t_max=3.0, runs=Runs(tb, cache), **kw)
    # entries of their own: the extended runs keep only their last periods (fe_sweep.tail_job)
    assert cache.stats.computed - before == 4
    np.testing.assert_array_equal(longer["fe_amplitude"], direct["fe_amplitude"])
    np.testing.assert_array_equal(longer["remaining"], direct["remaining"])
    # nothing to extend: a settle time not above t_max leaves every row as it was
    same, _ = fe_sweep(tb, W0, FAR, ("LAGRANGE",), t_max=2.0, settle_t_max=2.0, runs=Runs(tb, cache), **kw)
    assert np.all(np.isnan(same["extended_from"]))
    np.testing.assert_array_equal(same["fe_amplitude"], runs0["fe_amplitude"])
