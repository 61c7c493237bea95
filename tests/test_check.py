"""`gmmval check`: metrics against the case's thresholds, exit codes 0 / 1 / 2."""
import pytest

from validate.case import THRESHOLD_KEYS, load_case
from validate.check import FAIL, MISSING, PASS, UNCHECKED, evaluate, limit_kind
from validate.cli import main
from validate.compare import Metric

from .report_support import TBEAM, cheap_args, shared_cache


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return shared_cache(tmp_path_factory)


def check(capsys, cache, *extra):
    rc = main(["check", str(TBEAM), *cheap_args(cache), *extra])
    return rc, capsys.readouterr()


def _value(out: str, key: str) -> float:
    line = next(ln for ln in out.splitlines() if ln.startswith(key + " "))
    return float(line.split()[1].rstrip("%"))


@pytest.fixture(scope="module")
def shipped(cache):
    """(exit code, stdout) of ``gmmval check`` on the shipped case, run once for the module."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["check", str(TBEAM), *cheap_args(cache)])
    return rc, buf.getvalue()


def test_shipped_thresholds_pass(shipped):
    case = load_case(TBEAM)
    assert case.thresholds.values, "the shipped case must carry thresholds"
    rc, out = shipped
    assert rc == 0, out
    for key in case.thresholds.values:
        line = next(ln for ln in out.splitlines() if ln.startswith(key + " "))
        assert line.rstrip().endswith("pass"), line
    n = len(case.thresholds.values)
    assert f"{n} of {n} thresholds met" in out


def test_tightened_threshold_fails(capsys, cache, shipped):
    """A limit set just below the value the check measures makes it exit 1, naming the metric;
    just above, it passes again (the limit is really compared, not merely present)."""
    v = _value(shipped[1], "paper_freq_re_pct_max")
    assert 0.05 < v < 0.15          # GMM vs Table 1: the paper's rounding of Table 1 (README, gmmval modal)
    rc, cap = check(capsys, cache, "--set", f"thresholds.paper_freq_re_pct_max={v * 0.99}")
    assert rc == 1
    assert "FAILED: paper_freq_re_pct_max" in cap.out and "FAIL" in cap.out
    rc, _ = check(capsys, cache, "--set", f"thresholds.paper_freq_re_pct_max={v * 1.01}")
    assert rc == 0


@pytest.mark.parametrize("key", ["freq_re_pct_max", "mac_min", "steady_amp_rel_err_pct_max_LAGRANGE",
                                 "steady_amp_rel_err_pct_max_CNDM", "steady_amp_rel_err_pct_max_INDM",
                                 "curve_amp_rel_err_pct_max_LAGRANGE", "curve_peak_rel_err_pct_max_CNDM"])
def test_every_shipped_kind_of_limit_can_fail(capsys, cache, shipped, key):
    """Each kind of shipped limit (frequencies vs FE, MAC, steady amplitude of each ROM variant
    vs FE, each ROM over the FE's response curve) is shipped, and tightening it past its value
    fails the check."""
    case = load_case(TBEAM)
    assert key in case.thresholds.values, f"{key} must be shipped in the case"
    v = _value(shipped[1], key)
    tight = v * 0.5 if limit_kind(key) == "max" else min(1.0, v + 0.5 * (1 - v)) + 1e-12
    rc, cap = check(capsys, cache, "--set", f"thresholds.{key}={tight}")
    assert rc == 1 and key in cap.out.splitlines()[-1]


def test_curves_are_traced_only_for_a_limit_on_them(capsys, cache, monkeypatch):
    """The response curves (the FE's costs minutes cold) are part of the check only when a limit
    names a curve metric: the shipped T-beam's limits do; a copy of the case without those
    limits is checked without the curves."""
    import validate.commands.check as cmd

    asked = []
    real = cmd.collect
    monkeypatch.setattr(cmd, "collect", lambda *a, **kw: asked.append(kw["curves"]) or real(*a, **kw))
    check(capsys, cache)
    monkeypatch.setattr(cmd, "load_case", lambda path, overrides: _without_curve_limits(load_case(path, overrides)))
    check(capsys, cache)
    assert asked == [True, False]


def _without_curve_limits(case):
    from dataclasses import replace

    from validate.case.metrics import CURVE_PREFIXES, Thresholds

    kept = {k: v for k, v in case.thresholds.values.items() if not k.startswith(tuple(CURVE_PREFIXES))}
    return replace(case, thresholds=Thresholds(values=kept))


def test_limit_that_cannot_be_checked_fails(capsys, cache, monkeypatch):
    """A thresholded metric whose data source is missing is MISSING, and the check fails."""
    from fem import FemSolveError

    from .report_support import failing_runs

    failing_runs(monkeypatch, "fe_modal_job", FemSolveError("the FE modal solve gave up (test)"))
    rc, cap = check(capsys, cache, "--set", "thresholds.mac_min=0.99")
    assert rc == 1
    line = next(ln for ln in cap.out.splitlines() if ln.startswith("mac_min "))
    assert "MISSING" in line and "gave up (test)" in line


@pytest.mark.parametrize("args, words", [
    (["check", "no/such/case.toml"], ["no/such/case.toml", "cannot read"]),
    (["check", str(TBEAM), "--set", "thresholds.mac_minimum=0.9"], ["thresholds.mac_minimum", "unknown threshold"]),
    (["check", str(TBEAM), "--set", "thresholds.mac_min=high"], ["thresholds.mac_min", "'high'", "a number"]),
    (["check", str(TBEAM), "--set", "beams.0.length=-1"], ["beams.0.length", "positive"]),
    (["check", str(TBEAM), "--profile-set", "sweep_points=0"], ["sweep_points", "integer >= 2"]),
])
def test_bad_case_exits_2_with_one_line(capsys, args, words):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    for w in words:
        assert w in err


def test_bad_profile_exits_2(capsys):
    assert main(["check", str(TBEAM), "--profile", "medium"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--profile" in err[0] and "medium" in err[0]


def test_evaluate_limits():
    ms = [Metric("freq_re_pct_max", 0.01), Metric("mac_min", 0.999),
          Metric("steady_amp_rel_err_pct_max_CNDM", 5.0),
          Metric("orbit_err_pct_max_INDM", None, "no FE")]
    thr = {"freq_re_pct_max": 0.01, "mac_min": 0.9995, "orbit_err_pct_max_INDM": 10.0,
           "steady_vel_rel_err_pct_max_LAGRANGE": 1.0}
    v = {x.key: x for x in evaluate(ms, thr)}
    assert v["freq_re_pct_max"].status == PASS            # equal to the limit passes
    assert v["mac_min"].status == FAIL and v["mac_min"].limit == "min"
    assert v["steady_amp_rel_err_pct_max_CNDM"].status == UNCHECKED
    assert v["orbit_err_pct_max_INDM"].status == MISSING and v["orbit_err_pct_max_INDM"].failed
    assert v["steady_vel_rel_err_pct_max_LAGRANGE"].status == MISSING   # threshold without a metric


def test_every_threshold_key_has_a_direction():
    for key in THRESHOLD_KEYS:
        assert limit_kind(key) in ("max", "min")
