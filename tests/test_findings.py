"""The findings of a report: the slewing ROMs' worst peak-tip error over every FE run
(validate.findings), and a deliberately broken ROM (the junction shift removed) caught by the
T-beam's limits over the FE's response curve while the intact ROM meets them."""
import numpy as np
import pytest

from validate.findings import Finding, RunError, headline


def test_slewing_finding_names_its_worst_run():
    ok = Finding("ROM (b)", (RunError("Ng = 1, ideal drive", 0.4), RunError("Ng = 3, nonideal drive", -1.2)))
    bad = Finding("ROM (a) as printed", (RunError("Ng = 1, ideal drive", 12.0), RunError("Ng = 2, ideal drive", -40.0)))
    assert ok.status == "agrees" and ok.worst.where == "Ng = 3, nonideal drive"
    assert "within 1.2 % in every one of 2 FE runs" in ok.sentence
    assert bad.status == "disagrees" and bad.worst.error_pct == -40.0 and "-40 % at Ng = 2" in bad.sentence
    h = headline([ok, bad])
    assert h.startswith("ROM (b) agrees with FE within 1.2 %") and "ROM (a) as printed is off by up to 40 %" in h
    assert Finding("X").status == "unknown" and headline([Finding("X")]).startswith("No model")
    assert headline([ok]) == "ROM (b) agrees with FE within 1.2 % in every FE run (worst: ROM (b), -1.2 % at Ng = 3, nonideal drive)."


# --------------------------------------------------------------------------- a broken ROM


def _no_junction_shift(orig):
    """``gmm.lagrange.junction_shifts5`` without the junction shift (22): every beam starts where
    it would if its parent did not move its junction (Qu = Qv = 0, at every order)."""
    def shifts(modes, rules, order=5):
        return tuple(None if Q is None else [np.zeros_like(a) for a in Q] for Q in orig(modes, rules, order))
    return shifts


@pytest.mark.slow
def test_broken_rom_fails_its_curve_limits(tmp_path_factory, monkeypatch):
    """The fast report's runs (shared session cache), then LAGRANGE rebuilt without the junction
    shift and its response curve traced again (a fresh cache: the broken model must not be read
    back as the intact one): over the FE's curve the intact LAGRANGE meets the case's curve limits
    and the broken one exceeds them (it bends into a hysteresis zone the FE does not have), and
    the page's findings name it with its larger error."""
    import gmm.lagrange
    import gmm.models
    from validate.cache import Cache
    from validate.case import load_case
    from validate.check import evaluate
    from validate.compare import compare
    from validate.pipeline import Runner, collect
    from validate.profiles import get_profile
    from validate.report import write_report

    from .report_support import CHEAP, TBEAM, shared_cache

    case = load_case(TBEAM)
    prof = get_profile("fast", CHEAP)
    res = collect(case, prof, Cache(shared_cache(tmp_path_factory)), progress=False)
    key = "curve_amp_rel_err_pct_max_LAGRANGE"
    intact = {v.key: v for v in evaluate(compare(res).metrics, case.thresholds.values)}
    assert intact[key].status == "pass", intact[key]
    w0 = max(res.fe_curves)

    monkeypatch.setattr(gmm.lagrange, "junction_shifts5", _no_junction_shift(gmm.lagrange.junction_shifts5))
    monkeypatch.setattr(gmm.models, "_CACHE", {})
    runner = Runner(case, prof, Cache(tmp_path_factory.mktemp("broken-cache")))
    res.rom_curves[("LAGRANGE", w0)] = runner.runs.resolve(runner.rom_curve_job("LAGRANGE", None, w0))
    cmp = compare(res)
    broken = {v.key: v for v in evaluate(cmp.metrics, case.thresholds.values)}
    found = next(c for c in cmp.extra["curves"] if c.model == "LAGRANGE")
    print(f"LAGRANGE over the FE curve at w0 = {w0:g} m: intact {intact[key].value:.3f} %, without the junction "
          f"shift {broken[key].value:.3f} % (limit {broken[key].threshold:g} %)")
    assert broken[key].failed and broken[key].value > 2 * intact[key].value
    assert broken["curve_false_jumps_max_LAGRANGE"].failed and found.false_folds      # it jumps where the FE does not
    path, summ = write_report(case, prof, tmp_path_factory.mktemp("broken"), progress=False, results=res,
                              cache=Cache(shared_cache(tmp_path_factory)))
    box = (path / "index.html").read_text().split('id="findings"')[1].split("</section>")[0]
    assert found.sentence.split(":")[0] in box and f"{100 * abs(found.max_error):.2f} %" in box
    assert not summ["passed"]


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
