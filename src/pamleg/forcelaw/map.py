"""A measured force map as a force law: a C1 monotone bicubic Hermite surface.

The map (:class:`pamleg.model.ForceMap`) gives the force on a grid of
pressures and contractions.  Between the grid points pamleg interpolates
with a bicubic Hermite surface whose nodal slopes ``dF/dp`` and ``dF/deps``
are those of Fritsch and Carlson's monotone piecewise-cubic interpolant
along each grid line (:class:`scipy.interpolate.PchipInterpolator`), and whose
cross slope is the mean of the two monotone slopes of those slopes.  Hence:

* on every grid line the surface *is* the monotone cubic through that
  line's points (tests check it against SciPy), so it does not overshoot
  the data: a force that falls with contraction keeps falling, and a zero
  measured between zeros stays zero;
* ``F``, ``dF/dl`` and ``dF/dp`` are continuous everywhere (C1), which the
  stiffness needs: ``dF/dl`` of a piecewise-linear map would jump at every
  measured length.

Outside the measured range the law does not guess.  Longer than the map's
longest length (contraction below the smallest measured) is
``over-stretched``; shorter than its shortest is ``over-contracted`` unless
the map measured zero force there at every pressure (then ``slack``: the
muscle has stopped pulling); a pressure above the highest measured is
refused when the leg is read (``p_max`` may not exceed it).  There the force
continues the surface linearly (C1) so that the numbers stay finite, and the
state says it is not ``ok``: the planner holds such a muscle at 0 Pa and the
simulation gives it no tension.

References
----------
F. N. Fritsch and R. E. Carlson, "Monotone piecewise cubic interpolation",
SIAM J. Numer. Anal. 17(2):238-246, 1980, doi:10.1137/0717021.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..model import ForceMap, Muscle
from .contraction import ContractionLaw

__all__ = ["MapLaw", "hermite_table", "map_surface"]


def _pchip_slopes(x: NDArray, y: NDArray, axis: int) -> NDArray:
    from scipy.interpolate import PchipInterpolator  # heavy: only a map's table needs it

    return PchipInterpolator(x, y, axis=axis).derivative()(x)


@lru_cache(maxsize=64)
def hermite_table(fmap: ForceMap) -> tuple[NDArray, NDArray, NDArray]:
    """Grid and per-cell Hermite coefficients of `fmap`'s surface.

    Parameters
    ----------
    fmap : ForceMap

    Returns
    -------
    P : ndarray, Pa, ``(nP,)``
    E : ndarray, ``(nE,)``
    Q : ndarray, ``(nP - 1, nE - 1, 4, 4)``
        For the cell ``[P_i, P_i+1] x [E_j, E_j+1]``: rows are the value at
        ``i``, at ``i+1``, then ``h_p dF/dp`` at ``i``, ``i+1``; columns the
        same in ``eps`` with ``h_e dF/deps`` (N).  ``S = b_p^T Q b_e`` with
        ``b = (H00, H01, H10, H11)`` the cubic Hermite basis.
    """
    P, E, F = fmap.pressures, fmap.contractions, fmap.forces
    Fp = _pchip_slopes(P, F, 0)
    Fe = _pchip_slopes(E, F, 1)
    Fpe = 0.5 * (_pchip_slopes(E, Fp, 1) + _pchip_slopes(P, Fe, 0))
    hp, he = np.diff(P), np.diff(E)
    nP, nE = len(P), len(E)
    Q = np.empty((nP - 1, nE - 1, 4, 4))
    for a in (0, 1):
        rows = slice(a, nP - 1 + a)
        for b in (0, 1):
            cols = slice(b, nE - 1 + b)
            Q[:, :, a, b] = F[rows, cols]
            Q[:, :, 2 + a, b] = hp[:, None] * Fp[rows, cols]
            Q[:, :, a, 2 + b] = he[None, :] * Fe[rows, cols]
            Q[:, :, 2 + a, 2 + b] = hp[:, None] * he[None, :] * Fpe[rows, cols]
    for a in (P, E, Q):
        a.setflags(write=False)
    return P, E, Q


#: Up to this many points the surface gathers each point's 16 coefficients at once.
_GATHER_LIMIT = 1 << 14


def _basis(t: NDArray) -> tuple[NDArray, NDArray]:
    """Cubic Hermite basis ``(H00, H01, H10, H11)`` and its derivative, ``(4, ...)``."""
    t2, t3 = t * t, t * t * t
    b = np.stack([2 * t3 - 3 * t2 + 1, -2 * t3 + 3 * t2, t3 - 2 * t2 + t, t3 - t2])
    db = np.stack([6 * t2 - 6 * t, -6 * t2 + 6 * t, 3 * t2 - 4 * t + 1, 3 * t2 - 2 * t])
    return b, db


def map_surface(fmap: ForceMap, eps: NDArray, pressure: NDArray
                ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``S, dS/deps, dS/dp, d2S/(deps dp)`` of the map's surface, linear beyond its grid.

    Parameters
    ----------
    fmap : ForceMap
    eps : ndarray, ``(...)``
        Contraction.
    pressure : ndarray, Pa, ``(...)``

    Returns
    -------
    S, S_eps : ndarray, N
    S_p, S_eps_p : ndarray, N/Pa
    """
    P, E, Q = hermite_table(fmap)
    eps, pressure = np.broadcast_arrays(np.asarray(eps, float), np.asarray(pressure, float))
    pc = np.clip(pressure, P[0], P[-1])
    ec = np.clip(eps, E[0], E[-1])
    i = np.clip(np.searchsorted(P, pc, side="right") - 1, 0, len(P) - 2)
    j = np.clip(np.searchsorted(E, ec, side="right") - 1, 0, len(E) - 2)
    hp, he = P[i + 1] - P[i], E[j + 1] - E[j]
    bp, dbp = _basis((pc - P[i]) / hp)
    be, dbe = _basis((ec - E[j]) / he)
    if eps.size <= _GATHER_LIMIT:  # few points (a simulation step): one gather, four einsums
        q = Q[i, j]
        S, S_p, S_e, S_ep = (np.einsum("a...,...ab,b...->...", u, q, v)
                             for u, v in ((bp, be), (dbp, be), (bp, dbe), (dbp, dbe)))
    else:  # many points: coefficient by coefficient, without a (..., 4, 4) gather
        S = np.zeros(eps.shape)
        S_p, S_e, S_ep = np.zeros(eps.shape), np.zeros(eps.shape), np.zeros(eps.shape)
        for a in range(4):
            for b in range(4):
                q = Q[i, j, a, b]
                S += q * bp[a] * be[b]
                S_p += q * dbp[a] * be[b]
                S_e += q * bp[a] * dbe[b]
                S_ep += q * dbp[a] * dbe[b]
    S_p, S_e, S_ep = S_p / hp, S_e / he, S_ep / (hp * he)
    # beyond the grid: the C1 linear continuation (the state flags it)
    dp, de = pressure - pc, eps - ec
    S = S + dp * S_p + de * S_e + dp * de * S_ep
    S_p, S_e = S_p + de * S_ep, S_e + dp * S_ep
    return S, S_e, S_p, S_ep


