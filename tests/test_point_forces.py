"""Harmonic point forces (``[excitation] kind = "force"``, ``[[excitation.forces]]``): the case
reads them (at a beam end or an interior point, which splits the beam there), the ROMs get their
Galerkin projection (on two forcing channels, cos and sin, for forces of any phase), the
corotational FE a nodal load in its harmonic balance and its transient;
the linear limit is the FE's linear frequency response, and at a nonlinear point the Lagrangian
ROM meets the FE where the linear model does not."""
import math
from dataclasses import replace

import numpy as np
import pytest

from fem.corotational.dynamics import Integrator
from fem.corotational.frc import case_model, orbit
from fem.corotational.hb import FeHbSystem, response_dofs, tip_coefficients
from fem.corotational.modal import solve_modes
from gmm import hb as rom_hb
from gmm.dynamics import rom_response
from gmm.linear import frequency_response
from gmm.models import NotApplicable, build_rom
from gmm.modes import modes_from_case
from validate.case import CaseError, load_case
from validate.pipeline import linear_frc
from validate.profiles import get_profile
from validate.signals import BaseMotion

from .conftest import ROOT

LFRAME = ROOT / "cases" / "lframe.toml"
SHAKER = ROOT / "cases" / "lframe_shaker.toml"
#: the shipped L-frame on a held base, driven at its tip mass (beam2.end) along x instead of at
#: its corner along y: this force also loads the modes parametrically (the foreshortening of beam
#: 1 moves the tip along x)
AT_TIP = ['excitation.forces=[{at = "beam2.end", direction = 0.0}]']


#: two forces a quarter period apart: at the tip along x, and at the corner along y
TWO_PHASES = ['excitation.forces=[{at = "beam2.end", direction = 0.0}, '
              '{at = "beam1.end", direction = 90.0, amplitude = 0.5, phase = 90.0}]']


def _forced(extra=()):
    return load_case(SHAKER, list(AT_TIP) + list(extra))


@pytest.fixture(scope="module")
def tip_case():
    return _forced()


@pytest.fixture(scope="module")
def omega1(tip_case):
    return float(solve_modes(case_model(tip_case), 1)[0][0])


def _phasor(model, c) -> complex:
    a = tip_coefficients(model, c)
    return complex(a[1], -a[2])            # a1 cos + b1 sin = Re((a1 - i b1) e^{i Omega t})


def _rom_phasor(rom, c) -> complex:
    a = np.asarray(c) @ rom.tip_lin
    return complex(a[1], -a[2])


def test_a_force_at_an_interior_point_splits_its_beam_there():
    case = _forced(['excitation.forces=[{at = "beam1@40%", direction = [0, 1], amplitude = 2.0, phase = 180}]'])
    names = [(b.name, round(b.length, 12)) for b in case.beams]
    assert names == [("beam1#1", 0.12), ("beam1", 0.18), ("beam2", 0.3)]
    (f,) = case.excitation.forces
    assert (f.beam, f.direction_deg, f.amplitude, f.at) == ("beam1#1", 90.0, 2.0, "beam1@40%")
    assert f.phasor == pytest.approx(-2.0)
    assert case.excitation.level == ("F", "N")


@pytest.mark.parametrize("setting, key, expected", [
    ('excitation.forces=[{at = "beam1@0.4"}]', "excitation.forces.0.at", "with 0 < s < 0.3 m"),
    ('excitation.forces=[{at = "nosuch.end", direction = 0}]', "excitation.forces.0.at", "naming an existing beam"),
    ('excitation.forces=[{at = "beam2.end"}]', "excitation.forces.0.direction", "missing; expected this key"),
    ('excitation.forces=[{at = "beam2.end", direction = "up"}]', "excitation.forces.0.direction", "the name of a beam"),
    ('excitation.forces=[{at = "beam2.end", direction = 0, amplitude = 0}]', "excitation.forces.0.amplitude",
     "other than 0"),
    ("excitation.forces=[]", "excitation.forces", "at least one"),
    ("excitation.points=[{omega = 28.0, w0 = 1e-6}]", "excitation.points.0.w0", "'F' for kind = 'force'"),
    ('excitation.kind="base_displacement"', "excitation.F", "'w0' for kind = 'base_displacement'"),
])
def test_bad_forces_are_one_line_naming_the_key(setting, key, expected):
    with pytest.raises(CaseError) as err:
        _forced([setting])
    text = str(err.value)
    assert key in text and expected in text and "\n" not in text, text


def test_forces_on_a_moving_base_are_refused():
    with pytest.raises(CaseError, match=r"excitation.forces.*kind = \"force\""):
        load_case(LFRAME, ['excitation.forces=[{at = "beam2.end", direction = 0}]'])


