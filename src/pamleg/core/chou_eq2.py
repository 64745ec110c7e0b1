"""Pneumatic artificial muscle: Chou's static force law, Eq. (2).

Pure NumPy functions on SI values; every function broadcasts its array
arguments.  The muscle parameters come from :class:`pamleg.model.legacy.PAM`.

References
----------
C.-P. Chou and B. Hannaford, "Measurement and modeling of McKibben pneumatic
artificial muscles", IEEE Trans. Robotics and Automation 12(1), 1996,
doi:10.1109/70.481753.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MAGIC_ANGLE_DEG",
    "STRETCH_TOLERANCE",
    "MuscleState",
    "beta_coefficients",
    "chou_bracket",
    "chou_force",
    "chou_force_slope",
    "chou_unit",
    "free_contraction",
    "geometric_state",
    "muscle_state",
    "piston_area",
    "state_names",
]

#: The braid angle arctan(sqrt 2) = 54.7356 deg at which beta1 = beta2 in Eq. (2):
#: a muscle braided at or above it produces no tension at rest length and
#: cannot contract.  pamleg rejects braid angles at or above 54.7 deg.
MAGIC_ANGLE_DEG = float(np.degrees(np.arctan(np.sqrt(2.0))))

#: Fraction of rest length by which a PAM may be found longer than ``l0``
#: before it is flagged ``over-stretched``.  The braid locks just past the rest
#: length, so a real McKibben muscle tolerates only a few per cent of
#: pre-tension (FESTO's DMSP data sheets allow a few per cent of nominal
#: length); 3 % also absorbs the attachment tolerances of a hand-built leg.
STRETCH_TOLERANCE = 0.03

_PRESSURE_RTOL = 1e-12  # relative slack on p_max so that p == p_max is 'ok'


class MuscleState(IntEnum):
    """State of one muscle evaluation (ERRATA 4).

    When several apply, the first in this order is reported:
    ``negative-pressure``, ``over-pressure``, ``over-stretched``,
    ``over-contracted``, ``slack``.  ``negative-pressure`` is a gauge pressure
    below 0 (a vacuum gives no tension); ``over-pressure`` one above ``p_max``
    or not finite.
    ``slack`` is geometric (Chou's bracket is negative, so no pressure
    gives tension); an unpressurised muscle in range is ``ok`` with zero
    tension.
    """

    OK = 0
    SLACK = 1
    OVER_CONTRACTED = 2
    OVER_STRETCHED = 3
    OVER_PRESSURE = 4
    NEGATIVE_PRESSURE = 5

    @property
    def label(self) -> str:
        """The state's name as printed by the CLI, e.g. ``'over-contracted'``."""
        return self.name.lower().replace("_", "-")


_LABELS = np.array([s.label for s in MuscleState])


def state_names(states: ArrayLike) -> NDArray[np.str_]:
    """Map integer :class:`MuscleState` codes to their labels.

    Parameters
    ----------
    states : array_like of int
        Codes as returned by :func:`muscle_state`.

    Returns
    -------
    ndarray of str
        Labels such as ``'ok'`` or ``'slack'``, same shape as `states`.
    """
    return _LABELS[np.asarray(states, dtype=np.intp)]


def beta_coefficients(alpha0: ArrayLike) -> tuple[NDArray, NDArray]:
    """Chou's constants of Eq. (2).

    Parameters
    ----------
    alpha0 : array_like, rad
        Initial braid angle between the muscle axis and a braid thread.

    Returns
    -------
    beta1, beta2 : ndarray, dimensionless
        ``beta1 = 3 / tan(alpha0)**2`` and ``beta2 = 1 / sin(alpha0)**2``.
    """
    alpha0 = np.asarray(alpha0, dtype=float)
    return 3.0 / np.tan(alpha0) ** 2, 1.0 / np.sin(alpha0) ** 2


def free_contraction(alpha0: ArrayLike) -> NDArray:
    """Contraction at which Chou's tension vanishes, ``1 - sqrt(beta2/beta1)``.

    Parameters
    ----------
    alpha0 : array_like, rad
        Initial braid angle.

    Returns
    -------
    ndarray, dimensionless
        1/3 at 30 deg.  Past it Eq. (2) turns negative and the muscle is slack.
    """
    beta1, beta2 = beta_coefficients(alpha0)
    return 1.0 - np.sqrt(beta2 / beta1)


