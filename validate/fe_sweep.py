"""FE steady states along a frequency sweep, each started from ROM periodic orbits.

The geometrically nonlinear FE model (:func:`fem.transient.fem_response`) is the judge of the
reduced models (paper eq. (39) forms CNDM / INDM and the energy-consistent LAGRANGE model). Near
the first resonance the ROMs disagree on the very shape of the frequency-response curve (CNDM
hardening, INDM softening, LAGRANGE without a jump at w0 = 0.0008 m). A single FE run per
Omega cannot tell a jump: inside a hysteresis zone the structure has two stable orbits and a
run ends on whichever attracts its start. So at every Omega the FE is started from the orbit of
each requested ROM -- from *both* stable orbits of a ROM inside its hysteresis zone (the up- and
the down-sweep branch of :func:`gmm.sweep.sweep`) -- and the ends are compared: distinct starts
ending on distinct FE orbits are the FE's bistability; all starts ending on one orbit means one
attractor there.

The damping is light (the free motion decays by a factor ~0.996 per period near omega_1, a
time constant ~50 s), so a start far from the FE orbit does not settle within an affordable
run. Each run reports its predicted remaining distance from the steady state and the settling
fit's extrapolated limit (:func:`validate.signals.settled`); the verdict (:func:`bistability`)
uses settled runs, and for unsettled ones whether two starts close the gap between them at the
rate of the fitted free decay (one attractor) or not.

Every FE run goes through the run layer (:meth:`validate.runs.Runs.fe_job`, cached on disk
with the report's FE runs), keyed by the case's model hash, Omega, w0, the start orbit, the
simulated time and the FE overrides. The runs are independent: they are computed together by
the executor (:class:`validate.executor.Executor`: serially, or on the workers of a dask
cluster), and a run that fails there is a row that says so while the others complete.
"""
from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass
from typing import Iterable, Sequence

import numpy as np

from .case import MODELS
from .signals import extrema

#: two ROM sweep orbits at one Omega are distinct branches if their amplitudes differ by more
#: than this (relative): the shooting tolerance is ~1e-9, coexisting branches differ by > 10 %
BRANCH_REL = 1e-3
#: two settled FE ends are distinct orbits if their amplitudes differ by more than this
#: (relative): settled runs are within DECIDE_REMAINING of their limit, and coexisting orbits
#: of a jump differ by tens of per cent (the ROMs' loops: 1.3x to 4.7x).
DISTINCT_REL = 0.02
#: a run counts as settled if its predicted remaining distance is below this. (The settling
#: fit's limit ``fe_limit`` is reported, not used: from a start far off the FE orbit the
#: transient is not the linear decay the fit assumes -- e.g. 158 mm predicted at 32.05 rad/s
#: for a run heading for ~125 mm.)
DECIDE_REMAINING = 0.02
#: two unsettled runs head for one orbit if their headings are closer than this fraction of
#: their start gap. The heading is crude (exponential approach through start and end, measured
#: ~10-20 % of the gap off when the start is far); coexisting orbits keep the gap mostly open.
HEADING_GAP = 0.3
#: an unsettled FE run tracks a ROM's transient from the same start if their amplitudes at the
#: end of the run agree to this (relative) while the run has moved away from its start by more
#: than twice that. Measured: 0.1-1.4 % after 20 s for starts on CNDM / INDM orbits 10-80 %
#: away from the FE orbit (``gmmval fe-sweep ... --starts CNDM,INDM``, column LAGRANGE_transient)
TRANSIENT_TOL = 0.03


