"""``gmmval study``: the ROM studies of :mod:`validate.studies`, printed as tables, cached on disk.

The numbers quoted for the paper-form ROMs (model agreement at small amplitude and its scaling with
w0, spectra, jumps, the mode-count study, force-response curves, convergence in n) are printed by
this command.
"""
from __future__ import annotations


def register(sub) -> None:
    from ..cli import add_case_arguments
    from ..studies import STUDIES

    p = sub.add_parser("study", help="ROM studies: model agreement, spectra, jumps, mode count (validate.studies)",
                       description="Run the reduced-order-model studies of validate.studies on a case and print their "
                                   "tables: residuals (equations of CNDM, CNDM+shift, INDM against the Lagrangian "
                                   "model on the linear orbit), scaling (steady-amplitude differences vs w0 with "
                                   "fitted exponents), spectra (Figs. 10-12), fixed (amplitudes at fixed points), "
                                   "jumps (Figs. 8-9), modes (Figs. 4-5 and the 3 -> 4 mode question), forces "
                                   "(Fig. 7), convergence (n = 4, 6, 8). Results are cached per case, study and "
                                   "model source version.")
    add_case_arguments(p)
    p.add_argument("--only", nargs="+", choices=STUDIES, default=None, metavar="STUDY",
                   help=f"studies to run (default: all): {', '.join(STUDIES)}")
    p.add_argument("--json", metavar="FILE", default=None, help="also write all results to FILE (JSON)")
    p.add_argument("--cache", metavar="DIR", default=None,
                   help="cache directory (default $GMMVAL_CACHE or .gmmval-cache/ in the working directory)")
    p.add_argument("--no-cache", action="store_true", help="compute everything; read and write no cache")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    from ..cli import add_executor_arguments

    add_executor_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..case import load_case
    from ..cli import UserError, make_cache
    from ..paths import check_file
    from ..runs import Runs
    from ..studies import STUDIES, run_and_print

    case = load_case(args.case, args.overrides)
    if len(case.beams) != 3 or case.excitation is None or case.slewing is not None:
        raise UserError(f"{args.case}: [[beams]], [excitation]: the studies need a T-beam case (three beams, "
                        "base excitation), not this one")
    if args.json is not None and not args.json.endswith(".json"):
        raise UserError(f"--json {args.json}: expected a file name ending in .json")
    check_file(args.json, "--json")
    from ..cli import make_executor

    executor = make_executor(args)
    if executor.distributed and args.no_cache:
        raise UserError("--no-cache with --workers/--scheduler: expected one of them (the workers' results reach "
                        "the studies through the cache)")
    runs = Runs(case, make_cache(args)) if not args.no_cache else None
    with executor:
        return run_and_print(case, args.only or list(STUDIES), args.json, runs, progress=not args.no_progress,
                             executor=executor)
