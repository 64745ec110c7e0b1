"""Shared helpers of the command modules: JSON output, number parsing, tables, the registry.

Every command module registers its subcommands with :func:`command` into a
:class:`CommandTable` of its own; :mod:`pamleg.cli` lists the modules
explicitly, so no command is found by import-time discovery.
"""

from __future__ import annotations

import argparse
import fnmatch
import functools
import io
import json
import math
import sys
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LegError, PamlegError
from ..leg import SHIPPED_LEGS, Leg, load_leg, reference_leg, shipped_leg
from ..model.ranges import ANGLE_DEG, POSTURE_DEG, SEMI_AXIS, Range
from ..output import OutputError, check_output_dir

__all__ = ["CommandTable", "NonFiniteResult", "ellipse_args", "ellipse_given", "emit_json",
           "json_object", "leg_from_args", "matrix_text", "num", "out_from_args",
           "posture_args", "print_json",
           "posture_from_args", "ranged", "say", "text_table", "to_jsonable"]


@dataclass
class CommandTable:
    """Subcommands of one command module, in registration order.

    Attributes
    ----------
    commands : dict
        Name -> :class:`_Command`.
    """

    commands: dict[str, Any] = field(default_factory=dict)

    def command(self, name: str,
                configure: Callable[[argparse.ArgumentParser], None] | None = None,
                *, json_flag: bool = True, leg_flag: bool = True,
                json_object: Callable[..., dict[str, Any]] | None = None) -> Callable:
        """Register ``func(args) -> int`` as subcommand `name`.

        Its one-line help is in the command table, :data:`pamleg.cli.COMMANDS`,
        which ``pamleg --help`` lists without importing the command's module.

        Parameters
        ----------
        name : str
        configure : callable, optional
            ``configure(parser)`` adds the subcommand's own arguments.
        json_flag, leg_flag : bool
            Add ``--json`` / ``--leg`` (default both).
        json_object : callable, optional
            ``json_object(args, leg=None) -> dict``: the object ``--json`` prints,
            already JSON-ready (:func:`json_object`); the one function both the
            command and ``pamleg explore``'s API call (:mod:`pamleg.server.api`).

        Returns
        -------
        callable
            The decorator.
        """

        def deco(func: Callable[[argparse.Namespace], int]) -> Callable:
            self.commands[name] = _Command(_stdout_after_output(func), configure, json_flag,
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


class _Command:
    def __init__(self, func, configure, json_flag, leg_flag, json_object):  # noqa: ANN001
        self.func, self.configure = func, configure
        self.json_flag, self.leg_flag, self.json_object = json_flag, leg_flag, json_object


class NonFiniteResult(PamlegError):
    """A result holds NaN or infinity where its JSON contract has no null."""


def to_jsonable(value: Any, nullable: Sequence[str] | None = None) -> Any:
    """Convert NumPy values and containers to JSON-ready Python; NaN/inf -> None.

    Parameters
    ----------
    value : Any
        A NumPy array or scalar, or a dict, list or tuple holding them.
    nullable : sequence of str, optional
        If given, the only key paths where a non-finite number may become
        null: ``fnmatch`` patterns over dotted keys without list indices
        (``'realised.*'``, ``'unconstrained.*'``, ``'p_knee'``).  A non-finite
        number anywhere else raises :class:`NonFiniteResult` naming its path.
        By default every non-finite number becomes null.

    Returns
    -------
    Any
        The same structure built from dict, list, int, float, str and None.

    Raises
    ------
    NonFiniteResult
        With `nullable` given, a non-finite number outside it.
    """
    return _jsonable(value, None if nullable is None else tuple(nullable), "")


def _jsonable(value: Any, nullable: tuple[str, ...] | None, _path: str) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v, nullable, f"{_path}.{k}" if _path else str(k))
                for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v, nullable, _path) for v in value]
    if isinstance(value, np.ndarray):
        if nullable is not None and value.dtype.kind in "fc" and not np.all(np.isfinite(value)):
            _check_nullable(_path, nullable)
            nullable = None  # checked for the whole array
        return _jsonable(value.tolist(), nullable, _path)
    if isinstance(value, np.generic):
        return _jsonable(value.item(), nullable, _path)
    if isinstance(value, float) and not math.isfinite(value):
        if nullable is not None:
            _check_nullable(_path, nullable)
        return None
    return value


def _check_nullable(path: str, nullable: Sequence[str]) -> None:
    if not any(fnmatch.fnmatchcase(path, pattern) for pattern in nullable):
        raise NonFiniteResult(f"the result's {path or 'value'} is not finite (NaN or "
                              "infinity): the input is outside what pamleg can compute "
                              "(please report it if every input was in range)")


def json_object(obj: Any, nullable: Sequence[str] = ()) -> Any:
    """`obj` made JSON-ready as ``--json`` prints it: only `nullable` paths may hold null.

    Parameters
    ----------
    obj : Any
        Anything :func:`to_jsonable` takes.
    nullable : sequence of str
        Key-path patterns whose non-finite numbers become null (the result's
        documented nulls); any other non-finite number is an error.

    Returns
    -------
    Any
        What :func:`to_jsonable` returns.

    Raises
    ------
    NonFiniteResult
        A non-finite number outside `nullable`.
    """
    return to_jsonable(obj, tuple(nullable))