def piston_area(d0: ArrayLike) -> NDArray:
    """The rest cross-section ``A = pi d0^2 / 4`` of Eq. (2).

    Parameters
    ----------
    d0 : array_like, m
        Inner diameter at rest.

    Returns
    -------
    ndarray, m^2
    """
    return np.pi * np.asarray(d0, dtype=float) ** 2 / 4.0


def chou_bracket(length: ArrayLike, l0: ArrayLike, beta1: ArrayLike,
                 beta2: ArrayLike) -> NDArray:
    """Chou's bracket ``beta1 (1 - eps)^2 - beta2`` of Eq. (2), ``1 - eps = l / l0``.

    Parameters
    ----------
    length, l0 : array_like, m
        Muscle length and rest length.
    beta1, beta2 : array_like, dimensionless
        :func:`beta_coefficients`.

    Returns
    -------
    ndarray
        Chou's tension per pascal over ``A``; positive where taut.
    """
    return beta1 * (np.asarray(length, dtype=float) / l0) ** 2 - beta2


def chou_unit(length: ArrayLike, l0: ArrayLike, area: ArrayLike, beta1: ArrayLike,
              beta2: ArrayLike) -> tuple[NDArray, NDArray]:
    """Chou's tension per pascal, Eq. (2), and its length slope, from the law's constants.

    ``F = p f(l)``: the form the batched planners use, where ``area`` and the
    betas are already per muscle (:func:`chou_force` is ``p f`` from ``d0``
    and ``alpha0``).

    Parameters
    ----------
    length : array_like, m
        Muscle length.
    l0 : array_like, m
        Rest length.
    area : array_like, m^2
        ``pi d0^2 / 4``.
    beta1, beta2 : array_like, dimensionless
        :func:`beta_coefficients`.

    Returns
    -------
    f : ndarray, N/Pa
        ``area max(0, bracket)``.
    df : ndarray, N/(Pa m)
        ``df/dl = 2 area beta1 l / l0^2`` where taut, 0 where slack.
    """
    length = np.asarray(length, dtype=float)
    bracket = chou_bracket(length, l0, beta1, beta2)
    taut = bracket > 0.0
    f = np.where(taut, area * bracket, 0.0)
    df = np.where(taut, 2.0 * area * beta1 * length / (l0 * l0), 0.0)
    return f, df


def geometric_state(length: ArrayLike, l0: ArrayLike, beta1: ArrayLike, beta2: ArrayLike,
                    max_contraction: ArrayLike) -> NDArray[np.int8]:
    """The part of :func:`muscle_state` that depends on length only (ERRATA 4).

    Parameters
    ----------
    length : array_like, m
        Muscle length.
    l0 : array_like, m
        Rest length.
    beta1, beta2 : array_like, dimensionless
        :func:`beta_coefficients`.
    max_contraction : array_like, dimensionless
        Largest contraction; beyond it ``over-contracted``.

    Returns
    -------
    ndarray of int8
        ``ok``, ``slack``, ``over-contracted`` or ``over-stretched``
        (:class:`MuscleState`), broadcast shape of the inputs; the highest
        priority wins, as in :func:`muscle_state`.
    """
    length = np.asarray(length, dtype=float)
    eps = (l0 - length) / l0
    shape = np.broadcast_shapes(np.shape(eps), np.shape(beta1), np.shape(beta2),
                                np.shape(max_contraction))
    state = np.full(shape, MuscleState.OK, dtype=np.int8)
    # Assign from lowest to highest priority so the highest wins.
    state[np.broadcast_to(beta1 * (1.0 - eps) ** 2 <= beta2, shape)] = MuscleState.SLACK
    state[np.broadcast_to(eps > max_contraction, shape)] = MuscleState.OVER_CONTRACTED
    state[np.broadcast_to(eps < -STRETCH_TOLERANCE, shape)] = MuscleState.OVER_STRETCHED
    return state


