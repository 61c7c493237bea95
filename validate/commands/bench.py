"""``gmmval bench``: wall time of the reference ROM sweep; with ``--fe`` the cost of the FE formulations."""
from __future__ import annotations

import json
import time

#: the benchmark of issue 4: a 4-mode CNDM up-and-down sweep of 100 points over 31.5..33.5 rad/s
BENCH = {"modes": 4, "lo": 31.5, "hi": 33.5, "points": 100, "w0": 0.0008, "target_s": 60.0}
#: the FE benchmark: one nonlinear steady point of the paper (Fig. 6) for a fixed simulated time
FE_BENCH = {"omega": 32.34, "w0": 0.0008, "sim_s": 2.0, "start": "LAGRANGE"}
#: the FE formulations timed by ``bench --fe``, each at its matched accuracy at the FE_BENCH
#: point: the mesh and step whose steady amplitude there is within 0.1 % of the formulation's
#: own solution with twice the elements and half the step. ANCF: the default 16 elements per
#: 0.3 m and h = 2.5e-4 s (0.05 %, reports/tbeam_chen2022/summary.json, fe_runs "refined");
#: corotational: 8 elements per 0.3 m at h = 2.5e-4 s (0.034 % from 16 elements at h/2; 8 -> 32
#: elements alone moves it by 0.002 %; its default 16 elements are what the larger amplitudes at
#: Omega = 32.0 rad/s need, tests/test_corotational.py); Beam2D: its default 320 linear
#: elements per 0.3 m (2nd order in the mesh, see fem.build).
FE_FORMULATIONS = {"ancf": {}, "beam2d": {}, "corotational": {"element_length": 0.3 / 8}}


def register(sub) -> None:
    p = sub.add_parser("bench", help="wall time of the reference ROM sweep (4-mode CNDM, 100 points up and down)",
                       description="Time a 4-mode up-and-down frequency sweep of 100 points over 31.5..33.5 rad/s "
                                   "at w0 = 0.0008 m on the shipped chen2022 case (target: under 60 s; CNDM unless "
                                   "--model). With --fe, time the FE side instead: the modal analysis at the "
                                   "matched-accuracy mesh and FE_SIM_S simulated seconds of the nonlinear transient "
                                   "at Omega = 32.34 rad/s, w0 = 0.0008 m started on the LAGRANGE orbit, for each "
                                   "of the ANCF, Beam2D and corotational formulations (wall and CPU seconds per "
                                   "simulated second and the CPU ratios to the corotational model).")
    p.add_argument("case", metavar="CASE", nargs="?", default=None,
                   help="case file (default: the shipped cases/tbeam_chen2022.toml)")
    p.add_argument("--model", type=str.upper, default="CNDM", choices=("CNDM", "INDM", "LAGRANGE", "LINEAR"))
    p.add_argument("--fe", action="store_true", help="time the FE modal analysis and transient instead")
    p.add_argument("--fe-sim", type=float, default=FE_BENCH["sim_s"], metavar="FE_SIM_S",
                   help=f"simulated seconds of the FE transient (default {FE_BENCH['sim_s']})")
    p.add_argument("--fe-elements", default=",".join(FE_FORMULATIONS), metavar="LIST",
                   help="FE formulations to time, comma separated (default: all of "
                        f"{', '.join(FE_FORMULATIONS)}), each at its matched-accuracy mesh")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run, overrides=[])


def _loadavg():
    """1-minute load average (other work on the machine slows the wall time), None if unknown."""
    import os

    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None


def _default_case() -> str:
    from pathlib import Path

    here = Path(__file__).resolve().parents[2] / "cases" / "tbeam_chen2022.toml"
    return str(here)


def run(args) -> int:
    from gmm.dynamics import DynamicsSettings
    from gmm.models import build_rom
    from gmm.odekernel import compile_rom, integrate_rk4  # noqa: F401  (import = JIT from cache)

    from ..case import load_case
    from .rom_sweep import run_sweeps

    case = load_case(args.case or _default_case(), args.overrides)
    if args.fe:
        return _run_fe(case, args)
    model, note = args.model, ""
    t0 = time.perf_counter()
    rom = build_rom(case, model, BENCH["modes"])
    t_build = time.perf_counter() - t0
    settings = DynamicsSettings.from_case(case)
    # warm-up (JIT compilation or cache load) outside the timed sweep
    from gmm.dynamics import rom_response

    rom_response(rom, BENCH["lo"], BENCH["w0"], settings=settings)
    t0, c0 = time.perf_counter(), time.process_time()
    load = _loadavg()
    sweeps, hyst = run_sweeps(rom, settings, BENCH["w0"], BENCH["lo"], BENCH["hi"], BENCH["points"], "both",
                              False, None)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    out = {"case": case.name, "model": model, "modes": rom.n, "points": BENCH["points"], "w0": BENCH["w0"],
           "omega_range": [BENCH["lo"], BENCH["hi"]], "directions": ["up", "down"], "wall_time_s": wall,
           "cpu_time_s": cpu, "load_average_1min": load, "hysteresis": hyst,
           "build_time_s": t_build, "target_s": BENCH["target_s"], "within_target": wall < BENCH["target_s"],
           "jumps": {d: list(s.jumps) for d, s in sweeps.items()}, "note": note,
           "steps_per_period": settings.steps_per_period}
    if args.json:
        print(json.dumps(out))
        return 0
    if note:
        print(f"note: {note}")
    print(f"bench: {model} {rom.n} modes, {BENCH['points']}-point sweep up and down over "
          f"{BENCH['lo']}..{BENCH['hi']} rad/s at w0 = {BENCH['w0']} m: {wall:.2f} s wall time "
          f"(target < {BENCH['target_s']:.0f} s: {'met' if out['within_target'] else 'NOT met'}); "
          f"CPU {cpu:.2f} s; ROM build {t_build:.2f} s; load average {load} at the start")
    print(f"  jumps: up-sweep {out['jumps']['up'] or 'none'}, down-sweep {out['jumps']['down'] or 'none'}")
    width = "-" if hyst["width"] is None else f"{hyst['width']:.5f} rad/s"
    print(f"  hysteresis ({hyst['character']}): jump down at {hyst['jump_down']}, jump up at {hyst['jump_up']}, "
          f"width {width}")
    return 0


