"""The FE formulations side by side: ANCF, Beam2D and corotational against the case's own element.

Where the independent FE formulations agree, the FE number is trusted; where they do not, the
report says so. Every formulation of the profile's ``fe_formulations`` runs at the mesh matched to
the case's own (:func:`formulation_overrides`) and is compared with the case's own element:

- natural frequencies, their uncertainty the Richardson estimate from a mesh doubling;
- at each steady point the steady amplitude from the same ROM orbit, its uncertainty the change with twice the elements
  and half the step plus the settling fit's predicted remaining distance;
- over the same window from the same orbit (``fe_formulation_window`` periods) the time histories and the last period's
  amplitude: the start transient is common to every formulation, so the window compares them without waiting for them to
  settle (all that the expensive ``fe_formulation_window_only`` ones get besides their frequencies).

A difference is *beyond the uncertainty* when |diff| exceeds the sum of both uncertainties.
:func:`table`, :func:`metrics` and :func:`finding` run no solver.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from fem.mesh import DEFAULT_ELEMENT_LENGTH, element_counts, resolve_settings
from fem.modal import ORDER, richardson

from .case import ELEMENTS, Case, CaseError
from .case.metrics import FORMULATION_PREFIXES
from .plan import FE_CHECKS, FE_RUNS, Missing, Point, Task, fe_refined, run_task, steady_points
from .results import ModalResult, ResponseResult
from .signals import steady_state

#: names of the formulations in the report
LABELS = {"ancf": "ANCF", "beam2d": "Beam2D", "corotational": "corotational"}
#: the Euler-Bernoulli formulations (no shear deformation, no rotary inertia of the section)
EULER_BERNOULLI = ("ancf", "corotational")
#: factors on kappa G A and rho I that take the Simo-Reissner Beam2D to its Euler-Bernoulli limit (as
#: :func:`fem.modal.frequency_budget`: 1/100 of each effect left, the stiffened eigenproblem's round-off)
EB_LIMIT = 100.0
#: round-off of the stiffened Beam2D eigenproblem, % (1e-5 relative: :func:`fem.modal.frequency_budget`)
EB_ROUNDOFF_PCT = 1e-3


@dataclass
class FormulationPoint(Point):
    """The runs of every formulation at one steady point: ``steady`` and ``refined`` (the steady
    run and its refinement), ``window`` and ``window_refined`` (the same-start window), each by
    element; ``failed`` holds why a run of an element did not succeed."""

    steady: dict[str, ResponseResult] = field(default_factory=dict)
    refined: dict[str, ResponseResult] = field(default_factory=dict)
    window: dict[str, ResponseResult] = field(default_factory=dict)
    window_refined: dict[str, ResponseResult] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)


@dataclass
class Formulations:
    """Every formulation's results of one case under one profile."""

    own: str
    elements: tuple[str, ...]
    window_only: tuple[str, ...]
    window_periods: int
    #: does the profile run the refinement checks (``fe_refine``)
    refine: bool = True
    modal: dict[str, ModalResult] = field(default_factory=dict)
    modal_doubled: dict[str, ModalResult] = field(default_factory=dict)
    #: a shear-deformable formulation (Beam2D) in its Euler-Bernoulli limit, when the own element
    #: is an Euler-Bernoulli beam (:data:`EB_LIMIT`)
    modal_eb: dict[str, ModalResult] = field(default_factory=dict)
    points: list[FormulationPoint] = field(default_factory=list)
    #: what could not be computed, by element (a solver error, the profile), for the table's notes
    notes: dict[str, list[str]] = field(default_factory=dict)

    def provenance(self) -> list[dict]:
        """Provenance of every result of the comparison that the report's other sections do not
        already list (the own element's modal analysis and steady runs are theirs)."""
        out = [r.provenance.to_dict() for e, r in self.modal.items() if e != self.own]
        out += [r.provenance.to_dict() for r in list(self.modal_doubled.values()) + list(self.modal_eb.values())]
        for p in self.points:
            runs = list(p.window.values()) + list(p.window_refined.values())
            runs += [r for e, r in list(p.steady.items()) + list(p.refined.items()) if e != self.own]
            out += [{**r.provenance.to_dict(), "omega": r.omega, "w0": r.w0} for r in runs]
        return out