@pytest.mark.parametrize("ratio", [0.9, 0.98, 1.05])
def test_linear_limit_is_the_fe_linear_frequency_response(tip_case, omega1, ratio):
    """F = 1 uN: the FE's harmonic balance equals the FE's own linear frequency response
    (K0 - Omega^2 M + i Omega D)^-1 F L to 1e-6 (its nonlinear part is ~slope^2 ~ 1e-12), and the
    GMM's LINEAR and LAGRANGE phasors are the FE's within 2e-4 (mesh and the FE's axial
    stiffness, as for base motion: 1.4e-5 to 6.4e-5 measured)."""
    model = case_model(tip_case)
    omega, F = ratio * omega1, 1e-6
    fe = orbit(model, omega, F)
    assert fe.converged and fe.stable
    system = FeHbSystem(model, 3)
    lin = system.coefficients(system.linear(omega, F))
    p_fe, p_lin = _phasor(model, fe.c), _phasor(model, lin)
    assert abs(p_fe / p_lin - 1) < 1e-6
    for name in ("LINEAR", "LAGRANGE"):
        rom = build_rom(tip_case, name, n_modes=8)
        p = rom_hb.solve(rom, omega, F)
        assert p.converged
        assert abs(_rom_phasor(rom, p.c) / p_fe - 1) < 2e-4, name


def test_lagrangian_rom_meets_the_fe_at_a_nonlinear_point(tip_case, omega1):
    """F = 0.1 N at 0.98 omega_1 (55 mm at the tip, where LINEAR is 4.4 % off the FE): the cubic
    Lagrangian ROM (8 modes) within 2e-4 of the FE (measured 7.3e-5), and without its parametric
    force term B q (the foreshortening of beam 1 moving the point the force acts on) it is
    further off than that (9.8e-4)."""
    omega, F = 0.98 * omega1, 0.1
    fe = orbit(case_model(tip_case), omega, F)
    assert fe.converged and fe.stable
    rom = build_rom(tip_case, "LAGRANGE", n_modes=8)
    assert np.abs(rom.A).max() > 0
    errs = {}
    for name, r in (("LAGRANGE", rom), ("no Bq", replace(rom, A=np.zeros_like(rom.A))),
                    ("LINEAR", build_rom(tip_case, "LINEAR", n_modes=8))):
        p = rom_hb.solve(r, omega, F)
        assert p.converged
        errs[name] = abs(rom_hb.tip_amplitude(r, p.c)[0] / fe.amplitude - 1)
    assert errs["LAGRANGE"] < 2e-4 < errs["no Bq"]
    assert errs["LINEAR"] > 0.02


def test_phases_superpose_in_the_fe(tip_case, omega1):
    """Two forces, at the tip along x and at the corner along y a quarter period later: in the
    linear limit the FE's phasor is the sum of each force's alone, the second turned by
    exp(i pi / 2); and an anti-phase force is the same force with the opposite sign."""
    omega, F = 0.98 * omega1, 1e-6
    corner = _forced(['excitation.forces=[{at = "beam1.end", direction = 90.0, amplitude = 0.5}]'])
    p = {}
    for key, case in (("both", _forced(TWO_PHASES)), ("tip", tip_case), ("corner", corner)):
        model = case_model(case)
        o = orbit(model, omega, F)
        assert o.converged
        p[key] = _phasor(model, o.c)
    assert abs(p["both"] - (p["tip"] + 1j * p["corner"])) < 1e-6 * abs(p["both"])
    assert abs(p["corner"]) > 0.05 * abs(p["tip"])
    anti = _forced(['excitation.forces=[{at = "beam2.end", direction = 0.0, phase = 180}]'])
    r0, r1 = build_rom(tip_case, "LINEAR", n_modes=4), build_rom(anti, "LINEAR", n_modes=4)
    np.testing.assert_allclose(r1.g, -r0.g)
    assert r0.g2 is None and r1.g2 is None


@pytest.mark.parametrize("order", [3, 5])
def test_roms_take_forces_out_of_phase(omega1, order):
    """The same two forces, 90 deg apart: the Lagrangian ROM (8 modes) carries the second on its
    sin(Omega t) channel. In the linear limit its phasor is the FE's within 2e-4 (measured
    6.4e-5, the mesh's as above), and at F = 0.05 N (27 mm at the tip, where LINEAR is 1.2 %
    off) harmonic balance and shooting both meet the FE within 2e-4 (measured 7.9e-5 at order 3,
    6.6e-5 at order 5), with a stable orbit."""
    case = _forced(TWO_PHASES)
    model = case_model(case)
    omega = 0.98 * omega1
    rom = build_rom(case, "LAGRANGE", n_modes=8, order=order)
    assert rom.g2 is not None and np.abs(rom.A2).max() == 0          # the corner force along y: no B
    lim = orbit(model, omega, 1e-6)
    p = rom_hb.solve(rom, omega, 1e-6)
    assert abs(_rom_phasor(rom, p.c) / _phasor(model, lim.c) - 1) < 2e-4
    fe = orbit(model, omega, 0.05)
    assert fe.converged and fe.stable
    p = rom_hb.solve(rom, omega, 0.05)
    assert p.converged and p.stable
    assert abs(rom_hb.tip_amplitude(rom, p.c)[0] / fe.amplitude - 1) < 2e-4
    shot = rom_response(rom, omega, 0.05, settings=case.rom)
    assert abs(shot.amplitude / fe.amplitude - 1) < 2e-4
    lin = rom_hb.solve(build_rom(case, "LINEAR", n_modes=8), omega, 0.05)
    assert abs(rom_hb.tip_amplitude(build_rom(case, "LINEAR", n_modes=8), lin.c)[0] / fe.amplitude - 1) > 0.005


