"""Property-based fuzzing of user input (hypothesis), in the default run with a bounded budget.

Random mutations of every shipped case file (a value replaced by a random TOML value, a line
deleted or duplicated, the file truncated, a byte-order mark added) and random ``--set`` values
are run through ``gmmval modal``, ``rom-response`` and a short ``fem-response``, in-process.
Each run must either exit 0 with strict, finite JSON on stdout (a missing value is null with a
reason) and at most ``gmmval: warning:`` lines on stderr, or exit 2 with exactly one
``gmmval`` line on stderr. Never a traceback (an exception out of ``main``), never a run longer
than :data:`BOUND_S`.

Budget: ``GMMVAL_FUZZ_EXAMPLES`` scales the number of examples (default 1: ~40 s in all on the
shared 2-core machine); the examples are derandomized so the default run is reproducible
(``GMMVAL_FUZZ_RANDOM=1`` draws new ones).
"""
from __future__ import annotations

import json
import math
import os
import re
import signal
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from validate.cli import main

from .conftest import ROOT

CASES = sorted((ROOT / "cases").glob("*.toml"))
SCALE = float(os.environ.get("GMMVAL_FUZZ_EXAMPLES", "1"))
#: the longest a single run may take (s) before it counts as a hang
BOUND_S = 20.0
#: keep the computations short: a coarse FE model and ROM settle limits (the fuzzed values come after
#: these, so a mutation can still change them)
FE_SHORT = ["--set", "fem.elements_per_beam=2", "--set", "fem.time_step=0.002", "--set", "fem.steady_periods=1"]
ROM_SHORT = ["--set", "rom.max_settle_periods=200", "--set", "rom.settle_periods=100"]

FUZZ = settings(deadline=None, derandomize=not os.environ.get("GMMVAL_FUZZ_RANDOM"), database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


class Hang(BaseException):
    """A run went past :data:`BOUND_S` (BaseException: no handler in the CLI swallows it)."""


def _alarm(signum, frame):
    raise Hang(f"run longer than {BOUND_S} s")


def run_cli(capsys, argv: list[str]) -> tuple[int, str, list[str]]:
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, BOUND_S)
    try:
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:                  # argparse: one-line usage error, exit 2
            code = exc.code
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    cap = capsys.readouterr()
    return code, cap.out, [ln for ln in cap.err.splitlines() if ln.strip()]


def _reject(token):
    raise AssertionError(f"non-strict JSON token {token}")


def _finite(obj) -> bool:
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(_finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite(v) for v in obj)
    return True


def check_outcome(code, out, err, argv):
    """Exit 2 with one ``gmmval`` line (bad input); or exit 0 (a success) or 1 (a result that is
    not one: not converged, not settled, unstable -- with one ``gmmval: not a success:`` line),
    both with strict, finite JSON and at most warning lines besides."""
    what = f"gmmval {' '.join(map(str, argv))}"
    event(f"exit {code}")                  # pytest --hypothesis-show-statistics shows the mix
    assert code in (0, 1, 2), (what, code, err)
    if code == 2:
        assert len(err) == 1 and err[0].startswith("gmmval"), (what, err)
        assert "Traceback" not in err[0]
        return
    failures = [ln for ln in err if ln.startswith("gmmval: not a success:")]
    assert len(failures) == (code == 1), (what, code, err)
    assert all(ln.startswith("gmmval: warning:") for ln in err if ln not in failures), (what, err)
    data = json.loads(out, parse_constant=_reject)
    assert _finite(data), what


# --------------------------------------------------------------------------- strategies


def toml_float(x: float) -> str:
    return {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(x), repr(x))


#: a TOML value as text: numbers of every size and sign, strings that are paths, wrong types
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(toml_float),
    st.integers(min_value=-10**15, max_value=10**15).map(str),
    st.sampled_from(["0", "-0.0", "1e308", "1e-320", "1e300", "1e-300", "10000", "99", "-1", "2.0", '""',
                     '"../../escaped"', '"/tmp/x"', '"a/b"', '"none"', '"base"', "true", "[]", "[1, 2]",
                     "[33.5, 31.5]", "{}", '"LAGRANGE"',
                     "200e3", "7.85", "1e5"]),        # unit slips: E in MPa, density in g/cm^3, Omega far above the modes
    st.text(max_size=6).map(json.dumps),
)

_ASSIGN = re.compile(r"^(\s*)([A-Za-z0-9_\"'.-]+)(\s*=\s*)(.*)$")


