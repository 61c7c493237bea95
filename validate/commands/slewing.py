"""``gmmval slewing``: the slewing beam on a DC-motor-driven hub, ideal vs nonideal."""
from __future__ import annotations

from ..case import load_case
from ..cli import (UserError, add_model_argument, add_output_arguments, add_run_options, make_cache, models_of,
                   print_json, show_progress)
from ..results import SLEWING_MODELS as MODELS
from ..runs import Runs
from ..slewing import convergence_study, nonlinearity_study, run_slewing, slewing_checks, slewing_metrics
from ..text import fmt


DESCRIPTION = ("Run the paper's printed ROM (a), the derived ROM (b) and the exudyn FE model of a slewing case with "
               "the ideal and the nonideal source at every gear ratio ([hub] gear_ratios), cached, and print the "
               "measures: ideal vs nonideal, ROM (b) vs FE, energy balance, and the acceptance checks with their "
               "limits.")


def register(p) -> None:
    p.add_argument("--profile", default="fast", choices=("fast", "full"),
                   help="run profile: the case's [slewing.fast] (default) or [slewing.full]")
    add_model_argument(p, MODELS, many=True, help="the models to run")
    p.add_argument("--coefficients", action="store_true",
                   help="also print the table of ROM (a) printed vs ROM (b) derived coefficients")
    p.add_argument("--convergence", action="store_true",
                   help="also run the convergence study at the first gear ratio, nonideal: ROM (b) with 1..5 "
                        "modes, FE with 8..64 elements and two steps (validate.slewing.convergence_study)")
    p.add_argument("--nonlinearity", action="store_true",
                   help="also compare ROM (b) with its linear-curvature and linear reductions at every Ng "
                        "and drive (validate.slewing.nonlinearity_study)")
    add_run_options(p, executor=False)
    add_output_arguments(p, json="print JSON (metrics, checks, coefficients) instead of text")


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    if case.slewing is None:
        raise UserError(f"{args.case}: not a slewing case (no [hub], [motor], [voltage], [slewing] tables); "
                        "expected e.g. cases/slewing_balthazar_coupled.toml")
    models = models_of(args, MODELS)
    cache = make_cache(args)
    runs = Runs(case, cache)
    res = run_slewing(case, args.profile, runs=runs, models=models, progress=show_progress(args))
    metrics, checks = slewing_metrics(res), slewing_checks(res)
    study = convergence_study(case, args.profile, runs=runs, progress=show_progress(args)) if args.convergence else None
    nonlin = (nonlinearity_study(case, args.profile, runs=runs, progress=show_progress(args), fem="fem" in models)
              if args.nonlinearity else None)
    status = 0 if all(c["ok"] is not False for c in checks) else 1
    if args.json:
        return print_json({"case": case.name, "profile": args.profile, "metrics": metrics, "checks": checks,
                           "missing": res.missing, "coefficients": res.coefficients if args.coefficients else None,
                           "convergence": study, "nonlinearity": nonlin, "cache": cache.stats.as_dict()},
                          indent=2) or status
    print(f"{case.name} [{args.profile}]: {len(res.responses)} runs "
          f"({cache.stats.hits} from cache, {cache.stats.computed} computed)")
    for k, why in res.missing.items():
        print(f"  MISSING {k}: {why}")
    print(f"\n{'gear':>5} {'model':>6} {'peak tip ideal (m)':>19} {'nonideal (m)':>13} {'d theta':>10} {'d tip':>10}"
          f"   (ideal vs nonideal: max|x_i - x_n| / max|x_i|)")
    for g in res.gear_ratios:
        for m in models:
            t = f"Ng={g:g}"
            print(f"{g:>5g} {m:>6} {fmt(metrics.get(f'peak_tip/{m}/ideal/{t}'), '.3e', '-'):>19} "
                  f"{fmt(metrics.get(f'peak_tip/{m}/nonideal/{t}'), '.3e', '-'):>13} "
                  f"{fmt(metrics.get(f'ideal_vs_nonideal/{m}/{t}/theta_rel'), '.3e', '-'):>10} "
                  f"{fmt(metrics.get(f'ideal_vs_nonideal/{m}/{t}/tip_rel'), '.3e', '-'):>10}")
    if "fem" in models and "rom_b" in models:
        print(f"\nROM (b) vs FE (FE the reference){'':4} {'theta':>10} {'theta_dot':>10} {'tip(t)':>10} {'tip peak':>10}")
        for g in res.gear_ratios:
            for d in ("ideal", "nonideal"):
                b = f"rom_b_vs_fem/{d}/Ng={g:g}/"
                print(f"  Ng={g:g} {d:<26} {fmt(metrics.get(b + 'theta_rel'), '.3e', '-'):>10} {fmt(metrics.get(b + 'theta_dot_rel'), '.3e', '-'):>10} "
                      f"{fmt(metrics.get(b + 'tip_rel'), '.3e', '-'):>10} {fmt(metrics.get(b + 'tip_peak_rel'), '.3e', '-'):>10}")
    print("\nchecks (limit):")
    for c in checks:
        flag = "n/a " if c["ok"] is None else ("ok  " if c["ok"] else "FAIL")
        print(f"  {flag} {c['name']:<48} {fmt(c['value'], '.3e', '-'):>10} <= {c['limit']:g}   {c['what']}")
    if args.coefficients and res.coefficients:
        print(f"\nROM (a) printed vs ROM (b) derived ({sum(r['agree'] for r in res.coefficients)} of "
              f"{len(res.coefficients)} agree within 2 %):")
        print(f"  {'coef':<16} {'printed':>12} {'derived':>12} {'rel diff':>10}  term")
        for r in res.coefficients:
            rd = "-" if r["rel_diff"] is None else f"{r['rel_diff']:+.3f}"
            print(f"  {r['coefficient']:<16} {r['printed']:>12.6g} {r['derived']:>12.6g} {rd:>10}  {r['term']}"
                  + ("  [agrees]" if r["agree"] else ""))
    if study:
        g = res.gear_ratios[0]
        print(f"\nconvergence, Ng={g:g} nonideal (relative change against the finest run of the same model):")
        print(f"  {'model':<6} {'modes/el':>8} {'step':>8} {'peak tip (m)':>13} {'d tip':>10} {'d q1':>10} {'d q2':>10} "
              f"{'d theta_end':>11} {'d M_root':>10} {'wall s':>7}")
        for r in study:
            size = r.get("modes", r.get("elements"))
            step = f"{r['step']:g}" if "step" in r else "-"
            print(f"  {r['model']:<6} {size:>8} {step:>8} {r['peak_tip']:>13.6e} {r['peak_tip_vs_finest']:>+10.2e} "
                  f"{r['peak_q1_vs_finest']:>+10.2e} {r['peak_q2_vs_finest']:>+10.2e} {r['theta_end_vs_finest']:>+11.2e} "
                  f"{r['peak_root_moment_vs_finest']:>+10.2e} {r['wall_time']:>7.1f}")
    if nonlin:
        print("\nnonlinear terms, ROM (b): peak tip of the full model and change when they are dropped "
              "(linear curvature: W = 0; linear: degree-2 Lagrangian with centrifugal stiffening)")
        print(f"  {'Ng':>3} {'drive':<9} {'peak tip (m)':>13} {'lin. curv. peak':>15} {'tip(t)':>10} {'linear peak':>12} {'tip(t)':>10}")
        for r in nonlin:
            print(f"  {r['gear_ratio']:>3g} {r['drive']:<9} {r['peak_tip_full']:>13.5e} {r['linear_curvature_peak_rel']:>+15.3e} "
                  f"{r['linear_curvature_tip_rel']:>10.3e} {r['linear_peak_rel']:>+12.3e} {r['linear_tip_rel']:>10.3e}")
        if "full_vs_fem_tip_rel" in nonlin[0]:
            print("  each variant against the FE, tip(t) max|x - x_FE| / max|x_FE| (peak):")
            for r in nonlin:
                print(f"  {r['gear_ratio']:>3g} {r['drive']:<9} " + "  ".join(
                    f"{v}: {r[v + '_vs_fem_tip_rel']:.2e} ({r[v + '_vs_fem_peak_rel']:+.1e})"
                    for v in ("full", "linear_curvature", "linear")))
    return status
