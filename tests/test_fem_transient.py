"""FE transient under base motion : damping (13), linear limit against the GMM's
linear frequency response, prescribed vs inertial base motion, steady-state stopping, initial
states from a GMM orbit, solver failures, and ``gmmval fem-response``.

The default run uses a coarse ANCF mesh (8/8/6 elements: omega_1 within 1e-7 of converged) and
a few periods, started on the linear orbit so that little transient is left to decay (the
paper's damping leaves mode 1 with a decay time of ~40 s).
"""
import json

import numpy as np
import pandas as pd
import pytest

from validate.cli import main

from .conftest import TBEAM

COARSE = {"elements_per_beam": [8, 8, 6]}
NAMES = ("beam1", "beam2", "beam3")


def _sign_aligned(fe_shapes, gm):
    fv = np.concatenate([s.v for s in fe_shapes], axis=1)
    return np.sign(np.sum(fv * gm.shape_vector(NAMES), axis=1))


# --------------------------------------------------------------------------- damping (13)


@pytest.fixture(scope="module")
def gmm_mu(tbeam_case, tbeam_modes):
    from gmm.linear import damping_matrix
    from gmm.modes import modal_result

    return damping_matrix(tbeam_modes, tbeam_case.damping.c)[:4, :4], modal_result(tbeam_case, 4)


