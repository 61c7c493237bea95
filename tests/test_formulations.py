"""The FE formulations side by side (validate.formulations): matched meshes, the corotational
model against ANCF on the trees with point masses, and the section's runs, table and metrics on
the T-beam, where a formulation whose bending stiffness is perturbed by 1 % shows up in them."""
import math

import numpy as np
import pytest

from validate.cache import Cache
from validate.case import METRICS, load_case
from validate.compare import Metric, compare
from validate.pipeline import CaseResults, Runner, SteadyPoint
from validate.plan import steady_points
from validate.profiles import get_profile

from .conftest import ROOT, TBEAM

LFRAME, YTREE = ROOT / "cases" / "lframe.toml", ROOT / "cases" / "ytree.toml"


def test_overrides_run_each_formulation_at_the_mesh_matched_to_the_case():
    """The case's own element needs no override; the cubic corotational element takes the case's
    counts, the linear Beam2D 20 times as many; a case that refines its own mesh (the L-frame's
    24 ANCF elements per 0.3 m) refines them alike."""
    from validate.formulations import formulation_overrides

    lf = load_case(LFRAME)
    assert formulation_overrides(lf, "ancf") == {}
    assert formulation_overrides(lf, "corotational") == {"element": "corotational", "elements_per_beam": [24, 24]}
    assert formulation_overrides(lf, "beam2d") == {"element": "beam2d", "elements_per_beam": [480, 480]}
    tb = load_case(TBEAM)
    assert formulation_overrides(tb, "beam2d", {"elements_per_beam": [8, 8, 6]})["elements_per_beam"] == [160, 160, 120]


@pytest.mark.parametrize("path", [LFRAME, YTREE], ids=["lframe", "ytree"])
def test_corotational_frequencies_match_ancf_with_point_masses(path):
    """Two independent cubic Euler-Bernoulli formulations on the same mesh, with the trees' point
    masses (the Y-tree's with rotary inertia): every one of 8 frequencies within 1e-6 relative
    (measured <= 5e-8; the mesh's own discretization error of mode 8 is ~3e-5). The corotational
    model once left the masses out: L-frame mode 1 was 31 % high."""
    from fem.modal import fem_modal

    case = load_case(path)
    a = fem_modal(case, n_modes=8, points=3).omega
    b = fem_modal(case, n_modes=8, points=3, element="corotational").omega
    assert np.max(np.abs(b / a - 1)) < 1e-6


def test_corotational_point_rotary_inertia_enters():
    """The Y-tree's disk (J = 5e-7 kg m^2 at the upper junction): with it the corotational
    frequencies move the same way as ANCF's do, mode by mode, to 1e-6 relative."""
    from fem.modal import fem_modal

    case = load_case(YTREE)
    bare = load_case(YTREE, ["masses=[{at = 'upper.end', mass = 0.01}, {at = 'twig.end', mass = 0.005}]"])
    shift = {e: fem_modal(case, points=3, element=e).omega / fem_modal(bare, points=3, element=e).omega - 1
             for e in ("ancf", "corotational")}
    assert np.max(np.abs(shift["ancf"])) > 1e-4            # the disk matters
    assert np.max(np.abs(shift["corotational"] - shift["ancf"])) < 1e-6


def _section(case, prof, cache):
    """The formulation runs of a report at the case's first steady point, without the ROM
    sweeps: the own element's modal analysis and the start orbit as the pipeline makes them, then
    validate.formulations.tasks wave by wave (solver errors propagate)."""
    from validate import formulations

    runner = Runner(case, prof, cache if isinstance(cache, Cache) else Cache(cache))
    res = CaseResults(case=case, profile=prof)
    res.fe_modal = runner.runs.resolve(runner.fe_modal_job())
    om, w0, label = steady_points(case)[0]
    pt = SteadyPoint(om, w0, label)
    pt.rom[prof.fe_start] = runner.rom_response(prof.fe_start, om, w0)
    res.steady.append(pt)
    for task in sorted(formulations.tasks(runner, res, lambda section, fn, on_fail=None: fn), key=lambda t: t.wave):
        task.run()
    return res


#: the section's test profile: the corotational element against the case's ANCF, a one-period
#: window, 12-period steady runs (the settling window is 10), no refinement
TEST_PROFILE = ["fe_formulations=['corotational']", "fe_formulation_window=1", "fe_periods=12", "fe_refine=false"]


@pytest.fixture(scope="module")
def section_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def section(section_cache):
    case = load_case(TBEAM)
    prof = get_profile("fast", TEST_PROFILE)
    res = _section(case, prof, section_cache)
    return case, prof, res


