"""``gmmval fem-response``: geometrically nonlinear FE response to harmonic base motion."""
from __future__ import annotations

import numpy as np

from fem import FemSolveError
from fem.corotational.frc import FeHbSettings, case_model, orbit
from fem.transient import fem_response
from gmm.linear import linear_amplitude

from ..case import MODELS, OMEGA_RANGE, CaseError, fe_run_problem, load_case, window_shortfall
from ..cli import (UserError, add_model_argument, add_output_arguments, add_run_options, check_level, check_range,
                   not_a_success, print_json, show_progress, warn_fe_resolution)
from fem.corotational.shooting import ShootingError, fe_periodic_orbit
from ..paths import check_file, write_file
from ..runs import fe_start_state, rom_start


DESCRIPTION = ("Run the case's exudyn FE model (geometrically nonlinear, the paper's damping (13)) under ws(t) = w0 "
               "cos(Omega t) until the response of the case's point has settled to [fem] steady_tol or [fem] t_max is "
               "reached, and print the steady-state metrics over the last [fem] steady_periods periods, how the run "
               "ended, wall time and simulated time.")


def register(p) -> None:
    p.add_argument("--omega", type=float, required=True, metavar="W", help="excitation frequency Omega, rad/s")
    p.add_argument("--w0", type=float, required=True, metavar="A", help="base displacement amplitude w0, m")
    p.add_argument("--start", choices=("rest", "linear", "rom"), default="rest",
                   help="start at rest relative to the base (default), on the steady orbit of the linear "
                        "GMM model (gmm.state.linear_orbit_state, [gmm] modes modes), or on the periodic "
                        "orbit of the ROM --model found by shooting (gmm.dynamics.orbit_state)")
    add_model_argument(p, MODELS, default="LAGRANGE",
                       help="the ROM whose orbit --start rom uses ([rom] modes modes; default LAGRANGE)")
    p.add_argument("--t-max", type=float, default=None, metavar="T",
                   help="simulated time (s) after the start (default: [fem] t_max)")
    add_output_arguments(p, json="print JSON (metrics, no time history) instead of text",
                         csv="write the time history (t and every channel) to FILE")
    add_run_options(p, cache=False, executor=False)
    p.add_argument("--method", choices=("transient", "shooting", "hb"), default="transient",
                   help="transient: time integration until settled (default); shooting: the periodic orbit by "
                        "Newton-Picard shooting from the --start state (fem.corotational.shooting; the corotational "
                        "model, --start linear or rom); hb: the periodic orbit by harmonic balance (the corotational "
                        "model, fem/corotational/hb.py: exact in time, H by the energy test) with its Floquet "
                        "multipliers by Hill's method")
    p.add_argument("--harmonics", default="0", metavar="H[,H2,...]",
                   help="--method hb: the number of harmonics (default 0: chosen by the energy test); a list prints "
                        "the orbit at each H, the harmonic-convergence table")


