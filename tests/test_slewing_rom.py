"""Physics of the slewing-beam reduced models: cantilever modes, ROM (b), ROM (a), motor.

Every test measures a physical property: orthogonality and the paper's c1, d1 of the modes;
energy and angular-momentum conservation of ROM (b); its linear limit against published rotating-
cantilever frequencies (centrifugal stiffening) and its nonlinear coefficients against the
classical inextensible-cantilever values; convergence in the number of modes; the exact motor
solution against a numerical one.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gmm.quadrature import gauss_legendre
from gmm.slewing_modes import CantileverModes, cantilever_betas
from gmm.slewing_rom import HubBeamRom

ROOT = Path(__file__).resolve().parents[1]
NULL = ROOT / "cases" / "slewing_balthazar_null.toml"
COUPLED = ROOT / "cases" / "slewing_balthazar_coupled.toml"


@pytest.fixture(scope="module")
def coupled():
    from validate.case import load_case

    return load_case(COUPLED)


# --------------------------------------------------------------------------- modes


def test_cantilever_roots_and_orthonormality():
    b = cantilever_betas(6)
    # 1 + cos b cosh b = 0; the roots as tabulated (Blevins, Formulas for natural frequency, 1979)
    assert np.allclose(b, [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839, 17.27875953],
                       rtol=0, atol=1e-8)
    # and the asymptote (2k - 1) pi / 2 with the error ~ 2 exp(-beta) it should have
    k = np.arange(1, 7)
    assert np.all(np.abs(b - (2 * k - 1) * np.pi / 2) < 2.2 * np.exp(-b))
    m = CantileverModes(6)
    x, w = gauss_legendre(0.0, 1.0, 24, 8)
    p0, p2 = m.phi(x, 0), m.phi(x, 2)
    assert np.allclose((p0 * w) @ p0.T, np.eye(6), atol=1e-11)
    assert np.allclose((p2 * w) @ p2.T, np.diag(m.beta**4), rtol=1e-10, atol=1e-8)
    # phi'''' = beta^4 phi, and the free-end conditions
    assert np.allclose(m.phi(x, 4), m.beta[:, None] ** 4 * p0, atol=1e-8 * m.beta.max() ** 4)
    assert np.allclose(m.phi(1.0, 2)[:, 0], 0, atol=1e-9) and np.allclose(m.phi(1.0, 3)[:, 0], 0, atol=1e-8)


def test_modal_coupling_is_two_over_beta_squared_like_the_papers_c1_d1():
    """int xi phi_k = phi_k''(0) / beta^4 = 2 / beta^2; printed c1 = 0.5701570, d1 = 0.0906697."""
    m = CantileverModes(4)
    x, w = gauss_legendre(0.0, 1.0, 24, 8)
    a = m.phi(x, 0) @ (w * x)
    assert np.allclose(a, 2 / m.beta**2, rtol=1e-12)
    assert np.allclose(m.phi(0.0, 2)[:, 0], 2 * m.beta**2, rtol=1e-12)
    # the print agrees to 0.25 % (c1) and 0.11 % (d1): rounding or a slightly different beta
    assert abs(0.5701570 / a[0] - 1) < 2.5e-3 and abs(0.0906697 / a[1] - 1) < 1.2e-3


# --------------------------------------------------------------------------- ROM (b) structure


def _random_state(n, rng, scale=0.02):
    return rng.normal(0, scale, n), rng.normal(0, 1.0, n), float(rng.normal(0, 20.0))


def test_compiled_equations_match_the_tensor_form():
    rom = HubBeamRom.build(3, 0.3, 0.00675, 0.0036458, 0.0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, thd = _random_state(3, rng)
        tq, J = float(rng.normal()), 2e-4
        thdd, qdd, mroot = rom.evaluate(q, qd, thd, tq, J, ideal=False)
        z = rom.accelerations(q, qd, thd, tq, J)
        assert np.allclose(np.r_[thdd, qdd], z, rtol=1e-10, atol=1e-12 * np.abs(z).max())
        assert np.isclose(mroot, J * thdd - tq, rtol=1e-9, atol=1e-14)
        thdd_i, qdd_i, _ = rom.evaluate(q, qd, thd, tq, J, ideal=True)
        assert thdd_i == pytest.approx(tq / J)
        assert np.allclose(qdd_i, rom.beam_accelerations(q, qd, thd, tq / J), rtol=1e-10, atol=1e-12)


def _free_motion(rom, J, drive, y0, t_end, voltage=0.0):
    """Integrate ROM (b) + armature from y0 = (theta, q, theta', q', i)."""
    n = rom.n

    def f(t, y):
        q, thd, qd, i = y[1:n + 1], y[n + 1], y[n + 2:2 * n + 2], y[-1]
        thdd, qdd, _ = rom.evaluate(q, qd, thd, drive.torque(i, thd), J, False)
        return np.r_[thd, qd, thdd, qdd, drive.current_rate(voltage, i, thd)]

    return solve_ivp(f, (0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)


def test_energy_is_conserved_without_resistance_friction_or_voltage(coupled):
    """U = 0, R = 0, Cm = 0: magnetic + hub + beam kinetic + strain energy is a constant of motion
    (large deflection: tip slope ~0.3 rad, hub at 25 rad/s)."""
    from validate.motor import drive_from_case

    dr = drive_from_case(coupled, 1.0)
    dr = replace(dr, motor=replace(dr.motor, resistance=0.0, viscous_friction=0.0))
    b = coupled.beams[0]
    rom = HubBeamRom.build(3, b.length, b.rhoA, b.EI)
    y0 = np.r_[0.0, 0.03, -0.004, 0.001, 25.0, 0.0, 2.0, 0.0, 1.5]
    sol = _free_motion(rom, dr.J, dr, y0, 0.4)
    n = 3
    E = [0.5 * dr.motor.inductance * y[-1] ** 2 + rom.kinetic(y[1:4], y[5:8], y[4], dr.J) + rom.strain(y[1:4])
         for y in sol.sol(np.linspace(0, 0.4, 81)).T]
    E = np.array(E)
    slope = np.abs(CantileverModes(n).phi(1.0, 1)[:, 0] @ sol.y[1:4]).max() / b.length
    assert slope > 0.1          # genuinely nonlinear
    assert np.ptp(E) / E[0] < 1e-9


def test_angular_momentum_is_conserved_on_a_free_hub(coupled):
    """Kt = Kb = 0, Cm = 0: no torque on the hub, so M_tt theta' + M_tq . q' is constant while the
    beam vibrates (Coriolis and axial-shortening terms exchange it between hub and beam)."""
    from validate.motor import drive_from_case

    dr = drive_from_case(coupled, 1.0)
    dr = replace(dr, motor=replace(dr.motor, torque_constant=0.0, back_emf_constant=0.0, viscous_friction=0.0))
    b = coupled.beams[0]
    rom = HubBeamRom.build(3, b.length, b.rhoA, b.EI)
    y0 = np.r_[0.0, 0.04, 0.002, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0]
    sol = _free_motion(rom, dr.J, dr, y0, 0.3)
    Y = sol.sol(np.linspace(0, 0.3, 61)).T
    H = np.array([rom.angular_momentum(y[1:4], y[5:8], y[4], dr.J) for y in Y])
    assert np.ptp(Y[:, 4]) > 0.05 * abs(Y[0, 4])      # the hub speed does change ...
    assert np.ptp(H) / abs(H[0]) < 1e-9                # ... the angular momentum does not


# --------------------------------------------------------------------------- linear limits


#: Flapwise natural frequencies omega sqrt(m L^4 / EI) of a uniform cantilever spinning at
#: Omega sqrt(m L^4 / EI) about an axis through its root (hub radius 0): J. R. Banerjee, J. Sound
#: Vib. 233 (2000) 857-875, Table 1 (the same values as Wright et al., J. Appl. Mech. 49 (1982)).
#: The slewing beam bends in the plane of rotation: omega_inplane^2 = omega_flap^2 - Omega^2.
BANERJEE_2000 = {1.0: (3.6816, 22.1810), 2.0: (4.1373, 22.6149), 5.0: (6.4495, 25.4461),
                 10.0: (11.2023, 33.6404)}


@pytest.mark.parametrize("spin", sorted(BANERJEE_2000))
def test_linear_limit_centrifugal_stiffening_vs_published_frequencies(spin):
    rom = HubBeamRom.build(8, 1.0, 1.0, 1.0)
    w = rom.linear_frequencies(spin=spin)[:2]
    flap = np.sqrt(w**2 + spin**2)
    # 8 modes: Galerkin truncation < 5e-5; the table prints 5-6 digits
    assert np.allclose(flap, BANERJEE_2000[spin], rtol=1e-4)


def test_linear_limit_at_rest_is_the_clamped_free_cantilever():
    rom = HubBeamRom.build(5, 0.3, 0.00675, 0.0036458)
    assert np.allclose(rom.linear_frequencies(spin=0.0), rom.omega0, rtol=1e-11)
    assert np.allclose(rom.omega0[:2] * np.sqrt(0.00675 * 0.3**4 / 0.0036458), [3.5160, 22.0345], rtol=2e-5)


def test_free_hub_limits_are_the_hinged_free_and_clamped_free_beams():
    """Linearized about rest with a free hub: J = 0 leaves a hinge, tan(beta) = tanh(beta)
    (beta^2 = 15.4182, 49.9649); J -> infinity the clamp (3.5160, 22.0345)."""
    from scipy.optimize import brentq

    beta = [brentq(lambda b: np.tan(b) - np.tanh(b), (k + 0.01) * np.pi, (k + 0.49) * np.pi) for k in (1, 2)]
    rom = HubBeamRom.build(8, 1.0, 1.0, 1.0)
    assert np.allclose(rom.linear_frequencies(J=0.0)[:2], np.square(beta), rtol=1e-5)
    assert np.allclose(rom.linear_frequencies(J=1e9)[:2], rom.omega0[:2], rtol=1e-8)


def test_rotating_frequencies_converge_from_above_in_the_number_of_modes():
    """Rayleigh-Ritz: each added mode can only lower the frequencies (upper bounds)."""
    w = [HubBeamRom.build(n, 1.0, 1.0, 1.0).linear_frequencies(spin=10.0)[0] for n in range(1, 8)]
    d = np.diff(w)
    assert np.all(d <= 1e-12)
    assert abs(d[-1]) < 0.05 * abs(d[0])


def test_nonlinear_coefficients_are_the_classical_inextensible_cantilever_values():
    """Single-mode inextensible cantilever, q'' + w^2 q + a1 q^3 + a2 (q q'^2 + q^2 q'') = 0 with
    a1 = 40.4407 (curvature) and a2 = 4.59686 (axial-shortening inertia) for int phi^2 = 1
    (Crespo da Silva & Glynn 1978; Nayfeh & Pai, Linear and Nonlinear Structural Mechanics, 2004)."""
    rom = HubBeamRom.build(1, 1.0, 1.0, 1.0)
    assert 2 * rom.W[0, 0, 0, 0] == pytest.approx(40.4407, rel=2e-5)
    assert rom.N[0, 0, 0, 0] == pytest.approx(4.59686, rel=2e-5)


# --------------------------------------------------------------------------- ROM (a) vs ROM (b)


def test_coefficient_table_rom_a_vs_rom_b():
    from gmm.slewing_paper import coefficient_table, derived_coefficients

    d = derived_coefficients()
    # independent of the quadrature (smooth integrands)
    d2 = derived_coefficients(n_quadrature=16)
    assert all(abs(d[k] - d2[k]) <= 1e-10 * max(1, abs(d[k])) for k in d)
    # Lagrangian structure: the diagonal Coriolis terms vanish (c4 = c6 = 0, d5 = d7 = 0) ...
    assert abs(d["c4"]) < 1e-12 and abs(d["c6"]) < 1e-12 and abs(d["d5"]) < 1e-12 and abs(d["d7"]) < 1e-12
    # ... and the velocity term x1 x2^2 has the coefficient of x1^2 x1'' (both c12 in the print)
    assert d["c12v"] == pytest.approx(d["c12"], rel=1e-12)
    # the centrifugal coefficient of mode 1 in the plane of rotation is Southwell's 1.1933 - 1
    assert d["c2"] == pytest.approx(1.1933 - 1.0, abs=2e-4)
    rows = coefficient_table()
    assert len(rows) == 52 and all(np.isfinite(r["printed"]) and np.isfinite(r["derived"]) for r in rows)
    agree = {r["coefficient"] for r in rows if r["agree"]}
    # what agrees with the print: the linear modal couplings c1, d1 (within 0.25 %)
    assert {"c1", "d1"} <= agree


# --------------------------------------------------------------------------- motor


def test_exact_motor_solution_matches_numerical_integration(coupled):
    from validate.motor import drive_from_case, motor_alone, VoltageProfile

    for ng in (1.0, 3.0):
        mot = motor_alone(coupled, ng)
        dr, U = drive_from_case(coupled, ng), VoltageProfile(coupled.voltage)
        A, bvec = dr.state_matrix(), dr.input_vector()
        t = np.linspace(0, 2.0, 201)
        sol = solve_ivp(lambda tt, x: A @ x + bvec * float(U(tt)), (0, 2.0), np.zeros(3), method="DOP853",
                        rtol=1e-12, atol=1e-12, t_eval=t, max_step=0.01)
        ms = mot(t)
        assert np.allclose(ms.theta, sol.y[0], rtol=1e-8, atol=1e-8)
        assert np.allclose(ms.theta_dot, sol.y[1], rtol=1e-8, atol=1e-7)
        assert np.allclose(ms.current, sol.y[2], rtol=1e-8, atol=1e-8)


def test_motor_steady_speed_is_the_torque_balance(coupled):
    """Constant U: theta' -> Kt U / (Ng (Kt Kb + R Cm)) (back-emf and friction balance the torque)."""
    from validate.case import Voltage
    from validate.motor import MotorAlone, VoltageProfile, drive_from_case

    V = Voltage(kind="piecewise_linear", times=(0.0, 0.01, 50.0, 50.01), values=(0.0, 7.0, 7.0, 0.0))
    for ng in (1.0, 2.0):
        dr = drive_from_case(coupled, ng)
        m = dr.motor
        w = MotorAlone(dr, VoltageProfile(V)).theta_dot(5.0)
        assert w == pytest.approx(m.torque_constant * 7.0 / (ng * (m.torque_constant * m.back_emf_constant
                                                                     + m.resistance * m.viscous_friction)), rel=1e-9)


# --------------------------------------------------------------------------- simulated runs (fast)


def test_rom_b_runs_close_their_energy_balance_and_converge_in_modes(coupled):
    """Coupled case, Ng = 1, nonideal: energy balance to integration tolerance, and the peak tip
    deflection converges as modes are added (n = 1..4)."""
    from gmm.slewing_sim import simulate_rom_b

    run = replace(coupled.slewing.fast, t_end=1.25)
    peaks = []
    for n in (1, 2, 3, 4):
        r = simulate_rom_b(coupled, 1.0, "nonideal", run, n=n)
        assert r.energy_closure() < 1e-8 and r.beam_energy_closure() < 1e-6
        peaks.append(np.abs(r["tip"]).max())
    d = np.abs(np.diff(peaks))
    assert d[-1] < 0.2 * d[0] and d[-1] / peaks[-1] < 5e-3


def test_null_case_ideal_equals_nonideal_in_both_roms():
    from validate.case import load_case
    from gmm.slewing_sim import simulate_rom_a, simulate_rom_b
    from validate.slewing import relative_difference

    from validate.motor import drive_from_case

    case = load_case(NULL)
    run = case.slewing.fast
    b_ = case.beams[0]
    I_b = b_.rhoA * b_.length**3 / 3
    for sim in (simulate_rom_b, simulate_rom_a):
        for ng in case.hub.gear_ratios:
            a, b = sim(case, ng, "ideal", run), sim(case, ng, "nonideal", run)
            d_theta = relative_difference(b["theta"], a["theta"])
            assert d_theta < 1e-4
            assert relative_difference(b["tip"], a["tip"]) < 1e-4
            # what is left is the beam's inertia the ideal source ignores: theta scales as
            # 1 / (J + I_b) in this slow drive (mechanical time constant ~600 s)
            J = drive_from_case(case, ng).J
            assert d_theta == pytest.approx(I_b / (J + I_b), rel=0.03)


def test_coupled_case_interaction_shrinks_with_gear_ratio(coupled):
    """The paper's claim, measured: ideal minus nonideal decreases from Ng = 1 to Ng = 3."""
    from gmm.slewing_sim import simulate_rom_b
    from validate.slewing import relative_difference

    run = coupled.slewing.fast
    dth, dtip = [], []
    for ng in coupled.hub.gear_ratios:
        a, b = simulate_rom_b(coupled, ng, "ideal", run), simulate_rom_b(coupled, ng, "nonideal", run)
        dth.append(relative_difference(b["theta"], a["theta"]))
        dtip.append(relative_difference(b["tip"], a["tip"]))
    assert np.all(np.diff(dth) < 0) and np.all(np.diff(dtip) < 0)
    assert dth[0] > 1e-3 and dtip[0] > 0.1          # and it is not a null case
