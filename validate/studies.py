"""``gmmval study``: the paper's section 6 studies (:mod:`gmm.studies`), cached through the run
layer (:meth:`validate.runs.Runs.study`) and printed as tables."""
from __future__ import annotations

import json
from dataclasses import dataclass

from gmm.models import STUDY_MODELS
from gmm.studies import STUDIES, compute_study

from .jsonout import dumps
from .runs import Payload, Runs, jsonable
from .text import fmt


@dataclass(frozen=True)
class StudyTask:
    """One study as an executor task (:class:`validate.executor.Job`): plain data, so any worker can
    run it; returns the run layer's payload of :meth:`validate.runs.Runs.study`."""

    case: object
    name: str

    def __call__(self):
        return Payload(compute_study(self.case, self.name, False))


def study_job(runs, name: str):
    """The study ``name`` as a job under the key :meth:`validate.runs.Runs.study` files it under."""
    if name not in STUDIES:
        raise ValueError(f"study {name!r}; expected one of {STUDIES}")
    return runs.job("study", name, {"params": {}}, StudyTask(runs.case, name),
                    lambda d: d, f"study {name}")


def run_study(case, name: str, *, runs=None, progress: bool = True) -> dict:
    """One study's results (JSON-like), through the run layer (``runs``: a
    :class:`validate.runs.Runs`; without one, computed and not stored)."""
    if runs is None:
        return json.loads(json.dumps(jsonable(compute_study(case, name, progress))))
    assert isinstance(runs, Runs)
    return runs.study(name, {}, lambda: compute_study(case, name, progress))


