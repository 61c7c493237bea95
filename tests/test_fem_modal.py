"""FE modal analysis : FE vs GMM frequencies and shapes, mesh convergence, ANCF vs
geometrically exact beam, the frequency budget, and ``gmmval fem-modal``.

Tolerances and why:

- FE vs GMM at the default mesh, physical EA: 0.1 %. The GMM beams are inextensible
  (7); axial compliance alone lowers modes 6-8 by 0.02-0.065 %, the ANCF mesh error is < 5e-5.
- EA x 100 (inextensible limit): 0.01 %; what is left is 1 % of the axial effect
  and the mesh error.
- Orders of convergence: cubic Hermite ANCF 4, linear Simo-Reissner 2 (the element's
  interpolation orders). Measured on meshes coarse enough that the changes stand well above
  the ~1e-7 round-off floor of the assembled matrices.
"""
import json

import numpy as np
import pytest

from validate.cli import main
from validate.results import mac

from .conftest import TBEAM

NAMES = ("beam1", "beam2", "beam3")


@pytest.fixture(scope="module")
def gmm_modal(tbeam_case):
    from gmm.modes import modal_result

    return modal_result(tbeam_case, 8)


@pytest.fixture(scope="module")
def fe_default(tbeam_case):
    from fem.modal import fem_modal

    return fem_modal(tbeam_case, n_modes=8)


def _re(fe, gm):
    return (fe.omega - gm.omega) / gm.omega


def test_default_mesh_is_ancf_and_reported(fe_default):
    info = fe_default.info
    assert info["element"] == "ancf"
    assert info["elements_per_beam"] == {"beam1": 16, "beam2": 16, "beam3": 11}
    assert info["axial_stiffness_factor"] == 1.0
    assert fe_default.provenance.model == "fem-ancf"


def test_fe_vs_gmm_physical_axial_stiffness(fe_default, gmm_modal):
    re = _re(fe_default, gmm_modal)
    assert np.max(np.abs(re)) <= 1e-3
    # the extensible FE beams are softer than the inextensible GMM beams (compliance lowers
    # omega); the mesh error of the conforming ANCF elements is positive but far smaller
    assert np.all(re[1:] < 0)
    M = mac(fe_default.shape_vector(NAMES), gmm_modal.shape_vector(NAMES))
    assert np.min(np.diag(M)) >= 0.999
    # distinct modes stay distinct: no off-diagonal MAC near 1
    off = M - np.diag(np.diag(M))
    assert np.max(off) < 0.5


def test_fe_vs_gmm_inextensible_limit(tbeam_case, gmm_modal, fe_default):
    from fem.modal import fem_modal

    fe = fem_modal(tbeam_case, n_modes=8, axial_stiffness_factor=100.0)
    re = _re(fe, gmm_modal)
    assert np.max(np.abs(re)) <= 1e-4
    # stiffening EA only raises the frequencies, and takes out most of the difference
    assert np.all(fe.omega >= fe_default.omega)
    assert np.max(np.abs(re)) < 0.2 * np.max(np.abs(_re(fe_default, gmm_modal)))
    M = mac(fe.shape_vector(NAMES), gmm_modal.shape_vector(NAMES))
    assert np.min(np.diag(M)) >= 0.999


def test_fe_mode_shapes_mass_orthonormal(tbeam_case):
    from fem.build import build_model
    from fem.modal import linear_matrices, solve_modes

    model = build_model(tbeam_case, tbeam_case.fem.replace(nbeams=3, elements_per_beam=[6, 6, 4]))
    omega, Phi = solve_modes(model, 6)
    M, K = linear_matrices(model)
    assert np.allclose(Phi.T @ M @ Phi, np.eye(6), atol=1e-8)
    assert np.allclose(Phi.T @ K @ Phi, np.diag(omega**2), rtol=1e-6, atol=1e-6 * omega[-1] ** 2)


