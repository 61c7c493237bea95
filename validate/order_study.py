"""The ROM's kinematic order against the FE along the response curves: where the cubic model stops
being right, and whether order 5 or the exact kinematics stay right (issue 16, item 4).

The judge is the FE: every distinct settled orbit of the FE frequency-response curves
(:mod:`validate.fe_frc`, each w0) and a force-response curve at the resonance peak (FE runs at one
Omega over a list of w0, started on the LAGRANGE orbit, each until settled). Beside each FE
orbit, three Lagrangian ROMs of the same modes (``modes``, 8 by default: the peak amplitude moves by
0.06 % from 6 to 8 modes) are solved by harmonic balance at the same (Omega, w0):

- ``order 3``: the cubic model (:func:`gmm.lagrange.lagrange_rom`, ``order=3``, the paper's regime);
- ``order 5``: the energies one order further, quintic forces (``order=5``);
- ``exact``: the exact inextensible kinematics (:func:`gmm.kinematic.kinematic_rom`), the energies by
  quadrature of the reconstructed fields at every AFT time, no truncation in the slopes.

The order-3 and order-5 curves are traced through the FE Omegas by continuation
(:func:`gmm.hb_continuation.trace`), so inside a hysteresis zone every orbit is there; at each FE
orbit the stable ROM orbit of nearest amplitude is taken (the FE's own branch). The exact model,
whose Hill stability gmm does not evaluate, is solved by Newton from that order-5 orbit. The error
of each is e = A_ROM / A_FE - 1, plotted against the largest beam slope of the exact orbit (the
expansion variable of the truncation: the dropped terms of order 3 are slope^4 relative to the
linear ones, those of order 5 slope^6, ``tests/test_rom_order5.py``).

What is left when the kinematics are exact is the FE's own difference from the ROM: its finite
axial stiffness (the ROM is inextensible), its mesh and step, the ROM's mode truncation, and the FE
run's settling (each point's ``remaining``).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: the three ROMs, in the order of the tables, and their colours in the figure
ORDERS = ("order 3", "order 5", "exact")
COLORS = {"order 3": "tab:red", "order 5": "tab:blue", "exact": "black"}
#: the issue's bar for "right at the peak": |e| within this, up to slopes of CREDIBLE_SLOPE
TARGET = 0.003
CREDIBLE_SLOPE = 0.5
#: slopes over which the error's exponent is fitted along the force-response curve: below, the
#: FE's own floor (~1e-4) hides the truncation error of order 3; above, the next terms bend it
FIT_SLOPES = (0.1, 0.5)
#: harmonics of every HB orbit of the study, fixed: the energy test chooses 10 at the T-beam's peak
#: (8 modes, slope 0.41 rad: the two highest carry < 1e-7 of the energy), so 12 resolves every
#: point alike, and a fixed count keeps the traces on one basis
H_FIXED = 12


@dataclass(frozen=True)
class FeOrbit:
    """One settled FE orbit: its curve ("FRC w0=..." or "force Omega=..."), (omega, w0), amplitude
    and settling estimate (the FE run's ``remaining``)."""

    curve: str
    omega: float
    w0: float
    amplitude: float
    remaining: float


def frc_points(curves) -> list[FeOrbit]:
    """The distinct settled FE orbits of :func:`validate.fe_frc.fe_frc` curves (per Omega the
    orbits of :func:`validate.fe_frc.distinct_orbits`, each with the largest ``remaining`` of the
    runs that ended on it)."""
    from .fe_sweep import DISTINCT_REL

    out = []
    for c in curves:
        ok = c.runs[c.runs["ended"] == "converged"]
        for o in c.orbits:
            g = ok[np.isclose(ok["omega"].to_numpy(float), o["omega"])]
            for a in o["orbits"]:
                near = g[np.abs(g["fe_amplitude"].to_numpy(float) / a - 1) <= DISTINCT_REL]
                rem = float(near["remaining"].max()) if len(near) else float("nan")
                out.append(FeOrbit(f"FRC w0={c.w0:g}", float(o["omega"]), float(c.w0), float(a), rem))
    return out


def force_points(runs, omega: float, w0s, t_max: float, element: str, executor=None,
                 settle_t_max: float | None = None) -> tuple[list[FeOrbit], list]:
    """The FE force-response curve at ``omega``: one run per w0 from the LAGRANGE orbit there,
    through the run layer's cache and the executor, each until settled (at most ``t_max`` s, and
    one still unsettled then at most ``settle_t_max``: :func:`validate.fe_sweep.run_until_settled`).
    Returns the settled points and the runs' outcomes (a :class:`validate.executor.Failed` or an
    unsettled run is left out of the points, and listed by :func:`unsettled`)."""
    from .executor import Executor, Failed
    from .fe_sweep import run_until_settled
    from .runs import rom_start

    jobs, specs, over = [], [], {"element": element}
    for w0 in w0s:
        _, orbit = rom_start(runs.case, "LAGRANGE", omega, w0)
        jobs.append(runs.fe_job(omega, w0, orbit, t_max, overrides=over))
        specs.append((omega, w0, orbit, over))
    outcomes, _ = run_until_settled(runs, executor or Executor(progress=False), jobs, specs, t_max, settle_t_max,
                                    desc=f"FE force response at Omega={omega:g}")
    pts = []
    for w0, r in zip(w0s, outcomes):
        if isinstance(r, Failed) or r.ended != "converged":
            continue
        rem = float(r.info["steady"]["remaining"])
        pts.append(FeOrbit(f"force Omega={omega:g}", float(omega), float(w0), float(r.amplitude), rem))
    return pts, outcomes


def _nearest(sols, amplitude: float):
    """The stable solution of nearest amplitude (any, if none is stable)."""
    stable = [s for s in sols if s.point.stable] or list(sols)
    return min(stable, key=lambda s: abs(s.amplitude - amplitude)) if stable else None


def rom_errors(case, points: list[FeOrbit], modes: int = 8, progress: bool = True,
               omega_range: tuple[float, float] | None = None) -> list[dict]:
    """Each ROM's orbit beside each FE point (see the module docstring): one row per point, in the
    order of ``points``, with the three amplitudes, errors and the exact orbit's largest slope.
    ``omega_range``: the frequency-response traces cover at least it (default: the points' own
    Omegas, 5 % of their span wider) -- a hardening curve's lower branch in its hysteresis zone is
    reached only past the upper fold, so a few points of a curve need the curve's whole range."""
    from tqdm.auto import tqdm

    from gmm import hb
    from gmm import hb_continuation as hc
    from gmm.kinematic import kinematic_rom
    from gmm.lagrange import lagrange_rom
    from gmm.modes import modes_from_case

    hbs = hb.HbSettings(harmonics=H_FIXED)
    m = modes_from_case(case, modes)
    poly = {"order 3": lagrange_rom(m, case, order=3), "order 5": lagrange_rom(m, case, order=5)}
    exact = kinematic_rom(m, case)
    rows: dict[int, dict] = {}
    groups: dict[tuple[str, str, float], list[tuple[int, FeOrbit]]] = {}
    for k, p in enumerate(points):
        # a frequency response is traced in Omega at its w0, a force response in w0 at its Omega
        key = ("omega", p.curve, p.w0) if p.curve.startswith("FRC") else ("w0", p.curve, p.omega)
        groups.setdefault(key, []).append((k, p))
    bar = tqdm(total=len(points), desc="ROM orders at the FE points", unit="point", disable=not progress,
               leave=False)
    for (parameter, _, fixed), pts in groups.items():
        values = sorted({p.omega if parameter == "omega" else p.w0 for _, p in pts})
        span = values[-1] - values[0] if len(values) > 1 else 0.1 * values[0]
        lo = values[0] - 0.05 * span if parameter == "omega" else 0.5 * values[0]
        hi = values[-1] + 0.05 * span
        if parameter == "omega" and omega_range is not None:
            lo, hi = min(lo, omega_range[0]), max(hi, omega_range[1])
        curves = {o: hc.trace(r, parameter, fixed, lo, hi, grid=np.asarray(values), settings=hbs) for o, r in poly.items()}
        for k, p in pts:
            v = p.omega if parameter == "omega" else p.w0
            row = {"curve": p.curve, "omega": p.omega, "w0": p.w0, "fe_amplitude": p.amplitude,
                   "fe_remaining": p.remaining}
            c5 = None
            for o, r in poly.items():
                s = _nearest(hc.solutions_at(r, curves[o], v, hbs), p.amplitude)
                row[f"{o}_amplitude"] = s.amplitude if s else float("nan")
                row[f"{o}_stable"] = bool(s.point.stable) if s else False
                if o == "order 5" and s is not None:
                    c5 = s.point.c
            x = hb.solve(exact, p.omega, p.w0, c0=c5, settings=hbs, with_stability=False) if c5 is not None else None
            ok = x is not None and x.converged
            row["exact_amplitude"] = hb.tip_amplitude(exact, x.c)[0] if ok else float("nan")
            row["slope"] = hb.max_slope(exact, x.c) if ok else float("nan")
            for o in ORDERS:
                row[f"{o}_err"] = row[f"{o}_amplitude"] / p.amplitude - 1
            rows[k] = row
            bar.update()
    bar.close()
    # the groups' order is not the points' (interleaved curves): callers pair rows with points
    return [rows[k] for k in range(len(points))]


def fit_exponent(slopes, errs, window=FIT_SLOPES) -> float | None:
    """The exponent k of |e| ~ slope^k by least squares in log-log over the points with slopes
    in ``window`` (None with fewer than 3)."""
    s, e = np.asarray(slopes, float), np.abs(np.asarray(errs, float))
    use = (s >= window[0]) & (s <= window[1]) & (e > 0) & np.isfinite(e)
    if use.sum() < 3:
        return None
    return float(np.polyfit(np.log(s[use]), np.log(e[use]), 1)[0])


def frequency_errors(rows: list[dict]) -> None:
    """Add to each frequency-response row the FE curve's local slope dA/dOmega (central difference
    through the neighbouring Omegas' FE orbits nearest in amplitude: the same branch) and, per ROM,
    the equivalent frequency error -(A_ROM - A_FE) / (dA/dOmega) / Omega: how far along Omega the
    ROM's curve passes the FE amplitude. On the steep side of a bent peak a shift of the curve by
    1e-5 in frequency is several per cent in amplitude; there the frequency error is the measure."""
    by_curve: dict[str, list[dict]] = {}
    for r in rows:
        if r["curve"].startswith("FRC"):
            by_curve.setdefault(r["curve"], []).append(r)
    for rs in by_curve.values():
        oms = sorted({r["omega"] for r in rs})
        for r in rs:
            k = oms.index(r["omega"])
            nb = []
            for j in (k - 1, k + 1):
                if 0 <= j < len(oms):
                    cand = [x for x in rs if x["omega"] == oms[j]]
                    nb.append(min(cand, key=lambda x: abs(x["fe_amplitude"] - r["fe_amplitude"])))
            pts = sorted(nb + [r], key=lambda x: x["omega"])
            a, b = pts[0], pts[-1]
            slope = (b["fe_amplitude"] - a["fe_amplitude"]) / (b["omega"] - a["omega"]) if b is not a else float("nan")
            r["fe_slope"] = slope
            for o in ORDERS:
                d = r[f"{o}_amplitude"] - r["fe_amplitude"]
                r[f"{o}_freq_err"] = -d / slope / r["omega"] if slope else float("nan")


def summarize(rows: list[dict]) -> dict:
    """Per ROM: the largest |e| over all points and over those with slope <= CREDIBLE_SLOPE, how
    many of those lie within TARGET, and the fitted exponents along the force-response curve."""
    out = {"points": len(rows), "target": TARGET, "credible_slope": CREDIBLE_SLOPE, "fit_slopes": list(FIT_SLOPES),
           "models": {}}
    slope = np.array([r["slope"] for r in rows], float)
    credible = slope <= CREDIBLE_SLOPE
    force = np.array([r["curve"].startswith("force") for r in rows])
    out["max_slope"] = float(np.nanmax(slope)) if len(rows) else None
    out["credible_points"] = int(credible.sum())
    for o in ORDERS:
        e = np.array([r[f"{o}_err"] for r in rows], float)
        within = np.abs(e[credible]) <= TARGET
        k = int(np.nanargmax(np.abs(e))) if len(rows) else None
        out["models"][o] = {
            "max_abs_err": float(np.nanmax(np.abs(e))) if len(rows) else None,
            "max_abs_err_credible": float(np.nanmax(np.abs(e[credible]))) if credible.any() else None,
            "worst": ({"curve": rows[k]["curve"], "omega": rows[k]["omega"], "w0": rows[k]["w0"],
                       "err": float(e[k]), "slope": float(slope[k])} if k is not None else None),
            "within_target": int(within.sum()),
            "exponent_force": fit_exponent(slope[force], e[force])}
        # the credible points outside the amplitude target: how far in frequency (steep sides)
        fe = np.array([r.get(f"{o}_freq_err", np.nan) for r in rows], float)
        out_ = credible & (np.abs(e) > TARGET)
        out["models"][o]["outside_target"] = int(out_.sum())
        out["models"][o]["outside_max_abs_freq_err"] = (float(np.nanmax(np.abs(fe[out_])))
                                                        if out_.any() and np.isfinite(fe[out_]).any() else None)
    return out


def code_digest() -> str:
    """Digest of this module's source: the study's cache key (it composes gmm's numerics)."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]


def order_study(runs, points: list[FeOrbit], modes: int = 8, progress: bool = True) -> dict:
    """:func:`rom_errors` and :func:`summarize` for ``points``, cached as a study of the run layer
    (keyed by the points themselves: new FE numbers, new study)."""
    params = {"modes": modes, "points": [p.__dict__ for p in points]}

    def compute():
        rows = rom_errors(runs.case, points, modes, progress)
        frequency_errors(rows)
        return {"rows": rows, "summary": summarize(rows)}

    return runs.study("rom_orders", params, compute, code_digest())


def figure(study: dict, path=None):
    """|e| of each ROM against the largest slope, log-log, markers by curve; the TARGET band."""
    from .figures import _fig, _legend, _save

    fig, ax = _fig(h=4.4)
    rows = study["rows"]
    marks = {}
    for r in rows:
        marks.setdefault(r["curve"], "osD^v"[len(marks) % 5])
    for o in ORDERS:
        for curve, mk in marks.items():
            g = [r for r in rows if r["curve"] == curve and np.isfinite(r[f"{o}_err"]) and r[f"{o}_err"] != 0]
            if not g:
                continue
            s = np.array([r["slope"] for r in g])
            e = np.abs(np.array([r[f"{o}_err"] for r in g]))
            ax.loglog(s, 100 * e, mk, color=COLORS[o], mfc=COLORS[o] if curve.startswith("force") else "none",
                      ms=5, label=f"{o}, {curve}")
    ax.axhline(100 * TARGET, color="0.4", ls=":", lw=1, label=f"{100 * TARGET:g} %")
    ax.axvline(CREDIBLE_SLOPE, color="0.7", ls="--", lw=0.8)
    ax.set_xlabel("largest beam slope of the orbit (rad)")
    ax.set_ylabel("|A_ROM / A_FE − 1| (%)")
    ax.grid(alpha=0.3, which="both")
    _legend(fig, 3)
    ax.set_title("ROM kinematic order against the FE: error vs slope", fontsize=10)
    return _save(fig, path)