@dataclass
class FePoint:
    """One FE run at (Omega, w0) started from one ROM orbit (amplitudes of the response point's
    transverse displacement v2(l2) relative to the base, m)."""

    omega: float
    w0: float
    start_model: str
    start_branch: str            # "single", "lower" or "upper" (the ROM's stable orbits at omega)
    start_amplitude: float
    start_mean: float
    fe_amplitude: float          # half peak-to-peak over the last steady window
    fe_mean: float
    fe_limit: float              # fe_amplitude scaled by the settling fit's |c*| / |c_last|
    remaining: float             # predicted relative distance of the first harmonic from its limit
    multiplier: float            # fitted per-period decay of the slowest free motion
    fit_residual: float          # rms misfit of that fit relative to the rms increment
    ended: str                   # "converged" or "max_time" (fem_response)
    sim_time: float
    wall_time: float
    cpu_time: float
    newton_max_iterations: int | None = None   # set when the run needed more than [fem]'s

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "FePoint":
        """From :meth:`to_dict`; a field added later with a default may be absent."""
        f = cls.__dataclass_fields__
        missing = [k for k in f if k not in d and f[k].default is dataclasses.MISSING]
        if missing:
            raise KeyError(f"FePoint entry lacks {', '.join(missing)}")
        return cls(**{k: d[k] for k in f if k in d})


# --------------------------------------------------------------------------- ROM starts


def _grid(omegas: Sequence[float], step: float, pad: float) -> np.ndarray:
    """The requested Omegas plus points at most ``step`` apart from ``min - pad`` to ``max + pad``:
    the sweep needs small steps to follow a branch through the steep part of the curve."""
    lo, hi = min(omegas) - pad, max(omegas) + pad
    fill = np.linspace(lo, hi, int(np.ceil((hi - lo) / step)) + 1)
    return np.unique(np.round(np.concatenate([fill, np.asarray(omegas, float)]), 12))


def rom_orbits(case, model: str, w0: float, omegas: Sequence[float], *, n_modes: int | None = None,
               step: float = 0.01, pad: float = 0.3, progress: bool = False) -> dict[float, list]:
    """The stable periodic orbits of a ROM at each Omega, from an up and a down sweep.

    Inside a hysteresis zone the up- and the down-sweep follow different branches
    (:func:`gmm.sweep.sweep`); both orbits are returned, labelled "lower" / "upper" by amplitude.
    Elsewhere the two sweeps find the same orbit ("single").

    Returns
    -------
    dict
        omega -> list of (branch, :class:`validate.results.ResponseResult`) of the orbit
        (shooting from the sweep's state; its ``info`` holds q0, qd0, t0 for
        :func:`gmm.dynamics.orbit_state`).
    """
    from gmm.dynamics import rom_response
    from gmm.models import build_rom
    from gmm.sweep import sweep

    rom = build_rom(case, model, n_modes)
    grid = _grid(omegas, step, pad)
    up = sweep(rom, "omega", grid, w0, progress=progress, desc=f"{rom.name} up")
    down = sweep(rom, "omega", grid[::-1], w0, progress=progress, desc=f"{rom.name} down")
    n = rom.n
    out = {}
    for om in omegas:
        i = int(np.argmin(np.abs(grid - om)))
        j = len(grid) - 1 - i
        cand = []
        for res, k in ((up, i), (down, j)):
            if not res.info["stable"][k]:
                continue
            x = np.asarray(res.info["x0"][k], float)
            r = rom_response(rom, float(om), w0, q0=x[:n], qd0=x[n:])
            if r.info.get("stable", True):
                cand.append(r)
        cand.sort(key=lambda r: r.amplitude)
        if len(cand) == 2 and abs(cand[1].amplitude - cand[0].amplitude) > BRANCH_REL * cand[1].amplitude:
            out[float(om)] = [("lower", cand[0]), ("upper", cand[1])]
        elif cand:
            out[float(om)] = [("single", cand[-1])]
        else:
            out[float(om)] = []
    return out


# --------------------------------------------------------------------------- FE runs


