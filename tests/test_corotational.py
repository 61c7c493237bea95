"""The corotational beam element and its solver stack (fem.corotational).

Static benchmarks with published solutions, convergence under mesh refinement, energy
conservation of the time integrator, the T-beam's frequencies against the GMM, the linear limit
against the linear GMM response, and (slow) steady amplitudes against the exudyn ANCF model.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

from fem.corotational.assembly import Assembler, band_to_dense
from fem.corotational.dynamics import Integrator
from fem.corotational.element import element_energy, element_force_tangent
from fem.corotational.mesh import MeshBuilder
from fem.corotational.static import arc_length, load_control, load_vector

from .conftest import TBEAM


def cantilever(n, *, L=1.0, EI=1.0, EA=1e8, rhoA=0.0, direction_deg=0.0, local_strain="shallow_arch"):
    mb = MeshBuilder()
    b = mb.add_beam("cantilever", (0.0, 0.0), direction_deg, L, n, EA=EA, EI=EI, rhoA=rhoA,
                    local_strain=local_strain)
    mb.clamp(b.nodes[0])
    return mb.finish(), b


# --------------------------------------------------------------------------- element


def test_force_is_the_energy_gradient_and_tangent_its_jacobian():
    """f = dU/dp and K = df/dp by central differences, at a state with a large rigid rotation
    (0.3 rad reference + ~0.3 rad chord rotation), stretch and bending; K symmetric."""
    ref, prop = np.array([0.7, math.cos(0.3), math.sin(0.3)]), np.array([100.0, 2.0])
    p = np.array([0.01, -0.02, 0.3, 0.05, 0.2, -0.4])
    f, K = np.empty(6), np.empty((6, 6))
    element_force_tangent(ref, prop, p, f, K, True)
    h = 1e-6
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        dU = (element_energy(ref, prop, p + e) - element_energy(ref, prop, p - e)) / (2 * h)
        fp, fm, dummy = np.empty(6), np.empty(6), np.empty((6, 6))
        element_force_tangent(ref, prop, p + e, fp, dummy, False)
        element_force_tangent(ref, prop, p - e, fm, dummy, False)
        assert abs(dU - f[i]) < 1e-7 * np.abs(f).max()
        assert np.abs((fp - fm) / (2 * h) - K[:, i]).max() < 1e-6 * np.abs(K).max()
    assert np.abs(K - K.T).max() < 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("turn", [0.4, 2.5, -3.0, 7.0])
def test_rigid_motion_is_stress_free(turn):
    """A rigid rotation of any size (also past pi and a full turn) and translation of an element
    gives no internal force: the corotated frame takes all of it."""
    l0, beta0 = 0.5, 0.7
    ref, prop = np.array([l0, math.cos(beta0), math.sin(beta0)]), np.array([1e6, 10.0])
    x1 = np.array([0.2, -0.1])
    x2_ref = x1 + l0 * np.array([math.cos(beta0), math.sin(beta0)])
    shift = np.array([0.3, 0.8])
    c, s = math.cos(turn), math.sin(turn)
    R = np.array([[c, -s], [s, c]])
    d1 = R @ x1 + shift - x1
    d2 = R @ x2_ref + shift - x2_ref
    p = np.array([d1[0], d1[1], turn, d2[0], d2[1], turn])
    f, K = np.empty(6), np.empty((6, 6))
    element_force_tangent(ref, prop, p, f, K, False)
    assert np.abs(f).max() < 1e-6


# --------------------------------------------------------------------------- static benchmarks


def test_full_circle_roll_up():
    """Cantilever under the end moment M = 2 pi EI / L: the exact solution is a circle, the tip
    back at the clamp with rotation 2 pi. The corotational element
    with constant curvature reproduces it on any mesh (a closed regular polygon)."""
    for n in (4, 10):
        mesh, b = cantilever(n, EA=1e4)
        P = load_vector(mesh, {(b.nodes[-1], 2): 2 * math.pi})
        q = load_control(mesh, P, np.linspace(0.1, 1.0, 10))[-1]
        tip = mesh.full(q)[b.nodes[-1]]
        assert np.hypot(1.0 + tip[0], tip[1]) < 1e-9           # tip position back at (0, 0)
        assert tip[2] == pytest.approx(2 * math.pi, abs=1e-9)


def test_rigid_junction_at_any_angle_carries_the_moment():
    """A cantilever bent at 50 deg (two beams sharing the junction node) under an end moment M:
    the curvature is M / EI on both beams whatever the kink, so the tip turns by M (L1 + L2) / EI
    and stores M^2 (L1 + L2) / (2 EI), for a small and for a large moment (1.5 rad of turn)."""
    from fem.corotational.assembly import Assembler

    EI, L1, L2 = 2.0, 0.6, 0.4
    mb = MeshBuilder()
    a = mb.add_beam("a", (0.0, 0.0), 20.0, L1, 6, EA=1e6, EI=EI)
    b = mb.add_beam("b", None, 70.0, L2, 4, EA=1e6, EI=EI, start_node=a.nodes[-1])
    mb.clamp(a.nodes[0])
    mesh = mb.finish()
    for turn in (1e-3, 1.5):
        M = turn * EI / (L1 + L2)
        P = load_vector(mesh, {(b.nodes[-1], 2): M})
        q = load_control(mesh, P, np.linspace(0.2, 1.0, 5))[-1]
        assert mesh.full(q)[b.nodes[-1], 2] == pytest.approx(turn, rel=1e-9)
        assert Assembler(mesh).energy(q) == pytest.approx(M * M * (L1 + L2) / (2 * EI), rel=1e-6)


def test_tbeam_frequencies_do_not_depend_on_its_orientation(tbeam_case):
    """The whole T turned by 33 deg (beams at 33, -57 and 123 deg; junctions at right angles to
    an oblique beam): the same frequencies to 1e-8 (measured 1.2e-9, mode 1: oblique beams mix
    EA / l ~ 1e7 EI / l^3 into both x and y stiffness entries, round-off 1e-16 x 1e7)."""
    from validate.case import load_case

    turned = load_case(TBEAM, ["beams.0.direction_deg=33", "beams.1.direction_deg=-57",
                               "beams.2.direction_deg=123", "excitation.along=beam1"])
    a = corotational_modal(tbeam_case).omega
    b = corotational_modal(turned).omega
    assert np.abs(b / a - 1).max() < 1e-8


def test_tip_point_mass_frequency():
    """Cantilever with a tip mass m = rho A L: the first root of the frequency equation
    1 + cos bL cosh bL + (m / rho A L) bL (cos bL sinh bL - sin bL cosh bL) = 0 (Euler-Bernoulli
    with a point mass), omega = (bL)^2 sqrt(EI / rho A L^4); 16 elements within 1e-6."""
    mb = MeshBuilder()
    b = mb.add_beam("c", (0.0, 0.0), 0.0, 1.0, 16, EA=1e6, EI=1.0, rhoA=1.0)
    mb.clamp(b.nodes[0])
    mb.point_mass(b.nodes[-1], 1.0)
    mesh = mb.finish()
    asm = Assembler(mesh)
    import scipy.linalg as sl

    _, Kb = asm.internal(np.zeros(mesh.n))
    lam = sl.eigh(band_to_dense(Kb), band_to_dense(asm.Mb), eigvals_only=True, subset_by_index=[0, 0])

    def freq_eq(x):
        return 1 + math.cos(x) * math.cosh(x) + x * (math.cos(x) * math.sinh(x) - math.sin(x) * math.cosh(x))

    bl = brentq(freq_eq, 0.5, 2.0)
    assert math.sqrt(lam[0]) == pytest.approx(bl**2, rel=1e-6)


def mattiasson(load):
    """Tip displacements (vertical, horizontal shortening, rotation) / L of the inextensible
    cantilever under a transverse tip dead load, P L^2 / EI = ``load``, by elliptic integrals
    (Mattiasson 1981): with alpha = sqrt(load), k^2 = (1 + sin phi_L) / 2, sin psi0 =
    1 / (k sqrt 2), alpha = K(k) - F(psi0, k); v / L = 1 - 2 (E(k) - E(psi0, k)) / alpha,
    x_L / L = sqrt(2 sin phi_L) / alpha."""
    a = math.sqrt(load)

    def length(m):
        return ellipk(m) - ellipkinc(math.asin(1 / math.sqrt(2 * m)), m) - a

    m = brentq(length, 0.5 + 1e-14, 1 - 1e-15, xtol=1e-15)
    psi0 = math.asin(1 / math.sqrt(2 * m))
    v = 1 - 2 * (ellipe(m) - ellipeinc(psi0, m)) / a
    u = 1 - math.sqrt(2 * (2 * m - 1)) / a
    return np.array([v, u, math.asin(2 * m - 1)])


def tip_under_dead_load(n, load, local_strain="shallow_arch"):
    mesh, b = cantilever(n, local_strain=local_strain)
    P = load_vector(mesh, {(b.nodes[-1], 1): -load})
    tip = mesh.full(load_control(mesh, P, np.linspace(0.1, 1.0, 10))[-1])[b.nodes[-1]]
    return np.array([-tip[1], -tip[0], -tip[2]])


@pytest.mark.parametrize("load", [1.0, 2.0, 5.0, 10.0])
def test_mattiasson_tip_displacements(load):
    """Tip deflection, shortening and rotation at P L^2 / EI = 1, 2, 5, 10 (EA x 1e8: the
    inextensible elastica) with the default shallow-arch local strain: within 3e-6 L (rad) of
    the elliptic-integral solution at 16 elements (measured 1.8e-6 at P L^2 / EI = 10; Mattiasson's
    table has 5 digits), and observed order 4 under mesh doubling 4 -> 8 -> 16 for the deflection
    and the rotation (the much smaller error of the shortening changes sign at some loads and
    is checked for accuracy only)."""
    ref = mattiasson(load)
    d4, d8, d16 = (tip_under_dead_load(n, load) for n in (4, 8, 16))
    assert np.abs(d16 - ref).max() < 3e-6
    for k in (0, 2):
        order = math.log2((d4[k] - d8[k]) / (d8[k] - d16[k]))
        assert 3.6 < order < 4.4, (k, order)


def test_mattiasson_linear_local_strain_converges_at_second_order():
    """The same element with linear local strains (u_l / l0 only) at P L^2 / EI = 10: order 2
    (8, 16, 32 elements), 1.1e-4 L off at 32 elements -- why the shallow arch is the default."""
    ref = mattiasson(10.0)
    d8, d16, d32 = (tip_under_dead_load(n, 10.0, "linear") for n in (8, 16, 32))
    for k in (0, 2):
        order = math.log2((d8[k] - d16[k]) / (d16[k] - d32[k]))
        assert 1.8 < order < 2.2, (k, order)
    assert 5e-5 < np.abs(d32 - ref).max() < 2e-4


def lee_frame(n):
    """Lee's frame: column and beam of length 120, E = 720, A = 6, I = 2, pinned at the column
    foot and the beam's far end, rigid corner, load P down at 24 from the corner."""
    E, A, I, L = 720.0, 6.0, 2.0, 120.0
    mb = MeshBuilder()
    col = mb.add_beam("column", (0.0, 0.0), 90.0, L, n, EA=E * A, EI=E * I)
    beam = mb.add_beam("beam", None, 0.0, L, n, EA=E * A, EI=E * I, start_node=col.nodes[-1])
    mb.pin(col.nodes[0])
    mb.pin(beam.nodes[-1])
    mesh = mb.finish()
    node = beam.nodes[int(round(24.0 / (L / n)))]
    return mesh, load_vector(mesh, {(node, 1): -1.0}), E * I / L**2


