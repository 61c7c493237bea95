"""The corotational slewing hub-beam model (fem.corotational.hub) against exudyn's Beam2D model
(fem.slewing), the analytic limits, and itself.

Fast (default run): Ng = 1, fast profile (h = 1 ms). The corotational runs cost 0.1-0.6 s each
(16..128 elements); the Beam2D runs 1-3 s (16, 32 elements). Behind ``slow``: every gear ratio.
"""
from pathlib import Path

import numpy as np
import pytest

from validate.slewing import peak_difference, relative_difference

ROOT = Path(__file__).resolve().parents[1]
NULL = ROOT / "cases" / "slewing_balthazar_null.toml"
COUPLED = ROOT / "cases" / "slewing_balthazar_coupled.toml"
COROT = ["fem.element=corotational"]


@pytest.fixture(scope="module")
def cases():
    from validate.case import load_case

    return {"null": load_case(NULL, COROT), "coupled": load_case(COUPLED, COROT),
            "null_b2d": load_case(NULL), "coupled_b2d": load_case(COUPLED)}


@pytest.fixture(scope="module")
def runs(cases, tmp_path_factory):
    """Corotational (16 = the profile's mesh, 32, 64, 128 elements) and Beam2D (16, 32) runs, Ng = 1,
    fast profile, both drives, coupled case; null case at the profile's mesh."""
    import os

    from fem.slewing import run_fem
    from validate.runs import cantilever_shapes

    cwd = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("fe"))
    try:
        out = {}
        for d in ("ideal", "nonideal"):
            for name in ("coupled", "coupled_b2d", "null", "null_b2d"):
                case = cases[name]
                meshes = {"coupled": (16, 32, 64, 128), "coupled_b2d": (16, 32)}.get(name, (16,))
                for ne in meshes:
                    out[name, d, ne] = run_fem(case, 1.0, d, case.slewing.fast, shapes=cantilever_shapes, elements=ne)
        return out
    finally:
        os.chdir(cwd)


def test_dispatch_and_channels(runs):
    """``[fem] element = "corotational"`` runs the corotational model, with every channel of the
    Beam2D run; any other element keeps Beam2D."""
    c, b = runs["coupled", "nonideal", 16], runs["coupled_b2d", "nonideal", 16]
    assert c.provenance.settings["element"] == "corotational" and b.provenance.settings["element"] == "Beam2D"
    assert set(c.channels) == set(b.channels) and np.allclose(c.t, b.t)
    assert c.info["max_slope"] > 0.1               # large deflection: tip slope above 0.1 rad


@pytest.mark.parametrize("drive", ["ideal", "nonideal"])
def test_agrees_with_beam2d_to_beam2ds_mesh_error(runs, drive):
    """Corotational (128 elements, its mesh error < 1e-3 of every peak: test_mesh_convergence)
    vs Beam2D at 16 and 32 elements. The difference is Beam2D's own O(h^2) mesh error: it drops
    by > 2.5x from 16 to 32 elements, and at 32 it is below the Richardson estimate of Beam2D's
    remaining error, |B16 - B32| / 3, times 1.5 (the shear and rotary-inertia differences of the
    two formulations are ~1e-5 here: test_free_hub_frequencies). Measured at 32 (nonideal /
    ideal, max_t |diff| / max_t |ref|): theta 4.5e-7 / 0 (prescribed), tip 8.1e-4 / 5.4e-3 (the
    ideal one a phase drift of the undamped free vibration), root moment 4.7e-3 / 8.1e-3, beam
    kinetic energy 6.2e-5 / 1.9e-4, strain energy 4.4e-4 / 5.1e-3."""
    c = runs["coupled", drive, 128]
    b16, b32 = runs["coupled_b2d", drive, 16], runs["coupled_b2d", drive, 32]
    for k in ("tip", "q1", "e_beam_kinetic", "e_strain"):
        d16, d32 = relative_difference(b16[k], c[k]), relative_difference(b32[k], c[k])
        assert d32 < d16 / 2.5, (k, d16, d32)
        assert d32 < 1.5 * relative_difference(b16[k], b32[k]) / 3.0 + 1e-6, (k, d16, d32)
    # the root moment converges more slowly in Beam2D's nonideal run (1.0e-2 -> 4.7e-3), where it
    # is the hub equation's residual J theta'' - (Ng Kt i - Ng^2 Cm theta'), a difference of two
    # terms each ~10x the moment (the corotational one is the beam's own -(M a + f_int)_theta)
    d16, d32 = (relative_difference(b["root_moment"], c["root_moment"]) for b in (b16, b32))
    assert d32 < d16 / 2 and d32 < 1e-2, (d16, d32)
    # peaks (q2, 1.5 % of q1, converges from below in Beam2D: 3.6 % / 0.67 % at 16 / 32, nonideal)
    for k in ("tip", "q1", "q2", "e_strain"):
        p16, p32 = abs(peak_difference(b16[k], c[k])), abs(peak_difference(b32[k], c[k]))
        assert p32 < p16 / 2.5 and p32 < 0.02, (k, p16, p32)
    # what the hub sees: theta and the current agree to 1e-5 (nonideal)
    assert relative_difference(b32["theta"], c["theta"]) < 1e-5
    assert relative_difference(b32["current"], c["current"]) < 3e-5