def run(args) -> int:
    check_range("--omega", args.omega, OMEGA_RANGE)
    if args.method == "hb":
        return _harmonic_balance(args)
    case = load_case(args.case, args.overrides)
    check_level(case, args.w0)
    if args.t_max is not None:
        check_range("--t-max", args.t_max, (1e-3, 1e5, "s"))
    duration = case.fem.t_max if args.t_max is None else args.t_max
    problem = fe_run_problem(case.fem, args.omega, duration, omega_name="--omega")
    if problem:
        raise UserError(problem)
    short = window_shortfall(case.fem, args.omega, duration, "fem.t_max" if args.t_max is None else "--t-max")
    warn_fe_resolution(case, args.omega)
    check_file(args.csv, "--csv")
    init, rom_orbit = None, None
    try:
        linear_amp = float(linear_amplitude(case, args.omega, args.w0)[0])
    except CaseError:        # a topology the GMM does not support: the FE run does not need it
        linear_amp = None
    if args.start == "linear":
        init, _ = fe_start_state(case, args.omega, args.w0, None, case.gmm.modes)
    elif args.start == "rom":
        init, orbit = rom_start(case, args.model, args.omega, args.w0)
        rom_orbit = {"amplitude": orbit.amplitude, "mean": orbit.mean, "ended": orbit.ended}
    if args.method == "shooting":
        return _shoot(args, case, init, rom_orbit)
    t0 = init.t0 if init is not None else 0.0
    t_max = None if args.t_max is None else t0 + args.t_max
    try:
        res = fem_response(case, args.omega, args.w0, initial_state=init, t_max=t_max, progress=show_progress(args))
    except FemSolveError as exc:
        raise UserError(str(exc)) from None
    if args.csv:
        write_file(args.csv, lambda fh: res.frame().to_csv(fh, index=False, float_format="%.10g"))
    st = res.info["steady"]
    start = f"rom {args.model}" if args.start == "rom" else args.start
    out = {"case": case.name, "omega": res.omega, "w0": res.w0, "start": start, "ended": res.ended,
           "amplitude": res.amplitude, "mean": res.mean, "change": res.change, "periods": res.periods,
           "remaining": st["remaining"], "harmonic1": st["harmonic1"], "harmonic1_limit": st["harmonic1_limit"],
           "harmonics": {str(k): v for k, v in res.harmonics.items()}, "wall_time": res.wall_time,
           "sim_time": res.sim_time, "wall_per_sim_second": res.info["wall_per_sim_second"],
           "cpu_time": res.info["cpu_time"], "cpu_per_sim_second": res.info["cpu_per_sim_second"],
           "linear_gmm_amplitude": linear_amp, "rom_orbit": rom_orbit,
           "mesh": {k: res.info[k] for k in ("element", "elements_per_beam", "coordinates", "axial_stiffness_factor")},
           "time_step": res.info["time_step"], "spectral_radius": res.info["spectral_radius"],
           "base_motion": res.info["base_motion"], "steady_tol": st["tol"], "csv": args.csv}
    # a run too short for a second window or for the settling fit: "not settled", never NaN
    finite = {k: bool(np.isfinite(v)) for k, v in (("change", res.change), ("harmonic1", st["harmonic1"]),
                                                     ("remaining", st["remaining"]))}
    if short:
        out["not_settled"] = short
    why = {"change": f"not settled: fewer than two windows of {res.periods} periods simulated",
           "remaining": "not settled: the per-period first harmonics show no convergent trend yet",
           "harmonic1": f"not settled: {st.get('fit_periods', 'too few')} whole periods simulated, "
                        "the settling fit needs at least 4",
           "harmonic1_limit": "not settled: no extrapolated steady value (see remaining)"}
    unsettled = [] if res.ended == "converged" else [
        f"the FE run ended {res.ended} after {res.sim_time:.3g} s simulated, not settled to fem.steady_tol "
        f"{st['tol']:g}" + (f" ({short})" if short else "")]
    if args.json:
        return print_json(out, unsettled, reasons=why, indent=2)
    mesh = ", ".join(f"{k} {v}" for k, v in case.per_user_beam(res.info["elements_per_beam"]).items())
    print(f"{case.name}: FE response to ws = {res.w0:g} cos({res.omega:g} t), start {start}")
    if res.info.get("initial_accelerations") == "zero":
        print("start accelerations: zero (exudyn's from the equations of motion made Newton fail in the first steps)")
    print(f"model: {res.info['element']} ({mesh} elements, {res.info['coordinates']} coordinates), "
          f"h = {res.info['time_step']:.3g} s, rho_inf = {res.info['spectral_radius']:g}, "
          f"base motion {res.info['base_motion']}")
    print(f"ended: {res.ended} after {res.sim_time:.2f} s simulated in {res.wall_time:.1f} s wall "
          f"({res.info['wall_per_sim_second']:.2f} s per simulated second; CPU {res.info['cpu_per_sim_second']:.2f} s)")
    change = f"{res.change:.2e}" if finite["change"] else f"n/a ({why['change']})"
    if short:
        print(f"NOT SETTLED: {short}")
    span = (f"the whole run, {res.sim_time * res.omega / (2 * np.pi):.2g} of the {res.periods} periods of the "
            "steady window" if short else f"the last {res.periods} periods")
    print(f"tip (over {span}): amplitude {res.amplitude:.6e} m, mean {res.mean:+.6e} m, window change {change}")
    print("harmonics of tip (m): " + ", ".join(f"{k} Omega: {v:.3e}" for k, v in res.harmonics.items()))
    if not finite["harmonic1"]:
        print(f"settling: {why['harmonic1']} (tol {st['tol']:g})")
    elif not finite["remaining"] or not np.isfinite(st["harmonic1_limit"]):
        print(f"settling: first harmonic {st['harmonic1']:.6e} m; {why['remaining']} (tol {st['tol']:g})")
    else:
        print(f"settling: first harmonic {st['harmonic1']:.6e} m, extrapolated limit {st['harmonic1_limit']:.6e} m, "
              f"remaining {st['remaining']:.2e} (tol {st['tol']:g}), per-period multiplier {st['multiplier']:.5f}")
    if linear_amp is not None:
        print(f"linear GMM amplitude at this point: {linear_amp:.6e} m (FE/linear = {res.amplitude / linear_amp:.4f})")
    if rom_orbit is not None:
        print(f"{args.model} ROM orbit it started from: amplitude {rom_orbit['amplitude']:.6e} m, "
              f"mean {rom_orbit['mean']:+.6e} m (FE/ROM = {res.amplitude / rom_orbit['amplitude']:.4f})")
    if args.csv:
        print(f"time history written to {args.csv}")
    return not_a_success(unsettled)


