"""The McKibben muscle's chamber volume ``V(l)`` and its slope, from the braid behind Chou's law.

A braid of thread length ``b_t`` wound ``n_t`` turns at the angle ``alpha``
to the muscle's axis is a cylinder of length ``l = b_t cos(alpha)`` and
diameter ``D = b_t sin(alpha) / (n_t pi)``, so its volume is

    V = pi D^2 l / 4 = b_t^3 sin^2(alpha) cos(alpha) / (4 pi n_t^2)
      = l (b_t^2 - l^2) / (4 pi n_t^2).

At rest (``l0``, ``d0``, ``alpha0``) ``b_t = l0 / cos(alpha0)`` and
``n_t = l0 tan(alpha0) / (pi d0)``; in Chou's constants
(:func:`pamleg.core.chou_eq2.beta_coefficients`, ``beta1 = 3 / tan^2(alpha0)``,
``beta2 = 1 / sin^2(alpha0)``) and the rest cross-section ``A = pi d0^2 / 4``:

    V(l)  = A l (beta2 - beta1 (l / l0)^2 / 3),      V(l0) = A l0,
    dV/dl = A (beta2 - beta1 (l / l0)^2),

and the virtual work of the pressure, ``F = -p dV/dl``, is Chou's Eq. (2),
``F = p A (beta1 (l / l0)^2 - beta2)``.  ``tests/forcelaw/test_chamber.py``
checks the braid form, the slope by finite differences and
``-p dV/dl`` against :func:`pamleg.core.chou_eq2.chou_force`.

The volume is largest at Chou's free length ``l0 sqrt(beta2 / beta1)``
(where the tension vanishes) and zero at ``l = b_t``.

References
----------
C.-P. Chou and B. Hannaford, "Measurement and modeling of McKibben pneumatic
artificial muscles", IEEE Trans. Robotics and Automation 12(1), 1996,
doi:10.1109/70.481753 (the braid's volume and ``F = -p dV/dl``, Section II).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.chou_eq2 import beta_coefficients, chou_bracket, piston_area

__all__ = ["chamber_volume", "chamber_volume_slope"]


def _constants(l0: ArrayLike, d0: ArrayLike, alpha0: ArrayLike) -> tuple[NDArray, ...]:
    beta1, beta2 = beta_coefficients(alpha0)
    return np.asarray(l0, dtype=float), piston_area(d0), beta1, beta2


def chamber_volume(length: ArrayLike, l0: ArrayLike, d0: ArrayLike,
                   alpha0: ArrayLike) -> NDArray:
    """The muscle's inner volume at `length`, ``A l (beta2 - beta1 (l/l0)^2 / 3)``.

    Parameters
    ----------
    length : array_like, m
        Muscle length ``l`` (below the braid's thread length ``l0 / cos(alpha0)``).
    l0 : array_like, m
        Rest length.
    d0 : array_like, m
        Inner diameter at rest.
    alpha0 : array_like, rad
        Braid angle at rest.

    Returns
    -------
    ndarray, m^3
        Broadcast shape of the inputs; ``A l0`` at rest length.
    """
    l0, area, beta1, beta2 = _constants(l0, d0, alpha0)
    length = np.asarray(length, dtype=float)
    return area * length * (beta2 - beta1 * (length / l0) ** 2 / 3.0)


def chamber_volume_slope(length: ArrayLike, l0: ArrayLike, d0: ArrayLike,
                         alpha0: ArrayLike) -> NDArray:
    """``dV/dl = A (beta2 - beta1 (l/l0)^2)``: minus Chou's tension per pascal.

    Parameters
    ----------
    length : array_like, m
        Muscle length.
    l0 : array_like, m
        Rest length.
    d0 : array_like, m
        Inner diameter at rest.
    alpha0 : array_like, rad
        Braid angle at rest.

    Returns
    -------
    ndarray, m^2
        Negative where Chou's muscle is taut (it shortens as it swells).
    """
    l0, area, beta1, beta2 = _constants(l0, d0, alpha0)
    length = np.asarray(length, dtype=float)
    return -area * chou_bracket(length, l0, beta1, beta2)
