"""Slewing cases: run every model and drive at every gear ratio, and measure them.

:func:`run_slewing` runs the paper's 2-mode model AS PRINTED (``rom_a``, :mod:`gmm.slewing_paper`), the consistent
n-mode hub-beam model (``rom_b``, :mod:`gmm.slewing_rom`) and the exudyn model (``fem``, :mod:`fem.slewing`), each with
the ideal and the nonideal source at every Ng of ``[hub] gear_ratios``, cached. :func:`slewing_metrics` reduces the runs
to flat measures, :func:`slewing_checks` to the acceptance criteria; :func:`convergence_study` and
:func:`nonlinearity_study` vary ROM (b) and the FE.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np
from tqdm.auto import tqdm

from fem import FemSolveError
from gmm.slewing_paper import coefficient_table
from gmm.slewing_sim import RomSolveError

from .case import METRICS, Case, CaseError
from .case.metrics import group_keys
from .results import DRIVES
from .results import SLEWING_MODELS as MODELS
from .results import SlewingResponse
from .runs import Runs, Unavailable

#: limits of :func:`slewing_checks` (the acceptance limits of the slewing validation)
NULL_LIMIT = 1e-4          # null case: ideal and nonideal agree to 1e-4 relative
ROM_FE_LIMIT = 0.03        # coupled case: ROM (b) and FE within a few percent at Ng = 1 (stated: 3 %)
ENERGY_LIMIT = 0.01        # energy balance closes within 1 %


def _key(model: str, drive: str, gear_ratio: float) -> str:
    return f"{model}/{drive}/Ng={float(gear_ratio):g}"


@dataclass
class SlewingResults:
    """All runs of one slewing case under one profile."""

    case_name: str
    profile: str
    #: the case's ``[slewing] null_check`` (ideal and nonideal must coincide)
    null_check: bool
    gear_ratios: tuple[float, ...]
    #: by "model/drive/Ng=g": each run, or (``missing``) the reason it is absent
    responses: dict[str, SlewingResponse] = field(default_factory=dict)
    #: ROM (a) printed vs ROM (b) derived coefficients
    coefficients: list[dict] = field(default_factory=list)
    missing: dict[str, str] = field(default_factory=dict)
    #: end of the voltage profile (s): after it the beam vibrates freely (ideal) or coupled to the shorted motor
    t_off: float = float("nan")

    def get(self, model: str, drive: str, gear_ratio: float) -> SlewingResponse | None:
        return self.responses.get(_key(model, drive, gear_ratio))


def _runs(case: Case, runs: Runs | None) -> Runs:
    """The run layer of a slewing case (``runs``, default ``Runs(case)``); a CaseError for another case."""
    if case.slewing is None:
        raise CaseError(f"{case.path}: slewing: missing; expected a slewing case ([hub], [motor], [voltage], "
                        "[slewing] tables), e.g. cases/slewing_balthazar_null.toml")
    return runs if runs is not None else Runs(case)


def run_slewing(case: Case, profile: str = "fast", runs: Runs | None = None, models: Iterable[str] = MODELS,
                gear_ratios: Iterable[float] | None = None, progress: bool = False) -> SlewingResults:
    """Every model x drive x gear ratio (default ``[hub] gear_ratios``) of a slewing case, cached."""
    runs = _runs(case, runs)
    models = tuple(models)
    for m in models:
        if m not in MODELS:
            raise ValueError(f"model {m!r}; expected one of {', '.join(MODELS)}")
    ratios = tuple(float(g) for g in (gear_ratios if gear_ratios is not None else case.hub.gear_ratios))
    res = SlewingResults(case_name=case.name, profile=profile, null_check=case.slewing.null_check,
                         gear_ratios=ratios, t_off=float(case.voltage.t_off))
    work = [(m, d, g) for g in ratios for m in models for d in DRIVES]
    for m, d, g in tqdm(work, desc=f"{case.name} slewing [{profile}]", unit="run", disable=not progress):
        try:
            res.responses[_key(m, d, g)] = runs.slewing(m, d, g, profile)
        except (FemSolveError, RomSolveError) as exc:   # a solver failure is a result to report
            res.missing[_key(m, d, g)] = f"run failed: {exc}"
        except Unavailable as exc:
            res.missing[_key(m, d, g)] = str(exc)
    if "rom_a" in models or "rom_b" in models:
        res.coefficients = coefficient_table(case)
    return res


def relative_difference(a: np.ndarray, ref: np.ndarray) -> float:
    """max_t |a - ref| / max_t |ref| (both on the same time grid)."""
    a, ref = np.asarray(a, float), np.asarray(ref, float)
    scale = float(np.max(np.abs(ref)))
    return float(np.max(np.abs(a - ref)) / scale) if scale > 0 else float("nan")


def zero_crossing_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Mean angular frequency (rad/s) of an oscillation from its upward zero crossings about its
    mean; nan with fewer than three crossings."""
    t, x = np.asarray(t, float), np.asarray(x, float) - np.mean(x)
    k = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    if len(k) < 3:
        return float("nan")
    tc = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    return float(2 * np.pi * (len(tc) - 1) / (tc[-1] - tc[0]))