def formulation_overrides(case: Case, element: str, base: Mapping[str, Any] | None = None) -> dict:
    """``[fem]`` overrides that run ``element`` at the mesh matched to the case's own (none for the
    own element, after the profile's ``base``): beam by beam the own count scaled by the ratio of
    the default element lengths, rounded up, so refining the own mesh refines every formulation."""
    own = resolve_settings(case, dict(base or {}))
    if element == own.element:
        return {}
    ratio = DEFAULT_ELEMENT_LENGTH[own.element] / DEFAULT_ELEMENT_LENGTH[element]
    counts = [max(1, math.ceil(n * ratio * (1 - 1e-9))) for n in element_counts(case, own)]
    return {"element": element, "elements_per_beam": counts}


def _doubled(case: Case, over: dict, base: Mapping[str, Any]) -> dict:
    """``over`` with twice the elements of every beam (the modal mesh doubling)."""
    counts = element_counts(case, resolve_settings(case, {**base, **over}))
    return {**over, "elements_per_beam": [2 * n for n in counts]}


def tasks(runner, res, guarded: Callable) -> list[Task]:
    """The runs of the side-by-side comparison as :class:`validate.plan.Task`, storing into
    ``res.formulations``: the transients from a steady point's ROM orbit in the wave of the FE runs,
    their refinements in the wave after; the modal analyses read the report's own ``res.fe_modal``.
    ``guarded(section, fn, on_fail)`` records a :class:`validate.plan.Missing` for a solver error.
    """
    case, prof = runner.case, runner.profile
    if not prof.fe_formulations:
        return []

    own = resolve_settings(case, dict(prof.fe_response)).element
    elements = tuple(dict.fromkeys((own,) + tuple(e for e in ELEMENTS if e in prof.fe_formulations)))
    form = Formulations(own=own, elements=elements, window_periods=prof.fe_formulation_window, refine=prof.fe_refine,
                        window_only=tuple(e for e in prof.fe_formulation_window_only if e != own))
    res.formulations = form
    n, pts = case.gmm.modes, prof.shape_points
    out: list[Task] = []

    def note(element):
        return lambda msg: form.notes.setdefault(element, []).append(msg)

    def _guarded(section, fn, on_fail):
        """``guarded``, and a formulation that does not model this case (a CaseError) is missing."""
        def run():
            try:
                fn()
            except CaseError as exc:
                msg = f"does not apply: {exc}"
                res.missing.append(Missing(section, msg))
                on_fail(msg)
        return guarded(section, run, on_fail)

    def planned(label, section, make_job, store, wave, on_fail):
        return run_task(runner.runs, label, f"FE formulation {section}", make_job, store, _guarded, wave, on_fail)

    for e in elements:
        over = formulation_overrides(case, e, prof.fe_modal)

        def modal(e=e, over=over):
            if e == own and res.fe_modal is not None:
                form.modal[e] = res.fe_modal          # the report's own FE modal analysis
            else:
                form.modal[e] = runner.runs.fe_modal(n, pts, {**prof.fe_modal, **over})
            form.modal_doubled[e] = runner.runs.fe_modal(n, pts, {**prof.fe_modal, **_doubled(case, over, prof.fe_modal)})
            if e not in EULER_BERNOULLI and own in EULER_BERNOULLI:
                s = resolve_settings(case, {**prof.fe_modal, **over})
                form.modal_eb[e] = runner.runs.fe_modal(n, pts, {
                    **prof.fe_modal, **over, "shear_stiffness_factor": s.shear_stiffness_factor * EB_LIMIT,
                    "rotary_inertia_factor": s.rotary_inertia_factor / EB_LIMIT})
        out.append(Task(f"{LABELS[e]} modal, mesh doubling", _guarded(f"FE formulation {LABELS[e]} modal analysis",
                                                                      modal, note(e)), FE_RUNS))

    def window_job(fp, point, overrides):
        """The run of the same-start window at ``fp``, from the ROM orbit of the steady ``point``."""
        start = point.rom.get(prof.fe_start) if point is not None else None
        return runner.runs.fe_job(fp.omega, fp.w0, start, prof.fe_formulation_window * (2 * np.pi / fp.omega),
                                  n_modes=prof.rom_modes, overrides=overrides)

    by_point = {(p.omega, p.w0): p for p in res.steady}
    for omega, w0, label in steady_points(case):
        fp = FormulationPoint(omega, w0, label)
        form.points.append(fp)
        point = by_point.get((omega, w0))
        for e in elements:
            over = formulation_overrides(case, e, prof.fe_response)
            base = {**prof.fe_response, **over}

            def fail(msg, e=e, fp=fp):
                fp.failed.setdefault(e, msg)
                form.notes.setdefault(e, []).append(msg)

            name = f"{LABELS[e]} window at {fp.name}"
            out.append(planned(name, name, partial(window_job, fp, point, base), partial(fp.window.__setitem__, e),
                               FE_RUNS, fail))
            if e not in form.window_only and prof.fe_refine:
                def window_fine(e=e, base=base, fp=fp, point=point):
                    if e in fp.window:
                        return window_job(fp, point, {**base, **fe_refined(fp.window[e], case)})
                out.append(planned(f"{name}, refined", f"{LABELS[e]} window refinement at {fp.name}", window_fine,
                                   partial(fp.window_refined.__setitem__, e), FE_CHECKS, note(e)))
            if e in form.window_only or point is None:
                continue

            def steady(over=over, point=point):
                return runner.fe_job(point.omega, point.w0, point.rom.get(prof.fe_start), extra=over)
            name = f"{LABELS[e]} steady state at {fp.name}"
            out.append(planned(name, name, steady, partial(fp.steady.__setitem__, e), FE_RUNS, fail))
            if prof.fe_refine:
                def steady_fine(e=e, over=over, fp=fp, point=point):
                    if e in fp.steady:
                        return runner.fe_job(point.omega, point.w0, point.rom.get(prof.fe_start),
                                             extra={**over, **fe_refined(fp.steady[e], case)})
                out.append(planned(f"{name}, refined", name, steady_fine, partial(fp.refined.__setitem__, e),
                                   FE_CHECKS, fail))
    return out