def fe_point(res, omega: float, w0: float, start_model: str, branch: str, start) -> FePoint:
    """The sweep row of one FE run ``res`` (a ResponseResult of :meth:`validate.runs.Runs.fe_response`)
    started from the ROM orbit ``start``."""
    st = res.info["steady"]
    h1, h1_lim = st["harmonic1"], st["harmonic1_limit"]
    scale = h1_lim / h1 if np.isfinite(h1_lim) and h1 > 0 else float("nan")
    return FePoint(omega=float(omega), w0=float(w0), start_model=start_model, start_branch=branch,
                   start_amplitude=float(start.amplitude), start_mean=float(start.mean),
                   fe_amplitude=float(res.amplitude), fe_mean=float(res.mean),
                   fe_limit=float(res.amplitude * scale), remaining=float(st["remaining"]),
                   multiplier=float(st["multiplier"]), fit_residual=float(st["fit_residual"]), ended=res.ended,
                   sim_time=float(res.sim_time), newton_max_iterations=res.info.get("newton_max_iterations_retry"),
                   wall_time=float(res.wall_time), cpu_time=float(res.info["cpu_time"]))


def fe_sweep(case, w0: float, omegas: Iterable[float], starts: Sequence[str] = ("LAGRANGE", "CNDM"), *,
             n_modes: int | None = None, t_max: float = 20.0, fem_overrides: dict | None = None,
             runs=None, progress: bool = True, rom_step: float = 0.01, compare: Sequence[str] = (),
             transient_rom: str | None = "LAGRANGE", executor=None, same_start: float = 0.0,
             settle_t_max: float | None = None):
    """FE steady-state points at ``omegas`` (rad/s) and base amplitude ``w0`` (m), each started
    from every stable orbit of every ROM in ``starts``.

    Parameters
    ----------
    starts : sequence of str
        ROM models whose orbits start the FE runs (LAGRANGE, CNDM, INDM, LINEAR).
    n_modes : int, optional
        Modes of the ROMs (default ``[rom] modes``).
    t_max : float
        Simulated seconds per FE run (it stops earlier when settled to ``[fem] steady_tol``).
    fem_overrides : dict, optional
        ``[fem]`` keys for :func:`fem.transient.fem_response` (mesh, step...).
    runs : validate.runs.Runs, optional
        The run layer every FE run goes through (default ``Runs(case)``: the default cache).
    compare : sequence of str
        Further ROM models whose orbits are listed in the ROM table (no FE runs from them).
    transient_rom : str or None
        ROM integrated in time from every start for the FE run's duration
        (:func:`rom_transient`): column ``<MODEL>_transient`` (not cached; < 1 s per run).
    executor : validate.executor.Executor, optional
        Where the FE runs are computed (default: serially in this process).
    same_start : float
        Starts at one Omega whose amplitudes and means lie within this fraction of the amplitude
        of an earlier start (in ``starts`` order) are that start: one FE run, the row lists the
        others in ``same_as`` (0: every orbit starts its own run).
    settle_t_max : float, optional
        A run that ends unsettled after ``t_max`` is run again from its start for at most this
        long (:func:`run_until_settled`; its row says ``extended_from`` = t_max); None: no second run.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The FE runs (one row per start: omega, start_model, start_branch, start_amplitude,
        fe_amplitude, fe_mean, fe_limit, remaining, ended, sim_time, wall_time, ...; a run
        that failed has ``ended`` = "failed: <error>" and nan numbers), and the ROM orbits
        (omega, model, branch, amplitude, mean).
    """
    import pandas as pd

    from .executor import Executor, Failed
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    omegas = [float(o) for o in omegas]
    starts = [s.upper() for s in starts]
    for s in [*starts, *(c.upper() for c in compare)]:
        if s not in MODELS:
            raise ValueError(f"start model {s!r}; expected one of {', '.join(MODELS)}")
    shown = list(dict.fromkeys([*starts, *(c.upper() for c in compare)]))
    orbits = {m: rom_orbits(case, m, w0, omegas, n_modes=n_modes, step=rom_step, progress=progress)
              for m in shown}
    rom_rows = [{"omega": om, "model": m, "branch": b, "amplitude": r.amplitude, "mean": r.mean}
                for m in shown for om in omegas for b, r in orbits[m][om]]
    jobs, same = [], {}
    for om in omegas:
        for m in starts:
            for b, r in orbits[m][om]:
                twin = next((k for k, j in enumerate(jobs) if j[0] == om and _same_orbit(j[3], r, same_start)),
                            None)
                if twin is None:
                    jobs.append((om, m, b, r))
                else:
                    same.setdefault(twin, []).append(f"{m} {b}")
    if transient_rom:
        from gmm.models import build_rom

        transient_rom = transient_rom.upper()
        judge = build_rom(case, transient_rom, n_modes)
    fe_jobs = [dataclasses.replace(runs.fe_job(om, w0, r, float(t_max), overrides=fem_overrides),
                                   label=f"Omega={om:g} from {m} {b}") for om, m, b, r in jobs]
    executor = executor or Executor(progress=progress)
    specs = [(om, w0, r, fem_overrides) for om, _, _, r in jobs]
    outcomes, extended = run_until_settled(runs, executor, fe_jobs, specs, t_max, settle_t_max,
                                           desc=f"FE sweep w0={w0:g}")
    rows = []
    for k, ((om, m, b, r), res) in enumerate(zip(jobs, outcomes)):
        if isinstance(res, Failed):
            # one failed run must not lose the others: a row that says so (not cached)
            nan = float("nan")
            p = FePoint(omega=om, w0=float(w0), start_model=m, start_branch=b, start_amplitude=float(r.amplitude),
                        start_mean=float(r.mean), fe_amplitude=nan, fe_mean=nan, fe_limit=nan, remaining=nan,
                        multiplier=nan, fit_residual=nan, ended=f"failed: {res.error}", sim_time=nan,
                        wall_time=nan, cpu_time=nan)
        else:
            p = fe_point(res, om, w0, m, b, r)
        row = p.to_dict()
        if settle_t_max is not None:
            row["extended_from"] = float(t_max) if extended[k] else float("nan")
        if same_start:
            row["same_as"] = ", ".join(same.get(k, []))
        if transient_rom:
            row[f"{transient_rom}_transient"] = (rom_transient(judge, r, om, w0, p.sim_time)
                                                 if np.isfinite(p.sim_time) else float("nan"))
        rows.append(row)
    return pd.DataFrame(rows), pd.DataFrame(rom_rows, columns=["omega", "model", "branch", "amplitude", "mean"])