@pytest.mark.parametrize("drive", ["ideal", "nonideal"])
def test_mesh_convergence_order_two(runs, drive):
    """Peaks of |tip|, |q1| and the strain energy at 16/32/64/128 elements: observed order
    log2(d1/d2) = 2.0 (the linear-centreline mass, O(h^2); the stiffness is exact to O(h^4)),
    nonideal 2.00-2.01 on 32/64/128, ideal 1.9-2.0."""
    for k in ("tip", "q1", "e_strain"):
        p = [np.abs(runs["coupled", drive, ne][k]).max() for ne in (16, 32, 64, 128)]
        d = np.abs(np.diff(p))
        order = np.log2(d[1] / d[2])
        assert 1.8 < order < 2.2, (k, p, order)
        assert d[2] / p[-1] < 1e-4                   # 64 -> 128 elements: the mesh is converged


@pytest.mark.parametrize("drive", ["ideal", "nonideal"])
def test_energy_balance_closes(runs, drive):
    """Input = resistive + friction + magnetic + hub + beam kinetic + strain (nonideal: 1.1e-6 of
    the input), and the beam's own balance, work of the hub = its energy (3.7e-4 nonideal, 4.1e-4
    ideal, the same as Beam2D's: the trapezoidal quadrature of the channels on the 1 ms grid)."""
    for name in ("coupled", "null"):
        c = runs[name, drive, 16]
        assert c.energy_closure() < (1e-5 if drive == "nonideal" else 1e-3)
        assert c.beam_energy_closure() < 1e-3
    c, b = runs["coupled", drive, 16], runs["coupled_b2d", drive, 16]
    assert c.beam_energy_closure() == pytest.approx(b.beam_energy_closure(), rel=0.1)


def test_energy_residual_is_second_order_in_the_step(cases, tmp_path):
    """The beam balance's residual is the O(h^2) of the scheme and quadrature, not a model error:
    halving the step divides it by ~4 (measured 3.7e-4 -> 9.3e-5, nonideal, coupled)."""
    from dataclasses import replace

    from fem.slewing import run_fem
    from validate.runs import cantilever_shapes

    case = cases["coupled"]
    run = replace(case.slewing.fast, t_end=1.5)
    cl = [run_fem(case, 1.0, "nonideal", run, shapes=cantilever_shapes, step=h).beam_energy_closure()
          for h in (1e-3, 5e-4)]
    assert 3.5 < cl[0] / cl[1] < 4.5, cl


def test_null_case_ideal_equals_nonideal(runs):
    """Printed J = 3.69 kg m^2: ideal and nonideal agree to 1e-4, and the small residual is the
    physics the ideal source leaves out (the beam's reaction), the same in Beam2D (within 5 %)."""
    a, b = runs["null", "ideal", 16], runs["null", "nonideal", 16]
    assert relative_difference(b["theta"], a["theta"]) < 1e-4
    assert relative_difference(b["tip"], a["tip"]) < 1e-4
    ba, bb = runs["null_b2d", "ideal", 16], runs["null_b2d", "nonideal", 16]
    assert relative_difference(b["tip"], a["tip"]) == pytest.approx(relative_difference(bb["tip"], ba["tip"]), rel=0.05)


