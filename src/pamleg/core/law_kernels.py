"""Compiled scalar kernels of every registered force law and of the muscle state.

One function per formula, beside the NumPy forms of :mod:`pamleg.forcelaw`
(which remain the reference; ``tests/core/test_law_kernels.py`` compares the
two over the registry):

* :func:`chou_unit` -- Chou's Eq. (2) at 1 Pa and its length slope, and
  :func:`chou_terms`, Chou's law as :func:`force_terms` gives it;
* :func:`force_terms` -- ``F, dF/dl, dF/dp, d2F/(dl dp)`` of one muscle at
  one length and pressure, with the semantics of the law's NumPy methods
  (tension floored at 0, slopes where taut, the right-hand ``dF/dp`` at 0 Pa);
* :func:`surface` -- the unfloored surface ``S(eps, p)`` of a contraction law
  and its partial derivatives (Tondu, Sárosi, the measured map);
* :func:`muscle_state` -- the :class:`~pamleg.core.chou_eq2.MuscleState`
  code of one evaluation (ERRATA 4);
* :func:`pressure_threshold` -- the lowest pressure at which a muscle pulls,
  by the bisection of :func:`pamleg.planning.newton.pressure_thresholds`.

A muscle set travels as one :class:`LawSet` (a named tuple that numba takes
as one argument): per muscle a law code (:data:`CHOU`, :data:`TONDU`,
:data:`SAROSI`, :data:`MAP`) and a row of :data:`NPARAM` parameters (slots
:data:`L0` ... :data:`EXTRA`), and the Hermite table of the set's measured
map (:func:`pamleg.forcelaw.map.hermite_table`) if it has one.  Build it with
:func:`pamleg.forcelaw.kernel_set.law_set`.

How to call them from numba code: call :func:`compile_kernels` first (it
replaces the functions below by numba dispatchers, once, and returns whether
numba is usable), then compile your own kernel, which refers to them as
``law_kernels.force_terms`` etc.  Without numba the functions stay plain
Python (the tests run them so) and the callers take their NumPy paths.

Speed: a loop over postures vectorises only if the law is chosen outside it
(one loop per law code, as :mod:`pamleg.stiffness._muscleset_kernel` does);
and a kernel should unpack a named tuple of arrays once, outside its sample
loop, since each field read in branching code costs a reference count that
numba does not prune.  From Python, pass the tuple's arrays, not the tuple,
to a kernel called often (numba types a tuple argument on every call).

References
----------
C.-P. Chou and B. Hannaford (1996), Eq. (2); B. Tondu and P. Lopez (2000);
J. Sárosi (2015); F. N. Fritsch and R. E. Carlson (1980): as cited in
:mod:`pamleg.forcelaw`.
"""

from __future__ import annotations

import math
from collections import namedtuple

from . import jit as base
from .chou_eq2 import STRETCH_TOLERANCE

__all__ = ["AREA", "BETA1", "BETA2", "CHOU", "EXTRA", "FREE_C", "L0", "LAW_CODES", "LONG_EPS",
           "MAP", "MAX_C", "NPARAM", "NPREP", "PRESSURE_RTOL", "P_MAX", "SAROSI", "SHORT_EPS",
           "TONDU",
           "LawSet", "chou_terms", "chou_unit", "compile_kernels", "force_terms", "map_root",
           "muscle_state",
           "prepare_contraction", "prepare_terms", "prepared_force_terms", "prepared_surface",
           "pressure_threshold", "surface"]

#: Law codes of :attr:`LawSet.code`.
CHOU, TONDU, SAROSI, MAP = 0, 1, 2, 3
#: The code of each registered law by its name.
LAW_CODES = {"chou": CHOU, "tondu": TONDU, "sarosi": SAROSI, "map": MAP}

#: Slots of a muscle's parameter row :attr:`LawSet.prm`: rest length (m),
#: cross-section ``pi d0^2 / 4`` (m^2), Chou's ``beta1``, ``beta2``, ``p_max`` (Pa),
#: ``max_contraction``, the law's free contraction
#: (:meth:`pamleg.forcelaw.ForceLaw.free_contraction`), the contractions below
#: and above which a measured map has no data (``-inf``/``inf`` for the
#: other laws), then the law's own parameters: Tondu's ``k``; Sárosi's
#: ``a .. f``.
L0, AREA, BETA1, BETA2, P_MAX, MAX_C, FREE_C, LONG_EPS, SHORT_EPS, EXTRA = range(10)
#: Length of a parameter row.
NPARAM = EXTRA + 6

