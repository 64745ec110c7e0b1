"""Parameter studies of Section 5.2 (Figs. 8-10) along the take-off.

The paper sweeps one parameter of the foot stiffness ellipse (``a``, ``b`` or
``theta_e``) with the other two held (``a = 0.15``, ``b = 0.09``,
``theta_e = pi/2``, from the leg's ``[study]`` table) and reads off the joint
stiffness of Eq. (22) along the take-off of Section 2; then it sweeps ``a`` at
fixed ratios ``a/b`` (Fig. 10).  pamleg computes the **full**
``K_q = J^T K_F J`` (ERRATA 6) at every take-off sample for every parameter
value (:func:`pamleg.ellipse.ellipse_to_joint_result`), so the coupling term
that Eq. (21) drops is reported beside the diagonal.

Feasible intervals
------------------
A parameter value is *feasible for a joint* under a criterion when, at every
sample of the take-off (:func:`pamleg.takeoff.plan_takeoff`), that joint's
stiffness ``K_q[j, j]`` lies inside the criterion's bounds; *feasible* (for
both joints) when it is feasible for the knee and for the hip.  Criteria:

``'exact'``
    The achievable range of the exact stiffness over the whole take-off and
    pressures ``0..p_max``, ``stiffness_range(leg).bounds(joint, 'exact')``.
``'paper'``
    The same for the paper's constant-arm form (Section 4's ranges, which the
    paper uses in Section 5.2).
``'posture'``
    Beyond the paper: the range the muscle can produce *at each sample's
    posture* over ``0..p_max`` (exact form, states ``ok`` only), so the
    requested stiffness is achievable at the instant it is needed.

The intervals are found by search, never typed: the worst normalised margin
over the take-off is evaluated on a vectorised grid of the sweep range, each
change of feasibility between grid points is refined by vectorised bisection,
and an interval that reaches an end of the sweep range is marked clipped.  An
interval narrower than the grid step may be missed; the step is reported.

Trends
------
The sign of ``dK/dparameter`` at the held point is computed per take-off
sample by a central difference of :func:`~pamleg.ellipse.ellipse_to_joint_result`;
a trend is ``'decreases'`` or ``'increases'`` only where it has that sign at
every sample, else ``'mixed'``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..ellipse import (
    Ellipse,
    axis_error,
    ellipse_from_axes,
    ellipse_to_joint_result,
    joint_to_ellipse,
    stiffness_error,
)
from ..errors import LegError
from ..leg import Leg, Study
from ..model.ranges import MAX_STUDY_SAMPLES, STUDY_GRID
from ..takeoff import StiffnessRange, TakeoffPlan, plan_takeoff, stiffness_range

__all__ = [
    "CRITERIA",
    "JOINTS",
    "Family",
    "Feasibility",
    "Interval",
    "Realisation",
    "RatioEffect",
    "Studies",
    "Sweep",
    "Trend",
    "families",
    "feasible_intervals",
    "ratio_effect",
    "realised_ellipse",
    "run_studies",
    "stiffness_bounds",
    "sweep",
    "trend",
]

#: Feasibility criteria, see the module docstring.
CRITERIA = ("exact", "paper", "posture")
#: Joints, in the order of ``K_q``'s rows.
JOINTS = ("knee", "hip")
_INDEX = {"knee": 0, "hip": 1}
_BISECTIONS = 48  # halves a grid step 48 times: ~1e-18 of the sweep range, below rounding


@dataclass(frozen=True)
class Family:
    """A one-parameter family of foot ellipses: one parameter swept, the others held.

    Attributes
    ----------
    key : str
        ``'a'``, ``'b'``, ``'theta_e'`` or ``'ratio<r>'`` (``a`` swept at ``a/b = r``).
    parameter : str
        The swept parameter, ``'a'``, ``'b'`` or ``'theta_e'``.
    label : str
        Axis label with unit.
    span : tuple of float
        Sweep range (m, or rad for ``theta_e``).
    held : tuple of float
        Held ``(a, b, theta_e)``, m, m, rad.
    ratio : float or None
        ``a/b`` of a ratio family.
    """

    key: str
    parameter: str
    label: str
    span: tuple[float, float]
    held: tuple[float, float, float]
    ratio: float | None = None

    @property
    def held_value(self) -> float:
        """The swept parameter's value at the held point (m or rad)."""
        return self.held[("a", "b", "theta_e").index(self.parameter)]

    def params(self, s: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """Ellipse parameters along the family.

        Parameters
        ----------
        s : array_like
            Values of the swept parameter (m, or rad for ``theta_e``).

        Returns
        -------
        a, b : ndarray, m
        theta_e : ndarray, rad
            All with the shape of `s`.
        """
        s = np.asarray(s, dtype=float)
        a, b, th = (np.full_like(s, v) for v in self.held)
        if self.parameter == "a":
            a = s
            if self.ratio is not None:
                b = s / self.ratio
        elif self.parameter == "b":
            b = s
        else:
            th = s
        return a, b, th


def families(leg: Leg) -> dict[str, Family]:
    """The families of Figs. 8-10 from the leg's ``[study]`` table.

    Parameters
    ----------
    leg : Leg
        Must have a ``[study]`` table.

    Returns
    -------
    dict of str to Family
        ``'a'``, ``'b'``, ``'theta_e'`` (Figs. 8, 9) and ``'ratio<r>'`` for
        each ratio of Fig. 10 (``a`` swept over ``a_range``, ``b = a / r``,
        ``theta_e`` held).
    """
    st: Study = leg.require("study")
    held = (st.a, st.b, st.theta_e)
    out = {
        "a": Family("a", "a", "a (m)", st.a_range, held),
        "b": Family("b", "b", "b (m)", st.b_range, held),
        "theta_e": Family("theta_e", "theta_e", "θe (deg)", st.theta_e_range, held),
    }
    for r in st.ratios:
        key = f"ratio{r:g}"
        out[key] = Family(key, "a", f"a (m), b = a/{r:g}", st.a_range, held, ratio=float(r))
    return out


def _joint_stiffness(leg: Leg, family: Family, s: NDArray, plan: TakeoffPlan) -> NDArray:
    """Full ``K_q`` (``s.shape + (n, 2, 2)``) along `family` at the take-off samples."""
    a, b, th = family.params(s)
    ex = (...,) + (None,)
    # K_q (..., n, 2, 2) = J^T K_F J, Eq. (21) in full (ERRATA 6)
    return ellipse_to_joint_result(leg, a[ex], b[ex], th[ex], plan.knee, plan.hip).K_q


@dataclass(frozen=True)
class Sweep:
    """Joint stiffness along a family, at every take-off sample.

    Attributes
    ----------
    family : Family
    values : ndarray, ``(m,)``
        Swept parameter (m or rad).
    K_q : ndarray, N m/rad, ``(m, n, 2, 2)``
        Full joint stiffness, value x take-off sample.
    t : ndarray, s, ``(n,)``
        Take-off times.
    """

    family: Family
    values: NDArray
    K_q: NDArray
    t: NDArray

    def stiffness(self, joint: str) -> NDArray:
        """Diagonal entry ``K_q[..., j, j]`` of one joint.

        Parameters
        ----------
        joint : str
            ``'knee'`` or ``'hip'``.

        Returns
        -------
        ndarray, N m/rad, ``(m, n)``
        """
        i = _INDEX[joint]
        return self.K_q[..., i, i]

    @property
    def coupling(self) -> NDArray:
        """``K_q[..., 0, 1]``, N m/rad, ``(m, n)``: the term Eq. (21) drops (ERRATA 6)."""
        return self.K_q[..., 0, 1]

    @property
    def coupling_ratio(self) -> NDArray:
        """``|K12| / sqrt(K11 K22)``, ``(m, n)``: 0 for a diagonal ``K_q``."""
        return np.abs(self.coupling) / np.sqrt(self.stiffness("knee") * self.stiffness("hip"))

    def envelope(self, quantity: str) -> tuple[NDArray, NDArray]:
        """Smallest and largest value over the take-off of each swept value.

        Parameters
        ----------
        quantity : str
            ``'knee'``, ``'hip'``, ``'coupling'`` or ``'coupling_ratio'``.

        Returns
        -------
        lo, hi : ndarray, ``(m,)``
            N m/rad (dimensionless for ``'coupling_ratio'``).
        """
        v = self.stiffness(quantity) if quantity in _INDEX else getattr(self, quantity)
        return v.min(axis=-1), v.max(axis=-1)


def sweep(leg: Leg, family: Family, values: ArrayLike | None = None,
          plan: TakeoffPlan | None = None, n: int = 201) -> Sweep:
    """Full joint stiffness along `family` over the take-off (Figs. 8-10).

    Parameters
    ----------
    leg : Leg
    family : Family
    values : array_like, optional
        Swept values (m, or rad); default `n` points over ``family.span``.
    plan : TakeoffPlan, optional
        Default :func:`pamleg.takeoff.plan_takeoff` of `leg`.
    n : int
        Number of default values.

    Returns
    -------
    Sweep
    """
    plan = plan_takeoff(leg) if plan is None else plan
    s = np.linspace(*family.span, n) if values is None else np.asarray(values, float)
    return Sweep(family, s, _joint_stiffness(leg, family, s, plan), plan.t)


# --------------------------------------------------------------------------- feasibility


def stiffness_bounds(rng: StiffnessRange) -> dict[str, dict[str, tuple[NDArray, NDArray]]]:
    """Lower and upper stiffness bounds per criterion and joint, at each take-off sample.

    Parameters
    ----------
    rng : StiffnessRange
        :func:`pamleg.takeoff.stiffness_range` of the leg and plan.

    Returns
    -------
    dict
        ``bounds[criterion][joint] = (lo, hi)``, each ``(n,)`` N m/rad: the
        constant take-off range for ``'exact'`` and ``'paper'``, the per-sample
        range over pressures (muscle ``ok``) for ``'posture'``.
    """
    n = rng.plan.t.size
    out: dict[str, dict[str, tuple[NDArray, NDArray]]] = {c: {} for c in CRITERIA}
    for joint in JOINTS:
        for form in ("exact", "paper"):
            lo, hi = rng.bounds(joint, form)
            out[form][joint] = (np.full(n, lo), np.full(n, hi))
        part = getattr(rng, joint)
        ok = part["state"] == 0  # (n, pressures)
        # A sample where the muscle is never ok has no range: NaN, which no
        # stiffness satisfies (computed without NumPy's All-NaN warning).
        some = ok.any(axis=1)
        lo = np.where(ok, part["exact"], np.inf).min(axis=1)
        hi = np.where(ok, part["exact"], -np.inf).max(axis=1)
        out["posture"][joint] = (np.where(some, lo, np.nan), np.where(some, hi, np.nan))
    return out


@dataclass(frozen=True)
class Interval:
    """A closed interval of a swept parameter (m, or rad for ``theta_e``).

    Attributes
    ----------
    lo, hi : float
    clipped_lo, clipped_hi : bool
        True where the interval reaches the end of the sweep range (the
        feasible set may extend beyond it).
    """

    lo: float
    hi: float
    clipped_lo: bool = False
    clipped_hi: bool = False

    def contains(self, value: float) -> bool:
        """True if ``lo <= value <= hi``.

        Parameters
        ----------
        value : float
            m, or rad for ``theta_e``.

        Returns
        -------
        bool
        """
        return self.lo <= value <= self.hi


@dataclass(frozen=True)
class Feasibility:
    """Feasible intervals of one family under one criterion.

    Attributes
    ----------
    family : Family
    criterion : str
        One of :data:`CRITERIA`.
    intervals : dict of str to tuple of Interval
        For ``'knee'``, ``'hip'`` and ``'both'``; empty where no value of the
        sweep range is feasible.
    grid_step : float
        Spacing of the search grid (m or rad).
    """

    family: Family
    criterion: str
    intervals: dict[str, tuple[Interval, ...]]
    grid_step: float

    def main(self, which: str = "both") -> Interval | None:
        """The interval holding the held value, else the one nearest to it, else None.

        Parameters
        ----------
        which : str
            ``'knee'``, ``'hip'`` or ``'both'``.

        Returns
        -------
        Interval or None
        """
        ivs = self.intervals[which]
        if not ivs:
            return None
        x = self.family.held_value
        return min(ivs, key=lambda iv: 0.0 if iv.contains(x) else min(abs(iv.lo - x),
                                                                       abs(iv.hi - x)))


def _margins(leg: Leg, family: Family, s: NDArray, plan: TakeoffPlan,
             bounds: dict[str, tuple[NDArray, NDArray]]) -> dict[str, NDArray]:
    """Worst normalised margin over the take-off, per joint and for both, shape of `s`.

    ``min_i min(K_i - lo_i, hi_i - K_i) / (hi_i - lo_i)``: non-negative exactly
    where every sample is inside the bounds.
    """
    K = _joint_stiffness(leg, family, s, plan)  # (..., n, 2, 2)
    out = {}
    for joint in JOINTS:
        lo, hi = bounds[joint]
        k = K[..., _INDEX[joint], _INDEX[joint]]
        out[joint] = (np.minimum(k - lo, hi - k) / (hi - lo)).min(axis=-1)
    out["both"] = np.minimum(out["knee"], out["hip"])
    return out


def feasible_intervals(leg: Leg, family: Family, criterion: str,
                       plan: TakeoffPlan | None = None, rng: StiffnessRange | None = None,
                       n_grid: int = 2001) -> Feasibility:
    """Search the values of `family`'s parameter that keep the joints in their bounds.

    See the module docstring for the definition.  A grid of `n_grid` values
    over the sweep range finds where feasibility changes; each change is then
    refined by bisection on the continuous worst margin, all at once.

    Parameters
    ----------
    leg : Leg
    family : Family
    criterion : str
        ``'exact'``, ``'paper'`` or ``'posture'``.
    plan : TakeoffPlan, optional
        Default :func:`pamleg.takeoff.plan_takeoff`.
    rng : StiffnessRange, optional
        Default :func:`pamleg.takeoff.stiffness_range` on `plan`.
    n_grid : int
        Search grid size (>= 3).

    Returns
    -------
    Feasibility
        Interval edges are inside the feasible set, within about
        ``grid_step / 2**48`` of the boundary.

    Raises
    ------
    ValueError
        On an unknown criterion.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    plan = plan_takeoff(leg) if plan is None else plan
    rng = stiffness_range(leg, plan) if rng is None else rng
    bounds = stiffness_bounds(rng)[criterion]
    grid = np.linspace(*family.span, max(int(n_grid), 3))
    margins = _margins(leg, family, grid, plan, bounds)
    which_all = tuple(margins)
    ok = {w: margins[w] >= 0.0 for w in which_all}
    # Edges: a change of feasibility between grid[i] and grid[i + 1], for every
    # `which` at once; `inside` is the feasible end of each edge's bracket.
    change = {w: np.flatnonzero(ok[w][1:] != ok[w][:-1]) for w in which_all}
    owner = np.concatenate([np.full(change[w].size, k) for k, w in enumerate(which_all)])
    idx = np.concatenate([change[w] for w in which_all]).astype(int)
    rising = np.concatenate([~ok[w][change[w]] for w in which_all])  # infeasible -> feasible
    inside = np.where(rising, grid[idx + 1], grid[idx])
    outside = np.where(rising, grid[idx], grid[idx + 1])
    if idx.size:
        for _ in range(_BISECTIONS):  # vectorised over all edges
            mid = 0.5 * (inside + outside)
            m = _margins(leg, family, mid, plan, bounds)
            good = np.choose(owner, [m[w] for w in which_all]) >= 0.0
            inside = np.where(good, mid, inside)
            outside = np.where(good, outside, mid)
    out: dict[str, tuple[Interval, ...]] = {}
    for k, w in enumerate(which_all):
        mine = owner == k
        starts = [(float(grid[0]), True)] if ok[w][0] else []
        ends = []
        for edge, up in zip(inside[mine], rising[mine], strict=True):
            (starts if up else ends).append((float(edge), False))
        if ok[w][-1]:
            ends.append((float(grid[-1]), True))
        out[w] = tuple(Interval(lo, hi, clo, chi)
                       for (lo, clo), (hi, chi) in zip(starts, ends, strict=True))
    return Feasibility(family, criterion, out, float(grid[1] - grid[0]))


# --------------------------------------------------------------------------- trends


@dataclass(frozen=True)
class Trend:
    """Sign of ``dK_joint / dparameter`` at the held point along the take-off.

    Attributes
    ----------
    family : Family
    joint : str
    derivative : ndarray, ``(n,)``
        ``dK/ds`` at each take-off sample, N m/rad per m (or per rad).
    relative : ndarray, ``(n,)``
        ``d ln K / d ln s``, dimensionless.
    tolerance : ndarray, ``(n,)``
        Rounding level of the central difference; a derivative within it is
        counted as flat (e.g. the hip at a sample with the foot straight
        below the hip, where ``J22 = -x = 0``).
    """

    family: Family
    joint: str
    derivative: NDArray
    relative: NDArray
    tolerance: NDArray

    @property
    def n_increase(self) -> int:
        """Samples where the stiffness rises with the parameter."""
        return int(np.count_nonzero(self.derivative > self.tolerance))

    @property
    def n_decrease(self) -> int:
        """Samples where the stiffness falls as the parameter rises."""
        return int(np.count_nonzero(self.derivative < -self.tolerance))

    @property
    def n_flat(self) -> int:
        """Samples where the derivative is zero to within rounding."""
        return int(self.derivative.size - self.n_increase - self.n_decrease)

    @property
    def direction(self) -> str:
        """``'increases'``/``'decreases'`` (nowhere the other way), ``'flat'`` or ``'mixed'``."""
        up, down = self.n_increase, self.n_decrease
        if up and not down:
            return "increases"
        if down and not up:
            return "decreases"
        return "mixed" if up else "flat"

    def describe(self) -> str:
        """Counts in words, e.g. ``'decreases at 199 of 201 samples, flat at 2'``.

        Returns
        -------
        str
        """
        n = self.derivative.size
        parts = [f"{verb} at {c} of {n} samples" for verb, c in
                 (("decreases", self.n_decrease), ("increases", self.n_increase)) if c]
        if self.n_flat:
            parts.append(f"flat at {self.n_flat}")
        return ", ".join(parts) if parts else f"flat at all {n} samples"


def trend(leg: Leg, family: Family, joint: str, plan: TakeoffPlan | None = None) -> Trend:
    """Trend of `joint`'s stiffness with `family`'s parameter at the held point.

    Central difference with a step of ``1e-6`` of the sweep range: the
    stiffness is smooth in the parameter, so the truncation error is far below
    the derivative except where it is zero to within rounding (then flat).

    Parameters
    ----------
    leg : Leg
    family : Family
    joint : str
        ``'knee'`` or ``'hip'``.
    plan : TakeoffPlan, optional

    Returns
    -------
    Trend
    """
    plan = plan_takeoff(leg) if plan is None else plan
    x = family.held_value
    h = 1e-6 * (family.span[1] - family.span[0])
    K = _joint_stiffness(leg, family, np.array([x - h, x, x + h]), plan)
    k = K[..., _INDEX[joint], _INDEX[joint]]  # (3, n)
    d = (k[2] - k[0]) / (2.0 * h)
    tol = 16.0 * np.finfo(float).eps * np.abs(k).max(axis=0) / h
    return Trend(family, joint, d, d * x / k[1], tol)


# --------------------------------------------------------------------------- a/b effect


@dataclass(frozen=True)
class RatioEffect:
    """Joint stiffness at the ratios of Fig. 10, one semi-axis held.

    Attributes
    ----------
    ratios : ndarray, ``(r,)``
    fixed_a, fixed_b : ndarray, N m/rad, ``(r, n, 2, 2)``
        ``K_q`` with ``a`` held and ``b = a / ratio``, and with ``b`` held and
        ``a = ratio b``, ``theta_e`` held, at each take-off sample.
    """

    ratios: NDArray
    fixed_a: NDArray
    fixed_b: NDArray

    def counts(self, which: str, joint: str) -> tuple[int, int, int]:
        """Take-off samples where `joint`'s stiffness rises, falls or neither with the ratio.

        Parameters
        ----------
        which : str
            ``'fixed_a'`` or ``'fixed_b'``.
        joint : str
            ``'knee'`` or ``'hip'``.

        Returns
        -------
        rise, fall, other : int
            Samples where it rises (falls) from each ratio to the next by more
            than ``1e-12`` relative, and the rest (flat or not monotone).
        """
        i = _INDEX[joint]
        k = getattr(self, which)[..., i, i]  # (r, n)
        d = np.diff(k, axis=0)
        tol = 1e-12 * np.abs(k).max(axis=0)
        rise = int(np.count_nonzero(np.all(d > tol, axis=0)))
        fall = int(np.count_nonzero(np.all(d < -tol, axis=0)))
        return rise, fall, k.shape[1] - rise - fall


def ratio_effect(leg: Leg, plan: TakeoffPlan | None = None) -> RatioEffect:
    """Joint stiffness at the ``[study]`` ratios with ``a`` or ``b`` held (Fig. 10's claim).

    Parameters
    ----------
    leg : Leg
    plan : TakeoffPlan, optional

    Returns
    -------
    RatioEffect
    """
    plan = plan_takeoff(leg) if plan is None else plan
    st: Study = leg.require("study")
    r = np.sort(np.asarray(st.ratios, float))[:, None]  # (r, 1)
    fa = ellipse_to_joint_result(leg, st.a, st.a / r, st.theta_e, plan.knee, plan.hip).K_q
    fb = ellipse_to_joint_result(leg, st.b * r, st.b, st.theta_e, plan.knee, plan.hip).K_q
    return RatioEffect(r[:, 0], fa, fb)


# --------------------------------------------------------------------------- ERRATA 6


@dataclass(frozen=True)
class Realisation:
    """A requested foot ellipse beside the one a diagonal ``K_q`` realises (ERRATA 6).

    Attributes
    ----------
    requested : Ellipse
        The ellipse asked for, Eq. (20).
    K_q : ndarray, N m/rad, ``(..., 2, 2)``
        Full ``J^T K_F J``.
    realised : Ellipse
        ``J^-T diag(K_q) J^-1``: what one mono-articular PAM per joint gives
        when it matches the diagonal and the coupling is dropped.
    """

    requested: Ellipse
    K_q: NDArray
    realised: Ellipse

    @property
    def error(self) -> NDArray:
        """Relative Frobenius error ``||K_F,real - K_F,req|| / ||K_F,req||``."""
        return stiffness_error(self.realised.K_F, self.requested.K_F)

    @property
    def angle_error(self) -> NDArray:
        """Angle between the requested and realised a-axes, rad, in ``[0, pi/2]``."""
        return axis_error(self.realised, self.requested)


def realised_ellipse(leg: Leg, a: ArrayLike, b: ArrayLike, theta_e: ArrayLike,
                     knee: ArrayLike, hip: ArrayLike) -> Realisation:
    """The ellipse a diagonal joint stiffness realises for a requested one (ERRATA 6).

    Parameters
    ----------
    leg : Leg
    a, b : array_like, m
        Requested semi-axes (Eq. 20).
    theta_e : array_like, rad
        Requested ellipse angle.
    knee, hip : array_like, rad
        Postures (regular).

    Returns
    -------
    Realisation
    """
    r = ellipse_to_joint_result(leg, a, b, theta_e, knee, hip)
    shape = r.K_q.shape[:-2]
    a, b, theta_e, kn, hp = (np.broadcast_to(np.asarray(v, float), shape)
                             for v in (a, b, theta_e, knee, hip))
    real = joint_to_ellipse(leg, r.k_knee, r.k_hip, kn, hp)
    return Realisation(ellipse_from_axes(a, b, theta_e), r.K_q, real)


# --------------------------------------------------------------------------- all studies


@dataclass(frozen=True)
class Studies:
    """Every Section 5.2 study of a leg, as the report uses them.

    Attributes
    ----------
    leg : Leg
    plan : TakeoffPlan
    range : StiffnessRange
    families : dict of str to Family
    sweeps : dict of str to Sweep
    feasibility : dict of (str, str) to Feasibility
        Keyed by ``(family key, criterion)``.
    trends : dict of (str, str) to Trend
        Keyed by ``(family key, joint)``.
    ratio : RatioEffect
    """

    leg: Leg
    plan: TakeoffPlan
    range: StiffnessRange
    families: dict[str, Family]
    sweeps: dict[str, Sweep]
    feasibility: dict[tuple[str, str], Feasibility]
    trends: dict[tuple[str, str], Trend]
    ratio: RatioEffect
    bounds: dict[str, dict[str, tuple[NDArray, NDArray]]] = field(repr=False)


def run_studies(leg: Leg, n_values: int = 201, n_grid: int = 2001,
                plan: TakeoffPlan | None = None) -> Studies:
    """Run the sweeps, feasibility searches and trends of Section 5.2.

    Parameters
    ----------
    leg : Leg
        Needs ``[takeoff]`` and ``[study]``.
    n_values : int
        Points per sweep (figures and CSV).
    n_grid : int
        Search grid of the feasibility intervals.
    plan : TakeoffPlan, optional

    Returns
    -------
    Studies

    Raises
    ------
    LegError
        If the take-off has more than ``MAX_STUDY_SAMPLES`` samples.
    """
    for name, size in (("n_values", n_values), ("n_grid", n_grid)):
        if not STUDY_GRID.contains(size):  # bounded work, docs/leg-file.md
            raise ValueError(f"{name} must lie in {STUDY_GRID}, got {size}")
    plan = plan_takeoff(leg) if plan is None else plan
    if plan.t.size > MAX_STUDY_SAMPLES:  # time and memory grow as n_grid x samples
        raise LegError(leg.source, "takeoff", "samples",
                       f"the Section 5.2 studies evaluate {n_grid} ellipses at every take-off "
                       f"sample: at most {MAX_STUDY_SAMPLES} samples for them "
                       f"(docs/leg-file.md), got {plan.t.size}")
    rng = stiffness_range(leg, plan)
    fams = families(leg)
    sweeps = {k: sweep(leg, f, plan=plan, n=n_values) for k, f in fams.items()}
    feas = {(k, c): feasible_intervals(leg, f, c, plan, rng, n_grid)
            for k, f in fams.items() for c in CRITERIA}
    trends = {(k, j): trend(leg, f, j, plan) for k, f in fams.items() for j in JOINTS}
    return Studies(leg, plan, rng, fams, sweeps, feas, trends, ratio_effect(leg, plan),
                   stiffness_bounds(rng))
