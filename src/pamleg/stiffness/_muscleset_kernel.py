"""Compiled kernels of the muscle-set physics (numba), with the NumPy path as their twin.

The kernels fuse, per posture and muscle, a muscle's path (length, moment
arms ``g``, Hessian ``H``: :func:`pamleg.core.path_kernels.muscle_path`) and
its force law (:func:`pamleg.core.law_kernels.force_terms`, the compiled twin
of every registered law), and sum ``K_q = sum F' g g^T + F H + diag(k)``
(ERRATA 23) without temporaries.  They are used for large batches of legs
whose laws the kernels cover (:func:`pamleg.forcelaw.kernel_set.law_set`);
every entry point returns ``None`` when it does not apply and the caller
takes the NumPy path.  ``tests/stiffness/test_muscleset_kernel.py`` checks
kernel against NumPy.  The ``sin``/``cos`` of a block of postures come from
:func:`pamleg.core.path_kernels.block_trig`.
"""

from __future__ import annotations

import numpy as np

from ..core import jit as base
from ..core import law_kernels as lk
from ..core import path_kernels as pk

__all__ = ["affine_block", "affine_coefficients", "compile_kernels", "joint_stiffness",
           "kernel_args"]

#: Smallest number of postures for which the kernels are used.
MIN_BATCH = 4096
_BLOCK = 1024

#: Laws whose tension is ``p f(l)`` on ``0 <= p <= p_max`` (``F0 = 0``).
_AFFINE_CODES = (lk.CHOU, lk.TONDU)

def _add(k0, k1, k2, i, F, dF, gk, gh, hkk, hkh, hhh):  # pragma: no cover - compiled
    """``k[:, i] += F' g g^T + F H`` (the three unique entries)."""
    k0[i] += dF * gk * gk + F * hkk
    k1[i] += dF * gk * gh + F * hkh
    k2[i] += dF * gh * gh + F * hhh


def _muscle_block(paths, laws, m, nb, trig, pb, k):  # pragma: no cover - compiled
    """Add muscle m's ``F' g g^T + F H`` at pressures pb to k (3, B) over a block.

    The muscle's attachments (and, for Chou's law, its constants) are read
    once, and the law is chosen once, out of the posture loop: a branch in
    the loop would keep LLVM from vectorising it.
    """
    B0, U0, V0, B1, U1, V1, L2 = (paths.b0[m], paths.u0[m], paths.v0[m], paths.b1[m],
                                  paths.u1[m], paths.v1[m], paths.l2)
    x = laws.prm[m]
    L0, A, BE1, BE2 = x[lk.L0], x[lk.AREA], x[lk.BETA1], x[lk.BETA2]
    sh, ch, ss, cs = trig[0], trig[1], trig[2], trig[3]
    k0, k1, k2 = k[0], k[1], k[2]
    if laws.code[m] == lk.CHOU:
        for i in range(nb):
            l, gk, gh, hkk, hkh, hhh = pk.path_terms(B0, U0, V0, B1, U1, V1, L2, sh[i], ch[i],
                                                     ss[i], cs[i])
            F, dF, _, _ = lk.chou_terms(l, pb[i], L0, A, BE1, BE2)
            _add(k0, k1, k2, i, F, dF, gk, gh, hkk, hkh, hhh)
    else:
        for i in range(nb):
            l, gk, gh, hkk, hkh, hhh = pk.path_terms(B0, U0, V0, B1, U1, V1, L2, sh[i], ch[i],
                                                     ss[i], cs[i])
            F, dF, _, _ = lk.force_terms(laws, m, l, pb[i])
            _add(k0, k1, k2, i, F, dF, gk, gh, hkk, hkh, hhh)