#: the time history a long FE run keeps: its last periods. A run is judged by its settled
#: amplitude and settling fit (the run's ``info``, computed over the whole run); a run of 2400 s at
#: h/4 records 38 M steps, whose JSON in the cache does not fit in memory (at the T-beam's fe-frc
#: page, the step study's h/4 run at 32.0598 rad/s lost its worker at every page run)
KEPT_PERIODS = 20


@dataclasses.dataclass(frozen=True)
class RunTail:
    """An FE run (a :class:`validate.runs.FeRun`) whose result keeps only the last ``periods``
    periods of its time history; amplitude, harmonics and settling are those of the whole run."""

    run: object
    periods: int

    def __call__(self):
        r = self.run()
        T = 2 * np.pi / r.omega
        n = int(np.searchsorted(r.t, r.t[-1] - self.periods * T * (1 + 1e-9)))
        return dataclasses.replace(r, t=np.array(r.t[n:]), channels={k: np.array(v[n:]) for k, v in r.channels.items()},
                                   info={**r.info, "kept_periods": self.periods})


def tail_job(runs, job, label: str, periods: int = KEPT_PERIODS):
    """The FE job ``job`` (of :meth:`validate.runs.Runs.fe_job`) with its result kept to the last
    ``periods`` periods (:class:`RunTail`), cached under its own key (``kept_periods`` added)."""
    key = {**dict(job.key.settings), "kept_periods": periods}
    return runs.job("response", "fe", key, RunTail(job.task, periods), job.decode, label)


