"""``gmmval bench``: wall time of the reference ROM sweep by harmonic balance and by shooting, with
their agreement, and of one HB residual; with ``--fe`` the cost of the FE formulations; with
``--workers N`` (or ``--scheduler``) the wall time of a fixed FE sweep serially and on the cluster."""
from __future__ import annotations

import os
import time
import timeit
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from fem.corotational.frc import case_model, orbit, response_curve
from fem.corotational.hb import FeHbSystem
from fem.modal import fem_modal
from fem.transient import fem_response
from gmm import hb
from gmm.dynamics import rom_response, settings_of
from gmm.models import build_rom

from ..cache import Cache
from ..case import fe_run_problem, load_case
from ..cli import UserError, add_model_argument, add_output_arguments, add_run_options, make_executor, print_json
from ..continuation import Factor
from ..executor import Executor, Failed, available_cores
from fem.corotational.shooting import fe_periodic_orbit
from ..runs import Runs, rom_start
from ..text import numbers
from .rom_sweep import run_sweeps

#: the reference sweep (up and down) and its wall-time targets: by shooting, by HB, by HB with 8 modes
BENCH = {"modes": 4, "lo": 31.5, "hi": 33.5, "points": 100, "w0": 0.0008, "target_s": 60.0,
         "hb_target_s": 1.0, "hb_modes_large": 8, "hb_large_target_s": 3.0, "order5_ratio_max": 3.0}
#: the FE benchmark: one nonlinear steady point of the paper (Fig. 6) for a fixed simulated time
FE_BENCH = {"omega": 32.34, "w0": 0.0008, "sim_s": 2.0, "start": "LAGRANGE"}
#: the FE formulations timed by ``bench --fe``, each at its matched accuracy at the FE_BENCH point (steady amplitude
#: within 0.1 % of its own with twice the elements and half the step): ANCF and Beam2D at their defaults (16 cubic, 320
#: linear elements per 0.3 m), corotational at 8 per 0.3 m (its default 16 serve the larger amplitudes at Omega = 32.0)
FE_FORMULATIONS = {"ancf": {}, "beam2d": {}, "corotational": {"element_length": 0.3 / 8}}
#: the FE harmonic balance of ``bench --fe``: the T-beam's FE curves at two amplitudes (through every fold
#: of the 1.2 mm curve) on two processes, and one point at the 0.8 mm peak by HB, shooting and the transient
FE_HB_BENCH = {"w0s": (0.0008, 0.0012), "range": (31.6, 32.6), "omega": 32.05, "w0": 0.0008, "start": "LAGRANGE",
               "frc_target_s": 60.0, "point_ratio_target": 100.0}
#: the name of the FE harmonic-balance block in ``--fe-elements``
FE_HB = "hb"
#: the FE sweep of ``bench --workers N``: the corotational model at its matched-accuracy mesh, every run
#: exactly ``sim_s`` simulated seconds (steady_tol below round-off: the same work however it is split)
SWEEP_BENCH = {"w0": 0.0008, "omegas": (31.9, 32.0, 32.1, 32.2, 32.3, 32.4), "start": "LAGRANGE", "sim_s": 20.0,
               "fem": {"element": "corotational", "element_length": 0.3 / 8, "steady_tol": 1e-12},
               "target_ratio": 1.8}


#: bench declares its own, optional CASE
CASE = False
DESCRIPTION = ("Time a 4-mode up-and-down frequency sweep of 100 points over 31.5..33.5 rad/s at w0 = 0.0008 m on the "
               "shipped chen2022 case by harmonic balance (target: 1 s) and by shooting (target: under 60 s) side by "
               "side, with their ratio and agreement (amplitudes, jumps, stability verdicts at every point); the same "
               "sweep by harmonic balance with 8 modes (target: 3 s); the time of one HB residual by DFT matrices, "
               "numpy FFTs and exact convolution (CNDM unless --model). With --fe, time the FE side instead "
               "(--fe-elements): the modal analysis at the matched-accuracy mesh and --t-max simulated seconds of "
               "the nonlinear transient at Omega = 32.34 rad/s, w0 = 0.0008 m started on the LAGRANGE orbit, for each "
               "of the ANCF, Beam2D and corotational formulations (wall and CPU seconds per simulated second and the "
               "CPU ratios to the corotational model), and the corotational model's harmonic balance: the T-beam's FE "
               "response curves at 0.8 and 1.2 mm on two processes (target 60 s wall) and one point at the peak by "
               "HB, shooting and the transient (target: HB 100 x cheaper than shooting).")