def print_json(obj: Any) -> None:
    """Print a JSON-ready object (:func:`json_object`) as one line of strict JSON.

    Parameters
    ----------
    obj : Any
        dict, list, int, float, str, bool and None only, every float finite.
    """
    sys.stdout.write(json.dumps(obj, allow_nan=False) + "\n")


def emit_json(obj: Any, nullable: Sequence[str] = ()) -> None:
    """Print `obj` as one line of strict JSON; only `nullable` paths may hold null.

    Parameters
    ----------
    obj : Any
        Anything :func:`to_jsonable` takes.
    nullable : sequence of str
        Key-path patterns whose non-finite numbers print as null (the
        result's documented nulls); any other non-finite number is an error.

    Raises
    ------
    NonFiniteResult
        Before anything is printed.
    """
    print_json(json_object(obj, nullable))


def ranged(r: Range) -> Callable[[str], float]:
    """argparse type: a finite number inside the range `r` (:mod:`pamleg.model.ranges`).

    Parameters
    ----------
    r : Range

    Returns
    -------
    callable
        ``str -> float``, raising :class:`argparse.ArgumentTypeError` with the range.
    """

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        try:
            return r.check(value)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


def out_from_args(args: argparse.Namespace) -> Path | None:
    """The checked folder of ``--out DIR``, or None without the flag.

    Checked before any work (:func:`pamleg.output.check_output_dir`: nothing
    is created until the run's files are swapped in).

    Parameters
    ----------
    args : argparse.Namespace
        With ``out``.

    Returns
    -------
    Path or None

    Raises
    ------
    PamlegError
        ``--out: ...`` saying which folder and why it cannot be used.
    """
    if args.out is None:
        return None
    try:
        return check_output_dir(args.out)
    except OutputError as exc:
        raise PamlegError(f"--out: {exc}") from None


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


#: Text output fits this many characters per line.
TEXT_WIDTH = 100
#: A number smaller than this fraction of its column's (or matrix's) largest is
#: rounding noise of a difference of larger numbers and prints as 0.
NOISE = 1e-12


def text_table(rows: Sequence[Sequence[Any]], header: Sequence[str], *,
               key_columns: int = 1, width: int = TEXT_WIDTH) -> str:
    """A plain-text table with a header rule; numbers to 6 significant digits.

    A number below :data:`NOISE` times its column's largest magnitude prints
    as ``0``, a NaN (a quantity that does not exist there) as ``-``.  A table
    wider than `width` is split into blocks of columns, one under the other,
    each repeating the first `key_columns` columns.

    Parameters
    ----------
    rows : sequence of sequences
    header : sequence of str
    key_columns : int
        Columns repeated in every block (e.g. the time).
    width : int
        Largest line length, characters.

    Returns
    -------
    str
    """
    ncol = len(header)
    scale = [max((abs(float(r[c])) for r in rows if _is_float(r[c])
                  and math.isfinite(float(r[c]))), default=0.0) for c in range(ncol)]
    cells = [[str(h) for h in header]] + [[_fmt(v, scale[c]) for c, v in enumerate(r)]
                                          for r in rows]
    widths = [max(len(r[c]) for r in cells) for c in range(ncol)]
    keys = list(range(min(key_columns, ncol)))
    blocks: list[list[int]] = []
    for c in range(len(keys), ncol):
        cols = blocks[-1] if blocks else None
        if cols is None or sum(widths[k] + 2 for k in keys + cols) + widths[c] > width:
            blocks.append([c])
        else:
            cols.append(c)
    out = []
    for cols in blocks or [[]]:
        sel = keys + cols
        lines = ["  ".join(r[c].rjust(widths[c]) if c else r[c].ljust(widths[c])
                           for c in sel).rstrip() for r in cells]
        lines.insert(1, "  ".join("-" * widths[c] for c in sel))
        out.append("\n".join(lines))
    return "\n\n".join(out)


def _is_float(v: Any) -> bool:
    return isinstance(v, float | np.floating) or (isinstance(v, np.ndarray) and v.ndim == 0
                                                  and v.dtype.kind == "f")


def _fmt(v: Any, scale: float = 0.0) -> str:
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = v.item()
    if isinstance(v, float | np.floating):
        v = float(v)
        if math.isnan(v):
            return "-"  # a quantity that does not exist here (a slack muscle's pressure)
        if math.isfinite(v) and abs(v) <= NOISE * scale:
            return "0"
        return f"{v:.6g}"
    return str(v)


def num(value: float, spec: str = ".3g") -> str:
    """`value` formatted with `spec`, or ``-`` where it is not finite (undefined here).

    Parameters
    ----------
    value : float
    spec : str
        A format spec, e.g. ``'.3g'``.

    Returns
    -------
    str
    """
    value = float(value)
    return format(value, spec) if math.isfinite(value) else "-"


