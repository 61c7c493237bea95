"""Bad input is safe and clear: it never loses data, never hangs, never prints a traceback or NaN.

Every run goes through the CLI in-process (:func:`validate.cli.main`) and must either exit 0
or exit 2 with exactly one ``gmmval: error:`` line on stderr naming the key or option, the value
and what was expected.
"""
from __future__ import annotations

import dataclasses
import json
import re
import warnings
from pathlib import Path

import pytest

from validate.case import CaseError, load_case
from validate.cli import main

from .conftest import TBEAM

CASE = str(TBEAM)
#: a short, coarse FE run: 2 ANCF elements per beam, 2 ms steps, 1-period steady window
FE_SHORT = ["--set", "fem.elements_per_beam=2", "--set", "fem.time_step=0.002", "--set", "fem.steady_periods=1"]


def run(capsys, *argv: str) -> tuple[int, str, list[str]]:
    """(exit code, stdout, stderr lines) of one in-process ``gmmval`` run."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:                      # argparse errors
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.out, [ln for ln in cap.err.splitlines() if ln.strip()]


def assert_one_line_error(code: int, err: list[str], *expect: str) -> str:
    assert code == 2, (code, err)
    assert len(err) == 1, err
    line = err[0]
    assert "Traceback" not in line and line.startswith("gmmval"), line
    for text in expect:
        assert text in line, (text, line)
    return line


def strict_json(text: str):
    """json.loads that rejects NaN / Infinity, as jq and JavaScript do."""
    def reject(token):
        raise ValueError(f"non-strict JSON token {token}")
    return json.loads(text, parse_constant=reject)


def case_copy(tmp_path: Path, name_line: str | None = None, prefix: bytes = b"", text: str | None = None) -> Path:
    src = TBEAM.read_text()
    if name_line is not None:
        src = src.replace('name = "tbeam_chen2022"', name_line, 1)
    path = tmp_path / "case.toml"
    path.write_bytes(prefix + (src if text is None else text).encode())
    return path


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else b"<dir>") for p in sorted(root.rglob("*"))}


# --------------------------------------------------------------------------- data loss

BAD_NAMES = ['""', '"../../escaped"', '"ABS"', '"a/b"', '"."', '".."', '"name with space"', '"x\\u0000y"']


@pytest.mark.parametrize("name", BAD_NAMES)
@pytest.mark.parametrize("command", ["report", "notebook"])
def test_case_name_that_becomes_a_path_is_refused_and_siblings_stay(tmp_path, capsys, monkeypatch, name, command):
    """``gmmval report/notebook --out A/B`` with a bad [case] name: one-line error, exit 2, and
    nothing in A/B (the sibling case's report), above it or at an absolute path changes."""
    work = tmp_path / "work"
    (work / "A" / "B" / "sibling_case").mkdir(parents=True)
    (work / "A" / "B" / "sibling_case" / "index.html").write_text("the sibling's report")
    (work / "A" / "keep.txt").write_text("above the output directory")
    absolute = tmp_path / "abs_target"
    name = name.replace("ABS", str(absolute))
    case = case_copy(tmp_path, f"name = {name}")
    monkeypatch.chdir(work)
    before = tree(tmp_path)
    code, _, err = run(capsys, command, case, "--out", "A/B", "--cache", tmp_path / "cache", *(
        ["--no-progress"] if command == "report" else []))
    assert_one_line_error(code, err, "case.name", "letters, digits")
    assert tree(tmp_path) == before
    assert not absolute.exists() and not (tmp_path / "escaped").exists()


def test_report_writer_never_swaps_the_output_directory(tmp_path):
    """A Case built around the reader (dataclasses.replace) with an empty or escaping name is
    still refused where <out>/<case>/ is made, before anything is computed or written."""
    from validate.profiles import get_profile
    from validate.report import write_report

    out = tmp_path / "out"
    (out / "sibling").mkdir(parents=True)
    (out / "sibling" / "summary.json").write_text("{}")
    before = tree(tmp_path)
    for name in ("", "..", "../x", str(tmp_path / "abs")):
        case = dataclasses.replace(load_case(TBEAM), name=name)
        with pytest.raises(CaseError, match="case.name"):
            write_report(case, get_profile("fast"), out, progress=False)
    assert tree(tmp_path) == before


def test_valid_name_writes_only_its_own_directory(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "A" / "B" / "sibling_case").mkdir(parents=True)
    (tmp_path / "A" / "B" / "sibling_case" / "index.html").write_text("kept")
    code, out, err = run(capsys, "notebook", CASE, "--out", "A/B", "--cache", "c")
    assert code == 0 and not err, err
    assert sorted(p.name for p in (tmp_path / "A" / "B").iterdir()) == ["sibling_case", "tbeam_chen2022"]
    assert (tmp_path / "A" / "B" / "sibling_case" / "index.html").read_text() == "kept"
    # the notebook and the mark that gmmval wrote the folder (validate.paths.MANIFEST)
    assert sorted(p.name for p in (tmp_path / "A" / "B" / "tbeam_chen2022").iterdir()) == [
        "compare.ipynb", "gmmval-output.json"]


# --------------------------------------------------------------------------- tracebacks, hangs, nonsense

MODAL = ["modal", CASE]
ROM = ["rom-response", CASE, "--model", "LINEAR", "--modes", "1"]
FEM = ["fem-response", CASE, *FE_SHORT]

#: (label, argv, texts the one error line must contain)
REFUSED = [
    ("length 1e300", [*MODAL, "--set", "beams.0.length=1e300"], ["beams.0.length", "1e+300", "[1e-06, 100] m"]),
    ("h 1e-120", [*MODAL, "--set", "sections.strip.h=1e-120"], ["sections.strip.h", "1e-120", "m"]),
    ("density 1e-300", [*MODAL, "--set", "materials.steel.density=1e-300"], ["materials.steel.density", "kg/m^3"]),
    ("E 1e-300", [*MODAL, "--set", "materials.steel.E=1e-300"], ["materials.steel.E", "Pa"]),
    ("E 1e300", [*MODAL, "--set", "materials.steel.E=1e300"], ["materials.steel.E", "1e+13"]),
    ("E nan", [*MODAL, "--set", "materials.steel.E=nan"], ["materials.steel.E", "finite"]),
    ("rom --omega inf", [*ROM, "--omega", "inf", "--w0", "1e-4"], ["--omega inf", "rad/s"]),
    ("rom --w0 inf", [*ROM, "--omega", "32", "--w0", "inf"], ["--w0 inf", "m"]),
    ("rom --w0 nan", [*ROM, "--omega", "32", "--w0", "nan"], ["--w0 nan"]),
    ("fem --t-max inf", [*FEM, "--omega", "32", "--w0", "1e-4", "--t-max", "inf"], ["--t-max inf", "s"]),
    ("fem --t-max 1e-9", [*FEM, "--omega", "32", "--w0", "1e-4", "--t-max", "1e-9"], ["--t-max 1e-09"]),
    ("[gmm] modes 10000", [*MODAL, "--set", "gmm.modes=10000"], ["gmm.modes", "10000", "1..100"]),
    ("modal --modes 10000", [*MODAL, "--modes", "10000"], ["--modes 10000", "1..100", "root finder"]),
    ("modal --modes 800", [*MODAL, "--modes", "800"], ["--modes 800", "1..100"]),
    ("[rom] modes 99", [*ROM, "--omega", "32", "--w0", "1e-4", "--set", "rom.modes=99"], ["rom.modes", "1..8"]),
    ("rom --modes 99", ["rom-response", CASE, "--model", "LINEAR", "--modes", "99", "--omega", "32", "--w0", "1e-4"],
     ["--modes 99", "1..8"]),
    ("damping none with c", [*MODAL, "--set", "damping.model=none"], ["damping.c", "0.02", "'none'"]),
    ("mac_min 2.0", [*MODAL, "--set", "thresholds.mac_min=2.0"], ["thresholds.mac_min", "2.0"]),
    ("fem --omega 1e6", [*FEM, "--omega", "1e6", "--w0", "1e-4", "--t-max", "1"],
     ["--omega 1e+06", "20 time steps", "fem.time_step"]),
    ("sweep list shown", [*MODAL, "--set", "excitation.sweep=[33.5, 31.5]"], ["[33.5, 31.5]", "low < high"]),
    ("--w0 -1e-4", [*ROM, "--omega", "32", "--w0", "-1e-4"], ["--w0 -0.0001", "[1e-09, 1] m"]),
    ("--w0=-1e-4", [*ROM, "--omega", "32", "--w0=-1e-4"], ["--w0 -0.0001", "[1e-09, 1] m"]),
    ("--omega -inf", [*ROM, "--omega", "-inf", "--w0", "1e-4"], ["--omega -inf"]),
    ("unknown key from --set", [*MODAL, "--set", "nonexistent.key=1"], ["nonexistent (from --set nonexistent.key=1)",
                                                                         "unknown key"]),
    ("bad value from --set", [*MODAL, "--set", "materials.steel.E=-1"], ["(from --set materials.steel.E=-1)",
                                                                          "positive"]),
    ("[fem] elements huge", [*FEM, "--omega", "32", "--w0", "1e-4", "--set", "fem.elements_per_beam=10000000"],
     ["fem.elements_per_beam", "10000"]),
    ("rom-sweep --omega-range -1 33", ["rom-sweep", CASE, "--model", "LINEAR", "--modes", "1", "--w0", "1e-4",
                                       "--omega-range", "-1", "33", "--points", "3"], ["--omega-range -1.0"]),
    ("rom-sweep --omega-range 30 inf", ["rom-sweep", CASE, "--model", "LINEAR", "--modes", "1", "--w0", "1e-4",
                                        "--omega-range", "30", "inf", "--points", "3"], ["--omega-range inf"]),
    ("rom-sweep --points 1e8", ["rom-sweep", CASE, "--model", "LINEAR", "--modes", "1", "--w0", "1e-4",
                                "--omega-range", "30", "33", "--points", "100000000"], ["--points 100000000", "at most 10000"]),
    ("report --profile-set sweep_points=1e8", ["report", CASE, "--no-cache", "--profile-set", "sweep_points=100000000"],
     ["sweep_points", "<= 10000"]),
    ("slewing hub.inertia 1e300", ["slewing", str(TBEAM.parent / "slewing_balthazar_null.toml"), "--set",
                                   "hub.inertia=1e300"], ["hub.inertia", "kg m^2"]),
    ("[rom] steps huge", [*ROM, "--omega", "32", "--w0", "1e-4", "--set", "rom.steps_per_period=100000000"],
     ["rom.steps_per_period", "65536"]),
]


@pytest.mark.parametrize("label,argv,expect", REFUSED, ids=[r[0] for r in REFUSED])
def test_bad_input_is_one_line_error(capsys, label, argv, expect):
    code, out, err = run(capsys, *argv)
    assert_one_line_error(code, err, *expect)


def test_bom_is_accepted(tmp_path, capsys):
    code, out, err = run(capsys, "modal", case_copy(tmp_path, prefix=b"\xef\xbb\xbf"), "--json")
    assert code == 0 and not err, err
    assert strict_json(out)["modes"][0]["omega"] == pytest.approx(32.03, rel=2e-3)   # Table 1, GMM column


@pytest.mark.parametrize("text,expect", [("", "the file is empty"), ("\n  \n", "the file is empty"),
                                          ("# only a comment\n", "no keys")])
def test_empty_file_says_so(tmp_path, capsys, text, expect):
    code, _, err = run(capsys, "modal", case_copy(tmp_path, text=text))
    assert_one_line_error(code, err, expect, "case.toml")


def test_not_slender_beam_is_one_warning_line(capsys):
    """l / h = 5 (beam1 of 10 mm, h = 2 mm): the run goes on, one warning line says why."""
    code, out, err = run(capsys, *MODAL, "--set", "beams.0.length=0.01")
    assert code == 0
    assert len(err) == 1 and err[0].startswith("gmmval: warning:") and "not slender" in err[0], err
    assert "beams.0.length ('beam1'): length / h = 5 < 10" in err[0]


def test_clean_run_prints_nothing_on_stderr_even_with_foreign_warnings(capsys, monkeypatch):
    """A numpy overflow warning inside the computation never reaches the user."""
    import numpy as np

    import validate.commands.modal as modal_command

    real = modal_command.modal_result

    def noisy(*a, **k):
        np.cosh(np.array([1e4]))                     # RuntimeWarning: overflow encountered in cosh
        warnings.warn("a library deprecation", DeprecationWarning)
        return real(*a, **k)

    monkeypatch.setattr(modal_command, "modal_result", noisy)      # where the command looks it up
    code, out, err = run(capsys, *MODAL)
    assert code == 0 and err == [], err
    assert "roots confirmed" in out


def test_root_finder_failure_is_one_line_naming_the_settings(capsys, monkeypatch):
    import numpy as np

    import validate.commands.modal as modal_command

    def fails(*a, **k):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    monkeypatch.setattr(modal_command, "modal_result", fails)
    code, _, err = run(capsys, *MODAL)
    assert_one_line_error(code, err, "Eigenvalues did not converge", "[gmm] modes", "[materials]")


def test_fe_solver_message_is_one_line(capsys, monkeypatch):
    import fem
    import validate.commands.fem_response as fem_response_command

    def fails(*a, **k):
        raise fem.FemSolveError("Newton failed at t = 0.1 s\ncheck your Python code!\n"
                                          "lower [fem] time_step")

    monkeypatch.setattr(fem_response_command, "fem_response", fails)
    code, _, err = run(capsys, *FEM, "--omega", "32", "--w0", "1e-4", "--t-max", "0.5")
    assert_one_line_error(code, err, "Newton failed", "[fem] time_step")


@pytest.mark.parametrize("argv", [["--t-max", "0.05"], ["--set", "fem.t_max=0.05"]], ids=["--t-max", "[fem] t_max"])
def test_fe_run_shorter_than_its_window_is_not_settled(capsys, argv):
    """0.05 s at Omega = 32 rad/s is 0.25 of the 10-period steady window (the default
    steady_periods): said so, never "over the last 10 periods", never NaN or inf; not a success
    (exit 1, one line saying why) with everything it has printed."""
    code, out, err = run(capsys, "fem-response", CASE, "--set", "fem.elements_per_beam=2", "--omega", "32",
                         "--w0", "1e-4", *argv)
    assert code == 1 and len(err) == 1 and err[0].startswith("gmmval: not a success: the FE run ended max_time"), err
    assert "NOT SETTLED" in out and "steady window" in out and "0.25 of the 10 periods" in out
    assert "over the last 10 periods" not in out
    assert not re.search(r"\bnan\b|\binf\b", out, re.IGNORECASE), out
    code, out, err = run(capsys, "fem-response", CASE, "--set", "fem.elements_per_beam=2", "--omega", "32",
                         "--w0", "1e-4", *argv, "--json")
    assert code == 1
    data = strict_json(out)
    assert "steady window" in data["not_settled"] and data["change"] is None and "change" in data["null_reasons"]


def test_short_fe_run_is_not_settled_never_nan(capsys):
    """A run of 1.9 steady windows (1 period each): no second window for the change, too few
    periods for the settling fit -- text says "not settled", JSON has null with a reason."""
    argv = [*FEM, "--omega", "60", "--w0", "1e-4", "--t-max", "0.2"]
    code, out, err = run(capsys, *argv)
    # not a success, and the coarse step of FE_SHORT (52 steps per period) said so as a warning
    assert code == 1 and sorted(ln.split(":")[1] for ln in err) == [" not a success", " warning"], err
    assert "52.4 time steps per excitation period" in err[1]
    assert "not settled" in out
    assert not re.search(r"\bnan\b|\binf\b", out, re.IGNORECASE), out
    code, out, err = run(capsys, *argv, "--json")
    assert code == 1
    data = strict_json(out)
    assert data["change"] is None and data["remaining"] is None
    assert "not settled" in data["null_reasons"]["change"]
    assert data["amplitude"] > 0


def test_rom_response_json_is_strict(capsys):
    code, out, err = run(capsys, *ROM, "--omega", "20", "--w0", "1e-4", "--json")
    assert code == 0 and not err, err
    data = strict_json(out)
    assert data["amplitude"] > 0


def test_json_writer_replaces_non_finite_with_null_and_reason():
    from validate.jsonout import dumps

    text = dumps({"a": float("nan"), "b": [1.0, float("inf")], "c": 2}, reasons={"a": "not measured"})
    data = strict_json(text)
    assert data["a"] is None and data["b"] == [1.0, None] and data["c"] == 2
    assert data["null_reasons"] == {"a": "not measured", "b.1": "not a finite number (inf)"}


def test_spectra_of_an_empty_table_is_an_empty_figure():
    """An empty harmonics table (nothing cached) draws a labelled empty figure, no error."""
    import pandas as pd

    from validate import figures

    fig = figures.spectra(pd.DataFrame())
    assert fig is not None


def test_slewing_fe_run_keeps_exudyn_warnings_off_the_console(capfd, monkeypatch):
    """exudyn warns about memory allocations in every step of the nonideal slewing run (its
    user functions); the run captures its console, so nothing reaches stdout or stderr. The
    control run with the capture switched off shows the warning is really there to hide."""
    import contextlib

    import fem.slewing as fs
    from validate.runs import cantilever_shapes

    case = load_case(TBEAM.parent / "slewing_balthazar_null.toml")
    fs.run_fem(case, 1.0, "nonideal", case.slewing.fast, shapes=cantilever_shapes)
    cap = capfd.readouterr()
    assert cap.out == "" and cap.err == "", (cap.out[:200], cap.err[:200])
    monkeypatch.setattr(fs, "exudyn_console", lambda *a, **k: contextlib.nullcontext())
    fs.run_fem(case, 1.0, "nonideal", case.slewing.fast, shapes=cantilever_shapes)
    assert "memory allocations" in capfd.readouterr().out


def test_root_finder_failure_anywhere_is_one_line(capsys, monkeypatch):
    """A RootFindingError raised deep inside any command (here fem-modal, which needs the GMM
    modes for its MAC) is one line naming the settings, not a traceback."""
    import validate.commands.fem_modal as fem_modal_command
    from gmm.frequency import RootFindingError

    def fails(*a, **k):
        raise RootFindingError("det H changes sign without a root near beta1 = 0.0187 1/m")

    monkeypatch.setattr(fem_modal_command, "modal_result", fails)
    code, _, err = run(capsys, "fem-modal", CASE, "--modes", "2", "--set", "fem.elements_per_beam=2")
    assert_one_line_error(code, err, "det H changes sign", "[gmm] modes")


def test_mode_bound_resolves_on_the_least_favourable_structure():
    """``[gmm] modes`` <= 100 is safe where cosh(beta l) grows fastest: one beam carrying the
    whole length (beam 1 of 100 m, beams 2 and 3 of 0.1 mm). 100 modes resolve without an
    overflow warning, and mode 100 is the clamped-free cantilever's, beta l = (2n - 1) pi / 2
    (exact to e^-(beta l) at n = 100; the 0.2 mm of tip beams add 2e-6 of the mass)."""
    import numpy as np

    from gmm.modes import modal_result

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=UserWarning)          # the slenderness warning
        case = load_case(TBEAM, ["beams.0.length=100", "beams.1.length=1e-4", "beams.2.length=1e-4"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=RuntimeWarning)        # an overflow would fail here
        res = modal_result(case, 100)
    b = case.beams[0]
    n = 100
    omega_cantilever = ((2 * n - 1) * np.pi / 2) ** 2 / b.length**2 * np.sqrt(b.EI / b.rhoA)
    assert res.omega[-1] == pytest.approx(omega_cantilever, rel=1e-5)
    assert max(res.info["sigma_min"]) < 1e-12


# --------------------------------------------------------------------------- output folders and files


@pytest.fixture
def no_computing(monkeypatch):
    """Any computation of a report, check, fe-frc page or ROM sweep fails the test: the path
    checks come before it. The command modules are imported first and patched too: one imported
    first under the patch would keep the patched function after it (the commands import lazily)."""
    import validate.commands.check
    import validate.commands.fe_frc
    import validate.commands.rom_sweep
    import validate.pipeline
    import validate.report

    def computed(*a, **k):
        raise AssertionError("computed before the output paths were checked")

    for mod, name in ((validate.report, "collect"), (validate.pipeline, "collect"), (validate.commands.check, "collect"),
                      (validate.commands.fe_frc, "curves"), (validate.commands.rom_sweep, "run_sweeps")):
        monkeypatch.setattr(mod, name, computed)


@pytest.mark.parametrize("command", ["report", "notebook", "fe-frc"])
def test_a_users_folder_of_the_case_name_survives(tmp_path, capsys, monkeypatch, no_computing, command):
    """The data-loss case: ``gmmval report CASE --out DIR`` where DIR/<case name>/ is the user's
    folder (here a thesis, a file in it and a subfolder) -- and the same with --out . for a folder
    of the working directory: one line naming the folder, exit 2, nothing touched, nothing
    computed. The fe-frc page's folder is <case>_fe_frc."""
    name = "tbeam_chen2022_fe_frc" if command == "fe-frc" else "tbeam_chen2022"
    for out in (tmp_path / "out", tmp_path / "cwd"):
        (out / name / "figures").mkdir(parents=True)
        (out / name / "thesis.tex").write_text("\\chapter{Results} years of work")
        (out / name / "figures" / "fig1.png").write_bytes(b"\x89PNG user's figure")
    monkeypatch.chdir(tmp_path / "cwd")
    before = tree(tmp_path)
    for out in (str(tmp_path / "out"), "."):
        code, _, err = run(capsys, command, CASE, "--out", out, "--cache", tmp_path / "cache",
                           *(["--no-progress"] if command != "notebook" else []))
        line = assert_one_line_error(code, err, f"{name}: is a folder gmmval did not write", "gmmval-output.json",
                                     "refusing to replace it")
        assert str(Path(out) / name) in line
        assert tree(tmp_path) == before


def test_a_report_replaces_its_own_folder_and_never_an_fe_frc_page(tmp_path):
    """What the mark allows: a folder gmmval report wrote is replaced by the next report; an fe-frc
    page (hours of FE runs) is never replaced by a report, nor a report by a page."""
    from validate.errors import UserError
    from validate.paths import output_dir, write_manifest

    (tmp_path / "a").mkdir()
    write_manifest(tmp_path / "a", "report", "a")
    assert output_dir(tmp_path, "a", "report") == tmp_path / "a"
    assert output_dir(tmp_path, "a", "notebook") == tmp_path / "a"
    with pytest.raises(UserError, match="is the output of gmmval report, not of gmmval fe-frc"):
        output_dir(tmp_path, "a", "fe-frc")
    (tmp_path / "a_fe_frc").mkdir()
    write_manifest(tmp_path / "a_fe_frc", "fe-frc", "a")
    with pytest.raises(UserError, match="is the output of gmmval fe-frc, not of gmmval report"):
        output_dir(tmp_path, "a_fe_frc", "report")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "gmmval-output.json").write_text('{"written_by": "someone else"}')
    with pytest.raises(UserError, match="gmmval did not write"):
        output_dir(tmp_path, "b", "report")
    (tmp_path / "c").symlink_to(tmp_path / "a")
    with pytest.raises(UserError, match="symbolic link"):
        output_dir(tmp_path, "c", "report")


