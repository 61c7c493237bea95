"""The page of the FE frequency-response curves (``gmmval fe-frc``): written (:func:`write_page`:
index.html, figures, tables, summary.json, swapped in whole), read back (:func:`load_page`, the
same page through a round trip), refined in place by the current solver (:func:`refine_page`:
the FE orbits and the mesh study, and the ROMs at another mode count, :func:`rom_side`), and what
the cache holds of a page run in progress (:func:`judge_status`).
"""
from __future__ import annotations

import numpy as np

from . import fe_judge
from .case import Case
from .fe_frc import FrcCurve, FrcSettings, summary
from .fe_judge import (PointMap, _start_orbits, _two_level, against_judged, against_orbits, against_step_converged,
                       judge_job, judge_points)
from .fe_sweep import DISTINCT_REL


#: marker and colour of the FE runs by the ROM whose orbit started them
START_STYLE = {"LAGRANGE": ("o", "tab:green"), "CNDM": ("s", "tab:blue"), "INDM": ("^", "tab:orange"),
               "LINEAR": ("v", "0.5")}


def figure(curve: FrcCurve, path=None):
    """Every ROM's HB response curve (stable solid, unstable dashed, folds as diamonds) and the FE
    runs, marked by the ROM orbit they started from (filled: settled; open: stopped at t_max)."""
    from .figures import STYLE, _branches, _fig, _legend, _save

    fig, ax = _fig(h=4.6)
    for m, s in curve.sweeps.items():
        _branches(ax, s, f"{m} (HB)", color=STYLE.get(m, {}).get("color"))
    r = curve.runs[np.isfinite(curve.runs["fe_amplitude"].to_numpy(float))]
    for m, (mk, col) in START_STYLE.items():
        g = r[r["start_model"] == m]
        if g.empty:
            continue
        ok = g["ended"] == "converged"
        ax.plot(g["omega"][ok], 1e3 * g["fe_amplitude"][ok], mk, color="black", mfc=col, ms=6, zorder=5,
                label=f"FE from {m} orbit (settled)")
        if (~ok).any():
            ax.plot(g["omega"][~ok], 1e3 * g["fe_amplitude"][~ok], mk, color=col, mfc="none", ms=6, zorder=5,
                    label=f"FE from {m} orbit (not settled)")
    ax.plot([], [], color="0.3", ls=(0, (3, 2)), label="unstable branch")
    ax.plot([], [], "D", color="0.3", mfc="white", ms=4.5, label="fold (jump)")
    ax.set_xlabel("Ω (rad/s)")
    ax.set_ylabel("tip amplitude v2(l2) (mm)")
    ax.set_ylim(bottom=0)
    ax.set_xlim(*curve.runs["omega"].agg(["min", "max"]).to_numpy() + np.array([-0.05, 0.05]))
    ax.grid(alpha=0.3)
    _legend(fig, 3)
    ax.set_title(f"FE frequency response on every branch, w0 = {curve.w0:g} m", fontsize=10)
    return _save(fig, path)


#: the FE runs' columns and their names (with units) in the page's tables/fe_frc_runs_w0_*.csv
RUN_COLUMNS = {"omega": "omega_rad_per_s", "w0": "w0_m", "start_amplitude": "start_amplitude_m",
               "start_mean": "start_mean_m", "fe_amplitude": "fe_amplitude_m", "fe_mean": "fe_mean_m",
               "fe_limit": "fe_limit_m", "remaining": "remaining_frac", "sim_time": "sim_time_s",
               "wall_time": "wall_time_s", "cpu_time": "cpu_time_s"}
#: the ROM-order study's stages as write_page files them in summary.json and tables/
PAGE_STAGES = (("step", "fe_step_refinement"), ("judge", "fe_judge"), ("mesh", "fe_mesh"), ("orbits", "fe_orbits"))