def test_ideal_drive_imposes_the_motor_alone_exactly(runs, cases):
    """The prescribed root rotation is exact (Dirichlet, no penalty): theta, theta' equal the
    motor-alone solution to round-off."""
    from validate.motor import motor_alone

    c = runs["coupled", "ideal", 16]
    ms = motor_alone(cases["coupled"], 1.0)(c.t[::50])
    assert np.abs(c["theta"][::50] - ms.theta).max() < 1e-12 * np.abs(ms.theta).max()
    assert np.abs(c["theta_dot"][::50] - ms.theta_dot).max() < 1e-12 * np.abs(ms.theta_dot).max()


@pytest.mark.parametrize("hub,slow", [("hinged", False), ("case", False), ("clamped", False),
                                      pytest.param("hinged", True, marks=pytest.mark.slow),
                                      pytest.param("clamped", True, marks=pytest.mark.slow)])
def test_free_hub_frequencies(cases, hub, slow):
    """Linear limit from the tangent at rest: the corotational beam on a free hub of inertia J,
    Richardson-extrapolated from 64 and 128 elements (order 2: measured 1.99-2.00), against the
    analytic clamped-free (J = 1e3 kg m^2; beta L = 1.87510, 4.69409) and hinged-free (J = 0;
    tan bL = tanh bL: 3.92660, 7.06858) Euler-Bernoulli frequencies: measured -0.4 / -3.7 ppm
    (clamped) and -3.1 / -8.2 ppm (hinged), the same from 128/256 elements, so not mesh error but
    the rotary inertia rho I the model includes (a Rayleigh beam lies below Euler-Bernoulli);
    asserted below and within 1e-5. Against exudyn's Beam2D (fem.slewing.hub_beam_frequencies,
    also extrapolated): within 2e-5 (measured 1.4-4.7 ppm on omega1, 12-16 ppm on omega2:
    Beam2D's shear flexibility; the Beam2D side at the case's J in the default run, at J = 0 and
    1e3 behind ``slow``)."""
    from fem.corotational.hub import hub_beam_frequencies_corotational as corot
    from fem.slewing import hub_beam_frequencies
    from validate.motor import drive_from_case

    case = cases["coupled"]
    J = {"hinged": 0.0, "case": drive_from_case(case, 1.0).J, "clamped": 1e3}[hub]
    w32, w64, w128 = (corot(case, 1.0, elements=ne, hub_inertia=J, n=2) for ne in (32, 64, 128))
    order = np.log2((w32 - w64) / (w64 - w128))
    assert np.all(np.abs(order - 2.0) < 0.05), order
    rich = w128 + (w128 - w64) / 3.0
    b = case.beams[0]
    base = np.sqrt(b.EI / b.rhoA / b.length ** 4)
    beta = {"clamped": [1.875104069, 4.694091133], "hinged": [3.926602312, 7.068582745]}.get(hub)
    if beta is not None:
        rel = rich / (np.square(beta) * base) - 1.0
        assert np.all(rel < 0) and np.all(rel > -1e-5), rel
    if hub == "case" or slow:             # exudyn's eigen-solve is the cost (~4 s per J)
        x64, x128 = (hub_beam_frequencies(case, 1.0, elements=ne, hub_inertia=J, n=2) for ne in (64, 128))
        assert np.allclose(rich, x128 + (x128 - x64) / 3.0, rtol=2e-5, atol=0)


def _spinning_beam(case, rho_inf, steps=2000, h=2e-4):
    """A free hub-beam (no motor, no friction) spun up to 20 rad/s with a bending velocity field:
    large rotation (6.3 rad in 0.4 s) with vibration. Returns the run and its mesh."""
    from fem.corotational.hub import hub_beam_mesh, simulate_hub_beam
    from validate.motor import drive_from_case

    mesh, kth, Mb = hub_beam_mesh(case, 16)
    J = drive_from_case(case, 1.0).J
    part = mesh.beams[0]
    v0 = np.zeros(mesh.n)
    for node, s in zip(part.nodes, part.s):
        if mesh.dof[node, 1] >= 0:
            v0[mesh.dof[node, 1]] = 20.0 * s + 2.0 * (s / part.length) ** 2      # rigid spin + bending
        if mesh.dof[node, 2] >= 0:
            v0[mesh.dof[node, 2]] = 20.0 + 4.0 * s / part.length ** 2
    hub = np.array([J, 0.0, 0.0, 0.0, 1.0, 0.0])          # the motor decoupled (Kt = Kb = 0)
    res = simulate_hub_beam(mesh, kth, Mb, hub, ideal=False, h=h, steps=steps, rho_inf=rho_inf, tol=1e-12,
                            v0=v0, length=part.length)
    return res, mesh, kth, Mb, J


