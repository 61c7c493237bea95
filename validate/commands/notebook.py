"""``gmmval notebook``: the case-comparison notebook reports/<case>/compare.ipynb."""
from __future__ import annotations

from ..case import load_case
from ..cli import add_output_arguments, add_run_options, make_cache
from ..notebook import build_notebook, write_notebook
from ..paths import output_dir, write_manifest
from ..profiles import get_profile


DESCRIPTION = ("Write OUT/<case>/compare.ipynb (nbformat): it loads the cached results of the case (run gmmval report "
               "first, or set COMPUTE = True in it), draws the comparisons, and has cells that compare two ROM "
               "variants or two cases side by side. Nothing is computed by this command.")


def register(p) -> None:
    add_output_arguments(p, out="directory that receives <case>/ (default reports)", out_default="reports")
    p.add_argument("--profile", default="fast", help="profile whose cached results the notebook loads (default fast)")
    p.add_argument("--profile-set", dest="profile_tweaks", action="append", default=[], metavar="KEY=VALUE",
                   help="the --profile-set tweaks of the report run whose results to load (repeatable)")
    add_run_options(p, no_cache=False, progress=False, executor=False)


def run(args) -> int:
    case = load_case(args.case, args.overrides)
    profile = get_profile(args.profile, args.profile_tweaks)
    nb_dir = output_dir(args.out, case.name, "notebook")     # absent, or a report's or notebook's folder
    nb = build_notebook(case, profile, notebook_dir=nb_dir, cache=make_cache(args, write=False),
                        overrides=args.overrides)
    if not nb_dir.exists():
        nb_dir.mkdir()
        write_manifest(nb_dir, "notebook", case.name)
    path = write_notebook(nb, nb_dir / "compare.ipynb")
    print(f"{case.name}: notebook written to {path}")
    return 0