def peak_difference(a: np.ndarray, ref: np.ndarray) -> float:
    """(max_t |a| - max_t |ref|) / max_t |ref| (signed: > 0 when a peaks higher)."""
    pa, pr = float(np.max(np.abs(a))), float(np.max(np.abs(ref)))
    return (pa - pr) / pr if pr > 0 else float("nan")


def _common(a: SlewingResponse, b: SlewingResponse) -> tuple[np.ndarray, np.ndarray]:
    """Indices of a and b on their common time grid (the profile's output grid)."""
    if len(a.t) == len(b.t) and np.allclose(a.t, b.t, rtol=0, atol=1e-9):
        idx = np.arange(len(a.t))
        return idx, idx
    _, ia, ib = np.intersect1d(np.round(a.t, 9), np.round(b.t, 9), return_indices=True)
    if len(ia) < 2:
        raise ValueError(f"{a.label} and {b.label} share no time grid")
    return ia, ib


COMPARED = ("theta", "theta_dot", "current", "tip", "root_moment", "q1", "q2")


def compare_runs(a: SlewingResponse, ref: SlewingResponse) -> dict[str, float]:
    """The relative difference of each channel of :data:`COMPARED` and the tip's peak difference, a vs ref."""
    ia, ib = _common(a, ref)
    out = {f"{c}_rel": relative_difference(a[c][ia], ref[c][ib]) for c in COMPARED
           if c in a.channels and c in ref.channels}
    out["tip_peak_rel"] = peak_difference(a["tip"][ia], ref["tip"][ib])
    return out


#: units of the per-run measures that are not relative (:func:`slewing_metrics`)
MEASURE_UNITS = {"residual_vibration_ratio": "ratio", "residual_frequency": "rad/s", "peak_tip": "m",
                 "theta_end": "rad"}


def measure_in_report_units(measure: str, value: float) -> tuple[float, str]:
    """A per-run measure as the report shows it: relative ones in %, the others in their own unit."""
    return (value, MEASURE_UNITS[measure]) if measure in MEASURE_UNITS else (100.0 * value, "%")


def slewing_metrics(results: SlewingResults) -> dict[str, float]:
    """The flat ``{name: value}`` measures of a case's slewing runs: ideal vs nonideal, ROM (b) vs FE, ROM (a) vs ROM
    (b), energy closures, the residual vibration (from 0.25 s after the voltage ends), peak tip and final theta per run;
    relative measures as fractions, the :data:`AGGREGATES` (the ``[thresholds]`` keys) in %."""
    out: dict[str, float] = {}
    for g in results.gear_ratios:
        tag = f"Ng={g:g}"
        for m in MODELS:
            ri, rn = results.get(m, "ideal", g), results.get(m, "nonideal", g)
            for d, r in (("ideal", ri), ("nonideal", rn)):
                if r is None:
                    continue
                out[f"peak_tip/{m}/{d}/{tag}"] = float(np.max(np.abs(r["tip"])))
                out[f"theta_end/{m}/{d}/{tag}"] = float(r["theta"][-1])
                late = r.t > results.t_off + 0.25
                if late.sum() > 10:
                    # frequency of the vibration left after the manoeuvre (the paper: "differences
                    # in the amplitudes as well as in the frequency")
                    out[f"residual_frequency/{m}/{d}/{tag}"] = zero_crossing_frequency(r.t[late], r["tip"][late])
                if r.has_energy():
                    out[f"energy_closure/{m}/{d}/{tag}"] = r.energy_closure()
                    out[f"beam_energy_closure/{m}/{d}/{tag}"] = r.beam_energy_closure()
            if ri is not None and rn is not None:
                ia, ib = _common(rn, ri)
                for c in ("theta", "tip"):
                    out[f"ideal_vs_nonideal/{m}/{tag}/{c}_rel"] = relative_difference(rn[c][ia], ri[c][ib])
                # the paper's "interaction damps the beam": residual vibration after the manoeuvre
                late = rn.t[ia] > results.t_off + 0.25
                if late.sum() > 10:
                    out[f"residual_vibration_ratio/{m}/{tag}"] = float(
                        np.abs(rn["tip"][ia][late]).max() / np.abs(ri["tip"][ib][late]).max())
        for d in DRIVES:
            for m, ref in (("rom_b", "fem"), ("rom_a", "rom_b")):
                a, b = results.get(m, d, g), results.get(ref, d, g)
                if a is not None and b is not None:
                    out.update({f"{m}_vs_{ref}/{d}/{tag}/{k}": v for k, v in compare_runs(a, b).items()})
    out.update(_aggregates(results, out))
    return out


