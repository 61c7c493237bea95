"""Base motion in any in-plane direction (``[excitation] along`` = a beam, an angle or a vector):
the case reads it, the GMM's forcing and the corotational FE's inertial load follow it, the
linear limit superposes the two axis responses, and the Lagrangian ROM meets the FE at a
nonlinear point whatever the direction."""
import math

import pytest

from fem.corotational.frc import case_model, orbit
from fem.corotational.hb import tip_coefficients
from gmm.dynamics import rom_response
from gmm.linear import frequency_response
from gmm.models import NotApplicable, build_rom
from gmm.modes import modes_from_case
from validate.case import CaseError, load_case

from .conftest import ROOT, TBEAM

LFRAME = ROOT / "cases" / "lframe.toml"


def _case(path, along):
    return load_case(path, [f"excitation.along={along}"])


@pytest.mark.parametrize("along, deg", [("beam2", -90.0), ("30", 30.0), ("[0, 2]", 90.0), ("[-1, 0]", 180.0),
                                        ("[1, 1]", 45.0), ("-135.5", -135.5)])
def test_along_is_a_beam_an_angle_or_a_vector(along, deg):
    case = _case(TBEAM, along)
    assert case.excitation.direction_deg == pytest.approx(deg, abs=1e-12)
    assert case.excitation.along == ("beam2" if along == "beam2" else None)
    assert math.hypot(*case.excitation.direction) == pytest.approx(1.0)
    if along in ("[0, 2]", "[-1, 0]"):          # an axis given as a vector is that axis, exactly
        assert case.excitation.direction_deg in (90.0, 180.0)


@pytest.mark.parametrize("along", ['"nosuch"', "[0, 0]", "[1, 2, 3]", "true", "nan"])
def test_a_bad_direction_is_one_line_naming_the_key(along):
    with pytest.raises(CaseError) as err:
        _case(TBEAM, along)
    text = str(err.value)
    assert "excitation.along" in text and "expected the name of a beam, an angle" in text and "\n" not in text


def _tip_phasor(model, o) -> complex:
    a = tip_coefficients(model, o.c)
    return complex(a[1], -a[2])            # a1 cos + b1 sin = Re((a1 - i b1) e^{i Omega t})


@pytest.mark.parametrize("path", [TBEAM, LFRAME])
def test_linear_limit_superposes_the_axis_responses(path):
    """At 2 % below the first resonance and w0 = 0.1 um: the FE orbit (corotational, harmonic
    balance) at 30 deg is cos 30 x its orbit along x plus sin 30 x its orbit along y, to 1e-6
    (the FE is geometrically nonlinear: superposition holds in its linear limit only, and there
    the nonlinear part is ~(slope)^2 ~ 1e-12); and at each direction the GMM's linear phasor is
    the FE's within 0.02 % (mesh and axial stiffness: 7e-5 measured)."""
    w0 = 1e-7
    phasors, gmm = {}, {}
    for deg in (0.0, 90.0, 30.0):
        case = _case(path, deg)
        modes = modes_from_case(case, 4)
        omega = 0.98 * modes_from_case(_case(path, 0.0), 4).omega[0]
        model = case_model(case)
        o = orbit(model, omega, w0)
        assert o.converged
        phasors[deg] = _tip_phasor(model, o)
        gmm[deg] = complex(frequency_response(modes, case.damping.c, omega, w0)[0])
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    assert abs(phasors[30.0] - (c * phasors[0.0] + s * phasors[90.0])) < 1e-6 * abs(phasors[30.0])
    assert abs(gmm[30.0] - (c * gmm[0.0] + s * gmm[90.0])) < 1e-12 * abs(gmm[30.0])
    for deg in phasors:
        assert abs(phasors[deg] / gmm[deg] - 1) < 2e-4, (deg, phasors[deg], gmm[deg])


@pytest.mark.parametrize("path, deg", [(TBEAM, 0.0), (TBEAM, 90.0), (LFRAME, 0.0), (LFRAME, 90.0)])
def test_lagrangian_rom_meets_the_fe_at_a_nonlinear_point_in_both_directions(path, deg):
    """2 % below the first resonance, w0 chosen for a 20 mm linear tip amplitude (largest slope
    ~0.07): the cubic Lagrangian ROM (4 modes, shooting) within 0.1 % of the FE orbit (harmonic
    balance; measured <= 0.04 %), while the LINEAR model misses it by more than five times that
    (0.65 to 1.5 %): the FE sees the nonlinearity the ROM predicts along either axis."""
    case = _case(path, deg)
    modes = modes_from_case(case, 4)
    omega = 0.98 * modes.omega[0]
    w0 = 0.02 / abs(frequency_response(modes, case.damping.c, omega, 1.0)[0])
    fe = orbit(case_model(case), omega, w0)
    assert fe.converged and fe.stable
    lag = rom_response(build_rom(case, "LAGRANGE", n_modes=4), omega, w0, settings=case.rom).amplitude
    lin = rom_response(build_rom(case, "LINEAR", n_modes=4), omega, w0, settings=case.rom).amplitude
    err = abs(lag / fe.amplitude - 1)
    assert err < 1e-3 and abs(lin / fe.amplitude - 1) > 5 * err


def test_paper_form_says_it_needs_base_motion_along_the_clamped_beam():
    assert build_rom(_case(TBEAM, 0.0), "CNDM", n_modes=2).n == 2
    for model in ("CNDM", "INDM"):
        with pytest.raises(NotApplicable, match="base motion along the clamped beam"):
            build_rom(_case(TBEAM, 90.0), model, n_modes=2)
