"""``gmmval report``: the validation report of a case (reports/<case>/index.html and friends)."""
from __future__ import annotations

from ..case import load_case
from ..cli import add_output_arguments, add_run_options, make_cache, make_executor, show_progress
from ..paths import output_dir
from ..profiles import PROFILES, get_profile
from ..report import write_report


def add_run_arguments(p) -> None:
    """--profile, --profile-set and the run options (shared by report and check)."""
    p.add_argument("--profile", default="fast", choices=list(PROFILES),
                   help="how much to compute: fast (CI, < 10 min on a clean clone) or full "
                        "(converged everything); default fast")
    p.add_argument("--profile-set", dest="profile_tweaks", action="append", default=[], metavar="KEY=VALUE",
                   help="change one setting of the profile for this run, e.g. sweep_points=9 or "
                        "fe_response.elements_per_beam=16 (repeatable; recorded in the report)")
    add_run_options(p)


DESCRIPTION = ("Run the GMM, the ROM variants and the FE model on the case (through the cache), compare them and "
               "write OUT/<case>/: index.html (static), figures/*.png, tables/*.csv, summary.json (every metric with "
               "its threshold and pass/fail) and compare.ipynb. The directory is written under a temporary name and "
               "swapped in at the end: an interrupted run leaves the previous report intact.")


def register(p) -> None:
    p.add_argument("--no-execute", action="store_true",
                   help="write the notebook without executing it (by default its cells run on the cached results)")
    add_output_arguments(p, out="directory that receives <case>/ (default reports)", out_default="reports")
    add_run_arguments(p)


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    profile = get_profile(args.profile, args.profile_tweaks)
    output_dir(args.out, case.name, "report")          # before the cluster starts or anything is computed
    cache = make_cache(args)
    with make_executor(args) as executor:
        path, summ = write_report(case, profile, args.out, cache, progress=show_progress(args),
                                  overrides=tuple(args.overrides), execute_notebook=not args.no_execute,
                                  executor=executor)
    failed = [m for m in summ["metrics"] if m["status"] in ("fail", "missing")]
    checked = [m for m in summ["metrics"] if m["threshold"] is not None]
    print(f"{case.name}: report written to {path / 'index.html'} ({summ['wall_time_s']:.1f} s; cache "
          f"{summ['cache']['hits']} read, {summ['cache']['computed']} computed)")
    if checked:
        print(f"thresholds: {len(checked) - len(failed)} of {len(checked)} met"
              + (f"; not met: {', '.join(m['key'] for m in failed)}" if failed else ""))
    else:
        print("thresholds: none in the case file ([thresholds]; gmmval check has nothing to check)")
    for m in summ["missing"]:
        print(f"not computed: {m['section']}: {m['reason']}")
    return 0