def print_study(name: str, r: dict, out=print) -> None:
    """The tables of one study (the numbers quoted in the notes)."""
    if name == "residuals":
        out("equations on the linear orbit (Omega = 32.34, 4 modes): max|r_model - r_LAGRANGE| / max|r_LAGRANGE|"
            f" at w0 = {r['w0']}")
        for m, v in r["relative"].items():
            out(f"  {m:24s} " + " ".join(f"{x:.3e}" for x in v))
        out("  |g|^2/m23 for n = 1..8 (root-shear share of the base inertia of beams 2, 3): "
            + " ".join(f"{x:.3f}" for x in r["parseval"]["share"]))
    elif name == "scaling":
        out(f"small-amplitude agreement at Omega = {r['omega']} (4 modes), reference {r['reference']}, "
            f"w0 = {r['w0']} (all orbits converged: {r['all_converged']})")
        for m, d in r["models"].items():
            out(f"  {m:11s} |dA|/A: " + " ".join(f"{x:.2e}" for x in d["rel_amplitude"])
                + f"  exponent {d['exponent_amplitude']:.3f};  |dh0|/h0: "
                + " ".join(f"{x:.3f}" for x in d["rel_mean"]) + f"  exponent {d['exponent_mean']:.3f}")
        out("  nonlinear coefficient (A/A_linear - 1)/w0^2 at the smallest w0, 1/m^2: "
            + "  ".join(f"{m} {v:.4g}" for m, v in r["nonlinear_coefficient"].items()))
    elif name == "spectra":
        out(f"harmonics of v2(l2) / (1 x Omega) at Omega = {r['omega']}, w0 = {r['w0']} (0x, 1x, 2x, 3x):")
        for m in ("CNDM", "INDM", "LAGRANGE"):
            for terms, d in r[m].items():
                for label, e in d.items():
                    rel = e["relative"]
                    out(f"  {m:9s} {terms:9s} {label:15s} amp {e['amplitude'] * 1e3:7.3f} mm  "
                        + " ".join(f"{rel[str(k)] if str(k) in rel else rel[k]:.2e}" for k in (0, 1, 2, 3))
                        + f"  stable {e['stable']}, Poincare spread {e['poincare_spread']:.1e}")
    elif name == "fixed":
        out("steady amplitude at fixed points, relative to LAGRANGE (4 modes):")
        for pt in r["points"]:
            out(f"  Omega {pt['omega']:6.2f} w0 {pt['w0']:.4f}: LAGRANGE {pt['amplitude']['LAGRANGE'] * 1e3:7.2f} mm  "
                + "  ".join(f"{m} {v:+.1%}" for m, v in pt["relative"].items()))
    elif name == "jumps":
        lo, hi, k = r["range"]
        out(f"frequency responses, {r['n_modes']} modes (Omega {lo}..{hi}, {k} points, up and down):")
        for m in STUDY_MODELS:
            for w0, fr in r[m].items():
                om_lin = r["linear_peak"][w0][0]
                out(f"  {m:10s} w0 {float(w0):.4f}: peak {fr['peak_omega']:.3f} rad/s {fr['peak_amplitude'] * 1e3:7.2f} mm"
                    f" (linear peak {om_lin:.4f}); {fr['character']}: high {fmt(fr['high'], '.4f', '-')} low {fmt(fr['low'], '.4f', '-')}"
                    f" width {fmt(fr['width'], '.4f', '-')}; max slope {fr['max_slope']:.2f}; max unflagged step "
                    f"{fr['max_step_change']:.2f}")
    elif name == "modes":
        s = r["sweeps"]
        out(f"mode-count study, w0 = {s['w0']}, Omega {s['range'][0]}..{s['range'][1]} ({s['range'][2]} points):")
        for m in ("LINEAR", "CNDM", "INDM", "LAGRANGE"):
            for n, e in s[m].items():
                out(f"  {m:9s} n={n}: peak {e['peak_omega']:.4f} rad/s {e['peak_amplitude'] * 1e3:8.3f} mm; "
                    f"{e['character']} high {fmt(e['high'], '.4f', '-')} low {fmt(e['low'], '.4f', '-')}")
        a = r["at_32"]
        out(f"steady amplitude at Omega = {a['omega']}, w0 = {a['w0']} (m):")
        for n, v in a["exact_linear"].items():
            out(f"  n={n}: exact linear {v:.6f}  " + "  ".join(
                f"{m} {a[m][n]['amplitude']:.6f}{'' if a[m][n]['stable'] else ' (unstable)'}"
                for m in ("LINEAR", "LAGRANGE", "CNDM", "INDM")))
    elif name == "forces":
        lo, hi, k = r["range"]
        out(f"force-response curves (w0 {lo}..{hi}, {k} points, up and down):")
        for key, d in r.items():
            if key == "range":
                continue
            for n, e in d.items():
                out(f"  {key:14s} n={n}: loop {e['loop']}, w0 jumps up-sweep {e['up_sweep']} down-sweep "
                    f"{e['down_sweep']}; amplitude at w0 = {hi}: {e['amplitude_at_hi'] * 1e3:.2f} mm; "
                    f"max slope {e['max_slope']:.2f}")
    elif name == "convergence":
        out(f"convergence in n, w0 = {r['w0']}:")
        for m, d in r.items():
            if m in ("w0", "range"):
                continue
            for n, e in d.items():
                out(f"  {m:10s} n={n}: peak {e['peak_omega']:.4f} rad/s {e['peak_amplitude'] * 1e3:8.3f} mm; "
                    f"{e['character']} high {fmt(e['high'], '.4f', '-')} low {fmt(e['low'], '.4f', '-')}")


def run_and_print(case, names, as_json: bool = False, runs=None, progress: bool = True, executor=None) -> int:
    """Run the studies ``names`` and print their tables (``as_json``: one JSON document); with a
    distributed ``executor`` the independent studies are computed together first, then read in order."""
    if runs is not None and executor is not None and executor.distributed:
        runs.prefetch([study_job(runs, n) for n in names], executor, desc="studies")
    res = {}
    for name in names:
        res[name] = run_study(case, name, runs=runs, progress=progress)
        if not as_json:
            print_study(name, res[name])
    if as_json:
        print(dumps(jsonable(res), indent=1))
    return 0