def chou_force(length: ArrayLike, pressure: ArrayLike, l0: float, d0: float,
               alpha0: float) -> NDArray:
    """Muscle tension from Chou's law, Eq. (2), floored at zero.

    ``F = p (pi d0^2 / 4) (beta1 (1 - eps)^2 - beta2)`` with
    ``eps = (l0 - l) / l0``.  Where the bracket is negative the law would make
    the muscle push; a braided muscle cannot, so the tension is 0 there and
    :func:`muscle_state` reports ``slack`` (ERRATA 4).  Likewise a negative
    (vacuum) gauge pressure gives no tension; it is reported ``negative-pressure``.

    Parameters
    ----------
    length : array_like, m
        Current muscle length ``l``.
    pressure : array_like, Pa
        Gauge pressure ``p``.
    l0 : float, m
        Rest length.
    d0 : float, m
        Initial diameter.
    alpha0 : float, rad
        Initial braid angle.

    Returns
    -------
    ndarray, N
        Tension, broadcast shape of `length` and `pressure`.
    """
    bracket = chou_bracket(length, l0, *beta_coefficients(alpha0))  # Eq. (2)
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)  # a braided muscle cannot push
    return p * piston_area(d0) * np.maximum(bracket, 0.0)


def chou_force_slope(length: ArrayLike, pressure: ArrayLike, l0: float, d0: float,
                     alpha0: float) -> NDArray:
    """Derivative of :func:`chou_force` with respect to muscle length.

    ``dF/dl = 2 p (pi d0^2 / 4) beta1 l / l0^2`` where the muscle is taut,
    0 where it is slack or the pressure is negative.

    Parameters
    ----------
    length : array_like, m
        Current muscle length.
    pressure : array_like, Pa
        Gauge pressure.
    l0 : float, m
        Rest length.
    d0 : float, m
        Initial diameter.
    alpha0 : float, rad
        Initial braid angle.

    Returns
    -------
    ndarray, N/m
        Length stiffness of the muscle at constant pressure.
    """
    beta1, beta2 = beta_coefficients(alpha0)
    length = np.asarray(length, dtype=float)
    taut = chou_bracket(length, l0, beta1, beta2) > 0.0  # a - b > 0 exactly when a > b
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)  # as in chou_force
    slope = 2.0 * p * piston_area(d0) * beta1 * length / l0**2
    return np.where(taut, slope, 0.0)


def muscle_state(length: ArrayLike, pressure: ArrayLike, l0: float, alpha0: float,
                 p_max: float, max_contraction: float) -> NDArray[np.int8]:
    """Classify each evaluation of the muscle (ERRATA 4).

    Parameters
    ----------
    length : array_like, m
        Current muscle length.
    pressure : array_like, Pa
        Gauge pressure.
    l0 : float, m
        Rest length.
    alpha0 : float, rad
        Initial braid angle.
    p_max : float, Pa
        Highest admissible pressure; pressures above it (or not finite) are
        ``over-pressure``, below 0 ``negative-pressure``.
    max_contraction : float, dimensionless
        Largest contraction the muscle reaches; beyond it ``over-contracted``.

    Returns
    -------
    ndarray of int8
        :class:`MuscleState` codes, broadcast shape of the inputs.  Longer than
        ``l0 (1 + STRETCH_TOLERANCE)`` is ``over-stretched``; a negative Chou
        bracket is ``slack``.
    """
    length = np.asarray(length, dtype=float)
    pressure = np.asarray(pressure, dtype=float)
    beta1, beta2 = beta_coefficients(alpha0)
    shape = np.broadcast_shapes(length.shape, pressure.shape)
    state = np.broadcast_to(geometric_state(length, l0, beta1, beta2, max_contraction),
                            shape).copy()
    # the pressure's states rank above the geometric ones
    bad_p = (pressure > p_max * (1.0 + _PRESSURE_RTOL)) | ~np.isfinite(pressure)
    state[np.broadcast_to(bad_p, shape)] = MuscleState.OVER_PRESSURE
    state[np.broadcast_to(pressure < 0.0, shape)] = MuscleState.NEGATIVE_PRESSURE
    return state