def _invariants(res, mesh, kth, Mb, J):
    """Total energy and angular momentum about the axis of a free hub-beam run: H = sum_ij
    M_ij (x_i x v_j) over the translational mass blocks + the rotary terms + J theta_dot (exact
    for the linearly interpolated centreline)."""
    from fem.corotational.assembly import band_to_dense

    E = res["kinetic"] + res["strain"] + 0.5 * J * res["v"][:, kth] ** 2
    nn = len(mesh.xy)
    dof = mesh.dof.ravel()
    live = np.flatnonzero(dof >= 0)
    Mf = np.zeros((3 * nn, 3 * nn))                 # held root translations: zero velocity
    Mf[np.ix_(live, live)] = band_to_dense(Mb)[np.ix_(dof[live], dof[live])]
    Mx, Mr = Mf[0::3, 0::3], Mf[2::3, 2::3]
    full = np.array([mesh.full(q) for q in res["q"]])
    vel = np.array([mesh.full(v) for v in res["v"]])
    X, Y = mesh.xy[None, :, 0] + full[:, :, 0], mesh.xy[None, :, 1] + full[:, :, 1]
    H = (np.einsum("ij,mi,mj->m", Mx, X, vel[:, :, 1]) - np.einsum("ij,mi,mj->m", Mx, Y, vel[:, :, 0])
         + (vel[:, :, 2] @ Mr).sum(axis=1) + J * res["v"][:, kth])
    return np.abs(E / E[0] - 1), np.abs(H / H[0] - 1)


def test_free_spinning_beam_conserves_energy_and_angular_momentum(cases):
    """rho_inf = 1 (Arnold-Bruls then is the trapezoidal rule), undamped, unforced, large
    rotation (8.5 rad in 0.4 s): energy and angular momentum about the axis are conserved up to
    the scheme's bounded O(h^2) oscillation -- no drift (the second half of the run no worse than
    the first), 4x smaller at h / 2 (measured energy 9.3e-6 -> 2.4e-6). A frame-dependent
    inertia would leave a drift that does not shrink with the step."""
    case = cases["coupled"]
    err = {}
    for h, steps in ((2e-4, 2000), (1e-4, 4000)):
        res, mesh, kth, Mb, J = _spinning_beam(case, 1.0, steps=steps, h=h)
        assert res["done"] == steps and res["q"][-1, kth] > 8.0
        err[h] = _invariants(res, mesh, kth, Mb, J)
    for k in (0, 1):                                   # energy, angular momentum
        coarse, fine = err[2e-4][k], err[1e-4][k]
        assert coarse.max() < 2e-5, (k, coarse.max())
        assert 3.5 < coarse.max() / fine.max() < 4.5, (k, coarse.max(), fine.max())
        half = len(fine) // 2
        assert fine[half:].max() < 1.2 * fine[:half].max()


def test_hub_radius_must_be_zero(tmp_path):
    from fem.slewing import run_fem
    from validate.case import CaseError, load_case
    from validate.runs import cantilever_shapes

    case = load_case(COUPLED, COROT + ["hub.radius=0.01"])
    with pytest.raises(CaseError, match=r"slewing_balthazar_coupled\.toml: hub\.radius: found 0\.01; expected 0"):
        run_fem(case, 1.0, "ideal", case.slewing.fast, shapes=cantilever_shapes)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["null", "coupled"])
def test_every_gear_ratio_agrees_with_beam2d(cases, name, tmp_path, monkeypatch):
    """Ng = 1, 2, 3, both drives, profile mesh (16 elements) of both: theta within 1e-5, peak tip
    within 0.3 %, both energy balances within 1e-3."""
    from fem.slewing import run_fem
    from validate.runs import cantilever_shapes

    monkeypatch.chdir(tmp_path)
    c, b = cases[name], cases[name + "_b2d"]
    for g in c.hub.gear_ratios:
        for d in ("ideal", "nonideal"):
            rc = run_fem(c, g, d, c.slewing.fast, shapes=cantilever_shapes)
            rb = run_fem(b, g, d, b.slewing.fast, shapes=cantilever_shapes)
            assert relative_difference(rc["theta"], rb["theta"]) < 1e-5
            assert abs(peak_difference(rc["tip"], rb["tip"])) < 3e-3
            assert rc.beam_energy_closure() < 1e-3 and rc.energy_closure() < 1e-3