def _orders(case, element, counts, **kw):
    from fem.modal import fem_modal

    om = np.array([fem_modal(case, n_modes=8, points=3, element=element,
                             elements_per_beam=[n, n, 2 * n // 3], **kw).omega for n in counts])
    d = np.diff(om, axis=0)
    return np.log2(np.abs(d[:-1] / d[1:])), d / om[1:]


def test_ancf_converges_at_fourth_order(tbeam_case):
    # 3 -> 6 -> 12 -> 24 elements per 0.3 m; modes 3-8 change by > 1e-6 (above round-off)
    orders, change = _orders(tbeam_case, "ancf", [3, 6, 12, 24])
    assert np.all(np.abs(change[-1, 2:]) > 1e-6)
    assert np.all((orders[-1, 2:] > 3.5) & (orders[-1, 2:] < 4.5)), orders
    # conforming elements: frequencies fall monotonically under refinement
    assert np.all(change[:, 1:] < 0)


def test_beam2d_converges_at_second_order(tbeam_case):
    orders, change = _orders(tbeam_case, "beam2d", [15, 30, 60])
    assert np.all((orders[-1] > 1.8) & (orders[-1] < 2.2)), orders


def test_mesh_convergence_table(tbeam_case):
    from fem.modal import mesh_convergence

    table = mesh_convergence(tbeam_case, start=[4, 4, 3], tol=1e-4)
    assert list(table["elements"][:2]) == ["4/4/3", "8/8/6"]
    assert bool(table["converged"].iloc[-1]) and not table["converged"].iloc[:-1].any()
    assert table["max_change"].iloc[-1] < 1e-4
    changes = table["max_change"].to_numpy()[1:]
    assert np.all(np.diff(changes) < 0)                       # each doubling changes less
    order = table["richardson_order"].dropna().to_numpy()
    assert len(order) >= 1 and np.all((order > 3.6) & (order < 4.4)), order


def test_ancf_and_beam2d_agree(tbeam_case, fe_default):
    from fem.modal import fem_modal

    names = NAMES
    b2 = fem_modal(tbeam_case, n_modes=8, element="beam2d")
    d = b2.omega / fe_default.omega - 1
    # physical Simo-Reissner beam: shear flexibility and rotary inertia (absent in the
    # Euler-Bernoulli cable) lower every frequency, by up to ~0.06 % on modes 7-8 at this
    # slenderness; its remaining mesh error at 320 elements per 0.3 m is < 0.01 %
    assert np.all(d < 0) and np.max(np.abs(d)) <= 1e-3
    M = mac(b2.shape_vector(names), fe_default.shape_vector(names))
    assert np.min(np.diag(M)) >= 0.9999
    # Euler-Bernoulli limit of the same element (kappa G A x 100, rho I x 0.01): the two
    # independent elements agree to the beam2d mesh error (+O(h^2), ~2e-5) plus 1 % of the
    # shear and rotary effects
    eb = fem_modal(tbeam_case, n_modes=8, element="beam2d", shear_stiffness_factor=100.0,
                   rotary_inertia_factor=0.01)
    d_eb = eb.omega / fe_default.omega - 1
    assert np.max(np.abs(d_eb)) <= 5e-5, d_eb


def test_frequency_budget_accounts_for_the_difference(tbeam_case, gmm_modal, fe_default):
    from fem.modal import frequency_budget

    b = frequency_budget(tbeam_case, n_modes=8)
    assert np.allclose(b["omega_mesh"], fe_default.omega, rtol=1e-12)
    g = gmm_modal.omega
    # with the discretization and the axial compliance taken out the FE model IS the GMM's
    # inextensible Euler-Bernoulli model: what is left is round-off of the eigen solution
    assert np.max(np.abs(b["omega_limit"] / g - 1)) < 2e-7
    # signs from the physics: conforming elements are too stiff, axial compliance softens
    assert np.all(b["mesh"] > 0) and np.all(b["axial"] < 0)
    # the axial part dominates the FE - GMM difference at the default mesh
    diff = fe_default.omega - g
    assert np.all(np.abs(b["axial"].to_numpy()[1:]) > 0.8 * np.abs(diff[1:]))


def test_cli_fem_modal_json(capsys):
    assert main(["fem-modal", str(TBEAM), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mesh"]["element"] == "ancf" and out["mesh"]["coordinates"] > 0
    assert [m["n"] for m in out["modes"]] == list(range(1, 9))
    for m in out["modes"]:
        assert m["re_pct"] == pytest.approx(100 * (m["omega_fem"] - m["omega_gmm"]) / m["omega_gmm"])
        assert m["mac"] >= 0.999
    assert out["max_abs_re_pct"] <= 0.1 and out["min_mac"] >= 0.999


def test_cli_fem_modal_set_and_table(capsys):
    assert main(["fem-modal", str(TBEAM), "--modes", "3", "--set", "fem.axial_stiffness_factor=100",
                 "--set", "fem.elements_per_beam=8"]) == 0
    out = capsys.readouterr().out
    assert "beam1 8, beam2 8, beam3 8" in out and "axial_stiffness_factor = 100" in out
    assert "Re %" in out and "MAC" in out


def test_cli_fem_modal_damping(capsys):
    """--damping: FE modal damping vs (13). Consistent: equal to 1e-3 of the largest entry (the
    rest is the FE shapes' axial compliance); lumped (trapezoid rule): mu_11 too high by O(h^2)."""
    assert main(["fem-modal", str(TBEAM), "--json", "--damping", "--modes", "4"]) == 0
    cons = json.loads(capsys.readouterr().out)["damping"]
    assert cons["damping_matrix"] == "consistent" and cons["max_rel_diff"] < 1e-3
    assert abs(cons["modes"][0]["rel_diff"]) < 1e-5
    assert main(["fem-modal", str(TBEAM), "--json", "--damping", "--modes", "4",
                 "--set", "fem.damping_matrix=lumped"]) == 0
    lump = json.loads(capsys.readouterr().out)["damping"]
    assert 1e-3 < lump["modes"][0]["rel_diff"] < 1e-2


@pytest.mark.parametrize("argv, needle", [
    (["--set", "fem.element=shell"], "fem.element"),
    (["--set", "fem.elements_per_beam=0"], "fem.elements_per_beam"),
    (["--set", "fem.axial_stiffness_factor=-1"], "fem.axial_stiffness_factor"),
    (["--modes", "0"], "--modes"),
    (["--set", "fem.damping_matrix=rayleigh"], "fem.damping_matrix"),
])
def test_cli_fem_modal_bad_input(capsys, argv, needle):
    assert main(["fem-modal", str(TBEAM), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
def test_full_mesh_convergence_of_the_case(tbeam_case):
    from fem.modal import mesh_convergence

    table = mesh_convergence(tbeam_case)
    assert bool(table["converged"].iloc[-1])
    order = table["richardson_order"].dropna().to_numpy()
    assert np.all((order > 3.8) & (order < 4.2)), order


@pytest.mark.slow
def test_beam2d_mesh_convergence(tbeam_case):
    orders, change = _orders(tbeam_case, "beam2d", [30, 60, 120, 240])
    assert np.all((orders > 1.9) & (orders < 2.1)), orders


@pytest.mark.slow
def test_converged_timoshenko_fe_reproduces_paper_table1_differences(tbeam_case, gmm_modal):
    """Table 1 of chen2022: ANSYS vs GMM differ by up to 0.12 % (modes 4-8). The converged
    geometrically exact (Simo-Reissner) beam vs this project's GMM -- extensible, shear
    deformable, with rotary inertia, like an ANSYS beam element -- shows the same differences:
    per mode within the paper's rounding (0.01 rad/s on each of two numbers) plus 0.01 % for
    what the paper does not state of its FE model (element, shear coefficient, mesh)."""
    from fem.modal import converged_frequencies

    _, _, omega = converged_frequencies(tbeam_case, element="beam2d", elements_per_beam=[120, 120, 80])
    ref = tbeam_case.reference
    pg, pf = np.array(ref.frequencies_gmm), np.array(ref.frequencies_fem)
    ours = 100 * (omega / gmm_modal.omega - 1)
    paper = 100 * (pf / pg - 1)
    tol = 100 * 0.01 / pg + 0.01
    assert np.all(np.abs(ours - paper) <= tol), (ours, paper)
    # and the physics moves every frequency down, most on mode 7 (as in the paper)
    assert np.all(ours < 0) and int(np.argmin(ours)) == int(np.argmin(paper)) == 6


def test_fem_modal_writes_nothing_into_the_working_directory(tmp_path, monkeypatch, capsys):
    """exudyn's solvers open solution/ files in the working directory unless told not to."""
    from validate.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["fem-modal", str(TBEAM), "--modes", "2"]) == 0
    assert list(tmp_path.iterdir()) == []