def window_amplitude(r: ResponseResult) -> float:
    """The response point's amplitude (half peak-to-peak) over the last excitation period of a run."""
    return steady_state(r.t, r.channels["tip"], r.omega, 1).amplitude


def window_difference(r: ResponseResult, ref: ResponseResult, channel: str = "tip") -> tuple[np.ndarray, np.ndarray]:
    """(t - t0, r - ref) of a channel over the common time of two runs from the same start."""
    t = ref.t
    keep = t <= r.t[-1] + 1e-12
    y = np.interp(t[keep], r.t, np.asarray(r.channels[channel])) - np.asarray(ref.channels[channel])[keep]
    return t[keep] - t[0], y


def fe_remaining(fe: ResponseResult) -> float:
    """Predicted relative distance of the FE run's last window from its steady state (nan without)."""
    v = (fe.info.get("steady") or {}).get("remaining")
    return float(v) if v is not None else float("nan")


def _rel_pct(a: float, b: float) -> float:
    return (a - b) / b * 100.0 if b else float("nan")


def _richardson_pct(a: np.ndarray, b: np.ndarray, element: str) -> np.ndarray:
    """|omega_h - omega_0| / omega_0 x 100 from meshes h and h/2 (module docstring)."""
    w0 = richardson(a, b, ORDER[element])
    return np.abs(a - w0) / w0 * 100.0


