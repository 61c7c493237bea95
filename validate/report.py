"""The validation report of one case: ``reports/<case>/``.

Layout of a report directory::
    index.html          static page (no server needed), figures referenced beside it
    figures/*.png       matplotlib figures (:mod:`validate.figures`)
    tables/*.csv        every table of the comparison
    summary.json        every metric with its threshold and pass/fail, the paper's figures beside
                        this project's, what is missing and why, provenance of every result
    compare.ipynb       the comparison notebook (:mod:`validate.notebook`)

The directory is written under a temporary name beside its final place and swapped in with one
atomic rename (``renameat2(RENAME_EXCHANGE)``): an interrupted run leaves the previous report as it was.
"""
from __future__ import annotations

import ctypes
import datetime as _dt
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from . import __version__, curves, figures, notebook_exec
from .cache import Cache
from .case import METRICS, Case, level_text
from .check import Verdict, evaluate
from .compare import VOLATILE_FIELDS, Comparison, compare, rom_curves
from .fe_hb import uncertainty_text
from .findings import headline, slewing_findings
from .formulations import LABELS, finding
from .jsonout import strict
from .notebook import build_notebook, write_notebook
from .paths import output_dir, page_name, write_manifest
from .pipeline import CaseResults, collect
from .profiles import Profile
from .text import TEMPLATES


def _records(df) -> list[dict]:
    return [] if df is None else df.to_dict(orient="records")


def summary(results: CaseResults, cmp: Comparison, verdicts: list[Verdict], wall_time: float,
            cache: Cache | None = None) -> dict:
    """Everything ``summary.json`` holds (see the module docstring), JSON-safe."""
    case = results.case
    ss_ref = dict(case.reference.steady_state)
    out = {
        "case": case.name, "title": case.title, "case_file": case.path, "case_hash": case.hash(),
        "profile": results.profile.name, "profile_tweaks": list(results.profile.tweaks),
        "profile_settings": results.profile.__dict__,
        "version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "wall_time_s": wall_time,
        "passed": not any(v.failed for v in verdicts),
        "metrics": [v.as_dict() for v in verdicts],
        "frequencies": _records(cmp.tables.get("frequencies")),
        "mac_diagonal": np.diag(cmp.extra["mac"]) if "mac" in cmp.extra else None,
        "steady_state": _records(cmp.tables.get("steady_state")),
        "paper_steady_state": {
            "source": case.reference.source, **ss_ref,
            "note": "max relative error GMM vs ANSYS of the beam-2 tip displacement / velocity amplitude "
                    "(chen2022 Fig. 6); this project's same measure is amp_rel_err_pct / "
                    "vel_rel_err_pct of each ROM variant in steady_state"} if ss_ref else None,
        "harmonics": _records(cmp.tables.get("harmonics")),
        "jumps": _records(cmp.tables.get("jumps")),
        "missing": [{"section": m.section, "reason": m.reason} for m in cmp.missing],
        "curve_findings": [c.as_dict() for c in cmp.extra.get("curves") or []],
        "curve_headline": curves.headline(cmp.extra["curves"]) if cmp.extra.get("curves") else None,
        "fe_curves": [fe_curve_row(w0, c) for w0, c in sorted(results.fe_curves.items())],
        "fe_verification": _records(cmp.tables.get("fe_verification")),
        "findings": [f.as_dict() for f in findings_of(cmp)],
        "formulations": _records(cmp.tables.get("formulations")),
        "formulation_finding": finding(cmp.tables.get("formulations")),
        "provenance": results.provenance(),
    }
    if "period_doubling" in cmp.extra:
        out["period_doubling"] = {**cmp.extra["period_doubling"], **{k: _records(cmp.tables.get(k)) for k in (
            "period_doubling", "saturation", "multiple_scales", "multiple_scales_convergence")}}
    if cache is not None:
        root = Path(cache.root).resolve()
        here = Path.cwd().resolve()
        # relative when under the run directory: committed reports name no machine's paths
        out["cache"] = {"dir": str(root.relative_to(here)) if root.is_relative_to(here) else str(root),
                        **cache.stats.as_dict()}
    return strict(out)[0]      # JSON-safe: NaN and inf None, numpy as Python