@st.composite
def mutated_case(draw, mutate=True):
    """(file name, bytes): a shipped case file (the T-beam twice as often: the slewing cases are
    refused by the T-beam commands) with, when ``mutate``, one random mutation."""
    path = draw(st.sampled_from([p for p in CASES if p.name.startswith("tbeam")] * 2 + CASES))
    lines = path.read_text().splitlines()
    op = draw(st.sampled_from(["value", "value", "value", "delete", "duplicate", "truncate", "bom"])) if mutate else None
    if op == "value":
        idx = [i for i, ln in enumerate(lines) if _ASSIGN.match(ln) and not ln.lstrip().startswith("#")]
        i = draw(st.sampled_from(idx))
        m = _ASSIGN.match(lines[i])
        lines[i] = f"{m.group(1)}{m.group(2)}{m.group(3)}{draw(VALUES)}"
    elif op == "delete":
        del lines[draw(st.integers(0, len(lines) - 1))]
    elif op == "duplicate":
        i = draw(st.integers(0, len(lines) - 1))
        lines.insert(i, lines[i])
    text = "\n".join(lines) + "\n"
    if op == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    data = text.encode()
    if op == "bom":
        data = b"\xef\xbb\xbf" + data
    return path.name, data


#: keys a --set override may hit: those of the shipped cases and the solver settings
SET_KEYS = ["beams.0.length", "beams.1.length", "beams.2.direction_deg", "sections.strip.h", "sections.strip.b",
            "materials.steel.E", "materials.steel.density", "materials.steel.nu", "damping.c", "damping.model",
            "excitation.sweep", "excitation.w0", "gmm.modes", "gmm.scan_points_per_root", "gmm.panels", "rom.modes",
            "rom.steps_per_period", "rom.shooting_tol", "rom.credible_slope", "fem.time_step", "fem.steady_periods",
            "fem.elements_per_beam", "fem.t_max", "fem.spectral_radius", "thresholds.mac_min", "case.name",
            "nonexistent.key", "beams.7.length", "reference.frequencies_gmm"]
OVERRIDES = st.lists(st.builds(lambda k, v: f"{k}={v}", st.sampled_from(SET_KEYS), VALUES), min_size=1, max_size=2)
OMEGA = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([20.0, 45.0, 32.34, 1e6, -1e-4]),
                  st.floats(1.0, 300.0))
W0 = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e-4, 8e-4, -1e-4, 0.0]),
               st.floats(1e-6, 1e-3))


def _sets(overrides):
    return [a for o in overrides for a in ("--set", o)]


