"""``gmmval check``: every metric of a case against the limits in its [thresholds]."""
from __future__ import annotations

from ..case import load_case
from ..case.metrics import CURVE_PREFIXES
from ..check import evaluate, format_table
from ..cli import make_cache, make_executor, show_progress
from ..compare import compare
from ..pipeline import collect
from ..profiles import get_profile
from .report import add_run_arguments


DESCRIPTION = ("Compute (through the cache) and compare the models of the case, print every metric against its limit "
               "from the case file's [thresholds], and exit 1 if any limit is exceeded or cannot be checked (its data "
               "source is missing), 0 if all are met, 2 on a bad case file or option. Tighten or loosen a limit for "
               "one run with --set thresholds.KEY=VALUE.")


def register(p) -> None:
    add_run_arguments(p)


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    profile = get_profile(args.profile, args.profile_tweaks)
    cache = make_cache(args)
    with make_executor(args) as executor:
        # the response curves (the FE's takes minutes cold) only when a limit is on them
        curves = any(k.startswith(tuple(CURVE_PREFIXES)) for k in case.thresholds.values)
        results = collect(case, profile, cache, progress=show_progress(args), executor=executor, curves=curves)
    verdicts = evaluate(compare(results).metrics, case.thresholds.values)
    print(f"{case.name} [{profile.label}]")
    print(format_table(verdicts))
    for m in results.missing:
        print(f"not computed: {m.section}: {m.reason}")
    checked = [v for v in verdicts if v.threshold is not None]
    failed = [v for v in checked if v.failed]
    if not checked:
        print("no thresholds in the case file ([thresholds]): nothing checked")
    else:
        print(f"{len(checked) - len(failed)} of {len(checked)} thresholds met"
              + (f"; FAILED: {', '.join(v.key for v in failed)}" if failed else ""))
    return 1 if failed else 0