def limit_load(n, ds):
    mesh, P, unit = lee_frame(n)
    _, lam = arc_length(mesh, P, ds, 200, lam_scale=20.0, stop_past_limit=True)
    i = int(np.argmax(lam))
    # vertex of the parabola through the three path points around the maximum
    y0, y1, y2 = lam[i - 1], lam[i], lam[i + 1]
    return (y1 + (y2 - y0) ** 2 / (8.0 * (2 * y1 - y0 - y2))) / unit


def test_lee_frame_limit_load():
    """The limit load of Lee's frame passed by arc length, against the published value
    P_lim = 1.85 for E = 720, A = 6, I = 2, L = 120 (Schweizerhof & Ramm 1984, the reference
    value Battini 2002 uses), i.e. P_lim L^2 / EI = 18.5. Measured 18.5572 / 18.5567 at 10 / 20
    elements per member (converged to 3e-5): within 0.4 % of the published value, which is
    given to 3 digits (tolerance 1 %)."""
    p10, p20 = limit_load(10, 3.0), limit_load(20, 3.0 * math.sqrt(2.0))
    assert abs(p20 / p10 - 1) < 1e-4
    assert abs(p20 / 18.5 - 1) < 0.01


# --------------------------------------------------------------------------- dynamics


def free_vibration_energy(steps_per_period, periods=100, n=8):
    """Relative energy error of the undamped free vibration of a cantilever started in its first
    mode with a linear amplitude of 0.3 L (tip swing ~0.29 L, slopes ~0.4 rad), rho_inf = 1,
    sampled every tenth of a period. Returns (errors, tip swing)."""
    import scipy.linalg as sl

    mesh, b = cantilever(n, EA=1e4, rhoA=1.0)
    asm = Assembler(mesh)
    _, Kb = asm.internal(np.zeros(mesh.n))
    lam, V = sl.eigh(band_to_dense(Kb), band_to_dense(asm.Mb))
    tip = mesh.dof[b.nodes[-1], 1]
    omega1, phi = math.sqrt(lam[0]), V[:, 0] / V[tip, 0]
    N = steps_per_period
    run = Integrator(mesh, asm, 2 * math.pi / omega1 / N, 1.0, 1e-13, 30, periods * N, [tip])
    run.start(np.zeros(mesh.n), 0.3 * omega1 * phi, 0.0)
    E0 = run.energy()
    errors = []
    for _ in range(10 * periods):
        assert run.advance(N // 10) == N // 10
        errors.append(run.energy() / E0 - 1.0)
    return np.array(errors), np.abs(run.pq[:run.rows, 0]).max()


def test_energy_conserved_over_100_periods():
    """rho_inf = 1 is the trapezoidal rule (conjugate to the implicit midpoint rule): the energy
    error stays bounded (no drift over 100 periods) and falls as h^2; at 2000 steps per period
    it is below 2e-6 (measured 1.02e-6; 1000 steps: 3.9e-6)."""
    fine, swing = free_vibration_energy(2000)
    coarse, _ = free_vibration_energy(1000, periods=20)     # the bound is reached in the first periods
    assert swing > 0.25
    assert np.abs(fine).max() < 2e-6
    order = math.log2(np.abs(coarse).max() / np.abs(fine[:200]).max())
    assert 1.7 < order < 2.3
    # no drift: the last ten periods are no worse than the first ten
    assert np.abs(fine[-100:]).max() < 1.1 * np.abs(fine[:100]).max()


@pytest.fixture(scope="module")
def gmm_modal(tbeam_case):
    from gmm.modes import modal_result

    return modal_result(tbeam_case, 8)


def corotational_modal(case, **overrides):
    from fem.modal import fem_modal

    return fem_modal(case, n_modes=8, **{"element": "corotational", **overrides})


@pytest.mark.parametrize("factor, limit_pct", [(1.0, 0.1), (100.0, 0.01)])
def test_tbeam_frequencies_and_shapes_vs_gmm(tbeam_case, gmm_modal, factor, limit_pct):
    """8 frequencies at the default mesh (16 elements per 0.3 m, as ANCF) within 0.1 % of the
    GMM with the physical EA (measured 0.062 %, mode 7: the FE beams are extensible) and within
    0.01 % with EA x 100 (measured 0.0038 %); diagonal MAC >= 0.999 (measured 0.99998)."""
    from validate.results import mac

    fe = corotational_modal(tbeam_case, axial_stiffness_factor=factor)
    re = np.abs(fe.omega / gmm_modal.omega - 1) * 100
    assert re.max() < limit_pct
    assert np.diag(mac(fe.shape_vector(), gmm_modal.shape_vector())).min() > 0.999
    assert fe.provenance.model == "fem-corotational" and fe.info["element"] == "corotational"


def test_dense_and_sparse_modal_solvers_agree(tbeam_case, monkeypatch):
    """Large meshes use shift-invert Lanczos instead of the dense pencil: both give the same
    frequencies (to 1e-8; measured 1.5e-9 at 64 elements per beam) and shapes."""
    import fem.corotational.modal as cm
    from fem.corotational.model import build_corotational

    model = build_corotational(tbeam_case, tbeam_case.fem.replace(element="corotational",
                                                                  elements_per_beam=[64, 64, 64]))
    dense, Pd = cm.solve_modes(model, 8)
    monkeypatch.setattr(cm, "DENSE_LIMIT", 10)
    sparse, Ps = cm.solve_modes(model, 8)
    assert np.abs(sparse / dense - 1).max() < 1e-8
    assert np.abs(np.abs(Ps) - np.abs(Pd)).max() < 1e-6 * np.abs(Pd).max()


def test_modal_damping_is_eq13(tbeam_case, tbeam_modes):
    """The damping matrix of (13) in the modes: mu_11 equals the GMM's c sum_i int phi_i1^2 to
    1e-6 (measured 3e-7 at the default mesh)."""
    from fem.modal import modal_damping

    _, mu = modal_damping(tbeam_case, n_modes=3, element="corotational")
    c = tbeam_case.damping.c
    x, w = np.polynomial.legendre.leggauss(40)
    gmm = 0.0
    for i, beam in enumerate(tbeam_case.beams):
        s = 0.5 * beam.length * (x + 1)
        gmm += c * 0.5 * beam.length * np.sum(w * tbeam_modes.phi(i, s, 0)[0] ** 2)
    assert abs(mu[0, 0] / gmm - 1) < 1e-6


def test_tbeam_frequencies_converge_at_fourth_order(tbeam_case):
    """Mesh doubling 4 -> 8 -> 16 elements per beam (EA x 100): the observed order of modes
    2-5 is 4 (cubic Hermite bending, consistent mass)."""
    om = [corotational_modal(tbeam_case, elements_per_beam=n, axial_stiffness_factor=100.0).omega
          for n in (4, 8, 16)]
    orders = np.log2((om[0] - om[1]) / (om[1] - om[2]))[1:5]
    assert np.all((orders > 3.5) & (orders < 4.6)), orders


def test_constant_mass_neglects_little_kinetic_energy(tbeam_case, tbeam_modes):
    """What the constant mass matrix neglects (the rotation dependence of the corotational
    velocity field), measured on the linear orbit at Omega = 32.34 rad/s, w0 = 0.0008 m (the
    paper's Fig. 6 point): 1.4e-5 of the kinetic energy at 8 elements per 0.3 m, 3.4e-6 at 16,
    falling as h^2 (an element discretization error, not a model error)."""
    from fem.corotational.fields import coordinates_from_state, kinetic_energy_gap
    from fem.corotational.model import build_corotational
    from gmm.state import linear_orbit_state

    state = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, 32.34, 8e-4)
    gaps = []
    for n in (8, 16):
        model = build_corotational(tbeam_case, tbeam_case.fem.replace(element="corotational",
                                                                      element_length=0.3 / n))
        q, v = coordinates_from_state(model, state)
        Tc, Tf = kinetic_energy_gap(model, q, v)
        gaps.append(abs(Tc / Tf - 1))
    assert gaps[0] < 5e-5
    assert 3.0 < gaps[0] / gaps[1] < 5.0