def run_until_settled(runs, executor, jobs, specs, t_max: float, settle_t_max: float | None,
                      desc: str) -> tuple[list, list[bool]]:
    """The FE ``jobs`` (of :meth:`validate.runs.Runs.fe_job` for ``t_max``), and those that end
    unsettled ("max_time") again from the same start for at most ``settle_t_max`` simulated s.

    Next to a fold the slowest free motion decays by barely 0.1 % per period, so a start far from
    the FE orbit can need a thousand seconds where the others settle in a few hundred; running
    every point that long would multiply the whole grid's cost. The second run is its own cache
    entry (the key holds its duration), so the first stays valid for a caller that asks only for
    ``t_max``; it keeps the last :data:`KEPT_PERIODS` periods of its history (:func:`tail_job`).
    ``specs`` are the jobs' (omega, w0, start orbit, fem overrides).

    Returns
    -------
    (list, list of bool)
        Per job the outcome (the longer run's where one was made: a ResponseResult or a
        :class:`validate.executor.Failed`) and whether it was extended.
    """
    from .executor import Failed

    outcomes = executor.run(runs.cache, jobs, desc=desc)
    extended = [False] * len(jobs)
    if settle_t_max is None or settle_t_max <= t_max:
        return outcomes, extended
    again = [k for k, o in enumerate(outcomes) if not isinstance(o, Failed) and o.ended != "converged"]
    if not again:
        return outcomes, extended
    # kept to the last periods: the whole history of a long run at a fine step does not fit in memory
    more = [tail_job(runs, runs.fe_job(*specs[k][:3], float(settle_t_max), overrides=specs[k][3]),
                     f"{jobs[k].label} (to {settle_t_max:g} s)") for k in again]
    for k, o in zip(again, executor.run(runs.cache, more, desc=f"{desc}, unsettled runs to {settle_t_max:g} s")):
        outcomes[k], extended[k] = o, True
    return outcomes, extended


def _same_orbit(a, b, rel: float) -> bool:
    """Two ROM orbits (ResponseResults) close enough to start one FE run: amplitude and mean
    within ``rel`` of the larger amplitude."""
    if rel <= 0:
        return False
    scale = max(a.amplitude, b.amplitude)
    return abs(a.amplitude - b.amplitude) <= rel * scale and abs(a.mean - b.mean) <= rel * scale


def rom_transient(rom, start, omega: float, w0: float, sim_time: float, periods: int = 10) -> float:
    """Amplitude of a ROM integrated in time from the start orbit ``start`` (a ResponseResult
    of any ROM with the same modes: the modal coordinates are shared) over the whole periods
    of ``sim_time``, measured over the last ``periods`` periods as the FE run's window is: where
    that ROM's transient is when the FE run from the same state ended. Agreement of the two
    transients (not only of the orbits) says the FE follows that ROM's dynamics."""
    from gmm.dynamics import integrate, steps_per_period
    from validate.case import RomSettings

    T = 2 * np.pi / omega
    total = int(np.floor(sim_time / T + 1e-9))
    if total < periods:
        return float("nan")
    steps = steps_per_period(rom, omega, RomSettings())
    y = np.concatenate([np.asarray(start.info["q0"], float), np.asarray(start.info["qd0"], float)])
    t0 = float(start.info.get("t0", 0.0))
    _, _, y, _ = integrate(rom, omega, w0, y, t0, total - periods, steps, store=False)
    _, Y, _, _ = integrate(rom, omega, w0, y, t0 + (total - periods) * T, periods, steps)
    tip = rom.tip(Y[:, :rom.n])
    lo, hi = extrema(tip)
    return float(0.5 * (hi - lo))


# --------------------------------------------------------------------------- verdict


def _settled(row, decide: float = DECIDE_REMAINING) -> bool:
    return bool(np.isfinite(row["remaining"]) and row["remaining"] < decide)