def test_window_only_formulation_says_what_it_lacks(section, section_cache):
    """A formulation run over the window only (what the fast profile does with Beam2D) has its
    frequencies and window measures, no steady amplitude, and says why; its window note gives
    the own element's window-to-steady offset, the settling uncertainty of that measure. Every
    run is read from the section's cache: the window runs are the same runs."""
    from validate import formulations as F

    case, prof, base = section
    only = get_profile("fast", TEST_PROFILE + ["fe_formulation_window_only=['corotational']"])
    cache = Cache(section_cache)
    res = _section(case, only, cache)
    assert cache.stats.computed == 0 and cache.stats.hits > 0
    tab = F.table(res.formulations)
    m = {x.key: x for x in F.metrics(res.formulations, tab, Metric)}
    assert m["fe_formulation_amp_rel_err_pct_max_corotational"].value is None
    assert "window only" in m["fe_formulation_amp_rel_err_pct_max_corotational"].reason
    assert m["fe_formulation_window_amp_rel_err_pct_max_corotational"].value == pytest.approx(
        {x.key: x for x in compare(base).metrics}["fe_formulation_window_amp_rel_err_pct_max_corotational"].value)
    row = tab[(tab.kind == "window amplitude") & (tab.element == "corotational")].iloc[0]
    assert "ANCF's window A lies" in row.note
    assert not res.formulations.points[0].steady.get("corotational")


def test_section_table_and_metrics(section):
    """Frequencies of both formulations, the steady and the window amplitude at the point, every
    metric of the corotational element in the registry with a value; the two independent models
    agree: frequencies within 1e-5 %, amplitudes within 0.01 %."""
    from validate import formulations as F

    case, prof, res = section
    form = res.formulations
    assert form.own == "ancf" and form.elements == ("ancf", "corotational")
    tab = F.table(form)
    assert set(tab.kind) == {"frequency", "steady amplitude", "window amplitude"}
    assert len(tab[tab.kind == "frequency"]) == 2 * case.gmm.modes
    cmp = compare(res)
    assert "formulations" in cmp.tables
    got = {m.key: m for m in cmp.metrics if m.key.startswith("fe_formulation")}
    assert set(got) == {f"{p}_corotational" for p in F.FORMULATION_PREFIXES}
    assert all(k in METRICS and METRICS[k].group == "FE formulations" for k in got)
    assert got["fe_formulation_freq_rel_err_pct_max_corotational"].value < 1e-5
    for k in ("amp", "window_amp", "window_diff"):
        assert 0 <= got[f"fe_formulation_{k}_rel_err_pct_max_corotational" if k != "window_diff"
                       else "fe_formulation_window_diff_pct_max_corotational"].value < 0.01
    f = F.finding(tab)
    assert f["agree"] and "agree" in f["sentence"]
    # the window runs span the profile's window from the same start
    fp = form.points[0]
    T = 2 * math.pi / fp.omega
    for r in fp.window.values():
        assert r.t[-1] - r.t[0] == pytest.approx(T, rel=1e-9)
        assert r.t[0] == fp.window["ancf"].t[0]


def test_perturbed_formulation_shows_up_in_the_metrics(section, tmp_path, monkeypatch):
    """The corotational element with EI x 1.01 (its own mesh builder patched): its frequencies
    move by sqrt(1.01) - 1 = 0.499 % (bending modes, EA unchanged: at most that), which the
    frequency metric shows, and its amplitudes at the point move beyond the unperturbed
    agreement; the finding reports the disagreement beyond the uncertainties."""
    from fem.corotational import mesh as cmesh
    from validate import formulations as F

    case, prof, base = section
    add = cmesh.MeshBuilder.add_beam

    def stiffer(self, *a, EI, **kw):
        return add(self, *a, EI=1.01 * EI, **kw)
    monkeypatch.setattr(cmesh.MeshBuilder, "add_beam", stiffer)
    res = _section(case, prof, tmp_path / "cache")
    cmp = compare(res)
    m = {x.key: x.value for x in cmp.metrics}
    assert m["fe_formulation_freq_rel_err_pct_max_corotational"] == pytest.approx((math.sqrt(1.01) - 1) * 100, abs=0.005)
    assert m["fe_formulation_amp_rel_err_pct_max_corotational"] > 0.1
    assert m["fe_formulation_window_diff_pct_max_corotational"] > 0.1
    f = F.finding(cmp.tables["formulations"])
    assert not f["agree"] and not f["explained"] and "disagree" in f["sentence"]


def test_profile_rejects_an_unknown_formulation():
    from validate.cli import UserError

    with pytest.raises(UserError, match="fe_formulations must be a list of ancf, beam2d, corotational"):
        get_profile("fast", ["fe_formulations=['shell']"])
