"""A leg-design search as data: the base leg, the varied keys, constraints and objectives.

Read from a TOML spec by :func:`pamleg.io.designspec.load_spec`; sampled and
applied to the base leg by :mod:`pamleg.design`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["CONSTRAINTS", "OBJECTIVES", "DesignSpec", "Variable"]

#: Constraints a spec may set, with what each means.
CONSTRAINTS: Mapping[str, str] = {
    "muscles_ok": "every muscle `ok` at every take-off sample (true) or not required (false)",
}
#: Objectives a spec may ask for (each "max" or "min"), with what each measures.
OBJECTIVES: Mapping[str, str] = {
    "realised_fraction": "fraction of take-off samples whose full K_q is realised exactly",
    "torque_fraction": "fraction of take-off samples where the torque is realised too",
    "error_mean": "mean relative foot-stiffness error of the realised ellipse",
    "peak_pressure": "highest planned pressure over the take-off, Pa",
    "landing_stable_fraction": "fraction of the landing grid that lands stably (MuJoCo)",
}


@dataclass(frozen=True)
class Variable:
    """One varied number of the leg file: a scalar key or one component of a vector key.

    Attributes
    ----------
    name : str
        The spec's path, with ``[i]`` for a vector's component (``'muscle.bi.insertion.at[1]'``).
    path : str
        The spec's path as written (``'muscle.bi.insertion.at'``).
    location : tuple
        Keys and list indices from the leg document's root to the number.
    lo, hi : float
        The sampled range, in the key's unit (``lo < hi``).
    """

    name: str
    path: str
    location: tuple[Any, ...]
    lo: float
    hi: float


@dataclass(frozen=True)
class DesignSpec:
    """A design search.

    Attributes
    ----------
    source : str
        The spec file, for messages.
    base : str
        A shipped leg's name or the base leg file's path.
    base_data : Mapping
        The base leg document (parsed TOML; never modified).
    base_dir : Path or None
        Folder the base leg's relative paths are relative to.
    variables : tuple of Variable
        In spec order, vectors expanded per component.
    constraints : Mapping
        Name -> value (:data:`CONSTRAINTS`).
    objectives : Mapping
        Name -> ``'max'`` or ``'min'`` (:data:`OBJECTIVES`).
    """

    source: str
    base: str
    base_data: Mapping[str, Any]
    base_dir: Path | None
    variables: tuple[Variable, ...]
    constraints: Mapping[str, Any]
    objectives: Mapping[str, str]

    @property
    def names(self) -> tuple[str, ...]:
        """The variables' names, the columns of a sample."""
        return tuple(v.name for v in self.variables)
