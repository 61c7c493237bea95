"""``gmmval modal``: natural frequencies of a case by the global mode method."""
from __future__ import annotations

import time

import numpy as np

from gmm.modes import modal_result

from ..case import GMM_MAX_MODES, load_case
from ..cli import add_output_arguments, check_modes, print_json
from ..compare import re_pct


DESCRIPTION = ("Solve |H(omega)| = 0 for the first N natural frequencies of the case's structure (global mode method) "
               "and print them with the reference values of the case file and the relative error Re % against each.")


def register(p) -> None:
    p.add_argument("--modes", type=int, default=None, metavar="N",
                   help="number of modes (default: [gmm] modes of the case)")
    add_output_arguments(p, json="print JSON instead of a table")


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    check_modes("--modes", args.modes, GMM_MAX_MODES, "the root finder's verified range, see [gmm] modes")
    t0 = time.perf_counter()
    res = modal_result(case, args.modes)
    elapsed = time.perf_counter() - t0
    ref_g, ref_f = case.reference.frequencies_gmm, case.reference.frequencies_fem
    refs = [(ref_g[r] if r < len(ref_g) else None, ref_f[r] if r < len(ref_f) else None) for r in range(len(res.omega))]
    rows = [{"n": r + 1, "omega": float(om), "f_hz": float(om / (2 * np.pi)), "paper_gmm": pg, "paper_fem": pf,
             "re_pct_paper_gmm": None if pg is None else float(re_pct(om, pg)),
             "re_pct_paper_fem": None if pf is None else float(re_pct(om, pf))}
            for r, (om, (pg, pf)) in enumerate(zip(res.omega, refs))]
    if args.json:
        return print_json({"case": case.name, "modes": rows, "seconds": elapsed,
                           "reference": case.reference.source or None}, indent=2)
    print(f"{case.name}: {res.n} natural frequencies by the global mode method ({elapsed * 1e3:.0f} ms)")
    paper = bool(ref_g or ref_f)          # the paper's columns only where the case gives them
    print(f"{'n':>3} {'omega (rad/s)':>15} {'f (Hz)':>12}"
          + (f" {'paper GMM':>11} {'Re %':>8} {'paper FEM':>11} {'Re %':>8}" if paper else ""))

    def fmt(v, spec):
        return format(v, spec) if v is not None else format("-", spec.split(".")[0].rstrip("f") + "s")

    for row in rows:
        print(f"{row['n']:>3} {row['omega']:>15.6f} {row['f_hz']:>12.5f}"
              + (f" {fmt(row['paper_gmm'], '11.2f')} {fmt(row['re_pct_paper_gmm'], '8.4f')} "
                 f"{fmt(row['paper_fem'], '11.2f')} {fmt(row['re_pct_paper_fem'], '8.4f')}" if paper else ""))
    print(f"roots confirmed: Wittrick-Williams count matches; smallest singular value of H <= "
          f"{max(res.info['sigma_min']):.1e} (next >= {min(res.info['sigma_next']):.2g})")
    if case.reference.source:
        print(f"reference: {case.reference.source}")
    if paper:
        print("Re = |omega - omega_ref| / omega_ref x 100 (the paper's section 5 definition)")
    return 0
