"""``gmmval rom-response``: the steady response of a reduced-order model at one excitation."""
from __future__ import annotations

import argparse
import math
import sys

from gmm.dynamics import rom_response, settings_of
from gmm.models import NotApplicable, build_rom

from ..case import OMEGA_RANGE, ROM_MAX_MODES, W0_RANGE, level_text, load_case
from ..cli import (UserError, add_model_argument, add_output_arguments, check_level, check_modes, check_range,
                   not_a_success, print_json)
from ..results import Provenance

MODEL_CHOICES = ("CNDM", "INDM", "LAGRANGE", "LINEAR")
TERM_CHOICES = ("both", "quadratic", "cubic")


def add_rom_arguments(p) -> None:
    """--model, --modes, --terms shared by the ROM commands."""
    add_model_argument(p, MODEL_CHOICES, required=True,
                       help="CNDM / INDM: the paper's (39) with / without the nonlinear boundary and matching "
                            "terms; LAGRANGE: the energy-consistent Lagrangian model; LINEAR: the linear modal model")
    p.add_argument("--modes", type=int, default=None, metavar="N",
                   help="number of global modes (default: [rom] modes of the case, 4)")
    p.add_argument("--terms", default="both", choices=TERM_CHOICES,
                   help="nonlinear terms kept: both (default), quadratic only or cubic only (Figs. 10-12)")
    p.add_argument("--order", type=_order, default=None, metavar="{3,5,exact}",
                   help="truncation order of the LAGRANGE model: 3 (cubic forces), 5 (the inextensible "
                        "kinematics one order further, quintic forces) or exact (the exact inextensible kinematics, "
                        "energies by quadrature: the reference, slower); the same as --set rom.order=N "
                        "(default: [rom] order of the case, 3)")


def _order(text: str):
    """``--order``: 3, 5 or "exact"."""
    if text == "exact":
        return text
    if text in ("3", "5"):
        return int(text)
    raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from 3, 5, exact)")


def load_rom(args):
    """(case, rom, settings) from the parsed ROM arguments; user errors as UserError."""
    overrides = list(args.overrides or [])
    if getattr(args, "order", None) is not None and args.model != "LAGRANGE":
        raise UserError(f"--order {args.order} with --model {args.model}: only LAGRANGE has a truncation order to "
                        f"choose (3, 5 or exact); {args.model} has one (expected --model LAGRANGE, or no --order)")
    if args.terms != "both" and args.model == "LINEAR":
        raise UserError(f"--terms {args.terms} with --model LINEAR: the linear model has no nonlinear terms; "
                        "--terms applies to CNDM, INDM and LAGRANGE (of order 3 or 5)")
    if getattr(args, "order", None) is not None:        # --order is --set rom.order=N: one path, one hash
        overrides.append(f"rom.order={args.order}")
    case = load_case(args.case, overrides)
    check_modes("--modes", args.modes, ROM_MAX_MODES, "the ROMs' cubic tensors grow as n^4; 8 is the paper's largest")
    try:
        rom = build_rom(case, args.model, args.modes, args.terms)
    except NotApplicable as exc:
        raise UserError(str(exc)) from None
    return case, rom, settings_of(case)


def positive(name: str, value: float) -> float:
    """--omega / --w0 (and their ranges) within the case schema's plausible range; any other
    option positive and finite."""
    bounds = {"--omega": OMEGA_RANGE, "--w0": W0_RANGE, "--omega-range": OMEGA_RANGE, "--w0-range": W0_RANGE}
    if name in bounds:
        return check_range(name, value, bounds[name])
    if not (value > 0 and math.isfinite(value)):
        raise UserError(f"{name} {value!r}: expected a positive finite number")
    return value


DESCRIPTION = ("Periodic orbit of a reduced-order model under the base motion ws = w0 cos(Omega t) by shooting "
               "(Newton on the period map), with its Floquet multipliers; prints the amplitude (half peak-to-peak) "
               "and mean of the response point v2(l2, t), its harmonics at 0..3 x Omega, the largest slope and any "
               "credibility warning.")


def register(p) -> None:
    add_rom_arguments(p)
    p.add_argument("--omega", type=float, required=True, metavar="W", help="excitation frequency Omega, rad/s")
    p.add_argument("--w0", type=float, required=True, metavar="A", help="base displacement amplitude w0, m")
    p.add_argument("--method", default="shooting", choices=("shooting", "transient"),
                   help="shooting (default): the periodic orbit by Newton on the period map; transient: time "
                        "integration from rest until settled")
    add_output_arguments(p, json="print the full result (time history included) as JSON")


def run(args) -> int:
    positive("--omega", args.omega)
    case, rom, settings = load_rom(args)
    check_level(case, args.w0)
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model=rom.name, settings={"terms": args.terms})
    res = rom_response(rom, args.omega, args.w0, method=args.method, settings=settings, provenance=prov)
    info = res.info
    why = [] if res.ended == "converged" else [f"the {info['method']} ended {res.ended}"]
    if info["method"] == "shooting" and not info["stable"]:
        why.append(f"the periodic orbit is UNSTABLE (max |Floquet multiplier| {info['max_floquet_modulus']:.6f})")
    for w in res.warnings:
        print(f"gmmval: warning: {w}", file=sys.stderr)
    if args.json:
        return print_json(res.to_dict(), why)
    print(f"{case.name}: {rom.name} with {rom.n} modes (order {rom.info.get('order', 3)}), Omega = {res.omega:g} rad/s, "
          f"{level_text(res.w0, case.force_driven)} "
          f"({info['method']}, {info['steps_per_period']} RK4 steps/period, {res.wall_time:.2f} s)")
    point = f"{case.response.beam} tip" if case.response is not None else "v2(l2, t)"
    print(f"  response ({point}, transverse): amplitude {res.amplitude:.6g} m (half peak-to-peak), mean offset {res.mean:.6g} m "
          "(centre of the swing)")
    pc = info["poincare"]
    print(f"  Poincare section:  {len(pc)} point(s) at t = k T, last (displacement, velocity) = ({pc[-1][0]:.6g} m, "
          f"{pc[-1][1]:.6g} m/s); phase portrait = channels tip, tip_vel in --json")
    print("  harmonics (m):     " + ", ".join(f"{k} x Omega: {v:.4g}" for k, v in res.harmonics.items()))
    if info["method"] == "shooting":
        state = "stable" if info["stable"] else "UNSTABLE"
        print(f"  periodic orbit:    {res.ended}, residual {res.change:.1e}, {info['newton_iterations']} Newton "
              f"iterations, start: {info.get('start', '')}")
        print(f"  Floquet:           max |multiplier| {info['max_floquet_modulus']:.6f} ({state})")
    else:
        print(f"  time integration:  {res.ended} after {info['periods_integrated']} periods "
              f"(amplitude change {res.change:.1e})")
    verdict = "within" if info["max_slope"] <= info["credible_slope"] else "BEYOND"
    print(f"  largest slope:     {info['max_slope']:.3f} rad ({verdict} the credible {info['credible_slope']:g} rad "
          "of the truncation)")
    for w in res.warnings:
        print(f"  WARNING: {w}")
    return not_a_success(why)