def best_runs(runs):
    """Per Omega the run closest to its steady state (smallest predicted remaining distance):
    the FE's frequency-response point there. Its ``fe_amplitude`` is the last window's
    amplitude, good to about ``remaining``."""
    runs = runs[np.isfinite(runs["fe_amplitude"].to_numpy(float))]
    idx = runs.groupby("omega")["remaining"].idxmin()
    return runs.loc[idx].sort_values("omega").reset_index(drop=True)


def heading(row) -> float:
    """Where a run's amplitude is heading: the start amplitude A0 and the end amplitude A1 after
    t = sim_time, with the fitted per-period multiplier m of the free motion, extrapolated as
    an exponential approach A1 - L = r (A0 - L), r = m^(t/T). Cruder than the settling fit
    (it ignores beating and the amplitude dependence of the decay) but it uses the whole run
    rather than its last periods; ``nan`` without a decaying multiplier."""
    m = float(row["multiplier"])
    if not (np.isfinite(m) and 0 < m < 1):
        return float("nan")
    r = m ** (float(row["sim_time"]) * float(row["omega"]) / (2 * np.pi))
    return float((row["fe_amplitude"] - r * row["start_amplitude"]) / (1 - r))


def _gap(lo, hi) -> dict:
    """How two runs from different starts approach each other.

    gap_start / gap_end: difference of their start / end amplitudes; closure = 1 - |gap_end| /
    |gap_start|; heading_lo / heading_hi: :func:`heading` of each. Runs bound for one attractor
    head for the same amplitude; runs on two attractors head for different ones."""
    gap0 = hi["start_amplitude"] - lo["start_amplitude"]
    gap1 = hi["fe_amplitude"] - lo["fe_amplitude"]
    h_lo = float(lo["fe_amplitude"]) if _settled(lo) else heading(lo)
    h_hi = float(hi["fe_amplitude"]) if _settled(hi) else heading(hi)
    return {"gap_start": float(gap0), "gap_end": float(gap1), "closure": float(1 - abs(gap1) / abs(gap0)),
            "heading_lo": h_lo, "heading_hi": h_hi,
            "heading_gap": float(abs(h_hi - h_lo) / abs(gap0)) if np.isfinite(h_lo + h_hi) else float("nan")}


def _tracks(row, column: str) -> bool:
    """Does this unsettled run follow the ROM transient in ``column`` (see TRANSIENT_TOL)?"""
    if column not in row or not np.isfinite(row[column]):
        return False
    diff = abs(row["fe_amplitude"] - row[column]) / row["fe_amplitude"]
    moved = abs(row["fe_amplitude"] - row["start_amplitude"]) / row["start_amplitude"]
    return bool(diff < TRANSIENT_TOL and moved > 2 * diff)


