"""The findings of a report (validate.findings): per model the worst disagreement with FE over
every FE point, unsettled FE points named but not counted, FE settling over every FE run; and a
deliberately broken ROM (the junction shift removed) turning the findings red where it breaks."""
import numpy as np
import pandas as pd
import pytest

from validate.compare import Metric
from validate.findings import (AGREEMENT_PCT, agreement_metrics, fe_health_metrics, fe_uncertainty,
                               findings, headline)


def _rows(point, omega, errors, fe_ended="converged", remaining=5e-4):
    rows = [{"point": point, "omega": omega, "w0": 8e-4, "model": m, "amp_rel_err_pct": e}
            for m, e in errors.items()]
    rows.append({"point": point, "omega": omega, "w0": 8e-4, "model": "FE", "ended": fe_ended,
                 "remaining": remaining})
    return rows


def _tables():
    steady = pd.DataFrame(_rows("Fig. 6", 32.34, {"LINEAR": 0.9, "LAGRANGE": 0.01, "CNDM": 0.8, "INDM": -1.1}))
    frc = pd.DataFrame(_rows("FRC 32.15", 32.15, {"LINEAR": 6.0, "LAGRANGE": 0.07, "CNDM": 30.9, "INDM": -15.4},
                             fe_ended="max_time", remaining=np.inf)
                       + _rows("FRC 32.66", 32.66, {"LINEAR": 0.1, "LAGRANGE": 0.04, "CNDM": 0.13, "INDM": -2.5}))
    fe_runs = pd.DataFrame([
        {"point": "Fig. 6", "run": "main", "ended": "converged", "remaining": 6.5e-4, "h1_limit_diff_pct": 0.0},
        {"point": "Fig. 6", "run": "second start", "ended": "max_time", "remaining": 1.02e-2,
         "h1_limit_diff_pct": 9e-4},
        {"point": "Fig. 6", "run": "refined", "ended": "converged", "remaining": 2e-4, "h1_limit_diff_pct": 0.0485}])
    return {"steady_state": pd.concat([steady, frc], ignore_index=True), "fe_runs": fe_runs}


def test_worst_point_over_every_settled_fe_point():
    f = {x.model: x for x in findings(_tables())}
    assert f["LAGRANGE"].status == "agrees" and f["LAGRANGE"].worst.omega == 32.66   # 0.04 % > 0.01 %
    # INDM: -2.5 % at the FRC point 32.66 is worse than -1.1 % at the Fig. 6 point
    assert f["INDM"].status == "disagrees" and f["INDM"].worst.omega == 32.66
    assert f["INDM"].worst.error_pct == pytest.approx(-2.5)
    assert "32.66" in f["INDM"].sentence


def test_unsettled_fe_point_is_named_but_not_counted():
    f = {x.model: x for x in findings(_tables())}
    cndm = f["CNDM"]
    assert cndm.worst.error_pct == pytest.approx(0.8)           # 30.9 % at 32.15 is not counted
    assert cndm.worst_unsettled.omega == 32.15 and cndm.status == "agrees"
    assert "did not settle" in cndm.sentence and "+30.9 %" in cndm.sentence
    assert len(cndm.settled) == 2 and len(cndm.unsettled) == 1


def test_headline_names_the_worst_model_and_point():
    h = headline(findings(_tables()))
    assert h.startswith("LAGRANGE") or "LAGRANGE" in h.split(";")[0]
    assert "INDM is off by up to 2.5 %" in h and "32.66" in h


def test_agreement_metrics_are_registry_metrics():
    ms = {m.key: m for m in agreement_metrics(_tables(), Metric)}
    assert ms["fe_points_amp_rel_err_pct_max_INDM"].value == pytest.approx(2.5)
    assert ms["fe_points_amp_rel_err_pct_max_CNDM"].value == pytest.approx(0.8)
    assert all(m.spec.unit == "%" for m in ms.values())        # registered, with a unit


def test_fe_health_covers_every_fe_run():
    """The second-start run that ended at its time limit (1.02 % remaining) counts, although the
    main run settled (0.065 %)."""
    ms = {m.key: m for m in fe_health_metrics(_tables(), Metric)}
    assert ms["fe_unsettled_runs_max"].value == 1
    assert ms["fe_settling_remaining_all_pct_max"].value == pytest.approx(1.02)
    assert "second start" in ms["fe_unsettled_runs_max"].reason


def test_fe_uncertainty_line_per_point():
    u = fe_uncertainty(_tables())
    assert u["Fig. 6"]["settled"] and "refinement change +0.049 %" in u["Fig. 6"]["text"]
    assert "max_time" in u["Fig. 6"]["text"]                       # the second start did not settle
    assert not u["FRC 32.15"]["settled"] and "NOT settled" in u["FRC 32.15"]["text"]
    assert AGREEMENT_PCT > 10 * 0.0485                              # the band is above the FE's own spread


# --------------------------------------------------------------------------- a broken ROM