def _time_formulation(case, element: str, state, sim_s: float) -> dict:
    """Modal analysis and ``sim_s`` simulated seconds of the transient of one formulation."""
    from fem.modal import fem_modal
    from fem.transient import fem_response

    om, w0 = FE_BENCH["omega"], FE_BENCH["w0"]
    kw = {"element": element, **FE_FORMULATIONS.get(element, {})}
    # CPU time of the solving thread: every formulation here solves on one thread (process and
    # thread clocks agree for exudyn), while BLAS worker threads left spinning by an earlier
    # LAPACK call (the ROM's shooting, a modal analysis) would count in the process's clock
    t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    # steady_periods beyond the run: the steady-state check cannot stop it early
    fe = fem_response(case, om, w0, initial_state=state, t_max=state.t0 + sim_s,
                      steady_periods=int(sim_s * om / (2 * 3.141592653589793)) + 2, **kw)
    wall, cpu, pcpu = time.perf_counter() - t0, time.thread_time() - c0, time.process_time() - p0
    t0, c0 = time.perf_counter(), time.process_time()
    modal = fem_modal(case, **kw)
    modal_wall, modal_cpu = time.perf_counter() - t0, time.process_time() - c0     # LAPACK may use threads
    sim = float(fe.t[-1] - fe.t[0])
    return {"element": element, "modal_wall_s": modal_wall, "modal_cpu_s": modal_cpu,
            "modal_coordinates": modal.info.get("coordinates"), "omega_1": float(modal.omega[0]),
            "transient_sim_s": sim, "transient_wall_s": wall, "transient_cpu_s": cpu,
            "wall_per_sim_s": wall / sim, "cpu_per_sim_s": cpu / sim, "process_cpu_per_sim_s": pcpu / sim,
            "time_step": fe.info.get("time_step"),
            "elements_per_beam": fe.info.get("elements_per_beam"), "coordinates": fe.info.get("coordinates"),
            "tip_first_harmonic": float(fe.info["steady"]["harmonic1"]) if fe.info.get("steady") else None}


def _run_fe(case, args) -> int:
    """Time the FE side: for every formulation of ``--fe-elements`` the modal analysis, then
    ``--fe-sim`` simulated seconds of the transient from the same ROM orbit; the CPU cost per
    simulated second and its ratios between the formulations."""
    from ..cli import UserError
    from .fem_response import _rom_orbit_state

    if not args.fe_sim > 0:
        raise UserError(f"bench: --fe-sim {args.fe_sim}: expected a positive simulated time in s")
    elements = [e.strip() for e in args.fe_elements.split(",") if e.strip()]
    bad = [e for e in elements if e not in FE_FORMULATIONS]
    if bad or not elements:
        raise UserError(f"bench: --fe-elements {args.fe_elements}: expected a comma-separated list of "
                        f"{', '.join(FE_FORMULATIONS)}")
    om, w0 = FE_BENCH["omega"], FE_BENCH["w0"]
    state, _ = _rom_orbit_state(case, FE_BENCH["start"], om, w0)
    if "corotational" in elements:          # compile (or load the numba cache) outside the timing
        _time_formulation(case, "corotational", state, 0.01)
    load = _loadavg()
    runs = {e: _time_formulation(case, e, state, args.fe_sim) for e in elements}
    # the case's own element first (the historical top-level keys describe it)
    main = case.fem.element if case.fem.element in runs else elements[0]
    ratios = {f"{a}/{b}": runs[a]["cpu_per_sim_s"] / runs[b]["cpu_per_sim_s"]
              for a in runs for b in runs if a != b and b == "corotational"}
    out = {"case": case.name, "fe": True, "omega": om, "w0": w0, "start": FE_BENCH["start"],
           **{k: runs[main][k] for k in ("modal_wall_s", "modal_cpu_s", "modal_coordinates", "transient_sim_s",
                                         "transient_wall_s", "transient_cpu_s", "wall_per_sim_s", "cpu_per_sim_s",
                                         "time_step", "elements_per_beam")},
           "element": main, "formulations": runs, "cpu_ratios": ratios, "load_average_1min": load}
    if args.json:
        print(json.dumps(out, default=str))
        return 0
    print(f"bench --fe: {case.name}, transient at Omega = {om} rad/s, w0 = {w0} m from the {FE_BENCH['start']} "
          f"orbit, {args.fe_sim:g} s simulated; load average {load} at the start")
    print(f"  {'element':<13} {'mesh':<26} {'coords':>6} {'h (s)':>9} {'modal CPU s':>11} "
          f"{'CPU s / sim s':>13} {'wall s / sim s':>14}   (CPU: the solving thread)")
    for e, r in runs.items():
        mesh = " ".join(str(v) for v in (r["elements_per_beam"] or {}).values())
        print(f"  {e:<13} {mesh:<26} {r['coordinates'] or '':>6} {r['time_step']:>9.3g} {r['modal_cpu_s']:>11.2f} "
              f"{r['cpu_per_sim_s']:>13.3f} {r['wall_per_sim_s']:>14.3f}")
    for k, v in ratios.items():
        print(f"  CPU cost ratio {k}: {v:.1f}")
    return 0
