"""The exudyn slewing model (fem.slewing) against ROM (b) and against itself.

Fast subset (default run, a few seconds each): Ng = 1 of both cases with the ``fast`` profile (8
Beam2D elements, h = 1 ms). Behind ``slow``: every gear ratio with the ``full`` profile, and the
FE's own mesh and step convergence.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from validate.slewing import compare_runs, relative_difference

ROOT = Path(__file__).resolve().parents[1]
NULL = ROOT / "cases" / "slewing_balthazar_null.toml"
COUPLED = ROOT / "cases" / "slewing_balthazar_coupled.toml"


@pytest.fixture(scope="module")
def cases():
    from validate.case import load_case

    return {"null": load_case(NULL), "coupled": load_case(COUPLED)}


@pytest.fixture(scope="module")
def runs(cases, tmp_path_factory):
    """FE and ROM (b), ideal and nonideal, Ng = 1, fast profile, both cases (run in a temp dir:
    exudyn writes nothing, but keep the cwd clean all the same)."""
    import os

    from fem.slewing import run_fem
    from validate.runs import cantilever_shapes
    from gmm.slewing_sim import simulate_rom_b

    cwd = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("fe"))
    try:
        out = {}
        for name, case in cases.items():
            run = case.slewing.fast
            for d in ("ideal", "nonideal"):
                out[name, "fem", d] = run_fem(case, 1.0, d, run, shapes=cantilever_shapes)
                out[name, "rom_b", d] = simulate_rom_b(case, 1.0, d, run)
        return out
    finally:
        os.chdir(cwd)


def test_fe_null_case_ideal_equals_nonideal(runs):
    a, b = runs["null", "fem", "ideal"], runs["null", "fem", "nonideal"]
    assert relative_difference(b["theta"], a["theta"]) < 1e-4
    assert relative_difference(b["tip"], a["tip"]) < 1e-4
    # and the small residual is the physics the ideal source leaves out (the beam's 6.1e-5 kg m^2
    # against J = 3.69 kg m^2), not noise: FE and ROM (b) see the same residual
    rb = relative_difference(runs["null", "rom_b", "nonideal"]["tip"], runs["null", "rom_b", "ideal"]["tip"])
    fe = relative_difference(b["tip"], a["tip"])
    assert fe == pytest.approx(rb, rel=0.05)


def test_fe_ideal_drive_imposes_the_motor_alone(runs):
    """The ideal FE hub follows the exact motor-alone theta(t) (the constraint is satisfied)."""
    fe, rb = runs["coupled", "fem", "ideal"], runs["coupled", "rom_b", "ideal"]
    assert relative_difference(fe["theta"], rb["theta"]) < 1e-9
    assert relative_difference(fe["current"], rb["current"]) < 1e-6


@pytest.mark.parametrize("drive", ["ideal", "nonideal"])
def test_fe_matches_rom_b_on_the_coupled_case_at_ng1(runs, drive):
    """The stated criterion is "a few percent" (3 %); the fast FE mesh (16 elements, h = 1 ms) is
    within 0.5 % on the peak tip deflection and 1e-3 on theta and theta'."""
    fe, rb = runs["coupled", "fem", drive], runs["coupled", "rom_b", drive]
    m = compare_runs(rb, fe)
    assert abs(m["tip_peak_rel"]) < 0.005
    assert m["theta_rel"] < 1e-3 and m["theta_dot_rel"] < 1e-3
    # modal amplitudes: FE deflection projected on the cantilever modes vs ROM (b)'s q. q2 (1.5 %
    # of q1) converges at 2nd order in the Beam2D mesh: 8 / 16 / 32 elements leave it 14.5 / 3.5 /
    # 0.8 % below ROM (b) (ROM (b) itself moves 0.3 % from 3 to 5 modes)
    assert abs(np.abs(rb["q1"]).max() / np.abs(fe["q1"]).max() - 1) < 0.005
    assert abs(np.abs(rb["q2"]).max() / np.abs(fe["q2"]).max() - 1) < 0.05
    # the root moment (FE: hub equation residual or constraint moment; ROM: -dH_beam/dt) and the
    # current, as time histories (nonideal: 0.8 % and 6e-5; ideal: phase drift of the undamped
    # free vibration after the manoeuvre, 1.9 %)
    assert m["root_moment_rel"] < 0.03 and m["current_rel"] < 1e-3
    # the deflection is genuinely large: tip slope above 0.1 rad
    assert fe.info["max_slope"] > 0.1


