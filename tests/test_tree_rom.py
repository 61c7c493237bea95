"""Reduced models of general trees: the Lagrangian ROM's kinematics (junction shifts turned by
the junction angle, point masses), its consistency with the global modes, energies, and the
response point of the case's [response] against FE."""
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import simpson

from gmm.lagrange import energy, kinetic_energy, lagrange_rom, mass_tensors, base_tensors, tbeam_fields, tree_fields
from gmm.linear import linear_rom, participation
from gmm.models import build_rom
from gmm.modes import modes_from_case
from validate.case import load_case

from .conftest import ROOT, TBEAM
from .tree_support import six_beam_case

LFRAME = ROOT / "cases" / "lframe.toml"
YTREE = ROOT / "cases" / "ytree.toml"


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(np.asarray(b)).max(), 1e-300)


@pytest.fixture(scope="module")
def ytree_modes():
    return modes_from_case(load_case(YTREE), 4)


def test_tree_fields_are_the_tee_table_for_the_tee(tbeam_modes):
    """For the T the general construction (each beam's start displacement turned from its
    parent's end) gives the tensors of the T's own hand-written table (gmm.lagrange docstring)."""
    modes = modes_from_case(load_case(TBEAM), 4)
    f_tee, _ = tbeam_fields(modes, 24, 4)
    f_tree, _ = tree_fields(modes, 24, 4)
    for a, b in zip(mass_tensors(f_tee) + base_tensors(f_tee), mass_tensors(f_tree) + base_tensors(f_tree)):
        assert _rel(b, a) < 1e-13


@pytest.mark.parametrize("which", ["ytree", "six"])
def test_lagrange_linear_part_is_the_modal_model(which, ytree_modes, tmp_path):
    """Linearized, the Lagrangian ROM of a tree with point masses is the modal model: M0 = I
    (its kinetic energy holds the same axial motion and masses as the modes' (33)),
    K = diag(omega^2), g = the participation along the base motion."""
    modes = ytree_modes if which == "ytree" else modes_from_case(load_case(six_beam_case(tmp_path)), 4)
    rom = lagrange_rom(modes, c=0.0)
    assert _rel(rom.M0, np.eye(4)) < 1e-9
    assert _rel(rom.K, np.diag(modes.omega**2)) < 1e-9
    assert _rel(rom.g, participation(modes)) < 1e-9
    assert _rel(rom.tip_lin, linear_rom(modes, 0.0).tip_lin) == 0.0
    assert _rel(rom.A, rom.A.T) < 1e-12 and np.abs(rom.A).max() > 0


def test_tree_energies_against_direct_evaluation(ytree_modes):
    """Kinetic energy and ws' cross term from the fields of gmm.state (the start of every beam
    turned from its parent's end value by value, second-order foreshortening) and the point
    masses, by Simpson's rule: independent of the tensor assembly. The response point is the
    twig tip's transverse displacement with its junction shift."""
    from gmm.state import beam_fields

    modes = ytree_modes
    s = modes.structure
    rom = lagrange_rom(modes, c=0.0)
    pa, pn = s.base_projection()
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.normal(size=4) * [0.03, 0.006, 0.003, 0.001]
        qd = rng.normal(size=4) * [1.0, 0.4, 0.2, 0.1]
        F = beam_fields(modes, q, qd, points=1201)
        T = sum(0.5 * s.rho[i] * simpson(vd**2 + ud**2, x=x) for i, (x, v, vd, u, ud) in enumerate(F))
        T += sum(0.5 * s.m_end[i] * (F[i][2][-1] ** 2 + F[i][4][-1] ** 2) for i in range(s.nb))
        T += sum(0.5 * s.J_end[i] * (qd @ modes.phi(i, np.array([s.l[i]]), 1)[:, 0]) ** 2 for i in range(s.nb))
        T_lin = 0.5 * qd @ rom.M0 @ qd
        T_nl = kinetic_energy(rom, q, qd)[0] - T_lin
        assert abs(T_nl - (T - T_lin)) < 1e-7 * abs(T - T_lin)
        b = sum(s.rho[i] * (pa[i] * simpson(F[i][4], x=F[i][0]) + pn[i] * simpson(F[i][2], x=F[i][0]))
                + s.m_end[i] * (pa[i] * F[i][4][-1] + pn[i] * F[i][2][-1]) for i in range(s.nb))
        assert abs((rom.A @ q) @ qd - (b - rom.g @ qd)) < 1e-7 * abs((rom.A @ q) @ qd)
        assert abs(rom.tip(q) - F[s.response][1][-1]) < 1e-12