def _caption(kind: str, **context) -> tuple[str, str]:
    """The title and caption of a figure of ``kind`` (a macro of ``templates/captions.j2``)."""
    text = str(getattr(TEMPLATES.get_template("captions.j2").module, kind)(context))
    title, caption = text.strip().split("\n\n", 1)
    return " ".join(title.split()), " ".join(caption.split())


def _figures(results: CaseResults, cmp: Comparison, fig_dir: Path, bar) -> list[dict]:
    """Write every figure the data allow; return [{file, title, caption, name}]."""
    out = []
    point = results.case.response.label if results.case.response is not None else "the response point"
    force = results.case.force_driven

    def add(name, draw, kind=None, **context):
        bar.set_postfix_str(name, refresh=True)
        draw(fig_dir / f"{name}.png")
        title, caption = _caption(kind or name, point=point, force=force, level=lambda v: level_text(v, force),
                                  **context)
        out.append({"file": f"figures/{name}.png", "title": title, "caption": caption, "name": name})

    if results.slewing is not None:
        for g in results.slewing.gear_ratios:
            if any(np.isclose(r.gear_ratio, g) for r in results.slewing.responses.values()):
                add(f"slewing_Ng_{g:g}", lambda p, g=g: figures.slewing_histories(results.slewing, g, p), "slewing",
                    g=g)
    if results.fe_curves:
        add("response_curves", lambda p: figures.response_curves(rom_curves(results), results.fe_curves, p,
                                                                  force=force))
    pdr = getattr(results, "period_doubling", None)
    if pdr:
        study = results.case.excitation.period_doubling
        add("period_doubling_force", lambda p: figures.period_doubling_force(pdr, p), study=study)
        add("period_doubling_frequency", lambda p: figures.period_doubling_frequency(pdr, p), study=study)
    seeded = getattr(results, "fe_seeded", None)
    if seeded is not None:
        reference = cmp.extra["period_doubling"]["seeded_reference"]
        add("seeded_spectrum", lambda p: figures.seeded_spectrum(seeded, reference, p), seeded=seeded)
    ft = cmp.tables.get("frequencies")
    if ft is not None:
        add("frequency_errors", lambda p: figures.frequency_errors(ft, p))
    if "mac" in cmp.extra:
        add("mac", lambda p: figures.mac_matrix(cmp.extra["mac"], p))
    if "mac_mass" in cmp.extra:
        mm, m = cmp.extra["mac_mass"], cmp.extra["mac"]
        k = min(m.shape)
        off = lambda a: float(np.max(a[:k, :k] - np.diag(np.diag(a[:k, :k]))))   # noqa: E731
        add("mac_mass", lambda p: figures.mac_matrix(mm, p), off_mass=off(mm), off_plain=off(m))
    if results.gmm_modal is not None:
        add("mode_shapes", lambda p: figures.mode_shapes(results.case, results.gmm_modal, results.fe_modal, p))
    for i, pt in enumerate(results.steady):
        if not pt.rom and pt.fe is None:
            continue
        sfx = f"_{i + 1}" if len(results.steady) > 1 else ""
        add(f"time_overlay{sfx}", lambda p, pt=pt: figures.time_overlay(pt, p, force=force), "time_overlay", pt=pt)
        add(f"poincare{sfx}", lambda p, pt=pt: figures.poincare(pt, p), "poincare", pt=pt)
    ht = cmp.tables.get("harmonics")
    if ht is not None and len(ht):
        add("spectra", lambda p: figures.spectra(ht, p))
    form, ftab = cmp.extra.get("formulations"), cmp.tables.get("formulations")
    if form is not None and ftab is not None and len(ftab):
        own = LABELS.get(form.own, form.own)
        add("formulation_frequencies", lambda p: figures.formulation_frequencies(ftab, p), own=own)
        for i, fp in enumerate(form.points):
            if not fp.window:
                continue
            sfx = f"_{i + 1}" if len(form.points) > 1 else ""
            add(f"formulation_overlay{sfx}", lambda p, fp=fp, own=form.own: figures.formulation_overlay(
                fp, own, results.profile.fe_start, p, force=force), "formulation_overlay", fp=fp, own=own,
                window_periods=form.window_periods, start=results.profile.fe_start)
    if results.linear_frc is not None or results.sweeps:
        w0s = sorted({p.w0 for p in results.steady}) or (list(results.linear_frc["w0"][-1:])
                                                            if results.linear_frc is not None else [])
        for w0 in w0s:
            add(f"frc_w0_{w0:g}", lambda p, w0=w0: figures.frc(results.sweeps, results.linear_frc, results.steady, w0,
                                                                p, force=force), "frc", w0=w0,
                linear=results.linear_frc is not None)
    if results.sweeps:
        swept = sorted({s.fixed for ss in results.sweeps.values() for s in ss})
        add("frc_family", lambda p: figures.frc_family(results.sweeps, p, force=force), swept=swept,
            profile=results.profile.name)
    return out