@pytest.fixture(scope="module")
def linear_limit(tbeam_case, tbeam_modes):
    from fem.transient import fem_response
    from gmm.linear import linear_amplitude
    from gmm.state import linear_orbit_state

    omega, w0 = 32.34, 1e-6
    init = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, omega, w0)
    res = fem_response(tbeam_case, omega, w0, initial_state=init, t_max=40 * 2 * np.pi / omega,
                       element="corotational", steady_periods=10)
    return res, float(linear_amplitude(tbeam_case, omega, w0)[0])


def test_linear_limit_matches_linear_gmm(linear_limit):
    """w0 = 1e-6 at Omega = 32.34 rad/s (the case's point), started on the linear GMM orbit, the
    default mesh and step: the steady amplitude within 0.2 % of the linear GMM response; no mean
    offset and no 2 Omega harmonic to speak of."""
    res, lin = linear_limit
    assert abs(res.amplitude / lin - 1) < 2e-3
    assert abs(res.mean) < 1e-3 * res.amplitude
    assert res.harmonics[2] < 1e-3 * res.harmonics[1]


def test_response_result_and_channels(linear_limit):
    res, _ = linear_limit
    assert set(res.channels) >= {"tip", "tip_vel", "junction_v", "beam3_tip", "ws"}
    assert res.provenance.model == "fem-corotational"
    t = res.t
    assert np.all(np.diff(t) > 0)
    dv = np.gradient(res.channels["tip"], t)
    assert np.max(np.abs(dv[5:-5] - res.channels["tip_vel"][5:-5])) < 1e-2 * np.abs(res.channels["tip_vel"]).max()
    assert res.info["cpu_per_sim_second"] > 0 and res.info["newton"]["iterations_per_step"] >= 1