def test_a_phased_rom_orbit_is_the_convolution_of_its_spectra(omega1):
    """The AFT residual of the two-channel ROM (order 5) equals the exact harmonic convolution
    of its coefficients (the sin channel's spectrum +-i/2 included), to round-off."""
    rom = build_rom(_forced(TWO_PHASES), "LAGRANGE", n_modes=3, order=5)
    omega = 0.98 * omega1
    p = rom_hb.solve(rom, omega, 0.05)
    c = p.c + 1e-3 * np.random.default_rng(1).standard_normal(p.c.shape)
    aft = rom_hb.system(rom, p.H).evaluate(c, omega, 0.05, jacobian=False).R
    exact = rom_hb.residual_convolution(rom, c, omega, 0.05)
    assert np.abs(aft - exact).max() < 1e-9 * np.abs(exact).max()


@pytest.mark.parametrize("model", ["CNDM", "INDM"])
def test_paper_form_says_it_needs_base_motion(tip_case, model):
    with pytest.raises(NotApplicable, match="written for base motion"):
        build_rom(tip_case, model, n_modes=2)


def test_the_fe_transient_takes_the_forces(tip_case, omega1):
    """Started on the FE's harmonic-balance orbit (F = 0.05 N, 0.98 omega_1, 27 mm at the tip),
    the corotational transient (generalized-alpha, h = T / 400) stays on it: over its fourth
    period the tip amplitude is the orbit's within 1e-4, and it returns to its start state within
    5e-4 (the step's period error, of order (Omega h)^2 / 12 = 2e-5 per period, and rho_inf = 0.9's
    numerical damping). With the load's phase reversed it leaves the orbit at once."""
    model = case_model(tip_case)
    omega, F = 0.98 * omega1, 0.05
    fe = orbit(model, omega, F)
    assert fe.converged and fe.stable
    H = (len(fe.c) - 1) // 2
    m = np.arange(1, H + 1)
    q0 = fe.c[0] + fe.c[1::2].sum(axis=0)
    v0 = omega * (m[:, None] * fe.c[2::2]).sum(axis=0)
    dofs, normal = response_dofs(model)
    steps = 400
    amplitude = {}
    for sign in (1.0, -1.0):
        run = Integrator(model.mesh, model.asm, 2 * math.pi / omega / steps, 0.9, 1e-10, 25, 4 * steps, dofs,
                         motion=BaseMotion(w0=F, omega=omega), forces=sign * model.forces)
        run.start(q0, v0, 0.0)
        assert run.advance(4 * steps) == 4 * steps
        tip = run.pq[3 * steps:, 0] * normal[0] + run.pq[3 * steps:, 1] * normal[1]
        amplitude[sign] = 0.5 * (tip.max() - tip.min())
        if sign > 0:                     # back at its start after four periods (measured 1.2e-4)
            assert np.max(np.abs(run.q - q0)) < 5e-4 * np.max(np.abs(q0))
    assert abs(amplitude[1.0] / fe.amplitude - 1) < 1e-4, (amplitude[1.0], fe.amplitude)
    assert abs(amplitude[-1.0] / fe.amplitude - 1) > 0.1


@pytest.mark.parametrize("extra", [(), TWO_PHASES], ids=["in phase", "two phases"])
def test_analytic_linear_response_takes_the_point_forces(omega1, extra):
    """``gmm.linear.frequency_response`` of a force-driven case is the response to its point
    forces at level F (both channels at once, by their complex phasors): the LINEAR ROM's orbit by
    harmonic balance on its cos and sin channels, to 1e-9 (both solve the same linear modal
    system), and the FE's linear phasor within 2e-4 (the mesh's, as above). The report draws it
    under the FRC, as for base motion (it read F as a base amplitude before: 10 m at the
    shaker's peak)."""
    case = _forced(extra)
    omega = np.array([0.95, 0.98, 1.0, 1.03]) * omega1
    V = frequency_response(modes_from_case(case, 8), case.damping.c, omega, 0.05, case)
    rom = build_rom(case, "LINEAR", n_modes=8)
    hb_phasor = [_rom_phasor(rom, rom_hb.solve(rom, om, 0.05).c) for om in omega]
    assert np.max(np.abs(V / hb_phasor - 1)) < 1e-9
    fe = _phasor(case_model(case), orbit(case_model(case), omega[1], 1e-6).c) * 0.05 / 1e-6
    assert abs(V[1] / fe - 1) < 2e-4, (V[1], fe)
    frc = linear_frc(load_case(SHAKER), get_profile("fast"))
    shaker = load_case(SHAKER)
    peak = np.max(np.abs(frequency_response(modes_from_case(shaker, 8), shaker.damping.c, frc["omega"],
                                            max(frc["w0"]), shaker)))
    assert 0.1 < peak < 0.15 and np.isclose(np.max(frc["amplitude"]), peak)