def table(form: Formulations | None) -> pd.DataFrame:
    """Formulation x quantity, long form: per (quantity, element) its value, uncertainty (%) and what it is, the
    difference from the own element (%), whether that is beyond both uncertainties, and the wall time behind an
    amplitude. Quantities: ``omega_<k>``, ``A steady at <point>``, ``A window at <point>``."""
    cols = ["quantity", "kind", "point", "mode", "element", "own", "unit", "value", "uncertainty_pct",
            "uncertainty", "diff_pct", "beyond", "eb_limit_diff_pct", "explained", "note", "wall_time"]
    if form is None:
        return pd.DataFrame(columns=cols)
    rows: list[dict] = []
    own = form.own

    def add(quantity, kind, point, mode, unit, values: dict, unc: dict, what: dict, notes: dict,
            eb: dict | None = None, wall: dict | None = None):
        ref, u_ref = values.get(own), unc.get(own, np.nan)
        for e in form.elements:
            v, u = values.get(e), unc.get(e, np.nan)
            d = _rel_pct(v, ref) if v is not None and ref is not None else np.nan
            beyond, d_eb, explained = None, np.nan, ""
            if e != own and np.isfinite(d) and np.isfinite(u) and np.isfinite(u_ref):
                beyond = bool(abs(d) > u + u_ref)
            if eb and e in eb and ref is not None:
                d_eb = _rel_pct(eb[e], ref)
                # what the limit leaves: 1/EB_LIMIT of the effect and the round-off of its eigenproblem
                if beyond and abs(d_eb) <= u + u_ref + abs(d) / EB_LIMIT + EB_ROUNDOFF_PCT:
                    explained = (f"shear deformation and rotary inertia of the Simo-Reissner beam: "
                                 f"{d_eb:+.2g} % in its Euler-Bernoulli limit")
            rows.append({"quantity": quantity, "kind": kind, "point": point, "mode": mode, "element": e,
                         "own": e == own, "unit": unit, "value": np.nan if v is None else float(v), "uncertainty_pct": u,
                         "uncertainty": what.get(e, ""), "diff_pct": d if e != own else np.nan,
                         "beyond": beyond, "eb_limit_diff_pct": d_eb, "explained": explained,
                         "note": notes.get(e, ""), "wall_time": (wall or {}).get(e, np.nan)})

    m, md = form.modal, form.modal_doubled
    n = max((r.n for r in m.values()), default=0)
    fu = {e: _richardson_pct(m[e].omega, md[e].omega, e) for e in form.elements if e in m and e in md}
    for k in range(n):
        why = {e: ("; ".join(form.notes.get(e, [])) or "no modal result") for e in form.elements if e not in m}
        add(f"omega_{k + 1}", "frequency", "", k + 1, "rad/s",
            {e: float(m[e].omega[k]) for e in form.elements if e in m and k < m[e].n},
            {e: float(fu[e][k]) for e in fu if k < len(fu[e])},
            {e: "mesh doubling (Richardson)" for e in fu}, why,
            {e: float(r.omega[k]) for e, r in form.modal_eb.items() if k < r.n})
    for fp in form.points:
        where = fp.label or fp.name
        vals, unc, what, notes = {}, {}, {}, {}
        for e in form.elements:
            r = fp.steady.get(e)
            if r is None:
                notes[e] = fp.failed.get(e) or ("window only in this profile" if e in form.window_only
                                                else "no steady run")
                continue
            vals[e] = r.amplitude
            rem = 100.0 * fe_remaining(r)
            fine = fp.refined.get(e)
            if fine is not None:
                ch = abs(_rel_pct(fine.amplitude, r.amplitude))
                unc[e] = ch + rem          # nan (not judged) without a settling estimate
                what[e] = f"refinement {ch:.2g} % + settling remaining {rem:.2g} %"
            else:
                what[e] = f"no refinement run; settling remaining {rem:.2g} %"
            notes[e] = r.ended if r.ended == "converged" else f"NOT settled ({r.ended})"
        add(f"A steady at {where}", "steady amplitude", where, None, "m", vals, unc, what, notes,
            wall={e: r.wall_time for e, r in fp.steady.items()})
        vals, unc, what, notes = {}, {}, {}, {}
        for e in form.elements:
            r = fp.window.get(e)
            if r is None:
                notes[e] = fp.failed.get(e, "no window run")
                continue
            vals[e] = window_amplitude(r)
            fine = fp.window_refined.get(e)
            if fine is not None:
                unc[e] = abs(_rel_pct(window_amplitude(fine), vals[e]))
                what[e] = "refinement (2x elements, h/2)"
            else:
                what[e] = ("no refinement run in this profile" if e in form.window_only or not form.refine
                           else "its refinement run failed")
            s, s_own, w_own = fp.steady.get(e), fp.steady.get(own), fp.window.get(own)
            if s is not None:
                notes[e] = f"{_rel_pct(vals[e], s.amplitude):+.2g} % from its steady A"
            elif s_own is not None and w_own is not None:
                # the settling uncertainty of a window-only formulation: how far the own element's
                # window lies from its steady state (the start transient is common to both)
                notes[e] = (f"no steady run in this profile; {LABELS[own]}'s window A lies "
                            f"{_rel_pct(window_amplitude(w_own), s_own.amplitude):+.2g} % from its steady A")
        add(f"A window at {where}", "window amplitude", where, None, "m", vals, unc, what, notes,
            wall={e: r.wall_time for e, r in fp.window.items()})
    return pd.DataFrame(rows, columns=cols)


