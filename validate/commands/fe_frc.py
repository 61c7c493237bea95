"""``gmmval fe-frc``: the FE's response curves by harmonic balance with continuation, and with
``--out`` their page beside the Lagrangian ROM of every order (:mod:`validate.fe_frc_page`)."""
from __future__ import annotations

import math
import time

import pandas as pd

from .. import fe_frc_page, subharmonic
from ..case import FORCE_RANGE, W0_RANGE, level_text, load_case
from ..cli import (UserError, add_output_arguments, add_run_options, check_range, make_cache, make_executor,
                   not_a_success, print_json, show_progress)
from ..executor import Failed
from ..fe_hb import (audit_text, curve_dict, curve_rows, curves, default_range, default_w0s, describe, harmonic_tables,
                     mesh_study, period_doubling_dict, time_domain)
from ..paths import check_file, output_dir, page_name, write_file
from ..runs import Runs


DESCRIPTION = ("The FE response curve at each --w0 over --omega-range (default the case's [excitation] w0 and sweep, "
               "or 3 % either side of the first resonance) by harmonic balance of the corotational model traced by "
               "continuation: every branch with its Floquet stability, the folds located exactly, the hysteresis zone "
               "and the peak located on the curve. --mesh repeats the curves on 2x and 4x the elements and "
               "extrapolates along the curve; --verify solves the FE orbit by shooting at h, h/2, h/4 at a few points "
               "of each curve and extrapolates in h. --out DIR writes the page DIR/<case>_fe_frc/: the curves beside "
               "the Lagrangian ROM of order 3, 5 and exact (--modes), the force-response curve at the FE's peak, each "
               "order's error over every curve and against the beam slope.")


