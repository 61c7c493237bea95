"""Report figures (matplotlib, small PNG files).

Each function draws one figure from comparison data and writes it to ``path`` as PNG (or, with ``path=None``, returns
the :class:`matplotlib.figure.Figure` for a notebook to display); none computes a result. Figures are built with the
object-oriented API (``Figure``, no pyplot), so they render with the Agg canvas whatever backend is selected, hold no
global state, and work the same in a report run and in a notebook. Colours and line styles are fixed per model so every
figure reads the same way.
"""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter
from PIL import Image

from . import curves
from .case import level_text
from .compare import one_period
from .formulations import LABELS, window_difference
from .mass_mac import beam_frames
from .signals import poincare as stroboscopic

#: resolution of every PNG (a 7 x 3.6 in figure is 1050 x 540 px: sharp on a 1400 px screen and
#: in print; 256-colour palette PNGs of ~30-70 kB)
DPI = 150
WIDTH = 7.0

STYLE = {
    "LINEAR": dict(color="0.55", ls=":"),
    "LAGRANGE": dict(color="tab:green", ls="-"),
    "CNDM": dict(color="tab:blue", ls="-"),
    "INDM": dict(color="tab:orange", ls="-"),
    "LAGRANGE order 3": dict(color="tab:green", ls="-"),
    "LAGRANGE order 5": dict(color="tab:purple", ls="-"),
    "LAGRANGE exact": dict(color="tab:brown", ls="-"),
    "FE": dict(color="black", ls="--"),
    "GMM": dict(color="tab:blue", ls="-"),
}


def _save(fig: Figure, path):
    """Write ``fig`` to ``path`` (PNG at :data:`DPI`) and return the path; with ``path=None``
    return the figure itself."""
    if path is None:
        return fig
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    # a 256-colour palette: line plots and their anti-aliasing look the same, the file is ~3x smaller
    Image.open(buf).convert("RGB").quantize(256).save(path, optimize=True)
    return path


def _legend(fig: Figure, ncol: int, **kw) -> None:
    """One legend below the axes (outside the data), only when something is labelled (an empty
    cache draws empty figures)."""
    handles, labels = [], []
    for ax in fig.axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    if handles:
        fig.legend(handles, labels, fontsize=8, ncol=max(1, min(ncol, len(handles))), loc="outside lower center", **kw)


def _fig(h: float = 3.6, ncols: int = 1, w: float = WIDTH, nrows: int = 1, **kw):
    """A figure ``w`` x ``h`` inches and its ``nrows`` x ``ncols`` axes (``fig.subplots``)."""
    fig = Figure(figsize=(w, h), layout="constrained")
    return fig, fig.subplots(nrows, ncols, **kw)


def _amplitude_axes(ax, xlabel: str, ylabel: str = "response amplitude (mm)") -> None:
    """Label the axes of an amplitude plot, the amplitude from 0, on a light grid."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)


def _empty(fig: Figure, ax, text: str, path):
    """A labelled empty figure where there is nothing to draw (an empty cache), not an error."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)
    ax.set_axis_off()
    return _save(fig, path)


def _key(ax, unstable: str, marker: str, ms: float, label: str) -> None:
    """Legend entries without data: the dashes of an unstable branch and the marker of ``label``."""
    ax.plot([], [], color="0.3", ls=(0, (3, 2)), lw=1.0, label=unstable)
    ax.plot([], [], marker, color="0.3", mfc="white", ms=ms, label=label)


def frequency_errors(ft, path=None):
    """Re % per mode: GMM vs FE, GMM vs the paper's GMM and ANSYS columns, FE vs ANSYS (log)."""
    fig, ax = _fig()
    modes = ft["mode"].to_numpy()
    series = [("re_gmm_fe_pct", "GMM vs FE (this project)", "tab:blue"),
              ("re_gmm_paper_gmm_pct", "GMM vs paper GMM", "tab:green"),
              ("re_gmm_paper_fem_pct", "GMM vs paper ANSYS", "tab:orange"),
              ("re_fe_paper_fem_pct", "FE vs paper ANSYS", "0.4")]
    series = [s for s in series if np.isfinite(ft[s[0]].to_numpy(float)).any()]
    w = 0.8 / max(len(series), 1)
    for i, (col, label, color) in enumerate(series):
        y = np.maximum(ft[col].to_numpy(float), 1e-6)
        ax.bar(modes + (i - (len(series) - 1) / 2) * w, y, w, label=label, color=color)
    ax.set_yscale("log")
    ax.set_xlabel("mode")
    ax.set_ylabel("Re (%)")
    ax.set_xticks(modes)
    ax.grid(axis="y", which="both", alpha=0.3)
    _legend(fig, 4)     # below the axes: no bar hidden
    ax.set_title("Natural frequencies: relative error Re = |ω − ω_ref| / ω_ref", fontsize=10)
    return _save(fig, path)