def _write(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


# --------------------------------------------------------------------------- the properties
#: where an example's bad input comes from: nowhere (a valid run), the case file, --set or an option;
#: one source per example, so that valid runs and each kind of fault are all exercised

FAULT = st.sampled_from(["none", "case", "set", "option"])


@st.composite
def inputs(draw, good_omega=(20.0, 45.0, 60.0), good_w0=(1e-4, 5e-5)):
    fault = draw(FAULT)
    case = draw(mutated_case(mutate=fault == "case"))
    overrides = draw(OVERRIDES) if fault == "set" else []
    if fault == "option":
        omega, w0 = draw(OMEGA), draw(W0)
    else:
        omega, w0 = draw(st.sampled_from(good_omega)), draw(st.sampled_from(good_w0))
    return fault, case, overrides, omega, w0


@given(inp=inputs(), modes=st.integers(-5, 10**5))
@settings(FUZZ, max_examples=int(100 * SCALE))
def test_fuzz_modal(tmp_path, capsys, inp, modes):
    fault, case, overrides, _, _ = inp
    argv = ["modal", _write(tmp_path, *case), *_sets(overrides), "--json"]
    if fault == "option":
        argv += ["--modes", str(modes)]
    check_outcome(*run_cli(capsys, argv), argv)


@given(inp=inputs(), model=st.sampled_from(["LINEAR", "LAGRANGE", "CNDM", "INDM"]),
       modes=st.integers(1, 2), bad_modes=st.integers(-3, 100), dash=st.booleans())
@settings(FUZZ, max_examples=int(60 * SCALE))
def test_fuzz_rom_response(tmp_path, capsys, inp, model, modes, bad_modes, dash):
    fault, case, overrides, omega, w0 = inp
    opts = [f"--omega={omega!r}", f"--w0={w0!r}"] if dash else ["--omega", repr(omega), "--w0", repr(w0)]
    argv = ["rom-response", _write(tmp_path, *case), *ROM_SHORT, *_sets(overrides), "--model", model,
            "--modes", str(bad_modes if fault == "option" and dash else modes), *opts, "--json"]
    check_outcome(*run_cli(capsys, argv), argv)


@given(inp=inputs(good_omega=(60.0, 100.0)),
       # invalid or short simulated times (a valid long one is a long run by request, not a hang)
       t_max=st.one_of(st.sampled_from([0.05, 1e-9, 0.0, -1.0, float("inf"), float("nan"), 1e300]),
                       st.floats(max_value=0.6, allow_nan=False)))
@settings(FUZZ, max_examples=int(25 * SCALE))
def test_fuzz_fem_response(tmp_path, capsys, inp, t_max):
    fault, case, overrides, omega, w0 = inp
    argv = ["fem-response", _write(tmp_path, *case), *FE_SHORT, *_sets(overrides), "--omega", repr(omega),
            "--w0", repr(w0), "--t-max", repr(t_max) if fault == "option" else "0.3", "--json"]
    check_outcome(*run_cli(capsys, argv), argv)


# --------------------------------------------------------------------------- paths, options, units
#: where a user may point --out, --cache / $GMMVAL_CACHE and --csv: fresh, nested, the working
#: directory, empty, a file, under a file, unmakeable, too long for a file name, a user's folder
#: that bears the case's name, a cache whose entry is a folder or whose kind folder is a file
OUT = st.sampled_from(["fresh", "nested/deeper", ".", "", "afile", "afile/sub", "/proc/gmmval-fuzz", "x" * 300,
                       "users"])
CACHE = st.sampled_from([None, "fresh", "afile", "afile/sub", "/proc/gmmval-fuzz", "entry_dir", "kind_file"])
CSV = st.sampled_from(["run.csv", "users", "afile/x.csv", "missing/x.csv", "/proc/x.csv", "y" * 260 + ".csv", ""])


def _workdir(root: Path, case_name: str) -> dict[str, bytes]:
    """A working directory with a file, a user's folder of the case's name (in it and under
    users/), and two broken caches; returns the user's files, which no run may change."""
    (root / "afile").write_text("a file where a folder is expected")
    mine = {}
    for d in (root / case_name, root / "users" / case_name):
        d.mkdir(parents=True)
        (d / "thesis.tex").write_text("\\chapter{Results}")
        mine[str(d / "thesis.tex")] = (d / "thesis.tex").read_bytes()
    (root / "entry_dir" / "modal" / ("0" * 64 + ".entry")).mkdir(parents=True)
    (root / "kind_file").mkdir()
    (root / "kind_file" / "modal").write_text("not a folder")
    return mine


def _paths_outcome(code, err, what):
    assert code in (0, 2), (what, code, err)
    if code == 2:
        assert len(err) == 1 and err[0].startswith("gmmval") and "Traceback" not in err[0], (what, err)
    else:
        assert all(ln.startswith("gmmval: warning:") for ln in err), (what, err)


@given(case=st.sampled_from(CASES), out=OUT, cache=CACHE, env=st.booleans())
@settings(FUZZ, max_examples=int(40 * SCALE))
def test_fuzz_output_and_cache_paths(capsys, monkeypatch, case, out, cache, env):
    """``gmmval notebook CASE --out OUT --cache CACHE`` (or $GMMVAL_CACHE) for every kind of path:
    exit 0, or 2 with one line; the user's folders of the case's name are never touched (the
    notebook computes nothing: its runs are instant)."""
    import tempfile

    from validate.case import load_case

    name = load_case(case).name
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        mine = _workdir(root, name)
        monkeypatch.chdir(root)
        monkeypatch.delenv("GMMVAL_CACHE", raising=False)
        argv = ["notebook", case, "--out", out]
        if cache is not None and env:
            monkeypatch.setenv("GMMVAL_CACHE", cache)
        elif cache is not None:
            argv += ["--cache", cache]
        code, _, err = run_cli(capsys, argv)
        _paths_outcome(code, err, f"gmmval {' '.join(map(str, argv))} (env {env})")
        if out in (".", "users"):
            assert code == 2 and "gmmval did not write" in err[0], err
        assert {p: Path(p).read_bytes() for p in mine} == mine


@given(csv=CSV, model=st.sampled_from(["LINEAR", "LAGRANGE", "CNDM", "INDM"]),
       order=st.sampled_from([None, None, "3", "5", "exact"]), terms=st.sampled_from(["both", "both", "quadratic", "cubic"]))
@settings(FUZZ, max_examples=int(30 * SCALE))
def test_fuzz_rom_sweep_csv_and_options(capsys, monkeypatch, csv, model, order, terms):
    """``gmmval rom-sweep`` with every kind of --csv path and every --model / --order / --terms
    combination: a valid one runs (exit 0), an invalid one is one line (exit 2) -- never an
    AttributeError, never an option silently ignored, never a file left half-written."""
    import tempfile

    if order == "exact" and model == "LAGRANGE" and terms == "both":
        order = "5"                     # a valid exact-kinematics sweep takes minutes, not a fuzz example
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _workdir(root, "tbeam_chen2022")
        monkeypatch.chdir(root)
        argv = ["rom-sweep", CASES[[p.name for p in CASES].index("tbeam_chen2022.toml")], *ROM_SHORT, "--model", model,
                "--modes", "1", "--w0", "1e-4", "--omega-range", "20", "25", "--points", "2", "--no-progress",
                "--terms", terms, "--csv", csv, *(["--order", order] if order else [])]
        code, _, err = run_cli(capsys, argv)
        what = f"gmmval {' '.join(map(str, argv))}"
        _paths_outcome(code, err, what)
        wrong = (order is not None and model != "LAGRANGE") or (terms != "both" and model == "LINEAR") or \
            csv not in ("run.csv",)
        assert (code == 2) == wrong, (what, code, err)
        assert not list(root.rglob("*.tmp")), what
