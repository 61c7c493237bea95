"""The FE's periodic orbit by shooting (fem/corotational/shooting.py): the linear frequency response and
the damped linear multipliers in the small-amplitude limit, and the orbit a long transient of the
same steps stays on at the T-beam's peak. A coarse mesh (4, 4, 3 elements) keeps each solve to
seconds: the properties tested do not depend on the mesh."""
import numpy as np
import pytest
from scipy.linalg import eig, solve

COARSE = {"elements_per_beam": [4, 4, 3]}


def _model(case, over=COARSE):
    from fem.corotational.model import build_corotational
    from fem.mesh import resolve_settings

    st = resolve_settings(case, {**over, "element": "corotational"})
    return st, build_corotational(case, st)


def _linear_start(case, omega, w0):
    from gmm.modes import modes_from_case
    from gmm.state import linear_orbit_state

    return linear_orbit_state(modes_from_case(case, 4), case.damping.c, omega, w0)


def test_small_amplitude_orbit_is_the_linear_frequency_response_and_its_multipliers_the_damped_modes(tbeam_case):
    """At w0 = 1e-7 m (slopes ~1e-5 rad) the orbit's tip amplitude is |X_tip| of (K - Omega^2 M + i
    Omega D) X = Omega^2 w0 M r of the same FE matrices, and its slowest multipliers are exp(lambda T)
    of the lowest damped modes (lambda of lambda^2 M + lambda D + K). Tolerances: the step's period
    error (~5e-6 at omega h = 0.008) times the curve's |d ln A / d ln Omega| (~30 at 31 rad/s) is
    1.5e-4, the scheme's dissipation over one period of the two lowest modes below 1e-4."""
    from fem.corotational.assembly import band_to_dense
    from fem.corotational.modal import reference_matrices
    from fem.corotational.response import probes
    from fem.corotational.shooting import fe_periodic_orbit

    omega, w0 = 31.0, 1e-7
    o = fe_periodic_orbit(tbeam_case, omega, w0, _linear_start(tbeam_case, omega, w0), overrides=COARSE)
    st, m = _model(tbeam_case)
    K, M = reference_matrices(m)
    D = band_to_dense(m.asm.Db)
    F = m.asm.mass_times(m.mesh.translation(m.along))
    X = solve(K - omega ** 2 * M + 1j * omega * D, omega ** 2 * w0 * F)
    probes, ch = probes(m)
    cx, cy, nrm = ch["tip"]
    a_lin = abs(X[probes[cx]] * nrm[0] + X[probes[cy]] * nrm[1])
    assert o.amplitude == pytest.approx(a_lin, rel=3e-4)
    assert o.stable and o.iterations <= 6
    n = K.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-solve(M, K), -solve(M, D)]])
    lam = eig(A, right=False)
    T = 2 * np.pi / omega
    mu = np.exp(lam * T)
    low = np.sort(np.abs(mu[np.argsort(np.abs(lam.imag))][:4]))[::-1]      # the two lowest modes (pairs)
    got = np.sort(np.abs(o.multipliers))[::-1]
    assert got[0] == pytest.approx(low[0], abs=1e-4)
    # every slow multiplier lies inside the unit circle by the physical damping at least as the lowest modes
    assert got[0] < 1 and np.all(got <= got[0])


@pytest.mark.parametrize("tol", [1e-9])
def test_a_long_transient_of_the_same_steps_stays_on_the_orbit_at_the_peak(tbeam_case, tol):
    """From the orbit at the T-beam's peak (32.05 rad/s, w0 = 0.8 mm, slopes ~0.4 rad), 200 periods
    of the transient at the case's Newton tolerance keep the amplitude within 3e-5 (the orbit's noise
    floor, fem.corotational.shooting.AMP_TOL, plus the steps' noise at 1e-9), while a start on the ROM
    orbit (4 % above) is still 0.1 % off after 200 periods: the slowest multiplier is a complex pair
    of modulus ~0.995."""
    import fem.corotational.shooting as fp
    from validate.runs import rom_start
    from validate.signals import steady_state

    omega, w0 = 32.05, 0.0008
    init, _ = rom_start(tbeam_case, "LAGRANGE", omega, w0)
    o = fp.fe_periodic_orbit(tbeam_case, omega, w0, init, overrides=COARSE)
    assert o.stable and 0.99 < o.slowest < 1.0
    pair = o.multipliers[:2]
    assert abs(pair[0].imag) > 1e-3 and pair[0] == pytest.approx(np.conj(pair[1]))
    st, m = _model(tbeam_case)

    def amplitude_after(x, periods):
        P = fp._PeriodMap(m, st, omega, w0, init.t0, st.time_step)
        P._make = (lambda make: lambda capacity: _with_tol(make(capacity), tol))(P._make)
        r = P.run(x, periods)
        cx, cy, nrm = P.channels["tip"]
        y = r.pq[:r.rows, cx] * nrm[0] + r.pq[:r.rows, cy] * nrm[1]
        return steady_state(r.t[:r.rows], y, omega, 10).amplitude

    assert amplitude_after(o.x, 200) == pytest.approx(o.amplitude, rel=3e-5)
    P = fp._PeriodMap(m, st, omega, w0, init.t0, st.time_step)
    from fem.corotational.fields import coordinates_from_state

    x_rom = P.state(*coordinates_from_state(m, init))
    assert abs(amplitude_after(x_rom, 200) / o.amplitude - 1) > 1e-3