def _out_paths(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    return {"empty": ("", ["''", "expected a directory name"]),
            "a file": (tmp_path / "afile", ["afile: is a file", "expected a directory"]),
            "under a file": (tmp_path / "afile" / "sub", ["is under a file", "afile"]),
            "/proc": ("/proc/gmmval-out", ["/proc/gmmval-out: cannot be made or written"]),
            "too long": (tmp_path / ("x" * 300), ["File name too long"])}


@pytest.mark.parametrize("command", ["report", "notebook", "fe-frc"])
@pytest.mark.parametrize("which", ["empty", "a file", "under a file", "/proc", "too long"])
def test_bad_out_is_one_line_before_computing(tmp_path, capsys, no_computing, command, which):
    out, expect = _out_paths(tmp_path)[which]
    before = tree(tmp_path)
    code, _, err = run(capsys, command, CASE, "--out", out, "--cache", tmp_path / "cache",
                       *(["--no-progress"] if command != "notebook" else []))
    assert_one_line_error(code, err, "--out", *expect)
    assert tree(tmp_path) == before


CSV_FILES = {"a directory": ("adir", ["adir: is a directory", "expected a file name"]),
             "under a file": ("afile/x.csv", ["is under a file", "afile"]),
             "missing folder": ("missing/x.csv", ["'missing' does not exist"]),
             "/proc": ("/proc/x.csv", ["cannot be written"]),
             "too long": ("y" * 250 + ".csv", ["File name too long"]),
             "empty": ("", ["''", "expected a file name"])}


@pytest.mark.parametrize("command,which", [(c, w) for c in ("rom-sweep", "fem-response", "fe-frc") for w in CSV_FILES])
def test_bad_output_file_is_one_line_before_computing(tmp_path, capsys, monkeypatch, no_computing, command, which):
    """--csv FILE (rom-sweep, fem-response, fe-frc): a folder, a path under a file or in a missing
    folder, an unwritable place, a name too long: one line before any run."""
    import validate.commands.fe_frc
    import validate.commands.fem_response

    def computed(*a, **k):
        raise AssertionError("computed before the output file was checked")

    # where the commands look them up
    monkeypatch.setattr(validate.commands.fem_response, "fem_response", computed)
    monkeypatch.setattr(validate.commands.fe_frc, "curves", computed)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    name, expect = CSV_FILES[which]
    option = "--csv"
    argv = {"rom-sweep": ["--model", "LINEAR", "--modes", "1", "--w0", "1e-4", "--omega-range", "30", "33",
                          "--points", "3"],
            "fem-response": [*FE_SHORT, "--omega", "32", "--w0", "1e-4", "--t-max", "1"],
            "fe-frc": ["--w0", "1e-4", "--cache", str(tmp_path / "cache")]}[command]
    before = tree(tmp_path)
    code, _, err = run(capsys, command, CASE, *argv, option, name)
    assert_one_line_error(code, err, option, *expect)
    assert tree(tmp_path) == before


# --------------------------------------------------------------------------- the cache


def _cache_paths(tmp_path):
    (tmp_path / "afile").write_text("x")
    entry = tmp_path / "entry_cache" / "modal" / ("0" * 64 + ".entry")
    entry.mkdir(parents=True)
    (tmp_path / "kind_cache").mkdir()
    (tmp_path / "kind_cache" / "response").write_text("not a folder")
    return {"a file": (tmp_path / "afile", ["afile: is a file"]),
            "under a file": (tmp_path / "afile" / "cache", ["is under a file"]),
            "unmakeable": ("/proc/gmmval-cache", ["cannot be made or written"]),
            "entry is a folder": (tmp_path / "entry_cache", [".entry is a folder where the cache keeps an entry"]),
            "kind is a file": (tmp_path / "kind_cache", ["response is a file where the cache keeps a folder"])}


@pytest.mark.parametrize("how", ["--cache", "GMMVAL_CACHE"])
@pytest.mark.parametrize("which", ["a file", "under a file", "unmakeable", "entry is a folder", "kind is a file"])
def test_bad_cache_is_one_line_before_computing(tmp_path, capsys, monkeypatch, no_computing, how, which):
    """--cache or $GMMVAL_CACHE pointing at a file, under a file or at a path that cannot be made,
    and a cache whose entry is a folder or whose kind folder is a file: one line naming the cache
    and where the path came from, before anything is computed; nothing in the cache is removed
    (it holds results the user may want)."""
    path, expect = _cache_paths(tmp_path)[which]
    before = tree(tmp_path)
    opts = ["--cache", path] if how == "--cache" else []
    if how == "GMMVAL_CACHE":
        monkeypatch.setenv("GMMVAL_CACHE", str(path))
    for command in (["check", CASE, "--no-progress"], ["report", CASE, "--out", tmp_path / "out", "--no-progress"]):
        code, _, err = run(capsys, *command, *opts)
        assert_one_line_error(code, err, "$GMMVAL_CACHE" if how == "GMMVAL_CACHE" else "--cache", str(path), *expect)
    assert tree(tmp_path) == {**before, **({"out": b"<dir>"} if (tmp_path / "out").exists() else {})}


def test_no_cache_needs_no_cache_directory(tmp_path, capsys, monkeypatch):
    """--no-cache reads and writes no cache: a cache path that is a file is then no error."""
    from validate.cache import Cache

    (tmp_path / "afile").write_text("x")
    Cache(tmp_path / "afile", enabled=False).check("--cache")


# --------------------------------------------------------------------------- pipes, limits


@pytest.mark.parametrize("argv", [["modal", CASE, "--json"], ["modal", CASE]], ids=["--json | true", "| head"])
def test_closed_pipe_ends_quietly_with_the_sigpipe_status(argv):
    """stdout's reader gone before the output is written (``| true``; ``| head -1`` once head has
    its line): no BrokenPipeError traceback, nothing on stderr, exit status 141 (128 + SIGPIPE) as a
    Unix tool ended by the signal reports."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "validate.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=TBEAM.parents[1])
    proc.stdout.close()                         # the reader is gone before the first write
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert err == "", err


def test_workers_beyond_the_cores_is_refused_before_any_process(capsys, monkeypatch):
    import validate.executor

    monkeypatch.setattr(validate.executor, "available_cores", lambda: 2)
    code, _, err = run(capsys, "check", CASE, "--no-progress", "--workers", "1000")
    assert_one_line_error(code, err, "--workers 1000", "1..2", "cores")


def test_scheduler_that_does_not_speak_dask_fails_within_the_timeout(capsys, monkeypatch):
    """A server that accepts the TCP connection and says nothing (as an HTTP server does before a
    request): one line within CONNECT_TIMEOUT (here 1 s), where the dask client waited for ever."""
    import socket
    import threading
    import time

    import validate.executor

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    held = []
    threading.Thread(target=lambda: held.append(server.accept()), daemon=True).start()
    monkeypatch.setattr(validate.executor, "CONNECT_TIMEOUT", 1)
    t0 = time.perf_counter()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    code, _, err = run(capsys, "check", CASE, "--no-progress", "--scheduler", address)
    assert time.perf_counter() - t0 < 10
    assert_one_line_error(code, err, f"--scheduler {address}", "no dask handshake within 1 s")
    server.close()


def test_case_name_too_long_for_a_file_name_is_refused_when_read(capsys):
    code, _, err = run(capsys, *MODAL, "--set", f"case.name={'a' * 300}")
    assert_one_line_error(code, err, "case.name", "300 characters", "at most 100")


# --------------------------------------------------------------------------- options that were ignored

ROM_ARGS = ["--omega", "20", "--w0", "1e-4", "--modes", "1"]


@pytest.mark.parametrize("model", ["CNDM", "INDM", "LINEAR"])
@pytest.mark.parametrize("order", ["3", "5", "exact"])
def test_order_with_a_model_that_has_none_to_choose_is_one_line(capsys, model, order):
    """--order is LAGRANGE's (3, 5 or exact); CNDM, INDM and LINEAR have one order each and ran at it
    whatever --order said."""
    for command in ("rom-response", "rom-sweep"):
        extra = ROM_ARGS if command == "rom-response" else ["--w0", "1e-4", "--omega-range", "30", "33", "--points", "2"]
        code, _, err = run(capsys, command, CASE, "--model", model, "--order", order, *extra)
        assert_one_line_error(code, err, f"--order {order} with --model {model}", "only LAGRANGE")


@pytest.mark.parametrize("terms", ["quadratic", "cubic"])
def test_terms_where_there_are_none_to_keep_apart_is_one_line(capsys, terms):
    """--order exact --terms quadratic raised AttributeError ('KinematicRom' has no 'restrict'); the
    exact kinematics and the linear model have no quadratic and cubic terms to keep apart."""
    code, _, err = run(capsys, "rom-response", CASE, "--model", "LAGRANGE", "--order", "exact", "--terms", terms,
                       *ROM_ARGS)
    assert_one_line_error(code, err, f"terms {terms!r} with order 'exact'", "CNDM, INDM, LAGRANGE of order 3 or 5")
    code, _, err = run(capsys, "rom-response", CASE, "--model", "LINEAR", "--terms", terms, *ROM_ARGS)
    assert_one_line_error(code, err, f"--terms {terms} with --model LINEAR", "no nonlinear terms")


# --------------------------------------------------------------------------- plausibility of the answer


def test_excitation_far_above_the_retained_modes_is_not_credible(capsys):
    """Omega = 1e5 rad/s with 2 modes (the highest 94.2 rad/s): said converged and credible before;
    now a warning line and credible false. The bound is sqrt(2) x the highest mode, where every
    retained mode's dynamic amplification has fallen to 1: just below it no warning."""
    from gmm.dynamics import FREQUENCY_CREDIBLE

    code, out, err = run(capsys, "rom-response", CASE, "--model", "LAGRANGE", "--modes", "2", "--omega", "1e5",
                         "--w0", "1e-4", "--json")
    data = strict_json(out)
    assert code == 0 and data["info"]["credible"] is False
    assert len(err) == 1 and "Omega = 100000 rad/s is 1.06e+03 x the highest of its 2 modes" in err[0], err
    top = data["info"]["highest_mode"]
    assert top == pytest.approx(94.228071, rel=1e-7)         # mode 2 of the T (tests/test_tree_gmm.py)
    for factor, warned in ((0.99, False), (1.01, True)):
        code, out, err = run(capsys, "rom-response", CASE, "--model", "LINEAR", "--modes", "2", "--omega",
                             repr(float(factor * FREQUENCY_CREDIBLE * top)), "--w0", "1e-4", "--json")
        assert code == 0 and bool(err) == warned and strict_json(out)["info"]["credible"] is not warned, err


def test_fe_settings_that_cannot_resolve_the_excitation_are_warned(capsys):
    """At Omega = 1000 rad/s: 2 ms steps are 3.1 per period (refused, fewer than 20), 0.1 ms steps
    62.8 (a warning: fewer than 100), and 2 elements on a 0.3 m beam whose bending wavelength there
    is 2 pi (EI / (rho A Omega^2))^(1/4) = 0.34 m are 2.3 per wavelength (a warning: fewer than 6)."""
    from validate.case import fe_resolution

    case = load_case(TBEAM)
    b = case.beams[0]
    wavelength = 2 * 3.141592653589793 * (b.EI / (b.rhoA * 1000.0**2)) ** 0.25
    assert wavelength == pytest.approx(0.3393, rel=1e-3)
    found = fe_resolution(case, 1000.0, (2, 2, 2), 1e-4)
    assert len(found) == 2 and "62.8 time steps per excitation period" in found[0]
    assert f"resolved by {wavelength / 0.15:.2g} elements" in found[1] and "at least 6 elements" in found[1]
    assert fe_resolution(case, 32.0, (16, 16, 16), 2.5e-4) == []          # the case's own settings
    code, out, err = run(capsys, "fem-response", CASE, "--set", "fem.elements_per_beam=2", "--set", "fem.time_step=1e-4",
                         "--set", "fem.steady_periods=1", "--omega", "1000", "--w0", "1e-6", "--t-max", "0.05")
    warned = [ln for ln in err if ln.startswith("gmmval: warning:")]
    assert len(warned) == 2 and "time steps per excitation period" in warned[0] and "bending wavelength" in warned[1]


@pytest.mark.parametrize("key,value,slip", [("E", "200e3", "E in MPa? (200000 MPa = 2e+11 Pa)"),
                                            ("E", "200", None),          # below E's own range: an error
                                            ("density", "7.85", "density in g/cm^3? (7.85 g/cm^3 = 7850 kg/m^3)"),
                                            ("E", "200e9", "")])
def test_unit_slips_are_caught_by_the_wave_speed(capsys, key, value, slip):
    """E = 200e3 (MPa meant) and density = 7.85 (g/cm^3 meant) each sit inside their own wide range;
    their bar wave speed sqrt(E / density) -- 5 m/s, 160000 m/s -- is outside what solids have
    (10..20000 m/s), and the warning names the likely slip. Steel as given: no warning."""
    code, out, err = run(capsys, *MODAL, "--set", f"materials.steel.{key}={value}")
    if slip is None:
        assert_one_line_error(code, err, f"materials.steel.{key}", "plausible range")
    elif slip:
        assert code == 0 and len(err) == 1 and err[0].startswith("gmmval: warning:") and slip in err[0], err
        assert "bar wave speed sqrt(E/density)" in err[0]
    else:
        assert code == 0 and err == []


def test_wave_speeds_of_real_materials_pass():
    """Steel, aluminium, titanium, PMMA, rubber and diamond: no unit slip."""
    from validate.case.structure import Material, unit_slip

    for E, rho in ((200e9, 7850), (70e9, 2700), (110e9, 4500), (3e9, 1180), (1e6, 1100), (1.2e12, 3500)):
        assert unit_slip(Material("m", E, rho)) is None, (E, rho)


def test_a_result_that_did_not_converge_or_is_unstable_is_not_a_success(capsys):
    """rom-response --w0 0.5 (mm meant): 'not_converged ... UNSTABLE' with exit 0 before; now what it
    has is printed, then one 'not a success' line, exit 1 (2 stays a user error)."""
    code, out, err = run(capsys, "rom-response", CASE, "--model", "LAGRANGE", "--omega", "32.2", "--w0", "0.5")
    assert code == 1
    assert "periodic orbit:    not_converged" in out and "(UNSTABLE)" in out
    failed = [ln for ln in err if ln.startswith("gmmval: not a success:")]
    assert len(failed) == 1 and "not_converged" in failed[0] and "UNSTABLE" in failed[0]
    assert all(ln.startswith("gmmval: warning:") for ln in err if ln not in failed)
    code, out, err = run(capsys, "rom-response", CASE, "--model", "LAGRANGE", "--omega", "32.2", "--w0", "0.5", "--json")
    assert code == 1 and strict_json(out)["ended"] == "not_converged"
