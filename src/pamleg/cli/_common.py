"""Shared helpers of the command modules: JSON output, number parsing, tables, the registry.

Every command module registers its subcommands with :func:`command` into a
:class:`CommandTable` of its own; :mod:`pamleg.cli` lists the modules
explicitly, so no command is found by import-time discovery.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LegError
from ..leg import SHIPPED_LEGS, Leg, load_leg, reference_leg, shipped_leg

__all__ = ["CommandTable", "emit_json", "finite_float", "leg_from_args", "matrix_text",
           "positive_float", "posture_args", "text_table", "to_jsonable"]


@dataclass
class CommandTable:
    """Subcommands of one command module, in registration order.

    Attributes
    ----------
    commands : dict
        Name -> :class:`_Command`.
    """

    commands: dict[str, Any] = field(default_factory=dict)

    def command(self, name: str, help: str,
                configure: Callable[[argparse.ArgumentParser], None] | None = None,
                *, json_flag: bool = True, leg_flag: bool = True) -> Callable:
        """Register ``func(args) -> int`` as subcommand `name`.

        Parameters
        ----------
        name : str
        help : str
        configure : callable, optional
            ``configure(parser)`` adds the subcommand's own arguments.
        json_flag, leg_flag : bool
            Add ``--json`` / ``--leg`` (default both).

        Returns
        -------
        callable
            The decorator.
        """

        def deco(func: Callable[[argparse.Namespace], int]) -> Callable:
            self.commands[name] = _Command(func, help, configure, json_flag, leg_flag)
            return func

        return deco


class _Command:
    def __init__(self, func, help, configure, json_flag, leg_flag):  # noqa: ANN001
        self.func, self.help, self.configure = func, help, configure
        self.json_flag, self.leg_flag = json_flag, leg_flag


def to_jsonable(value: Any) -> Any:
    """Convert NumPy values and containers to JSON-ready Python; NaN/inf -> None.

    Parameters
    ----------
    value : Any
        A NumPy array or scalar, or a dict, list or tuple holding them.

    Returns
    -------
    Any
        The same structure built from dict, list, int, float, str and None.
    """
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def emit_json(obj: Any) -> None:
    """Print `obj` as one line of JSON (NaN and infinity become null).

    Parameters
    ----------
    obj : Any
        Anything :func:`to_jsonable` takes.
    """
    sys.stdout.write(json.dumps(to_jsonable(obj), allow_nan=False) + "\n")


def finite_float(text: str) -> float:
    """argparse type: a finite number.

    Parameters
    ----------
    text : str

    Returns
    -------
    float
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a positive finite number.

    Parameters
    ----------
    text : str

    Returns
    -------
    float
    """
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def leg_from_args(args: argparse.Namespace) -> Leg:
    """The leg of ``--leg FILE|NAME``, or the reference leg.

    A path that exists is read as a leg file; otherwise a name in
    :data:`pamleg.leg.SHIPPED_LEGS` is the shipped leg of that name.

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    Leg

    Raises
    ------
    LegError
        If the file is invalid, or neither a file nor a shipped leg's name.
    """
    if args.leg is None:
        return reference_leg()
    if not Path(args.leg).exists() and args.leg in SHIPPED_LEGS:
        return shipped_leg(args.leg)
    if not Path(args.leg).exists():
        raise LegError(args.leg, None, None, "no such file (nor a shipped leg: "
                       + ", ".join(SHIPPED_LEGS) + ")")
    return load_leg(args.leg)


def text_table(rows: Sequence[Sequence[Any]], header: Sequence[str]) -> str:
    """A plain-text table with a header rule; numbers to 6 significant digits.

    Parameters
    ----------
    rows : sequence of sequences
    header : sequence of str

    Returns
    -------
    str
    """
    cells = [[str(h) for h in header]] + [[_fmt(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                       enumerate(zip(r, widths, strict=True))) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = v.item()
    if isinstance(v, float | np.floating):
        return f"{float(v):.6g}"
    return str(v)


def matrix_text(m: np.ndarray) -> str:
    """A 2x2 matrix as ``[[a, b], [c, d]]`` to 6 significant digits.

    Parameters
    ----------
    m : ndarray, ``(2, 2)``

    Returns
    -------
    str
    """
    return "[[{:.6g}, {:.6g}], [{:.6g}, {:.6g}]]".format(*np.asarray(m).ravel())


def posture_args(p: argparse.ArgumentParser) -> None:
    """Add the required ``--knee-deg`` and ``--hip-deg`` posture flags to `p`.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    p.add_argument("--knee-deg", type=finite_float, required=True, help="knee angle, deg")
    p.add_argument("--hip-deg", type=finite_float, required=True, help="hip angle, deg")
