"""``gmmval fe-frc``: the FE frequency-response curve on every branch, as a report page."""
from __future__ import annotations

import math

from .. import jsonout


#: the options of the time-domain page (``--method transient``) and their defaults there
TRANSIENT_DEFAULTS = {"points": 25, "t_max": 400.0, "settle_t_max": 2400.0, "element": "corotational",
                      "order_modes": None, "force_omega": 32.05, "mesh_points": 0, "judge_status": False,
                      "refine_page": False, "out": "reports"}


def register(sub) -> None:
    from ..cli import add_case_arguments, add_executor_arguments

    p = sub.add_parser("fe-frc", help="the FE frequency-response curve on every branch: harmonic balance with "
                                      "continuation (folds, stability, peak), or the time-domain page",
                       description="--method hb (default): the FE response curve at each --w0 over --omega-range "
                                   "(default the case's [excitation] w0 and sweep, or 3 %% either side of the first "
                                   "resonance) by harmonic balance of the corotational model traced by continuation: "
                                   "every branch with its Floquet stability, the folds located exactly, the hysteresis "
                                   "zone and the peak located on the curve; --mesh repeats the curves on 2x and 4x the "
                                   "elements and extrapolates along the curve, --verify solves the FE orbit by "
                                   "shooting at h, h/2, h/4 at a few points of each curve and extrapolates in h. "
                                   "--method transient: FE steady states started from every stable orbit of "
                                   "LAGRANGE, CNDM and INDM at --points Omegas, the ROM-order study and its judges, "
                                   "written as the page OUT/<case>_fe_frc/.",
                       epilog="examples:\n  gmmval fe-frc cases/tbeam_chen2022.toml --w0 0.0008,0.0012 --omega-range "
                              "31.6 32.6 --workers 2\n  gmmval fe-frc cases/lframe.toml --json",
                       formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    add_case_arguments(p)
    p.add_argument("--method", choices=("hb", "transient"), default="hb",
                   help="hb: harmonic balance with continuation (default); transient: the time-domain page")
    p.add_argument("--w0", default=None, metavar="A1,A2,...",
                   help="base amplitudes, m (default the case's [excitation] w0)")
    p.add_argument("--omega-range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="frequency range, rad/s (default the case's [excitation] sweep, or 3 %% either side of the "
                        "first resonance)")
    p.add_argument("--harmonics", type=int, default=0, metavar="H",
                   help="--method hb: harmonics of every orbit (default 0: chosen along the curve by the energy test)")
    p.add_argument("--mesh", action="store_true",
                   help="--method hb: also trace the curves on 2x and 4x the elements and extrapolate along the curve")
    p.add_argument("--verify", action="store_true",
                   help="--method hb: at the peak, beside the folds, on the steepest side and at the first point, the "
                        "FE orbit by shooting at h, h/2 and h/4 from the HB orbit, extrapolated in h")
    p.add_argument("--harmonic-table", action="store_true",
                   help="--method hb: the amplitude at the peak and next to each fold solved again at H = 1, 3, 5, ... "
                        "(the harmonic-convergence table; the energy test's H marked)")
    p.add_argument("--json", action="store_true", help="--method hb: print JSON instead of text")
    p.add_argument("--csv", metavar="FILE", help="--method hb: write every point of every curve to FILE")
    p.add_argument("--points", type=int, default=None, metavar="K",
                   help="--method transient: Omegas of the coarse grid (default 25)")
    p.add_argument("--t-max", type=float, default=None, metavar="T",
                   help="--method transient: simulated seconds per FE run at most (default 400)")
    p.add_argument("--settle-t-max", type=float, default=None, metavar="T",
                   help="--method transient: an unsettled run runs again for at most T simulated s (default 2400)")
    p.add_argument("--element", default=None, choices=("corotational", "ancf", "beam2d"),
                   help="--method transient: FE element (default corotational)")
    p.add_argument("--order-modes", type=int, default=None, metavar="N",
                   help="--method transient: modes of the ROM-order study's ROMs (default 8; 0: none)")
    p.add_argument("--force-omega", type=float, default=None, metavar="OMEGA",
                   help="--method transient: Omega of the study's FE force-response curve (default 32.05)")
    p.add_argument("--mesh-points", type=int, default=None, metavar="N",
                   help="--method transient: mesh study at the N most sensitive judged points (default 0)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="--method transient: directory that receives <case>_fe_frc/ (default reports)")
    p.add_argument("--cache", metavar="DIR", help="cache directory (default $GMMVAL_CACHE or .gmmval-cache)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--judge-status", action="store_true", default=None,
                   help="--method transient: print the judge runs of the page in --out that the cache holds")
    p.add_argument("--refine-page", action="store_true", default=None,
                   help="--method transient: redo the page's orbits by shooting and its mesh study (--mesh-points)")
    add_executor_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from ..case import W0_RANGE, fe_run_problem, load_case
    from ..cli import UserError, check_range, make_cache, make_executor, warn_fe_resolution
    from ..fe_frc import FrcSettings, fe_frc, rom_orders
    from ..fe_frc_page import refine_page, write_page
    from ..paths import output_dir, page_name
    from ..runs import Runs

    case = load_case(args.case, args.overrides)
    if case.excitation is None or case.slewing is not None:
        raise UserError(f"{args.case}: fe-frc needs a base-excited tree case ([excitation]); this case has none")
    if args.method == "hb":
        return _harmonic_balance(args, case)
    for hb_only in ("mesh", "verify", "harmonic_table", "json", "csv"):
        if getattr(args, hb_only):
            raise UserError(f"--{hb_only.replace('_', '-')}: an option of --method hb (the time-domain page has its "
                            "own studies)")
    for k, v in TRANSIENT_DEFAULTS.items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    args.w0 = args.w0 or "0.0008,0.0012"
    args.omega_range = args.omega_range or (31.6, 32.6)
    try:
        w0s = tuple(float(x) for x in args.w0.split(",") if x.strip())
    except ValueError:
        raise UserError(f"--w0 {args.w0}: expected a comma list of base amplitudes in m") from None
    if not w0s:
        raise UserError(f"--w0 {args.w0}: expected at least one base amplitude in m")
    for w in w0s:
        check_range("--w0", w, W0_RANGE)
    lo, hi = args.omega_range
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise UserError(f"--omega-range {lo} {hi}: expected 0 < LO < HI, rad/s")
    if not 2 <= args.points <= 1000:
        raise UserError(f"--points {args.points}: expected an integer in 2..1000")
    if not (args.t_max > 0 and math.isfinite(args.t_max)):
        raise UserError(f"--t-max {args.t_max}: expected a positive simulated time in s")
    if not (math.isfinite(args.settle_t_max) and args.settle_t_max >= 0):
        raise UserError(f"--settle-t-max {args.settle_t_max}: expected a simulated time >= 0 in s (0: no second run)")
    for om in (lo, hi):
        problem = fe_run_problem(case.fem, om, args.t_max, "--t-max", "Omega", require_window=True)
        if problem:
            raise UserError(problem)
    order_modes = 8 if args.order_modes is None else args.order_modes
    if args.refine_page and args.order_modes is not None and not 1 <= args.order_modes <= 12:
        raise UserError(f"--order-modes {args.order_modes}: expected an integer in 1..12 with --refine-page "
                        f"(the ROM side of the page's study)")
    if not 0 <= order_modes <= 12:
        raise UserError(f"--order-modes {args.order_modes}: expected an integer in 0..12 (0: no ROM-order study)")
    if not (math.isfinite(args.force_omega) and args.force_omega > 0):
        raise UserError(f"--force-omega {args.force_omega}: expected a positive frequency in rad/s")
    problem = fe_run_problem(case.fem, args.force_omega, args.t_max, "--t-max", "Omega", require_window=True)
    if problem:
        raise UserError(problem)
    warn_fe_resolution(case, max(hi, args.force_omega), {"element": args.element})
    if not 0 <= args.mesh_points <= 200:
        raise UserError(f"--mesh-points {args.mesh_points}: expected an integer in 0..200 (0: no mesh study)")
    if args.mesh_points and args.element != "corotational":
        raise UserError(f"--mesh-points {args.mesh_points}: the mesh study solves corotational orbits by shooting; "
                        f"--element is {args.element!r} (expected corotational)")
    settings = FrcSettings(w0s=w0s, omega_range=(lo, hi), points=args.points, t_max=args.t_max,
                           settle_t_max=args.settle_t_max or None, element=args.element, force_omega=args.force_omega,
                           order_modes=order_modes, mesh_points=args.mesh_points)
    if args.judge_status:
        return _judge_status(case, settings, args.out, make_cache(args, write=False))
    page = output_dir(args.out, page_name(case.name), "fe-frc")      # before any computing
    cache = make_cache(args)
    if args.refine_page:
        if not args.mesh_points:
            raise UserError("--refine-page: expected --mesh-points N with N >= 1 (the mesh study is what it adds)")
        with make_executor(args) as executor:
            settings, curves, orders = refine_page(case, page, args.mesh_points, order_modes=args.order_modes,
                                                   runs=Runs(case, cache),
                                                   executor=executor, progress=not args.no_progress)
        path = write_page(case, settings, curves, args.out, orders, keep_figures=page)
    else:
        with make_executor(args) as executor:
            runs = Runs(case, cache)
            curves = fe_frc(case, settings, runs=runs, executor=executor, progress=not args.no_progress)
            orders = rom_orders(case, curves, settings, runs=runs, executor=executor, progress=not args.no_progress)
        path = write_page(case, settings, curves, args.out, orders)
    print(f"{case.name}: FE frequency response written to {path / 'index.html'}")
    for c in curves:
        z, pk = c.fe.get("zone"), c.fe["peak"]
        zone = (f"FE bistable at Omega = {z[0]:g}..{z[1]:g} rad/s" if z else
                f"FE single branch (tested at {len(c.fe['single_branch_tested_at'])} Omegas, "
                f"undecided at {len(c.fe['undecided_at'])})")
        peak = (f"FE peak {1e3 * pk['amplitude']:.3f} mm at {pk['omega']:g} rad/s" if pk["omega"] is not None
                else "no settled FE point")
        print(f"  w0 = {c.w0:g} m: {zone}; {peak}")
    if orders is not None:
        _print_orders(orders["summary"])
        st = orders.get("step")
        if st is not None:
            lad = st.get("ladder") or {}
            print(f"  FE time step: {len(st['points'])} steep-side and force-response orbits run again at h/2 and h/4 "
                  f"(estimated effect > {100 * st['threshold']:g} %); step-converged at {lad.get('converged', 0)}"
                  + (f", extrapolations of (h, h/2) and (h/2, h/4) within {100 * lad['max_step_uncertainty']:.3f} %"
                     if lad.get("max_step_uncertainty") is not None else "")
                  + (f"; order resolved at {lad['orders_resolved']} (median {lad['observed_order_median']:.2f})"
                     if lad.get("observed_order_median") is not None else "")
                  + (f"; observed order {st['order']['observed_order']:.2f} at Omega = {st['order']['omega']:g}"
                     if st["order"] else ""))
            sm = orders["summary"]
            for o, r in sm["models"].items():
                print(f"    {o:<8} against the step-converged FE: max |e| {100 * r['max_abs_err_credible_converged']:.3f} %"
                      f", within {100 * sm['target']:g} % at {r['within_target_converged']}/{sm['credible_points']}")
        def pct(x):
            return "-" if x is None else f"{100 * x:.3f} %"

        jd = orders.get("judge")
        au = (jd or {}).get("audit")
        if au is not None:
            print(f"  FE judge settled to {jd['tol']:g}: {au['points']} credible and force-response orbits run again, "
                  f"settled at {au['settled']}; largest change {pct(au['max_abs_shift'])}, at the "
                  f"{au['not_in_doubt_settled']} not in doubt (order 5 and exact within {100 * jd['doubt']:g} %) "
                  f"{pct(au['max_abs_shift_not_in_doubt'])}")
            _print_against(orders["summary"], "judged", "the judged FE")
        mesh = (orders.get("mesh") or {}).get("points")
        if mesh:
            done = [p for p in mesh if np.isfinite(p["amplitude_mesh"])]
            print(f"  FE mesh study (x{', x'.join(str(k) for k in orders['mesh']['factors'])} elements) at the "
                  f"{len(mesh)} most sensitive orbits: extrapolated at {len(done)}"
                  + (f", largest change {100 * max(abs(p['mesh_change']) for p in done):.3f} %, uncertainty within "
                     f"{100 * max(p['mesh_uncertainty'] for p in done):.3f} %" if done else ""))
            _print_against(orders["summary"], "mesh", "the mesh-converged FE where refined")
            sm, ls = orders["summary"], orders["summary"].get("least_sensitive_refined")
            if sm.get("unrefined_points"):
                top = sm.get("unrefined_max_sensitivity")
                print(f"    at the {sm['unrefined_points']} points the mesh study left out"
                      + (f" (sensitivity at most {top:.0f})" if top is not None else "") + ": "
                      + ", ".join(f"{o} max |e| {pct(r['max_abs_err_credible_unrefined'])}"
                                  for o, r in sm["models"].items())
                      + (f"; at the {ls['points']} refined points of least sensitivity ({ls['sensitivity'][0]:.0f}-"
                         f"{ls['sensitivity'][1]:.0f}) the mesh moved the FE by at most {pct(ls['max_abs_change'])}"
                         if ls else ""))
            for v in (orders["mesh"].get("rom_modes") or {}).get("verdict") or []:
                w = v["worst"]
                print(f"    exact, {v['modes']:>2} modes, against the mesh-converged FE at {v['points']} points: max |e| "
                      + (f"{100 * v['max_abs_err']:.3f} %, within {100 * orders['summary']['target']:g} % at "
                         f"{v['within_target']}/{v['points']} (worst {100 * w['err']:+.3f} % at {w['curve']}, "
                         f"Omega = {w['omega']:g})" if w else "-"))
        ob = (orders.get("orbits") or {}).get("audit")
        if ob is not None:
            print(f"  FE orbits by shooting at the {ob['points']} judged points: solved at {ob['converged']}, stable at "
                  f"{ob['stable']}; against the {ob['judge_settled']} settled judge runs max |change| "
                  f"{pct(ob['max_abs_shift_judge'])}")
            _print_against(orders["summary"], "orbit", "the FE orbits")
    return 0


def _print_against(sm: dict, tag: str, judge: str) -> None:
    """A line per ROM: its largest credible error against ``judge`` (the summary's
    ``max_abs_err_credible_<tag>``), the count within the target and, where known, the worst point."""
    for o, r in sm["models"].items():
        e, w = r[f"max_abs_err_credible_{tag}"], r.get(f"worst_{tag}") or {}
        print(f"    {o:<8} against {judge}: max |e| {'-' if e is None else f'{100 * e:.3f} %'}, within "
              f"{100 * sm['target']:g} % at {r[f'within_target_{tag}']}/{sm['credible_points']}"
              + (f" (worst {100 * w['err']:+.3f} % at {w['curve']}, Omega = {w['omega']:g}, w0 = {w['w0']:g})"
                 if w else ""))


def _print_orders(sm: dict) -> None:
    """The ROM-order study's summary, a line per ROM."""
    def pct(x):
        return f"{100 * x:.3f} %" if x is not None else "none"

    if not sm["points"]:
        print("  ROM order against the FE: no settled FE orbit")
        return
    print(f"  ROM order against the FE at {sm['points']} settled FE orbits (largest slope {sm['max_slope']:.3f} rad; "
          f"{sm['credible_points']} up to {sm['credible_slope']:g} rad):")
    for o, r in sm["models"].items():
        k = r["exponent_force"]
        print(f"    {o:<8} max |A/A_FE - 1| {pct(r['max_abs_err'])} (slopes <= {sm['credible_slope']:g} rad: "
              f"{pct(r['max_abs_err_credible'])}), within {100 * sm['target']:g} % at {r['within_target']}/"
              f"{sm['credible_points']}; error exponent along the force response "
              + (f"{k:.2f}" if k is not None else "not fitted"))


def _judge_status(case, settings, out, cache) -> int:
    """``--judge-status``: a line per judge run found in the cache, then the count."""
    from ..cli import UserError
    from ..fe_frc_page import judge_status
    from ..paths import case_dir, page_name
    from ..runs import Runs

    page = case_dir(out, page_name(case.name))
    if not (page / "tables" / "rom_orders.csv").exists():
        raise UserError(f"{page}: no fe-frc page with a ROM-order study there (tables/rom_orders.csv); "
                        f"expected the directory gmmval fe-frc writes")
    got = judge_status(case, page, settings, Runs(case, cache, compute=False))
    print(f"{case.name}: judge runs (settled to 1e-4) of the points of {page} found in the cache:")
    for p in got:
        print(f"  {p['curve']:<18} Omega {p['omega']:.6f} w0 {1e3 * p['w0']:.1f} mm  step h*{p['factor']:g}  "
              f"step-converged {1e3 * p['fe_amplitude_converged']:.3f} mm  judged {1e3 * p['amplitude_judge']:.3f} mm "
              f"({p['ended_judge']}, {p['sim_time_judge']:.0f} s, remaining {p['remaining_judge']:.1e}, "
              f"change {100 * p['shift']:+.3f} %)  "
              f"order 5 {100 * p['order 5_err_judged']:+.3f} % (was {100 * p['order 5_err_converged']:+.3f})  "
              f"exact {100 * p['exact_err_judged']:+.3f} % (was {100 * p['exact_err_converged']:+.3f})  "
              f"slope {p['slope']:.3f} rad")
    settled = [p for p in got if p["ended_judge"] == "converged"]
    print(f"  {len(got)} in the cache, {len(settled)} settled"
          + (f"; exact against the settled ones: max |e| {100 * max(abs(p['exact_err_judged']) for p in settled):.3f} %"
             if settled else ""))
    return 0


def _parse_w0s(text: str) -> tuple[float, ...]:
    from ..case import W0_RANGE
    from ..cli import UserError, check_range

    try:
        w0s = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise UserError(f"--w0 {text}: expected a comma list of base amplitudes in m") from None
    if not w0s:
        raise UserError(f"--w0 {text}: expected at least one base amplitude in m")
    for w in w0s:
        check_range("--w0", w, W0_RANGE)
    return w0s


def _harmonic_balance(args, case) -> int:
    """``--method hb``: the FE curves by continuation, printed, as JSON or CSV; with --mesh and
    --verify their checks."""
    import time

    import pandas as pd

    from ..cli import UserError, make_cache, make_executor, not_a_success
    from ..executor import Failed
    from ..fe_hb import (curve_dict, curve_rows, curves, default_range, default_w0s, describe, harmonic_tables,
                         mesh_study, time_domain)
    from ..paths import check_file, write_file
    from ..runs import Runs

    given = [k for k in TRANSIENT_DEFAULTS if getattr(args, k) is not None]
    if given:
        raise UserError(f"--{given[0].replace('_', '-')}: an option of --method transient (the time-domain page); "
                        "--method hb takes --w0, --omega-range, --harmonics, --mesh, --verify, --json, --csv")
    if not 0 <= args.harmonics <= 40:
        raise UserError(f"--harmonics {args.harmonics}: expected an integer in 1..40 (0: by the energy test)")
    w0s = _parse_w0s(args.w0) if args.w0 else default_w0s(case)
    if not w0s:
        raise UserError(f"{args.case}: excitation: no base amplitude to trace (give --w0)")
    lo, hi = args.omega_range or default_range(case)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise UserError(f"--omega-range {lo} {hi}: expected 0 < LO < HI, rad/s")
    if args.csv:
        check_file(args.csv, "--csv")
    cache = make_cache(args)
    runs = Runs(case, cache, progress=not args.no_progress)
    t0 = time.perf_counter()
    with make_executor(args) as executor:
        got = curves(runs, w0s, (lo, hi), harmonics=args.harmonics, executor=executor)
        ok = [c for c in got if not isinstance(c, Failed)]
        mesh = mesh_study(runs, w0s, (lo, hi), executor=executor, harmonics=args.harmonics) if args.mesh else None
        verify = ([time_domain(runs, c, executor=executor) for c in ok] if args.verify else None)
    tables = [harmonic_tables(case, c) for c in ok] if args.harmonic_table else None
    wall = time.perf_counter() - t0
    failures = [f"the FE curve at w0 = {w:g} m failed: {c.error}" for w, c in zip(w0s, got) if isinstance(c, Failed)]
    failures += [f"the FE curve at w0 = {c.fixed:g} m is incomplete ({c.ended})" for c in ok if not c.complete]
    if args.csv:
        write_file(args.csv, lambda fh: pd.DataFrame([r for c in ok for r in curve_rows(c)]).to_csv(
            fh, index=False, float_format="%.10g"))
    if args.json:
        out = {"case": case.name, "method": "hb", "omega_range": [lo, hi],
               "curves": {f"{c.fixed:g}": curve_dict(c) for c in ok}, "wall_time": wall}
        if mesh is not None:
            out["mesh"] = mesh
        if verify is not None:
            out["verify"] = {f"{c.fixed:g}": v for c, v in zip(ok, verify)}
        if tables is not None:
            out["harmonic_tables"] = {f"{c.fixed:g}": t for c, t in zip(ok, tables)}
        print(jsonout.dumps(out, indent=1))
        return not_a_success(failures)
    print(f"{case.name}: FE response curves by harmonic balance with continuation (corotational, "
          f"Omega = {lo:g}..{hi:g} rad/s), {wall:.1f} s wall")
    for c in ok:
        print("  " + describe(c))
        au = c.info.get("harmonic_audit")
        if au and au["at"] is not None:
            print(f"    harmonics: every 4th point again with {au['extra_harmonics']} more changes the amplitude by at "
                  f"most {au['max_change']:.1e} (at Omega = {au['at']['omega']:.6g} rad/s, H = {au['at']['H']})")
    for c, tabs in zip(ok, tables or []):
        for t in tabs:
            ref = t["rows"][-1]["amplitude"]
            print(f"  harmonic convergence at w0 = {c.fixed:g} m, {t['where']} (Omega = {t['omega']:.6f} rad/s; the "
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
            print(f"  mesh study at w0 = {m['fixed']:g} m: {m['error']}")
            continue
        pk = m["peak"]
        print(f"  mesh study at w0 = {m['fixed']:g} m (x{', x'.join(str(k) for k in m['factors'][1:])} elements): "
              f"matched at {m['matched']}/{m['of']} points, largest change case -> finest "
              f"{100 * m['max_change']:.3f} %, between the two finest {100 * m['max_change_last']:.4f} %"
              + (f"; peak extrapolated {1e3 * pk['amplitude']:.4f} mm at {pk['at']:.6g} rad/s" if pk else "")
              + (f"; folds extrapolated at {', '.join(f'{f:.6g}' for f in m['folds'])} rad/s" if m["folds"] else ""))
    for c, rows in zip(ok, verify or []):
        print(f"  time domain at w0 = {c.fixed:g} m (shooting at h, h/2, h/4 from the HB orbit, extrapolated in h):")
        for r in rows:
            if "error" in r:
                print(f"    Omega {r['omega']:.6f}: {r['error']}")
                continue
            order = "not resolved" if r["order"] is None else f"{r['order']:.2f}"
            print(f"    Omega {r['omega']:.6f}: HB {1e3 * r['amplitude_hb']:.5f} mm, shooting "
                  + " / ".join(f"{1e3 * a:.5f}" for a in r["amplitude_shooting"])
                  + f" mm -> {1e3 * r['extrapolated']:.5f} mm (order {order}), "
                  f"HB - extrapolated {100 * r['difference']:+.4f} %; multipliers within "
                  + ("-" if r["multiplier_difference"] is None else f"{r['multiplier_difference']:.1e}")
                  + f" ({'stable' if r['stable_hb'] else 'unstable'} / {'stable' if r['stable_shooting'] else 'unstable'})")
    if args.csv:
        print(f"  points written to {args.csv}")
    return not_a_success(failures)
