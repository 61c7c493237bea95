"""The ``gmmval`` command line.

Each subcommand lives in :mod:`validate.commands` as a module (:func:`build_parser`); this module
only assembles them and turns user errors into one-line messages (exit 2).
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings

from fem.mesh import element_counts, resolve_settings

from . import __version__, jsonout
from .cache import ENV, Cache
from .case import FORCE_RANGE, W0_RANGE, CaseError, CaseWarning, fe_resolution
from .errors import UserError
from .executor import Executor, one_line

#: the subcommands, in the order ``--help`` lists them, with the line it shows for each (each
#: is a module of validate/commands, imported only when it runs or its --help is asked for)
COMMANDS = {
    'modal': "natural frequencies by the global mode method, beside the paper's",
    'fem-modal': 'FE natural frequencies and MAC against the global modes',
    'fem-response': 'FE transient under base motion ws = w0 cos(Omega t): steady-state metrics',
    'report': 'validation report: HTML page, figures, tables, summary.json',
    'check': "metrics against the case's thresholds; exit 1 if any is exceeded",
    'notebook': 'write the comparison notebook reports/<case>/compare.ipynb',
    'rom-response': 'steady response of a ROM at one excitation (periodic orbit)',
    'rom-sweep': 'frequency sweep of a ROM (orbit carried over), jumps and hysteresis',
    'bench': 'wall time of the reference ROM sweep (4-mode CNDM, 100 points up and down) by harmonic balance '
             'and by shooting',
    'study': 'ROM studies: model agreement, spectra, jumps, mode count (gmm.studies)',
    'slewing': 'slewing beam on a DC motor: ROM (a), ROM (b), FE, ideal vs nonideal',
    'fe-frc': 'the FE response curves by harmonic balance with continuation (every branch, folds, stability, '
              'peak); --out writes their page with the ROM-order study',
}

#: the examples at the end of each command's --help (``tests/test_cli_modal.py`` parses every one)
EXAMPLES = {
    "modal": ["gmmval modal cases/tbeam_chen2022.toml", "gmmval modal cases/ftree.toml --modes 4 --json"],
    "fem-modal": ["gmmval fem-modal cases/tbeam_chen2022.toml --convergence",
                  "gmmval fem-modal cases/ftree.toml --set fem.element=corotational"],
    "fem-response": ["gmmval fem-response cases/tbeam_chen2022.toml --omega 32.34 --w0 0.0008 --start rom",
                     "gmmval fem-response cases/tbeam_chen2022.toml --omega 32.05 --w0 0.0008 --method hb "
                     "--harmonics 3,5,7"],
    "report": ["gmmval report cases/tbeam_chen2022.toml --profile fast",
               "gmmval report cases/ftree.toml --out /tmp/reports --workers 2"],
    "check": ["gmmval check cases/tbeam_chen2022.toml --profile fast",
              "gmmval check cases/tbeam_chen2022.toml --set thresholds.mac_min=0.99999999"],
    "notebook": ["gmmval notebook cases/tbeam_chen2022.toml"],
    "rom-response": ["gmmval rom-response cases/tbeam_chen2022.toml --model LAGRANGE --omega 32.34 --w0 0.0008",
                     "gmmval rom-response cases/tbeam_chen2022.toml --model LAGRANGE --order 5 --omega 32.05 "
                     "--w0 0.0008 --json"],
    "rom-sweep": ["gmmval rom-sweep cases/tbeam_chen2022.toml --model CNDM --w0 0.0008 --omega-range 31.5 33.5 "
                  "--points 41",
                  "gmmval rom-sweep cases/ftree.toml --model LAGRANGE --omega 27.3 --w0-range 0.0001 0.002 "
                  "--points 21"],
    "bench": ["gmmval bench", "gmmval bench --fe --fe-elements hb --json"],
    "study": ["gmmval study cases/tbeam_chen2022.toml --only scaling jumps"],
    "slewing": ["gmmval slewing cases/slewing_balthazar_coupled.toml --profile fast"],
    "fe-frc": ["gmmval fe-frc cases/tbeam_chen2022.toml --w0 0.0008,0.0012 --omega-range 31.6 32.6 --workers 2 "
               "--out reports",
               "gmmval fe-frc cases/ftree.toml --json",
               "gmmval fe-frc cases/lframe_2to1.toml --period-doubling --modes 4"],
}


#: the options the shared helpers below define, with one meaning on every command (the ROM commands'
#: --modes, --terms, --order: :func:`validate.commands.rom_response.add_rom_arguments`)
SHARED_OPTIONS = ("--set", "--json", "--csv", "--out", "--cache", "--no-cache", "--no-progress", "--workers",
                  "--scheduler", "--model", "--modes", "--terms", "--order")


def add_case_arguments(p: argparse.ArgumentParser) -> None:
    """CASE and the repeatable ``--set KEY=VALUE`` every command takes."""
    p.add_argument("case", metavar="CASE", help="case file (TOML), e.g. cases/tbeam_chen2022.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case value without editing the file, e.g. --set beams.1.length=0.35 "
                        "(array indices count from 0) or --set damping.c=0.01; repeatable")


def add_output_arguments(p: argparse.ArgumentParser, *, json: str | None = None, csv: str | None = None,
                         out: str | None = None, out_default: str | None = None) -> None:
    """``--json`` (JSON on stdout instead of text), ``--csv FILE`` (a table), ``--out DIR`` (pages under
    DIR), each argument the help text of one (None: the command has no such output)."""
    if json is not None:
        p.add_argument("--json", action="store_true", help=json)
    if csv is not None:
        p.add_argument("--csv", metavar="FILE", help=csv)
    if out is not None:
        p.add_argument("--out", metavar="DIR", default=out_default, help=out)


def add_run_options(p: argparse.ArgumentParser, *, cache: bool = True, no_cache: bool = True,
                    progress: bool = True, executor: bool = True) -> None:
    """Where a command's runs are kept and computed: ``--cache DIR`` and (unless the command only
    reads the cache) ``--no-cache``; ``--no-progress`` (read by :func:`show_progress`); ``--workers N``
    / ``--scheduler ADDRESS`` (:class:`validate.executor.Executor`)."""
    if cache:
        p.add_argument("--cache", metavar="DIR", default=None,
                       help=f"cache directory (default ${ENV} or .gmmval-cache/ in the working directory)")
    if cache and no_cache:
        p.add_argument("--no-cache", action="store_true", help="compute everything; read and write no cache")
    if progress:
        p.add_argument("--no-progress", action="store_true", help="no progress bars (shown on a terminal otherwise)")
    if executor:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--workers", type=int, metavar="N",
                       help="compute the independent runs (FE runs, ROM sweeps, studies) on a dask LocalCluster of N "
                            "worker processes (one thread each); results go into the cache as serial runs do")
        g.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="submit the independent runs to a running dask scheduler (default $GMMVAL_SCHEDULER; "
                            "start one with `dask scheduler` and workers with `dask worker tcp://HOST:PORT`)")


def show_progress(args) -> bool:
    """Progress bars (tqdm) on stderr: on a terminal unless ``--no-progress``; never in a log, a pipe or
    a test's captured output."""
    return not getattr(args, "no_progress", False) and sys.stderr.isatty()