#: the unit of every dimensional column of the report's CSV tables, appended to its name on disk
#: (SI throughout, percentages as ``_pct``): the pages state theirs in every header
CSV_UNITS = {
    **{c: "rad_per_s" for c in ("omega", "gmm", "fe", "paper_gmm", "paper_fem", "omega_at_max", "jumps", "folds")},
    **{c: "m" for c in ("w0", "amp", "h1", "mean", "fe_amp", "fe_mean", "max_amp", "peak_tip", "branches",
                        "h0", "h1", "h2", "h3", "h4", "h5")},
    **{c: "m_per_s" for c in ("vel_amp", "fe_vel_amp")},
    **{c: "s" for c in ("wall_time", "t_end")},
    **{c: "rad" for c in ("max_slope", "theta_end")},
    "phase_diff_deg": "",
}


def csv_columns(df):
    """``df`` with each dimensional column named with its unit (:data:`CSV_UNITS`)."""
    return df.rename(columns={c: f"{c}_{CSV_UNITS[c]}" for c in df.columns if CSV_UNITS.get(c)})


def _write_tables(cmp: Comparison, verdicts: list[Verdict], table_dir: Path) -> list[str]:
    table_dir.mkdir(parents=True, exist_ok=True)
    names = []
    for name, df in cmp.tables.items():
        if df.empty:
            continue
        csv_columns(df).to_csv(table_dir / f"{name}.csv", index=(name in ("mac", "mac_mass")), float_format="%.8g")
        names.append(f"tables/{name}.csv")
    pd.DataFrame([v.as_dict() for v in verdicts]).to_csv(table_dir / "metrics.csv", index=False,
                                                        float_format="%.8g")
    names.append("tables/metrics.csv")
    return names


def render(template: str, **context) -> str:
    """One page of ``validate/templates`` (:data:`validate.text.TEMPLATES`)."""
    return TEMPLATES.get_template(template).render(**context)


def _html(results: CaseResults, cmp: Comparison, verdicts, figs, tables, summ, fe_frc_page: str | None = None) -> str:
    found = findings_of(cmp)
    force = results.case.force_driven
    return render(
        "report.html.j2", level=lambda v, mm=False: level_text(v, force, mm),
        level_name=" ".join(results.case.excitation.level) if results.case.excitation is not None else "w0 m",
        point=results.case.response.label if results.case.response is not None else "the response point",
        case=results.case, profile=results.profile, summary=summ, verdicts=verdicts,
        findings=found, headline=headline(found) if found else "", agreement_pct=found[0].band if found else None,
        check_groups=check_groups(verdicts), fe_orbits=fe_orbits(cmp),
        figures={f["name"]: f for f in figs}, figure_list=figs, tables=tables,
        records={name: df.to_dict(orient="records") for name, df in cmp.tables.items() if not df.empty},
        missing=cmp.missing, fe_frc_page=fe_frc_page, formulations=formulation_rows(cmp.tables.get("formulations")),
        formulation_own=(cmp.extra["formulations"].own if "formulations" in cmp.extra else None),
        pd_study=results.case.excitation.period_doubling if results.case.excitation is not None else None,
        pd=cmp.extra.get("period_doubling"))


