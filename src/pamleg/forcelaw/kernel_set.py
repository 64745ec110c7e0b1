"""A muscle set's force laws as the arguments of the compiled law kernels.

:func:`law_set` gathers, per muscle, the law code and the parameter row of
:mod:`pamleg.core.law_kernels` (the compiled twins of the laws of this
package) and the Hermite table of the set's measured map.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core import law_kernels as lk
from ..core.chou_eq2 import beta_coefficients, piston_area
from ..model import Muscle
from . import get_law
from .base import parameter
from .map import hermite_table

__all__ = ["law_set"]

#: Each law's own parameters in the row's slots from :data:`pamleg.core.law_kernels.EXTRA` on.
_EXTRA_KEYS = {"chou": (), "tondu": ("k",), "sarosi": tuple("abcdef"), "map": ()}


def law_set(muscles: Sequence[Muscle]) -> lk.LawSet | None:
    """The :class:`~pamleg.core.law_kernels.LawSet` of `muscles`, or None.

    Parameters
    ----------
    muscles : sequence of Muscle, length ``M``
        Each of a registered law.

    Returns
    -------
    LawSet or None
        None when the set has no muscle, a law the kernels do not know, or
        more than one measured map (the callers then take the NumPy path).
    """
    if not muscles or any(m.law not in lk.LAW_CODES for m in muscles):
        return None
    maps = list(dict.fromkeys(m.law_params["map"] for m in muscles if m.law == "map"))
    if len(maps) > 1:
        return None
    prm = np.zeros((len(muscles), lk.NPARAM))
    prm[:, lk.L0] = parameter(muscles, "l0")
    prm[:, lk.AREA] = piston_area(parameter(muscles, "d0"))
    prm[:, lk.BETA1], prm[:, lk.BETA2] = beta_coefficients(parameter(muscles, "alpha0"))
    prm[:, lk.P_MAX] = parameter(muscles, "p_max")
    prm[:, lk.MAX_C] = parameter(muscles, "max_contraction")
    prm[:, lk.LONG_EPS], prm[:, lk.SHORT_EPS] = -np.inf, np.inf
    for i, m in enumerate(muscles):
        law = get_law(m.law)
        prm[i, lk.FREE_C] = law.free_contraction([m])[0]
        keys = _EXTRA_KEYS[m.law]
        prm[i, lk.EXTRA:lk.EXTRA + len(keys)] = [m.law_params[k] for k in keys]
    if maps:
        fmap = maps[0]
        P, E, Q = hermite_table(fmap)
        mapped = np.array([m.law == "map" for m in muscles])
        prm[mapped, lk.LONG_EPS] = E[0]
        prm[mapped, lk.SHORT_EPS] = E[-1] if np.any(fmap.forces[:, -1] > 0.0) else np.inf
    else:
        P, E, Q = np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((1, 1, 4, 4))
    code = np.array([lk.LAW_CODES[m.law] for m in muscles], dtype=np.int64)
    # writable contiguous copies (the table is read-only): one numba type for every set
    return lk.LawSet(code, prm, np.array(P, float), np.array(E, float), np.array(Q, float))
