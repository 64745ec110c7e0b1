"""Compiled fast path of :func:`pamleg.planning.solve_pressures` for square systems.

Per sample, in one loop: the affine terms of every muscle (its law's compiled
twin :func:`pamleg.core.law_kernels.force_terms` at 1 Pa, for the laws affine
in pressure, and the path of :func:`pamleg.core.path_kernels.muscle_path`),
its geometric state (:func:`pamleg.core.law_kernels.muscle_state`), the weighted system ``A p = b``
of :mod:`pamleg.planning.pressures` (foot-stiffness rows, and foot-force rows
with torque), its solution by Gaussian elimination with partial pivoting,
and, where that solution lies in ``[0, p_max]``, the realised K_q, torque,
residual rows and geometric muscle states.  Samples whose solution leaves
the box, or whose system is singular, are flagged and go to the bounded
solve (:func:`pamleg.planning.bvls.bounded_lstsq`) in NumPy.  The NumPy path
is the twin: ``tests/planning/test_pressures.py`` compares them.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..core import jit as base
from ..core import law_kernels as lk
from ..core import path_kernels as pk
from ..stiffness import _muscleset_kernel as sk

__all__ = ["compile_kernels", "solve_square", "square_plan"]

MIN_BATCH = 4096
_MAX_M = 8

#: Per sample: ``Jinv (n, 4)``, the requested joint stiffness ``Kt (n, 3)`` as
#: (K11, K12, K22), torque ``tau_t (n, 2)`` and spring torque ``tau0 (n, 2)``.
_Targets = namedtuple("_Targets", "Jinv Kt tau_t tau0")
#: The torque row weight (1/m), whether torque is planned, the spring stiffnesses (N m/rad).
_Constants = namedtuple("_Constants", "weight with_torque k_knee k_hip")
#: The kernel's outputs (see :func:`square_plan`).
_Outputs = namedtuple("_Outputs", "p ok K tau r state")
#: Per block: sin/cos, path terms, law terms, and every muscle's length, C and T.
_Scratch = namedtuple("_Scratch", "trig pt f df L C T")
_BLOCK = 256


def _block_terms(knee, hip, paths, laws, sc, state):  # pragma: no cover - compiled
    """Every muscle's length, C and T per Pa and geometric state over a block of samples.

    The affine terms of :mod:`pamleg.stiffness._muscleset_kernel` (muscles outer,
    samples inner, vectorised) into the scratch `sc`; `state` ``(B, M)``.
    """
    pk.block_trig(knee, hip, sc.trig)
    for m in range(paths.b0.shape[0]):
        sk.affine_block(paths, laws, m, 0, knee.shape[0], sc.trig, sc.pt, sc.f, sc.df,
                        sc.L[m], sc.C[m], sc.T[m])
        for i in range(knee.shape[0]):
            state[i, m] = lk.muscle_state(laws, m, sc.L[m, i], 0.0)  # the geometric state


def _system(G, C, T, K, d, cst, A, bb):  # pragma: no cover - compiled
    """The rows of :mod:`pamleg.planning.pressures` at one sample into A, bb.

    Foot-stiffness rows: ``(E11, sqrt2 E12, E22)`` of ``J^-T S J^-1`` for each
    muscle's ``S = C_m`` and for the target ``K - diag(k)``; with torque, the
    weighted foot force ``J^-T tau`` of ``T_m`` and of ``d = tau_t - tau0``.
    """
    g00, g01, g10, g11 = G
    for m in range(C.shape[0]):
        A[0, m], A[1, m], A[2, m] = pk.foot_rows(g00, g01, g10, g11, C[m, 0], C[m, 1], C[m, 2])
    bb[0], bb[1], bb[2] = pk.foot_rows(g00, g01, g10, g11, K[0] - cst.k_knee, K[1],
                                       K[2] - cst.k_hip)
    if cst.with_torque:
        w = cst.weight
        for m in range(C.shape[0]):
            A[3, m] = w * (g00 * T[m, 0] + g10 * T[m, 1])
            A[4, m] = w * (g01 * T[m, 0] + g11 * T[m, 1])
        bb[3] = w * (g00 * d[0] + g10 * d[1])
        bb[4] = w * (g01 * d[0] + g11 * d[1])


def solve_square(A, bb, n, W, x):  # pragma: no cover - compiled
    """x = A^-1 bb (n x n) by Gaussian elimination with partial pivoting; False if singular.

    Singular: all of A zero, or a pivot at most 1e-13 of A's largest entry.
    The Gauss-Newton kernel's square steps use it too.

    Parameters
    ----------
    A : ndarray, ``(>= n, >= n)``
    bb : ndarray, ``(>= n,)``
    n : int
    W : ndarray, ``(>= n, >= n + 1)``
        Scratch (the augmented matrix).
    x : ndarray, ``(>= n,)``
        Receives the solution.

    Returns
    -------
    bool
    """
    scale = 0.0
    for r in range(n):
        for m in range(n):
            W[r, m] = A[r, m]
            scale = max(scale, abs(A[r, m]))
        W[r, n] = bb[r]
    if scale == 0.0:
        return False
    for k in range(n):
        piv, best = k, abs(W[k, k])
        for r in range(k + 1, n):
            if abs(W[r, k]) > best:
                piv, best = r, abs(W[r, k])
        if best <= 1e-13 * scale:
            return False
        if piv != k:
            for c in range(n + 1):
                W[k, c], W[piv, c] = W[piv, c], W[k, c]
        for r in range(k + 1, n):
            fct = W[r, k] / W[k, k]
            for c in range(k, n + 1):
                W[r, c] -= fct * W[k, c]
    for k in range(n - 1, -1, -1):
        acc = W[k, n]
        for c in range(k + 1, n):
            acc -= W[k, c] * x[c]
        x[k] = acc / W[k, k]
    return True


def _realise(x, C, T, A, bb, K0, tau0, K, tau, r):  # pragma: no cover - compiled
    """The realised K_q (from K0), torque (from tau0) and residual rows of pressures x."""
    K00, K01, K11 = K0
    t0, t1 = tau0
    for m in range(C.shape[0]):
        K00 += x[m] * C[m, 0]
        K01 += x[m] * C[m, 1]
        K11 += x[m] * C[m, 2]
        t0 += x[m] * T[m, 0]
        t1 += x[m] * T[m, 1]
    K[0], K[1], K[2] = K00, K01, K11
    tau[0], tau[1] = t0, t1
    for k in range(bb.shape[0]):
        acc = -bb[k]
        for m in range(C.shape[0]):
            acc += A[k, m] * x[m]
        r[k] = acc


def _plan_kernel(knee, hip, tg, cst, paths, laws, out):  # pragma: no cover - compiled
    """One square solve per sample (module docstring); results into `out`."""
    Jinv, Kt, tau_t, tau0 = tg  # unpacked once: no reference counting in the sample loop
    p_out, ok_out, K_out, tau_out, r_out, state = out
    p_max = laws.prm[:, lk.P_MAX].copy()
    nm = paths.b0.shape[0]
    sc = _Scratch(np.empty((4, _BLOCK)), np.empty((6, _BLOCK)), np.empty(_BLOCK),
                  np.empty(_BLOCK), np.empty((nm, _BLOCK)), np.empty((nm, 3, _BLOCK)),
                  np.empty((nm, 2, _BLOCK)))
    Cb, Tb = sc.C, sc.T
    C, T = np.empty((nm, 3)), np.empty((nm, 2))
    mr = 5 if cst.with_torque else 3
    A, bb = np.empty((mr, nm)), np.empty(mr)
    W, x = np.empty((mr, nm + 1)), np.empty(nm)
    for start in range(0, knee.shape[0], _BLOCK):
        stop = min(start + _BLOCK, knee.shape[0])
        _block_terms(knee[start:stop], hip[start:stop], paths, laws, sc, state[start:stop])
        for i in range(start, stop):
            j = i - start
            for m in range(nm):
                C[m, 0], C[m, 1], C[m, 2] = Cb[m, 0, j], Cb[m, 1, j], Cb[m, 2, j]
                T[m, 0], T[m, 1] = Tb[m, 0, j], Tb[m, 1, j]
            _system((Jinv[i, 0], Jinv[i, 1], Jinv[i, 2], Jinv[i, 3]), C, T,
                    (Kt[i, 0], Kt[i, 1], Kt[i, 2]),
                    (tau_t[i, 0] - tau0[i, 0], tau_t[i, 1] - tau0[i, 1]), cst, A, bb)
            inside = True
            for m in range(nm):  # a muscle not 'ok' here is held at 0 Pa: the bounded path
                inside = inside and state[i, m] == 0
            inside = inside and solve_square(A, bb, nm, W, x)
            for m in range(nm):  # the unbounded solution, inside the box or not; NaN if none
                p_out[i, m] = x[m] if inside else np.nan
            for m in range(nm):
                inside = inside and 0.0 <= x[m] <= p_max[m]
            ok_out[i] = inside
            if inside:
                _realise(x, C, T, A, bb, (cst.k_knee, 0.0, cst.k_hip), (tau0[i, 0], tau0[i, 1]),
                         K_out[i], tau_out[i], r_out[i])


_state: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    if not sk.compile_kernels():  # the core kernels too
        return False
    # the per-sample steps inlined: no call overhead
    base.jit_all(njit, globals(), plain=("_block_terms", "_plan_kernel"),
                 inline=("_system", "solve_square", "_realise"))
    return True


def _compile() -> bool:
    return base.compile_once(_state, _build)


def compile_kernels() -> bool:
    """Compile this module's kernels (and the core's), once; whether numba is usable.

    Returns
    -------
    bool
    """
    return _compile()


def square_plan(leg, knee, hip, Jinv, K_t, tau_t, weight, k_springs, tau0):  # noqa: ANN001, ANN201
    """Compiled square solve, or None when it does not apply.

    Parameters
    ----------
    leg : Leg
        Muscles of laws affine in pressure (Chou's, Tondu's); ``M`` muscles,
        ``M == 3`` (stiffness) or ``M == 5`` (with torque).
    knee, hip : ndarray, rad, ``(n,)``
    Jinv : ndarray, rad/m, ``(n, 2, 2)``
    K_t : ndarray, N m/rad, ``(n, 2, 2)``
    tau_t : ndarray, N m, ``(n, 2)``, or None
    weight : float, 1/m
    k_springs : ndarray, N m/rad, ``(2,)``
    tau0 : ndarray, N m, ``(n, 2)``
        Spring torque.

    Returns
    -------
    tuple or None
        ``p (n, M)`` the unbounded solution of the square system (NaN where
        it is singular or a muscle is not ``ok``: that muscle is held at 0 Pa),
        ``ok (n,)`` (solved inside the box), ``K (n, 3)`` as (K11, K12, K22),
        ``tau (n, 2)``, ``r (n, m)`` residual rows, ``state (n, M)``; `K`, `tau`
        and `r` are zero at samples not ``ok`` (the bounded path solves those).
    """
    n, M = knee.shape[0], len(leg.muscles)
    m_rows = 3 if tau_t is None else 5
    if n < MIN_BATCH or M != m_rows or M > _MAX_M:
        return None
    args = sk.kernel_args(leg)
    if (args is None or not np.all(np.isin(args[1].code, (lk.CHOU, lk.TONDU)))
            or not _compile()):
        return None
    c = np.ascontiguousarray
    targets = _Targets(c(Jinv.reshape(n, 4)),
                       c(np.stack([K_t[:, 0, 0], K_t[:, 0, 1], K_t[:, 1, 1]], -1)),
                       np.zeros((n, 2)) if tau_t is None else c(tau_t), c(tau0))
    constants = _Constants(float(weight), tau_t is not None, float(k_springs[0]),
                           float(k_springs[1]))
    # K, tau and r stay zero where the kernel leaves a sample to the bounded path
    out = _Outputs(np.empty((n, M)), np.empty(n, np.bool_), np.zeros((n, 3)), np.zeros((n, 2)),
                   np.zeros((n, m_rows)), np.empty((n, M), np.int8))
    _plan_kernel(c(knee), c(hip), targets, constants, *args, out)
    return tuple(out)