def _shoot(args, case, init, rom_orbit) -> int:
    """``--method shooting``: the FE orbit by shooting from the start state, printed."""
    if case.fem.element != "corotational":
        raise UserError(f"--method shooting: the shooting solver runs the corotational model; fem.element is "
                        f"{case.fem.element!r} (add --set fem.element=corotational)")
    if init is None:
        raise UserError("--method shooting: expected --start linear or --start rom (a start on an orbit), got --start "
                        "rest")
    try:
        o = fe_periodic_orbit(case, args.omega, args.w0, init)
    except ShootingError as exc:
        raise UserError(str(exc)) from None
    mu = o.multipliers[:6]
    unstable = [] if o.stable else [f"the FE periodic orbit is UNSTABLE (largest |multiplier| {max(abs(o.multipliers)):.6f})"]
    if args.json:
        return print_json({"case": case.name, "omega": o.omega, "w0": o.w0, "amplitude": o.amplitude, "mean": o.mean,
                           "stable": o.stable, "slowest": o.slowest, "multipliers": [[m.real, m.imag] for m in mu],
                           "iterations": o.iterations, "slow_modes": o.slow_modes, "residual": o.residual,
                           "amplitude_change": o.amplitude_change, "h": o.h, "wall_time": o.wall_time,
                           "start_amplitude": o.start_amplitude, "rom_orbit": rom_orbit}, unstable, indent=1)
    mesh = ", ".join(f"{k} {v}" for k, v in case.per_user_beam(o.info["elements_per_beam"]).items())
    print(f"{case.name}: FE periodic orbit by shooting, ws = {o.w0:g} cos({o.omega:g} t), start {args.start}")
    print(f"model: corotational ({mesh} elements, {o.info['coordinates']} coordinates), h = {o.h:.6g} s "
          f"({o.steps_per_period} steps per period), rho_inf = {o.info['spectral_radius']:g}")
    print(f"orbit: amplitude {o.amplitude:.7e} m, mean {o.mean:.6e} m ({'stable' if o.stable else 'UNSTABLE'}); "
          f"the start {o.start_amplitude:.6e} m")
    print(f"Newton: {o.iterations} iterations on {o.slow_modes} slow modes, slow residual {o.residual:.1e}, last "
          f"amplitude change {o.amplitude_change:.1e}, {o.wall_time:.1f} s wall")
    print("slowest Floquet multipliers: " + ", ".join(
        f"{abs(m):.6f}" + (f" (arg {np.angle(m):+.5f})" if abs(m.imag) > 1e-12 else "") for m in mu))
    if rom_orbit is not None:
        print(f"{args.model} ROM orbit it started from: amplitude {rom_orbit['amplitude']:.6e} m "
              f"(orbit/ROM = {o.amplitude / rom_orbit['amplitude']:.4f})")
    return not_a_success(unstable)