def register(p) -> None:
    p.add_argument("case", metavar="CASE", nargs="?", default=None,
                   help="case file (default: the shipped cases/tbeam_chen2022.toml)")
    add_model_argument(p, ("CNDM", "INDM", "LAGRANGE", "LINEAR"), default="CNDM",
                       help="the ROM whose sweep is timed (default CNDM)")
    p.add_argument("--fe", action="store_true", help="time the FE modal analysis and transient instead")
    p.add_argument("--t-max", type=float, default=None, metavar="T",
                   help=f"simulated seconds of each timed FE transient (default {FE_BENCH['sim_s']:g} with --fe, "
                        f"{SWEEP_BENCH['sim_s']:g} for each of the {len(SWEEP_BENCH['omegas'])} runs of the sweep timed "
                        "with --workers / --scheduler)")
    p.add_argument("--fe-elements", default=",".join((*FE_FORMULATIONS, FE_HB)), metavar="LIST",
                   help="FE formulations to time, comma separated (default: all of "
                        f"{', '.join(FE_FORMULATIONS)}, each at its matched-accuracy mesh, and {FE_HB}: the "
                        "corotational model's harmonic balance, its response curves and one point against "
                        "shooting and the transient)")
    add_run_options(p, cache=False, progress=False)
    add_output_arguments(p, json="print the timings as JSON instead of text")
    p.set_defaults(overrides=[])