def test_fe_projection_reproduces_the_tip_deflection(runs):
    """sum_k phi_k(1) q_k from the projected amplitudes ~ the FE tip deflection (mode truncation
    only): a check of the projection itself."""
    from gmm.slewing_modes import CantileverModes

    fe = runs["coupled", "fem", "nonideal"]
    q = fe.modal()
    tip = q @ CantileverModes(q.shape[1]).phi(np.array([1.0]))[:, 0]
    assert relative_difference(tip, fe["tip"]) < 0.02


@pytest.mark.parametrize("name", ["null", "coupled"])
@pytest.mark.parametrize("drive", ["ideal", "nonideal"])
def test_fe_energy_balance_closes(runs, name, drive):
    fe = runs[name, "fem", drive]
    assert fe.energy_closure() < 0.01
    assert fe.beam_energy_closure() < 0.01


def test_fe_interaction_damps_the_beam(runs):
    """The paper's claim, in the FE: after the manoeuvre (U = 0 from 1.25 s) the nonideal beam
    vibrates less than the ideal one, which has no dissipation path at all."""
    i, n = runs["coupled", "fem", "ideal"], runs["coupled", "fem", "nonideal"]
    late = i.t > 1.5
    assert np.abs(n["tip"][late]).max() < 0.5 * np.abs(i["tip"][late]).max()


# --------------------------------------------------------------------------- slow: all Ng, full profile


@pytest.mark.slow
def test_full_profile_every_gear_ratio(cases, tmp_path):
    from validate.cache import Cache
    from validate.runs import Runs
    from validate.slewing import run_slewing, slewing_checks, slewing_metrics

    for name, case in cases.items():
        res = run_slewing(case, "full", runs=Runs(case, Cache(tmp_path / "c")), models=("rom_b", "fem"))
        assert not res.missing
        rows = slewing_checks(res)
        assert rows and all(r["ok"] for r in rows), [r for r in rows if not r["ok"]]
        if name == "coupled":
            mt = slewing_metrics(res)
            for m in ("rom_b", "fem"):
                d = [mt[f"ideal_vs_nonideal/{m}/Ng={g:g}/tip_rel"] for g in case.hub.gear_ratios]
                assert np.all(np.diff(d) < 0)


@pytest.mark.slow
def test_fe_mesh_and_step_convergence(cases, tmp_path, monkeypatch):
    """Peak tip deflection, coupled case, Ng = 1, nonideal: refining mesh and step together
    (8/1 ms, 16/0.5 ms, 32/0.25 ms) the changes shrink, and the finest FE is within 0.3 % of
    ROM (b) with 5 modes."""
    from fem.slewing import run_fem
    from validate.runs import cantilever_shapes
    from gmm.slewing_sim import simulate_rom_b

    case = cases["coupled"]
    run = replace(case.slewing.full, t_end=1.5)
    monkeypatch.chdir(tmp_path)
    peaks = [np.abs(run_fem(case, 1.0, "nonideal", run, shapes=cantilever_shapes, elements=ne, step=h)["tip"]).max()
             for ne, h in ((8, 1e-3), (16, 5e-4), (32, 2.5e-4))]
    d = np.abs(np.diff(peaks))
    assert d[1] < d[0]
    rb = np.abs(simulate_rom_b(case, 1.0, "nonideal", run, n=5)["tip"]).max()
    assert abs(rb / peaks[-1] - 1) < 3e-3