def _stiffness_kernel(knee, hip, p, paths, laws, k_knee, k_hip, out):  # pragma: no cover
    """K_q (n, 4) of a muscle set: muscles outer, postures inner (vectorised).

    `p` is ``(n, M)``, or ``(1, M)``: one pressure row for every posture (not
    broadcast into ``(n, M)`` by the caller, which would copy it).
    """
    one = p.shape[0] == 1
    trig = np.empty((4, _BLOCK))
    k, pb = np.empty((3, _BLOCK)), np.empty(_BLOCK)
    for start in range(0, knee.shape[0], _BLOCK):
        stop = min(start + _BLOCK, knee.shape[0])
        nb = stop - start
        pk.block_trig(knee[start:stop], hip[start:stop], trig)
        for i in range(nb):
            k[0, i], k[1, i], k[2, i] = k_knee, 0.0, k_hip
        for m in range(paths.b0.shape[0]):
            if one:
                pb[:nb] = p[0, m]
            else:
                for i in range(nb):
                    pb[i] = p[start + i, m]
            _muscle_block(paths, laws, m, nb, trig, pb, k)
        for i in range(nb):
            j = 4 * (start + i)
            out[j], out[j + 1], out[j + 2], out[j + 3] = k[0, i], k[1, i], k[1, i], k[2, i]


def _affine_kernel(knee, hip, paths, laws, out_l, out_C, out_T):  # pragma: no cover
    """Lengths (M, n), C (M, 3, n) and T (M, 2, n) per Pa of a pressure-affine muscle set.

    ``F = p f(l)`` (``F0 = 0``): the terms per Pa are the law's at 1 Pa.
    """
    trig, pt = np.empty((4, _BLOCK)), np.empty((6, _BLOCK))
    f, df = np.empty(_BLOCK), np.empty(_BLOCK)
    for start in range(0, knee.shape[0], _BLOCK):
        stop = min(start + _BLOCK, knee.shape[0])
        pk.block_trig(knee[start:stop], hip[start:stop], trig)
        for m in range(paths.b0.shape[0]):
            affine_block(paths, laws, m, start, stop, trig, pt, f, df, out_l[m], out_C[m],
                          out_T[m])


def affine_block(paths, laws, m, start, stop, trig, pt, f, df, ol, oC, oT):  # pragma: no cover
    """Muscle m's length, C and T per Pa over one block (the law chosen out of the loop).

    Parameters
    ----------
    paths : PathSet
    laws : LawSet
        Laws affine in pressure (``F = p f(l)``).
    m : int
        The muscle.
    start, stop : int
        The block's postures ``start:stop`` of the outputs.
    trig : ndarray, ``(4, >= stop - start)``
        The block's sines and cosines (:func:`pamleg.core.path_kernels.block_trig`).
    pt : ndarray, ``(6, >= stop - start)``
        Scratch for the path terms.
    f, df : ndarray, ``(>= stop - start,)``
        Scratch for the law's terms.
    ol : ndarray, m, ``(n,)``
        Receives the lengths.
    oC : ndarray, N m/(rad Pa), ``(3, n)``
        Receives ``C`` as (K11, K12, K22) per Pa.
    oT : ndarray, N m/Pa, ``(2, n)``
        Receives ``T`` per Pa.
    """
    B0, U0, V0, B1, U1, V1, L2 = (paths.b0[m], paths.u0[m], paths.v0[m], paths.b1[m],
                                  paths.u1[m], paths.v1[m], paths.l2)
    x = laws.prm[m]
    L0, A, BE1, BE2 = x[lk.L0], x[lk.AREA], x[lk.BETA1], x[lk.BETA2]
    sh, ch, ss, cs = trig[0], trig[1], trig[2], trig[3]
    nb = stop - start
    for i in range(nb):
        (pt[0, i], pt[1, i], pt[2, i], pt[3, i], pt[4, i],
         pt[5, i]) = pk.path_terms(B0, U0, V0, B1, U1, V1, L2, sh[i], ch[i], ss[i], cs[i])
    if laws.code[m] == lk.CHOU:
        for i in range(nb):
            f[i], df[i] = lk.chou_unit(pt[0, i], L0, A, BE1, BE2)
    else:
        for i in range(nb):
            f[i], df[i], _, _ = lk.force_terms(laws, m, pt[0, i], 1.0)
    for i in range(nb):
        gk, gh, hkk, hkh, hhh = pt[1, i], pt[2, i], pt[3, i], pt[4, i], pt[5, i]
        j = start + i
        ol[j] = pt[0, i]
        oC[0, j] = df[i] * gk * gk + f[i] * hkk
        oC[1, j] = df[i] * gk * gh + f[i] * hkh
        oC[2, j] = df[i] * gh * gh + f[i] * hhh
        oT[0, j] = -f[i] * gk
        oT[1, j] = -f[i] * gh


