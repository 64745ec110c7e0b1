"""Candidates of a design search as a :class:`LegBatch` without reading each as a leg file.

:func:`pamleg.design.candidate_leg` validates a candidate as any leg file is
validated, then :func:`pamleg.motion.takeoff.plan_takeoff` plans its take-off: about
half a millisecond per candidate.  When a spec varies only numbers whose
checks are known here (:func:`fast_eligibility`), :func:`candidate_batch`
makes every check the reader and the take-off make that can depend on them,
vectorised across candidates, in the reader's order, and builds the batch of
the accepted ones directly:

* the range of each varied key (the reader's own :class:`Table` checks give
  the message of a refused one);
* the muscle paths over the joint-limit box (their extremes batched by
  :func:`pamleg.geometry._extremes.path_extremes`, the rules of
  :func:`pamleg.io.muscle_tables.path_faults`, the taut check through
  :func:`pamleg.core.chou_eq2.muscle_state`; a refused candidate's message from
  :func:`pamleg.io.muscle_tables.check_path_extremes`);
* each candidate's ``[takeoff]`` table where a take-off key varies (the
  reader's own :func:`pamleg.io.legfile.read_takeoff`);
* ``[mass]`` centres against the varied segment lengths;
* the take-off (:mod:`pamleg.design.fast_takeoff`): start and lift-off within
  reach and the motion space, each candidate's Eq. (1) path within reach,
  every sample within the joint limits (inverse kinematics of Eq. 10 over
  candidates x samples).

A refused candidate's reason is the line the reader or the take-off would
give, with the source ``<candidate N>``; ``tests/design/test_fastlegs.py``
checks verdicts, reasons and batches against the slow path.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.chou_eq2 import (
    MuscleState,
    beta_coefficients,
    free_contraction,
    muscle_state,
    piston_area,
)
from ..errors import LegError, PamlegError
from ..forcelaw import parameter
from ..geometry._extremes import LONGEST, SHORTEST, path_extremes
from ..geometry.paths import path_arrays
from ..io.leg_checks import check_mass
from ..io.legfile import leg_from_dict
from ..io.muscle_tables import (
    MAX_BRAID_DEG,
    attachment,
    check_path_extremes,
    never_taut,
    pam_parameters,
    path_faults,
    taut_lengths,
)
from ..io.tables import Table
from ..model import JOINTS, Attachment
from ..model import ranges as R
from ..model.design_space import DesignSpec
from ..model.leg import Leg, Segments
from ..planning.loads import ground_reaction
from .batch import LegBatch
from .candidates import rounded_rest_length
from .fast_takeoff import TAKEOFF_KEYS, check_takeoff, takeoff_tables, torque_needed

__all__ = ["FastBase", "base_leg", "candidate_batch", "fast_base", "fast_eligibility"]

_SEGMENTS = ("l1", "l2", "l3")
#: Candidates whose take-off torque is computed at once (its arrays stay in cache).
_TORQUE_ROWS = 128
_ENDS = ("origin", "insertion")
#: Chou's law keys of ``[pam]`` and a ``[[muscle]]`` the batched path varies, in the
#: reader's order, with their ranges.
_LAW_KEYS = {"alpha0_deg": R.ALPHA0_DEG, "p_max": R.P_MAX, "max_contraction": R.MAX_CONTRACTION}
_WHICH = ("segments.l1/l2/l3, muscle.NAME.l0, muscle.NAME.d0, muscle.NAME.p_max, "
          "muscle.NAME.alpha0_deg, muscle.NAME.max_contraction, the same three of [pam], "
          "muscle.NAME.origin.at, muscle.NAME.insertion.at, spring.JOINT.k and "
          "takeoff.KEY (not samples or centroid)")


@dataclass(frozen=True)
class _Base:
    """What every candidate of a spec shares, and where its varied numbers go."""

    leg: Leg
    body: NDArray           # (2, M) int
    local: NDArray          # (2, M, 2)
    seg: NDArray            # (3,)
    l0: NDArray             # (M,)
    d0: NDArray             # (M,)
    p_max: NDArray          # (M,)
    alpha0: NDArray         # (M,) rad
    max_contraction: NDArray  # (M,)
    inherits: dict[str, NDArray]  # key -> (M,) bool: the muscle takes [pam]'s key
    defaults: tuple[dict[str, Any], ...]  # [pam]'s then each muscle's law keys (the reader's)
    spring_k: NDArray       # (S,)
    kinds: tuple[tuple[Any, ...], ...]  # per variable: ('seg', j) ('l0', m) ('d0', m)
    #                   ('p_max', m) ('p_max', None) for [pam]'s ('at', end, m, comp) ('k', s)
    #                   ('takeoff', key, comp or None), (key, m or None) for a _LAW_KEYS key
    takeoff: dict[str, Any]  # the base document's [takeoff] table


def _base(spec: DesignSpec) -> tuple[_Base | None, str | None]:
    data = spec.base_data
    if "muscle" not in data:
        return None, "the base leg has no [[muscle]] tables (the [knee]/[hip] layout)"
    if "takeoff" not in data:
        return None, "the base leg has no [takeoff] table"
    try:
        leg = leg_from_dict(data, f"<{spec.base} leg>", spec.base_dir)
    except PamlegError as exc:
        return None, f"the base leg is refused: {exc}"
    if any(m.law != "chou" for m in leg.muscles):
        return None, "not every muscle follows Chou's law"
    kinds = []
    for v in spec.variables:
        loc = v.location
        kind: tuple[Any, ...] | None = None
        if len(loc) == 2 and loc[0] == "segments" and loc[1] in _SEGMENTS:
            kind = ("seg", _SEGMENTS.index(loc[1]))
        elif loc[0] == "muscle" and len(loc) == 3 and loc[2] in ("l0", "d0", *_LAW_KEYS):
            kind = (loc[2], loc[1])
        elif len(loc) == 2 and loc[0] == "pam" and loc[1] in _LAW_KEYS:
            kind = (loc[1], None)
        elif (loc[0] == "muscle" and len(loc) == 5 and loc[2] in _ENDS and loc[3] == "at"):
            kind = ("at", _ENDS.index(loc[2]), loc[1], loc[4])
        elif loc[0] == "spring" and len(loc) == 3 and loc[2] == "k":
            kind = ("k", loc[1])
        elif loc[0] == "takeoff" and len(loc) in (2, 3) and loc[1] in TAKEOFF_KEYS:
            kind = ("takeoff", loc[1], loc[2] if len(loc) == 3 else None)
        if kind is None:
            return None, (f'[vary] "{v.path}": the fast path varies only {_WHICH}')
        kinds.append(kind)
    if (any(k[0] == "p_max" for k in kinds) and leg.pneumatics is not None
            and leg.pneumatics.model == "valve"):
        ok = all(float(leg.pneumatics.supply) >= v.hi for v in spec.variables
                 if v.location[-1] == "p_max")
        if not ok:  # the valve's supply against p_max: the reader's check, not batched here
            return None, ("[vary] a p_max range reaches above the base leg's [pneumatics] "
                          "supply")
    if (any(k[:2] == ("takeoff", "duration") for k in kinds) and spec.plan.a is None
            and leg.plan is not None):
        return None, ("[vary] takeoff.duration with the base leg's [plan] schedule (its times "
                      "are checked against each duration when planned, not batched here)")
    g = path_arrays(leg.muscles, leg.segments.l2)
    s = leg.segments
    return _Base(leg=leg, body=g.body.copy(), local=g.local.copy(),
                 seg=np.array([s.l1, s.l2, s.l3]), l0=parameter(leg.muscles, "l0"),
                 d0=parameter(leg.muscles, "d0"), p_max=parameter(leg.muscles, "p_max"),
                 alpha0=parameter(leg.muscles, "alpha0"),
                 max_contraction=parameter(leg.muscles, "max_contraction"),
                 inherits={k: np.array([k not in m for m in data["muscle"]]) for k in _LAW_KEYS},
                 defaults=tuple(_law_defaults(x) for x in (leg.pam, *leg.muscles)),
                 spring_k=np.array([sp.k for sp in leg.springs], float),
                 kinds=tuple(kinds), takeoff=dict(data["takeoff"])), None


def base_leg(spec: DesignSpec) -> Leg:
    """The spec's base leg, read as a leg file is.

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    Leg

    Raises
    ------
    PamlegError
        The base leg is refused (a spec read by :func:`pamleg.io.designspec.load_spec`
        never has such a base).
    """
    return leg_from_dict(spec.base_data, f"<{spec.base} leg>", spec.base_dir)


def fast_eligibility(spec: DesignSpec) -> str | None:
    """Whether :func:`candidate_batch` applies to `spec`, and why not if not.

    It applies when the base leg has ``[[muscle]]`` tables, all on Chou's
    law, and a ``[takeoff]`` table, the base leg itself passes the reader,
    and the spec varies only ``segments.l1/l2/l3``, ``muscle.NAME.l0``,
    ``muscle.NAME.d0``, Chou's law keys ``muscle.NAME.p_max``,
    ``muscle.NAME.alpha0_deg``, ``muscle.NAME.max_contraction`` and the same keys
    of ``[pam]`` (for the muscles that give none of their own; every ``p_max``
    range at most a valve's ``[pneumatics] supply``), ``muscle.NAME.origin.at``,
    ``muscle.NAME.insertion.at`` (components), ``spring.JOINT.k`` and the
    ``[takeoff]`` keys of :data:`pamleg.design.fast_takeoff.TAKEOFF_KEYS` (every key
    but ``samples`` and ``centroid``; ``duration`` only with a constant ellipse, not
    the base leg's ``[plan]`` schedule).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    str or None
        None when the fast path applies, else one line saying why not.
    """
    return _base(spec)[1]


#: What every candidate of a spec shares on the batched path (:func:`fast_base`).
FastBase = _Base


def fast_base(spec: DesignSpec) -> tuple[FastBase | None, str | None]:
    """The spec's base leg read once, with what the batched path shares (or why it cannot).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    base : FastBase or None
        None when the batched path does not apply; ``base.leg`` is :func:`base_leg`.
    why : str or None
        None when it applies, else :func:`fast_eligibility`'s line.
    """
    return _base(spec)


def _bad(values: NDArray, *, positive: bool = False, nonnegative: bool = False,
         within: R.Range) -> NDArray:
    """Where the reader's :meth:`Table.number` refuses a value (same conditions)."""
    bad = ~((within.lo <= values) & ((values < within.hi) if within.hi_open
                                     else (values <= within.hi)))
    if positive:
        bad |= values <= 0.0
    if nonnegative:
        bad |= values < 0.0
    return bad | ~np.isfinite(values)


def _reason(check: Any) -> str | None:
    """The reader's message for one value, or None if the reader accepts it."""
    try:
        check()
    except PamlegError as exc:
        return str(exc)
    return None


class _Candidates:
    """The varied numbers of every candidate, ``(C, ...)``, and the verdicts so far.

    Each check stage refuses candidates through :meth:`refuse`, in the reader's order:
    a candidate keeps the first reason it is given.
    """

    def __init__(self, base: _Base, X: NDArray, index: NDArray):
        C = X.shape[0]
        self.seg = np.repeat(base.seg[None], C, 0)              # (C, 3)
        self.local = np.repeat(base.local[None], C, 0)          # (C, 2, M, 2)
        self.l0 = np.repeat(base.l0[None], C, 0)                # (C, M)
        self.d0 = np.repeat(base.d0[None], C, 0)                # (C, M)
        self.p_max = np.repeat(base.p_max[None], C, 0)          # (C, M)
        self.alpha0 = np.repeat(base.alpha0[None], C, 0)        # (C, M), rad
        self.maxc = np.repeat(base.max_contraction[None], C, 0)  # (C, M)
        self.law: dict[tuple[str, Any], NDArray] = {}           # (key, m or None) -> (C,)
        self.spring_k = np.repeat(base.spring_k[None], C, 0)    # (C, S)
        self.takeoff: dict[tuple[str, Any], NDArray] = {}       # (key, comp) -> (C,)
        self.takeoffs: list[Any] | None = None                  # each one's Takeoff
        for col, kind in enumerate(base.kinds):
            x = X[:, col]
            if kind[0] == "seg":
                self.seg[:, kind[1]] = x
            elif kind[0] == "l0":
                self.l0[:, kind[1]] = x
            elif kind[0] == "d0":
                self.d0[:, kind[1]] = x
            elif kind[0] in _LAW_KEYS:  # as written; [pam]'s also its inheritors'
                self.law[kind] = x
                arr, value = {"p_max": (self.p_max, x), "alpha0_deg": (self.alpha0, np.radians(x)),
                              "max_contraction": (self.maxc, x)}[kind[0]]
                arr[:, base.inherits[kind[0]] if kind[1] is None else kind[1]] = (
                    value[:, None] if kind[1] is None else value)
            elif kind[0] == "at":
                self.local[:, kind[1], kind[2], kind[3]] = x
            elif kind[0] == "takeoff":
                self.takeoff[kind[1:]] = x
            else:
                self.spring_k[:, kind[1]] = x
        self.reasons = [""] * C
        self.alive = np.ones(C, bool)
        self.sources = [f"<candidate {n}>" for n in index]

    def refuse(self, bad: NDArray, message: Any) -> None:
        """Refuse the live candidates where `bad` holds and ``message(c)`` gives a line."""
        for c in np.flatnonzero(bad & self.alive):
            text = message(int(c))
            if text is not None:
                self.reasons[c] = text
                self.alive[c] = False


def candidate_batch(spec: DesignSpec, X: ArrayLike, index: ArrayLike, *,
                    base: FastBase | None = None, torque: bool = True
                    ) -> tuple[LegBatch | None, NDArray, list[str]]:
    """Check candidates as the leg reader and the take-off would, and batch the accepted ones.

    Parameters
    ----------
    spec : DesignSpec
        One :func:`fast_eligibility` accepts.
    X : array_like, ``(C, D)``
        Samples (:func:`pamleg.design.sample_parameters`), columns in spec order.
    index : array_like of int, ``(C,)``
        Each candidate's index in the run (its label ``<candidate N>``).
    base : FastBase, optional, keyword-only
        :func:`fast_base` of `spec`, read once per run (default: read here).
    torque : bool, keyword-only
        Compute ``torque_needed`` (default); False leaves it None (a spec that
        does not plan with torque).

    Returns
    -------
    batch : LegBatch or None
        The accepted candidates in order (None if there are none); equal to
        :func:`pamleg.design.batch.leg_batch_from_legs` of their legs and take-offs.
    ok : ndarray of bool, ``(C,)``
        Accepted by the reader and by :func:`pamleg.motion.takeoff.plan_takeoff`.
    reasons : list of str, ``(C,)``
        The reader's or the take-off's line for a refused candidate, ``''`` otherwise.

    Raises
    ------
    ValueError
        If the fast path does not apply to `spec` (the reason), or `X` or
        `index` has the wrong shape.
    """
    base, why = _base(spec) if base is None else (base, None)
    if base is None:
        raise ValueError(f"the fast path does not apply: {why}")
    X = np.asarray(X, float)
    index = np.asarray(index, dtype=np.int64).reshape(-1)
    C = X.shape[0] if X.ndim == 2 else -1
    if X.ndim != 2 or X.shape[1] != len(spec.variables) or index.shape != (C,):
        raise ValueError(f"X is (C, {len(spec.variables)}) and index (C,); got {X.shape} "
                         f"and {index.shape}")
    cand = _Candidates(base, X, index)
    _check_tables(cand, base)
    _check_paths(cand, base, spec.rest_lengths)
    _check_mass(cand, base.leg)
    # one take-off for every candidate
    shared = not any(k[0] in ("seg", "takeoff") for k in base.kinds)
    t, knee, hip, vel, acc = check_takeoff(cand, base.leg, shared, cand.takeoffs)
    ok = cand.alive.copy()
    keep = np.flatnonzero(ok)
    if keep.size == 0:
        return None, ok, cand.reasons
    return (_batch(cand, base, keep, t, knee, hip, (vel, acc), torque=torque, shared=shared),
            ok, cand.reasons)


def _check_tables(cand: _Candidates, base: _Base) -> None:
    """1. The reader's tables, in its order: [segments], each [[muscle]], each [[spring]]."""
    leg, seg, local, src = base.leg, cand.seg, cand.local, cand.sources
    varied = set(base.kinds)
    for j, key in enumerate(_SEGMENTS):
        if ("seg", j) in varied:
            cand.refuse(_bad(seg[:, j], positive=True, within=R.LENGTH),
                        lambda c, j=j, key=key: _reason(lambda: Table(
                            src[c], "segments", {key: float(seg[c, j])}).number(
                                key, positive=True, within=R.LENGTH)))
    for key in _LAW_KEYS:  # [pam], read after the required tables, in the reader's order
        _law_key(cand, (key, None), "pam", base.defaults[0])
    if cand.takeoff:  # [takeoff], read after [pam] and before the muscles
        cand.takeoffs = takeoff_tables(cand, base.takeoff, cand.takeoff)
    tables = _tables(leg)
    for m, mu in enumerate(leg.muscles):
        for end, name in enumerate(_ENDS):
            if any(k[0] == "at" and k[1] == end and k[2] == m for k in base.kinds):
                body = (mu.origin, mu.insertion)[end].body
                cand.refuse(np.any(_bad(local[:, end, m, :], within=R.ATTACHMENT), axis=-1),
                            lambda c, end=end, m=m, name=name, body=body: _reason(
                                lambda: attachment(Table(src[c], tables[m], {name: {
                                    "body": body, "at": [float(v) for v in local[c, end, m]]}}),
                                    name)))
        for key, arr, rng in (("l0", cand.l0, R.LENGTH), ("d0", cand.d0, R.DIAMETER)):
            if (key, m) in varied:
                cand.refuse(_bad(arr[:, m], positive=True, within=rng),
                            lambda c, key=key, arr=arr, m=m, rng=rng: _reason(lambda: Table(
                                src[c], tables[m], {key: float(arr[c, m])}).number(
                                    key, positive=True, within=rng)))
        for key in _LAW_KEYS:
            _law_key(cand, (key, m), tables[m], base.defaults[m + 1])
    for s in range(len(leg.springs)):
        if ("k", s) in varied:
            cand.refuse(_bad(cand.spring_k[:, s], nonnegative=True, within=R.SPRING_K),
                        lambda c, s=s: _reason(lambda: Table(
                            src[c], f"spring[{s + 1}]", {"k": float(cand.spring_k[c, s])}
                        ).number("k", nonnegative=True, within=R.SPRING_K)))


def _law_defaults(x: Any) -> dict[str, Any]:
    """A ``[pam]`` table's or a muscle's law keys as the reader's defaults (all of them)."""
    if x is None:
        return {}
    return {k: getattr(x, k) for k in ("d0", "alpha0", "p_max", "max_contraction", "law",
                                       "law_params")}


def _law_key(cand: _Candidates, kind: tuple[str, Any], table: str, defaults: dict[str, Any]
             ) -> None:
    """Refuse the candidates whose varied law key `kind` the reader refuses in `table`.

    The reader's own :func:`pamleg.io.muscle_tables.pam_parameters` gives the line (the
    other keys from `defaults`); the mask only preselects (a superset of) the refused.
    """
    values = cand.law.get(kind)
    if values is None:
        return
    key = kind[0]
    bad = _bad(values, positive=True, within=_LAW_KEYS[key])
    if key != "p_max":  # at or above 54.7 deg, and a contraction below 1
        bad |= values >= (MAX_BRAID_DEG if key == "alpha0_deg" else 1.0)
    src = cand.sources
    cand.refuse(bad, lambda c: _reason(lambda: pam_parameters(
        Table(src[c], table, {key: float(values[c])}), defaults)))


def _tables(leg: Leg) -> list[str]:
    """Each muscle's table as the reader names it in a message."""
    return [f"muscle[{m + 1}] {mu.name}" for m, mu in enumerate(leg.muscles)]


def _check_paths(cand: _Candidates, base: _Base, rest_lengths: str) -> None:
    """2. The muscle paths over the box of joint limits (check_muscle_paths).

    With ``rest_lengths = "longest"`` the rest lengths of the muscles the spec does not
    vary follow their paths' longest length (in ``cand.l0``).
    """
    leg, seg, local, l0, src = base.leg, cand.seg, cand.local, cand.l0, cand.sources
    live = np.flatnonzero(cand.alive)
    if not live.size:
        return
    C, M = len(src), len(leg.muscles)
    limits = np.array([leg.limits.knee, leg.limits.hip])
    # the paths follow the attachment points and the thigh: with neither varied, every
    # candidate has the base leg's paths, found once
    same = not any(k[0] == "at" or k == ("seg", 1) for k in base.kinds)
    rows = live[:1] if same else live
    value, where = path_extremes(base.body, local[rows], seg[rows, 1],
                                 np.repeat(limits[None], rows.size, 0))
    if same:
        value = np.repeat(value, live.size, 0)
        where = np.repeat(where, live.size, 0)
    if rest_lengths == "longest":  # the free muscles' l0 follow their points
        free = [m for m in range(M) if ("l0", m) not in base.kinds]
        l0[np.ix_(live, free)] = rounded_rest_length(value[:, free, LONGEST])
    alpha0, maxc = cand.alpha0[live], cand.maxc[live]
    over, meet, axis = path_faults(value, l0[live])
    # check_taut_somewhere: ok at one of its lengths, tried from the longest down
    lengths = taut_lengths(value[..., SHORTEST], value[..., LONGEST])
    states = muscle_state(lengths, np.zeros_like(lengths), l0[live], alpha0,
                          cand.p_max[live], maxc)
    slack = ~np.any(states == MuscleState.OK, axis=0)
    geometric = over | meet | axis
    fault = geometric | slack                                 # (live, M)
    bad = np.zeros(C, bool)
    bad[live] = fault.any(axis=1)
    row = np.full(C, -1)
    row[live] = np.arange(live.size)
    pull = np.minimum(maxc, free_contraction(alpha0))
    tables = _tables(leg)

    def path_message(c: int) -> str | None:
        r = row[c]
        m = int(np.argmax(fault[r]))
        longest, shortest = float(value[r, m, LONGEST]), float(value[r, m, SHORTEST])
        if not geometric[r, m]:
            return str(never_taut(src[c], tables[m], float(l0[c, m]), shortest,
                                  longest, int(states[0, r, m]), float(pull[r, m])))
        try:
            check_path_extremes(src[c], tables[m], _muscle(leg, m, cand, c),
                                float(seg[c, 1]), value[r, m], where[r, m])
        except LegError as exc:
            return str(exc)
        raise AssertionError("a path fault the reader does not see")  # pragma: no cover

    cand.refuse(bad, path_message)


def _check_mass(cand: _Candidates, leg: Leg) -> None:
    """3. [mass] centres on their segments."""
    mass, seg = leg.mass, cand.seg
    if mass is None:
        return
    bad = np.zeros(len(cand.sources), bool)
    if mass.thigh_com is not None:
        bad |= mass.thigh_com > seg[:, 1]
    if mass.shank_com is not None:
        bad |= mass.shank_com > seg[:, 0]
    cand.refuse(bad, lambda c: _reason(lambda: check_mass(
        cand.sources[c], mass, leg.body, Segments(*(float(v) for v in seg[c])))))


def _batch(cand: _Candidates, base: _Base, keep: NDArray, t: NDArray, knee: NDArray,
           hip: NDArray, motion: tuple[NDArray, NDArray], *, torque: bool, shared: bool
           ) -> LegBatch:
    """The accepted candidates `keep` as one :class:`LegBatch` (`t` ``(R, T)``, `motion`:
    the centroid's velocity and acceleration ``(R, T, 2)``, one row for every candidate
    or one each; `torque`: with ``torque_needed``, of one candidate where the take-off
    is `shared`)."""
    leg, seg = base.leg, cand.seg
    k_sum, rest_sum = np.zeros((keep.size, 2)), np.zeros((keep.size, 2))
    for s, sp in enumerate(leg.springs):
        j = JOINTS.index(sp.joint)
        k = cand.spring_k[keep, s]
        k_sum[:, j] += k
        rest_sum[:, j] += k * sp.rest
    beta1, beta2 = beta_coefficients(cand.alpha0[keep])
    body_tab = leg.body
    vel, acc = motion
    own = t.shape[0] > 1  # each candidate its own take-off motion

    def rows_of(a: NDArray, r: NDArray) -> NDArray:
        return a[r] if own else a[0]

    times = rows_of(t, keep)
    if own and np.all(times == times[:1]):  # one duration: the times are shared
        times = times[0]
    force = (None if body_tab is None
             else ground_reaction(SimpleNamespace(acceleration=rows_of(acc, keep)), body_tab))
    tau = None
    if body_tab is not None and torque:
        rows = keep[:1] if shared else keep
        tau = np.concatenate([  # in cache-sized pieces: the same numbers, faster
            torque_needed(leg, seg[r], knee[r], hip[r], rows_of(vel, r), rows_of(acc, r))
            for r in np.array_split(rows, max(1, rows.size // _TORQUE_ROWS))])
        tau = np.repeat(tau, keep.size, 0) if shared else tau
    return LegBatch(
        names=leg.muscle_names, law="chou", body=base.body.copy(),
        local=cand.local[keep], l1=seg[keep, 0].copy(), l2=seg[keep, 1].copy(),
        l3=seg[keep, 2].copy(), l0=cand.l0[keep], area=piston_area(cand.d0[keep]),
        beta1=np.asarray(beta1, float), beta2=np.asarray(beta2, float),
        p_max=cand.p_max[keep], max_contraction=cand.maxc[keep],
        spring_k=k_sum, spring_rest_torque=rest_sum, t=np.array(times, float),
        knee=knee[keep], hip=hip[keep], force=force, torque_needed=tau)


def _muscle(leg: Leg, m: int, cand: _Candidates, c: int) -> Any:
    """The base leg's muscle `m` with candidate `c`'s attachments, rest length and law keys."""
    mu = leg.muscles[m]
    ends = [Attachment(e.body, float(cand.local[c, k, m, 0]), float(cand.local[c, k, m, 1]))
            for k, e in enumerate((mu.origin, mu.insertion))]
    return dataclasses.replace(mu, origin=ends[0], insertion=ends[1], l0=float(cand.l0[c, m]),
                               d0=float(cand.d0[c, m]), alpha0=float(cand.alpha0[c, m]),
                               p_max=float(cand.p_max[c, m]),
                               max_contraction=float(cand.maxc[c, m]))
