"""One-line messages and argparse with pamleg's errors, for both front ends.

Imports nothing heavy: the command line builds these parsers for ``pamleg --help``.
"""

from __future__ import annotations

import argparse
import re
from typing import Any, NoReturn

from ..errors import PamlegError

__all__ = ["ArgParser", "CommandLineError", "RaisingArgParser", "one_line"]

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


class ArgParser(argparse.ArgumentParser):
    """argparse with pamleg's one-line errors: ``pamleg: error: COMMAND: what``, exit 2.

    A value such as ``-1.9e114`` or ``-.5e-3`` is a negative number, not an option.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        """Exit with status 2 and the one line ``pamleg: error: COMMAND: message``.

        Parameters
        ----------
        message : str
            argparse's message.

        Returns
        -------
        NoReturn
            Never returns: raises ``SystemExit(2)``.
        """
        where = self.prog.removeprefix("pamleg").strip()
        self.exit(2, f"pamleg: error: {where + ': ' if where else ''}{one_line(message)}\n")


class CommandLineError(PamlegError):
    """A flag the parser refused: ``line`` is what ``pamleg`` prints on stderr (one line).

    Raised instead of exiting by :class:`RaisingArgParser` (the API of ``pamleg
    explore`` answers with it).
    """

    def __init__(self, line: str):
        super().__init__(line)
        self.line = line


class RaisingArgParser(ArgParser):
    """:class:`ArgParser` that raises :class:`CommandLineError` instead of exiting."""

    def exit(self, status: int = 0, message: str | None = None) -> NoReturn:
        """Raise :class:`CommandLineError` with `message`, the line ``pamleg`` would print.

        Parameters
        ----------
        status : int
            The exit status ``pamleg`` would have (not used).
        message : str, optional

        Returns
        -------
        NoReturn
            Never returns.

        Raises
        ------
        CommandLineError
            Always.
        """
        raise CommandLineError((message or "").rstrip("\n"))