#: the aggregate measures ``gmmval check`` thresholds (``[thresholds]`` keys of the slewing cases)
AGGREGATES = {k: METRICS[k].description for k in group_keys("slewing")}


def _aggregates(results: SlewingResults, mt: Mapping[str, float]) -> dict[str, float]:
    """The :data:`AGGREGATES` of the per-run measures (absent when their runs are)."""
    out: dict[str, float] = {}
    gs = results.gear_ratios
    if not gs:
        return out
    tags = [f"Ng={g:g}" for g in gs]
    worst_of = {"slewing_null_rel_pct_max": [f"ideal_vs_nonideal/{m}/{t}/{c}_rel" for m in ("rom_b", "fem")
                                             for t in tags for c in ("theta", "tip")] if results.null_check else [],
                "slewing_rom_fe_tip_peak_rel_pct_max": [f"rom_b_vs_fem/nonideal/{tags[0]}/tip_peak_rel"],
                "slewing_rom_fe_theta_rel_pct_max": [f"rom_b_vs_fem/nonideal/{tags[0]}/theta_rel"],
                "slewing_energy_closure_pct_max": [f"{e}/{m}/{d}/{t}" for e in ("energy_closure", "beam_energy_closure")
                                                   for m in ("rom_b", "fem") for d in DRIVES for t in tags]}
    for name, keys in worst_of.items():
        vals = [abs(mt[k]) for k in keys if k in mt and np.isfinite(mt[k])]
        if vals:
            out[name] = 100 * max(vals)
    if len(gs) > 1:
        for m in ("fem", "rom_b"):
            a, b = (mt.get(f"ideal_vs_nonideal/{m}/{t}/tip_rel") for t in (tags[0], tags[-1]))
            if a and b is not None:
                out["slewing_interaction_trend_max"] = b / a
                break
    return out


def slewing_checks(results: SlewingResults) -> list[dict]:
    """The acceptance criteria as rows {name, value, limit, ok, what} (value None when not measured): the null case's
    ideal vs nonideal, the coupled case's ROM (b) vs FE at the first gear ratio, every energy closure."""
    mt = slewing_metrics(results)
    rows: list[dict] = []

    def add(name, limit, what):
        v = mt.get(name)
        rows.append({"name": name, "value": v, "limit": limit, "what": what,
                     "ok": None if v is None or not np.isfinite(v) else bool(abs(v) <= limit)})

    for g in results.gear_ratios:
        tag = f"Ng={g:g}"
        if results.null_check:
            for m in ("rom_b", "fem"):
                for c in ("theta", "tip"):
                    add(f"ideal_vs_nonideal/{m}/{tag}/{c}_rel", NULL_LIMIT,
                        f"null case: ideal vs nonideal {c}, {m}")
        for m in ("rom_b", "fem"):
            for d in DRIVES:
                add(f"energy_closure/{m}/{d}/{tag}", ENERGY_LIMIT, f"energy balance, whole system, {m} {d}")
                add(f"beam_energy_closure/{m}/{d}/{tag}", ENERGY_LIMIT, f"energy balance, beam alone, {m} {d}")
    if not results.null_check and results.gear_ratios:
        tag = f"Ng={results.gear_ratios[0]:g}"
        for k in ("tip_peak_rel", "theta_rel"):
            add(f"rom_b_vs_fem/nonideal/{tag}/{k}", ROM_FE_LIMIT, f"ROM (b) vs FE, nonideal, {k}")
    return rows