#: Length of :func:`prepare_terms`' tuple: the law code, past the free contraction
#: (1 or 0), ``l0`` (m), then the law's own numbers.
NPREP = 12

#: Relative slack on ``p_max`` so that ``p == p_max`` is ``ok`` (as :mod:`pamleg.core.chou_eq2`).
PRESSURE_RTOL = 1e-12
#: Tolerance on a map's measured contraction range (as :meth:`pamleg.forcelaw.MapLaw.outside`).
_MAP_TOL = 1e-12
#: Smallest pressure probed for "pulls at 0+" (as
#: :func:`pamleg.planning.newton.pressure_thresholds`).
_TINY_P = 1e-300

LawSet = namedtuple("LawSet", "code prm P E Q")
LawSet.__doc__ = """A muscle set's force laws as the compiled kernels take them.

Attributes
----------
code : ndarray of int64, ``(M,)``
    Each muscle's law code (:data:`CHOU`, :data:`TONDU`, :data:`SAROSI`, :data:`MAP`).
prm : ndarray, ``(M, NPARAM)``
    Each muscle's parameter row (slots :data:`L0` ... :data:`EXTRA`).
P : ndarray, Pa, ``(nP,)``
    The measured map's pressures (a dummy ``(2,)`` when the set has no map).
E : ndarray, ``(nE,)``
    The map's contractions.
Q : ndarray, N, ``(nP - 1, nE - 1, 4, 4)``
    The map's Hermite cell coefficients (:func:`pamleg.forcelaw.map.hermite_table`).
"""