def mac_matrix(m: np.ndarray, path=None):
    """MAC of GMM (rows) vs FE (columns) mode shapes, values written in the cells."""
    n1, n2 = m.shape
    fig, ax = _fig(h=4.0, w=4.6)
    im = ax.imshow(m, vmin=0, vmax=1, cmap="Blues")
    for i in range(n1):
        for j in range(n2):
            ax.text(j, i, f"{m[i, j]:.3f}" if m[i, j] >= 0.001 else "0", ha="center", va="center",
                    fontsize=6.5, color="white" if m[i, j] > 0.6 else "black")
    ax.set_xticks(range(n2), [str(j + 1) for j in range(n2)])
    ax.set_yticks(range(n1), [str(i + 1) for i in range(n1)])
    ax.set_xlabel("FE mode")
    ax.set_ylabel("GMM mode")
    fig.colorbar(im, ax=ax, shrink=0.8, label="MAC")
    return _save(fig, path)


def mode_shapes(case, gmm, fe, path=None):
    """Every computed mode on the structure's geometry (x, y in m, one grid of panels sharing both
    axes): beams grey and named, GMM lines, FE markers (sign matched to the GMM), the deflection
    scaled to a quarter of the longest beam (a mass-normalized shape's size is arbitrary)."""
    frames = beam_frames(case)
    span = max(b.length for b in case.beams)
    n_show = gmm.n
    ncol = min(4, n_show)
    nrow = int(np.ceil(n_show / ncol))
    fig, axes = _fig(2.1 * nrow + 0.6, ncol, nrows=nrow, sharex=True, sharey=True, squeeze=False)
    axes = axes.ravel()
    for r, ax in enumerate(axes[:n_show]):
        peak = max(np.abs(s.v[r]).max() for s in gmm.shapes)
        scale = 0.25 * span / peak
        sign = 1.0
        if fe is not None and r < fe.n:
            dot = sum(float(np.dot(sg.v[r], np.interp(sg.x, sf.x, sf.v[r])))
                      for sg in gmm.shapes for sf in fe.shapes if sf.beam == sg.beam)
            sign = 1.0 if dot >= 0 else -1.0
        for s in gmm.shapes:
            p0, e, n = frames[s.beam]
            line = p0[:, None] + np.outer(e, s.x)
            ax.plot(*line, color="0.75", lw=2.5, solid_capstyle="butt")
            user, offset = case.user_beam(s.beam)
            if r == 0 and user == s.beam:       # a split beam is labelled once, at its middle
                start = p0 - offset * e
                mid = start + 0.5 * (offset + s.x[-1]) * e - 0.12 * span * n
                ax.text(*mid, user, fontsize=7, color="0.35", ha="center", va="center")
            ax.plot(*(line + scale * np.outer(n, s.v[r])), color=STYLE["GMM"]["color"], lw=1.5,
                    label="GMM" if s is gmm.shapes[0] and r == 0 else None)
            if fe is not None and r < fe.n:
                sf = next(f for f in fe.shapes if f.beam == s.beam)
                lf = p0[:, None] + np.outer(e, sf.x) + scale * sign * np.outer(n, sf.v[r])
                ax.plot(*lf[:, ::4], "o", ms=2.5, color="black",
                        label="FE" if s is gmm.shapes[0] and r == 0 else None)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"mode {r + 1}: {gmm.omega[r]:.2f} rad/s", fontsize=8.5)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.25)
    for ax in axes[n_show:]:
        ax.set_visible(False)
    for ax in axes[(nrow - 1) * ncol:]:
        ax.set_xlabel("x (m)", fontsize=8)
    for ax in axes[::ncol]:
        ax.set_ylabel("y (m)", fontsize=8)
    _legend(fig, 2)
    return _save(fig, path)


