"""``gmmval bench``: wall time of the reference ROM sweep (issue 4's speed target)."""
from __future__ import annotations

from .. import jsonout

import time

#: the benchmark of issue 4: a 4-mode CNDM up-and-down sweep of 100 points over 31.5..33.5 rad/s
BENCH = {"modes": 4, "lo": 31.5, "hi": 33.5, "points": 100, "w0": 0.0008, "target_s": 60.0}
#: the FE benchmark: one nonlinear steady point of the paper (Fig. 6) for a fixed simulated time
FE_BENCH = {"omega": 32.34, "w0": 0.0008, "sim_s": 2.0, "start": "LAGRANGE"}


def register(sub) -> None:
    p = sub.add_parser("bench", help="wall time of the reference ROM sweep (4-mode CNDM, 100 points up and down)",
                       description="Time a 4-mode up-and-down frequency sweep of 100 points over 31.5..33.5 rad/s "
                                   "at w0 = 0.0008 m on the shipped chen2022 case (target: under 60 s; CNDM unless "
                                   "--model). With --fe, time the FE side instead: the modal analysis at the "
                                   "case's mesh and FE_SIM_S simulated seconds of the nonlinear transient at "
                                   "Omega = 32.34 rad/s, w0 = 0.0008 m started on the LAGRANGE orbit (wall and "
                                   "CPU seconds per simulated second).")
    p.add_argument("case", metavar="CASE", nargs="?", default=None,
                   help="case file (default: the shipped cases/tbeam_chen2022.toml)")
    p.add_argument("--model", type=str.upper, default="CNDM", choices=("CNDM", "INDM", "LAGRANGE", "LINEAR"))
    p.add_argument("--fe", action="store_true", help="time the FE modal analysis and transient instead")
    p.add_argument("--fe-sim", type=float, default=FE_BENCH["sim_s"], metavar="FE_SIM_S",
                   help=f"simulated seconds of the FE transient (default {FE_BENCH['sim_s']})")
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
    from gmm.dynamics import settings_of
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
    settings = settings_of(case)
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
        print(jsonout.dumps(out))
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


def _run_fe(case, args) -> int:
    """Time the FE side: modal analysis, then ``--fe-sim`` simulated seconds of the transient."""
    from fem.modal import fem_modal
    from fem.transient import fem_response

    from ..cli import UserError
    from .fem_response import _rom_orbit_state

    if not args.fe_sim > 0:
        raise UserError(f"bench: --fe-sim {args.fe_sim}: expected a positive simulated time in s")
    om, w0 = FE_BENCH["omega"], FE_BENCH["w0"]
    t0, c0 = time.perf_counter(), time.process_time()
    modal = fem_modal(case)
    modal_wall, modal_cpu = time.perf_counter() - t0, time.process_time() - c0
    state, _ = _rom_orbit_state(case, FE_BENCH["start"], om, w0)
    load = _loadavg()
    t0, c0 = time.perf_counter(), time.process_time()
    # steady_periods beyond the run: the steady-state check cannot stop it early
    fe = fem_response(case, om, w0, initial_state=state, t_max=state.t0 + args.fe_sim,
                      steady_periods=int(args.fe_sim * om / (2 * 3.141592653589793)) + 2)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = float(fe.t[-1] - fe.t[0])
    out = {"case": case.name, "fe": True, "omega": om, "w0": w0, "start": FE_BENCH["start"],
           "modal_wall_s": modal_wall, "modal_cpu_s": modal_cpu, "modal_coordinates": modal.info.get("coordinates"),
           "transient_sim_s": sim, "transient_wall_s": wall, "transient_cpu_s": cpu,
           "wall_per_sim_s": wall / sim, "cpu_per_sim_s": cpu / sim, "time_step": fe.info.get("time_step"),
           "elements_per_beam": fe.info.get("elements_per_beam"), "load_average_1min": load}
    if args.json:
        print(jsonout.dumps(out))
        return 0
    print(f"bench --fe: {case.name}, mesh {out['elements_per_beam']}, h = {out['time_step']} s")
    print(f"  modal analysis: {modal_wall:.2f} s wall, {modal_cpu:.2f} s CPU")
    print(f"  transient at Omega = {om} rad/s, w0 = {w0} m from the {FE_BENCH['start']} orbit: {sim:.2f} s "
          f"simulated in {wall:.2f} s wall ({wall / sim:.2f} wall s and {cpu / sim:.2f} CPU s per simulated "
          f"second); load average {load} at the start")
    return 0