_state: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    if not (pk.compile_kernels() and lk.compile_kernels()):  # callees first
        return False
    base.jit_all(njit, globals(), inline=("_add",),
                 plain=("_muscle_block", "affine_block", "_stiffness_kernel", "_affine_kernel"))
    return True


def compile_kernels() -> bool:
    """Compile the core kernels and this module's, once; whether numba is usable.

    Returns
    -------
    bool
        True when the compiled kernels are in place.
    """
    return base.compile_once(_state, _build)


def kernel_args(leg):  # noqa: ANN001, ANN201
    """The muscle set of `leg` as the kernels take it, or None where they do not apply.

    Parameters
    ----------
    leg : Leg

    Returns
    -------
    tuple or None
        ``(PathSet, LawSet)`` (:mod:`pamleg.core.path_kernels`,
        :mod:`pamleg.core.law_kernels`); None for a leg without muscles or
        with laws the kernels do not cover.
    """
    from ..forcelaw.kernel_set import law_set
    from ..geometry.paths import path_arrays

    laws = law_set(leg.muscles)
    if laws is None:
        return None
    g = path_arrays(leg.muscles, leg.segments.l2)
    return pk.path_set(g.body, g.local, g.l2), laws


def _args(leg, n: int, affine: bool = False):  # noqa: ANN001, ANN202
    if n < MIN_BATCH or not leg.muscles:
        return None
    args = kernel_args(leg)
    if args is None or (affine and not np.all(np.isin(args[1].code, _AFFINE_CODES))):
        return None
    return args if compile_kernels() else None


def joint_stiffness(leg, knee, hip, pressures, k_springs):  # noqa: ANN001, ANN201
    """Compiled ``K_q`` of a muscle set, or None (then use the NumPy path).

    Parameters
    ----------
    leg : Leg
    knee, hip : ndarray, rad, ``S``
        Already broadcast to the posture shape.
    pressures : ndarray, Pa, ``S + (M,)``
        Finite.
    k_springs : ndarray, N m/rad, ``(2,)``

    Returns
    -------
    ndarray, N m/rad, ``S + (2, 2)``, or None
    """
    n = knee.size
    if all(st == 0 for st in pressures.strides[:-1]):  # one row broadcast over the postures:
        flat = np.ascontiguousarray(pressures[(0,) * (pressures.ndim - 1)])[None, :]
    else:  # (the kernel reads it once, not copied into (n, M))
        flat = np.ascontiguousarray(pressures.reshape(n, -1))
    # finite where the sum is (no (n, M) temporary; an overflow only sends it to NumPy)
    args = _args(leg, n) if np.isfinite(np.sum(flat)) else None
    if args is None:
        return None
    out = np.empty(knee.shape + (2, 2))
    _stiffness_kernel(np.ravel(knee), np.ravel(hip), flat, *args,
                      float(k_springs[0]), float(k_springs[1]), out.reshape(-1))
    return out


def affine_coefficients(leg, knee, hip):  # noqa: ANN001, ANN201
    """Compiled lengths, ``C`` (3 entries) and ``T`` of a pressure-affine muscle set, or None.

    The muscles' laws are Chou's or Tondu's, whose tension is ``p f(l)``
    (``F0 = 0``).

    Parameters
    ----------
    leg : Leg
    knee, hip : ndarray, rad, ``S``

    Returns
    -------
    tuple or None
        ``length S + (M,)``, ``C S + (M, 3)`` as (K11, K12, K22) per Pa,
        ``T S + (M, 2)`` per Pa.
    """
    n = knee.size
    args = _args(leg, n, affine=True)
    if args is None:
        return None
    M = len(leg.muscles)
    l, C, T = np.empty((M, n)), np.empty((M, 3, n)), np.empty((M, 2, n))
    _affine_kernel(np.ravel(knee), np.ravel(hip), *args, l, C, T)
    shape = knee.shape
    return (np.moveaxis(l, 0, -1).reshape(shape + (M,)),
            np.moveaxis(C, (0, 1), (-2, -1)).reshape(shape + (M, 3)),
            np.moveaxis(T, (0, 1), (-2, -1)).reshape(shape + (M, 2)))
