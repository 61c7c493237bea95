"""``gmmval study``: the ROM studies of :mod:`gmm.studies` (the numbers quoted for the paper-form
ROMs), printed as tables, cached on disk."""
from __future__ import annotations

from ..case import load_case
from ..cli import UserError, add_output_arguments, add_run_options, make_cache, make_executor, show_progress
from ..runs import Runs
from ..studies import STUDIES, run_and_print


DESCRIPTION = ("Run the reduced-order-model studies of gmm.studies on a case and print their tables: residuals "
               "(equations of CNDM, CNDM+shift, INDM against the Lagrangian model on the linear orbit), scaling "
               "(steady-amplitude differences vs w0 with fitted exponents), spectra (Figs. 10-12), fixed (amplitudes "
               "at fixed points), jumps (Figs. 8-9), modes (Figs. 4-5 and the 3 -> 4 mode question), forces (Fig. 7), "
               "convergence (n = 4, 6, 8). Results are cached per case, study and model source version.")


def register(p) -> None:
    p.add_argument("--only", nargs="+", choices=STUDIES, default=None, metavar="STUDY",
                   help=f"studies to run (default: all): {', '.join(STUDIES)}")
    add_output_arguments(p, json="print all results as JSON instead of the tables")
    add_run_options(p)


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    if len(case.beams) != 3 or case.excitation is None or case.slewing is not None:
        raise UserError(f"{args.case}: [[beams]], [excitation]: the studies need a T-beam case (three beams, "
                        "base excitation), not this one")
    executor = make_executor(args)
    if executor.distributed and args.no_cache:
        raise UserError("--no-cache with --workers/--scheduler: expected one of them (the workers' results reach "
                        "the studies through the cache)")
    runs = Runs(case, make_cache(args)) if not args.no_cache else None
    with executor:
        return run_and_print(case, args.only or list(STUDIES), args.json, runs, progress=show_progress(args),
                             executor=executor)