def register(p) -> None:
    p.add_argument("--w0", default=None, metavar="A1,A2,...",
                   help="excitation levels: base amplitudes w0, m, or the force level F, N, of a case driven by "
                        "point forces (default the case's [excitation] w0 or F)")
    p.add_argument("--omega-range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="frequency range, rad/s (default the case's [excitation] sweep, or 3 %% either side of the "
                        "first resonance)")
    p.add_argument("--harmonics", type=int, default=0, metavar="H",
                   help="harmonics of every orbit (default 0: chosen along the curve by the energy test)")
    p.add_argument("--mesh", action="store_true",
                   help="also trace the curves on 2x and 4x the elements and extrapolate along the curve")
    p.add_argument("--verify", action="store_true",
                   help="at a few points of each curve (the first, near the peak, both branches of a hysteresis zone), "
                        "the FE orbit by shooting at h, h/2 and h/4 from the HB orbit, extrapolated in h")
    p.add_argument("--harmonic-table", action="store_true",
                   help="the amplitude at the peak and next to each fold solved again at H = 1, 3, 5, ... "
                        "(the harmonic-convergence table; the energy test's H marked)")
    p.add_argument("--period-doubling", action="store_true",
                   help="the case's [excitation.period_doubling] study instead: FE and Lagrangian ROM (--modes) on "
                        "harmonics of Omega/2, their period doublings and period-2 branches, in w0 at its Omega and "
                        "in Omega at its w0 (--w0, --omega-range override those)")
    add_output_arguments(p, json="print JSON instead of text", csv="write every point of every curve to FILE",
                         out="write the page DIR/<case>_fe_frc/")
    p.add_argument("--modes", type=int, default=8, metavar="N",
                   help="with --out: global modes of the Lagrangian ROMs of the page (default 8)")
    add_run_options(p, no_cache=False)


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    if case.excitation is None or case.slewing is not None:
        raise UserError(f"{args.case}: fe-frc needs an excited tree case ([excitation]); this case has none")
    return _period_doubling(args, case) if args.period_doubling else _harmonic_balance(args, case)


def _period_doubling(args, case) -> int:
    """The period-doubling study of the case, FE against the Lagrangian ROM, in w0 and in Omega."""
    study = case.excitation.period_doubling
    if study is None:
        raise UserError(f"{args.case}: excitation.period_doubling: missing; --period-doubling needs the table "
                        "[excitation.period_doubling] (omega, w0, w0_range: where to trace the period-2 branches)")
    level = _parse_w0s(args.w0, case.force_driven)[0] if args.w0 else study.level
    lo, hi = _omega_range(args, study.omega_range)
    runs = Runs(case, make_cache(args), progress=show_progress(args))
    rom = f"LAGRANGE {args.modes} modes"
    spec = {(label, parameter): (model, n, fixed, span)
            for label, model, n in (("FE", "fe", None), (rom, "LAGRANGE", args.modes))
            for parameter, fixed, span in (("w0", study.omega, study.level_range), ("omega", level, (lo, hi)))}
    t0 = time.perf_counter()
    with make_executor(args) as executor:
        jobs = [runs.period_doubling_job(model, parameter, fixed, *span, n, 3 if n else None)
                for (_, parameter), (model, n, fixed, span) in spec.items()]
        got = dict(zip(spec, runs.prefetch(jobs, executor, desc="period doubling")))
    failures = [f"{label} in {parameter}: {r.error}" for (label, parameter), r in got.items() if isinstance(r, Failed)]
    results = {k: r for k, r in got.items() if not isinstance(r, Failed)}
    if args.json:
        return print_json({"case": case.name, "omega": study.omega, "level": level, "omega_range": [lo, hi],
                           "models": {f"{label} in {parameter}": period_doubling_dict(r)
                                      for (label, parameter), r in results.items()},
                           "wall_time": time.perf_counter() - t0}, failures, indent=1)
    print(f"{case.name}: period doubling on harmonics of Omega/2 (FE corotational and {rom}), "
          f"{time.perf_counter() - t0:.1f} s wall")
    for (label, parameter), r in results.items():
        at = ", ".join(f"Omega = {b['omega']:.6g} rad/s, {level_text(b['w0'], case.force_driven)} "
                       f"({1e3 * b['amplitude']:.4f} mm)" for b in r.bifurcations) or "none"
        print(f"  {label} in {'Omega' if parameter == 'omega' else 'w0'}: period doublings at {at}; "
              f"{len(r.period_2)} period-2 branch(es)")
    for line in subharmonic.findings(results):
        print("  " + line)
    for f in failures:
        print(f"  FAILED: {f}")
    return not_a_success(failures)


def _omega_range(args, default) -> tuple[float, float]:
    """``--omega-range`` (``default`` without it), 0 < LO < HI; and ``--modes`` in 1..12."""
    lo, hi = args.omega_range or default
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise UserError(f"--omega-range {lo} {hi}: expected 0 < LO < HI, rad/s")
    if not 1 <= args.modes <= 12:
        raise UserError(f"--modes {args.modes}: expected an integer in 1..12")
    return lo, hi


def _parse_w0s(text: str, force: bool = False) -> tuple[float, ...]:
    what, unit = ("force levels", "N") if force else ("base amplitudes", "m")
    try:
        w0s = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise UserError(f"--w0 {text}: expected a comma list of {what} ({unit})") from None
    if not w0s:
        raise UserError(f"--w0 {text}: expected at least one of the {what} ({unit})")
    for w in w0s:
        check_range("--w0", w, FORCE_RANGE if force else W0_RANGE)
    return w0s


def _harmonic_balance(args, case) -> int:
    """The FE curves by continuation, their checks (--mesh, --verify) and their page (--out)."""
    if not 0 <= args.harmonics <= 40:
        raise UserError(f"--harmonics {args.harmonics}: expected an integer in 1..40 (0: by the energy test)")
    force = case.force_driven
    w0s = _parse_w0s(args.w0, force) if args.w0 else default_w0s(case)
    if not w0s:
        raise UserError(f"{args.case}: excitation: no excitation level to trace (give --w0)")
    lo, hi = _omega_range(args, default_range(case))
    check_file(args.csv, "--csv")
    page = output_dir(args.out, page_name(case.name), "fe-frc") if args.out is not None else None
    runs = Runs(case, make_cache(args), progress=show_progress(args))
    t0 = time.perf_counter()
    with make_executor(args) as executor:
        got = curves(runs, w0s, (lo, hi), harmonics=args.harmonics, executor=executor)
        ok = [c for c in got if not isinstance(c, Failed)]
        mesh = mesh_study(runs, w0s, (lo, hi), executor=executor, harmonics=args.harmonics) if args.mesh else None
        verify = ([time_domain(runs, c, executor=executor) for c in ok] if args.verify else None)
        if page is not None:
            roms = fe_frc_page.rom_curves(runs, w0s, (lo, hi), args.modes, executor)
            first = ok[0] if ok else None
            peak_frc = (fe_frc_page.force_response(runs, first.peak["at"], max(w0s), args.modes, executor)
                        if first is not None and first.peak is not None else (None, {}))
    tables = [harmonic_tables(case, c) for c in ok] if args.harmonic_table else None
    wall = time.perf_counter() - t0
    if page is not None:
        fe = {c.fixed: c for c in ok}
        numbers = fe_frc_page.study(case, fe, roms, *peak_frc)
        fe_frc_page.write_page(case, page, fe, roms, peak_frc, numbers, modes=args.modes, lam_range=(lo, hi), mesh=mesh,
                               verify=None if verify is None else [(c.fixed, v) for c, v in zip(ok, verify)])
    failures = [f"the FE curve at {level_text(w, force)} failed: {c.error}" for w, c in zip(w0s, got) if isinstance(c, Failed)]
    failures += [f"the FE curve at {level_text(c.fixed, force)} is incomplete ({c.ended})" for c in ok if not c.complete]
    if args.csv:
        write_file(args.csv, lambda fh: pd.DataFrame([r for c in ok for r in curve_rows(c)]).to_csv(
            fh, index=False, float_format="%.10g"))
    if args.json:
        out = {"case": case.name, "method": "hb", "omega_range": [lo, hi],
               "curves": {f"{c.fixed:g}": curve_dict(c) for c in ok}, "wall_time": wall, "mesh": mesh,
               "verify": None if verify is None else {f"{c.fixed:g}": v for c, v in zip(ok, verify)},
               "harmonic_tables": None if tables is None else {f"{c.fixed:g}": t for c, t in zip(ok, tables)}}
        return print_json({k: v for k, v in out.items() if v is not None}, failures, indent=1)   # only the checks run
    print(f"{case.name}: FE response curves by harmonic balance with continuation (corotational, "
          f"Omega = {lo:g}..{hi:g} rad/s), {wall:.1f} s wall")
    for c in ok:
        print("  " + describe(c, force=force))
        for kind, label in (("harmonic", "harmonics"), ("mesh", "mesh")):
            if audit_text(c, kind):
                print(f"    {label}: {audit_text(c, kind)}")
    for c, tabs in zip(ok, tables or []):
        for t in tabs:
            ref = t["rows"][-1]["amplitude"]
            print(f"  harmonic convergence at {level_text(c.fixed, force)}, {t['where']} (Omega = {t['omega']:.6f} rad/s; the "
                  f"energy test's H = {t['H']}):")
            print(f"    {'H':>3} {'amplitude (mm)':>15} {'vs the last H':>14} {'energy ratio':>13}")
            for r in t["rows"]:
                mark = " <- energy test" if r["H"] == t["H"] else ""
                if r["converged"]:
                    print(f"    {r['H']:>3} {1e3 * r['amplitude']:>15.7f} {r['amplitude'] / ref - 1:>+14.1e} "
                          f"{r['energy_ratio']:>13.1e}{mark}")
                else:
                    print(f"    {r['H']:>3} {'no orbit':>15} {'':>14} {'':>13}  (Newton from the orbit did not "
                          f"converge){mark}")
    for m in mesh or []:
        if "error" in m:
            print(f"  mesh study at {level_text(m['fixed'], force)}: {m['error']}")
            continue
        pk = m["peak"]
        print(f"  mesh study at {level_text(m['fixed'], force)} (x{', x'.join(str(k) for k in m['factors'][1:])} elements): "
              f"matched at {m['matched']}/{m['of']} points ({m['in_fold_windows']} between the levels' positions "
              f"of a fold left out), largest change case -> finest {100 * m['max_change']:.3f} %, between the two "
              f"finest {100 * m['max_change_last']:.4f} %"
              + (f"; peak extrapolated {1e3 * pk['amplitude']:.4f} mm at {pk['at']:.6g} rad/s" if pk else "")
              + (f"; folds extrapolated at {', '.join(f'{f:.6g}' for f in m['folds'])} rad/s" if m["folds"] else ""))
    for c, rows in zip(ok, verify or []):
        print(f"  time domain at {level_text(c.fixed, force)} (shooting at h, h/2, h/4 from the HB orbit, extrapolated in h):")
        for r in rows:
            if "error" in r:
                print(f"    Omega {r['omega']:.6f}: {r['error']}")
                continue
            order = "not resolved" if r["order"] is None else f"{r['order']:.2f}"
            print(f"    Omega {r['omega']:.6f}: HB {1e3 * r['amplitude_hb']:.5f} mm, shooting "
                  + " / ".join(f"{1e3 * a:.5f}" for a in r["amplitude_shooting"])
                  + f" mm -> {1e3 * r['extrapolated']:.5f} mm (order {order}), "
                  f"HB - extrapolated {100 * r['difference']:+.4f} %"
                  + ("" if r["amplitude_judged"] else " (next to a fold: not judged)")
                  + f"; largest |mu| HB {r['largest_multiplier_hb']:.6f}, shooting {r['largest_multiplier_shooting']:.6f}"
                  + f" ({'stable' if r['stable_hb'] else 'unstable'} / {'stable' if r['stable_shooting'] else 'unstable'})")
    if args.csv:
        print(f"  points written to {args.csv}")
    if page is not None:
        for line in fe_frc_page.summary_lines(numbers):
            print("  " + line)
        print(f"  page written to {page / 'index.html'}")
    return not_a_success(failures)
