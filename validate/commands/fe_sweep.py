"""``gmmval fe-sweep``: FE steady states along Omega, each started from ROM orbits; FE bistability."""
from __future__ import annotations

from .. import jsonout

import math


def register(sub) -> None:
    from ..cli import add_case_arguments, add_executor_arguments

    p = sub.add_parser("fe-sweep", help="FE steady states at several Omega, started from each ROM's orbits: "
                                        "does the FE jump?",
                       description="At fixed w0, run the exudyn FE model at each Omega from the periodic orbit of "
                                   "each ROM in --starts (both stable orbits of a ROM inside its hysteresis zone, "
                                   "found by an up and a down sweep), print the FE amplitude each run ends on "
                                   "(and the settling fit's extrapolated limit), the ROM amplitudes at the same "
                                   "Omega with FE/ROM ratios, and whether distinct starts end on distinct FE "
                                   "orbits (bistability). FE runs are cached in the result cache with the report's.")
    add_case_arguments(p)
    p.add_argument("--w0", type=float, required=True, metavar="A", help="base displacement amplitude w0, m")
    p.add_argument("--omega-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="frequency range, rad/s (with --points)")
    p.add_argument("--points", type=int, metavar="K", help="equally spaced Omega values in --omega-range (>= 1)")
    p.add_argument("--omegas", metavar="W1,W2,...", help="explicit Omega values, rad/s (added to the range's)")
    p.add_argument("--starts", default="LAGRANGE,CNDM", metavar="M1,M2,...",
                   help="ROMs whose orbits start the FE runs: LAGRANGE, CNDM, INDM, LINEAR (default LAGRANGE,CNDM)")
    p.add_argument("--compare", default="", metavar="M1,M2,...",
                   help="further ROMs whose orbits are listed next to the FE (no FE runs from them)")
    p.add_argument("--modes", type=int, default=None, metavar="N", help="ROM modes (default [rom] modes)")
    p.add_argument("--t-max", type=float, default=20.0, metavar="T",
                   help="simulated seconds per FE run at most (default 20; a run stops earlier once settled)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print runs, ROM orbits and the verdict as JSON")
    out.add_argument("--csv", metavar="FILE", help="write the FE runs table to FILE (CSV) as well")
    p.add_argument("--cache", metavar="DIR", help="cache directory (default $GMMVAL_CACHE or .gmmval-cache)")
    p.add_argument("--no-cache", action="store_true", help="recompute every FE run, store nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_executor_arguments(p)
    p.set_defaults(func=run)


def omega_values(args) -> list[float]:
    """The Omegas of --omega-range/--points and --omegas, sorted, without duplicates."""
    import numpy as np

    from ..cli import UserError

    vals = []
    if args.omega_range is not None or args.points is not None:
        if args.omega_range is None or args.points is None:
            raise UserError("--omega-range and --points go together")
        lo, hi = args.omega_range
        if not (lo > 0 and hi >= lo and math.isfinite(hi)):
            raise UserError(f"--omega-range {lo:g} {hi:g}: expected 0 < LO <= HI (rad/s)")
        if not 1 <= args.points <= 1000:
            raise UserError(f"--points {args.points}: expected 1..1000 (each point is an FE run)")
        vals += np.linspace(lo, hi, args.points).tolist() if args.points > 1 else [lo]
    if args.omegas:
        for tok in args.omegas.split(","):
            try:
                v = float(tok)
            except ValueError:
                raise UserError(f"--omegas {args.omegas}: {tok!r} is not a number (rad/s)") from None
            if not (v > 0 and math.isfinite(v)):
                raise UserError(f"--omegas {args.omegas}: {tok!r} is not a positive frequency (rad/s)")
            from ..case import OMEGA_RANGE
            from ..cli import check_range

            check_range("--omegas", v, OMEGA_RANGE)
            vals.append(v)
    if not vals:
        raise UserError("no Omega given: use --omega-range LO HI --points K and/or --omegas W1,W2,...")
    return sorted(set(round(v, 10) for v in vals))


def verdict_text(v: dict) -> list[str]:
    """The bistability verdict in words."""
    lines = []
    for p in v["per_omega"]:
        pairs = ", ".join(f"{a * 1e3:.2f} -> {b * 1e3:.2f}" for a, b in zip(p["starts"], p["amplitudes"]))
        extra = ""
        if "closure" in p:
            extra = (f"; gap {p['gap_start'] * 1e3:.2f} -> {p['gap_end'] * 1e3:.2f} mm (closed {100 * p['closure']:.0f} %), "
                     f"heading for {p['heading_lo'] * 1e3:.1f} / {p['heading_hi'] * 1e3:.1f} mm")
        lines.append(f"  Omega {p['omega']:.4f}: start -> end (mm) {pairs} ({p['settled']}/{p['runs']} settled{extra}): "
                     f"{p['state'].upper()}")
    if v["bistable"] is True:
        lines.append("verdict: FE BISTABLE at Omega = " + ", ".join(f"{o:g}" for o in v["bistable_at"])
                     + f" (settled runs from distinct starts end > {100 * v['distinct_rel']:g} % apart): the FE curve jumps")
    elif v["bistable"] is False:
        tracked = [p["omega"] for p in v["per_omega"] if p["state"].startswith("tracks")]
        lines.append("verdict: no FE bistability at the Omegas tried: distinct starts end on, or head for, one FE orbit"
                     + (f" (at {', '.join(f'{o:g}' for o in tracked)}: inferred, the unsettled FE runs follow the "
                        "transients of a ROM with one stable orbit there)" if tracked else ""))
    else:
        lines.append("verdict: undecided (runs neither settled nor converging to each other: raise --t-max)")
    pk = v["fe_peak"]
    if pk["omega"] is not None:
        lines.append(f"largest FE amplitude among these Omegas (best-settled run per Omega): {pk['amplitude'] * 1e3:.3f} mm "
                     f"at {pk['omega']:g} rad/s (remaining {pk['remaining']:.1e})")
    return lines


def run(args) -> int:
    import pandas as pd

    from gmm.models import NotApplicable

    from ..runs import Runs
    from ..case import load_case
    from ..cli import UserError, make_cache, make_executor
    from ..paths import check_file, write_file
    from ..case import MODELS
    from ..fe_sweep import bistability, fe_sweep, rom_comparison

    case = load_case(args.case, args.overrides)
    if not (args.w0 > 0 and math.isfinite(args.w0)):
        raise UserError(f"--w0 {args.w0}: expected a positive base amplitude in m")
    if not (args.t_max > 0 and math.isfinite(args.t_max)):
        raise UserError(f"--t-max {args.t_max}: expected a positive simulated time in s")
    from ..case import ROM_MAX_MODES, W0_RANGE, fe_run_problem
    from ..cli import check_modes, check_range, warn_fe_resolution

    check_range("--w0", args.w0, W0_RANGE)
    check_modes("--modes", args.modes, ROM_MAX_MODES, "see [rom] modes")
    for om in omega_values(args):
        problem = fe_run_problem(case.fem, om, args.t_max, "--t-max", "Omega", require_window=True)
        if problem:
            raise UserError(problem)
    warn_fe_resolution(case, max(omega_values(args)))
    starts = [s.strip().upper() for s in args.starts.split(",") if s.strip()]
    bad = [s for s in starts if s not in MODELS]
    if bad or not starts:
        raise UserError(f"--starts {args.starts}: expected a comma list of {', '.join(MODELS)}")
    check_file(args.csv, "--csv")
    compare = [s.strip().upper() for s in args.compare.split(",") if s.strip()]
    bad = [s for s in compare if s not in MODELS]
    if bad:
        raise UserError(f"--compare {args.compare}: expected a comma list of {', '.join(MODELS)}")
    omegas = omega_values(args)
    cache = make_cache(args)
    try:
        with make_executor(args) as executor:
            runs, roms = fe_sweep(case, args.w0, omegas, starts, n_modes=args.modes, t_max=args.t_max,
                                  runs=Runs(case, cache), progress=not args.no_progress, compare=compare,
                                  executor=executor)
    except NotApplicable as exc:
        raise UserError(f"--starts {args.starts}: {exc}") from None
    verdict = bistability(runs, roms=roms)
    comp = rom_comparison(runs, roms)
    if args.csv:
        write_file(args.csv, lambda fh: runs.to_csv(fh, index=False, float_format="%.10g"), newline="")
    if args.json:
        out = {"case": case.name, "w0": args.w0, "omegas": omegas, "starts": starts, "t_max": args.t_max,
               "runs": runs.to_dict(orient="records"), "rom": comp.to_dict(orient="records"),
               "verdict": verdict, "cache": cache.stats.as_dict()}
        print(jsonout.dumps(out, indent=2))
        return 0
    pd.set_option("display.width", 200)
    pd.set_option("display.max_columns", 30)
    print(f"{case.name}: FE steady states at w0 = {args.w0:g} m, started from the orbits of {', '.join(starts)}"
          f" (t_max {args.t_max:g} s per run)")
    t = runs.copy()
    for c in ("start_amplitude", "fe_amplitude", "fe_limit", "fe_mean", "start_mean"):
        t[c] = t[c] * 1e3
    t = t.rename(columns={"start_amplitude": "start_mm", "fe_amplitude": "fe_mm", "fe_limit": "fe_limit_mm",
                          "fe_mean": "fe_mean_mm", "start_mean": "start_mean_mm"})
    if "LAGRANGE_transient" in t:
        t["LAGRANGE_transient_mm"] = t["LAGRANGE_transient"] * 1e3
    cols = ["omega", "start_model", "start_branch", "start_mm", "fe_mm", "LAGRANGE_transient_mm", "fe_limit_mm",
            "fe_mean_mm", "remaining", "multiplier", "fit_residual", "ended", "sim_time", "wall_time"]
    cols = [c for c in cols if c in t]
    print(t[cols].to_string(index=False, float_format=lambda x: f"{x:.5g}"))
    print("(fe_mm: FE amplitude over the run's last [fem] steady_periods periods; LAGRANGE_transient_mm: the "
          "LAGRANGE ROM integrated from the same start for the same time, same window; fe_limit_mm: the "
          "settling fit's extrapolation, unreliable far from the orbit)")
    print("\nROM orbits at the same Omega (mm) and FE/ROM ratios (fe: the best-settled FE run at that Omega; "
          "fe_from_start / start_ratio: the run started from this orbit):")
    c = comp.copy()
    for k in ("amplitude", "mean", "fe_from_start", "fe_amplitude"):
        c[k] = c[k] * 1e3
    print(c.to_string(index=False, float_format=lambda x: f"{x:.5g}"))
    print()
    print("\n".join(verdict_text(verdict)))
    st = cache.stats.as_dict()
    print(f"cache: {st['hits']} FE runs read, {st['computed']} computed")
    failed = runs["ended"].astype(str).str.startswith("failed")
    if failed.any():
        print(f"{int(failed.sum())} of {len(runs)} FE runs failed (column ended; not cached, rerun to retry)")
    if args.csv:
        print(f"FE runs table written to {args.csv}")
    return 0