def _overlay(rows, labels, xlabel: str, title: str, ncol: int, missing: str | None = None, xlim=None, path=None):
    """Two channels of several runs (above) over their differences from a reference (below).

    ``rows``: (label, kw, t, (y1, y2), diff kw, diffs), diffs ((t, d1), (t, d2)) or None; ``labels``: the four panels' y
    labels, row by row; ``missing``: written in the difference panels without a reference.
    """
    fig, axes = _fig(5.2, 2, nrows=2, sharex=True, height_ratios=(3, 2))
    for label, kw, t, ys, dkw, diffs in rows:
        axes[0, 0].plot(t, ys[0], label=label, **kw)
        axes[0, 1].plot(t, ys[1], **kw)
        for ax, (td, d) in zip(axes[1], diffs or ()):
            ax.plot(td, d, **dkw)
    for ax in axes.flat if xlim is not None else ():
        ax.set_xlim(*xlim)
    for ax, lab in zip(axes.flat, labels):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes[1]:
        ax.set_xlabel(xlabel)
        ax.axhline(0, color="black", lw=0.6)
        if missing:
            ax.text(0.5, 0.5, missing, ha="center", va="center", transform=ax.transAxes)
    _legend(fig, ncol)     # outside: no crest hidden
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def _models(point, models=None):
    """(name, response) of a steady point's ROM variants and FE, optionally only ``models``."""
    out = list(point.rom.items()) + ([("FE", point.fe)] if point.fe is not None else [])
    return [(m, r) for m, r in out if models is None or m in models]


def time_overlay(point, path=None, models=None, force: bool = False):
    """Two excitation periods of the response point's displacement (mm) and velocity (m/s) of every
    model on the same excitation phase, under each the difference model - FE."""
    models = _models(point, models)
    ref = next((r for m, r in models if m == "FE"), None)
    rows = []
    for name, r in models:
        (th, u), (_, ud) = one_period(r, "tip"), one_period(r, "tip_vel")
        t = np.concatenate([th, th + 2 * np.pi]) / point.omega
        st = STYLE.get(name, {})
        label = name if name != "FE" or r.ended == "converged" else f"FE ({r.ended})"
        diffs = None if ref is None or name == "FE" else (
            (t, 1e3 * np.tile(u - one_period(ref, "tip")[1], 2)), (t, np.tile(ud - one_period(ref, "tip_vel")[1], 2)))
        rows.append((label, dict(lw=1.8 if name == "FE" else 1.2, **st), t, (1e3 * np.tile(u, 2), np.tile(ud, 2)),
                     dict(lw=1.2, **st), diffs))
    return _overlay(rows, ("response displacement (mm)", "response velocity (m/s)", "model − FE (mm)",
                           "model − FE (m/s)"), "t − kT (s)",
                    f"Steady state at Ω = {point.omega:g} rad/s, {level_text(point.w0, force)}", len(models),
                    None if ref is not None else "no FE run at this point", (0, 2 * (2 * np.pi / point.omega)), path)


def _branch(ax, x, y, stable, color, label: str | None, lw: float):
    """A branch, stable stretches solid and unstable ones dashed, in one colour (``color``, else
    the first stretch's); returns that colour."""
    x, y, stable = np.asarray(x, float), np.asarray(y, float), np.asarray(stable, bool)
    # split where stability changes; consecutive stretches share their end point so the line is unbroken
    cuts = np.flatnonzero(np.diff(stable.astype(int))) + 1
    start = 0
    for stop in list(cuts) + [len(x)]:
        seg = slice(max(start - 1, 0), stop)
        ok = bool(stable[start]) if len(stable) else True
        line, = ax.plot(x[seg], y[seg], color=color, lw=lw if ok else 0.9 * lw, ls="-" if ok else (0, (3, 2)),
                        label=label if ok else None)
        color = line.get_color()
        if ok:
            label = None                # one legend entry per branch
        start = stop
    return color


def _curve(ax, c, label: str | None, lw: float = 1.2, fold_labels: bool = False, **style) -> None:
    """Draw a :class:`validate.results.ResponseCurve`: stable stretches solid, unstable ones
    dashed, each fold a diamond (with its Omega written beside it: ``fold_labels``)."""
    color = _branch(ax, c.values, 1e3 * np.asarray(c.amplitude, float), c.stable, style.get("color"), label, lw)
    folds = c.folds
    if folds:
        ax.plot([f["at"] for f in folds], [1e3 * f["amplitude"] for f in folds], "D", color=color, ms=4.5,
                mfc="white", mew=1.2, zorder=4)
    if fold_labels:
        for f in folds:
            ax.annotate(f"fold {f['at']:.3f}", (f["at"], 1e3 * f["amplitude"]), xytext=(6, -3),
                        textcoords="offset points", fontsize=7, color=color)


