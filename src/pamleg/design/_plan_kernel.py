"""Compiled take-off plans of a whole candidate batch (numba), a candidate at a time.

For every candidate ``c`` and take-off sample ``i`` the kernel builds what
:func:`pamleg.planning.plan_takeoff_pressures` builds for that leg, with the
same formulas in the same order:

* the Jacobian of Eq. (11) and its closed-form inverse, the requested
  ``K_q = J^T K_F J`` (ERRATA 6) plus, loaded, the load term
  ``(dJ^T/dq) f`` (ERRATA 7); the needed torque is the batch's (the inverse
  dynamics of each candidate's masses, ``LegBatch.torque_needed``);
* every muscle's path and Chou force per Pa in the planner's own arithmetic
  (:func:`_terms_planner`: ``math.sin`` as ``np.sin``, the frames and sums of
  :mod:`pamleg.geometry.paths`, the rounding of
  :func:`pamleg.core.chou_eq2.chou_force`; why, below), hence its affine terms
  ``C_m``, ``T_m``, and its geometric state (ERRATA 4,
  :func:`pamleg.core.chou_eq2.muscle_state`), the parameters read from the
  candidate's :class:`~pamleg.core.law_kernels.LawSet`;
* the weighted system of :mod:`pamleg.planning.pressures` (foot-stiffness
  rows, foot-force rows with torque), a muscle that is not ``ok`` held at 0 Pa;
* its bounded least squares by :func:`pamleg.core.bvls_kernel.solve_lanes`, the
  compiled twin of :func:`pamleg.planning.bvls.bounded_lstsq` (the unconstrained
  solve of every sample in lanes, the active-set iterations a few need one
  sample at a time; those of the torque plan, whose square or tall systems have
  one minimiser, start from the sample before's final active set, which the
  smooth take-off changes little: 1.0 iterations per sample against 3.4 with
  the antagonistic leg's 5 muscles; the stiffness plan's, whose 3 rows leave
  several minimisers to 5 muscles, start cold as ``bvls.py`` so that its peak
  pressure is the planner's);
* the realised foot stiffness, the error and ``exact`` of
  :func:`pamleg.planning.solve_pressures`.

Only the per-candidate figures leave the kernel (counts, sums, extremes);
:mod:`pamleg.design.static` turns them into :class:`StaticMetrics`.  The
arguments are three named tuples, :class:`Legs` (the batch's arrays),
:class:`Request` (the requested stiffness and force) and :class:`Figures` (the
outputs).  The functions are plain Python until :func:`available` replaces them
by numba dispatchers (:func:`available`: lazy, ``cache=True``, under a lock); the NumPy twin is
:func:`pamleg.design.static._numpy_metrics`, and ``tests/design/test_static.py``
compares the two, and both with the per-leg planner, to tolerances.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..core import bvls_kernel as bk
from ..core import jit as base
from ..core import law_kernels as lk
from ..core.chou_eq2 import STRETCH_TOLERANCE

_MAX_M = bk.MAX_M
_SQRT2 = math.sqrt(2.0)

#: The batch, per candidate ``c``: segments ``l1``, ``l2`` ``(C,)``; per muscle
#: ``m``: the bodies of its two ends ``body`` ``(2, M)``, their local points
#: ``u0``, ``v0``, ``u1``, ``v1`` m ``(C, M)``; the springs ``spring_k`` N m/rad
#: and ``spring_tau`` N m ``(C, 2)``; the laws of
#: :class:`pamleg.core.law_kernels.LawSet`: ``code`` ``(M,)`` (all Chou), each
#: candidate's parameter rows ``prm`` ``(C, M, NPARAM)`` and the (dummy) map
#: table ``P``, ``E``, ``Q``.
Legs = namedtuple("Legs", ["l1", "l2", "body", "u0", "v0", "u1", "v1", "spring_k",
                           "spring_tau", "code", "prm", "P", "E", "Q"])
#: The request: foot stiffness ``KF`` N/m ``(n, 4)`` (C order), ground reaction
#: ``force`` N ``(1, n, 2)`` (shared) or ``(C, n, 2)`` (each candidate's), ``loaded``,
#: ``torque`` (bool) and the torque rows' ``weight`` 1/m.
Request = namedtuple("Request", ["KF", "force", "loaded", "torque", "weight", "tau"])
#: The outputs per candidate (see :func:`static_plan`).
Figures = namedtuple("Figures", ["n_exact", "n_exact_torque", "error_sum", "peak", "all_ok",
                                 "reach", "regular", "iterations", "pressures"])


# The planner's muscle paths and affine terms, in its own arithmetic.  The shipped
# antagonistic leg has pairs of muscles whose columns of A are parallel (two
# one-joint muscles about the same joint): the bounded least squares then has a
# segment of minimisers, and which end bvls.py returns is decided by the last bits
# of A (the multipliers of the pair are equal but for rounding).  So the kernel
# builds every entry of the system as the per-leg planner does, operation for
# operation: the sines of libm (``math.sin``, as ``np.sin``), the Jacobian of
# kinematics.jacobian, the frames and points of geometry.paths, the einsum sums of
# paths_from_geometry (two terms each), Chou's law as chou_eq2.chou_force, and the
# products of stiffness.muscleset._assemble, without fused multiply-adds.


def _end_planner(b, u, v, l2, sh, ch, ss, cs):  # pragma: no cover - compiled
    """One attachment as ``geometry.paths._points``: P (2), dP (2 x 2), ddP (kk, kh, hh) x 2."""
    if b == 0:  # trunk: fixed
        ax, ay, cx, cy = 0.0, -1.0, 1.0, 0.0
        ox = oy = doxh = doyh = ddox = ddoy = 0.0
        dk, dh = 0.0, 0.0
    elif b == 1:  # thigh: turned by the hip
        ax, ay, cx, cy = -sh, -ch, ch, -sh
        ox = oy = doxh = doyh = ddox = ddoy = 0.0
        dk, dh = 0.0, 1.0
    else:  # shank: turned by knee + hip about the knee l2 a_thigh
        ax, ay, cx, cy = -ss, -cs, cs, -ss
        ox, oy = l2 * -sh, l2 * -ch
        doxh, doyh = -l2 * ch, -l2 * -sh
        ddox, ddoy = -l2 * -sh, -l2 * -ch
        dk, dh = 1.0, 1.0
    wx, wy = u * ax + v * cx, u * ay + v * cy
    w1x, w1y = -u * cx + v * ax, -u * cy + v * ay
    kk, kh, hh = dk * dk, dk * dh, dh * dh
    return (ox + wx, oy + wy,
            0.0 + w1x * dk, doxh + w1x * dh, 0.0 + w1y * dk, doyh + w1y * dh,
            -wx * kk, -wx * kh, -wx * hh + ddox, -wy * kk, -wy * kh, -wy * hh + ddoy)


def _terms_planner(knee, hip, L1, L2, b0, u0, v0, b1, u1, v1, laws, trig, out_l, out_C,
                   out_T):  # pragma: no cover - compiled
    """Trig (6, n), lengths (M, n), C (M, 3, n), T (M, 2, n) as the planner's NumPy path.

    `trig` rows: sin, cos of the hip; of knee + hip; of ``pi/2 + knee + hip``
    (kinematics.jacobian's ``q``).
    """
    half_pi = math.pi / 2
    prm = laws.prm
    for i in range(knee.shape[0]):
        h = hip[i]
        kq = knee[i] + h
        qj = (half_pi + knee[i]) + h
        sh, ch, ss, cs = math.sin(h), math.cos(h), math.sin(kq), math.cos(kq)
        trig[0, i], trig[1, i], trig[2, i], trig[3, i] = sh, ch, ss, cs
        trig[4, i], trig[5, i] = math.sin(qj), math.cos(qj)
        for m in range(b0.shape[0]):
            p = _end_planner(b0[m], u0[m], v0[m], L2, sh, ch, ss, cs)
            q = _end_planner(b1[m], u1[m], v1[m], L2, sh, ch, ss, cs)
            dx, dy = q[0] - p[0], q[1] - p[1]
            axk, axh, ayk, ayh = q[2] - p[2], q[3] - p[3], q[4] - p[4], q[5] - p[5]
            l = math.sqrt(dx * dx + dy * dy)
            gk = (dx * axk + dy * ayk) / l
            gh = (dx * axh + dy * ayh) / l
            hkk = (((axk * axk + ayk * ayk) + (dx * (q[6] - p[6]) + dy * (q[9] - p[9])))
                   - gk * gk) / l
            hkh = (((axk * axh + ayk * ayh) + (dx * (q[7] - p[7]) + dy * (q[10] - p[10])))
                   - gk * gh) / l
            hhh = (((axh * axh + ayh * ayh) + (dx * (q[8] - p[8]) + dy * (q[11] - p[11])))
                   - gh * gh) / l
            # Chou's law at 1 Pa (Eq. 2) rounded as chou_eq2.chou_force: the core kernel
            # law_kernels.force_terms contracts it to fused multiply-adds, which moves the
            # ties (a test pins them)
            x = prm[m]
            r = l / x[lk.L0]
            bracket = x[lk.BETA1] * (r * r) - x[lk.BETA2]
            if bracket > 0.0:
                f = (1.0 * x[lk.AREA]) * bracket
                df = (((2.0 * 1.0) * x[lk.AREA]) * x[lk.BETA1]) * l / (x[lk.L0] * x[lk.L0])
            else:
                f, df = 0.0, 0.0
            out_l[m, i] = l
            out_C[m, 0, i] = df * (gk * gk) + f * hkk
            out_C[m, 1, i] = df * (gk * gh) + f * hkh
            out_C[m, 2, i] = df * (gh * gh) + f * hhh
            out_T[m, 0, i] = -f * gk
            out_T[m, 1, i] = -f * gh


def _congruence(X, M):  # pragma: no cover - compiled
    """``X^T M X`` of 2x2 matrices row by row (``congruence2``'s order of operations)."""
    X00, X01, X10, X11 = X
    M00, M01, M10, M11 = M
    t00 = X00 * M00 + X10 * M10
    t01 = X00 * M01 + X10 * M11
    t10 = X01 * M00 + X11 * M10
    t11 = X01 * M01 + X11 * M11
    return (t00 * X00 + t01 * X10, t00 * X01 + t01 * X11,
            t10 * X00 + t11 * X10, t10 * X01 + t11 * X11)


def _foot_error(g, K, F):  # pragma: no cover - compiled
    """``|J^-T K J^-1 - K_F|_F`` (Eq. 16, then the Frobenius norm), `g` = ``J^-1``."""
    R = _congruence(g, K)
    e00, e01, e10, e11 = R[0] - F[0], R[1] - F[1], R[2] - F[2], R[3] - F[3]
    return math.sqrt(e00 * e00 + e01 * e01 + e10 * e10 + e11 * e11)


def _posture(i, fc, L1, L2, trig, req):  # pragma: no cover - compiled
    """Sample `i`'s Jacobian inverse, requested ``K_q``, load term and foot target.

    `fc` is the row of ``req.force`` (the candidate's, or 0 where it is shared).

    Returns ``g`` (``J^-1``, 4), ``K`` (``J^T K_F J`` + load term, 4), ``G``
    (the load term ``(dJ^T/dq) f``, 3) and ``F`` (the foot target, 4).
    """
    ss, cs, sq, cq = trig[2, i], trig[3, i], trig[4, i], trig[5, i]
    sh, ch = trig[0, i], trig[1, i]
    # Eq. (11), as kinematics.jacobian: q = pi/2 + knee + hip
    J00 = -L1 * sq
    J01 = -L1 * sq - L2 * ch
    J10 = -L1 * cq
    J11 = L2 * sh - L1 * cq
    inv_det = 1.0 / (J00 * J11 - J01 * J10)
    g00, g01, g10, g11 = J11 * inv_det, -J01 * inv_det, -J10 * inv_det, J00 * inv_det
    # K_q target = J^T K_F J (ERRATA 6, congruence2 order)
    KF, force = req.KF, req.force
    k00, k01, k10, k11 = KF[i, 0], KF[i, 1], KF[i, 2], KF[i, 3]
    K00, K01, K10, K11 = _congruence((J00, J01, J10, J11), (k00, k01, k10, k11))
    f0, f1 = force[fc, i, 0], force[fc, i, 1]
    G00 = G01 = G11 = 0.0
    F00, F01, F10, F11 = k00, k01, k10, k11
    if req.loaded:  # + (dJ^T/dq) f (ERRATA 7); the foot target is J^-T (K_q - G) J^-1
        G00 = f0 * (L1 * ss) + f1 * (L1 * cs)
        G01 = G00
        G11 = f0 * (L1 * ss + L2 * sh) + f1 * (L1 * cs + L2 * ch)
        K00, K01, K10, K11 = K00 + G00, K01 + G01, K10 + G01, K11 + G11
        F00, F01, F10, F11 = _congruence((g00, g01, g10, g11), (K00 - G00, K01 - G01,
                                                               K10 - G01, K11 - G11))
    return ((g00, g01, g10, g11), (J00, J01, J10, J11), (K00, K01, K10, K11),
            (G00, G01, G11), (F00, F01, F10, F11))


def _states(c, i, legs, laws, Lb, Cb, hiv, state, reach):  # pragma: no cover - compiled
    """Every muscle's geometric state at sample `i` (ERRATA 4) and the K_q reach.

    Sets the upper bounds ``hiv[:, i]`` (0 Pa for a muscle held), narrows
    `reach` (knee low, knee high, hip low, hip high) and returns whether every
    muscle is ``ok``.
    """
    kk, kh = legs.spring_k[c, 0], legs.spring_k[c, 1]
    prm = laws.prm
    lo_k, hi_k, lo_h, hi_h = kk, kk, kh, kh
    okc = True
    for m in range(state.shape[0]):
        # the geometric state of chou_eq2.muscle_state (ERRATA 4), written here: the
        # call of law_kernels.muscle_state per sample (its parameter-row view costs a
        # reference count) made the whole kernel 1.5 times slower
        l0 = prm[m, lk.L0]
        eps = (l0 - Lb[m, i]) / l0
        code = 0  # MuscleState: 0 ok, 1 slack, 2 over-contracted, 3 over-stretched
        if prm[m, lk.BETA1] * (1.0 - eps) ** 2 <= prm[m, lk.BETA2]:
            code = 1
        if eps > prm[m, lk.MAX_C]:
            code = 2
        if eps < -STRETCH_TOLERANCE:
            code = 3
        state[m] = code
        if code != 0:
            okc = False
            hiv[m, i] = 0.0  # held at 0 Pa: column zero, bounds [0, 0]
        else:
            p_max = prm[m, lk.P_MAX]
            hiv[m, i] = p_max
            a0, a2 = p_max * Cb[m, 0, i], p_max * Cb[m, 2, i]
            lo_k += min(0.0, a0)
            hi_k += max(0.0, a0)
            lo_h += min(0.0, a2)
            hi_h += max(0.0, a2)
    reach[0], reach[1] = max(reach[0], lo_k), min(reach[1], hi_k)
    reach[2], reach[3] = max(reach[2], lo_h), min(reach[3], hi_h)
    return okc


def _foot_rows(g, s00, s01, s11):  # pragma: no cover - compiled
    """(E11, sqrt2 E12, E22) of ``J^-T S J^-1`` (Eq. 16), `g` = ``J^-1``."""
    g00, g01, g10, g11 = g
    return (g00 * g00 * s00 + 2.0 * g00 * g10 * s01 + g10 * g10 * s11,
            _SQRT2 * (g00 * g01 * s00 + (g00 * g11 + g10 * g01) * s01 + g10 * g11 * s11),
            g01 * g01 * s00 + 2.0 * g01 * g11 * s01 + g11 * g11 * s11)


def _system(i, g, K, weight, Cb, Tb, state, Av, bv, rhs_torque):  # pragma: no cover
    """The weighted rows of sample `i` into ``Av[:, :, i]``, ``bv[:, i]``.

    `rhs_torque` is ``J^-T (tau_needed - tau_springs)`` unweighted (2).
    """
    g00, g01, g10, g11 = g
    for m in range(state.shape[0]):
        if state[m] != 0:
            for rr in range(5):
                Av[rr, m, i] = 0.0
            continue
        Av[0, m, i], Av[1, m, i], Av[2, m, i] = _foot_rows(g, Cb[m, 0, i], Cb[m, 1, i],
                                                           Cb[m, 2, i])
        T0, T1 = Tb[m, 0, i], Tb[m, 1, i]
        Av[3, m, i] = weight * (g00 * T0 + g10 * T1)
        Av[4, m, i] = weight * (g01 * T0 + g11 * T1)
    bv[0, i], bv[1, i], bv[2, i] = _foot_rows(g, K[0], K[1], K[2])
    bv[3, i] = weight * (g00 * rhs_torque[0] + g10 * rhs_torque[1])
    bv[4, i] = weight * (g01 * rhs_torque[0] + g11 * rhs_torque[1])


def _build(c, kc, hc, legs, laws, req, trig, Lb, Cb, Tb, state, Av, bv, hiv, Sv, reach
           ):  # pragma: no cover - compiled
    """Every sample's system of candidate `c`; returns whether every muscle is ``ok``."""
    kk, kh = legs.spring_k[c, 0], legs.spring_k[c, 1]
    L1, L2, tau_k, tau_h = legs.l1[c], legs.l2[c], legs.spring_tau[c, 0], legs.spring_tau[c, 1]
    weight, tau = req.weight, req.tau  # unpacked once: a field read costs a refcount
    fc = c if req.force.shape[0] > 1 else 0
    okc = True
    for i in range(kc.shape[0]):
        g, _, K, G, F = _posture(i, fc, L1, L2, trig, req)
        F00, F01, F10, F11 = F
        norm_t = math.sqrt(F00 * F00 + F01 * F01 + F10 * F10 + F11 * F11)
        if not _states(c, i, legs, laws, Lb, Cb, hiv, state, reach):
            okc = False
        # the needed torque (the candidate's inverse dynamics) and the springs' -k q + k rest
        tn0, tn1 = tau[c, i, 0], tau[c, i, 1]
        ts0 = -kk * kc[i] + tau_k
        ts1 = -kh * hc[i] + tau_h
        _system(i, g, (K[0] - kk, K[1], K[3] - kh), weight, Cb, Tb, state, Av, bv,
                (tn0 - ts0, tn1 - ts1))
        Sv[0, i], Sv[1, i], Sv[2, i], Sv[3, i] = g
        Sv[4, i], Sv[5, i], Sv[6, i] = G
        Sv[7, i], Sv[8, i], Sv[9, i], Sv[10, i] = F
        Sv[11, i], Sv[12, i], Sv[13, i], Sv[14, i], Sv[15, i] = norm_t, tn0, tn1, ts0, ts1
    return okc


def _sample_error(i, x, nm, kk, kh, Cb, Sv):  # pragma: no cover - compiled
    """The realised K_q = K0 + sum p C and its foot-stiffness error (Eq. 16) at sample `i`."""
    a00 = a01 = a11 = 0.0
    for m in range(nm):
        a00 += x[m, i] * Cb[m, 0, i]
        a01 += x[m, i] * Cb[m, 1, i]
        a11 += x[m, i] * Cb[m, 2, i]
    R00, R01, R11 = kk + a00, a01, kh + a11
    G00, G01, G11 = Sv[4, i], Sv[5, i], Sv[6, i]
    return _foot_error((Sv[0, i], Sv[1, i], Sv[2, i], Sv[3, i]),
                       (R00 - G00, R01 - G01, R01 - G01, R11 - G11),
                       (Sv[7, i], Sv[8, i], Sv[9, i], Sv[10, i]))


def _torque_met(i, x, nm, Tb, Sv):  # pragma: no cover - compiled
    """``planning.pressures.torque_met`` at sample `i`."""
    tn0, tn1, ts0, ts1 = Sv[12, i], Sv[13, i], Sv[14, i], Sv[15, i]
    c0 = c1 = 0.0
    for m in range(nm):
        c0 += x[m, i] * Tb[m, 0, i]
        c1 += x[m, i] * Tb[m, 1, i]
    e0, e1 = ts0 + c0 - tn0, ts1 + c1 - tn1
    scale = math.sqrt(tn0 * tn0 + tn1 * tn1) + math.sqrt((ts0 + c0) ** 2 + (ts1 + c1) ** 2)
    return math.sqrt(e0 * e0 + e1 * e1) <= 1e-9 * max(scale, 1.0)


def _score(c, xv, kk, kh, Cb, Tb, Sv, out, with_torque):  # pragma: no cover - compiled
    """Candidate `c`'s figures from a plan's pressures `xv` ``(M, n)`` (EXACT_RTOL 1e-9)."""
    nm, n = xv.shape
    pressures = out.pressures
    keep = pressures.shape[0] > c
    ne, es, pk = 0, 0.0, -math.inf
    for i in range(n):
        norm_t = Sv[11, i]
        err = _sample_error(i, xv, nm, kk, kh, Cb, Sv)
        exact = err <= 1e-9 * norm_t
        if with_torque:
            ne += exact and _torque_met(i, xv, nm, Tb, Sv)
            continue
        es += err / max(norm_t, 1e-300)
        for m in range(nm):
            pk = max(pk, xv[m, i])
            if keep:
                pressures[c, i, m] = xv[m, i]
        ne += exact
    if with_torque:
        out.n_exact_torque[c] = ne
    else:
        out.n_exact[c], out.error_sum[c], out.peak[c] = ne, es, pk


def _static_kernel(knee, hip, legs, req, out):  # pragma: no cover - compiled
    """Per candidate: exact counts, error sum, peak pressure, states, K_q reach.

    `knee`, `hip` ``(C, n)``; `legs` :class:`Legs`, `req` :class:`Request`,
    `out` :class:`Figures` (per candidate ``(C,)``, `reach` ``(C, 4)``: knee
    low, knee high, hip low, hip high).  A candidate with a singular posture
    (``|sin knee| <= 1e-6``) is left with ``regular = False`` and its outputs
    unset.  `out.pressures` ``(C, n, M)``, or ``(0, 0, 0)`` for none, receives
    the stiffness-only plan's pressures (a debugging and test output).
    """
    nc, n = knee.shape
    nm = legs.body.shape[1]
    b0, b1 = legs.body[0].copy(), legs.body[1].copy()
    trig = np.empty((6, n))
    Lb, Cb, Tb = np.empty((nm, n)), np.empty((nm, 3, n)), np.empty((nm, 2, n))
    # the lanes: every sample of a candidate (systems, bounds, per-sample scalars)
    Av, bv, hiv = np.zeros((5, nm, n)), np.empty((5, n)), np.empty((nm, n))
    lov, xv, Sv = np.zeros((nm, n)), np.empty((nm, n)), np.empty((16, n))
    lanes, one = bk.new_lanes(nm, 5, n), bk.new_sample()
    state = np.empty(nm, np.int64)
    reach = np.empty(4)
    for c in range(nc):
        kc, hc = knee[c], hip[c]
        bad = False
        for i in range(n):
            if abs(math.sin(kc[i])) <= 1e-6:  # kinematics.singular
                bad = True
        out.regular[c] = not bad
        if bad:
            continue
        # every muscle's length and affine terms per Pa at every sample, as the planner
        laws = lk.LawSet(legs.code, legs.prm[c], legs.P, legs.E, legs.Q)
        _terms_planner(kc, hc, legs.l1[c], legs.l2[c], b0, legs.u0[c], legs.v0[c], b1,
                       legs.u1[c], legs.v1[c], laws, trig, Lb, Cb, Tb)
        reach[0], reach[1], reach[2], reach[3] = -math.inf, math.inf, -math.inf, math.inf
        out.all_ok[c] = _build(c, kc, hc, legs, laws, req, trig, Lb, Cb, Tb, state, Av, bv,
                               hiv, Sv, reach)
        its = 0
        for plan in range(2 if req.torque else 1):
            # the torque plan's square systems have one minimiser: warm-started from the
            # sample before; the stiffness plan's (3 rows, up to 8 columns) cold, as bvls.py
            its += bk.solve_lanes(Av, bv, lov, hiv, 5 if plan else 3, n, xv, lanes, one,
                                  plan == 1)
            _score(c, xv, legs.spring_k[c, 0], legs.spring_k[c, 1], Cb, Tb, Sv, out,
                   plan == 1)
        for k in range(4):
            out.reach[c, k] = reach[k]
        out.iterations[c] = its


_state: list[bool] = []


def _compile_all(njit) -> bool:  # noqa: ANN001
    if not (bk.compile_kernels() and lk.compile_kernels()):
        return False
    # no fused multiply-add: the systems then round as the planner's NumPy arithmetic
    # does (the ties of the module docstring)
    base.jit_all(lambda **options: njit(**{**options, "fastmath": False}), globals(),
                 plain=("_build", "_score", "_terms_planner", "_static_kernel"),
                 inline=("_congruence", "_foot_error", "_posture", "_states", "_foot_rows",
                         "_system", "_sample_error", "_torque_met", "_end_planner"))
    return True


def available() -> bool:
    """True when the compiled kernel can be used (numba imports, not disabled).

    The first call compiles (or loads from numba's cache) the kernel's functions.

    Returns
    -------
    bool
    """
    return base.compile_once(_state, _compile_all)


def static_plan(batch, KF, force, loaded, torque, weight, pressures=False):  # noqa: ANN001, ANN201
    """Run the compiled kernel over a :class:`~pamleg.design.batch.LegBatch`, or None.

    Parameters
    ----------
    batch : LegBatch
        At most 8 muscles.
    KF : ndarray, N/m, ``(n, 2, 2)``
    force : ndarray, N, ``(n, 2)`` or ``(C, n, 2)``
        Shared or each candidate's; zeros where there is no ground reaction
        (then neither loaded nor torque).
    loaded, torque : bool
    weight : float, 1/m
    pressures : bool
        Also return the stiffness-only plan's pressures (Pa, ``(C, n, M)``,
        NaN for a candidate with a singular posture) as ``pressures``: for
        debugging and the tests.

    Returns
    -------
    dict or None
        ``n_exact``, ``n_exact_torque`` (int, ``(C,)``), ``error_sum``, ``peak``
        (Pa), ``all_ok``, ``reach`` (N m/rad, ``(C, 4)``), ``regular``,
        ``iterations`` (active-set iterations, ``(C,)``); None when numba is
        not usable or the batch has more than 8 muscles.
    """
    C, M = batch.l0.shape
    if M > _MAX_M or not available():
        return None
    out = Figures(np.zeros(C, np.int64), np.zeros(C, np.int64), np.full(C, np.nan),
                  np.full(C, np.nan), np.zeros(C, np.bool_), np.full((C, 4), np.nan),
                  np.zeros(C, np.bool_), np.zeros(C, np.int64),
                  np.full((C, batch.t.shape[-1], M) if pressures else (0, 0, 0), np.nan))
    f64 = np.ascontiguousarray
    loc = np.asarray(batch.local, float)
    prm = np.zeros((C, M, lk.NPARAM))
    for slot, value in ((lk.L0, batch.l0), (lk.AREA, batch.area), (lk.BETA1, batch.beta1),
                        (lk.BETA2, batch.beta2), (lk.P_MAX, batch.p_max),
                        (lk.MAX_C, batch.max_contraction)):
        prm[:, :, slot] = value
    # Chou's law: the kernels read neither its free contraction nor a map's range
    prm[:, :, lk.FREE_C], prm[:, :, lk.LONG_EPS], prm[:, :, lk.SHORT_EPS] = np.inf, -np.inf, np.inf
    legs = Legs(f64(batch.l1, float), f64(batch.l2, float), f64(batch.body, np.int64),
                f64(loc[:, 0, :, 0]), f64(loc[:, 0, :, 1]), f64(loc[:, 1, :, 0]),
                f64(loc[:, 1, :, 1]), f64(batch.spring_k, float),
                f64(batch.spring_rest_torque, float), np.full(M, lk.CHOU, np.int64), prm,
                np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((1, 1, 4, 4)))
    n = batch.t.shape[-1]
    tau = (batch.torque_needed if torque and batch.torque_needed is not None
           else np.zeros((C, n, 2)))
    req = Request(f64(KF.reshape(-1, 4), float), f64(np.reshape(force, (-1, n, 2)), float),
                  bool(loaded), bool(torque),
                  float(weight), f64(tau, float))
    _static_kernel(f64(batch.knee, float), f64(batch.hip, float), legs, req, out)
    result = out._asdict()
    if not pressures:
        del result["pressures"]
    return result
