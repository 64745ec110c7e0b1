"""Sárosi's empirical law for FESTO fluidic muscles.

``F = (a p + b) exp(c eps) + d p eps + e p + f``, floored at 0, with ``p``
the gauge pressure and ``eps`` the contraction.  It captures what Chou's
law misses on a real DMSP: a pressure threshold (``F < 0``, so no tension,
at low pressure) and a force that falls faster than quadratically with
contraction.  Sárosi writes it with ``p`` in bar and ``eps`` in per cent;
pamleg keeps SI (Pa and a fraction), so his coefficients convert as
``a/1e5``, ``b``, ``100 c``, ``d/1e3``, ``e/1e5``, ``f``.

It is affine in pressure above the threshold but not through it (the floor
at 0 moves with the contraction), so pamleg treats it as not pressure-affine:
``pamleg plan`` solves it by bounded Newton steps.

References
----------
J. Sárosi, "New approximation algorithm for the force of fluidic muscles",
Proc. 10th IEEE Jubilee Int. Symp. on Applied Computational Intelligence and
Informatics (SACI), Timisoara, 2015, pp. 229-233,
doi:10.1109/SACI.2015.7208204; compared with Martens & Boblan's model in
M. Martens and I. Boblan, "Modeling the static force of a Festo pneumatic
muscle actuator", Actuators 6(4):33, 2017, doi:10.3390/act6040033.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..model import Muscle
from ..model.ranges import Range
from .base import LawParameter, law_parameter
from .contraction import ContractionLaw

__all__ = ["SarosiLaw"]

_N_PER_PA = Range(-1.0, 1.0, "N/Pa")
_N = Range(-1e6, 1e6, "N")


class SarosiLaw(ContractionLaw):
    """``F = (a p + b) exp(c eps) + d p eps + e p + f``, floored at 0 (Sárosi 2015)."""

    name: ClassVar[str] = "sarosi"
    pressure_affine: ClassVar[bool] = False
    title: ClassVar[str] = "Sárosi (2015), an empirical law for FESTO fluidic muscles"
    parameters: ClassVar[tuple[LawParameter, ...]] = (
        LawParameter("a", "N/Pa", _N_PER_PA, "pressure term of the exponential"),
        LawParameter("b", "N", _N, "constant term of the exponential"),
        LawParameter("c", "-", Range(-1e3, 1e3), "rate of the exponential in contraction"),
        LawParameter("d", "N/Pa", _N_PER_PA, "pressure-contraction term"),
        LawParameter("e", "N/Pa", _N_PER_PA, "pressure term"),
        LawParameter("f", "N", _N, "constant term"),
    )

    def surface(self, eps: NDArray, pressure: NDArray, muscles: Sequence[Muscle]
                ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """``S, dS/deps, dS/dp, d2S/(deps dp)`` of Sárosi's expression.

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
        a, b, c, d, e, f = (law_parameter(muscles, k) for k in "abcdef")
        x = np.exp(np.clip(c * eps, -700.0, 700.0))
        S = (a * pressure + b) * x + d * pressure * eps + e * pressure + f
        S_e = c * (a * pressure + b) * x + d * pressure
        S_p = a * x + d * eps + e
        S_ep = a * c * x + d
        return S, S_e, S_p, S_ep