def response_curves(rom_curves: dict, fe_curves: dict, path=None, parameter: str = "omega", force: bool = False):
    """The FE's response curve (black) beside every ROM's at each fixed value (w0 for ``parameter``
    "omega", Omega for "w0"), a panel each: stable solid, unstable dashed, folds as diamonds."""
    w0s = sorted(fe_curves)
    n = max(len(w0s), 1)
    fig, axes = _fig(4.6, n, WIDTH * (1 if n == 1 else 1.45), squeeze=False)
    axes = axes[0]
    for ax, w0 in zip(axes, w0s):
        first = ax is axes[0]
        for (model, w), c in rom_curves.items():
            if np.isclose(w, w0) and len(c.values):
                _curve(ax, c, model if first else None, color=STYLE.get(model, {}).get("color"))
        _curve(ax, fe_curves[w0], "FE (corotational, HB)" if first else None, lw=2.2, fold_labels=True,
               color="black")
        _amplitude_axes(ax, "Ω (rad/s)" if parameter == "omega" else ("F (N)" if force else "w0 (m)"))
        ax.set_title(level_text(w0, force, mm=True) if parameter == "omega" else f"Ω = {w0:g} rad/s", fontsize=10)
    if w0s:
        _key(axes[0], "unstable branch", "D", 4.5, "fold (jump)")
    _legend(fig, 4)
    return _save(fig, path)


def _sweeps(ax, ss, w0: float, color, lw: float, label) -> tuple[list, bool]:
    """Draw one model's sweeps at ``w0``: its traced harmonic-balance curve if it has one (which covers both
    directions), else its shooting sweeps, up solid and down dashed; ``label(direction)`` labels each (None: the
    curve). Returns what it drew and whether that is the curve."""
    hb = next((s for s in ss if np.isclose(s.fixed, w0) and "curve" in s.info), None)
    c = curves.from_sweep(hb) if hb is not None else None
    if c is not None:
        _curve(ax, c, label(None), lw, color=color)
        return [c], True
    mine = [s for s in ss if np.isclose(s.fixed, w0)]
    for s in mine:
        ax.plot(s.values, 1e3 * s.amplitude, color=color, lw=lw, ls="-" if s.direction == "up" else "--",
                label=label(s.direction))
    return mine, False


def frc(sweeps, linear, points, w0: float, path=None, force: bool = False):
    """Frequency response of the response point at one w0: every ROM's curve (by harmonic balance:
    unstable dashed, folds as diamonds; by shooting: up solid, down dashed), the analytic linear
    model (dotted), the FE orbits at the steady points (circles, open unstable; red crosses: not
    found). A linear peak beyond :data:`LINEAR_OFF_SCALE` times every other's is off scale, noted."""
    fig, ax = _fig(h=4.4)
    linear_peak, nonlinear_peak = 0.0, 0.0
    if linear is not None:
        k = int(np.argmin(np.abs(linear["w0"] - w0)))
        ax.plot(linear["omega"], 1e3 * linear["amplitude"][k], label="LINEAR (analytic)", **STYLE["LINEAR"])
        linear_peak = float(np.max(1e3 * linear["amplitude"][k]))
    any_hb = False
    for model, ss in sweeps.items():
        mine, hb = _sweeps(ax, ss, w0, STYLE.get(model, {}).get("color"), 1.2,
                           lambda d, m=model: f"{m} (HB)" if d is None else f"{m} {d}")
        any_hb |= hb
        peak = max((float(np.max(1e3 * np.asarray(s.amplitude, float))) for s in mine if len(s.amplitude)),
                   default=0.0)
        if model == "LINEAR":
            linear_peak = max(linear_peak, peak)
        else:
            nonlinear_peak = max(nonlinear_peak, peak)
    if any_hb:
        _key(ax, "unstable branch", "D", 4.5, "fold (jump)")
    pts = [p for p in points if np.isclose(p.w0, w0)]
    done = [p.fe for p in pts if p.fe is not None and p.fe.ended == "converged"]
    open_ = [p.fe for p in pts if p.fe is not None and p.fe.ended != "converged"]
    failed = [p for p in pts if p.fe is None and p.fe_failed]
    for runs, kw in ((done, dict(label="FE orbit (HB)")),
                     (open_, dict(mfc="none", mew=1.5, label="FE orbit, unstable"))):
        if runs:
            ax.plot([r.omega for r in runs], [1e3 * r.amplitude for r in runs], "o", color="black", ms=6,
                    zorder=5, **kw)
    if failed:
        ax.plot([p.omega for p in failed], [0.0] * len(failed), "x", color="tab:red", ms=8, mew=2,
                label="FE orbit not found", zorder=6, clip_on=False)
    _amplitude_axes(ax, "Ω (rad/s)")
    nonlinear_peak = max([nonlinear_peak] + [1e3 * p.fe.amplitude for p in pts if p.fe is not None])
    if nonlinear_peak > 0 and linear_peak > LINEAR_OFF_SCALE * nonlinear_peak:
        # the linear model's resonance would flatten every nonlinear curve to the axis
        ax.set_ylim(0, 1.3 * nonlinear_peak)
        ax.text(0.01, 0.97, f"LINEAR off scale: its peak is {linear_peak:.4g} mm", transform=ax.transAxes,
                va="top", fontsize=8, color="0.35")
    _legend(fig, 4)     # below the axes: the peaks stay visible
    ax.set_title(f"Frequency response, {level_text(w0, force)}", fontsize=10)
    return _save(fig, path)