def fe_curve_row(w0: float, c) -> dict:
    """What the report says of one FE curve: its size, harmonics, folds and its truncation's
    measured uncertainty (the harmonic and mesh audits)."""
    audit = c.info.get("harmonic_audit") or {}
    return {"w0": w0, "points": len(c.values), "unstable": int(np.sum(~c.stable)), "folds": [f["at"] for f in c.folds],
            "h_max": int(np.max(c.harmonics)) if c.harmonics is not None and len(c.harmonics) else None,
            "audit": audit.get("max_change"), "uncertainty": uncertainty_text(c),
            "wall_time": c.wall_time, "complete": c.complete, "ended": c.ended,
            "peak": c.peak}


def findings_of(cmp: Comparison) -> list:
    """The slewing findings (:mod:`validate.findings`); the other cases' are read off their curves."""
    slewing = cmp.extra.get("slewing_results")
    return [] if slewing is None else slewing_findings(slewing)


def fe_orbits(cmp: Comparison) -> dict[str, dict]:
    """Per steady point whether its FE orbit is stable, and a line that says so with its harmonics
    and largest Floquet multiplier."""
    st = cmp.tables.get("steady_state")
    out = {}
    for r in ([] if st is None or "model" not in st else st[st.model == "FE"].itertuples()):
        if r.ended == "failed":
            continue
        stable = r.ended == "converged"
        out[str(r.point)] = {"stable": stable, "text": f"FE: {'stable' if stable else 'UNSTABLE'} orbit by harmonic "
                             f"balance (H = {int(r.H)}, largest |μ| = {float(r.max_multiplier):.6f})"}
    return out


def formulation_rows(tab) -> dict | None:
    """The formulation x quantity table for the page: ``{"elements": [...], "rows": [{quantity,
    unit, scale, cells: {element: row}}]}`` (:func:`validate.formulations.table`)."""
    if tab is None or tab.empty:
        return None
    elements = list(dict.fromkeys(tab.element))
    rows = []
    for q, g in tab.groupby("quantity", sort=False):
        unit = str(g.unit.iloc[0])
        rows.append({"quantity": q, "unit": "mm" if unit == "m" else unit, "scale": 1e3 if unit == "m" else 1.0,
                     "cells": {r["element"]: r for r in g.to_dict(orient="records")}})
    return {"elements": elements, "labels": {e: LABELS.get(e, e) for e in elements}, "rows": rows}


def check_groups(verdicts) -> list[dict]:
    """The checks table by what it checks (the registry's groups, in registry order): per group
    the verdicts with a limit and, folded away, those without."""
    order = list(dict.fromkeys(m.group for m in METRICS.values()))
    groups: dict[str, dict] = {}
    for v in verdicts:
        g = METRICS[v.key].group if v.key in METRICS else "other"
        d = groups.setdefault(g, {"group": g, "checked": [], "unchecked": []})
        d["unchecked" if v.status == "unchecked" else "checked"].append(v)
    return sorted(groups.values(), key=lambda d: order.index(d["group"]) if d["group"] in order else len(order))


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two existing paths (Linux renameat2); False where unsupported."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (22, 38, 95):        # EINVAL, ENOSYS, EOPNOTSUPP: this file system cannot
        return False
    raise OSError(err, os.strerror(err), str(a))


def replace_dir(new: Path, final: Path) -> None:
    """Put directory ``new`` at ``final``; the previous ``final`` (if any) is removed only after
    the new one is in place. With an atomic exchange there is no moment without a report; the
    fallback (two renames) leaves ``.<name>.old-*`` beside it, which :func:`recover` restores."""
    if not final.exists():
        os.rename(new, final)
        return
    if _exchange(new, final):
        shutil.rmtree(new)          # ``new`` now holds the previous report
        return
    old = final.with_name(f".{final.name}.old-{os.getpid()}")
    os.rename(final, old)
    os.rename(new, final)
    shutil.rmtree(old)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