def _fe_mu(case, n, gm, damping_matrix="consistent"):
    """Phi^T D Phi of the FE model with n elements per 0.3 m (signs aligned with the GMM's)."""
    from fem.build import build_model
    from fem.mesh import resolve_settings
    from fem.modal import linear_matrices, sample_shapes, solve_modes

    model = build_model(case, resolve_settings(case, {"elements_per_beam": [n, n, 2 * n // 3],
                                                      "damping_matrix": damping_matrix}))
    _, Phi = solve_modes(model, 4)
    _, _, D = linear_matrices(model, damping=True)
    s = _sign_aligned(sample_shapes(model, Phi), gm)
    return (Phi.T @ D @ Phi) * np.outer(s, s), model, D


def test_modal_damping_matches_eq13(tbeam_case, gmm_mu):
    """The FE damping gives the GMM's modal damping mu_sj = c sum_i int phi_is phi_ij (13).
    Consistent (default): to 1e-4 already at 6 elements per 0.3 m -- what is left is the FE
    mode shapes' axial compliance, not the damping. Lumped: converges at the trapezoid rule's
    2nd order. Damping the axial velocities too (vertical motion of beams 2 and 3 in mode 1)
    would raise mu_11 by ~20 %."""
    mu, gm = gmm_mu
    scale = np.abs(mu).max()
    for n in (6, 12):
        mu_fe, _, _ = _fe_mu(tbeam_case, n, gm)
        assert np.abs(mu_fe - mu).max() < 1e-4 * scale
    err = []
    for n in (6, 12, 24):
        mu_fe, _, _ = _fe_mu(tbeam_case, n, gm, "lumped")
        err.append(np.abs(mu_fe - mu).max() / scale)
    err = np.array(err)
    assert err[-1] < 0.01
    order = np.log2(err[:-1] / err[1:])
    assert np.all((order > 1.7) & (order < 2.3)), order


@pytest.mark.parametrize("element", ["ancf", "beam2d"])
def test_damping_acts_on_transverse_velocity_only(tbeam_case, element):
    """A uniform velocity along x is transverse for beams 2 and 3 and axial for beam 1: it
    dissipates c (l2 + l3) exactly; along y, c l1. (Both are fields the elements represent
    exactly, so the consistent damping integrates them without error.)"""
    from fem.build import build_model
    from fem.modal import linear_matrices

    counts = [8, 8, 6] if element == "ancf" else [20, 20, 14]
    model = build_model(tbeam_case, tbeam_case.fem.replace(nbeams=3, element=element, elements_per_beam=counts))
    _, _, D = linear_matrices(model, damping=True)
    nodes = list(dict.fromkeys([n for bm in model.beams for n in bm.nodes]))
    idx = model.node_indices(nodes)
    c = tbeam_case.damping.c
    l1, l2, l3 = (b.length for b in tbeam_case.beams)
    for k, expected in ((0, c * (l2 + l3)), (1, c * l1)):
        v = np.zeros(model.ndof)
        v[idx[:, k]] = 1.0
        assert v @ D @ v == pytest.approx(expected, rel=1e-12)


def test_lumped_dampers_act_relative_to_the_base(tbeam_case):
    from fem.build import build_model
    from fem.modal import linear_matrices
    from validate.signals import BaseMotion

    model = build_model(tbeam_case, tbeam_case.fem.replace(nbeams=3, damping_matrix="lumped", **COARSE),
                        base_motion="prescribed", motion=BaseMotion(w0=1e-3, omega=32.0))
    _, _, D = linear_matrices(model, damping=True)
    nodes = list(dict.fromkeys([n for bm in model.beams for n in bm.nodes]))
    idx = model.node_indices(nodes)
    for k in (0, 1):                        # a rigid translation of everything, base included
        v = np.zeros(model.ndof)
        v[idx[:, k]] = 1.0
        assert np.allclose(D @ v, 0.0, atol=1e-14)
    # only the transverse coordinate of every beam's nodes is damped: beam 1 (along x) in y,
    # beams 2 and 3 (along y) in x
    for node, k, d in model.dampers:
        owners = [bm for bm in model.beams if node in bm.nodes]
        assert any(abs(bm.normal[k]) == 1.0 for bm in owners) and d > 0
    # lumped shares add up to c times the beams' length, less the clamped node's half element
    # (it cannot move relative to the base)
    total = sum(d for _, _, d in model.dampers)
    c, L = tbeam_case.damping.c, sum(b.length for b in tbeam_case.beams)
    assert total == pytest.approx(c * (L - 0.5 * model.beams[0].length / model.beams[0].n_elements))


# --------------------------------------------------------------------------- initial state


@pytest.mark.parametrize("element", ["ancf", "beam2d"])
def test_initial_state_from_gmm_orbit_round_trip(tbeam_case, tbeam_modes, element):
    from fem.build import build_model
    from fem.fields import beam_fields, coordinates_from_state
    from gmm.state import linear_orbit_state

    state = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, 32.34, 8e-4, t0=0.1)
    counts = [8, 8, 6] if element == "ancf" else [60, 60, 40]
    model = build_model(tbeam_case, tbeam_case.fem.replace(nbeams=3, element=element, elements_per_beam=counts))
    shift, vel = np.array([3e-4, 0.0]), np.array([0.02, 0.0])
    q, qd = coordinates_from_state(model, state, shift, vel)
    scale = max(np.abs(b.v).max() for b in state.beams)
    for b in state.beams:
        u, v = beam_fields(model, b.beam, q, b.x)
        _, vd = beam_fields(model, b.beam, qd, b.x)
        tol = 1e-4 if element == "ancf" else 2e-3         # cubic vs linear interpolation between nodes
        assert np.max(np.abs(v - b.v)) < tol * scale
        assert np.max(np.abs(u - b.u)) < tol * scale
        assert np.max(np.abs(vd - b.v_dot)) < tol * np.abs(b.v_dot).max() * 10
    base = model.node_indices([model.base_nodes[0]])[0]
    assert np.allclose(q[base[:2]], shift) and np.allclose(qd[base[:2]], vel)
    if element == "ancf":
        # the junction ties hold exactly at t0: equal positions, tangents at the junction angle
        for child, parent, A in model.ties:
            ic, ip = model.node_indices([child])[0], model.node_indices([parent])[0]
            assert np.allclose(q[ic[:2]], q[ip[:2]])
            a_p = model.beam(next(bm.name for bm in model.beams if bm.nodes[-1] == parent)).axis
            rp = A[2:, 2:] @ (a_p + q[ip[2:]])
            rc = A[2:, 2:] @ a_p + q[ic[2:]]
            assert abs(rc[0] * rp[1] - rc[1] * rp[0]) < 1e-14


def test_initial_state_must_cover_every_beam(tbeam_case, tbeam_modes):
    from dataclasses import replace

    from fem.transient import fem_response
    from gmm.state import linear_orbit_state

    state = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, 32.0, 1e-6)
    partial = replace(state, beams=state.beams[:2])
    with pytest.raises(ValueError, match="beam3"):
        fem_response(tbeam_case, 32.0, 1e-6, initial_state=partial, t_max=0.01, **COARSE)


