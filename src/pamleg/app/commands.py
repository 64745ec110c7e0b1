"""The command table both front ends use: each command's flags and its JSON function.

A command module registers its subcommands into a :class:`CommandTable` of its
own.  A :class:`CommandSet` is the table of every command: each name, the
module that registers it (imported when the command is first looked up) and
its one-line help; it builds a command's parser.  The command line holds one
(:data:`pamleg.cli.COMMAND_SET`) and hands it to the server of ``pamleg
explore``, so neither front end imports the other.

Imports nothing heavy: ``pamleg --help`` lists the table.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import io
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from .lines import ArgParser, RaisingArgParser

__all__ = ["Command", "CommandEntry", "CommandSet", "CommandTable"]


class CommandEntry(NamedTuple):
    """A row of a :class:`CommandSet`.

    Attributes
    ----------
    module : str
        The command module that registers the subcommand (imported when it runs).
    help : str
        The one-line help ``pamleg --help`` lists.
    """

    module: str
    help: str


@dataclass
class CommandTable:
    """Subcommands of one command module, in registration order.

    Attributes
    ----------
    commands : dict
        Name -> :class:`Command`.
    """

    commands: dict[str, Any] = field(default_factory=dict)

    def command(self, name: str,
                configure: Callable[[argparse.ArgumentParser], None] | None = None,
                *, json_flag: bool = True, leg_flag: bool = True,
                json_object: Callable[..., dict[str, Any]] | None = None) -> Callable:
        """Register ``func(args) -> int`` as subcommand `name`.

        Its one-line help is in the table of every command (:class:`CommandSet`;
        :data:`pamleg.cli.COMMANDS`), which ``pamleg --help`` lists without
        importing the command's module.

        Parameters
        ----------
        name : str
        configure : callable, optional
            ``configure(parser)`` adds the subcommand's own arguments.
        json_flag, leg_flag : bool
            Add ``--json`` / ``--leg`` (default both).
        json_object : callable, optional
            ``json_object(args, leg=None) -> dict``: the object ``--json`` prints,
            already JSON-ready (:func:`pamleg.app.jsonout.json_object`); the one function both the
            command and ``pamleg explore``'s API call (:mod:`pamleg.server.api`).

        Returns
        -------
        callable
            The decorator.
        """

        def deco(func: Callable[[argparse.Namespace], int]) -> Callable:
            self.commands[name] = Command(_stdout_after_output(func), configure, json_flag,
                                           leg_flag, json_object)
            return func

        return deco


def _stdout_after_output(func: Callable[[argparse.Namespace], int]
                         ) -> Callable[[argparse.Namespace], int]:
    """`func`, with what it prints held back until it returns when ``--out`` is given.

    A command with ``--out DIR`` prints its result only once the folder is
    written: if writing fails (a full disk) or the run is interrupted, the
    error is the only output and stdout stays empty.  Without ``--out`` the
    output streams as it is printed.
    """

    @functools.wraps(func)
    def run(args: argparse.Namespace) -> int:
        if getattr(args, "out", None) is None:
            return func(args)
        real, held = sys.stdout, io.StringIO()
        sys.stdout = held
        try:
            code = func(args)
        finally:
            sys.stdout = real
        real.write(held.getvalue())
        return code

    return run


class Command:
    """One registered subcommand: its function, flags and JSON function.

    Attributes
    ----------
    func : callable
        ``func(args) -> int``, the exit status.
    configure : callable or None
        ``configure(parser)`` adds the subcommand's own arguments.
    json_flag, leg_flag : bool
        Whether it takes ``--json`` / ``--leg``.
    json_object : callable or None
        ``json_object(args, leg=None) -> dict``, the object ``--json`` prints.
    """

    def __init__(self, func, configure, json_flag, leg_flag, json_object):  # noqa: ANN001
        self.func, self.configure = func, configure
        self.json_flag, self.leg_flag, self.json_object = json_flag, leg_flag, json_object


class CommandSet:
    """Every command: name -> :class:`CommandEntry`, and the parser of each.

    Parameters
    ----------
    entries : mapping of str to CommandEntry
        The commands, in the order ``pamleg --help`` lists them.
    epilog : str
        Text added to the end of every command's help.
    """

    def __init__(self, entries: Mapping[str, CommandEntry], *, epilog: str = ""):
        self.entries = entries
        self.epilog = epilog

    def find(self, name: str) -> Command:
        """The registered subcommand `name`: its flags, function and JSON function.

        Imports its command module if it is not yet imported.

        Parameters
        ----------
        name : str
            A command of :attr:`entries`.

        Returns
        -------
        Command

        Raises
        ------
        KeyError
            No such command.
        """
        entry = self.entries.get(name)
        if entry is None:
            raise KeyError(f"no pamleg command {name!r}")
        return importlib.import_module(entry.module).COMMANDS.commands[name]

    def add_flags(self, p: argparse.ArgumentParser, name: str) -> None:
        """Add command `name`'s flags (``--leg``, ``--json``, its own) to `p`.

        Sets the parser's default ``func`` to the command's function.

        Parameters
        ----------
        p : argparse.ArgumentParser
        name : str
            A command of :attr:`entries`.
        """
        cmd = self.find(name)
        if cmd.leg_flag:
            p.add_argument("--leg", metavar="FILE|NAME",
                           help="leg file, or a shipped leg's name (pamleg leg --list; "
                                "default: reference)")
        if cmd.json_flag:
            p.add_argument("--json", action="store_true", help="print one JSON object")
        if cmd.configure is not None:
            cmd.configure(p)
        p.epilog = " ".join(filter(None, (p.epilog, self.epilog)))
        p.set_defaults(func=cmd.func)

    def parser(self, name: str, *, raising: bool = False) -> argparse.ArgumentParser:
        """The parser of command `name` alone, giving the same values and messages.

        Parameters
        ----------
        name : str
            A command of :attr:`entries`.
        raising : bool
            Raise :class:`pamleg.app.lines.CommandLineError` with the line
            ``pamleg`` would print instead of printing it and exiting.

        Returns
        -------
        argparse.ArgumentParser
            Arguments without the command's name.

        Raises
        ------
        KeyError
            No such command.
        """
        if name not in self.entries:
            raise KeyError(f"no pamleg command {name!r}")
        p = (RaisingArgParser if raising else ArgParser)(
            prog=f"pamleg {name}", description=self.entries[name].help)
        self.add_flags(p, name)
        return p
