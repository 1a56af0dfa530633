"""The ``homenav`` command line: one module per subcommand, each with ``add_parser`` and ``run``.

Errors a user causes (:class:`homenav.errors.HomenavError`, and argparse's usage errors) print
as one ``homenav: error:`` line and exit with status 2; a closed pipe (``homenav ... | head``)
ends quietly. Nothing else is caught.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from homenav import __version__
from homenav.errors import HomenavError

#: subcommand -> module under homenav.cli implementing it
SUBCOMMANDS = {
    "plan": "plan",
    "fuzzy": "fuzzy",
    "navigate": "navigate",
    "reproduce": "reproduce",
    "evaluate": "evaluate",
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or of ``only`` (then only that subcommand's module is
    imported: ``homenav plan`` need not load the local planner's or the simulator's modules)."""
    parser = argparse.ArgumentParser(
        prog="homenav",
        description="Navigation for home service robots: adaptive-Octile JPS, look-ahead waypoints, "
        "fuzzy DWA.",
    )
    parser.add_argument("--version", action="version", version=f"homenav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in SUBCOMMANDS.items():
        if only is not None and name != only:
            continue
        try:
            mod = importlib.import_module(f"homenav.cli.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"homenav.cli.{module}":
                raise
            continue
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
        _one_line_errors(p)
    _one_line_errors(parser)
    return parser


def _one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Usage errors as one ``homenav: error:`` line with exit status 2, like every other bad input."""

    def error(message: str):
        print(f"homenav: error: {message} (see {parser.prog} --help)", file=sys.stderr)
        raise SystemExit(2)

    parser.error = error


def main(argv: list[str] | None = None) -> int:
    args_in = sys.argv[1:] if argv is None else argv
    # a known subcommand first: build (and import) only its parser; anything else (help, version,
    # a typo) gets the full parser and its usual message
    only = args_in[0] if args_in and args_in[0] in SUBCOMMANDS else None
    parser = build_parser(only)
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except HomenavError as exc:
        print(f"homenav: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("homenav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): stop writing; Python would otherwise complain again
        # when it flushes stdout at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