# --------------------------------------------------------------------------- linear limit


@pytest.fixture(scope="module")
def linear_limit(tbeam_case, tbeam_modes):
    from fem.transient import fem_response
    from gmm.linear import linear_amplitude
    from gmm.state import linear_orbit_state

    omega, w0 = 32.0, 1e-6
    init = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, omega, w0)
    res = fem_response(tbeam_case, omega, w0, initial_state=init, t_max=20 * 2 * np.pi / omega,
                       steady_periods=4, **COARSE)
    return res, float(linear_amplitude(tbeam_case, omega, w0)[0])


def test_linear_limit_matches_gmm_frequency_response(linear_limit):
    res, lin = linear_limit
    assert abs(res.amplitude / lin - 1) < 0.01
    # linear: no mean offset and no higher harmonics to speak of
    assert abs(res.mean) < 1e-3 * res.amplitude
    assert res.harmonics[2] < 1e-3 * res.harmonics[1]


def test_response_channels(linear_limit):
    res, _ = linear_limit
    assert set(res.channels) >= {"tip", "tip_vel", "junction_v", "beam3_tip", "ws"}
    t = res.t
    assert np.all(np.diff(t) > 0) and res.sim_time == pytest.approx(20 * 2 * np.pi / 32.0, rel=1e-3)
    for y in res.channels.values():
        assert len(y) == len(t) and np.all(np.isfinite(y))
    # tip_vel is the rate of tip (sensors are consistent)
    dv = np.gradient(res.channels["tip"], t)
    assert np.max(np.abs(dv[5:-5] - res.channels["tip_vel"][5:-5])) < 1e-2 * np.abs(res.channels["tip_vel"]).max()
    assert np.allclose(res.channels["ws"], 1e-6 * np.cos(32.0 * t), atol=1e-12)
    frame = res.frame()
    assert isinstance(frame, pd.DataFrame) and list(frame.columns[:3]) == ["t", "tip", "tip_vel"]
    assert res.provenance.settings["time_step"] == res.info["time_step"] and res.wall_time > 0


def test_steady_state_stopping(tbeam_case, tbeam_modes, linear_limit):
    """A run from the linear orbit with a loose tolerance stops early as "converged"; the same
    run with a tolerance it cannot meet in its time ends "max_time"."""
    from fem.transient import fem_response
    from gmm.state import linear_orbit_state

    res, lin = linear_limit
    assert res.ended in ("converged", "max_time")
    omega, w0 = 32.0, 1e-6
    init = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, omega, w0)
    T = 2 * np.pi / omega
    loose = fem_response(tbeam_case, omega, w0, initial_state=init, t_max=40 * T, steady_periods=4,
                         steady_tol=2e-2, **COARSE)
    assert loose.ended == "converged" and loose.sim_time < 39 * T
    assert abs(loose.amplitude / lin - 1) < 0.02
    tight = fem_response(tbeam_case, omega, w0, initial_state=init, t_max=10 * T, steady_periods=4,
                         steady_tol=1e-9, **COARSE)
    assert tight.ended == "max_time" and tight.sim_time == pytest.approx(10 * T, rel=1e-3)


# --------------------------------------------------------------------------- base motion