def add_model_argument(p: argparse.ArgumentParser, choices, *, default=None, many: bool = False,
                       required: bool = False, help: str = "") -> None:
    """``--model``: the ROM a command runs or, with ``many``, a comma-separated list of models
    (read by :func:`models_of`), spelled as in the results and tables, in any case."""
    names = ", ".join(choices)
    if many:
        p.add_argument("--model", default=",".join(default or choices), metavar="LIST", required=required,
                       help=f"{help} (comma-separated subset of {names}; default: {','.join(default or choices)})")
    else:
        canon = {c.upper(): c for c in choices}
        p.add_argument("--model", type=lambda s: canon.get(s.upper(), s), choices=tuple(choices), default=default,
                       required=required, help=help)


def models_of(args, choices) -> tuple[str, ...]:
    """The models of ``--model LIST`` in the spelling of ``choices``, else :class:`UserError`."""
    canon = {c.upper(): c for c in choices}
    picked = [m.strip() for m in args.model.split(",") if m.strip()]
    bad = [m for m in picked if m.upper() not in canon]
    if bad or not picked:
        raise UserError(f"--model {args.model!r}: expected a comma-separated subset of {', '.join(choices)}")
    return tuple(canon[m.upper()] for m in picked)


def make_executor(args):
    """The executor of ``--workers`` / ``--scheduler`` (serial without either, or ``$GMMVAL_SCHEDULER``)."""
    return Executor.from_options(args.workers, args.scheduler, progress=show_progress(args))


