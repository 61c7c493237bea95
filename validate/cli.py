"""The ``gmmval`` command line.

Each subcommand lives in :mod:`validate.commands` as a module with ``register(subparsers)``;
this module only assembles them and turns user errors into one-line messages (exit 2).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from .case import CaseError

#: subcommand modules in validate/commands, in the order ``--help`` lists them
COMMANDS = ["modal", "fem-modal", "fem-response", "report", "check", "notebook", "rom-response", "rom-sweep", "bench", "study", "slewing", "fe-sweep"]


class UserError(Exception):
    """A mistake in how a command was called (not a bug): printed as one line, exit 2."""


def add_case_arguments(p: argparse.ArgumentParser) -> None:
    """CASE and the repeatable ``--set KEY=VALUE`` every command takes."""
    p.add_argument("case", metavar="CASE", help="case file (TOML), e.g. cases/tbeam_chen2022.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case value without editing the file, e.g. --set beams.1.length=0.35 "
                        "(array indices count from 0) or --set damping.c=0.01; repeatable")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): bad input is one line, exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="gmmval",
        description="Cross-validate global-mode reduced-order models of beam structures against "
                    "geometrically nonlinear finite elements, from one TOML case file.")
    from . import __version__

    parser.add_argument("--version", action="version", version=f"gmmval {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f".commands.{name.replace('-', '_')}", __package__).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CaseError, UserError) as exc:
        print(f"gmmval: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gmmval: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:                      # output piped into e.g. `head`: not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    # run the imported module's main: under `python -m validate.cli` this file is __main__, and
    # the commands raise validate.cli.UserError, a class distinct from __main__.UserError
    from validate.cli import main as _main

    sys.exit(_main())