def test_reproducible_to_the_last_digit(tbeam_case, tbeam_modes):
    """Two runs of the same nonlinear point give bit-identical histories."""
    from fem.transient import fem_response
    from gmm.state import linear_orbit_state

    init = linear_orbit_state(tbeam_modes, tbeam_case.damping.c, 32.34, 8e-4)
    runs = [fem_response(tbeam_case, 32.34, 8e-4, initial_state=init, t_max=init.t0 + 0.5,
                         element="corotational") for _ in range(2)]
    for k in runs[0].channels:
        assert np.array_equal(runs[0].channels[k], runs[1].channels[k]), k


def test_newton_failure_is_a_fem_solve_error(tbeam_case):
    from fem import FemSolveError
    from fem.transient import fem_response

    with pytest.raises(FemSolveError, match="newton_max_iterations"):
        fem_response(tbeam_case, 32.0, 0.05, t_max=0.05, element="corotational", time_step=0.01,
                     newton_max_iterations=2, newton_tolerance=1e-14)


def test_cli_fem_modal_corotational(capsys):
    import json

    from validate.cli import main

    assert main(["fem-modal", str(TBEAM), "--json", "--set", "fem.element=corotational"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "corotational" in json.dumps(out)


# --------------------------------------------------------------------------- against ANCF (slow)


def rom_start(case, omega, w0):
    from validate.runs import rom_start as start

    return start(case, "LAGRANGE", omega, w0)[0]


@pytest.mark.slow
@pytest.mark.parametrize("omega, w0", [(32.34, 8e-4), (32.2, 5e-4), (32.0, 8e-4)])
def test_steady_amplitude_matches_ancf(tbeam_case, omega, w0):
    """The steady amplitude of the beam-2 tip at the three points, both models started on the
    Lagrangian ROM's orbit, at their default meshes (16 elements per 0.3 m) and step
    (2.5e-4 s), over the same simulated time ([fem] t_max, or until settled): within 0.2 %.
    Measured corotational / ANCF - 1: +0.0005 % (32.34), +0.003 % (32.2), -0.095 % (32.0, where
    both runs are still settling at 60 s on the large branch, amplitude 0.061 m; the
    corotational value moves by +0.035 % from 16 to 32 elements there)."""
    from fem.transient import fem_response

    init = rom_start(tbeam_case, omega, w0)
    ancf = fem_response(tbeam_case, omega, w0, initial_state=init)
    coro = fem_response(tbeam_case, omega, w0, initial_state=init, element="corotational")
    assert coro.sim_time == pytest.approx(ancf.sim_time, abs=1e-6) or "converged" in (ancf.ended, coro.ended)
    assert abs(coro.amplitude / ancf.amplitude - 1) < 2e-3


@pytest.mark.slow
def test_large_rotation_history_matches_ancf(tbeam_case):
    """w0 = 0.02 m near resonance from rest (the tip swings by 0.13 m, the junction turns by
    ~0.35 rad within 1.5 s): the corotational history (constant mass) follows the ANCF one (exact
    inertia of its interpolation) to the meshes' accuracy -- the measured bound of what the
    constant mass neglects at large rotation. Measured max difference / peak: tip 1.3e-4,
    junction 9.8e-5, beam-3 tip 1.8e-4 (32 corotational elements per 0.3 m: 8.6e-5 .. 9.8e-5;
    ANCF 16 vs 32 elements differ by 1e-4, tests/test_fem_transient.py)."""
    from fem.transient import fem_response

    a = fem_response(tbeam_case, 32.06, 0.02, t_max=1.5)
    b = fem_response(tbeam_case, 32.06, 0.02, t_max=1.5, element="corotational")
    assert np.abs(a.channels["tip"]).max() > 0.1
    for k in ("tip", "junction_v", "beam3_tip"):
        ya = a.channels[k]
        yb = np.interp(a.t, b.t, b.channels[k])
        assert np.abs(ya - yb).max() < 2e-3 * np.abs(ya).max(), k


def test_bench_fe_times_the_formulations_and_their_ratio(capsys):
    """``gmmval bench --fe`` times each formulation on the same point and prints the CPU ratio
    to the corotational model (the speed itself is the benchmark's output, not a test: it
    depends on the machine's load)."""
    import json

    from validate.cli import main

    assert main(["bench", "--fe", "--t-max", "0.2", "--fe-elements", "ancf,corotational", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    runs = out["formulations"]
    assert set(runs) == {"ancf", "corotational"}
    for r in runs.values():
        assert abs(r["transient_sim_s"] - 0.2) < 2 * r["time_step"] and r["cpu_per_sim_s"] > 0
    assert out["cpu_ratios"]["ancf/corotational"] == pytest.approx(
        runs["ancf"]["cpu_per_sim_s"] / runs["corotational"]["cpu_per_sim_s"])
    assert runs["corotational"]["elements_per_beam"] == {"beam1": 8, "beam2": 8, "beam3": 6}
    assert main(["bench", "--fe", "--fe-elements", "ancf,shell"]) == 2
