"""The ``homenav`` command line: one module per subcommand, each with ``add_parser`` and ``run``.

Errors a user causes (:class:`homenav.errors.HomenavError`) print as one ``homenav: error:``
line and exit with status 2; nothing else is caught.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from homenav import __version__
from homenav.errors import HomenavError

#: subcommand -> module under homenav.cli implementing it
SUBCOMMANDS = {
    "plan": "plan",
    "fuzzy": "fuzzy",
    "navigate": "navigate",
    "reproduce": "reproduce",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="homenav",
        description="Navigation for home service robots: adaptive-Octile JPS, look-ahead waypoints, "
        "fuzzy DWA.",
    )
    parser.add_argument("--version", action="version", version=f"homenav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS.values():
        try:
            mod = importlib.import_module(f"homenav.cli.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"homenav.cli.{module}":
                raise
            continue
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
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