def parse_harmonics(text: str) -> list[int]:
    """``--harmonics`` as a list of H (0: by the energy test), one line on a bad value."""
    try:
        hs = [int(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--harmonics {text}: expected an integer number of harmonics (0: by the energy test) or "
                        "a comma list of them") from None
    if not hs or any(not 0 <= h <= 40 for h in hs) or (len(hs) > 1 and 0 in hs):
        raise UserError(f"--harmonics {text}: expected integers in 1..40 (or a single 0: by the energy test)")
    return hs


def _harmonic_balance(args) -> int:
    """``--method hb``: the FE orbit by harmonic balance, or with a list of H the table of them."""
    hs = parse_harmonics(args.harmonics)
    case = load_case(args.case, args.overrides)
    check_level(case, args.w0)
    model = case_model(case)
    rows = [orbit(model, args.omega, args.w0, FeHbSettings(harmonics=h)) for h in hs]
    last = rows[-1]
    mesh = ", ".join(f"{k} {v}" for k, v in case.per_user_beam({b.name: b.n_elements for b in model.beams}).items())
    if args.json:
        def one(o):
            mu = o.multipliers[np.argsort(-np.abs(o.multipliers))] if len(o.multipliers) else o.multipliers
            return {"omega": o.omega, "w0": o.w0, "converged": o.converged, "harmonics_used": o.H,
                    "amplitude": o.amplitude, "mean": o.mean, "harmonics": o.harmonics.tolist(),
                    "stable": o.stable, "multipliers": [[float(m.real), float(m.imag)] for m in mu],
                    "max_multiplier": float(np.max(np.abs(mu))) if len(mu) else None,
                    "residual": o.residual, "wall_time": o.wall_time}
        out = {"case": case.name, "method": "hb", "mesh": case.per_user_beam({b.name: b.n_elements for b in model.beams}),
               "coordinates": int(model.mesh.n), **one(last)}
        if len(rows) > 1:
            out["table"] = [one(o) for o in rows]
        return print_json(out, _failures(last), indent=1)
    print(f"{case.name}: FE periodic orbit by harmonic balance, ws = {args.w0:g} cos({args.omega:g} t)")
    print(f"model: corotational ({mesh} elements, {model.mesh.n} coordinates)")
    if len(rows) > 1:
        ref = rows[-1].amplitude
        print(f"{'H':>3} {'amplitude (m)':>15} {'mean (m)':>15} {'vs last H':>10} {'residual':>9} {'wall (s)':>8}")
        for o in rows:
            rel = f"{o.amplitude / ref - 1:+.1e}" if o.converged and last.converged else "n/a"
            state = "" if o.converged else "  not converged"
            print(f"{o.H:>3} {o.amplitude:>15.9f} {o.mean:>15.9f} {rel:>10} {o.residual:>9.1e} {o.wall_time:>8.2f}{state}")
        return not_a_success(_failures(last))
    o = last
    if not o.converged:
        return not_a_success(_failures(o))
    mu = o.multipliers[np.argsort(-np.abs(o.multipliers))]
    print(f"orbit: amplitude {o.amplitude:.9e} m, mean {o.mean:+.6e} m ({'stable' if o.stable else 'UNSTABLE'}), "
          f"H = {o.H}, residual {o.residual:.1e} of the load, {o.wall_time:.2f} s wall")
    print("harmonics of the response point (m): " + ", ".join(f"{k} Omega: {a:.3e}" for k, a in enumerate(o.harmonics[:6])))
    print("Floquet multipliers (Hill), largest first: " + ", ".join(
        f"{abs(m):.6f}" + (f" (arg {np.angle(m):+.5f})" if abs(m.imag) > 1e-12 else "") for m in mu[:6]))
    return not_a_success(_failures(o))


def _failures(o) -> list[str]:
    """Why an HB orbit is not a success: not converged, or unstable."""
    if not o.converged:
        return [f"the FE harmonic balance did not converge at Omega = {o.omega:g} rad/s, excitation level {o.w0:g} "
                f"(H = {o.H}, residual {o.residual:.1e} of the load)"]
    if o.stable is False:
        return [f"the FE periodic orbit is UNSTABLE (largest |multiplier| {max(abs(o.multipliers)):.6f})"]
    return []
