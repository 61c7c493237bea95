"""The exudyn FE model of general trees against the GMM: rigid junctions at any angle, point
masses and rotary inertias, ANCF and Beam2D."""
import numpy as np
import pytest

from fem.modal import fem_modal
from gmm.modes import modal_result
from validate.case import load_case
from validate.compare import re_pct
from validate.results import mac

from .conftest import ROOT, TBEAM
from .tree_support import six_beam_case

LFRAME = ROOT / "cases" / "lframe.toml"
YTREE = ROOT / "cases" / "ytree.toml"

#: the GMM's beams are inextensible; a 100x stiffer EA removes the FE's axial compliance
#: (0.06 % on the T's mode 7) so that what remains is the FE discretization
STIFF = {"axial_stiffness_factor": 100.0}


def _gmm_vs_fe(case, n=8, **fem):
    fe = fem_modal(case, n_modes=n, **fem)
    gm = modal_result(case, n)
    names = tuple(b.name for b in case.beams)
    M = mac(fe.shape_vector(names), gm.shape_vector(names))
    return re_pct(fe.omega, gm.omega), np.diag(M), fe


@pytest.mark.parametrize("which", ["lframe", "ytree", "six", "tee_turned"])
def test_gmm_and_fe_agree_on_trees(which, tmp_path):
    """First 8 frequencies within 0.01 %, MAC >= 0.999: shipped cases, a six-beam tree with a
    four-beam junction, and the T with its junction angles changed (beams at -60 and +110 deg)."""
    case = {"lframe": lambda: load_case(LFRAME), "ytree": lambda: load_case(YTREE),
            "six": lambda: load_case(six_beam_case(tmp_path)),
            "tee_turned": lambda: load_case(TBEAM, ["beams.1.direction_deg=-60", "beams.2.direction_deg=110"])}[which]()
    re, diag, _ = _gmm_vs_fe(case, **STIFF)
    assert np.max(np.abs(re)) < 0.01, re
    assert diag.min() >= 0.999


def test_fe_refinement_converges_to_the_gmm():
    """The remaining difference is the FE discretization: it shrinks with the mesh (4th order
    for cubic ANCF elements; at least 8x per doubling on the modes above 1e-5 %)."""
    case = load_case(YTREE)
    coarse, _, _ = _gmm_vs_fe(case, elements_per_beam=[8, 6, 7, 4], **STIFF)
    fine, _, _ = _gmm_vs_fe(case, elements_per_beam=[16, 12, 14, 8], **STIFF)
    big = np.abs(coarse) > 1e-3
    assert big.sum() >= 4 and np.all(np.abs(fine[big]) < np.abs(coarse[big]) / 8)


def test_beam2d_with_point_masses_and_rotary_inertia():
    """The geometrically exact beam (rigid-body point masses with inertia) with its shear and
    axial compliance and its rotary inertia all but removed is the same Euler-Bernoulli tree."""
    re, diag, fe = _gmm_vs_fe(load_case(YTREE), element="beam2d", axial_stiffness_factor=100.0,
                              shear_stiffness_factor=100.0, rotary_inertia_factor=1e-6)
    assert fe.info["element"] == "beam2d"
    assert np.max(np.abs(re)) < 0.01 and diag.min() >= 0.999


def test_point_mass_and_rotary_inertia_matter():
    """Without the 0.02 kg tip mass the L-frame's first frequency rises by far more than the FE
    error, and the FE follows the GMM there too (the masses are really in both models)."""
    case = load_case(LFRAME)
    bare = load_case(LFRAME, ["masses.0.mass=0"])
    with_mass, _, fe_m = _gmm_vs_fe(case, n=3, **STIFF)
    without, _, fe_b = _gmm_vs_fe(bare, n=3, **STIFF)
    assert fe_b.omega[0] / fe_m.omega[0] > 1.1
    assert np.max(np.abs(with_mass)) < 1e-3 and np.max(np.abs(without)) < 1e-3
    heavy = load_case(YTREE, ["masses.0.rotary_inertia=5e-5"])
    re, diag, fe_j = _gmm_vs_fe(heavy, n=6, **STIFF)
    light = fem_modal(load_case(YTREE), n_modes=6, **STIFF)
    assert np.max(np.abs(fe_j.omega / light.omega - 1)) > 0.01
    assert np.max(np.abs(re)) < 0.01 and diag.min() >= 0.999


def test_prescribed_and_inertial_base_motion_agree_with_a_tip_mass(monkeypatch):
    """A translating base by a moving clamp or by inertial loads on a held structure: the same
    motion relative to the base, to the time step's error, only if the point mass gets its
    share -m ws'' of the inertial load (without it the runs differ by far more)."""
    import fem.build as build
    from fem.transient import fem_response

    case = load_case(LFRAME)
    coarse = {"elements_per_beam": [8, 8], "time_step": 5e-4}

    def tips(**kw):
        return {bm: fem_response(case, 29.0, 2e-4, t_max=0.4, base_motion=bm, **coarse, **kw).channels["tip"]
                for bm in ("prescribed", "inertial")}

    runs = tips()
    scale = np.abs(runs["prescribed"]).max()
    diff = np.abs(runs["prescribed"] - runs["inertial"]).max()
    original = build._add_point_masses

    def without_load(model, ii):
        original(model, ii)
        model.point_masses.clear()          # the mass stays in the model, its inertial load goes

    monkeypatch.setattr(build, "_add_point_masses", without_load)
    broken = tips()
    broken_diff = np.abs(broken["prescribed"] - broken["inertial"]).max()
    assert diff < 0.01 * scale and broken_diff > 10 * diff


def test_exudyn_starts_on_a_large_rom_orbit_of_the_l_frame():
    """From the LAGRANGE orbit at 90 mm (Omega = 28.5137 rad/s, w0 = 3 mm), exudyn's initial
    accelerations carry the stiff slope modes at ~1e8 1/s^2 at the junction and Newton fails in the
    first steps; the run then starts with zero accelerations, says so, and follows the corotational
    FE from the same orbit: over the first 0.5 s (3 periods) the tip histories differ by < 0.5 % of
    the amplitude (measured 0.39 %: the two formulations at their meshes, and the start's velocity
    kick of ~1e-3)."""
    from fem.transient import fem_response
    from validate.runs import rom_start

    case = load_case(LFRAME)
    init, _ = rom_start(case, "LAGRANGE", 28.5137, 0.003)
    runs = {el: fem_response(case, 28.5137, 0.003, initial_state=init, t_max=init.t0 + 0.5, element=el)
            for el in ("ancf", "corotational")}
    assert runs["ancf"].info["initial_accelerations"] == "zero"
    a, c = runs["ancf"], runs["corotational"]
    y = np.interp(c.t, a.t, a.channels["tip"])
    amp = np.max(np.abs(c.channels["tip"]))
    assert amp > 0.09
    assert np.max(np.abs(y - c.channels["tip"])) < 5e-3 * amp