def say(text: str) -> None:
    """Print a line of prose wrapped to :data:`TEXT_WIDTH` (continuations indented).

    Parameters
    ----------
    text : str
    """
    print(textwrap.fill(text, TEXT_WIDTH, subsequent_indent="  ", break_long_words=False,
                        break_on_hyphens=False))


def matrix_text(m: np.ndarray) -> str:
    """A 2x2 matrix as ``[[a, b], [c, d]]`` to 6 significant digits.

    An entry below :data:`NOISE` times the largest prints as ``0``.

    Parameters
    ----------
    m : ndarray, ``(2, 2)``

    Returns
    -------
    str
    """
    v = np.asarray(m, dtype=float).ravel()
    scale = float(np.max(np.abs(v[np.isfinite(v)]), initial=0.0))
    return "[[{}, {}], [{}, {}]]".format(*(_fmt(x, scale) for x in v))


def posture_args(p: argparse.ArgumentParser) -> None:
    """Add the required ``--knee-deg``, ``--hip-deg`` and ``--ignore-limits`` flags to `p`.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    p.add_argument("--knee-deg", type=ranged(POSTURE_DEG), required=True,
                   help="knee angle q2, deg (pamleg's sign convention; within the leg's "
                        "[limits] knee_deg)")
    p.add_argument("--hip-deg", type=ranged(POSTURE_DEG), required=True,
                   help="hip angle q3, deg (within the leg's [limits] hip_deg)")
    p.add_argument("--ignore-limits", action="store_true",
                   help="evaluate a posture outside the leg's joint limits instead of "
                        f"failing (still within {POSTURE_DEG.text()})")


def ellipse_args(p: argparse.ArgumentParser, *, required: bool) -> None:
    """Add ``--a``, ``--b`` and ``--theta-e-deg``, the Eq. (20) ellipse, to `p`.

    Parameters
    ----------
    p : argparse.ArgumentParser
    required : bool
        Whether the three flags must be given.
    """
    what = ("semi-axis {} of Eq. (20): of the unit-energy foot displacement ellipse, m "
            f"(principal stiffness 1/{{}}^2 N/m; within {SEMI_AXIS.text()})")
    p.add_argument("--a", type=ranged(SEMI_AXIS), required=required, metavar="A",
                   help=what.format("a", "a"))
    p.add_argument("--b", type=ranged(SEMI_AXIS), required=required, metavar="B",
                   help=what.format("b", "b"))
    p.add_argument("--theta-e-deg", type=ranged(ANGLE_DEG), required=required, metavar="T",
                   help="ellipse angle theta_e of Eqs. (17)/(20), deg: the a-axis points "
                        "at -theta_e from the x axis (ERRATA 5); within "
                        f"{ANGLE_DEG.text()}")


def ellipse_given(args: argparse.Namespace) -> bool:
    """True if ``--a``, ``--b`` and ``--theta-e-deg`` give a constant ellipse.

    Parameters
    ----------
    args : argparse.Namespace
        With ``a``, ``b``, ``theta_e_deg`` (:func:`ellipse_args`) and ``schedule``.

    Returns
    -------
    bool
        False when none of the three is given.

    Raises
    ------
    PamlegError
        Some of the three but not all, or all three beside ``--schedule``.
    """
    given = [v is not None for v in (args.a, args.b, args.theta_e_deg)]
    if any(given) and not all(given):
        raise PamlegError("give --a, --b and --theta-e-deg together (or a --schedule)")
    if all(given) and args.schedule is not None:
        raise PamlegError("give either --a/--b/--theta-e-deg or --schedule, not both")
    return all(given)


def posture_from_args(args: argparse.Namespace, leg: Leg) -> tuple[float, float]:
    """``(knee, hip)`` in rad from the posture flags, inside the leg's joint limits.

    Parameters
    ----------
    args : argparse.Namespace
        With ``knee_deg``, ``hip_deg`` and ``ignore_limits`` (:func:`posture_args`).
    leg : Leg

    Returns
    -------
    tuple of float, rad

    Raises
    ------
    PamlegError
        A joint outside ``[limits]`` without ``--ignore-limits``, naming the
        joint, the value and the range.
    """
    knee, hip = math.radians(args.knee_deg), math.radians(args.hip_deg)
    if not args.ignore_limits:
        for name, deg, (lo, hi) in (("knee", args.knee_deg, leg.limits.knee),
                                    ("hip", args.hip_deg, leg.limits.hip)):
            lo_d, hi_d = math.degrees(lo), math.degrees(hi)
            if not lo_d - 1e-9 <= deg <= hi_d + 1e-9:
                raise PamlegError(f"{leg.source}: --{name}-deg {deg:g} is outside the leg's "
                                  f"{name} limits [{lo_d:g}, {hi_d:g}] deg ([limits] "
                                  f"{name}_deg; pass --ignore-limits to evaluate it anyway)")
    return knee, hip
