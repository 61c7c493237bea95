"""`gmmval report`: contents of reports/<case>/, summary.json, and atomic replacement."""
import hashlib
import json
import re
import signal
import time
from pathlib import Path

import pytest

from validate.cache import Cache
from validate.case import load_case
from validate.profiles import get_profile

from .report_support import CHEAP, TBEAM, cheap_args, gmmval, shared_cache


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return shared_cache(tmp_path_factory)


@pytest.fixture(scope="module")
def report(tmp_path_factory, cache):
    """One report of the T-beam (cheap sweeps), written in-process."""
    from validate.report import write_report

    out = tmp_path_factory.mktemp("reports")
    path, summ = write_report(load_case(TBEAM), get_profile("fast", CHEAP), out, Cache(cache), progress=False)
    return path, summ


def snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


def test_report_layout(report):
    path, _ = report
    assert path.name == "tbeam_chen2022"
    for f in ("index.html", "summary.json", "compare.ipynb", "tables/frequencies.csv", "tables/metrics.csv"):
        assert (path / f).is_file(), f
    pngs = list((path / "figures").glob("*.png"))
    assert {"frequency_errors.png", "mode_shapes.png"} <= {p.name for p in pngs}
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size < 150_000, p     # small files for the committed reports


def test_html_references_only_files_beside_it(report):
    path, _ = report
    html = (path / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', html)
    assert any(r.startswith("figures/") for r in refs)
    for r in refs:
        assert not r.startswith(("http:", "https:", "/")), r      # opens without a server or network
        if r.startswith("#"):                                       # a link within the page: its target is there
            assert f'id="{r[1:]}"' in html, r
        else:
            assert (path / r).is_file(), r
    for png in (path / "figures").glob("*.png"):
        assert f'src="figures/{png.name}"' in html, png.name      # every figure is shown


def test_summary_holds_frequencies_against_paper(report):
    from validate.report import RUN_FILE, split_volatile

    _, summ = report
    s = json.loads((report[0] / "summary.json").read_text())
    kept, run = split_volatile(summ)
    assert s == json.loads(json.dumps(kept)) and "created" not in s and "wall_time_s" not in s
    assert json.loads((report[0] / RUN_FILE).read_text()) == json.loads(json.dumps(run))
    freqs = s["frequencies"]
    assert len(freqs) == 8
    case = load_case(TBEAM)
    for i, row in enumerate(freqs):
        assert row["paper_gmm"] == case.reference.frequencies_gmm[i]
        re_pct = abs(row["gmm"] - row["paper_gmm"]) / row["paper_gmm"] * 100
        assert row["re_gmm_paper_gmm_pct"] == pytest.approx(re_pct)
        assert re_pct < 0.15
    ss = s["paper_steady_state"]
    assert ss["disp_amp_max_rel_err_pct"] == 9.01 and ss["vel_amp_max_rel_err_pct"] == 9.43
    assert ss["omega"] == 32.34 and ss["w0"] == 0.0008


def test_summary_metrics_carry_threshold_and_status(report):
    s = report[1]
    case = load_case(TBEAM)
    by_key = {m["key"]: m for m in s["metrics"]}
    for key, limit in case.thresholds.values.items():
        m = by_key[key]
        assert m["threshold"] == limit and m["status"] in ("pass", "fail", "missing")
    for m in s["metrics"]:
        assert m["status"] in ("pass", "fail", "missing", "unchecked")
        if m["value"] is None:
            assert m["reason"], m        # a number that is not there says why
    assert s["passed"] == all(m["status"] in ("pass", "unchecked") for m in s["metrics"])


def test_steady_state_rows_for_every_rom_variant(report):
    """At Omega = 32.34, w0 = 0.0008 every ROM variant has a steady-state row against FE, with
    the paper's Fig. 6 figures beside it; the errors are the paper's measure of the amplitudes
    in the same row (recomputed here), bounded by the phase-aware orbit error, and the metric a
    threshold limits is their magnitude."""
    s = report[1]
    rows = {r["model"]: r for r in s["steady_state"] if r["omega"] == 32.34 and r["w0"] == 0.0008}
    assert {"LAGRANGE", "CNDM", "INDM", "FE"} <= set(rows), s["missing"]
    fe = rows["FE"]
    metrics = {m["key"]: m for m in s["metrics"]}
    for model in ("LAGRANGE", "CNDM", "INDM"):
        r = rows[model]
        assert r["paper_disp_amp_max_rel_err_pct"] == 9.01 and r["paper_vel_amp_max_rel_err_pct"] == 9.43
        assert r["fe_amp"] == fe["amp"] and r["amp"] > 0 and r["vel_amp"] > 0
        assert r["amp_rel_err_pct"] == pytest.approx((r["amp"] - fe["amp"]) / fe["amp"] * 100, rel=1e-9)
        assert r["vel_rel_err_pct"] == pytest.approx((r["vel_amp"] - fe["vel_amp"]) / fe["vel_amp"] * 100, rel=1e-9)
        # |A - A_FE| <= max |u - u_FE| for any two periodic signals (each extremum moves by at most
        # that); 0.02 % allows for the orbit error's 256-point phase grid over one period
        assert abs(r["amp_rel_err_pct"]) <= r["orbit_err_pct"] + 0.02
        assert metrics[f"steady_amp_rel_err_pct_max_{model}"]["value"] == pytest.approx(abs(r["amp_rel_err_pct"]))
    # the FE's steady state is its orbit by harmonic balance, stable, with no settling to judge
    assert fe["ended"] == "converged" and fe["H"] >= 3 and fe["max_multiplier"] < 1
    assert "fe_settling_remaining_pct_max" not in metrics and "remaining" not in fe
    assert "FE: stable orbit by harmonic balance (H = " in (report[0] / "index.html").read_text()


def test_fe_formulations_section(report):
    """The fast report compares the three FE formulations: a row per (quantity, formulation) in
    summary.json and tables/formulations.csv, the section and both figures on the page, the
    finding in the findings box, and the T-beam's limits on the agreement checked; Beam2D has no
    steady run in the fast profile, and says so."""
    path, s = report
    rows = s["formulations"]
    assert {r["element"] for r in rows} == {"ancf", "beam2d", "corotational"}
    assert {r["kind"] for r in rows} == {"frequency", "steady amplitude", "window amplitude"}
    assert (path / "tables" / "formulations.csv").exists()
    html = (path / "index.html").read_text()
    assert 'id="formulations"' in html and "FE formulations:" in html
    for name in ("formulation_frequencies", "formulation_overlay"):
        assert f"figures/{name}.png" in html and (path / "figures" / f"{name}.png").exists()
    assert s["formulation_finding"]["sentence"]
    metrics = {m["key"]: m for m in s["metrics"]}
    for e in ("beam2d", "corotational"):
        for k in ("freq_rel_err", "window_amp_rel_err"):
            assert metrics[f"fe_formulation_{k}_pct_max_{e}"]["status"] == "pass", metrics[f"fe_formulation_{k}_pct_max_{e}"]
    assert metrics["fe_formulation_amp_rel_err_pct_max_corotational"]["status"] == "pass"
    b2 = metrics["fe_formulation_amp_rel_err_pct_max_beam2d"]
    assert b2["value"] is None and b2["status"] == "unchecked" and "window only" in b2["reason"]


def test_time_domain_verifies_the_fe_curve(report):
    """The fast report's time-domain table: at 5 stable points of the FE curve (the peak, the
    first, a steep side) the corotational transient from the LAGRANGE orbit, and at the peak the
    ANCF one. Where |mu|^40 leaves the start's distance negligible they settle on the HB orbit to
    0.2 % (their settling tolerance); next to the peak they cannot settle in 40 periods (|mu| ~0.9947)
    and must approach it: their distance from the HB orbit has the start's sign and is below the
    start's, within 30 % of what |mu|^N predicts (the start's other components decay at their own
    rates). At the peak both formulations agree with each other to 0.1 %."""
    path, s = report
    rows = s["fe_verification"]
    assert len(rows) == 5 and all(len(r["hb_stable"]) >= 1 for r in rows)
    assert abs(rows[0]["omega"] - s["fe_curves"][0]["peak"]["at"]) < 0.01
    for r in rows:
        home = min(r["hb_stable"], key=lambda a: abs(a - r["start_amp"]))
        start = 100 * (r["start_amp"] / home - 1)
        for e in ("corotational", "ancf") if r is rows[0] else ("corotational",):
            d, pred = r[f"{e}_diff_pct"], r[f"{e}_predicted_pct"]
            if abs(pred) < 0.05:
                assert abs(d) < 0.2, (e, r)
            else:
                assert 0 < d / start < 1 and abs(d / pred - 1) < 0.3, (e, r)
    assert "ancf_amp" not in rows[1] or rows[1]["ancf_amp"] is None
    assert abs(rows[0]["corotational_amp"] / rows[0]["ancf_amp"] - 1) < 1e-3
    assert 'id="time-domain"' in (path / "index.html").read_text()


def test_missing_piece_is_said_not_faked(tmp_path, cache, monkeypatch):
    """With the FE solver failing the report says so and carries no FE number."""
    from fem import FemSolveError
    from validate.report import write_report

    from .report_support import failing_runs

    for method in ("fe_modal_job", "fe_job", "fe_orbit_job"):
        failing_runs(monkeypatch, method, FemSolveError("the FE solver gave up (test)"))
    path, s = write_report(load_case(TBEAM), get_profile("fast", CHEAP), tmp_path, Cache(cache), progress=False)
    assert all(r["fe"] is None and r["mac"] is None for r in s["frequencies"])
    # a failed FE run is a row that says so and carries no number
    fe_rows = [r for r in s["steady_state"] if r["model"] == "FE"]
    assert fe_rows and all(r["ended"] == "failed" and r.get("amp") is None for r in fe_rows)
    by_key = {m["key"]: m for m in s["metrics"]}
    assert by_key["freq_re_pct_max"]["value"] is None and "gave up (test)" in by_key["freq_re_pct_max"]["reason"]
    assert any("FE modal" in m["section"] for m in s["missing"])
    html = (path / "index.html").read_text()
    assert "Not computed" in html and "gave up (test)" in html
    assert not (path / "figures" / "mac.png").exists()


def test_second_report_recomputes_nothing(tmp_path, cache, report):
    from validate.report import write_report

    c = Cache(cache)
    write_report(load_case(TBEAM), get_profile("fast", CHEAP), tmp_path, c, progress=False)
    assert c.stats.computed == 0 and c.stats.hits > 0


def _interrupt(args, out: Path, sig, cwd) -> str:
    """Start a report run, send ``sig`` once its first figure exists in its own temporary
    directory (not one a killed run left), and return its stderr (after checking it really
    was interrupted)."""
    import os
    import subprocess
    import sys

    # this checkout's code (as report_support.gmmval), not whatever copy is installed
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    left = set(out.glob(".tbeam_chen2022.tmp-*"))       # an earlier killed run's directory
    proc = subprocess.Popen([sys.executable, "-m", "validate.cli", *map(str, args)], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 600
    while time.time() < deadline and proc.poll() is None:
        if any(p.parent.parent not in left for p in out.glob(".tbeam_chen2022.tmp-*/figures/*.png")):
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the run ended before it could be interrupted: " + proc.stderr.read().decode()
    proc.send_signal(sig)
    proc.wait(timeout=120)
    err = proc.stderr.read().decode()
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    return err


def test_interrupted_report_leaves_previous_intact(tmp_path, cache, report):
    """Kill a report run (SIGKILL), then interrupt one (SIGINT, Ctrl-C), each while it is
    writing its figures: the previous report is unchanged byte for byte each time; SIGINT
    cleans up its temporary directory and the killed run's; the next run completes. The later runs write a different report (a tightened limit in the summary; every result
    comes from the cache, which a threshold does not key)."""
    out = tmp_path / "reports"
    first = gmmval(["report", TBEAM, "--out", out, *cheap_args(cache)], cwd=tmp_path, timeout=600)
    assert first.returncode == 0, first.stderr
    final = out / "tbeam_chen2022"
    before = snapshot(final)
    assert "index.html" in before

    other = ["report", TBEAM, "--out", out, *cheap_args(cache), "--set", "thresholds.mac_min=0.5"]
    _interrupt(other, out, signal.SIGKILL, tmp_path)
    assert snapshot(final) == before
    assert list(out.glob(".tbeam_chen2022.tmp-*")), "the killed run left its temporary directory"
    _interrupt(other, out, signal.SIGINT, tmp_path)
    assert snapshot(final) == before
    # the interrupted run removed the killed run's leftovers when it started, and its own on SIGINT
    assert not list(out.glob(".tbeam_chen2022.tmp-*"))

    # the next run replaces the report
    again = gmmval(other, cwd=tmp_path, timeout=600)
    assert again.returncode == 0, again.stderr
    assert snapshot(final) != before
    summ = json.loads((final / "summary.json").read_text())
    assert next(m for m in summ["metrics"] if m["key"] == "mac_min")["threshold"] == 0.5
    assert json.loads((final / "run.json").read_text())["cache"]["computed"] == 0
    assert [p.name for p in out.iterdir()] == ["tbeam_chen2022"]


def test_replace_dir_swaps_atomically(tmp_path):
    from validate.report import replace_dir

    old, new = tmp_path / "r", tmp_path / ".r.tmp-1-x"
    old.mkdir()
    (old / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    replace_dir(new, old)
    assert (old / "a").read_text() == "new" and not new.exists()


def test_slewing_case_report_and_check(tmp_path, monkeypatch, capsys):
    """A slewing case goes through the same report and check: its aggregates
    against the case's [thresholds], its run figures; a measure whose runs are absent (here the
    FE runs, left out to keep the test short) is MISSING with the reason, and the check fails."""
    import validate.slewing as slewing
    from validate.cli import main
    from validate.report import write_report

    real = slewing.run_slewing

    def roms_only(case, profile, runs=None, progress=False):
        return real(case, profile, runs=runs, models=("rom_a", "rom_b"), gear_ratios=(1,))

    monkeypatch.setattr(slewing, "run_slewing", roms_only)
    coupled = TBEAM.parent / "slewing_balthazar_coupled.toml"
    case = load_case(coupled)
    cache = Cache(tmp_path / "cache")
    path, s = write_report(case, get_profile("fast"), tmp_path / "reports", cache, progress=False)
    html = (path / "index.html").read_text()
    assert (path / "figures" / "slewing_Ng_1.png").is_file() and 'src="figures/slewing_Ng_1.png"' in html
    by_key = {m["key"]: m for m in s["metrics"]}
    assert set(case.thresholds.values) <= set(by_key)
    energy = by_key["slewing_energy_closure_pct_max"]
    assert energy["status"] == "pass" and energy["value"] < energy["threshold"]     # ROM (b) closes its balance
    fe = by_key["slewing_rom_fe_tip_peak_rel_pct_max"]
    assert fe["status"] == "missing" and fe["value"] is None and fe["reason"]
    assert "slewing_null_rel_pct_max" not in by_key          # not a null-check case, not thresholded
    assert not s["passed"]
    assert main(["check", str(coupled), "--cache", str(tmp_path / "cache"), "--no-progress"]) == 1
    out = capsys.readouterr().out
    assert next(ln for ln in out.splitlines() if ln.startswith("slewing_rom_fe_tip_peak_rel_pct_max ")).count("MISSING")
    assert "FAILED: " in out.splitlines()[-1]


def test_summary_diff_finds_changed_numbers_and_skips_timing(tmp_path, capsys):
    """validate.summary_diff (the refactoring check of the committed reports): equal numbers pass,
    a relative change above rtol and an absent key are reported, timing is not a result."""
    import json

    from validate.summary_diff import main as diff

    a = {"metrics": [{"key": "m", "value": 1.0}], "wall_time_s": 3.0, "x": {"y": [1, 2.0]}}
    b = {"metrics": [{"key": "m", "value": 1.0 + 1e-12}], "wall_time_s": 9.0, "x": {"y": [1, 2.0]}}
    c = {"metrics": [{"key": "m", "value": 1.0 + 1e-6}], "x": {"y": [1, 2.0], "z": 0}}
    for name, d in (("a", a), ("b", b), ("c", c)):
        (tmp_path / name / "case").mkdir(parents=True)
        (tmp_path / name / "case" / "summary.json").write_text(json.dumps(d))
    assert diff([str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    assert diff([str(tmp_path / "a"), str(tmp_path / "c")]) == 1
    out = capsys.readouterr().out
    assert "metrics[0].value: 1.0 -> 1.000001" in out and "x.z: only in B" in out
    assert "wall_time_s" not in out