def write_page(case: Case, settings: FrcSettings, curves: list[FrcCurve], out, orders: dict | None = None,
               keep_figures=None) -> "Path":
    """Write ``<out>/<case>_fe_frc/`` (index.html, figures/, tables/, summary.json) under a
    temporary name and swap it in, as the report does; ``keep_figures``: a page directory whose
    response-curve figures are copied in place of drawing them (curves read back by
    :func:`load_page` have no ROM sweeps to draw)."""
    import json
    import os
    import shutil
    import tempfile
    from pathlib import Path

    import jinja2

    from .paths import output_dir, page_name, write_manifest
    from .report import _fmt, replace_dir

    final = output_dir(out, page_name(case.name), "fe-frc")
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent))
    try:
        (tmp / "figures").mkdir()
        (tmp / "tables").mkdir()
        for c in curves:
            name = f"fe_frc_w0_{c.w0:g}.png"
            if keep_figures is not None:
                shutil.copy2(Path(keep_figures) / "figures" / name, tmp / "figures" / name)
            else:
                figure(c, tmp / "figures" / name)
            runs = c.runs.rename(columns=RUN_COLUMNS)
            runs.to_csv(tmp / "tables" / f"fe_frc_runs_w0_{c.w0:g}.csv", index=False, float_format="%.8g")
        summ = {"case": case.name, "case_hash": case.hash(), "settings": settings.to_dict(),
                "curves": summary(curves)}
        if orders is not None:
            from . import order_study as osd

            osd.figure(orders, tmp / "figures" / "rom_orders.png")
            import pandas as pd

            pd.DataFrame(orders["rows"]).to_csv(tmp / "tables" / "rom_orders.csv", index=False, float_format="%.8g")
            summ["rom_orders"] = {**orders["summary"], "force_runs": orders["force_runs"]}
            for stage, table in PAGE_STAGES:
                if orders.get(stage) is not None:
                    summ["rom_orders"][stage] = orders[stage]
                    pd.DataFrame(orders[stage]["points"]).to_csv(tmp / "tables" / f"{table}.csv", index=False,
                                                                 float_format="%.8g")
        (tmp / "summary.json").write_text(json.dumps(summ, indent=1, default=_plain) + "\n")
        env = jinja2.Environment(loader=jinja2.PackageLoader("validate", "templates"),
                                 autoescape=jinja2.select_autoescape(["html", "j2"]))
        env.filters["fmt"] = _fmt
        env.globals["two_level"] = _two_level
        by_row = PointMap((r, r) for r in (orders or {}).get("rows", []))
        env.globals["row_for"] = lambda p: by_row.get(p, {})
        html = env.get_template("fe_frc.html.j2").render(case=case, settings=settings, curves=curves,
                                                         case_file=f"cases/{Path(case.path).name}",
                                                         models=list(curves[0].rom) if curves else [],
                                                         orders=orders, distinct_rel=DISTINCT_REL)
        (tmp / "index.html").write_text(html)
        write_manifest(tmp, "fe-frc", case.name)
        os.chmod(tmp, 0o755)
        replace_dir(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def _plain(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def judge_status(case: Case, page, settings: FrcSettings, runs) -> list[dict]:
    """The judge runs (:func:`settling_judge`) of the points of a written page that the run
    layer's cache holds: what a page run in progress (or interrupted) has settled so far. The
    points come from the page's tables (rom_orders.csv, fe_step_refinement.csv and the FE runs
    per w0), so the judge's selection is the one the page's own numbers give; ``runs`` should
    not compute (``Runs(case, compute=False)``): a point whose start orbit is not cached is
    left out.

    Returns
    -------
    list of dict
        judge_points' dicts with amplitude_judge, ended_judge, sim_time_judge, remaining_judge, shift and, per
        ROM, ``<order>_err_judged`` against the judged amplitude and the page's
        ``<order>_err_converged``, plus the orbit's largest slope.
    """
    import pandas as pd
    from pathlib import Path

    from .order_study import ORDERS
    from .runs import Unavailable

    tables = Path(page) / "tables"
    rows = pd.read_csv(tables / "rom_orders.csv").to_dict("records")
    refined = tables / "fe_step_refinement.csv"
    step = {"points": pd.read_csv(refined).to_dict("records") if refined.exists() else []}
    curves = []
    for w0 in settings.w0s:
        g = pd.read_csv(tables / f"fe_frc_runs_w0_{w0:g}.csv").rename(columns={
            "omega_rad_per_s": "omega", "fe_amplitude_m": "fe_amplitude", "start_amplitude_m": "start_amplitude"})
        curves.append(FrcCurve(w0=w0, runs=g, roms=None, verdict={}))
    by_row = PointMap((r, r) for r in rows)
    out = []
    for p in judge_points(rows, step, curves):
        try:
            res = _start_orbits(case, runs, [p], settings)[(p["w0"], p["omega"], p["start"])]
        except (Unavailable, KeyError):
            continue
        j = judge_job(runs, p, res, settings)
        hit = runs.cache.get(j.key, j.decode)
        if hit is None:
            continue
        r = by_row.get(p)
        a = float(hit.amplitude)
        p.update(amplitude_judge=a, ended_judge=hit.ended, sim_time_judge=float(hit.sim_time),
                 remaining_judge=float(hit.info["steady"]["remaining"]), shift=a / p["fe_amplitude_converged"] - 1,
                 slope=float(r["slope"]))
        for o in ORDERS:
            p[f"{o}_err_judged"] = r[f"{o}_amplitude"] / a - 1
            p[f"{o}_err_converged"] = float(r[f"{o}_err_converged"])
        out.append(p)
    return out


def load_page(case: Case, page) -> tuple[FrcSettings, list[FrcCurve], dict]:
    """A page written by :func:`write_page` read back: its settings, its curves (the FE runs of
    tables/, the verdicts, peaks and ROM folds of summary.json; no ROM sweeps, so the page's own
    figures of them are the ones to keep) and its ROM-order study (rows from tables/rom_orders.csv,
    the stages from summary.json).

    Raises
    ------
    UserError
        Where ``page`` holds no such page, one without a ROM-order study, or one of another case
        (its ``case_hash``).
    """
    import json
    from pathlib import Path

    import pandas as pd

    from .errors import UserError

    page = Path(page)
    sj, rows_csv = page / "summary.json", page / "tables" / "rom_orders.csv"
    if not sj.exists() or not rows_csv.exists():
        raise UserError(f"{page}: no fe-frc page with a ROM-order study there (summary.json, tables/rom_orders.csv); "
                        f"expected the directory gmmval fe-frc writes")
    s = json.loads(sj.read_text())
    if s.get("case_hash") != case.hash():
        raise UserError(f"{sj}: case_hash {s.get('case_hash')!r} is not the one of {case.path} ({case.hash()!r}); "
                        f"expected the page of this case as it is now")
    st = {k: (tuple(v) if isinstance(v, list) else v) for k, v in s["settings"].items()}
    settings = FrcSettings(**{k: v for k, v in st.items() if k in FrcSettings.__dataclass_fields__})
    curves = []
    for w0 in settings.w0s:
        c = s["curves"][f"{w0:g}"]
        runs = pd.read_csv(page / "tables" / f"fe_frc_runs_w0_{w0:g}.csv").rename(
            columns={v: k for k, v in RUN_COLUMNS.items()})
        curves.append(FrcCurve(w0=float(w0), runs=runs, roms=None, verdict={"bistable": c["bistable"]},
                               orbits=c["orbits"], fe=c["fe"], rom=c["rom"]))
    ro = dict(s["rom_orders"])
    orders = {"rows": pd.read_csv(rows_csv).to_dict("records"), "force_runs": ro.pop("force_runs", [])}
    for stage, _ in PAGE_STAGES:
        orders[stage] = ro.pop(stage, None)
    orders["summary"] = ro
    return settings, curves, orders


def refine_page(case: Case, page, mesh_points: int, *, order_modes: int | None = None, runs=None, executor=None,
                progress: bool = True) -> tuple[FrcSettings, list[FrcCurve], dict]:
    """The last two stages of the ROM-order study of a written page (:func:`load_page`) by the
    current solver, without the page run before them: the FE orbits by shooting at the page's
    judged points (:func:`shooting_judge`, :func:`against_orbits`) and the mesh study at the
    ``mesh_points`` most sensitive of them (:func:`mesh_study`, :func:`mode_study`,
    :func:`against_mesh`); the FE curves, the step study and the judge as the page has them. With
    ``order_modes`` other than the page's, the ROM side too: the order study's ROMs with that many
    modes at the page's FE points (:func:`validate.order_study.order_study` on the FE orbits of its
    rows), judged again against the page's step study and judge. Returns what :func:`write_page`
    takes to write the page again."""
    from .errors import UserError

    settings, curves, orders = load_page(case, page)
    if orders.get("judge") is None:
        raise UserError(f"{page}: the page has no settling judge (summary.json rom_orders.judge); "
                        f"expected a page of gmmval fe-frc with its judge stage")
    order_modes = settings.order_modes if order_modes is None else int(order_modes)
    if order_modes != settings.order_modes:
        orders = rom_side(case, orders, order_modes, runs=runs, progress=progress)
    settings = FrcSettings(**{**settings.to_dict(), "mesh_points": int(mesh_points), "order_modes": order_modes})
    orders["orbits"] = fe_judge.shooting_judge(case, orders["judge"], settings, runs=runs, executor=executor,
                                               progress=progress)
    orders["rows"], orders["summary"] = against_orbits(orders["rows"], orders["summary"], orders["orbits"])
    fe_judge.mesh_stage(case, orders, settings, runs=runs, executor=executor, progress=progress)
    return settings, curves, orders


def rom_side(case: Case, orders: dict, modes: int, *, runs=None, progress: bool = True) -> dict:
    """The ROM-order study ``orders`` of a page (:func:`load_page`) with its ROMs at ``modes``
    modes: :func:`validate.order_study.order_study` at the FE orbits of its rows (curve, Omega, w0,
    amplitude and settling as the page's table has them), then against the page's step study
    (:func:`against_step_converged`) and judge (:func:`against_judged`); its FE stages kept. A new
    dict."""
    from . import order_study as osd
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    points = [osd.FeOrbit(r["curve"], float(r["omega"]), float(r["w0"]), float(r["fe_amplitude"]),
                          float(r["fe_remaining"])) for r in orders["rows"]]
    out = {**orders, **osd.order_study(runs, points, modes, progress)}
    out["rows"], out["summary"] = against_step_converged(out["rows"], out["summary"], out["step"])
    out["rows"], out["summary"] = against_judged(out["rows"], out["summary"], out["judge"])
    return out