def _no_junction_shift(orig):
    """``gmm.lagrange.tbeam_fields`` without the junction shift (22): the horizontal velocity of
    beams 2 and 3 loses its -S1(l1) q term (the rigid shift u1(l1) of the junction)."""
    from gmm.lagrange import VelocityField

    def fields(modes, points=24, panels=4):
        f, rules = orig(modes, points, panels)
        for i in (3, 5):
            f[i] = VelocityField(f[i].weight, f[i].P, np.zeros_like(f[i].R), horizontal=True)
        return f, rules
    return fields


@pytest.mark.slow
def test_broken_rom_turns_findings_red_where_it_breaks(tmp_path_factory, monkeypatch):
    """The fast report's runs (shared session cache), then LAGRANGE rebuilt without the junction
    shift and re-run at every FE point: the findings turn red for LAGRANGE, at the settled FE point
    where the broken orbit moved most from the intact one (measured independently of the findings),
    while the intact report's LAGRANGE agrees. The regression badge is evaluated on the same
    comparison and reported beside it (it covers only the limited point)."""
    import gmm.lagrange
    import gmm.models
    from gmm.dynamics import rom_response
    from validate.cache import Cache
    from validate.case import load_case
    from validate.check import evaluate
    from validate.compare import compare
    from validate.pipeline import collect
    from validate.profiles import get_profile
    from validate.report import write_report

    from .report_support import CHEAP, TBEAM, shared_cache

    case = load_case(TBEAM)
    prof = get_profile("fast", CHEAP)
    cache = Cache(shared_cache(tmp_path_factory))
    res = collect(case, prof, cache, progress=False)
    intact = {f.model: f for f in findings(compare(res).tables)}
    assert intact["LAGRANGE"].status == "agrees"

    points = [p for p in res.steady if p.fe is not None and "LAGRANGE" in p.rom]
    before = {p.omega: p.rom["LAGRANGE"].amplitude for p in points}
    monkeypatch.setattr(gmm.lagrange, "tbeam_fields", _no_junction_shift(gmm.lagrange.tbeam_fields))
    monkeypatch.setattr(gmm.models, "_CACHE", {})
    broken = gmm.models.build_rom(case, "LAGRANGE")
    for p in points:
        p.rom["LAGRANGE"] = rom_response(broken, p.omega, p.w0)
    moved = {p.omega: abs(p.rom["LAGRANGE"].amplitude - before[p.omega]) / p.fe.amplitude * 100 for p in points
             if p.fe.ended == "converged"}
    where = max(moved, key=moved.get)
    assert moved[where] > AGREEMENT_PCT            # the break is visible at a settled FE point

    cmp = compare(res)
    bad = {f.model: f for f in findings(cmp.tables)}["LAGRANGE"]
    assert bad.status == "disagrees" and bad.worst.omega == pytest.approx(where)
    verdicts = {v.key: v for v in evaluate(cmp.metrics, case.thresholds.values)}
    badge_green = not any(v.failed for v in verdicts.values())
    print(f"broken LAGRANGE: worst {bad.worst.error_pct:+.3f} % at {bad.worst.where}; moved "
          + ", ".join(f"{o:g}: {v:.3f} %" for o, v in sorted(moved.items()))
          + f"; regression badge {'green' if badge_green else 'red'}")
    print(bad.sentence)
    path, summ = write_report(case, prof, tmp_path_factory.mktemp("broken"), cache, progress=False, results=res)
    html = (path / "index.html").read_text()
    top = html[html.index('id="findings"'):html.index("Regression limits")]
    assert 'class="findings red"' in html and '<tr class="disagrees"><td class="l"><b>LAGRANGE' in top
    assert f"Ω = {where:g} rad/s" in top
    assert next(f for f in summ["findings"] if f["model"] == "LAGRANGE")["status"] == "disagrees"


def test_whole_period_harmonics_remove_the_window_leak():
    """A first harmonic of 13.7 mm and a 4 Omega of 3e-5 mm (the T-beam's sizes at Omega = 32.34),
    sampled like the FE output (step 0.25 ms, which does not divide T = 0.1943 s): projected on the
    raw samples the window is a fraction of a step short of whole periods and the first harmonic
    leaks into 4 Omega at ~50x the true content (the FE's "4 Omega" of ~2e-3 mm); over exactly whole
    periods the 4 Omega comes out within 1 % (cubic-spline resampling error)."""
    from validate.compare import whole_period_harmonics
    from validate.signals import harmonics

    omega, a1, a4 = 32.34, 13.7e-3, 3e-8                  # m
    t = np.arange(0.0, 3.886, 2.5e-4)
    y = a1 * np.cos(omega * t + 0.3) + a4 * np.cos(4 * omega * t + 1.1)
    raw = harmonics(t, y, omega, 10, (1, 4))
    exact = whole_period_harmonics(t, y, omega, 10, (1, 4))
    assert raw[4] > 10 * a4                                 # the leak swamps the content
    assert exact[4] == pytest.approx(a4, rel=0.01)
    assert exact[1] == pytest.approx(a1, rel=1e-6)
    print(f"4 Omega of {a4 * 1e3:.1e} mm: raw samples {raw[4] * 1e3:.2e} mm, whole periods {exact[4] * 1e3:.3e} mm")
