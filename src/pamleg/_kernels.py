"""Optional compiled kernels for the hot broadcast paths.

Each kernel computes exactly what the NumPy path computes (same formula, same
equation numbers, cited there) in one fused loop without temporaries.  Used
only when numba is installed and the batch is large; each entry point returns
``None`` when it does not apply, and the caller falls back to NumPy.
``PAMLEG_NO_NUMBA=1`` disables the kernels (the tests compare both paths).
"""

from __future__ import annotations

import math
import os

import numpy as np

try:  # pragma: no cover - exercised when numba is installed
    if os.environ.get("PAMLEG_NO_NUMBA"):
        raise ImportError
    from numba import njit
except ImportError:  # pragma: no cover
    njit = None

#: Smallest number of postures for which the compiled kernel is used.
MIN_BATCH = 4096


def available() -> bool:
    """True when the compiled kernels can be used."""
    return njit is not None


if njit is not None:

    @njit(cache=True, fastmath=False, nogil=True)
    def _ellipse_to_joint_kernel(l1, l2, K11, K12, K22, knee, hip, out):  # pragma: no cover
        # Eq. (11) with sin(pi/2 + q) = cos q and cos(pi/2 + q) = -sin q, then
        # K_q = J^T K_F J (Eq. 21 in full, ERRATA 6) for one K_F.
        for i in range(knee.shape[0]):
            h = hip[i]
            q = knee[i] + h
            s = math.sin(q)
            c = math.cos(q)
            J11 = -l1 * c
            J12 = J11 - l2 * math.cos(h)
            J21 = l1 * s
            J22 = J21 + l2 * math.sin(h)
            out[i, 0, 0] = J11 * J11 * K11 + 2.0 * J11 * J21 * K12 + J21 * J21 * K22
            k01 = J11 * J12 * K11 + (J11 * J22 + J21 * J12) * K12 + J21 * J22 * K22
            out[i, 0, 1] = k01
            out[i, 1, 0] = k01
            out[i, 1, 1] = J12 * J12 * K11 + 2.0 * J12 * J22 * K12 + J22 * J22 * K22


def ellipse_to_joint(seg, a, b, theta_e, knee, hip):
    """Compiled ``J^T K_F J`` for one ellipse and many postures, else ``None``.

    Parameters
    ----------
    seg : Segments
    a, b, theta_e : scalar
    knee, hip : array_like, rad, same shape

    Returns
    -------
    ndarray, shape ``knee.shape + (2, 2)``, or None
    """
    if njit is None or any(np.ndim(v) for v in (a, b, theta_e)):
        return None
    knee = np.asarray(knee, dtype=float)
    hip = np.asarray(hip, dtype=float)
    if knee.shape != hip.shape or knee.size < MIN_BATCH:
        return None
    from .ellipse import foot_stiffness  # Eq. (20), one place

    K = foot_stiffness(a, b, theta_e)
    out = np.empty(knee.shape + (2, 2))
    _ellipse_to_joint_kernel(seg.l1, seg.l2, float(K[0, 0]), float(K[0, 1]), float(K[1, 1]),
                             np.ascontiguousarray(knee).reshape(-1),
                             np.ascontiguousarray(hip).reshape(-1), out.reshape(-1, 2, 2))
    return out