def test_prescribed_and_inertial_base_motion_agree(tbeam_case):
    """Both are exact descriptions of a translating base; only their time discretizations
    differ (constraint offset vs mass-proportional load at t_n+1, both consistent at t0). On a
    short run from rest the difference must be far below the step's own error and shrink like
    h^2 (generalized-alpha is second order). This also checks that the damping acts relative to
    the moving base in "prescribed" mode: damping relative to the ground instead gives a
    difference of 7e-6 m here, against 9e-8 m."""
    from fem.transient import fem_response

    diff, step_error, runs = [], None, {}
    for h in (1e-3, 5e-4):
        runs[h] = {bm: fem_response(tbeam_case, 32.34, 8e-4, t_max=0.6, base_motion=bm, time_step=h, **COARSE)
                   for bm in ("prescribed", "inertial")}
        a, b = runs[h]["prescribed"].channels, runs[h]["inertial"].channels
        diff.append(max(np.abs(a[k] - b[k]).max() for k in ("tip", "junction_v", "beam3_tip")))
    scale = np.abs(runs[5e-4]["prescribed"].channels["tip"]).max()
    assert scale > 1e-3                          # a real response, several w0
    t = np.linspace(0.0, 0.6, 121)
    coarse, fine = (np.interp(t, runs[h]["prescribed"].t, runs[h]["prescribed"].channels["tip"]) for h in (1e-3, 5e-4))
    step_error = np.abs(coarse - fine).max()
    assert diff[-1] < 1e-4 * scale and diff[-1] < 0.1 * step_error
    assert 3.5 < diff[0] / diff[1] < 4.5, diff


# --------------------------------------------------------------------------- failures


def test_diverging_solve_names_step_and_setting(tbeam_case):
    from fem import FemSolveError
    from fem.transient import fem_response

    with pytest.raises(FemSolveError) as err:
        fem_response(tbeam_case, 32.34, 0.05, t_max=1.0, time_step=0.01, **COARSE)
    msg = str(err.value)
    assert "step" in msg and "h = 0.01" in msg and "fem.time_step" in msg and "nan" not in msg.lower()


def test_newton_failure_names_the_newton_settings(tbeam_case):
    from fem import FemSolveError
    from fem.transient import fem_response

    with pytest.raises(FemSolveError, match=r"step 2 of 1000.*fem.newton_max_iterations \(2\)"):
        fem_response(tbeam_case, 32.34, 8e-4, t_max=1.0, time_step=1e-3, newton_max_iterations=2,
                     newton_tolerance=1e-14, **COARSE)


def test_bad_override_is_a_case_error(tbeam_case):
    from fem.transient import fem_response
    from validate.case import CaseError

    with pytest.raises(CaseError, match="fem.time_step"):
        fem_response(tbeam_case, 32.0, 1e-6, time_step=0.5)
    with pytest.raises(CaseError, match="fem.base_motion"):
        fem_response(tbeam_case, 32.0, 1e-6, base_motion="shaken")


# --------------------------------------------------------------------------- CLI


