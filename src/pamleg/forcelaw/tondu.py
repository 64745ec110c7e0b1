"""Tondu and Lopez's law: Chou's with a correction factor ``k`` on the contraction.

``F = (pi d0^2/4) p [A (1 - k eps)^2 - B]``, ``A = 3/tan^2(alpha0)``,
``B = 1/sin^2(alpha0)``, floored at 0.  With ``k = 1`` it is Chou's Eq. (2);
``k > 1`` makes the force fall faster with contraction, so that it vanishes
at the muscle's real maximum contraction
``eps_max = (1 - sqrt(B/A)) / k`` instead of Chou's ``1 - sqrt(B/A)`` (1/3 at
30 deg; a FESTO DMSP-10 stops pulling near 21 %).

References
----------
B. Tondu and P. Lopez, "Modeling and control of McKibben artificial muscle
robot actuators", IEEE Control Systems Magazine 20(2):15-38, 2000,
doi:10.1109/37.833638.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..core.chou_eq2 import beta_coefficients, piston_area
from ..model import Muscle
from ..model.ranges import Range
from .base import LawParameter, law_parameter, parameter
from .contraction import ContractionLaw

__all__ = ["TonduLaw"]


class TonduLaw(ContractionLaw):
    """``F = (pi d0^2/4) p [A (1 - k eps)^2 - B]``, floored at 0 (Tondu & Lopez 2000)."""

    name: ClassVar[str] = "tondu"
    pressure_affine: ClassVar[bool] = True
    title: ClassVar[str] = "Tondu & Lopez (2000), Chou's law with a contraction factor k"
    parameters: ClassVar[tuple[LawParameter, ...]] = (
        LawParameter("k", "-", Range(0.1, 20.0),
                     "correction factor on the contraction (1: Chou's law)"),)

    def surface(self, eps: NDArray, pressure: NDArray, muscles: Sequence[Muscle]
                ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """``S, dS/deps, dS/dp, d2S/(deps dp)`` of the bracket law.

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
        area = piston_area(parameter(muscles, "d0"))
        A, B = beta_coefficients(parameter(muscles, "alpha0"))
        k = law_parameter(muscles, "k")
        q = 1.0 - k * eps
        unit = area * (A * q * q - B)
        unit_e = -2.0 * k * area * A * q
        return pressure * unit, pressure * unit_e, unit, unit_e

    def _free_contraction(self, muscles: Sequence[Muscle]) -> NDArray:
        A, B = beta_coefficients(parameter(muscles, "alpha0"))
        return (1.0 - np.sqrt(B / A)) / law_parameter(muscles, "k")

    def affine_coefficients(self, length, muscles):  # noqa: ANN001, ANN201
        """``F0 = 0``, ``f`` the tension at 1 Pa, and their length slopes.

        Parameters
        ----------
        length : array_like, m, ``(..., M)``
        muscles : sequence of Muscle, length ``M``

        Returns
        -------
        F0 : ndarray, N
        f : ndarray, N/Pa
        dF0_dl : ndarray, N/m
        df_dl : ndarray, N/(m Pa)
        """
        length = np.asarray(length, dtype=float)
        f = self.force(length, np.ones_like(length), muscles)
        df = self.force_length_slope(length, np.ones_like(length), muscles)
        zero = np.zeros_like(f)
        return zero, f, zero, df
