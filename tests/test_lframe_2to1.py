"""The L-shaped beam-mass structure tuned to a 2:1 internal resonance (cases/lframe_2to1.toml):
the GMM's omega_2 / omega_1 is 2 to 0.2 %, the FE model agrees, the detuned variant of its
comments is 2.05, and its vertical base motion drives mode 2 (the one excited near omega_2)."""
import pytest

from fem.modal import fem_modal
from gmm.linear import participation
from gmm.modes import modes_from_case
from validate.case import load_case
from validate.cli import main

from .conftest import ROOT

CASE = ROOT / "cases" / "lframe_2to1.toml"


def test_tuned_to_two_to_one_by_the_gmm_and_the_fe():
    case = load_case(CASE)
    w = modes_from_case(case, 3).omega
    assert abs(w[1] / w[0] / 2 - 1) < 2e-3                  # the design target: 0.2 %
    fe = fem_modal(case, n_modes=3).omega
    assert abs(fe[1] / fe[0] / 2 - 1) < 2e-3
    assert fe[:2] / w[:2] == pytest.approx(1.0, abs=1e-4)   # the FE's extensible beams: 4e-6 measured
    assert w[2] > 6 * w[1]                                  # mode 3 far from both: two interacting modes


def test_detuned_variant_and_the_direction_that_drives_mode_2():
    detuned = modes_from_case(load_case(CASE, ["masses.0.mass=0.0242"]), 2).omega
    assert detuned[1] / detuned[0] == pytest.approx(2.05, abs=0.005)
    vertical = participation(modes_from_case(load_case(CASE), 2))
    horizontal = participation(modes_from_case(load_case(CASE, ["excitation.along=0"]), 2))
    assert abs(vertical[1] / vertical[0]) > 2 and abs(horizontal[1] / horizontal[0]) < 0.5


def test_modal_prints_the_ratio_of_the_case_comment(capsys):
    assert main(["modal", str(CASE), "--modes", "2"]) == 0
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines() if ln.strip()[:1].isdigit()]
    w1, w2 = float(rows[0][1]), float(rows[1][1])
    assert (w1, w2) == (pytest.approx(35.6937, abs=1e-4), pytest.approx(71.4158, abs=1e-4))
    assert w2 / w1 == pytest.approx(2.0008, abs=1e-4)


def _first_period_doubling(curve) -> dict:
    pd = [b for b in curve.bifurcations if b["kind"] == "period_doubling"]
    assert pd, curve.bifurcations
    return min(pd, key=lambda b: b["at"])


def test_the_orbit_at_omega_2_loses_stability_by_period_doubling():
    """At Omega = omega_2 the Omega-periodic orbit of the force-response curve (w0 from 1e-11 m
    up) becomes unstable through a multiplier at -1: the onset of the 2:1 saturation, where mode
    1 takes energy at Omega / 2. The Lagrangian ROM puts it at w0 = 9.380e-8 m (tip amplitude
    0.158 mm) with 2, 4 and 8 modes alike: the two interacting modes set it. Detuned to 2.05, the
    orbit stays stable up to w0 = 1 um, ten times that: the instability is the internal
    resonance."""
    from gmm.hb_continuation import response_curve
    from gmm.models import build_rom

    case = load_case(CASE)
    w2 = modes_from_case(case, 2).omega[1]
    at = {n: _first_period_doubling(response_curve(build_rom(case, "LAGRANGE", n_modes=n), "w0", w2,
                                                   (1e-11, 2e-7))) for n in (2, 4, 8)}
    assert at[4]["at"] == pytest.approx(9.380e-8, rel=1e-3)
    assert at[4]["amplitude"] == pytest.approx(1.580e-4, rel=1e-3)
    assert at[2]["at"] == pytest.approx(at[4]["at"], rel=1e-4)
    assert at[8]["at"] == pytest.approx(at[4]["at"], rel=1e-4)
    detuned = load_case(CASE, ["masses.0.mass=0.0242"])
    curve = response_curve(build_rom(detuned, "LAGRANGE", n_modes=4), "w0", modes_from_case(detuned, 2).omega[1],
                           (1e-11, 1e-6))
    assert not curve.bifurcations and curve.stable.all()


def test_multiple_scales_threshold_is_the_harmonic_balances_in_the_limit():
    """The period-doubling threshold of the method of multiple scales (gmm.multiple_scales, with
    the ROM's own tensors and modal damping) against the ROM's harmonic balance. At Omega =
    omega_2 (internal detuning sigma = 0.028 rad/s) they agree to 3.9e-4 (the MMS is first order
    in mu / omega_1 and sigma / omega_1, both ~6e-4). At Omega = 2 omega_1 (sigma = 0) the
    threshold amplitude goes to 0 with the damping, and the difference with it, quadratically:
    measured -2.2e-4, -6.6e-5, -1.7e-5 for c = 0.02, 0.01, 0.005 (the convergence table)."""
    from gmm.hb_continuation import response_curve
    from gmm.models import build_rom
    from gmm.multiple_scales import subharmonic_threshold

    def both(c, at_two_omega_1):
        rom = build_rom(load_case(CASE, [f"damping.c={c}"]), "LAGRANGE", n_modes=4)
        omega = 2 * rom.omega[0] if at_two_omega_1 else rom.omega[1]
        mms = subharmonic_threshold(rom, omega)
        hb = _first_period_doubling(response_curve(rom, "w0", omega, (1e-3 * mms.w0, 3 * mms.w0)))
        return hb["at"] / mms.w0 - 1, mms

    err, mms = both(0.02, False)
    assert abs(err) < 1e-3 and mms.sigma == pytest.approx(0.0283, abs=1e-4)
    table = [abs(both(c, True)[0]) for c in (0.02, 0.01, 0.005)]
    assert table[0] < 5e-4 and table[2] < 5e-5
    assert table[0] / table[1] > 3 and table[1] / table[2] > 3          # second order in the damping