class MapLaw(ContractionLaw):
    """A measured force map, interpolated by a C1 monotone bicubic Hermite surface."""

    name: ClassVar[str] = "map"
    pressure_affine: ClassVar[bool] = False
    title: ClassVar[str] = "a measured force map, monotone bicubic Hermite (Fritsch-Carlson)"

    @staticmethod
    def _groups(muscles: Sequence[Muscle]) -> dict[ForceMap, list[int]]:
        groups: dict[ForceMap, list[int]] = {}
        for i, m in enumerate(muscles):
            groups.setdefault(m.law_params["map"], []).append(i)
        return groups

    def surface(self, eps: NDArray, pressure: NDArray, muscles: Sequence[Muscle]
                ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """``S, dS/deps, dS/dp, d2S/(deps dp)`` of each muscle's map.

        Parameters
        ----------
        eps : ndarray, ``(..., M)``
        pressure : ndarray, Pa, ``(..., M)``
        muscles : sequence of Muscle, length ``M``

        Returns
        -------
        S, S_eps : ndarray, N
        S_p, S_eps_p : ndarray, N/Pa
        """
        eps, pressure = np.broadcast_arrays(eps, pressure)
        groups = self._groups(muscles)
        if len(groups) == 1:
            return map_surface(next(iter(groups)), eps, pressure)
        out = [np.empty(eps.shape) for _ in range(4)]
        for fmap, idx in groups.items():
            for o, part in zip(out, map_surface(fmap, eps[..., idx], pressure[..., idx]),
                               strict=True):
                o[..., idx] = part
        return tuple(out)  # type: ignore[return-value]

    def outside(self, eps: NDArray, muscles: Sequence[Muscle]) -> tuple[NDArray, NDArray]:
        """Longer or shorter than the lengths the map measured.

        Shorter counts only where the map still measured force at its
        shortest length (else the muscle is ``slack`` there).

        Parameters
        ----------
        eps : ndarray, ``(..., M)``
        muscles : sequence of Muscle, length ``M``

        Returns
        -------
        too_long, too_short : ndarray of bool
        """
        lo = np.empty(len(muscles))
        hi = np.empty(len(muscles))
        for fmap, idx in self._groups(muscles).items():
            E = fmap.contractions
            lo[idx] = E[0]
            hi[idx] = E[-1] if np.any(fmap.forces[:, -1] > 0.0) else np.inf
        tol = 1e-12
        return eps < lo - tol, eps > hi + tol
