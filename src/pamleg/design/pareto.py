"""The Pareto front of a design search and the one member it recommends.

Candidate ``i`` *dominates* ``j`` when it is at least as good in every
objective and better in one (each objective with its direction, ``max`` or
``min``).  The front is the set of feasible candidates no feasible candidate
dominates; candidates with equal objectives do not dominate each other, so
all of them stay on the front.

The recommended member (:func:`best_index`) is the *compromise* of
compromise programming (Zeleny 1973; Deb, *Multi-Objective Optimization
using Evolutionary Algorithms*, 2001, Sec. 2.4): each objective is scaled
over the front to ``[0, 1]``, 0 at its best end and 1 at its worst (an
objective equal over the whole front scales to 0), and the member nearest the
ideal point (every objective 0) in the Euclidean norm is chosen; the lowest
candidate index wins a tie.  With one objective it is the best candidate.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["best_index", "dominates", "pareto_front"]

_BLOCK = 1024


def _as_minimised(values: ArrayLike, directions: Sequence[str]) -> NDArray:
    v = np.asarray(values, float)
    if v.ndim != 2 or v.shape[1] != len(directions):
        raise ValueError(f"values must be (n, {len(directions)}), got {v.shape}")
    bad = [d for d in directions if d not in ("max", "min")]
    if bad:
        raise ValueError(f"a direction is 'max' or 'min', got {bad[0]!r}")
    sign = np.array([-1.0 if d == "max" else 1.0 for d in directions])
    return v * sign


def dominates(a: ArrayLike, b: ArrayLike, directions: Sequence[str]) -> NDArray:
    """Whether objective vectors `a` dominate `b` (broadcast over leading axes).

    Parameters
    ----------
    a, b : array_like, ``(..., K)``
    directions : sequence of {'max', 'min'}, ``(K,)``

    Returns
    -------
    ndarray of bool, ``broadcast(a, b).shape[:-1]``
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    sign = np.array([-1.0 if d == "max" else 1.0 for d in directions])
    a, b = a * sign, b * sign
    return np.all(a <= b, axis=-1) & np.any(a < b, axis=-1)


def pareto_front(values: ArrayLike, directions: Sequence[str],
                 candidates: ArrayLike | None = None) -> NDArray:
    """Indices of the non-dominated rows of `values`.

    Parameters
    ----------
    values : array_like, ``(n, K)``
        Finite objective values.
    directions : sequence of {'max', 'min'}, ``(K,)``
    candidates : array_like of bool, ``(n,)``, optional
        Rows taking part (the feasible ones); default all.

    Returns
    -------
    ndarray of int
        Ascending row indices into `values`.

    Raises
    ------
    ValueError
        If a taking-part row is not finite.
    """
    v = _as_minimised(values, directions)
    take = np.ones(len(v), bool) if candidates is None else np.asarray(candidates, bool)
    idx = np.flatnonzero(take)
    if idx.size == 0:
        return idx
    w = v[idx]
    if not np.all(np.isfinite(w)):
        raise ValueError("objective values of the candidates on trial must be finite")
    if w.shape[1] <= 2:
        return np.sort(idx[_front_2d(w)])
    # sort by the objectives (lexicographic): a row can only be dominated by rows before it
    order = np.lexsort(w.T[::-1])
    w = w[order]
    keep = np.zeros(len(w), bool)
    front = np.empty((0, w.shape[1]))
    for s in range(0, len(w), _BLOCK):
        block = w[s:s + _BLOCK]
        # dominated by the front of the rows before the block (vectorised)
        dom = np.zeros(len(block), bool)
        for f in range(0, len(front), _BLOCK):
            F = front[f:f + _BLOCK]
            dom |= np.any(np.all(F[None] <= block[:, None], -1)
                          & np.any(F[None] < block[:, None], -1), axis=1)
        # the survivors in order, each against the block's members found before it
        found: list[int] = []
        for i in np.flatnonzero(~dom):
            if found:
                G = block[found]
                if np.any(np.all(G <= block[i], -1) & np.any(G < block[i], -1)):
                    continue
            found.append(int(i))
        keep[s + np.array(found, dtype=np.intp)] = True
        front = np.concatenate([front, block[found]])
    return np.sort(idx[order[keep]])


def _front_2d(w: NDArray) -> NDArray:
    """Non-dominated rows of one or two minimised objectives, by one sort (O(n log n)).

    In lexicographic order a row can only be dominated by rows before it: by
    a row of a smaller first objective whose second is not larger, or by a
    row of the same first objective whose second is smaller.
    """
    if w.shape[1] == 1:
        return np.flatnonzero(w[:, 0] == w[:, 0].min())
    order = np.lexsort((w[:, 1], w[:, 0]))
    a, b = w[order, 0], w[order, 1]
    first = np.r_[True, a[1:] != a[:-1]]                  # the start of each group of equal a
    group = np.cumsum(first) - 1
    group_min = b[first]                                  # sorted: each group's smallest b
    before = np.r_[np.inf, np.minimum.accumulate(group_min)[:-1]]   # over earlier groups
    dominated = (before[group] <= b) | (b > group_min[group])
    return order[~dominated]


def best_index(values: ArrayLike, directions: Sequence[str], front: ArrayLike) -> int | None:
    """The front member nearest the ideal point, objectives scaled over the front.

    Parameters
    ----------
    values : array_like, ``(n, K)``
    directions : sequence of {'max', 'min'}, ``(K,)``
    front : array_like of int
        Row indices of the front (:func:`pareto_front`).

    Returns
    -------
    int or None
        A row index from `front` (None if the front is empty).
    """
    front = np.asarray(front, int)
    if front.size == 0:
        return None
    v = _as_minimised(values, directions)[front]
    lo, hi = v.min(axis=0), v.max(axis=0)
    span = hi - lo
    scaled = np.where(span > 0, (v - lo) / np.where(span > 0, span, 1.0), 0.0)
    d = np.sqrt(np.sum(scaled * scaled, axis=-1))
    best = np.flatnonzero(d == d.min())
    return int(front[best].min())
