"""Command line: a thin layer over the API.

``main(argv) -> int``.  Every subcommand takes ``--leg FILE`` (default: the
reference leg) and, where it prints results, ``--json`` for exactly one JSON
object on stdout (SI units, angles in radians; non-finite numbers are
``null``).  Bad input, or a file that cannot be read or written: one line on
stderr, exit status 2.  Interrupted (SIGINT, SIGTERM): one line, exit status
130 or 143 (128 + the signal), and an output folder keeps its previous set.

The subcommands come from an explicit table of command modules
(:data:`MODULES`), one per family; shared helpers live in
:mod:`pamleg.cli._common`.
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from .. import __version__
from ..errors import PamlegError
from . import (
    core,
    design,
    explore,
    fitpam,
    landing,
    plan,
    realisable,
    reproduce,
    sim,
    simulate,
    takeoff,
)
from ._common import to_jsonable

__all__ = ["MODULES", "CommandLineError", "Terminated", "build_parser", "command_parser",
           "main", "to_jsonable"]

#: The command modules, in the order their subcommands are listed.
MODULES = (core, takeoff, plan, realisable, reproduce, sim, simulate, landing, fitpam, design,
           explore)


_ERRATA_NOTE = ("ERRATA n (in these help texts, the leg files and the report) means item n "
                "of pamleg's errata list, docs/errata.md (installed as pamleg/data/errata.md); "
                "the report of `pamleg reproduce` quotes every item it cites.")


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$", re.IGNORECASE)


def one_line(text: str) -> str:
    """`text` as one printable line: line breaks and other control characters escaped.

    User input (a file name, a muscle name) may hold characters that a
    terminal or ``str.splitlines`` would break a line at.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in text)


class _Parser(argparse.ArgumentParser):
    """argparse with pamleg's one-line errors: ``pamleg: error: COMMAND: what``, exit 2.

    A value such as ``-1.9e114`` or ``-.5e-3`` is a negative number, not an option.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        where = self.prog.removeprefix("pamleg").strip()
        self.exit(2, f"pamleg: error: {where + ': ' if where else ''}{one_line(message)}\n")


class CommandLineError(PamlegError):
    """A flag the parser refused: ``line`` is what ``pamleg`` prints on stderr (one line).

    Raised instead of exiting by the parsers of :func:`command_parser` with
    ``raising=True`` (the API of ``pamleg explore`` answers with it).
    """

    def __init__(self, line: str):
        super().__init__(line)
        self.line = line


class _RaisingParser(_Parser):
    """:class:`_Parser` that raises :class:`CommandLineError` instead of exiting."""

    def exit(self, status: int = 0, message: str | None = None) -> NoReturn:
        raise CommandLineError((message or "").rstrip("\n"))


def _add_flags(p: argparse.ArgumentParser, cmd: Any) -> None:
    if cmd.leg_flag:
        p.add_argument("--leg", metavar="FILE|NAME",
                       help="leg file, or a shipped leg's name (pamleg leg --list; "
                            "default: reference)")
    if cmd.json_flag:
        p.add_argument("--json", action="store_true", help="print one JSON object")
    if cmd.configure is not None:
        cmd.configure(p)
    p.epilog = " ".join(filter(None, (p.epilog, _ERRATA_NOTE)))
    p.set_defaults(func=cmd.func)


def _find_command(name: str) -> Any:
    for module in MODULES:
        if name in module.COMMANDS.commands:
            return module.COMMANDS.commands[name]
    raise KeyError(f"no pamleg command {name!r}")


def command_parser(name: str, *, raising: bool = False) -> argparse.ArgumentParser:
    """The parser of subcommand `name` alone, giving the same values and messages.

    Parameters
    ----------
    name : str
        A subcommand of :data:`MODULES`.
    raising : bool
        Raise :class:`CommandLineError` with the line ``pamleg`` would print
        instead of printing it and exiting.

    Returns
    -------
    argparse.ArgumentParser
        Arguments without the subcommand's name.

    Raises
    ------
    KeyError
        No such subcommand.
    """
    cmd = _find_command(name)
    p = (_RaisingParser if raising else _Parser)(prog=f"pamleg {name}", description=cmd.help)
    _add_flags(p, cmd)
    return p


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``pamleg`` with every subcommand of :data:`MODULES`.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog="pamleg", description="Joint and foot stiffness of PAM-driven robot legs.",
        epilog="Units: SI in leg files and JSON (m, rad, Pa, N m/rad); flags say theirs "
               "(deg, MPa).  " + _ERRATA_NOTE)
    parser.add_argument("--version", action="version", version=f"pamleg {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in MODULES:
        for name, cmd in module.COMMANDS.commands.items():
            p = sub.add_parser(name, help=cmd.help, description=cmd.help)
            _add_flags(p, cmd)
    return parser


class Terminated(BaseException):
    """SIGTERM arrived while :func:`main` ran: raised by its handler and unwinds like
    ``KeyboardInterrupt`` (``finally`` blocks run: an output step removes its staging)."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pamleg`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 2 bad input (or a file that cannot be read or
        written), 3 a ``--strict`` check failed, 130 interrupted by SIGINT
        (Ctrl-C), 143 by SIGTERM.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    try:
        return args.func(args)
    except PamlegError as exc:
        sys.stderr.write(f"pamleg: error: {one_line(str(exc))}\n")
        return 2
    except BrokenPipeError:  # pragma: no cover - e.g. `pamleg takeoff | head`
        return 0
    except OSError as exc:  # e.g. a full disk: the output step has already cleaned up
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"pamleg: error: {one_line(where + str(exc.strerror or exc))}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("pamleg: interrupted\n")
        return 128 + signal.SIGINT
    except Terminated:
        sys.stderr.write("pamleg: interrupted\n")
        return 128 + signal.SIGTERM
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