def _cell(x, G):  # pragma: no cover - compiled
    """``searchsorted(G, x, 'right') - 1`` clipped to ``[0, len(G) - 2]`` (bisection)."""
    lo, hi = 0, G.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if G[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo


def _basis(t):  # pragma: no cover - compiled
    """Cubic Hermite basis ``H00, H01, H10, H11`` at t, then its derivative."""
    t2 = t * t
    t3 = t2 * t
    return (2 * t3 - 3 * t2 + 1, -2 * t3 + 3 * t2, t3 - 2 * t2 + t, t3 - t2,
            6 * t2 - 6 * t, -6 * t2 + 6 * t, 3 * t2 - 4 * t + 1, 3 * t2 - 2 * t)


def _map_prepare(eps, E):  # pragma: no cover - compiled
    """The measured map's contraction part at `eps`: cell ``j``, weights ``w``, ``dw``.

    ``S = sum_ab Q_ijab bp_a w_b`` and ``S_eps = sum_ab Q_ijab bp_a dw_b``: the
    contraction basis with its C1 linear continuation beyond the grid.
    """
    ec = min(max(eps, E[0]), E[E.shape[0] - 1])
    j = _cell(ec, E)
    he = E[j + 1] - E[j]
    be = _basis((ec - E[j]) / he)
    de = eps - ec  # beyond the grid: the C1 linear continuation
    return (float(j), be[0] + de * be[4] / he, be[1] + de * be[5] / he, be[2] + de * be[6] / he,
            be[3] + de * be[7] / he, be[4] / he, be[5] / he, be[6] / he, be[7] / he)


def _map_at(pr, p, P, Q):  # pragma: no cover - compiled
    """The bicubic Hermite surface of :func:`pamleg.forcelaw.map.map_surface` at pressure `p`
    (its contraction part in ``pr[3:12]``, from :func:`_map_prepare`)."""
    pc = min(max(p, P[0]), P[P.shape[0] - 1])
    i, j = _cell(pc, P), int(pr[3])
    hp = P[i + 1] - P[i]
    bp = _basis((pc - P[i]) / hp)
    S = S_p = S_e = S_ep = 0.0
    for a in range(4):
        row = _row(Q, i, j, a, pr[4], pr[5], pr[6], pr[7])
        drow = _row(Q, i, j, a, pr[8], pr[9], pr[10], pr[11])
        S += bp[a] * row
        S_p += bp[4 + a] * row
        S_e += bp[a] * drow
        S_ep += bp[4 + a] * drow
    S_p, S_ep = S_p / hp, S_ep / hp
    dp = p - pc  # beyond the pressure grid: the C1 linear continuation
    return S + dp * S_p, S_e + dp * S_ep, S_p, S_ep


def prepare_contraction(laws, m, eps):  # pragma: no cover - compiled by compile_kernels
    """What muscle `m`'s law needs at contraction `eps`, before any pressure.

    At a fixed contraction the surface of Tondu's and Sárosi's laws is affine
    in pressure, ``S = al p + be``, ``S_eps = ga p + de`` (Tondu's
    ``al = A0 (beta1 (1 - k eps)^2 - beta2)``, ``ga = -2 k A0 beta1 (1 - k eps)``;
    Sárosi's ``al = a exp(c eps) + d eps + e``, ``be = b exp(c eps) + f``,
    ``ga = a c exp(c eps) + d``, ``de = b c exp(c eps)``, ``c eps`` clipped to
    ``+-700``); the map keeps its contraction cell and Hermite weights.
    :func:`prepared_surface` and :func:`prepared_force_terms` evaluate it.

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle (its law TONDU, SAROSI or MAP).
    eps : float
        Contraction ``(l0 - l) / l0``.

    Returns
    -------
    tuple of float
        :data:`NPREP` numbers: the law code, 1 past the free contraction
        else 0, ``l0`` (m), then the law's own.
    """
    code = laws.code[m]
    x = laws.prm[m]
    gone = 1.0 if eps >= x[FREE_C] else 0.0
    l0 = x[L0]
    if code == MAP:
        return (float(code), gone, l0) + _map_prepare(eps, laws.E)
    if code == TONDU:
        k = x[EXTRA]
        q = 1.0 - k * eps
        al, be = x[AREA] * (x[BETA1] * q * q - x[BETA2]), 0.0
        ga, de = -2.0 * k * x[AREA] * x[BETA1] * q, 0.0
    else:
        a, b, c = x[EXTRA], x[EXTRA + 1], x[EXTRA + 2]
        d, e, f = x[EXTRA + 3], x[EXTRA + 4], x[EXTRA + 5]
        ex = math.exp(min(max(c * eps, -700.0), 700.0))
        al, be, ga, de = a * ex + d * eps + e, b * ex + f, a * c * ex + d, c * b * ex
    return (float(code), gone, l0, al, be, ga, de, 0.0, 0.0, 0.0, 0.0, 0.0)


def prepared_surface(P, Q, pr, p):  # pragma: no cover - compiled by compile_kernels
    """:func:`surface` at pressure `p` of a contraction prepared by :func:`prepare_contraction`.

    Parameters
    ----------
    P, Q : ndarray
        The set's map table, :attr:`LawSet.P` and :attr:`LawSet.Q` (arrays, not the
        set: a named tuple passed per call costs reference counts).
    pr : tuple of float
        :func:`prepare_contraction`'s numbers (or an array of them).
    p : float, Pa
        Gauge pressure.

    Returns
    -------
    tuple of float
        ``(S, S_eps, S_p, S_eps_p)``: N, N, N/Pa, N/Pa.
    """
    if pr[0] == MAP:
        return _map_at(pr, p, P, Q)
    return pr[3] * p + pr[4], pr[5] * p + pr[6], pr[3], pr[5]


def surface(laws, m, eps, p):  # pragma: no cover - compiled by compile_kernels
    """``S, dS/deps, dS/dp, d2S/(deps dp)`` of a contraction law before its floor at 0.

    Tondu's ``p A0 (beta1 (1 - k eps)^2 - beta2)``; Sárosi's
    ``(a p + b) exp(c eps) + d p eps + e p + f`` (``c eps`` clipped to
    ``+-700``); the map's bicubic Hermite surface, linear beyond its grid.
    It is :func:`prepare_contraction` then :func:`prepared_surface`.

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle (its law TONDU, SAROSI or MAP).
    eps : float
        Contraction ``(l0 - l) / l0``.
    p : float, Pa
        Gauge pressure.

    Returns
    -------
    tuple of float
        ``(S, S_eps, S_p, S_eps_p)``: N, N, N/Pa, N/Pa.
    """
    return prepared_surface(laws.P, laws.Q, prepare_contraction(laws, m, eps), p)


def chou_unit(l, l0, area, beta1, beta2):  # pragma: no cover - compiled by compile_kernels
    """Chou's tension and its length slope at 1 Pa, Eq. (2); 0 where slack.

    Parameters
    ----------
    l, l0 : float
        The muscle's length and rest length (m).
    area : float
        Its cross-section ``pi d0^2 / 4`` (m^2).
    beta1, beta2 : float
        Chou's coefficients of the braid angle (dimensionless).

    Returns
    -------
    tuple of float
        The tension per pascal (N/Pa) and its slope in length (N/(Pa m)).
    """
    r = l / l0
    bracket = beta1 * r * r - beta2  # Eq. (2)
    taut = bracket > 0.0
    return (area * bracket if taut else 0.0,
            2.0 * area * beta1 * l / (l0 * l0) if taut else 0.0)


def chou_terms(l, p, l0, area, beta1, beta2):  # pragma: no cover - compiled
    """``F, dF/dl, dF/dp, d2F/(dl dp)`` of Chou's law, Eq. (2), as :class:`pamleg.forcelaw.ChouLaw`.

    ``F = max(p, 0) A0 max(beta1 (l/l0)^2 - beta2, 0)``; the pressure slopes
    are the tension and its length slope at 1 Pa where ``p >= 0``, else 0.
    :func:`force_terms` calls it for a Chou muscle; a kernel that loops over
    the postures of one Chou muscle may call it with the muscle's constants
    hoisted out of the loop.

    Parameters
    ----------
    l : float, m
        The muscle's length.
    p : float, Pa
        Its gauge pressure, finite.
    l0 : float, m
        Its rest length.
    area : float, m^2
        Its cross-section ``pi d0^2 / 4``.
    beta1, beta2 : float
        Chou's coefficients of the braid angle (dimensionless).

    Returns
    -------
    tuple of float
        ``(F, dF_dl, dF_dp, d2F_dl_dp)``: N, N/m, N/Pa, N/(m Pa).
    """
    unit, slope = chou_unit(l, l0, area, beta1, beta2)
    return _chou_at(unit, slope, p)


def _chou_at(unit, slope, p):  # pragma: no cover - compiled
    """Chou's terms at pressure `p` from its tension and length slope at 1 Pa."""
    pos = max(p, 0.0)  # a braided muscle cannot push
    return pos * unit, pos * slope, unit if p >= 0.0 else 0.0, slope if p >= 0.0 else 0.0


def force_terms(laws, m, l, p):  # pragma: no cover - compiled by compile_kernels
    """``F, dF/dl, dF/dp, d2F/(dl dp)`` of muscle `m`, as its law's NumPy methods give them.

    Chou's Eq. (2): ``F = max(p, 0) A0 max(beta1 (l/l0)^2 - beta2, 0)``, the
    pressure slopes where ``p >= 0``.  A contraction law (Tondu, Sárosi, the
    map): ``F = max(0, S)`` where ``p > 0`` and short of the free contraction,
    ``dF/dl = -(1/l0) dS/deps`` where taut, ``dF/dp = dS/dp`` and
    ``d2F/(dl dp) = -(1/l0) d2S/(deps dp)`` where taut or at the threshold
    from the right at 0 Pa (:mod:`pamleg.forcelaw.contraction`).

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle.
    l : float, m
        Its length.
    p : float, Pa
        Its gauge pressure, finite.

    Returns
    -------
    tuple of float
        ``(F, dF_dl, dF_dp, d2F_dl_dp)``: N, N/m, N/Pa, N/(m Pa).
    """
    if laws.code[m] == CHOU:  # inlined; the other laws' branch is a call (a small hot path)
        x = laws.prm
        return chou_terms(l, p, x[m, L0], x[m, AREA], x[m, BETA1], x[m, BETA2])
    return _contraction_terms(laws, m, l, p)


def _contraction_terms(laws, m, l, p):  # pragma: no cover - compiled
    """:func:`force_terms` of a contraction law (:mod:`pamleg.forcelaw.contraction`)."""
    return _prepared_contraction(laws.P, laws.Q, prepare_terms(laws, m, l), p)


def _prepared_contraction(P, Q, pr, p):  # pragma: no cover - compiled
    """:func:`prepared_force_terms` of a contraction law."""
    if pr[1] != 0.0:  # past the free contraction: no pressure pulls
        return 0.0, 0.0, 0.0, 0.0
    pc = max(p, 0.0)
    l0 = pr[2]
    S, S_e, S_p, S_ep = prepared_surface(P, Q, pr, pc)
    taut = pc > 0.0 and S > 0.0
    right = (S > 0.0 or (S == 0.0 and S_p > 0.0 and pc == 0.0)) and p >= 0.0
    return (S if taut else 0.0, -S_e / l0 if taut else 0.0, S_p if right else 0.0,
            -S_ep / l0 if right else 0.0)


def prepare_terms(laws, m, l):  # pragma: no cover - compiled by compile_kernels
    """What muscle `m`'s law needs at length `l`, before any pressure.

    Chou's tension and length slope at 1 Pa (:func:`chou_unit`), or a
    contraction law's :func:`prepare_contraction` at ``(l0 - l) / l0``: the
    work that depends on the length only, done once for a fixed posture and
    evaluated at many pressures by :func:`prepared_force_terms`.

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle.
    l : float, m
        Its length.

    Returns
    -------
    tuple of float
        :data:`NPREP` numbers (the law code first).
    """
    x = laws.prm[m]
    l0 = x[L0]
    if laws.code[m] == CHOU:
        unit, slope = chou_unit(l, l0, x[AREA], x[BETA1], x[BETA2])
        return (float(CHOU), 0.0, l0, unit, slope, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return prepare_contraction(laws, m, (l0 - l) / l0)


def prepared_force_terms(P, Q, pr, p):  # pragma: no cover - compiled by compile_kernels
    """:func:`force_terms` at pressure `p` of a muscle prepared by :func:`prepare_terms`.

    Parameters
    ----------
    P, Q : ndarray
        The set's map table, :attr:`LawSet.P` and :attr:`LawSet.Q`.
    pr : tuple of float
        :func:`prepare_terms`' numbers (or an array of them).
    p : float, Pa
        Gauge pressure, finite.

    Returns
    -------
    tuple of float
        ``(F, dF_dl, dF_dp, d2F_dl_dp)``: N, N/m, N/Pa, N/(m Pa).
    """
    if pr[0] == CHOU:
        return _chou_at(pr[3], pr[4], p)
    return _prepared_contraction(P, Q, pr, p)


def muscle_state(laws, m, l, p):  # pragma: no cover - compiled by compile_kernels
    """The :class:`~pamleg.core.chou_eq2.MuscleState` code of one evaluation (ERRATA 4).

    As the law's NumPy ``state``: the first of ``negative-pressure`` (5),
    ``over-pressure`` (4), ``over-stretched`` (3), ``over-contracted`` (2),
    ``slack`` (1) that applies, else ``ok`` (0).  ``slack`` is Chou's bracket
    ``<= 0``, or for a contraction law ``S(eps, p_max) <= 0`` or past its
    free contraction; a map is over-stretched or over-contracted outside the
    contractions it measured.  Pass ``p = 0`` for the geometric state.

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle.
    l : float, m
        Its length.
    p : float, Pa
        Its gauge pressure.

    Returns
    -------
    int
        The state code.
    """
    x = laws.prm
    if p < 0.0:
        return 5
    if not (p <= x[m, P_MAX] * (1.0 + PRESSURE_RTOL)):  # above p_max, or NaN
        return 4
    eps = (x[m, L0] - l) / x[m, L0]
    if eps < -STRETCH_TOLERANCE or eps < x[m, LONG_EPS] - _MAP_TOL:
        return 3
    if eps > x[m, MAX_C] or eps > x[m, SHORT_EPS] + _MAP_TOL:
        return 2
    if laws.code[m] == CHOU:
        return 1 if x[m, BETA1] * (1.0 - eps) ** 2 <= x[m, BETA2] else 0
    return 1 if _contraction_slack(laws, m, eps) else 0


def _contraction_slack(laws, m, eps):  # pragma: no cover - compiled
    """Whether a contraction law is ``slack`` at `eps`: no pressure up to ``p_max`` pulls."""
    return eps >= laws.prm[m, FREE_C] or surface(laws, m, eps, laws.prm[m, P_MAX])[0] <= 0.0


def pressure_threshold(laws, m, l, iterations):  # pragma: no cover - compiled
    """Lowest pressure at which muscle `m` pulls at length `l` (bisection).

    Zero for a pressure-affine law (Chou's, Tondu's) and where the muscle
    pulls at ``0+``; else the smallest pressure in ``[0, p_max]`` with
    tension, to ``p_max 2^-iterations``, on the side that pulls (as
    :func:`pamleg.planning.newton.pressure_thresholds`).

    Parameters
    ----------
    laws : LawSet
        The muscle set's laws.
    m : int
        The muscle.
    l : float, m
        Its length.
    iterations : int
        Bisection steps.

    Returns
    -------
    float, Pa
    """
    code = laws.code[m]
    if code == CHOU or code == TONDU:
        return 0.0
    pr = prepare_terms(laws, m, l)
    if prepared_force_terms(laws.P, laws.Q, pr, _TINY_P)[0] > 0.0:
        return 0.0
    lo, hi = 0.0, laws.prm[m, P_MAX]
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if prepared_force_terms(laws.P, laws.Q, pr, mid)[0] > 0.0:
            hi = mid
        else:
            lo = mid
    return hi


def map_root(P, Q, pr, p_max):  # pragma: no cover - compiled by compile_kernels
    """Where a measured map's surface, prepared at one contraction, crosses zero in pressure.

    At a fixed contraction the surface is, on each pressure cell ``[P_i, P_i+1]``,
    the cubic ``c(t) = v0 H00 + v1 H01 + m0 H10 + m1 H11``, ``t = (p - P_i) / h_p``
    (``v`` its knot values, ``m`` its knot slopes times ``h_p``).  The knot values
    grow with pressure (the map is monotone in it): a bisection over the knots
    finds the first cell whose right knot pulls, then safeguarded Newton steps
    on that cell's cubic its zero, with no table look-up per step.

    Parameters
    ----------
    P, Q : ndarray
        The map table, :attr:`LawSet.P` and :attr:`LawSet.Q`.
    pr : tuple of float
        :func:`prepare_contraction`'s numbers of a MAP muscle.
    p_max : float, Pa
        The muscle's largest pressure.

    Returns
    -------
    float, Pa
        The root in ``[P_0, p_max]``, or -1 where the knots bracket none there
        (outside the grid, or knots not ordered): then search otherwise.
    """
    j, nP = int(pr[3]), P.shape[0]
    w0, w1, w2, w3 = pr[4], pr[5], pr[6], pr[7]
    if _knot(Q, nP - 1, j, w0, w1, w2, w3) <= 0.0 or _knot(Q, 0, j, w0, w1, w2, w3) > 0.0:
        return -1.0
    lo, hi = 0, nP - 1  # knot lo does not pull, knot hi does
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if _knot(Q, mid, j, w0, w1, w2, w3) > 0.0:
            hi = mid
        else:
            lo = mid
    c = (_row(Q, lo, j, 0, w0, w1, w2, w3), _row(Q, lo, j, 1, w0, w1, w2, w3),
         _row(Q, lo, j, 2, w0, w1, w2, w3), _row(Q, lo, j, 3, w0, w1, w2, w3))
    a, b = 0.0, 1.0  # c(a) <= 0 < c(b)
    t = c[0] / (c[0] - c[1]) if c[0] < 0.0 else 0.0
    for _ in range(100):
        if c[0] >= 0.0:
            break
        bt = _basis(t)
        v = c[0] * bt[0] + c[1] * bt[1] + c[2] * bt[2] + c[3] * bt[3]
        dv = c[0] * bt[4] + c[1] * bt[5] + c[2] * bt[6] + c[3] * bt[7]
        if v > 0.0:
            b = t
        else:
            a = t
        q = t - v / dv if dv > 0.0 else 0.5 * (a + b)
        if not (a < q < b):
            q = 0.5 * (a + b)
        if abs(q - t) <= 1e-15 or b - a <= 1e-15:
            t = q
            break
        t = q
    p = P[lo] + t * (P[lo + 1] - P[lo])
    return p if p <= p_max else -1.0


def _knot(Q, i, j, w0, w1, w2, w3):  # pragma: no cover - compiled
    """The prepared map surface at pressure knot `i` (contraction cell `j`, weights `w`)."""
    last = i == Q.shape[0]
    return _row(Q, i - 1 if last else i, j, 1 if last else 0, w0, w1, w2, w3)


def _row(Q, i, j, a, w0, w1, w2, w3):  # pragma: no cover - compiled
    """Row `a` of cell ``(i, j)`` of the Hermite table against the contraction weights."""
    return Q[i, j, a, 0] * w0 + Q[i, j, a, 1] * w1 + Q[i, j, a, 2] * w2 + Q[i, j, a, 3] * w3

_state: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    base.jit_all(njit, globals(),
                 plain=("_cell", "_map_prepare", "pressure_threshold", "map_root",
                        "_contraction_terms", "_contraction_slack"),
                 inline=("_basis", "_knot", "_row", "_map_at", "prepare_contraction",
                         "prepared_surface", "surface", "chou_unit", "_chou_at", "chou_terms",
                         "force_terms", "_prepared_contraction", "prepare_terms",
                         "prepared_force_terms", "muscle_state"))
    return True


def compile_kernels() -> bool:
    """Replace this module's kernels by numba dispatchers, once.

    Returns
    -------
    bool
        True when numba is usable (then the functions of this module are
        compiled, and numba code of other modules may call them).
    """
    return base.compile_once(_state, _build)