def recover(final: Path) -> None:
    """Clean up after an earlier interrupted run: restore a previous report left aside by the
    two-rename fallback, and delete temporary directories of processes that are gone."""
    parent = final.parent
    if not parent.is_dir():
        return
    for p in parent.glob(f".{final.name}.old-*"):
        if not final.exists():
            os.rename(p, final)
        else:
            shutil.rmtree(p, ignore_errors=True)
    for p in parent.glob(f".{final.name}.tmp-*"):
        try:
            pid = int(p.name.rsplit("-", 2)[-2])
        except (ValueError, IndexError):
            continue
        if not _alive(pid):
            shutil.rmtree(p, ignore_errors=True)


#: what changes from one run of the same report to the next (when, how long, what the cache held):
#: kept out of summary.json (as :data:`validate.compare.VOLATILE_FIELDS` out of the tables), in :data:`RUN_FILE`
VOLATILE = ("created", "wall_time_s", "cache")
RUN_FILE = "run.json"


def split_volatile(summ: dict) -> tuple[dict, dict]:
    """(the summary without what changes from run to run, that part: the report's time and cache
    counts and the provenance with every result's time of computation)."""
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in VOLATILE_FIELDS}
        return [strip(x) for x in v] if isinstance(v, list) else v

    run = {k: summ[k] for k in VOLATILE if k in summ}
    run["provenance"] = summ.get("provenance")
    return strip({k: v for k, v in summ.items() if k not in VOLATILE}), run


def write_report(case: Case, profile: Profile, out: str | Path = "reports", cache: Cache | None = None,
                 progress: bool = True, results: CaseResults | None = None,
                 overrides: tuple[str, ...] = (), execute_notebook: bool = False,
                 executor=None) -> tuple[Path, dict]:
    """Compute (through the cache, the independent runs on ``executor``), compare and write
    ``<out>/<case.name>/``; with ``execute_notebook`` the notebook's cells run on the cached results
    (:mod:`validate.notebook_exec`), so the written notebook shows them.

    Returns
    -------
    (Path, dict)
        The report directory and its summary.
    """
    cache = cache or Cache()
    final = output_dir(out, case.name, "report")   # never <out> itself, never outside it, never a user's folder
    recover(final)
    t0 = time.perf_counter()
    if results is None:
        results = collect(case, profile, cache, progress=progress, executor=executor)
    cmp = compare(results)
    verdicts = evaluate(cmp.metrics, case.thresholds.values)
    wall = time.perf_counter() - t0
    tmp = Path(tempfile.mkdtemp(prefix=f".{case.name}.tmp-{os.getpid()}-", dir=final.parent))
    try:
        with tqdm(total=5, desc=f"{case.name}: writing report", disable=not progress,
                  leave=False) as bar:
            figs = _figures(results, cmp, tmp / "figures", bar)     # steps: figures, tables, summary, notebook, html
            bar.update()
            tables = _write_tables(cmp, verdicts, tmp / "tables")
            bar.update()
            summ = summary(results, cmp, verdicts, wall, cache)
            kept, run = split_volatile(summ)
            (tmp / "summary.json").write_text(json.dumps(kept, indent=1, allow_nan=False) + "\n")
            (tmp / RUN_FILE).write_text(json.dumps(run, indent=1, allow_nan=False) + "\n")
            bar.update()
            nb = build_notebook(case, profile, notebook_dir=final, cache=cache, overrides=overrides)
            if execute_notebook:
                # executed beside the final place (same depth): its relative paths resolve alike
                why = notebook_exec.execute(nb, tmp)
                if why:
                    print(f"warning: {case.name}: {why}", file=sys.stderr)
            write_notebook(nb, tmp / "compare.ipynb")
            bar.update()
            page = final.parent / page_name(case.name) / "index.html"      # a gmmval fe-frc page beside it
            link = f"../{page.parent.name}/index.html" if page.is_file() else None
            (tmp / "index.html").write_text(_html(results, cmp, verdicts, figs, tables, kept, link))
            write_manifest(tmp, "report", case.name)
            bar.update()
        os.chmod(tmp, 0o755)
        replace_dir(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final, summ