#: the convergence study's runs: ROM (b) with these numbers of modes, the FE at these (elements, step)
CONVERGENCE_MODES = (1, 2, 3, 4, 5)
CONVERGENCE_MESHES = ((8, 1e-3), (16, 1e-3), (32, 1e-3), (32, 5e-4), (64, 5e-4))


def convergence_study(case: Case, profile: str = "fast", runs: Runs | None = None,
                      progress: bool = False) -> list[dict]:
    """ROM (b) in the number of modes and the FE in mesh and step at the first gear ratio,
    nonideal: per run the peaks of tip, q1, q2, theta', the root moment and the final theta, each
    also relative to the finest run of the same model (``*_vs_finest``)."""
    runs = _runs(case, runs)
    g = float(case.hub.gear_ratios[0])
    work = [("rom_b", {"modes": int(n)}) for n in CONVERGENCE_MODES] + \
           [("fem", {"elements": int(ne), "step": float(h)}) for ne, h in CONVERGENCE_MESHES]
    rows = []
    for model, ov in tqdm(work, desc=f"{case.name} convergence", unit="run", disable=not progress):
        r = runs.slewing(model, "nonideal", g, profile, **ov)
        rows.append({"model": model, **ov, "peak_tip": float(np.abs(r["tip"]).max()),
                     "peak_q1": float(np.abs(r["q1"]).max()),
                     "peak_q2": float(np.abs(r["q2"]).max()) if "q2" in r.channels else float("nan"),
                     "theta_end": float(r["theta"][-1]), "peak_theta_dot": float(np.abs(r["theta_dot"]).max()),
                     "peak_root_moment": float(np.abs(r["root_moment"]).max()), "wall_time": float(r.wall_time)})
    for model in ("rom_b", "fem"):               # both in the study (CONVERGENCE_MODES, CONVERGENCE_MESHES)
        mine = [r for r in rows if r["model"] == model]
        ref = mine[-1]
        for r in mine:
            for q in ("peak_tip", "peak_q1", "peak_q2", "theta_end", "peak_theta_dot", "peak_root_moment"):
                r[f"{q}_vs_finest"] = (r[q] - ref[q]) / abs(ref[q]) if ref[q] else float("nan")
    return rows


def nonlinearity_study(case: Case, profile: str = "fast", runs: Runs | None = None, progress: bool = False,
                       fem: bool = True) -> list[dict]:
    """What the nonlinear terms contribute: ROM (b) full vs linear curvature (W = 0) vs linear
    (centrifugal stiffening kept), every Ng and drive: the peak |tip| of each variant, the reduced
    ones' differences from the full model and, with ``fem``, every variant's from the FE."""
    runs = _runs(case, runs)
    rows = []
    work = [(float(g), d) for g in case.hub.gear_ratios for d in DRIVES]
    for g, d in tqdm(work, desc=f"{case.name} nonlinearity", unit="Ng/drive", disable=not progress):
        # the full variant is the run of run_slewing: one cache entry
        out = {v: runs.slewing("rom_b", d, g, profile, **({} if v == "full" else {"variant": v}))
               for v in ("full", "linear_curvature", "linear")}
        row = {"gear_ratio": g, "drive": d, **{f"peak_tip_{v}": float(np.abs(r["tip"]).max()) for v, r in out.items()}}
        for v in ("linear_curvature", "linear"):
            row[f"{v}_peak_rel"] = peak_difference(out[v]["tip"], out["full"]["tip"])
            row[f"{v}_tip_rel"] = relative_difference(out[v]["tip"], out["full"]["tip"])
        if fem:
            fe = runs.slewing("fem", d, g, profile)
            for v, r in out.items():
                ia, ib = _common(r, fe)
                row[f"{v}_vs_fem_peak_rel"] = peak_difference(r["tip"][ia], fe["tip"][ib])
                row[f"{v}_vs_fem_tip_rel"] = relative_difference(r["tip"][ia], fe["tip"][ib])
        rows.append(row)
    return rows
