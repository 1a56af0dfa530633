"""The ``homenav`` command line: one module per subcommand, each with ``add_parser`` and ``run``.

Errors a user causes (:class:`homenav.errors.HomenavError`, and argparse's usage errors) print
as one ``homenav: error:`` line and exit with status 2; so do failures of the machine rather
than of homenav (an ``OSError`` such as a full disk, and running out of memory), since a
traceback would not help the user either. No warning text reaches the user for a bad input:
every warning raised while a subcommand runs (a numpy floating-point warning, say) is held back
and shown only if the subcommand succeeds, so a bad input prints its one error line alone;
homenav's own :class:`~homenav.errors.SlowConfigWarning` (a legal configuration slower than real
time) is one ``homenav: warning:`` line, printed once. Ctrl-C prints one ``homenav: interrupted`` line,
with how to resume where the subcommand can (``args._interrupt_hint``), and exits with 130; a
second Ctrl-C while homenav stops its workers is ignored. A closed pipe (``homenav ... | head``)
ends quietly. Anything else is a bug and shows its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import warnings
from collections.abc import Iterator
from typing import NoReturn

from homenav import __version__
from homenav.errors import HomenavError, SlowConfigWarning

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
    parser = _Parser(  # its subcommands' parsers are _Parsers too (add_subparsers' parser_class)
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
    return parser


class _Parser(argparse.ArgumentParser):
    """Usage errors as one ``homenav: error:`` line with exit status 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        print(f"homenav: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


#: The longest error line printed; a message echoing a huge input is cut.
MAX_ERROR_CHARS = 1000


def one_line(message: object) -> str:
    """``message`` as one line of at most :data:`MAX_ERROR_CHARS` characters.

    >>> one_line("a\\n  b")
    'a b'
    """
    text = " ".join(str(message).split())
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


def _os_error(exc: OSError) -> str:
    what = exc.strerror or str(exc) or type(exc).__name__
    return f"{exc.filename}: {what}" if exc.filename else what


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
    held: list[tuple] = []
    try:
        with _warnings_held(held):
            code = int(args._run(args) or 0)
        for w in held:  # the command succeeded: its warnings are shown as Python would
            warnings.showwarning(*w)
        return code
    except HomenavError as exc:
        print(f"homenav: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if argv is None:
            # the process's own command line, about to exit; called in-process (a test, a script
            # calling main([...])) the caller's Ctrl-C handling is left as it was: an ignored
            # SIGINT would be inherited by every process it starts later
            _ignore_further_interrupts()
        hint = getattr(args, "_interrupt_hint", None)
        print(one_line(f"homenav: interrupted{'; ' + hint if hint else ''}"), file=sys.stderr)
        return 130
    except MemoryError:
        print("homenav: error: out of memory (the limits on input sizes are in homenav.limits; "
              "lower them or give smaller input)", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader went away (``| head``): stop writing; Python would otherwise complain again
        # when it flushes stdout at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:  # the machine, not homenav: a full disk, a vanished file system, ...
        print(f"homenav: error: {one_line(_os_error(exc))}", file=sys.stderr)
        return 2


@contextlib.contextmanager
def _warnings_held(held: list[tuple]) -> Iterator[None]:
    """Within: a :class:`SlowConfigWarning` is one ``homenav: warning:`` line (each text once per
    process); every other warning is appended to ``held`` (module docstring). A forked worker process
    shows the others as Python would."""
    pid, shown = os.getpid(), set()
    original = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, SlowConfigWarning):
            text = one_line(message)
            if text not in shown:
                shown.add(text)
                print(f"homenav: warning: {text}", file=sys.stderr)
        elif os.getpid() != pid:
            original(message, category, filename, lineno, file, line)
        else:
            held.append((message, category, filename, lineno, file, line))

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


def _ignore_further_interrupts() -> None:
    # The user pressed Ctrl-C once and gets one line; pressing it again while Python tears down
    # (worker processes, Dask clients) must not add a traceback.
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):  # not the main thread: nothing to do
        pass
