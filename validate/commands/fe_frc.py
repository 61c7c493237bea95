"""``gmmval fe-frc``: the FE frequency-response curve on every branch, as a report page."""
from __future__ import annotations

import math


def register(sub) -> None:
    from ..cli import add_case_arguments, add_executor_arguments

    p = sub.add_parser("fe-frc", help="the FE frequency-response curve started from every stable ROM orbit: "
                                      "FE jumps, hysteresis and peak beside every ROM's",
                       description="At each w0, FE steady states (corotational elements by default) at --points "
                                   "Omegas over --omega-range, each started from every stable orbit of LAGRANGE, "
                                   "CNDM and INDM there and run until settled (at most --t-max simulated s), a "
                                   "fine grid around the peak and a mesh/step refinement there; then the ROM-order "
                                   "study: the order-3, order-5 and exact-kinematics Lagrangian ROMs (--order-modes "
                                   "modes) against every settled FE orbit and an FE force-response curve at "
                                   "--force-omega, their errors against the largest beam slope; writes "
                                   "OUT/<case>_fe_frc/ (index.html, figures, tables, summary.json).")
    add_case_arguments(p)
    p.add_argument("--w0", default="0.0008,0.0012", metavar="A1,A2,...",
                   help="base amplitudes, m (default 0.0008,0.0012)")
    p.add_argument("--omega-range", type=float, nargs=2, default=(31.6, 32.6), metavar=("LO", "HI"),
                   help="frequency range, rad/s (default 31.6 32.6)")
    p.add_argument("--points", type=int, default=25, metavar="K", help="Omegas of the coarse grid (default 25)")
    p.add_argument("--t-max", type=float, default=400.0, metavar="T",
                   help="simulated seconds per FE run at most (default 400; a run stops once settled)")
    p.add_argument("--settle-t-max", type=float, default=2400.0, metavar="T",
                   help="a run still unsettled at --t-max runs again from its start for at most T simulated s "
                        "(default 2400; 0: not)")
    p.add_argument("--element", default="corotational", choices=("corotational", "ancf", "beam2d"),
                   help="FE element (default corotational, the fast formulation)")
    p.add_argument("--order-modes", type=int, default=None, metavar="N",
                   help="modes of the ROM-order study's ROMs (default 8; 0: no ROM-order study; with --refine-page "
                        "default the page's, and another N solves the ROM side again at the page's FE points)")
    p.add_argument("--force-omega", type=float, default=32.05, metavar="OMEGA",
                   help="Omega of the study's FE force-response curve, rad/s (default 32.05, the peak at 0.8 mm)")
    p.add_argument("--mesh-points", type=int, default=0, metavar="N",
                   help="solve the FE orbits of the N judged points of largest sensitivity |d ln A/d ln Omega| again "
                        "on 2x and 4x the elements and extrapolate (default 0: none)")
    p.add_argument("--out", default="reports", metavar="DIR", help="directory that receives <case>_fe_frc/")
    p.add_argument("--cache", metavar="DIR", help="cache directory (default $GMMVAL_CACHE or .gmmval-cache)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--judge-status", action="store_true",
                   help="compute nothing: print the judge runs (settled to 1e-4) of the points of the page in --out "
                        "that the cache holds -- what a page run in progress or interrupted has settled so far")
    p.add_argument("--refine-page", action="store_true",
                   help="compute only the FE orbits by shooting at the judged points of the page in --out and the mesh "
                        "study (--mesh-points N) at the most sensitive of them (and, with --order-modes N other than "
                        "the page's, its ROMs again at the page's FE points), the rest as the page has it, and write "
                        "that page again (its other settings are the page's)")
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