def metrics(form: Formulations | None, tab: pd.DataFrame, metric_cls) -> list:
    """The ``fe_formulation_*_<ELEMENT>`` metrics of every formulation but the own, as ``metric_cls``."""
    out = []
    if form is None:
        return out
    kinds = {"fe_formulation_freq_rel_err_pct_max": "frequency",
             "fe_formulation_amp_rel_err_pct_max": "steady amplitude",
             "fe_formulation_window_amp_rel_err_pct_max": "window amplitude"}
    for e in form.elements:
        if e == form.own:
            continue
        notes = "; ".join(dict.fromkeys(form.notes.get(e, [])))
        for prefix in FORMULATION_PREFIXES:
            key = f"{prefix}_{e}"
            if prefix == "fe_formulation_window_diff_pct_max":
                runs = [(fp.window.get(e), fp.window.get(form.own)) for fp in form.points]
                ok = bool(runs) and all(r is not None and ref is not None for r, ref in runs)
                worst = max(float(np.max(np.abs(window_difference(r, ref)[1]))) / window_amplitude(ref) * 100.0
                            for r, ref in runs) if ok else None
                out.append(metric_cls(key, worst, "" if ok else (notes or "no window runs")))
                continue
            rows = tab[(tab.kind == kinds[prefix]) & (tab.element == e)]
            d = rows.diff_pct.to_numpy(float)
            if len(d) and np.all(np.isfinite(d)):
                out.append(metric_cls(key, float(np.max(np.abs(d)))))
            else:
                reason = notes or "no result"
                if prefix == "fe_formulation_amp_rel_err_pct_max" and e in form.window_only:
                    reason = "window only in this profile (fe_formulation_window_only); the full profile runs it"
                out.append(metric_cls(key, None, reason))
    return out


def finding(tab: pd.DataFrame) -> dict | None:
    """Do the FE formulations agree within their uncertainties (where both are known)? ``{"agree",
    "explained", "sentence", "brief", "beyond": [rows]}``; ``None`` without a comparison."""
    if tab is None or tab.empty or not (tab.diff_pct.notna()).any():
        return None
    others = tab[tab.diff_pct.notna()]
    judged = others[others.beyond.notna()]
    bad = judged[judged.beyond.astype(bool)]
    worst = others.iloc[int(np.argmax(np.abs(others.diff_pct.to_numpy(float))))]
    own = LABELS.get(str(tab[tab.own].element.iloc[0]), "the case's own element") if tab.own.any() else \
        "the case's own element"
    names = ", ".join(LABELS.get(e, e) for e in dict.fromkeys(others.element))
    unexplained = bad[bad.explained == ""]
    brief = None             # the findings box's short form where every difference is explained
    if bad.empty:
        s = (f"The FE formulations agree: {names} against {own} within their uncertainties at each of "
             f"{len(judged)} quantities with both uncertainties measured (largest difference "
             f"{worst.diff_pct:+.2g} %, {LABELS.get(worst.element, worst.element)} {worst.quantity}).")
    else:
        b = bad.iloc[int(np.argmax(np.abs(bad.diff_pct.to_numpy(float))))]
        s = (f"The FE formulations disagree beyond their uncertainties at {len(bad)} of {len(judged)} quantities: "
             f"worst {LABELS.get(b.element, b.element)} {b.quantity} {b.diff_pct:+.3g} % against {own} "
             f"(uncertainties {b.uncertainty_pct:.2g} % and "
             f"{float(tab[(tab.quantity == b.quantity) & tab.own].uncertainty_pct.iloc[0]):.2g} %)")
        if unexplained.empty:
            eb = bad.eb_limit_diff_pct.to_numpy(float)
            s += (f"; every one is a Beam2D frequency, and is the physics of that beam (shear deformation and "
                  f"rotary inertia, which the Euler-Bernoulli ANCF and corotational beams leave out): in its "
                  f"Euler-Bernoulli limit Beam2D is within {np.max(np.abs(eb)):.2g} % of {own}, inside the "
                  f"uncertainties.")
            brief = (f"{len(bad)} of {len(judged)} quantities differ beyond the uncertainties, every one a Beam2D "
                     f"frequency: its shear deformation and rotary inertia (in its Euler-Bernoulli limit within "
                     f"{np.max(np.abs(eb)):.2g} % of {own}).")
        else:
            u = unexplained.iloc[int(np.argmax(np.abs(unexplained.diff_pct.to_numpy(float))))]
            s += (f"; {len(unexplained)} of them not explained by a modelling difference (worst "
                  f"{LABELS.get(u.element, u.element)} {u.quantity} {u.diff_pct:+.3g} %).")
    unjudged = len(others) - len(judged)
    if unjudged:
        s += f" {unjudged} difference{'s' if unjudged != 1 else ''} without a measured uncertainty not judged."
    return {"agree": bool(bad.empty), "explained": bool(unexplained.empty), "sentence": s, "brief": brief or s,
            "beyond": bad.to_dict(orient="records")}
