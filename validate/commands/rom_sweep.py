"""``gmmval rom-sweep``: frequency sweep of a reduced-order model, up and/or down, with jumps."""
from __future__ import annotations

import sys

import pandas as pd

from gmm.dynamics import frequency_credibility
from gmm.studies import rom_sweeps
from gmm.sweep import hysteresis

from ..cli import UserError, add_output_arguments, add_run_options, print_json, show_progress
from ..paths import check_file, write_file
from ..results import Provenance
from ..text import numbers
from .rom_response import add_rom_arguments, load_rom, positive


DESCRIPTION = ("Sweep Omega over [LO, HI] at fixed w0 (or, with --omega and --w0-range, w0 at fixed Omega: a "
               "force-response curve), up and/or down, carrying the periodic orbit from point to point (shooting; "
               "arclength continuation through steep stretches; time integration to the other attractor where the "
               "branch ends). Prints the amplitude and mean of v2(l2, t) per point and the jump frequencies (the fold "
               "where the followed branch ends) and hysteresis width.")


def register(p) -> None:
    add_rom_arguments(p)
    p.add_argument("--w0", type=float, metavar="A", help="base displacement amplitude w0, m (frequency sweep)")
    p.add_argument("--omega-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="frequency range, rad/s (frequency sweep, with --w0)")
    p.add_argument("--omega", type=float, metavar="W",
                   help="fixed excitation frequency, rad/s (force-response curve, with --w0-range; Fig. 7)")
    p.add_argument("--w0-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="base amplitude range, m (force-response curve, with --omega)")
    p.add_argument("--points", type=int, required=True, metavar="K", help="equally spaced values (>= 2)")
    p.add_argument("--direction", default="both", choices=("up", "down", "both"))
    p.add_argument("--method", default="hb", choices=("hb", "shooting"),
                   help="hb (default): one harmonic-balance curve through the folds, stability of every point, "
                        "exact folds (gmm.hb_continuation); shooting: the RK4 periodic orbit carried from point to "
                        "point (gmm.sweep)")
    out = p.add_mutually_exclusive_group()
    add_output_arguments(out, json="print the sweeps and the jumps as JSON", csv="write one row per point to FILE (CSV)")
    add_run_options(p, cache=False, executor=False)


def check_range(lo: float, hi: float, points: int, option: str = "--omega-range",
                unit: str = "rad/s") -> tuple[float, float]:
    """(LO, HI) of a sweep's range option, 0 < LO < HI, with 2..10000 ``--points``; else :class:`UserError`."""
    positive(option, lo)
    positive(option, hi)
    if not hi > lo:
        raise UserError(f"{option} {lo:g} {hi:g}: expected 0 < LO < HI ({unit})")
    if not 2 <= points <= 10000:
        raise UserError(f"--points {points}: expected at least 2 points (and at most 10000)")
    return lo, hi


def run_sweeps(rom, settings, w0, lo, hi, points, direction, progress, provenance, parameter="omega",
               method="shooting"):
    """Up and/or down sweeps of Omega at fixed ``w0`` (or, ``parameter="w0"``, of w0 at the fixed
    Omega passed as ``w0``) and their hysteresis loop, by shooting (:mod:`gmm.sweep`) or harmonic
    balance (:mod:`gmm.hb_continuation`, ``method="hb"``: both directions from one curve)."""
    dirs = ("up", "down") if direction == "both" else (direction,)
    res = rom_sweeps(rom, parameter, w0, lo, hi, points, dirs, method, settings, progress, provenance)
    hyst = hysteresis(res["up"], res["down"]) if direction == "both" else None
    if hyst is not None and parameter == "w0":
        # a force-response loop jumps up as w0 rises and down, at a smaller w0, as it falls: the
        # pattern hysteresis() calls "softening" for a frequency sweep
        names = {"softening": "loop", "hardening": "reversed loop"}
        hyst["character"] = names.get(hyst["character"], hyst["character"])
    return res, hyst


def _write_csv(path: str, sweeps) -> None:
    """One row per point, written whole or not at all (:func:`validate.paths.write_file`)."""
    df = pd.concat([pd.DataFrame({"direction": d, s.parameter: s.values, "amplitude": s.amplitude, "mean": s.mean,
                                  "stable": s.info["stable"], "max_slope": s.info["max_slope"],
                                  "max_floquet_modulus": s.info["max_floquet_modulus"], "how": s.info["how"]})
                    for d, s in sweeps.items()], ignore_index=True)
    write_file(path, lambda fh: df.to_csv(fh, index=False), newline="")


def run(args) -> int:
    case, rom, settings = load_rom(args)
    if args.w0_range is not None or args.omega is not None:
        if args.w0_range is None or args.omega is None or args.w0 is not None or args.omega_range is not None:
            raise UserError("a force-response curve takes --omega W and --w0-range LO HI (and neither --w0 nor "
                            "--omega-range)")
        parameter, fixed, unit = "w0", positive("--omega", args.omega), "m"
        lo, hi = check_range(*args.w0_range, args.points, "--w0-range", "m")
    else:
        if args.w0 is None or args.omega_range is None:
            raise UserError("a frequency sweep takes --w0 A and --omega-range LO HI (a force-response curve: "
                            "--omega W and --w0-range LO HI)")
        parameter, fixed, unit = "omega", positive("--w0", args.w0), "rad/s"
        lo, hi = check_range(*args.omega_range, args.points)
    check_file(args.csv, "--csv")
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model=rom.name,
                      settings={"terms": args.terms, "method": args.method})
    sweeps, hyst = run_sweeps(rom, settings, fixed, lo, hi, args.points, args.direction,
                              show_progress(args), prov, parameter, args.method)
    beyond = frequency_credibility(rom, hi if parameter == "omega" else fixed)     # the sweep's highest Omega
    warnings = sorted({w for s in sweeps.values() for w in s.warnings} | ({beyond} if beyond else set()))
    for w in warnings:
        print(f"gmmval: warning: {w}", file=sys.stderr)
    if args.json:
        credible = all(all(s.info["credible"]) for s in sweeps.values()) and not beyond
        return print_json({"case": case.name, "model": rom.name, "modes": rom.n, "terms": args.terms,
                           "method": args.method, "parameter": parameter, "w0": args.w0, "omega": args.omega,
                           "jumps": {d: list(s.jumps) for d, s in sweeps.items()}, "hysteresis": hyst,
                           "credible": credible, "credible_slope": settings.credible_slope, "warnings": warnings,
                           "sweeps": {d: s.to_dict() for d, s in sweeps.items()}})
    if args.csv:
        _write_csv(args.csv, sweeps)
        print(f"wrote {args.csv}")
    if parameter == "omega":
        print(f"{case.name}: {rom.name} with {rom.n} modes, w0 = {fixed:g} m, Omega {lo:g}..{hi:g} rad/s, "
              f"{args.points} points")
    else:
        print(f"{case.name}: {rom.name} with {rom.n} modes, force-response curve at Omega = {fixed:g} rad/s, "
              f"w0 {lo:g}..{hi:g} m, {args.points} points")
    if args.method == "hb":
        info = next(iter(sweeps.values())).info
        folds = ", ".join(f"{f['at']:.6g}" for f in info["folds"]) or "none"
        others = ", ".join(f"{b['kind']} at {b['at']:.6g}" for b in info["bifurcations"]) or "none"
        print(f"  harmonic balance, up to {info['harmonics']} harmonics (energy in the top two < "
              f"{info['energy_tol']:g}); folds of the curve at {folds} {unit}; other bifurcations: {others}")
    else:
        print("  shooting (RK4 periodic orbits carried from point to point)")
    head = "Omega (rad/s)" if parameter == "omega" else "w0 (m)"
    if not args.csv:
        for d, s in sweeps.items():
            print(f"  sweep {d}:")
            print(f"  {head:>14} {'amplitude (m)':>14} {'mean (m)':>12} {'slope':>7} {'stable':>6}  how")
            for k, v in enumerate(s.values):
                print(f"  {v:>14.5f} {s.amplitude[k]:>14.6g} {s.mean[k]:>12.4g} {s.info['max_slope'][k]:>7.3f} "
                      f"{'yes' if s.info['stable'][k] else 'NO':>6}  {s.info['how'][k]}")
    for d, s in sweeps.items():
        if s.info["jump_details"]:
            for j in s.info["jump_details"]:
                print(f"  {d}-sweep jump {j['kind']} at {'Omega' if parameter == 'omega' else 'w0'} = "
                      f"{j['at']:.6g} {unit}: amplitude "
                      f"{j['amplitude_before']:.5g} -> {j['amplitude_after']:.5g} m")
        else:
            print(f"  {d}-sweep: no jump")
    if hyst is not None:
        width = "-" if hyst["width"] is None else f"{hyst['width']:.5f} rad/s"
        if parameter == "omega":
            if hyst["jump_down"] is None and hyst["jump_up"] is None:
                print("  hysteresis: none (no jump either way)")
            else:
                print(f"  hysteresis ({hyst['character']}): jump down at {numbers(hyst['jump_down'])} rad/s, jump up "
                      f"at {numbers(hyst['jump_up'])} rad/s, width {width}")
        else:
            ups = [j["at"] for s in sweeps.values() for j in s.info["jump_details"] if j["kind"] == "up"]
            downs = [j["at"] for s in sweeps.values() for j in s.info["jump_details"] if j["kind"] == "down"]
            print(f"  force-response loop: jump up at w0 = {numbers(ups)} m, jump down at w0 = {numbers(downs)} m")
    print(f"  wall time: {sum(s.info['wall_time'] for s in sweeps.values()):.1f} s")
    if not all(all(s.info["credible"]) for s in sweeps.values()):
        print(f"  NOT CREDIBLE where slopes exceed {settings.credible_slope:g} rad (the cubic truncation of the ROM)")
    for w in warnings:
        print(f"  WARNING: {w}")
    return 0
