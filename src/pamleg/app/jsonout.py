"""Results made JSON-ready as ``--json`` prints them (and ``pamleg explore`` answers).

Strict JSON: NumPy values become Python numbers and lists; a non-finite number
becomes null only where the result documents one.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import PamlegError

__all__ = ["NonFiniteResult", "json_object", "to_jsonable"]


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
        kind = value.dtype.kind
        if kind in "biu" or (kind == "f" and np.all(np.isfinite(value))):
            # tolist() already gives bool, int and finite float: nothing left to convert
            return value.tolist()
        if nullable is not None and kind in "fc" and not np.all(np.isfinite(value)):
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