#: the linear model's peak beyond this multiple of the nonlinear models' and the FE's goes off scale
LINEAR_OFF_SCALE = 2.0


def error_vs_slope(points, credible_slope: float, path=None):
    """|A / A_FE - 1| of every compared orbit against the FE's largest beam slope there, one
    colour per ROM order (log-log), the credible slope marked."""
    fig, ax = _fig(h=4.2)
    colors = {"order 3": "tab:green", "order 5": "tab:purple", "exact": "tab:brown"}
    for order in dict.fromkeys(p["order"] for p in points):
        sel = [p for p in points if p["order"] == order and np.isfinite(p["slope"]) and p["error"] != 0]
        if sel:
            ax.loglog([p["slope"] for p in sel], [abs(p["error"]) for p in sel], ".", ms=3, alpha=0.6,
                      color=colors.get(order), label=f"LAGRANGE {order}")
    ax.axvline(credible_slope, color="0.4", ls=":", lw=1, label=f"credible slope {credible_slope:g} rad")
    ax.set_xlabel("the FE's largest beam slope (rad)")
    ax.set_ylabel("|A/A_FE − 1|")
    ax.grid(alpha=0.3, which="both")
    _legend(fig, 4)
    return _save(fig, path)


def frc_family(sweeps, path=None, force: bool = False):
    """Frequency responses of each ROM variant at every swept w0 (cf. the paper's Figs. 8-9):
    one panel per variant, darker for larger w0; harmonic-balance curves with their unstable
    branches dashed and folds as diamonds, shooting sweeps up solid and down dashed."""
    models = [m for m in STYLE if m in sweeps]
    ncol = 2
    nrow = int(np.ceil(len(models) / ncol))
    fig, axes = _fig(2.5 * nrow + 0.3, ncol, nrows=nrow, sharex=True, squeeze=False)
    axes = axes.ravel()
    w0s = sorted({s.fixed for ss in sweeps.values() for s in ss})
    shades = {w: 0.35 + 0.65 * (i + 1) / len(w0s) for i, w in enumerate(w0s)}

    for ax, model in zip(axes, models):
        base = np.array(mcolors.to_rgb(STYLE[model]["color"]))
        for w0 in sorted({s.fixed for s in sweeps[model]}):
            _sweeps(ax, sweeps[model], w0, 1 - shades[w0] * (1 - base), 1.1,
                    lambda d, lab=level_text(w0, force): lab if d in (None, "up") else None)
        ax.set_title(model, fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_ylabel("response amplitude (mm)", fontsize=8)
        ax.legend(fontsize=6.5)
    for ax in axes[len(models):]:
        ax.set_visible(False)
    for ax in axes[-ncol:]:
        ax.set_xlabel("Ω (rad/s)")
    return _save(fig, path)


def spectra(ht, path=None):
    """Harmonic amplitudes of the response point (0..5 x Ω) per model, log scale (cf. Figs. 10-12)."""
    fig, ax = _fig(h=3.4)
    if ht is None or len(ht) == 0 or "model" not in ht.columns:
        return _empty(fig, ax, "no harmonics computed", path)
    cols = [c for c in ht.columns if c.startswith("h")]
    orders = np.array([int(c[1:]) for c in cols])
    w = 0.8 / max(len(ht), 1)
    for i, (_, row) in enumerate(ht.iterrows()):
        y = np.maximum(row[cols].to_numpy(float) * 1e3, 1e-9)
        ax.bar(orders + (i - (len(ht) - 1) / 2) * w, y, w, label=row.model,
               color=STYLE.get(row.model, {}).get("color"))
    ax.set_yscale("log")
    ax.set_ylim(bottom=max(1e-7, ax.get_ylim()[0]))
    ax.set_xticks(orders, [f"{k}Ω" for k in orders])
    ax.set_ylabel("amplitude (mm)")
    ax.grid(axis="y", alpha=0.3)
    _legend(fig, 5)
    ax.set_title("Spectrum of the response displacement (steady window)", fontsize=10)
    return _save(fig, path)


def poincare(point, path=None, models=None):
    """Stroboscopic (Poincaré) samples once per period: a periodic orbit is a single point."""
    fig, ax = _fig(h=3.6)
    models = _models(point, models)
    for name, r in models:
        x, y = stroboscopic(r.t, [r.channels["tip"], r.channels["tip_vel"]], r.omega).T
        if name == "FE":
            ax.plot(1e3 * x[-1:], y[-1:], "s", color="black", ms=7, mfc="none", label="FE orbit (HB)")
        else:
            ax.plot(1e3 * x, y, "o", color=STYLE.get(name, {}).get("color"), ms=6, label=name)
    ax.set_xlabel("response displacement (mm)")
    ax.set_ylabel("response velocity (m/s)")
    ax.grid(alpha=0.3)
    _legend(fig, 5)
    ax.set_title(f"Poincaré section at Ω = {point.omega:g} rad/s (phase of the last sample)", fontsize=10)
    return _save(fig, path)


SLEWING_STYLE = {"rom_a": dict(color="tab:orange"), "rom_b": dict(color="tab:blue"), "fem": dict(color="black")}
DRIVE_LS = {"ideal": "-", "nonideal": "--"}


def slewing_histories(slewing, gear_ratio: float, path=None):
    """Hub angle theta(t) and tip deflection v(L, t) of every slewing model and drive at one gear
    ratio (FE wide and light underneath; ideal drive solid, nonideal dashed), under each the
    difference ROM - FE of the same drive (FE interpolated onto the ROM's times)."""
    runs = [r for r in slewing.responses.values() if np.isclose(r.gear_ratio, gear_ratio)]
    fes = {r.drive: r for r in runs if r.model == "fem"}
    rows = []
    for r in runs:
        st = dict(SLEWING_STYLE.get(r.model, {}), ls=DRIVE_LS.get(r.drive, "-"))
        fe, ref = r.model == "fem", fes.get(r.drive)
        diffs = None if fe or ref is None else ((r.t, r["theta"] - np.interp(r.t, ref.t, ref["theta"])),
                                                (r.t, 1e3 * (r["tip"] - np.interp(r.t, ref.t, ref["tip"]))))
        # FE underneath, wide and light, so ROM curves that coincide with it stay visible
        rows.append((f"{r.model} {r.drive}", _underneath(fe, 1.1, st), r.t, (r["theta"], 1e3 * r["tip"]),
                     dict(lw=1.1, **st), diffs))
    return _overlay(rows, ("hub angle θ (rad)", "tip deflection v(L) (mm)", "ROM − FE (rad)", "ROM − FE (mm)"),
                    "t (s)", f"Slewing runs at Ng = {gear_ratio:g}", 3, path=path)


def _underneath(wide: bool, lw: float, style: dict) -> dict:
    """Line keywords of a reference drawn wide and light underneath (``wide``), else on top."""
    return dict(lw=3.0 if wide else lw, alpha=0.35 if wide else 1.0, zorder=1 if wide else 2, **style)


#: one colour per FE formulation (validate.formulations); the case's own element is drawn wide
#: and light underneath so that the others, which coincide with it, stay visible
ELEMENT_STYLE = {"ancf": dict(color="black"), "beam2d": dict(color="tab:purple"),
                 "corotational": dict(color="tab:red")}


def formulation_overlay(fp, own: str, start: str = "", path=None, force: bool = False):
    """The response point of every FE formulation over the same window from the same ROM orbit
    (:class:`validate.formulations.FormulationPoint`): displacement (mm) and velocity (m/s), and
    under each the difference formulation − the case's own element."""
    ref = fp.window.get(own)
    rows = []
    for e, r in fp.window.items():
        st, mine = ELEMENT_STYLE.get(e, {}), e == own
        diffs = None
        if ref is not None and not mine:
            (td, d), (tv, dv) = (window_difference(r, ref, ch) for ch in ("tip", "tip_vel"))
            diffs = ((td, 1e3 * d), (tv, dv))
        ys = (1e3 * np.asarray(r.channels["tip"]), np.asarray(r.channels["tip_vel"]))
        rows.append((LABELS.get(e, e) + (" (the case's)" if mine else ""), _underneath(mine, 1.2, st), r.t - r.t[0],
                     ys, dict(lw=1.1, **st), diffs))
    base = LABELS.get(own, own)
    frm = f" from the {start} orbit" if start else ""
    return _overlay(rows, ("response displacement (mm)", "response velocity (m/s)", f"formulation − {base} (mm)",
                           f"formulation − {base} (m/s)"), "t − t0 (s)",
                    f"FE formulations{frm}, Ω = {fp.omega:g} rad/s, {level_text(fp.w0, force)}", 3,
                    None if ref is not None else f"no {base} run at this point", path=path)


def formulation_frequencies(tab, path=None):
    """|ω_E − ω_own| / ω_own per mode of every other FE formulation (bars, log scale), the sum of
    both formulations' mesh uncertainties (black ticks) and, for Beam2D, the same difference in
    its Euler–Bernoulli limit (open circles)."""
    fig, ax = _fig(h=3.4)
    f = tab[(tab.kind == "frequency")] if tab is not None and len(tab) else None
    if f is None or f.empty or not f.diff_pct.notna().any():
        return _empty(fig, ax, "no frequencies of a second formulation", path)
    own = f[f.own]
    others = [e for e in dict.fromkeys(f.element) if not f[f.element == e].own.any()]
    w = 0.8 / max(len(others), 1)
    floor = 1e-8
    for i, e in enumerate(others):
        r = f[f.element == e].sort_values("mode")
        x = r["mode"].to_numpy(float) + (i - (len(others) - 1) / 2) * w
        ax.bar(x, np.maximum(np.abs(r.diff_pct.to_numpy(float)), floor), w, label=f"{LABELS.get(e, e)} − {LABELS.get(own.element.iloc[0], '')}",
               **ELEMENT_STYLE.get(e, {}))
        u = r.uncertainty_pct.to_numpy(float) + own.set_index("mode").loc[r["mode"], "uncertainty_pct"].to_numpy(float)
        ax.plot(x, np.maximum(u, floor), "_", color="black", ms=12, mew=1.5,
                label="sum of both mesh uncertainties" if i == 0 else None)
        eb = r.eb_limit_diff_pct.to_numpy(float)
        if np.isfinite(eb).any():
            ax.plot(x, np.maximum(np.abs(eb), floor), "D", mfc="white", mec="black", ms=5, zorder=4,
                    label=f"{LABELS.get(e, e)} in its Euler–Bernoulli limit")
    ax.set_yscale("log")
    modes = sorted(f["mode"].dropna().astype(int).unique())
    ax.set_xticks(modes)
    ax.set_xlabel("mode")
    ax.set_ylabel("|ω_E − ω_own| / ω_own (%)")
    ax.grid(axis="y", which="both", alpha=0.3)
    _legend(fig, 2)
    ax.set_title("Natural frequencies of the FE formulations against the case's own element", fontsize=10)
    return _save(fig, path)


def _pd_models(pd_results: dict, parameter: str):
    """(model, result, colour, line width) of the study's curves in ``parameter`` with a traced
    Omega-periodic curve, the FE's first: drawn wide and light underneath the ROMs."""
    for (m, p), r in sorted(pd_results.items(), key=lambda kv: kv[0][0] != "FE"):
        if p == parameter and len(r.period_1.values):
            yield m, r, PD_STYLE.get(m, None), 4.0 if m == "FE" else 1.1


#: colours of the period-doubling study's models (the FE wide and light underneath)
PD_STYLE = {"FE": "0.72", "LAGRANGE 2 modes": "tab:olive", "LAGRANGE 4 modes": "tab:green",
            "LAGRANGE 8 modes": "tab:cyan", "LAGRANGE order 5": "tab:purple", "LINEAR": "0.55"}


def period_doubling_force(pd_results: dict, path=None):
    """The force-response curves at the study's Omega on harmonics of Omega / 2, every model: the
    response point's Omega component (left: mode 2, saturating on the period-2 branch) and its
    Omega / 2 component (right: mode 1) against w0, unstable dashed, period doublings as circles."""
    fig, (a1, a2) = _fig(h=3.8, ncols=2, w=WIDTH * 1.3)
    for m, r, color, lw in _pd_models(pd_results, "w0"):
        c = r.period_1
        _branch(a1, c.values, 1e3 * np.asarray(c.info["components"]["one"]), c.stable, color, m, lw)
        for b in r.period_2:
            _branch(a1, b.values, 1e3 * np.asarray(b.info["components"]["one"]), b.stable, color, None, lw)
            _branch(a2, b.values, 1e3 * np.asarray(b.info["components"]["half"]), b.stable, color, None, lw)
        for p in r.bifurcations:
            one = np.interp(p["w0"], c.values, c.info["components"]["one"])
            a1.plot(p["w0"], 1e3 * one, "o", color=color, mfc="white", ms=5, mew=1.2, zorder=4)
            a2.plot(p["w0"], 0.0, "o", color=color, mfc="white", ms=5, mew=1.2, zorder=4)
    for ax, what in ((a1, "Ω component (mode 2)"), (a2, "Ω/2 component (mode 1)")):
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        _amplitude_axes(ax, "w0 (m)", f"{what} (mm)")
    _key(a1, "unstable", "o", 5, "period doubling")
    _legend(fig, 4)
    return _save(fig, path)


def period_doubling_frequency(pd_results: dict, path=None):
    """The frequency-response curves at the study's level on harmonics of Omega / 2: the response
    amplitude (half peak-to-peak over the orbit's period) of the Omega-periodic curve and of the
    period-2 branch between its period doublings (circles), every model."""
    fig, ax = _fig(h=3.8)
    for m, r, color, lw in _pd_models(pd_results, "omega"):
        _branch(ax, r.period_1.values, 1e3 * r.period_1.amplitude, r.period_1.stable, color, m, lw)
        for b in r.period_2:
            _branch(ax, b.values, 1e3 * b.amplitude, b.stable, color, None, lw)
        for p in r.bifurcations:
            ax.plot(p["omega"], 1e3 * p["amplitude"], "o", color=color, mfc="white", ms=5, mew=1.2, zorder=4)
    _amplitude_axes(ax, "Ω (rad/s)")
    _key(ax, "unstable", "o", 5, "period doubling")
    _legend(fig, 4)
    return _save(fig, path)


def seeded_spectrum(seeded: dict, reference: dict | None = None, path=None):
    """The FE transient from a seeded rest above the period doubling: the response point's spectrum
    over the last window (left, frequencies / Omega) and its Omega / 2 and Omega lines window by
    window (right), the FE harmonic balance's period-2 orbit (``reference``) dashed."""
    fig, (a1, a2) = _fig(h=3.6, ncols=2, w=WIDTH * 1.3)
    f = np.asarray(seeded["spectrum"]["frequency"]) / seeded["omega"]
    a = np.maximum(1e3 * np.asarray(seeded["spectrum"]["amplitude"]), 1e-9)
    a1.vlines(f, 1e-9, a, color="black", lw=1.2)
    a1.set_yscale("log")
    a1.set_ylim(bottom=max(1e-7, 0.3 * a.min()))
    a1.set_xlabel("frequency / Ω")
    a1.set_ylabel("tip amplitude (mm)")
    a1.annotate("Ω/2", (0.5, 1e3 * seeded["half"]), xytext=(6, 0), textcoords="offset points", fontsize=8)
    a1.grid(alpha=0.3)
    env = seeded["envelope"]
    for key, color, name in (("half", "tab:red", "Ω/2 line (mode 1)"), ("one", "tab:blue", "Ω line (mode 2)")):
        a2.plot(env["t"], 1e3 * np.asarray(env[key]), color=color, lw=1.2, label=name)
        if reference is not None:
            a2.axhline(1e3 * reference[key], color=color, ls=(0, (3, 2)), lw=0.9)
    if reference is not None:
        a2.plot([], [], color="0.3", ls=(0, (3, 2)), lw=0.9, label="FE harmonic balance, period-2 orbit")
    _amplitude_axes(a2, "t (s)", "line amplitude (mm)")
    _legend(fig, 3)
    return _save(fig, path)