def test_an_orbit_continued_from_its_neighbour_is_the_orbit_solved_from_the_rom(tbeam_case):
    """Continuation (start_orbit): from the solved orbit at 32.00 rad/s, 0.8 mm, the orbit at the
    same point again needs at most one Newton iteration and lands within the noise floor (AMP_TOL);
    the orbit at 32.005 rad/s continued from it (10 % higher: the curve is steep there) is the one
    solved there from the ROM orbit, within SLOW_TOL: a solve stops at a slow residual below it, and
    with the slowest |mu| at 0.995 a residual of 2e-5 of the scale leaves ~4e-5 in the amplitude
    (measured on this mesh continuing from 32.00 to 32.02 rad/s, 53 % higher: 11 iterations, 4.4e-5
    from the direct solve; 9e-6 at 32.005); a state of another mesh is a ValueError."""
    import fem.corotational.shooting as fp
    from validate.runs import rom_start

    w0 = 0.0008
    init, _ = rom_start(tbeam_case, "LAGRANGE", 32.0, w0)
    o = fp.fe_periodic_orbit(tbeam_case, 32.0, w0, init, overrides=COARSE)
    again = fp.fe_periodic_orbit(tbeam_case, 32.0, w0, init, overrides=COARSE, start_orbit=o)
    assert again.iterations <= 1 and again.amplitude == pytest.approx(o.amplitude, rel=fp.AMP_TOL)
    assert again.info["continued_from"] == {"omega": 32.0, "w0": w0, "amplitude": o.amplitude}
    init2, _ = rom_start(tbeam_case, "LAGRANGE", 32.005, w0)
    direct = fp.fe_periodic_orbit(tbeam_case, 32.005, w0, init2, overrides=COARSE)
    cont = fp.fe_periodic_orbit(tbeam_case, 32.005, w0, init2, overrides=COARSE, start_orbit=o)
    assert abs(direct.amplitude / o.amplitude - 1) > 100 * fp.SLOW_TOL          # a step the test can see
    assert cont.amplitude == pytest.approx(direct.amplitude, rel=fp.SLOW_TOL) and cont.stable
    with pytest.raises(ValueError, match="an orbit of the same mesh"):
        fp.fe_periodic_orbit(tbeam_case, 32.005, w0, init2, overrides={"elements_per_beam": [5, 4, 3]}, start_orbit=o)


def _with_tol(integrator, tol):
    integrator.tol = tol
    return integrator


def test_a_shooting_result_round_trips_through_its_dict(tbeam_case):
    from fem.corotational.shooting import FePeriodicOrbit, fe_periodic_orbit

    o = fe_periodic_orbit(tbeam_case, 31.0, 1e-6, _linear_start(tbeam_case, 31.0, 1e-6), overrides=COARSE)
    b = FePeriodicOrbit.from_dict(o.to_dict())
    assert b.amplitude == o.amplitude and np.array_equal(b.multipliers, o.multipliers) and np.array_equal(b.x, o.x)
    assert b.stable == o.stable and b.slowest == o.slowest


@pytest.mark.parametrize("args, expected", [
    (["--start", "rom"], "--method shooting: the shooting solver runs the corotational model; fem.element is 'ancf'"),
    (["--set", "fem.element=corotational"], "--method shooting: expected --start linear or --start rom"),
])
def test_shoot_without_its_model_or_start_is_one_line(args, expected, capsys):
    from tests.conftest import TBEAM
    from validate.cli import main

    rc = main(["fem-response", str(TBEAM), "--omega", "32.05", "--w0", "0.0008", "--method", "shooting", *args])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and expected in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_shoot_prints_the_orbit_and_its_multipliers(capsys):
    from tests.conftest import TBEAM
    from validate.cli import main

    rc = main(["fem-response", str(TBEAM), "--set", "fem.element=corotational",
               "--set", "fem.elements_per_beam=[4,4,3]", "--start", "linear", "--omega", "31", "--w0", "1e-6", "--method", "shooting"])
    out = capsys.readouterr().out
    assert rc == 0 and "orbit: amplitude" in out and "(stable)" in out and "slowest Floquet multipliers" in out
