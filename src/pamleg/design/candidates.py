"""Candidates of a design search: scrambled Sobol samples of the varied keys, as legs.

A sample is one row of numbers, one per :class:`pamleg.model.design.Variable`
(in spec order).  :func:`apply_sample` writes it into a copy of the base leg
document; :func:`candidate_leg` validates it as any leg file is validated,
so a candidate the leg reader refuses (a muscle that cannot reach its
attachments, a range check) is a failed candidate with that one-line reason.
"""

from __future__ import annotations

import copy
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import qmc

from ..errors import PamlegError
from ..io.legfile import leg_from_dict
from ..model.design import DesignSpec
from ..model.leg import Leg

__all__ = ["apply_sample", "candidate_leg", "sample_parameters"]


def sample_parameters(spec: DesignSpec, n: int, seed: int) -> NDArray:
    """``n`` scrambled Sobol points in the spec's ranges, the same for the same seed.

    Parameters
    ----------
    spec : DesignSpec
    n : int
        Number of candidates (a power of two keeps Sobol's balance; any n is allowed).
    seed : int
        Seed of the scrambling.

    Returns
    -------
    ndarray, ``(n, D)``
        Column ``j`` is :attr:`DesignSpec.variables` ``[j]`` in its unit.
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    lo = np.array([v.lo for v in spec.variables])
    hi = np.array([v.hi for v in spec.variables])
    sobol = qmc.Sobol(d=len(lo), scramble=True, seed=seed)
    with warnings.catch_warnings():  # n not a power of two: a documented, allowed choice
        warnings.simplefilter("ignore", UserWarning)
        unit = sobol.random(n)
    return qmc.scale(unit, lo, hi)


def apply_sample(spec: DesignSpec, x: ArrayLike) -> dict[str, Any]:
    """The base leg document with one sample's values written in.

    Parameters
    ----------
    spec : DesignSpec
    x : array_like, ``(D,)``

    Returns
    -------
    dict
        A new document (the spec's base is not modified).
    """
    x = np.asarray(x, float)
    if x.shape != (len(spec.variables),):
        raise ValueError(f"a sample has {len(spec.variables)} values, got shape {x.shape}")
    doc = copy.deepcopy(dict(spec.base_data))
    for v, value in zip(spec.variables, x, strict=True):
        node: Any = doc
        for key in v.location[:-1]:
            node = node[key]
        node[v.location[-1]] = float(value)
    return doc


def candidate_leg(spec: DesignSpec, x: ArrayLike, label: str = "candidate"
                  ) -> tuple[Leg | None, str | None]:
    """One candidate as a validated leg, or why the leg reader refuses it.

    Parameters
    ----------
    spec : DesignSpec
    x : array_like, ``(D,)``
    label : str
        Name of the candidate in messages (e.g. ``'candidate 17'``).

    Returns
    -------
    leg : Leg or None
    reason : str or None
        The reader's one line where it refuses the candidate.
    """
    try:
        return leg_from_dict(apply_sample(spec, x), f"<{label}>", spec.base_dir), None
    except PamlegError as exc:
        return None, str(exc)