def test_cli_fem_response_json_and_csv(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    argv = ["fem-response", str(TBEAM), "--omega", "32.0", "--w0", "1e-6", "--start", "linear", "--t-max", "1.0",
            "--set", "fem.elements_per_beam=[8, 8, 6]", "--set", "fem.time_step=5e-4", "--json", "--csv", str(csv)]
    rc = main(argv)
    out = json.loads(capsys.readouterr().out)
    assert out["ended"] in ("converged", "max_time") and out["start"] == "linear"
    assert rc == (0 if out["ended"] == "converged" else 1)            # not settled: not a success
    assert out["sim_time"] == pytest.approx(1.0) and out["wall_time"] > 0
    assert out["mesh"]["elements_per_beam"] == {"beam1": 8, "beam2": 8, "beam3": 6}
    assert abs(out["amplitude"] / out["linear_gmm_amplitude"] - 1) < 0.02
    frame = pd.read_csv(csv)
    assert list(frame.columns) == ["t", "tip", "tip_vel", "junction_v", "beam3_tip", "ws"]
    assert frame["t"].iloc[-1] == pytest.approx(1.0) and np.isfinite(frame.to_numpy()).all()
    assert not list(tmp_path.glob(".*.tmp"))


def test_cli_fem_response_table(capsys):
    argv = ["fem-response", str(TBEAM), "--omega", "32.0", "--w0", "1e-6", "--t-max", "0.2",
            "--set", "fem.elements_per_beam=4"]
    assert main(argv) == 1                              # 0.2 s do not settle: not a success, printed all the same
    out = capsys.readouterr().out
    assert "ended: max_time" in out and "amplitude" in out and "per simulated second" in out


@pytest.mark.parametrize("argv, needle", [
    (["--omega", "-1", "--w0", "1e-6"], "--omega"),
    (["--omega", "32", "--w0", "0"], "--w0"),
    (["--omega", "32", "--w0", "1e-6", "--t-max", "-2"], "--t-max"),
    (["--omega", "32", "--w0", "1e-6", "--csv", "/nonexistent/dir/x.csv"], "--csv"),
    (["--omega", "32", "--w0", "1e-6", "--set", "fem.time_step=1"], "fem.time_step"),
    (["--omega", "32", "--w0", "1e-6", "--start", "rom", "--model", "FOO"], "--model"),
    (["--omega", "32.34", "--w0", "0.05", "--t-max", "1", "--set", "fem.time_step=0.01",
      "--set", "fem.elements_per_beam=8"], "fem.time_step"),
])
def test_cli_fem_response_bad_input(capsys, argv, needle):
    assert main(["fem-response", str(TBEAM), *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert captured.out == ""


# --------------------------------------------------------------------------- slow: converged runs


@pytest.mark.slow
def test_linear_limit_default_mesh_and_step_converged(tbeam_case, tbeam_modes):
    """Default mesh and step, then the step halved: both within 1 % of the linear GMM, and
    the step changes the amplitude by less than 0.2 %."""
    from fem.transient import fem_response
    from gmm.linear import linear_amplitude
    from gmm.state import linear_orbit_state

    omega, w0 = 32.0, 1e-6
    lin = float(linear_amplitude(tbeam_case, omega, w0)[0])
    init = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, omega, w0)
    amps = []
    for h in (2.5e-4, 1.25e-4):
        r = fem_response(tbeam_case, omega, w0, initial_state=init, t_max=40 * 2 * np.pi / omega, time_step=h)
        amps.append(r.amplitude)
        assert abs(r.amplitude / lin - 1) < 0.01
    assert abs(amps[1] / amps[0] - 1) < 2e-3


@pytest.mark.slow
def test_nonlinear_point_from_rom_orbit(tbeam_case):
    """Omega = 32.34, w0 = 0.0008 from the Lagrangian ROM's orbit: the FE run settles, shows the
    nonlinear mean offset and 2 Omega harmonic, and stays within 1 % of the ROM."""
    from fem.transient import fem_response
    from gmm.dynamics import orbit_state, rom_response
    from gmm.models import build_rom
    from gmm.modes import modes_from_case

    rom = build_rom(tbeam_case, "LAGRANGE")
    orbit = rom_response(rom, 32.34, 8e-4, method="shooting")
    init = orbit_state(modes_from_case(tbeam_case, len(orbit.info["q0"])), orbit)
    res = fem_response(tbeam_case, 32.34, 8e-4, initial_state=init, t_max=init.t0 + 30.0)
    assert res.ended == "converged"
    assert abs(res.amplitude / orbit.amplitude - 1) < 0.01
    assert res.mean < -0.005 * res.amplitude and res.harmonics[2] > 0.005 * res.harmonics[1]


@pytest.mark.slow
def test_ancf_and_beam2d_agree_at_large_rotation(tbeam_case):
    """w0 = 0.02 m near resonance, from rest: the tip swings by 0.13 m and the junction turns by
    ~0.35 rad within 1.5 s. The ANCF model (junction tied by the bilinear tangent constraint) and
    the Simo-Reissner model (one shared junction node, Euler-Bernoulli limit: kGA x 100,
    rho I x 0.01) are independent geometrically exact formulations: their histories agree to the
    meshes' accuracy (measured 6e-4 .. 7.5e-4 of the peak; ANCF 16 vs 32 elements: 1e-4)."""
    from fem.transient import fem_response

    kw = dict(t_max=1.5)
    a = fem_response(tbeam_case, 32.06, 0.02, **kw)
    b = fem_response(tbeam_case, 32.06, 0.02, element="beam2d", elements_per_beam=[60, 60, 40],
                     shear_stiffness_factor=100.0, rotary_inertia_factor=0.01, **kw)
    assert np.abs(a.channels["tip"]).max() > 0.1 and np.abs(a.channels["junction_v"]).max() > 0.06
    for k in ("tip", "junction_v", "beam3_tip"):
        ya = a.channels[k]
        yb = np.interp(a.t, b.t, b.channels[k])
        assert np.abs(ya - yb).max() < 2e-3 * np.abs(ya).max(), k