@pytest.mark.parametrize("hub", ["hinged", "case", "clamped"])
def test_hub_beam_frequencies_fe_vs_rom_b(cases, hub):
    """Linear limit of the hub-beam coupling, two independent models: the FE beam on a free hub
    of inertia J (Richardson-extrapolated from 64 and 128 Beam2D elements, 2nd order) against
    ROM (b)'s linearization with 8 modes. J = 0 is the hinged-free beam, J = 1e3 kg m^2 clamped-
    free, J = I_shaft + I_motor the coupled case at Ng = 1 (omega1 33.39 rad/s vs 28.71 clamped)."""
    from fem.slewing import hub_beam_frequencies
    from gmm.slewing_sim import rom_b_from_case
    from validate.motor import drive_from_case

    case = cases["coupled"]
    J = {"hinged": 0.0, "case": drive_from_case(case, 1.0).J, "clamped": 1e3}[hub]
    w64, w128 = (hub_beam_frequencies(case, 1.0, elements=ne, hub_inertia=J, n=2) for ne in (64, 128))
    fe = w128 + (w128 - w64) / 3.0
    rom = rom_b_from_case(case, 8).linear_frequencies(J=J)[:2]
    assert np.allclose(fe, rom, rtol=1e-4)
    assert np.all(np.abs(w128 - rom) < np.abs(w64 - rom))          # the FE converges to it


def test_fe_supports_the_nonlinear_rom_over_the_linear_one(runs, cases):
    """Coupled case, Ng = 1, ideal drive (tip slope 0.31 rad): the geometrically exact FE agrees
    with the full ROM (b) (peak 3e-4, tip(t) 1.5 %) far better than with its linear reduction
    (degree-2 Lagrangian with centrifugal stiffening: peak 1.2 %, tip(t) 5.3 %)."""
    from gmm.slewing_sim import simulate_rom_b

    case = cases["coupled"]
    fe, full = runs["coupled", "fem", "ideal"], runs["coupled", "rom_b", "ideal"]
    lin = simulate_rom_b(case, 1.0, "ideal", case.slewing.fast, variant="linear")
    m_full, m_lin = compare_runs(full, fe), compare_runs(lin, fe)
    assert abs(m_full["tip_peak_rel"]) < 0.1 * abs(m_lin["tip_peak_rel"])
    assert m_full["tip_rel"] < 0.5 * m_lin["tip_rel"]
    assert lin.energy_closure() < 1e-8          # the reduction is still a Lagrangian model


def test_residual_vibration_frequency_ideal_clamped_nonideal_between_clamp_and_free_hub(runs, cases):
    """After the manoeuvre (hub at rest) the ideal beam vibrates at the clamped-free omega1
    (28.71 rad/s; +0.1 % hardening at 7 cm); the nonideal one sees a hub held only by the shorted
    motor's back-emf damping, so its frequency lies between the clamped-free and the free-hub
    (33.39 rad/s) values: 31.0 rad/s in ROM (b) and FE alike."""
    from gmm.slewing_sim import rom_b_from_case
    from validate.motor import drive_from_case
    from validate.slewing import zero_crossing_frequency

    case = cases["coupled"]
    rom = rom_b_from_case(case, 3)
    w_clamped, w_free = rom.omega0[0], rom.linear_frequencies(J=drive_from_case(case, 1.0).J)[0]
    t_late = case.voltage.t_off + 0.25
    f = {k: zero_crossing_frequency(r.t[r.t > t_late], r["tip"][r.t > t_late])
         for k, r in runs.items() if k[0] == "coupled"}
    for model in ("fem", "rom_b"):
        assert f["coupled", model, "ideal"] == pytest.approx(w_clamped, rel=3e-3)
        assert w_clamped * 1.03 < f["coupled", model, "nonideal"] < w_free
    assert f["coupled", "fem", "nonideal"] == pytest.approx(f["coupled", "rom_b", "nonideal"], rel=2e-3)