def bistability(runs, distinct_rel: float = DISTINCT_REL, decide: float = DECIDE_REMAINING, roms=None,
                judge: str = "LAGRANGE") -> dict:
    """Do distinct starts end on distinct FE orbits at any Omega?

    At each Omega with starts more than ``distinct_rel`` apart:

    * ``distinct`` -- at least two runs have settled (remaining < ``decide``) on amplitudes more
      than ``distinct_rel`` apart: two FE orbits (bistability);
    * ``one orbit`` -- every run settled, all within ``distinct_rel``;
    * ``converging`` -- not all settled, but the runs with the smallest and the largest start
      head for amplitudes (:func:`heading`; a settled run's own amplitude) less than
      ``HEADING_GAP`` x their start gap apart (:func:`_gap`): one attractor, the runs still on
      their way to it;
    * ``tracks <judge>`` -- otherwise, if every unsettled run follows the ``judge`` ROM's
      transient from its own start (column ``<judge>_transient``, :func:`_tracks`) and that ROM
      has a single stable orbit at this Omega (``roms``): the FE follows dynamics with one
      attractor, an inference beyond what the runs themselves reached;
    * ``undecided`` -- otherwise (raise t_max).

    Returns
    -------
    dict with "bistable" (True if any Omega is distinct; False if every multi-start Omega is
    one orbit or converging; None otherwise), "bistable_at", "per_omega" (omega, runs, settled,
    amplitudes, state, and the gap record) and "fe_peak" (omega and amplitude of the largest
    point of :func:`best_runs`, with its remaining).
    """
    per, bist, open_ = [], [], False
    runs = runs[np.isfinite(runs["fe_amplitude"].to_numpy(float))]
    for om, g in runs.groupby("omega", sort=True):
        g = g.sort_values("start_amplitude")
        settled = np.array([_settled(r, decide) for _, r in g.iterrows()], bool)
        amps = g["fe_amplitude"].to_numpy(float)
        starts = g["start_amplitude"].to_numpy(float)
        rec = {"omega": float(om), "runs": int(len(g)), "settled": int(settled.sum()),
               "amplitudes": amps.tolist(), "starts": starts.tolist()}
        if len(g) < 2 or (starts.max() - starts.min()) <= distinct_rel * starts.max():
            rec["state"] = "single start"
        else:
            a = amps[settled]
            if len(a) >= 2 and (a.max() - a.min()) > distinct_rel * a.max():
                rec["state"] = "distinct"
                bist.append(float(om))
            elif settled.all():
                rec["state"] = "one orbit"
            else:
                gap = _gap(g.iloc[0], g.iloc[-1])
                rec.update(gap)
                ok = bool(np.isfinite(gap["heading_gap"]) and gap["heading_gap"] < HEADING_GAP and gap["closure"] > 0)
                if ok:
                    rec["state"] = "converging"
                else:
                    col = f"{judge}_transient"
                    single = roms is not None and list(roms[(roms["model"] == judge)
                                                            & np.isclose(roms["omega"], om)]["branch"]) == ["single"]
                    follow = all(_tracks(r, col) for (_, r), st in zip(g.iterrows(), settled) if not st)
                    rec["state"] = f"tracks {judge}" if single and follow else "undecided"
                    open_ |= rec["state"] == "undecided"
        per.append(rec)
    multi = [p for p in per if p["state"] != "single start"]
    verdict = True if bist else (None if open_ or not multi else False)
    best = best_runs(runs)
    k = int(np.argmax(best["fe_amplitude"].to_numpy())) if len(best) else None
    peak = ({"omega": float(best["omega"][k]), "amplitude": float(best["fe_amplitude"][k]),
             "remaining": float(best["remaining"][k])} if k is not None else {"omega": None, "amplitude": None})
    return {"bistable": verdict, "bistable_at": bist, "per_omega": per, "fe_peak": peak,
            "distinct_rel": distinct_rel, "decide_remaining": decide}


def rom_comparison(runs, roms):
    """ROM orbits next to the FE at the same Omega.

    Columns added to ``roms``: ``fe_amplitude`` and ``fe_remaining`` (the best-settled FE run at
    that Omega, :func:`best_runs`), ``fe_over_rom`` = fe_amplitude / amplitude, and
    ``fe_from_start`` / ``start_ratio``: the FE amplitude of the run started from this ROM orbit
    and its ratio to the orbit (how far the FE moved away from it in its run).
    """
    best = best_runs(runs).set_index("omega")
    own = {(float(r["omega"]), r["start_model"], r["start_branch"]): float(r["fe_amplitude"])
           for _, r in runs.iterrows()}
    out = roms.copy()
    out["fe_amplitude"] = [float(best["fe_amplitude"].get(float(o), np.nan)) for o in out["omega"]]
    out["fe_remaining"] = [float(best["remaining"].get(float(o), np.nan)) for o in out["omega"]]
    out["fe_over_rom"] = out["fe_amplitude"] / out["amplitude"]
    out["fe_from_start"] = [own.get((float(o), m, b), np.nan)
                            for o, m, b in zip(out["omega"], out["model"], out["branch"])]
    out["start_ratio"] = out["fe_from_start"] / out["amplitude"]
    return out