def make_cache(args, write: bool = True):
    """The cache of ``--cache`` / ``--no-cache``, checked before anything is computed (``write=False``:
    the command only reads it)."""
    cache = Cache(getattr(args, "cache", None), enabled=not getattr(args, "no_cache", False))
    source = "--cache" if getattr(args, "cache", None) else f"${ENV}" if os.environ.get(ENV) else "the cache directory"
    cache.check(source, write=write)
    return cache


def warn_fe_resolution(case, omega: float) -> None:
    """A ``gmmval: warning:`` for each way the case's FE mesh and step resolve ``--omega`` poorly."""
    settings = resolve_settings(case)
    for text in fe_resolution(case, omega, element_counts(case, settings), settings.time_step, "--omega"):
        warnings.warn(CaseWarning(f"{case.path}: {text}"))


#: the exit status of a result that is not a success (an orbit not converged or unstable, an FE run
#: not settled, a threshold not met), printed all the same; 2 stays a user error, 0 a success
NOT_A_SUCCESS = 1


def not_a_success(why: list[str]) -> int:
    """``0`` if ``why`` is empty, else one ``gmmval: not a success:`` line on stderr and :data:`NOT_A_SUCCESS`."""
    if not why:
        return 0
    print(f"gmmval: not a success: {'; '.join(why)} (exit {NOT_A_SUCCESS})", file=sys.stderr)
    return NOT_A_SUCCESS


def print_json(obj, why: list[str] = (), **kw) -> int:
    """``obj`` on stdout as strict JSON (:func:`validate.jsonout.dumps`); the exit status of ``why``."""
    print(jsonout.dumps(obj, **kw))
    return not_a_success(list(why))


def check_range(name: str, value: float, bounds: tuple[float, float, str]) -> float:
    """A command-line number within ``bounds = (low, high, unit)``, else :class:`UserError` naming the option."""
    low, high, unit = bounds
    if not low <= value <= high:          # also False for nan
        kind = "a positive number" if low > 0 else "a value"
        raise UserError(f"{name} {value!r}: expected {kind} in [{low:g}, {high:g}] {unit}".rstrip())
    return value


def check_level(case, value: float) -> float:
    """``--w0`` within the case's range: w0 in m, or a force level F in N for a case driven by point forces."""
    return check_range("--w0", value, FORCE_RANGE if case.force_driven else W0_RANGE)


def check_modes(name: str, n: int | None, maximum: int, why: str) -> int | None:
    """A mode count option in 1..maximum (None: the case's default)."""
    if n is not None and not 1 <= n <= maximum:
        raise UserError(f"{name} {n}: expected 1..{maximum} modes ({why})")
    return n