def test_tree_energy_conserved_undamped_unforced(ytree_modes):
    """No damping, no forcing, a large start (slopes > 0.2 rad): energy constant to 1e-6 over
    20 periods; dropping the q'q'q terms breaks it by orders of magnitude."""
    from gmm.dynamics import integrate

    rom = replace(lagrange_rom(ytree_modes, c=0.0), C=np.zeros((4, 4)))

    def run(r, periods):
        y0 = np.concatenate([[0.02, -0.003, 0.002, -0.0005], np.zeros(4)])
        _, Y, _, _ = integrate(r, float(r.omega[0]), 0.0, y0, 0.0, periods, 4096)
        return Y, energy(r, Y[:, :4], Y[:, 4:])

    Y, E = run(rom, 20)
    assert rom.max_slope(Y[:, :4]) > 0.2
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-6
    _, Eb = run(replace(rom, H3=np.zeros_like(rom.H3)), 5)
    assert np.abs(Eb - Eb[0]).max() / Eb[0] > 100 * drift


# --------------------------------------------------------------------------- against FE


def _linear_limit(case, frac=0.98, w0=1e-6, **fem):
    """LINEAR ROM (periodic orbit by shooting) and FE (started on the linear orbit, 20 periods,
    EA x 100 as the GMM's inextensible beams) at Omega = frac omega_1: 2 % below the first
    resonance, where a model difference shows within the run (the free part of a start off the
    FE's orbit beats at omega_1 - Omega, ~2.5 rad in 20 periods) and the FE's period error
    (~(omega h)^2 / 12) is small against the detuning."""
    from fem.transient import fem_response
    from gmm.dynamics import rom_response
    from gmm.state import linear_orbit_state

    modes = modes_from_case(case, 4)
    omega = frac * modes.omega[0]
    rom = rom_response(build_rom(case, "LINEAR"), omega, w0, settings=case.rom)
    init = linear_orbit_state(modes, case.damping.c, omega, w0)
    fe = fem_response(case, omega, w0, initial_state=init, t_max=20 * 2 * np.pi / omega, steady_periods=4,
                      axial_stiffness_factor=100.0, **fem)
    return rom, fe


def test_linear_rom_follows_the_response_beam_tbeam_beam3():
    """response.beam = beam3: the ROM's output is the beam-3 tip, as the FE's (not beam 2's)."""
    case = load_case(TBEAM, ["response.beam=beam3"])
    rom, fe = _linear_limit(case)
    beam2 = build_rom(load_case(TBEAM), "LINEAR")
    assert _rel(build_rom(case, "LINEAR").tip_lin, beam2.tip_lin) > 0.1       # a different point
    assert abs(fe.amplitude / rom.amplitude - 1) < 0.005


@pytest.mark.parametrize("path", [LFRAME, YTREE])
def test_linear_limit_shipped_trees(path):
    rom, fe = _linear_limit(load_case(path))
    assert abs(fe.amplitude / rom.amplitude - 1) < 0.005


@pytest.mark.slow
@pytest.mark.parametrize("path, frac, w0, fem", [
    # 3 % above the first resonance; rho_inf 0.9 here: with 0.99 Newton fails in the first
    # 0.06 s at this amplitude, and the frequency error rho_inf 0.9 brings (8e-5) moves the
    # amplitude by ~0.3 % this far from resonance
    (LFRAME, 1.03, 3e-3, {"newton_max_iterations": 40, "spectral_radius": 0.9}),
    (YTREE, 1.03, 7e-3, {"newton_max_iterations": 40}),
])
def test_nonlinear_point_shipped_trees(path, frac, w0, fem):
    """Tip slope >= 0.1 rad: the FE run started on the Lagrangian ROM's orbit settles within
    1 % of it, closer to it than to the LINEAR model (the FE sees the nonlinearity the ROM
    predicts), with the ROM's mean offset."""
    from fem.transient import fem_response
    from gmm.dynamics import orbit_state, rom_response

    case = load_case(path)
    modes = modes_from_case(case, 4)
    omega = frac * modes.omega[0]
    settings = case.rom
    lag = rom_response(build_rom(case, "LAGRANGE"), omega, w0, settings=settings)
    lin = rom_response(build_rom(case, "LINEAR"), omega, w0, settings=settings)
    assert lag.info["max_slope"] >= 0.1
    init = orbit_state(modes, lag)
    fe = fem_response(case, omega, w0, initial_state=init, t_max=init.t0 + 30.0, **fem)
    assert fe.ended == "converged"
    err = abs(fe.amplitude / lag.amplitude - 1)
    assert err < 0.01 and abs(fe.amplitude / lin.amplitude - 1) > 2 * err
    assert fe.mean == pytest.approx(lag.mean, rel=0.05)


def test_linear_limit_base_motion_along_an_oblique_beam():
    """Base motion along the Y-tree's upper branch (60 deg from x): the participation along any
    direction against the FE's inertial loads -ws'' along it (the prescribed clamp motion needs
    x or y)."""
    rom, fe = _linear_limit(load_case(YTREE, ["excitation.along=upper"]), base_motion="inertial")
    assert abs(fe.amplitude / rom.amplitude - 1) < 0.005
