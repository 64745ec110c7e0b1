"""Compiled twin of the bounded Gauss-Newton of :mod:`pamleg.planning.newton` (numba).

Per sample, in one loop, every formula from the core kernels:

* the muscle paths (:func:`pamleg.core.path_kernels.muscle_path`);
* the geometric muscle states (:func:`pamleg.core.law_kernels.muscle_state`,
  ERRATA 4) and each muscle's pressure threshold (:func:`_threshold`: what
  the bisection of :func:`pamleg.planning.newton.pressure_thresholds` finds:
  a measured map's from its cubic in pressure,
  :func:`pamleg.core.law_kernels.map_root`, another law's by Newton's method
  on :func:`pamleg.core.law_kernels.surface`; the two agree to about 1e-9 Pa);
* the laws' force and slopes (:func:`pamleg.core.law_kernels.force_terms`,
  the semantics of the registered laws' NumPy methods), each muscle's law
  prepared once per sample at its length
  (:func:`pamleg.core.law_kernels.prepare_terms`) and evaluated at each
  iterate's pressure (:func:`pamleg.core.law_kernels.prepared_force_terms`);
* the iteration of :func:`pamleg.planning.newton.bounded_gauss_newton` from the
  same starts (:func:`pamleg.planning.newton.start_points`) with the same trust
  region, the same tolerances and the same lifted Jacobian columns, on the
  same rows as :func:`pamleg.planning.pressures.system`, each step's bounded
  linear least squares solved by :func:`pamleg.core.bvls_kernel.solve_one`,
  the compiled twin of the :func:`pamleg.planning.bvls.bounded_lstsq` that the
  NumPy iteration calls.

A sample is left to the NumPy path (``ok`` false) when a muscle is not
``ok`` at the posture (the NumPy path holds it at 0 Pa), or when no start
reaches the exact solution (the NumPy path then gives the bounded fit and its
diagnosis).  The arguments travel as named tuples: :class:`Targets` (per
sample), :class:`Settings` (the iteration's constants), the muscle set's
:class:`~pamleg.core.law_kernels.LawSet` and
:class:`~pamleg.core.path_kernels.PathSet`, :class:`Outputs`.
``tests/planning/test_nonaffine.py`` compares the two paths to tolerances.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..core import bvls_kernel as bk
from ..core import jit as base
from ..core import law_kernels as lk
from ..core import path_kernels as pk
from . import _square_kernel as sq
from . import newton

__all__ = ["MAX_M", "MIN_BATCH", "applies", "newton_plan"]

#: Most muscles the kernel handles.
MAX_M = 4
#: Smallest batch for which the kernel is used (below, NumPy is fast enough).
MIN_BATCH = 256
_LAWS = ("chou", "sarosi", "map")

#: Per sample ``i``: postures ``knee``, ``hip`` rad ``(n,)``, ``Jinv`` ``(n, 4)``,
#: the target ``Kt`` (K11, K12, K22) N m/rad ``(n, 3)``, ``tau_t`` N m ``(n, 2)``,
#: the springs' torque ``tau0`` ``(n, 2)`` and ``atol`` ``(n,)``.
Targets = namedtuple("Targets", "knee hip Jinv Kt tau_t tau0 atol")
#: The torque rows' ``weight`` 1/m and ``with_torque``; the springs' ``k_knee``,
#: ``k_hip``; the iteration's ``starts`` ``(S, M)``, ``max_iter``, ``restart_iter``,
#: ``lift``, ``step_rtol`` (:mod:`pamleg.planning.newton`).
Settings = namedtuple("Settings", "weight with_torque k_knee k_hip starts max_iter "
                                  "restart_iter lift step_rtol")
#: What :func:`newton_plan` returns, per sample.
Outputs = namedtuple("Outputs", "p ok K tau r state iterations")
#: Scratch of one sample: iterates ``x``, trial ``xt``, lifted ``xj`` and lift
#: heights ``lift``, the thresholds ``lower``, the step ``d`` ``(M,)``; the
#: residual rows ``r``, ``rs`` ``(m,)`` and Jacobians ``A``, ``As`` ``(m, M)``; the
#: paths ``lg`` ``(M, 6)``; each muscle's prepared law ``pr`` ``(M, NPREP)``
#: (:func:`pamleg.core.law_kernels.prepare_terms`); the best start's ``xbest``,
#: ``rbest``; the bounded muscles' ``p_max`` Pa; the bounded solve's
#: :class:`~pamleg.core.bvls_kernel.Sample`; the square solve's augmented matrix ``G``.
_Work = namedtuple("_Work", "x xt xj lift lower d r rs A As lg pr xbest rbest p_max one G")


def _work(nm, mr):  # pragma: no cover - compiled
    return _Work(np.empty(nm), np.empty(nm), np.empty(nm), np.empty(nm), np.empty(nm),
                 np.empty(nm), np.empty(mr), np.empty(mr), np.empty((mr, nm)),
                 np.empty((mr, nm)), np.empty((nm, 6)), np.empty((nm, lk.NPREP)),
                 np.empty(nm), np.empty(mr),
                 np.empty(nm), bk.new_sample(), np.empty((mr, nm + 1)))


def _prepared(pr, m):  # pragma: no cover - compiled
    """Row `m` of `pr` as the tuple :func:`pamleg.core.law_kernels.prepare_terms` gave."""
    return (pr[m, 0], pr[m, 1], pr[m, 2], pr[m, 3], pr[m, 4], pr[m, 5], pr[m, 6], pr[m, 7],
            pr[m, 8], pr[m, 9], pr[m, 10], pr[m, 11])


def _residual(i, x, xj, lg, pr, tg, st, P, Q, r, A):  # pragma: no cover - compiled
    """True residual rows at `x` into `r` and the Jacobian at `xj` into `A`; |r| and K, tau.

    The laws come prepared at the sample's posture (`pr`; `P`, `Q` the map's table):
    only the pressure changes.
    """
    Jinv, tau0, Kt, tau_t = tg.Jinv, tg.tau0, tg.Kt, tg.tau_t  # unpacked once (refcounts)
    weight, torque = st.weight, st.with_torque
    g00, g01, g10, g11 = Jinv[i, 0], Jinv[i, 1], Jinv[i, 2], Jinv[i, 3]
    K00, K01, K11 = st.k_knee, 0.0, st.k_hip
    t0, t1 = tau0[i, 0], tau0[i, 1]
    for m in range(x.shape[0]):
        gk, gh, hkk, hkh, hhh = lg[m, 1], lg[m, 2], lg[m, 3], lg[m, 4], lg[m, 5]
        prm = _prepared(pr, m)
        F, dF, Fp, Fpl = lk.prepared_force_terms(P, Q, prm, x[m])
        K00 += dF * gk * gk + F * hkk
        K01 += dF * gk * gh + F * hkh
        K11 += dF * gh * gh + F * hhh
        t0 -= F * gk
        t1 -= F * gh
        if xj[m] != x[m]:  # lifted off its threshold (newton.LIFT)
            _, _, Fp, Fpl = lk.prepared_force_terms(P, Q, prm, xj[m])
        _column(A, m, g00, g01, g10, g11, weight, torque, Fpl, Fp, lg)
    r[0], r[1], r[2] = pk.foot_rows(g00, g01, g10, g11, K00 - Kt[i, 0], K01 - Kt[i, 1],
                                    K11 - Kt[i, 2])
    if torque:
        d0, d1 = t0 - tau_t[i, 0], t1 - tau_t[i, 1]
        r[3] = weight * (g00 * d0 + g10 * d1)
        r[4] = weight * (g01 * d0 + g11 * d1)
    acc = 0.0
    for k in range(r.shape[0]):
        acc += r[k] * r[k]
    return math.sqrt(acc), K00, K01, K11, t0, t1


def _column(A, m, g00, g01, g10, g11, weight, torque, a, b, lg):  # pragma: no cover - compiled
    """Column `m` of the rows for a change ``a`` of ``dF/dl`` and ``b`` of ``F`` of muscle `m`.

    The foot rows of ``a g g^T + b H`` and the weighted foot-force rows of
    ``-b g`` (with ``a, b = d2F/(dl dp), dF/dp``: the Jacobian's column).
    """
    gk, gh, hkk, hkh, hhh = lg[m, 1], lg[m, 2], lg[m, 3], lg[m, 4], lg[m, 5]
    A[0, m], A[1, m], A[2, m] = pk.foot_rows(g00, g01, g10, g11, a * gk * gk + b * hkk,
                                             a * gk * gh + b * hkh, a * gh * gh + b * hhh)
    if torque:
        A[3, m] = weight * (g00 * (-b * gk) + g10 * (-b * gh))
        A[4, m] = weight * (g01 * (-b * gk) + g11 * (-b * gh))


def _threshold(code, p_max, P, Q, pr):  # pragma: no cover - compiled
    """Lowest pressure at which a muscle of law `code` (``ok`` at its length) pulls, Pa.

    What :func:`pamleg.core.law_kernels.pressure_threshold` (the bisection of
    :func:`pamleg.planning.newton.pressure_thresholds`) finds: a measured map's
    root from its cubics (:func:`pamleg.core.law_kernels.map_root`), else by
    Newton's method on the law's surface ``S(eps, p)`` safeguarded by bisection (a
    muscle ``ok`` pulls at ``p_max``, so the root is bracketed in ``[0, p_max]``),
    then the first pressure above the root at which it pulls: a few
    evaluations instead of fifty.  `p_max` Pa; `P`, `Q` the map table; `pr` the muscle's
    :func:`pamleg.core.law_kernels.prepare_terms` at its length.
    """
    if code == lk.CHOU or code == lk.TONDU or lk.prepared_force_terms(P, Q, pr, 1e-300)[0] > 0.0:
        return 0.0
    lo, hi, p = 0.0, p_max, 0.5 * p_max
    q = lk.map_root(P, Q, pr, p_max) if code == lk.MAP else -1.0
    for _ in range(0 if q >= 0.0 else 100):  # the map's root from its cubics, else Newton
        S, _, S_p, _ = lk.prepared_surface(P, Q, pr, p)
        if S > 0.0:
            hi = p
        else:
            lo = p
        q = p - S / S_p if S_p > 0.0 else 0.5 * (lo + hi)
        if not (lo < q < hi):
            q = 0.5 * (lo + hi)
        if abs(q - p) <= 1e-14 * p_max:
            break
        p = q
    # the pulling side, as the bisection returns it: up from the root (a step or none)
    p = min(max(q, lo), hi)
    step = max(abs(p), 1.0) * 8.9e-16
    for _ in range(80):
        if p >= hi or lk.prepared_force_terms(P, Q, pr, p)[0] > 0.0:
            break
        p += step
        step *= 2.0
    return min(p, hi)


def _setup(i, tg, laws, paths, w, state):  # pragma: no cover - compiled
    """Sample `i`'s paths into ``w.lg``, its prepared laws into ``w.pr``, muscle states
    into `state`, thresholds into ``w.lower``; returns whether every muscle is ``ok``."""
    h = tg.hip[i]
    q = tg.knee[i] + h
    ss, cs, sh, ch = math.sin(q), math.cos(q), math.sin(h), math.cos(h)
    usable = True
    for m in range(w.lower.shape[0]):
        lg = pk.muscle_path(paths, m, sh, ch, ss, cs)
        for k in range(6):
            w.lg[m, k] = lg[k]
        code = lk.muscle_state(laws, m, lg[0], 0.0)
        state[i, m] = code
        if code != 0:
            usable = False
        else:
            pr = lk.prepare_terms(laws, m, lg[0])
            for k in range(lk.NPREP):
                w.pr[m, k] = pr[k]
            p_max = laws.prm[m, lk.P_MAX]
            w.lower[m] = min(_threshold(laws.code[m], p_max, laws.P, laws.Q, pr), p_max)
    return usable


def _step(radius, x, lower, p_max, r, A, d, one, G):  # pragma: no cover - compiled
    """The bounded linear least squares of a Gauss-Newton step in the trust region; `d`.

    A square system whose Newton step ``-A^-1 r`` stays in the box and the
    trust region has that step as its solution (what the bounded solve finds
    after its unconstrained solve): it is taken without the bounded solve.
    """
    oA, ob, olo, ohi, ox, _, _ = one
    nm, mr = x.shape[0], r.shape[0]
    if nm == mr and sq.solve_square(A, r, nm, G, d):  # d = A^-1 r
        step, inside = 0.0, True
        for m in range(nm):
            inside &= max(lower[m], x[m] - radius) <= x[m] - d[m] <= min(p_max[m], x[m] + radius)
        if inside:
            for m in range(nm):
                d[m] = -d[m]
                step = max(step, abs(d[m]))
            return step
    for k in range(mr):
        acc = -r[k]
        for m in range(nm):
            acc += A[k, m] * x[m]
            oA[k, m] = A[k, m]
        ob[k] = acc
    for m in range(nm):
        olo[m] = max(lower[m], x[m] - radius)
        ohi[m] = min(p_max[m], x[m] + radius)
    bk.solve_one(one, mr, nm, 10 * nm + 10)
    step = 0.0
    for m in range(nm):
        d[m] = ox[m] - x[m]
        step = max(step, abs(d[m]))
    return step


def _from_start(i, s, tg, st, P, Q, w):  # pragma: no cover - compiled
    """The iteration of ``newton.bounded_gauss_newton`` from start `s`, in ``w``.

    Returns the residual norm, K (3), tau (2) at the last accepted iterate
    and the accepted iterations.
    """
    x, xt, xj, lift, lower, d, r, rs, A, As, lg, pr = (w.x, w.xt, w.xj, w.lift, w.lower, w.d,
                                                       w.r, w.rs, w.A, w.As, w.lg, w.pr)
    p_max, starts, atol = w.p_max, st.starts, tg.atol[i]
    nm = x.shape[0]
    radius = scale = 0.0
    for m in range(nm):
        span = p_max[m] - lower[m]
        x[m] = min(max(lower[m] + starts[s, m] * span, lower[m]), p_max[m])
        lift[m] = lower[m] + st.lift * span
        xj[m] = max(x[m], lift[m])
        radius = max(radius, span)
        scale = max(scale, max(abs(lower[m]), abs(p_max[m])))
    res, K00, K01, K11, t0, t1 = _residual(i, x, xj, lg, pr, tg, st, P, Q, r, A)
    its = 0
    tiny = st.step_rtol * scale
    for _ in range(st.max_iter if s == 0 else st.restart_iter):
        if res <= atol:
            break
        step = _step(radius, x, lower, p_max, r, A, d, w.one, w.G)
        for m in range(nm):
            xt[m] = min(max(x[m] + d[m], lower[m]), p_max[m])
            xj[m] = max(xt[m], lift[m])
        pred = res * res
        for k in range(r.shape[0]):
            acc = r[k]
            for m in range(nm):
                acc += A[k, m] * d[m]
            pred -= acc * acc
        ress, S00, S01, S11, s0, s1 = _residual(i, xt, xj, lg, pr, tg, st, P, Q, rs, As)
        actual = res * res - ress * ress
        accepted = actual >= 0.0 and ress <= res
        rho = actual / pred if pred > 0.0 else 0.0
        if accepted:
            x[:] = xt
            r[:] = rs
            A[:, :] = As
            res, K00, K01, K11, t0, t1 = ress, S00, S01, S11, s0, s1
            its += 1
        if not accepted or rho < 0.25:
            radius = 0.25 * step
        elif rho > 0.75 and step >= 0.99 * radius:
            radius = 2.0 * radius
        if res <= atol or step <= tiny or radius <= tiny:
            break
    return res, K00, K01, K11, t0, t1, its


def _plan_kernel(tg, st, laws, paths, out):  # pragma: no cover - compiled
    """Every sample: its states and thresholds, then the starts until one solves it."""
    nm, mr = out.p.shape[1], out.r.shape[1]
    w = _work(nm, mr)
    P, Q = laws.P, laws.Q  # read once (a field read costs a reference count)
    for m in range(nm):
        w.p_max[m] = laws.prm[m, lk.P_MAX]
    for i in range(tg.knee.shape[0]):
        out.iterations[i] = 0
        out.ok[i] = False
        out.p[i, :] = np.nan
        if not _setup(i, tg, laws, paths, w, out.state):
            continue
        best = -1.0
        bK = (0.0, 0.0, 0.0, 0.0, 0.0)
        total_it = 0
        for s in range(st.starts.shape[0]):  # newton.start_points, as the NumPy path
            res, K00, K01, K11, t0, t1, its = _from_start(i, s, tg, st, P, Q, w)
            total_it += its
            if best < 0.0 or res < best:
                best = res
                bK = (K00, K01, K11, t0, t1)
                w.xbest[:] = w.x
                w.rbest[:] = w.r
            if best <= tg.atol[i]:
                break
        out.iterations[i] = total_it
        out.p[i, :] = w.xbest
        if not best <= tg.atol[i]:
            continue
        out.ok[i] = True
        out.K[i, 0], out.K[i, 1], out.K[i, 2], out.tau[i, 0], out.tau[i, 1] = bK
        out.r[i, :] = w.rbest


_state: list[bool] = []


def _compile_all(njit) -> bool:  # noqa: ANN001
    if not (bk.compile_kernels() and lk.compile_kernels() and pk.compile_kernels()
            and sq.compile_kernels()):
        return False
    # inlined: a call that passes arrays costs their reference counts
    base.jit_all(njit, globals(), plain=("_work", "_plan_kernel"),
                 inline=("_prepared", "_residual", "_threshold", "_setup", "_step", "_from_start",
                         "_column"))
    return True


def _compile() -> bool:
    return base.compile_once(_state, _compile_all)


def applies(leg, n: int) -> bool:  # noqa: ANN001
    """Whether :func:`newton_plan` handles `leg`'s muscles for `n` samples.

    Parameters
    ----------
    leg : Leg
    n : int

    Returns
    -------
    bool
    """
    ms = leg.muscles
    maps = {m.law_params["map"] for m in ms if m.law == "map"}
    return (n >= MIN_BATCH and 0 < len(ms) <= MAX_M and all(m.law in _LAWS for m in ms)
            and any(m.law != "chou" for m in ms) and len(maps) <= 1 and _compile())


def newton_plan(leg, knee, hip, Jinv, K_t, tau_t, weight, k_springs, tau0, atol):  # noqa: ANN001, ANN201
    """Compiled bounded Gauss-Newton solve, or None when it does not apply.

    Parameters
    ----------
    leg : Leg
        Muscles of the laws chou, sarosi and map (one force map), at most
        :data:`MAX_M`, not all Chou.
    knee, hip : ndarray, rad, ``(n,)``
    Jinv : ndarray, rad/m, ``(n, 2, 2)``
    K_t : ndarray, N m/rad, ``(n, 2, 2)``
    tau_t : ndarray, N m, ``(n, 2)``, or None
    weight : float, 1/m
    k_springs : ndarray, N m/rad, ``(2,)``
    tau0 : ndarray, N m, ``(n, 2)``
        Spring torque.
    atol : ndarray, ``(n,)``
        Residual norm at which a sample is solved.

    Returns
    -------
    tuple or None
        ``p (n, M)`` (the last iterate; NaN where a muscle is not ``ok``),
        ``ok (n,)`` (solved to `atol`), ``K (n, 3)`` as (K11, K12, K22),
        ``tau (n, 2)``, ``r (n, m)`` residual rows, ``state (n, M)``,
        ``iterations (n,)``; `K`, `tau` and `r` are zero where not ``ok``.
    """
    n = knee.shape[0]
    if not applies(leg, n):
        return None
    from ..forcelaw.kernel_set import law_set
    from ..geometry.paths import path_arrays

    ms = leg.muscles
    M = len(ms)
    g = path_arrays(ms, leg.segments.l2)
    c = np.ascontiguousarray
    tg = Targets(c(knee, float), c(hip, float), c(Jinv.reshape(n, 4), float),
                 c(np.stack([K_t[:, 0, 0], K_t[:, 0, 1], K_t[:, 1, 1]], -1), float),
                 np.zeros((n, 2)) if tau_t is None else c(tau_t, float), c(tau0, float),
                 c(atol, float))
    st = Settings(float(weight), tau_t is not None, float(k_springs[0]), float(k_springs[1]),
                  c(newton.start_points(M)), newton.MAX_ITER, newton.RESTART_ITER,
                  newton.LIFT, newton.STEP_RTOL)
    out = Outputs(np.empty((n, M)), np.empty(n, np.bool_), np.zeros((n, 3)), np.zeros((n, 2)),
                  np.zeros((n, 3 if tau_t is None else 5)), np.empty((n, M), np.int8),
                  np.empty(n, np.int64))
    _plan_kernel(tg, st, law_set(ms), pk.path_set(g.body, g.local, g.l2), out)
    return tuple(out)