def solver_failure(exc: BaseException, case_file: str | None) -> str | None:
    """One line for a numerical solver's own failure that reached the command (the GMM root finder, a linear-algebra
    routine, the FE Newton), naming the settings to change; None for anything else (a bug, whose traceback is kept)."""
    kind = type(exc).__name__
    where = f"{case_file}: " if case_file else ""
    if kind in ("RootFindingError", "LinAlgError"):
        return (f"{where}the GMM natural frequencies could not be resolved ({kind}: {one_line(exc)}); "
                "expected a structure the root finder resolves: check [materials] E and density, [sections] "
                "b and h and [[beams]] length, or change [gmm] modes / scan_points_per_root")
    if kind == "FemSolveError":
        return f"{where}{one_line(exc)}"
    if isinstance(exc, OSError) and exc.filename is not None:
        # a refusal the checks before the run could not foresee (the disk full, a folder removed)
        return f"{exc.filename}: {exc.strerror or one_line(exc)}; expected a path this run can read and write"
    return None


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): bad input is one line, exit 2; negative
    numbers in any notation (-1e-4, -inf) are option values, so the range checks answer them."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _HelpFormatter(argparse.HelpFormatter):
    """The description wrapped; the examples of the epilog one per line, as written."""

    def _fill_text(self, text, width, indent):
        if text.startswith("examples:"):
            return "\n".join(indent + line for line in text.splitlines())
        return super()._fill_text(text, width, indent)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``gmmval`` parser with every subcommand's options, or with ``only`` that one's (the others
    by name and help line only): a command then imports its own modules, not the others'.

    A command is a module of validate/commands with ``DESCRIPTION``, ``register(parser)`` (its own
    options, after CASE and ``--set`` unless its ``CASE`` is False) and ``run(args)``."""
    parser = _Parser(prog="gmmval", description="Cross-validate global-mode reduced-order models of beam structures "
                     "against geometrically nonlinear finite elements, from one TOML case file.")
    parser.add_argument("--version", action="version", version=f"gmmval {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        if only is not None and name != only:
            sub.add_parser(name, help=COMMANDS[name])
            continue
        command = importlib.import_module(f".commands.{name.replace('-', '_')}", __package__)
        p = sub.add_parser(name, help=COMMANDS[name], description=command.DESCRIPTION, formatter_class=_HelpFormatter,
                           epilog="examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES[name]))
        if getattr(command, "CASE", True):
            add_case_arguments(p)
        command.register(p)
        p.set_defaults(func=command.run)
    return parser


#: what argparse takes for a number, not an option (its own pattern only knows -1 and -.5), so that
#: ``--w0 -1e-4`` reaches the range check
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


#: the exit status when the reader closed the pipe (``gmmval modal CASE | head -1``): SIGPIPE's, 128 + 13
SIGPIPE_STATUS = 141


def _closed_pipe() -> int:
    """The reader of stdout has gone: no message, no traceback, and no second BrokenPipeError when the
    interpreter flushes stdout at exit (stdout is pointed at /dev/null)."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):        # stdout is not a file (captured in-process)
        pass
    return SIGPIPE_STATUS


def main(argv: list[str] | None = None) -> int:
    """Run one command. Exit 0 on success, 2 with one ``gmmval: error:`` line on bad input. The
    project's own warnings (:class:`validate.case.CaseWarning`) are printed as one ``gmmval:
    warning:`` line each after a successful run; foreign ones (numpy overflow, deprecations) never."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # only the command argv names is loaded; none for `gmmval --help` or a misspelt command
    parser = build_parser(only=next((a for a in argv if a in COMMANDS), ""))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:                  # --help, --version, or argparse's one-line error
        return int(exc.code or 0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = int(args.func(args) or 0)
            sys.stdout.flush()                         # a closed pipe shows here, not at exit
        except (CaseError, UserError) as exc:
            print(f"gmmval: error: {one_line(exc)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("gmmval: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            return _closed_pipe()
        except Exception as exc:
            text = solver_failure(exc, getattr(args, "case", None))
            if text is None:
                raise                                  # a bug: keep its traceback
            print(f"gmmval: error: {text}", file=sys.stderr)
            return 2
    shown = []
    for w in caught:
        text = one_line(w.message)
        if issubclass(w.category, CaseWarning) and text not in shown:
            shown.append(text)
            print(f"gmmval: warning: {text}", file=sys.stderr)
    return code


if __name__ == "__main__":
    # run the imported module's main: under `python -m validate.cli` this file is __main__, and
    # the commands raise validate.cli.UserError, a class distinct from __main__.UserError
    from validate.cli import main as _main

    sys.exit(_main())
