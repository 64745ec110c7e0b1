"""Exceptions that pamleg raises for bad input; the CLI turns them into one line."""

from __future__ import annotations

__all__ = ["ForceDataError", "LegError", "PamlegError", "PlanError", "SingularPostureError"]


class PamlegError(ValueError):
    """Base class of the errors that a user's input causes."""


class LegError(PamlegError):
    """A leg file (or leg dictionary) that is missing, malformed or unphysical.

    Parameters
    ----------
    source : str
        The file (or a description of where the data came from).
    table : str or None
        TOML table, e.g. ``'knee'``.
    key : str or None
        Key inside the table, e.g. ``'t2'``.
    what : str
        What is wrong.
    """

    def __init__(self, source: str, table: str | None, key: str | None, what: str):
        self.source, self.table, self.key, self.what = source, table, key, what
        where = ""
        if table is not None:
            where = f"[{table}]" + (f" {key}" if key else "")
            where += ": "
        super().__init__(f"{source}: {where}{what}")


class SingularPostureError(PamlegError):
    """An operation needs the inverse Jacobian at a singular posture."""


class PlanError(PamlegError):
    """A stiffness plan that cannot be made from the input (ellipse, schedule)."""


class ForceDataError(PamlegError):
    """A measured force map (CSV) that is missing, malformed or unphysical."""
