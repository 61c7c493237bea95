"""The fe-frc page: the FE's response curves by harmonic balance with continuation and the
Lagrangian ROM's truncation order judged against them.

For each w0 the FE curve (:func:`validate.fe_hb.curves`) beside the Lagrangian ROM of order 3, 5 and exact kinematics;
the force-response curve at the FE's peak frequency of the first w0; each ROM against the FE over every curve
(:mod:`validate.curves`) and its errors against the FE's beam slope; with ``--mesh`` and ``--verify`` the mesh study and
the time-domain check. Everything goes through the run layer's cache, so a page rebuilt from it costs seconds.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from . import curves as cv
from . import figures
from .compare import max_abs
from .executor import Failed
from .fe_hb import audit_text, describe
from .paths import write_file, write_manifest
from .report import recover, render, replace_dir

#: the Lagrangian ROM's truncation orders of the study: (label, order)
ORDERS = (("order 3", 3), ("order 5", 5), ("exact", "exact"))
#: the lower end of the force-response curve, as a fraction of the largest w0
FORCE_FROM = 0.02


def rom_curves(runs, w0s, lam_range, modes: int, executor=None) -> dict:
    """Every order's curve at every w0, {(label, w0): ResponseCurve}, computed together."""
    keys = [(label, w0) for w0 in w0s for label, _ in ORDERS]
    jobs = [runs.rom_curve_job("LAGRANGE", w0, *lam_range, modes, order) for w0 in w0s for _, order in ORDERS]
    out = runs.prefetch(jobs, executor, desc="ROM curves")
    return {k: o for k, o in zip(keys, out) if not isinstance(o, Failed)}


def force_response(runs, omega: float, w0_max: float, modes: int, executor=None):
    """The FE's and every order's curve in w0 at Omega = ``omega``, from :data:`FORCE_FROM` x
    ``w0_max`` to ``w0_max``: (FE curve or None, {label: curve})."""
    lo = FORCE_FROM * w0_max
    fe_job = runs.fe_curve_job("w0", omega, lo, w0_max)
    jobs = [fe_job] + [runs.rom_curve_job("LAGRANGE", omega, lo, w0_max, modes, order, "w0") for _, order in ORDERS]
    out = runs.prefetch(jobs, executor, desc="force-response curves")
    fe = None if isinstance(out[0], Failed) else out[0]
    return fe, {label: o for (label, _), o in zip(ORDERS, out[1:]) if not isinstance(o, Failed)}


def study(case, fe_curves: dict, roms: dict, force_fe, force_roms: dict) -> dict:
    """The order study's numbers: per curve and order the comparison (:func:`validate.curves.compare_curve`),
    and every compared orbit's error with the FE's slope there."""
    slope = case.rom.credible_slope
    rows, points = [], []
    named = [((label, w0), c, fe_curves.get(w0)) for (label, w0), c in roms.items()]
    named += [((label, "force"), c, force_fe) for label, c in force_roms.items()]
    for (label, where), c, fe in named:
        if fe is None or not len(c.values):
            continue
        cmp = cv.compare_curve(label, c, fe, slope)
        om, err, sl = cv.errors(c, fe, slope_b=fe.max_slope)
        rows.append({"order": label, "curve": "force response" if where == "force" else f"w0 = {1e3 * where:g} mm",
                     **{k: v for k, v in cmp.as_dict().items() if k in ("peak_error", "peak_shift", "max_error",
                                                                          "max_error_at", "max_error_credible",
                                                                          "false_folds", "missed_folds",
                                                                          "fold_shifts", "compared", "sentence")}})
        points += [{"order": label, "curve": where, "value": float(v), "error": float(e), "slope": float(s)}
                   for v, e, s in zip(om, err, sl)]
    return {"rows": rows, "points": points, "credible_slope": slope}


def write_page(case, page: Path, fe_curves: dict, roms: dict, force: tuple, numbers: dict, *, modes: int,
               lam_range, mesh=None, verify=None) -> Path:
    """Write the page into ``page`` (``<out>/<case>_fe_frc/``, checked by the caller before
    computing): written whole in a temporary folder beside it, then swapped in."""
    recover(page)
    page.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{page.name}.tmp-", dir=page.parent))
    try:
        figs = tmp / "figures"
        point = case.response.label if case.response is not None else "the response point"
        labelled = {(f"LAGRANGE {k[0]}", k[1]): c for k, c in roms.items()}
        figures.response_curves(labelled, fe_curves, figs / "response_curves.png")
        force_fe, force_roms = force
        if force_fe is not None:
            figures.response_curves({(f"LAGRANGE {k}", force_fe.fixed): c for k, c in force_roms.items()},
                                    {force_fe.fixed: force_fe}, figs / "force_response.png", parameter="w0")
        figures.error_vs_slope(numbers["points"], numbers["credible_slope"], figs / "error_vs_slope.png")
        # no timings: a committed page holds nothing that changes run to run
        html = render("fe_frc.html.j2", case=case, point=point, rows=numbers["rows"], force=force_fe, modes=modes,
                      fe=[(w0, fe_curves[w0]) for w0 in sorted(fe_curves)], lam_range=lam_range, mesh=mesh,
                      verify=verify, credible_slope=numbers["credible_slope"], audit_text=audit_text,
                      describe=lambda c: describe(c, timing=False))
        write_file(tmp / "index.html", lambda f: f.write(html))
        write_manifest(tmp, "fe-frc", case.name)
        replace_dir(tmp, page)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return page


def summary_lines(numbers: dict) -> list[str]:
    """A line per order: its largest error over every curve, overall and up to the credible slope."""
    out = []
    for label, _ in ORDERS:
        mine = [r for r in numbers["rows"] if r["order"] == label]
        e, ec, pk = (max_abs(r[k] for r in mine) for k in ("max_error", "max_error_credible", "peak_error"))
        if e is None:
            continue
        slope = numbers["credible_slope"]
        out.append(f"LAGRANGE {label}: |A/A_FE - 1| up to {100 * e:.3f} % over every curve"
                   + (f" ({100 * ec:.3f} % up to slopes of {slope:g} rad)" if ec is not None else "")
                   + (f"; at the peaks up to {100 * pk:.3f} %" if pk is not None else ""))
    return out