def _loadavg():
    """1-minute load average (other work on the machine slows the wall time), None if unknown."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None


def run(args) -> int:
    case = load_case(args.case or str(Path(__file__).resolve().parents[2] / "cases" / "tbeam_chen2022.toml"),
                     args.overrides)
    if args.workers is not None or args.scheduler:
        if args.fe:
            raise UserError("bench: --fe and --workers/--scheduler: expected one of them (the FE cost per "
                            "formulation, or the FE sweep serially and on a cluster)")
        return _run_sweep(case, args)
    if args.fe:
        return _run_fe(case, args)
    model = args.model
    t0 = time.perf_counter()
    rom = build_rom(case, model, BENCH["modes"])
    t_build = time.perf_counter() - t0
    settings = settings_of(case)
    # warm-up (JIT compilation or cache load) outside the timed sweeps
    rom_response(rom, BENCH["lo"], BENCH["w0"], settings=settings)
    hb.monodromy(rom, hb.solve(rom, BENCH["lo"], BENCH["w0"], with_stability=False))
    load = _loadavg()
    runs = {method: _timed_sweeps(rom, settings, method) for method in ("hb", "shooting")}
    sweeps, hyst, wall, cpu = runs["shooting"]
    hb_sweeps_, hb_hyst, hb_wall, hb_cpu = runs["hb"]
    out = {"case": case.name, "model": model, "modes": rom.n, "points": BENCH["points"], "w0": BENCH["w0"],
           "omega_range": [BENCH["lo"], BENCH["hi"]], "directions": ["up", "down"], "wall_time_s": wall,
           "cpu_time_s": cpu, "load_average_1min": load, "hysteresis": hyst,
           "build_time_s": t_build, "target_s": BENCH["target_s"], "within_target": wall < BENCH["target_s"],
           "jumps": _jumps(sweeps), "note": "", "steps_per_period": settings.steps_per_period,
           "hb": {"wall_time_s": hb_wall, "cpu_time_s": hb_cpu, "target_s": BENCH["hb_target_s"],
                  "within_target": hb_wall <= BENCH["hb_target_s"], "hysteresis": hb_hyst, "jumps": _jumps(hb_sweeps_),
                  "harmonics": hb_sweeps_["up"].info["harmonics"],
                  "folds": [f["at"] for f in hb_sweeps_["up"].info["folds"]]},
           "speedup": wall / hb_wall, "agreement": _agreement(hb_sweeps_, sweeps),
           "hb_large": _large_hb(case, model, settings), "hb_order": _order_hb(case, settings),
           "residual_us": _residual_timing(rom, hb_sweeps_["up"].info["harmonics"])}
    if args.json:
        return print_json(out)
    _print(out, hyst, hb_hyst)
    return 0


def _timed_sweeps(rom, settings, method: str = "hb"):
    """The reference sweep up and down (:data:`BENCH`) by ``method``: (sweeps, hysteresis, wall s, CPU s)."""
    t0, c0 = time.perf_counter(), time.process_time()
    sweeps, hyst = run_sweeps(rom, settings, BENCH["w0"], BENCH["lo"], BENCH["hi"], BENCH["points"], "both", False,
                              None, method=method)
    return sweeps, hyst, time.perf_counter() - t0, time.process_time() - c0


def _jumps(sweeps) -> dict:
    return {d: list(s.jumps) for d, s in sweeps.items()}


def _agreement(hb_sweeps, sh_sweeps) -> dict:
    """HB vs shooting at every point of both sweeps: largest relative amplitude difference on the
    points both call stable, how many stability verdicts agree, jump differences."""
    amp, same, total, dj = 0.0, 0, 0, []
    for d, s in sh_sweeps.items():
        h = hb_sweeps[d]
        k = min(len(h.values), len(s.values))
        st_h, st_s = np.array(h.info["stable"][:k]), np.array(s.info["stable"][:k])
        both = st_h & st_s
        if both.any():
            amp = max(amp, float(np.max(np.abs(h.amplitude[:k][both] / s.amplitude[:k][both] - 1))))
        same += int(np.sum(st_h == st_s))
        total += max(len(h.values), len(s.values))
        if len(h.jumps) == len(s.jumps):
            dj += [abs(a - b) for a, b in zip(h.jumps, s.jumps)]
        else:
            dj.append(float("inf"))
    return {"max_amplitude_rel_diff_stable": amp, "verdicts_identical": same, "points": total,
            "max_jump_diff": max(dj) if dj else 0.0}


def _large_hb(case, model, settings) -> dict:
    """The reference sweep by HB with more modes (the ROM build and warm-up untimed)."""
    n = BENCH["hb_modes_large"]
    rom = build_rom(case, model, n)
    hb.monodromy(rom, hb.solve(rom, BENCH["lo"], BENCH["w0"], with_stability=False))
    sweeps, hyst, wall, cpu = _timed_sweeps(rom, settings)
    return {"modes": n, "wall_time_s": wall, "cpu_time_s": cpu,
            "target_s": BENCH["hb_large_target_s"], "within_target": wall <= BENCH["hb_large_target_s"],
            "jumps": _jumps(sweeps), "hysteresis": hyst, "harmonics": sweeps["up"].info["harmonics"]}


def _order_hb(case, settings) -> dict:
    """The reference sweep by HB with the LAGRANGE model at order 3 and at order 5 (4 modes; the
    ROM builds and warm-ups untimed): the cost of the fifth-order terms (target: <= 3 x)."""
    out = {}
    for order in (3, 5):
        rom = build_rom(case, "LAGRANGE", BENCH["modes"], order=order)
        hb.monodromy(rom, hb.solve(rom, BENCH["lo"], BENCH["w0"], with_stability=False))
        sweeps, _, wall, cpu = _timed_sweeps(rom, settings)
        out[str(order)] = {"wall_time_s": wall, "cpu_time_s": cpu, "jumps": _jumps(sweeps),
                           "harmonics": sweeps["up"].info["harmonics"]}
    ratio = out["5"]["cpu_time_s"] / out["3"]["cpu_time_s"]
    out.update(ratio=ratio, ratio_max=BENCH["order5_ratio_max"], within_target=ratio <= BENCH["order5_ratio_max"])
    return out


def _residual_timing(rom, H: int, repeat: int = 200) -> dict:
    """Microseconds per HB residual at H harmonics: AFT by the DFT matrices (what gmm.hb uses), AFT
    by numpy's FFTs, and the exact harmonic convolution (all three equal to round-off)."""
    c = hb.linear_coefficients(rom, BENCH["lo"], BENCH["w0"], H)
    c[3:] = 1e-4 * np.random.default_rng(0).normal(size=c[3:].shape)
    sysm = hb.system(rom, H)
    fns = {"aft_dft_matrices": lambda: sysm.evaluate(c, 32.1, BENCH["w0"], jacobian=False),
           "aft_numpy_fft": lambda: hb.residual_fft(rom, c, 32.1, BENCH["w0"]),
           "exact_convolution": lambda: hb.residual_convolution(rom, c, 32.1, BENCH["w0"])}
    out = {"harmonics": H, "modes": rom.n}
    for name, f in fns.items():
        k = repeat if name != "exact_convolution" else max(repeat // 10, 1)
        f()
        t0 = time.perf_counter()
        for _ in range(k):
            f()
        out[name] = 1e6 * (time.perf_counter() - t0) / k
    return out


def _print(out, hyst, hb_hyst) -> None:
    h, ag, big, res = out["hb"], out["agreement"], out["hb_large"], out["residual_us"]
    print(f"bench: {out['model']} {out['modes']} modes, {out['points']}-point sweep up and down over "
          f"{out['omega_range'][0]}..{out['omega_range'][1]} rad/s at w0 = {out['w0']} m; ROM build "
          f"{out['build_time_s']:.2f} s; load average {out['load_average_1min']} at the start")
    print(f"  {'':28}{'harmonic balance':>18}{'shooting':>14}")
    print(f"  {'wall time (s)':28}{h['wall_time_s']:>18.2f}{out['wall_time_s']:>14.2f}   "
          f"ratio {out['speedup']:.1f}")
    print(f"  {'CPU time (s)':28}{h['cpu_time_s']:>18.2f}{out['cpu_time_s']:>14.2f}")
    t_hb = f"<= {h['target_s']:g} " + ("met" if h["within_target"] else "NOT met")
    t_sh = f"< {out['target_s']:g} " + ("met" if out["within_target"] else "NOT met")
    print(f"  {'target (s)':28}{t_hb:>18}{t_sh:>14}")
    for d in ("up", "down"):
        print(f"  {d + '-sweep jumps (rad/s)':28}{numbers(h['jumps'][d], '.6f'):>18}"
              f"{numbers(out['jumps'][d], '.6f'):>14}")
    for name, hy in (("harmonic balance", hb_hyst), ("shooting", hyst)):
        width = "-" if hy["width"] is None else f"{hy['width']:.5f} rad/s"
        print(f"  hysteresis by {name} ({hy['character']}): width {width}")
    print(f"  agreement: |amplitude HB / shooting - 1| <= {ag['max_amplitude_rel_diff_stable']:.1e} on stable points; "
          f"stability verdicts identical at {ag['verdicts_identical']}/{ag['points']} points; jumps within "
          f"{ag['max_jump_diff']:.1e} rad/s; HB with up to {h['harmonics']} harmonics")
    print(f"  {big['modes']} modes by harmonic balance: {big['wall_time_s']:.2f} s wall, {big['cpu_time_s']:.2f} s CPU "
          f"(target <= {big['target_s']:g} s: {'met' if big['within_target'] else 'NOT met'}); jumps up "
          f"{numbers(big['jumps']['up'])}, down {numbers(big['jumps']['down'])}; up to {big['harmonics']} harmonics")
    o = out["hb_order"]
    print(f"  LAGRANGE order 3 / order 5 by harmonic balance ({out['modes']} modes): {o['3']['cpu_time_s']:.2f} / "
          f"{o['5']['cpu_time_s']:.2f} s CPU ({o['3']['wall_time_s']:.2f} / {o['5']['wall_time_s']:.2f} s wall), "
          f"ratio {o['ratio']:.2f} (target <= {o['ratio_max']:g}: {'met' if o['within_target'] else 'NOT met'}); "
          f"jumps up {numbers(o['3']['jumps']['up'])} / {numbers(o['5']['jumps']['up'])}")
    print(f"  one HB residual ({res['modes']} modes, H = {res['harmonics']}): AFT by DFT matrices "
          f"{res['aft_dft_matrices']:.0f} us, AFT by numpy FFT {res['aft_numpy_fft']:.0f} us, exact convolution "
          f"{res['exact_convolution']:.0f} us")


def _sim_seconds(args, default: float) -> float:
    """``--t-max`` (``default`` without it), a positive simulated time."""
    sim = default if args.t_max is None else args.t_max
    if not (sim > 0 and np.isfinite(sim)):
        raise UserError(f"bench: --t-max {sim}: expected a positive simulated time in s")
    return sim


def _time_formulation(case, element: str, state, sim_s: float) -> dict:
    """Modal analysis and ``sim_s`` simulated seconds of the transient of one formulation."""
    om, w0 = FE_BENCH["omega"], FE_BENCH["w0"]
    kw = {"element": element, **FE_FORMULATIONS.get(element, {})}
    # CPU time of the solving thread (every formulation solves on one): BLAS threads left spinning by an
    # earlier LAPACK call (the ROM's shooting, a modal analysis) would count in the process's clock
    t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    # steady_periods beyond the run: the steady-state check cannot stop it early
    fe = fem_response(case, om, w0, initial_state=state, t_max=state.t0 + sim_s,
                      steady_periods=int(sim_s * om / (2 * np.pi)) + 2, **kw)
    wall, cpu, pcpu = time.perf_counter() - t0, time.thread_time() - c0, time.process_time() - p0
    t0, c0 = time.perf_counter(), time.process_time()
    modal = fem_modal(case, **kw)
    modal_wall, modal_cpu = time.perf_counter() - t0, time.process_time() - c0     # LAPACK may use threads
    sim = float(fe.t[-1] - fe.t[0])
    return {"element": element, "modal_wall_s": modal_wall, "modal_cpu_s": modal_cpu,
            "modal_coordinates": modal.info.get("coordinates"), "omega_1": float(modal.omega[0]),
            "transient_sim_s": sim, "transient_wall_s": wall, "transient_cpu_s": cpu,
            "wall_per_sim_s": wall / sim, "cpu_per_sim_s": cpu / sim, "process_cpu_per_sim_s": pcpu / sim,
            "time_step": fe.info.get("time_step"), "elements_per_beam": fe.info.get("elements_per_beam"),
            "coordinates": fe.info.get("coordinates"),
            "tip_first_harmonic": float(fe.info["steady"]["harmonic1"]) if fe.info.get("steady") else None}


def _run_fe(case, args) -> int:
    """Time the FE side: per formulation of ``--fe-elements`` the modal analysis and ``--t-max``
    simulated seconds of the transient from the same ROM orbit, and their CPU cost ratios."""
    sim = _sim_seconds(args, FE_BENCH["sim_s"])
    elements = [e.strip() for e in args.fe_elements.split(",") if e.strip()]
    bad = [e for e in elements if e not in (*FE_FORMULATIONS, FE_HB)]
    if bad or not elements:
        raise UserError(f"bench: --fe-elements {args.fe_elements}: expected a comma-separated list of "
                        f"{', '.join((*FE_FORMULATIONS, FE_HB))}")
    with_hb = FE_HB in elements
    elements = [e for e in elements if e != FE_HB]
    om, w0 = FE_BENCH["omega"], FE_BENCH["w0"]
    state, _ = rom_start(case, FE_BENCH["start"], om, w0)
    if "corotational" in elements:          # compile (or load the numba cache) outside the timing
        _time_formulation(case, "corotational", state, 0.01)
    load = _loadavg()
    runs = {e: _time_formulation(case, e, state, sim) for e in elements}
    # the top-level keys describe the case's own element (else the first timed)
    main = case.fem.element if case.fem.element in runs else (elements[0] if elements else None)
    ratios = {f"{a}/{b}": runs[a]["cpu_per_sim_s"] / runs[b]["cpu_per_sim_s"]
              for a in runs for b in runs if a != b and b == "corotational"}
    out = {"case": case.name, "fe": True, "omega": om, "w0": w0, "start": FE_BENCH["start"],
           **({k: runs[main][k] for k in ("modal_wall_s", "modal_cpu_s", "modal_coordinates", "transient_sim_s",
                                          "transient_wall_s", "transient_cpu_s", "wall_per_sim_s", "cpu_per_sim_s",
                                          "time_step", "elements_per_beam")} if main else {}),
           "element": main, "formulations": runs, "cpu_ratios": ratios, "load_average_1min": load,
           "fe_hb": _fe_hb(case) if with_hb else None}
    if args.json:
        return print_json(out)
    print(f"bench --fe: {case.name}; load average {load} at the start")
    if runs:
        print(f"  transient at Omega = {om} rad/s, w0 = {w0} m from the {FE_BENCH['start']} orbit, "
              f"{sim:g} s simulated")
        print(f"  {'element':<13} {'mesh':<26} {'coords':>6} {'h (s)':>9} {'modal CPU s':>11} "
              f"{'CPU s / sim s':>13} {'wall s / sim s':>14}   (CPU: the solving thread)")
    for e, r in runs.items():
        mesh = " ".join(str(v) for v in (r["elements_per_beam"] or {}).values())
        print(f"  {e:<13} {mesh:<26} {r['coordinates'] or '':>6} {r['time_step']:>9.3g} {r['modal_cpu_s']:>11.2f} "
              f"{r['cpu_per_sim_s']:>13.3f} {r['wall_per_sim_s']:>14.3f}")
    for k, v in ratios.items():
        print(f"  CPU cost ratio {k}: {v:.1f}")
    h = out["fe_hb"]
    if h is None:
        return 0
    b = FE_HB_BENCH
    print(f"  FE harmonic balance (corotational, case mesh): the curves at w0 = "
          f"{', '.join(f'{w:g}' for w in b['w0s'])} m over {b['range'][0]:g}..{b['range'][1]:g} rad/s on two "
          f"processes in {h['frc_wall_s']:.1f} s wall (target {b['frc_target_s']:g} s; "
          + ", ".join(f"{c['w0']:g} m: {c['points']} points, {c['folds']} folds, {c['wall_s']:.1f} s" for c in h["curves"])
          + ")")
    print(f"  one point at Omega = {b['omega']:g} rad/s, w0 = {b['w0']:g} m: HB {h['point_hb_cpu_s']:.2f} CPU s on the "
          f"curve ({h['point_hb_solve_cpu_s']:.2f} s solved alone from the linear orbit), shooting "
          f"{h['point_shooting_cpu_s']:.1f} s, transient {h['point_transient_cpu_s']:.1f} s (both from the "
          f"{b['start']} orbit; the transient {h['transient_ended']}); shooting / HB {h['ratio_shooting']:.0f} x "
          f"(target {b['point_ratio_target']:g} x), transient / HB {h['ratio_transient']:.0f} x")
    print(f"  dR/dx there (H = {h['H']}) factored by node blocks in {1e3 * h['factor_block_cpu_s']:.1f} CPU ms, by "
          f"SuperLU in {1e3 * h['factor_superlu_cpu_s']:.1f} ms: {h['factor_superlu_cpu_s'] / h['factor_block_cpu_s']:.1f} x")
    return 0


def _hb_curve(args):
    """One FE curve, timed in this process (CPU of this process, one BLAS thread)."""
    path, w0, lo, hi = args
    t, cpu = time.perf_counter(), time.process_time()
    with threadpool_limits(1):              # as the executor's workers run it (two share the cores)
        c = response_curve(case_model(load_case(path)), "omega", w0, (lo, hi))
    return {"w0": w0, "points": int(len(c.values)), "folds": len(c.folds), "complete": c.complete,
            "wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - cpu,
            "peak": c.peak, "fold_at": [f["at"] for f in c.folds]}


def _fe_hb(case) -> dict:
    """The FE harmonic-balance block of ``bench --fe`` (:data:`FE_HB_BENCH`)."""
    b = FE_HB_BENCH
    _hb_curve((str(case.path), b["w0s"][0], b["range"][0], b["range"][0] + 0.01))     # compile outside the timing
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as pool:
        curves = list(pool.map(_hb_curve, [(str(case.path), w, *b["range"]) for w in b["w0s"]]))
    frc_wall = time.perf_counter() - t0
    per_point = curves[0]["cpu_s"] / max(curves[0]["points"], 1)
    model = case_model(case)
    init, _ = rom_start(case, b["start"], b["omega"], b["w0"])
    with threadpool_limits(1):              # every point timed as the curves are: one thread, its CPU
        cpu = time.process_time()
        o = orbit(model, b["omega"], b["w0"])
        solve_cpu = time.process_time() - cpu
        system = FeHbSystem(model, o.H)
        J = system.evaluate(system.unknowns(o.c), b["omega"], b["w0"]).J
        factor_cpu = {name: min(timeit.repeat(f, timer=time.process_time, number=1, repeat=5)) for name, f in
                      (("block", lambda: Factor(J)), ("superlu", lambda: Factor(sp.csc_matrix(J))))}  # a copy: no plan
        cpu = time.process_time()
        sh = fe_periodic_orbit(case, b["omega"], b["w0"], init)
        shoot_cpu = time.process_time() - cpu
        tr = fem_response(case, b["omega"], b["w0"], initial_state=init, element="corotational")
    return {"curves": curves, "frc_wall_s": frc_wall, "point_hb_cpu_s": per_point, "point_hb_solve_cpu_s": solve_cpu,
            "point_hb_amplitude": o.amplitude, "point_shooting_cpu_s": shoot_cpu,
            "point_shooting_amplitude": sh.amplitude, "point_transient_cpu_s": tr.info["cpu_time"],
            "point_transient_amplitude": tr.amplitude, "transient_ended": tr.ended,
            "factor_block_cpu_s": factor_cpu["block"], "factor_superlu_cpu_s": factor_cpu["superlu"], "H": o.H,
            "ratio_shooting": shoot_cpu / per_point, "ratio_transient": tr.info["cpu_time"] / per_point}


def _warm(case, state) -> None:
    """A few steps of the sweep's FE model: imports and compiled kernels loaded before the timing."""
    fem_response(case, SWEEP_BENCH["omegas"][0], SWEEP_BENCH["w0"], initial_state=state, t_max=state.t0 + 0.01,
                 **{k: v for k, v in SWEEP_BENCH["fem"].items() if k != "steady_tol"})


def _run_sweep(case, args) -> int:
    """The SWEEP_BENCH FE runs computed serially in this process, then on the executor of
    ``--workers`` / ``--scheduler`` (started and warmed outside the timing), through the one executor layer with the
    cache off; the wall times, their ratio and whether the results agree bit for bit."""
    executor = make_executor(args)           # bad --workers / --scheduler: said before any run
    if not executor.distributed:
        raise UserError("bench: expected --workers N or --scheduler ADDRESS")
    sim = _sim_seconds(args, SWEEP_BENCH["sim_s"])
    for om in SWEEP_BENCH["omegas"]:
        problem = fe_run_problem(case.fem, om, sim, "--t-max", "Omega", require_window=True)
        if problem:
            raise UserError(f"bench: {problem}")
    w0, progress = SWEEP_BENCH["w0"], not args.json
    cache = Cache(enabled=False)                  # every run computed, both times
    runs = Runs(case, cache)
    jobs, state = [], None
    for om in SWEEP_BENCH["omegas"]:
        init, orbit = rom_start(case, SWEEP_BENCH["start"], om, w0)
        state = init if state is None else state
        jobs.append(runs.fe_job(om, w0, orbit, sim, overrides=dict(SWEEP_BENCH["fem"])))
    warm = partial(_warm, case, state)
    serial = Executor(progress=progress)
    serial.warm(warm)
    load = {"start": _loadavg()}
    t0 = time.perf_counter()
    ref = serial.run(cache, jobs, desc="FE sweep, serial")
    t_serial = time.perf_counter() - t0
    with executor as ex:
        t0 = time.perf_counter()
        client = ex.client()
        ex.warm(warm)
        t_start = time.perf_counter() - t0
        threads = int(sum(client.nthreads().values()))
        load["parallel_start"] = _loadavg()
        t0 = time.perf_counter()
        par = ex.run(cache, jobs, desc=f"FE sweep, {threads} workers")
        t_par = time.perf_counter() - t0
        where = ex.describe()
    load["end"] = _loadavg()
    failed = [o.error for o in ref + par if isinstance(o, Failed)]
    if failed:
        raise UserError(f"bench: {len(failed)} FE runs failed: {failed[0]}")
    same = all(np.array_equal(a.t, b.t) and all(np.array_equal(a.channels[c], b.channels[c]) for c in a.channels)
               for a, b in zip(ref, par))
    ratio = t_serial / t_par
    target = SWEEP_BENCH["target_ratio"]
    out = {"case": case.name, "executor": where, "workers": threads, "runs": len(jobs),
           "omegas": list(SWEEP_BENCH["omegas"]), "w0": w0, "start": SWEEP_BENCH["start"], "sim_s_per_run": sim,
           "fem": SWEEP_BENCH["fem"], "serial_wall_s": t_serial, "parallel_wall_s": t_par, "ratio": ratio,
           "cluster_start_and_warm_s": t_start, "run_wall_s_serial": [r.wall_time for r in ref],
           "run_wall_s_parallel": [r.wall_time for r in par], "identical_results": same,
           "target_ratio": target, "target_applies": threads == 2, "cpu_count": available_cores(),
           "load_average_1min": load}
    # a run on a worker that takes longer than the same run did serially shared its core with
    # other work: the ratio then measures the machine, not the executor
    out["run_slowdown_on_workers"] = float(np.mean(out["run_wall_s_parallel"]) / np.mean(out["run_wall_s_serial"]))
    if args.json:
        return print_json(out)
    print(f"bench --workers: {case.name}, {len(jobs)} FE runs ({SWEEP_BENCH['fem']['element']}, "
          f"{sim:g} simulated s each, Omega = {', '.join(f'{o:g}' for o in SWEEP_BENCH['omegas'])} rad/s, "
          f"w0 = {w0} m, from the {SWEEP_BENCH['start']} orbit), cache off; {available_cores()} CPUs")
    print(f"  serial (this process)          {t_serial:8.2f} s wall  (runs {_span(out['run_wall_s_serial'])})")
    print(f"  {where + ':':<30} {t_par:8.2f} s wall  (runs {_span(out['run_wall_s_parallel'])}; start and "
          f"warm-up {t_start:.1f} s, not timed)")
    verdict = (f"target >= {target:g} on 2 workers: {'met' if ratio >= target else 'NOT met'}" if threads == 2
               else f"(the target >= {target:g} is for 2 workers)")
    print(f"  ratio serial / parallel        {ratio:8.2f}   {verdict}")
    print(f"  results identical bit for bit: {'yes' if same else 'NO'}; load average (1 min) "
          f"{load['start']} at the start, {load['parallel_start']} before the parallel run, {load['end']} at the end")
    print(f"  a run took {out['run_slowdown_on_workers']:.2f} x its serial wall time on the workers"
          + (" (> 1.1: the workers shared their cores with other work, which the ratio then measures)"
             if out["run_slowdown_on_workers"] > 1.1 else ""))
    return 0


def _span(walls) -> str:
    return f"{min(walls):.2f}..{max(walls):.2f} s each"
