"""The ``[[muscle]]`` and ``[[spring]]`` tables, and the legacy ``[knee]``/``[hip]`` sugar.

A leg file describes its muscles either as an array of ``[[muscle]]`` tables
with ``[[spring]]`` tables, or in the paper's layout of one ``[knee]`` and one
``[hip]`` table, which means two mono-articular muscles named ``knee`` and
``hip`` and two springs (:func:`legacy_muscles`).  Frames:
:mod:`pamleg.model.muscles`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.chou_eq2 import STRETCH_TOLERANCE, MuscleState, state_names
from ..errors import ForceDataError, LegError
from ..forcelaw import LAWS
from ..geometry._extremes import CLOSEST, LONGEST, SHORTEST, path_extremes
from ..geometry.paths import attachment_points, path_arrays
from ..model import BODIES, JOINTS, Attachment, LawParams, Muscle, Spring
from ..model import ranges as R
from .forcemap_file import force_map_from_data, read_force_data
from .tables import Table

__all__ = ["AXIS_CLEARANCE", "MAX_BRAID_DEG", "attachment", "check_muscle_paths",
           "check_no_tension_when_stretched", "check_path_extremes", "check_taut_somewhere",
           "never_taut", "pam_parameters", "path_faults", "taut_lengths",
           "legacy_muscles", "read_muscles", "read_springs"]

MAX_BRAID_DEG = 54.7  # at or above arctan(sqrt 2) the muscle cannot contract

#: A muscle path may pass no closer than this to the axis of a joint it spans
#: (m): a straight PAM cannot run through the joint's axle, and within 1 mm
#: its moment arm about that joint changes sign.
AXIS_CLEARANCE = 1e-3

_NAME = re.compile(r"^[A-Za-z0-9_-]+$")
_PAM_KEYS = ("d0", "alpha0_deg", "p_max", "max_contraction")


def pam_parameters(t: Table, defaults: Mapping[str, Any] | None) -> dict[str, Any]:
    """``d0``, ``alpha0`` (rad), ``p_max``, ``max_contraction``, ``law``, ``law_params``.

    Each from `t`, else from `defaults`; the law's own keys are inherited only
    by a muscle of the same law as ``[pam]``.

    Parameters
    ----------
    t : Table
        A ``[pam]`` or ``[[muscle]]`` table.
    defaults : mapping or None
        Values (``alpha0`` in rad) for keys the table does not give; None: all required.

    Returns
    -------
    dict
    """
    d = defaults or {}

    def get(key: str, attr: str, **kw: Any) -> float:
        if key not in t.data and attr in d:
            t.used.add(key)
            return d[attr]
        if key not in t.data:
            raise t.fail(key, "missing" if defaults is None
                         else "missing (and no [pam] table gives a default)")
        return t.number(key, **kw)

    d0 = get("d0", "d0", positive=True, within=R.DIAMETER)
    if "alpha0_deg" in t.data or "alpha0" not in d:
        alpha0_deg = get("alpha0_deg", "alpha0_deg", positive=True)
        if alpha0_deg >= MAX_BRAID_DEG:
            raise t.fail("alpha0_deg", f"braid angle {alpha0_deg:g} deg is at or above 54.7 "
                         "deg (arctan sqrt 2): the muscle cannot contract")
        t.check_range("alpha0_deg", alpha0_deg, R.ALPHA0_DEG)
        alpha0 = math.radians(alpha0_deg)
    else:
        t.used.add("alpha0_deg")
        alpha0 = d["alpha0"]
    out: dict[str, Any] = {
        "d0": d0, "alpha0": alpha0,
        "p_max": get("p_max", "p_max", positive=True, within=R.P_MAX),
        "max_contraction": get("max_contraction", "max_contraction", positive=True,
                               below=1.0, within=R.MAX_CONTRACTION)}
    out["law"], out["law_params"] = _law(t, d, out)
    return out


def _law(t: Table, defaults: Mapping[str, Any], common: Mapping[str, Any]
         ) -> tuple[str, LawParams]:
    """The table's ``law`` and that law's own keys (docs/force-laws.md), else `defaults`'."""
    default_law = defaults.get("law", "chou")
    law_name = t.string("law", default_law, choices=tuple(LAWS))
    law = LAWS[law_name]
    inherited = defaults.get("law_params", LawParams()) if law_name == default_law else LawParams()
    params: dict[str, Any] = {}
    for spec in law.parameters:
        if spec.key in t.data or spec.key not in inherited:
            if spec.key not in t.data:
                raise t.fail(spec.key, f"missing (law {law_name!r} needs {spec.key}, "
                             f"{spec.unit}: {spec.doc})")
            params[spec.key] = t.number(spec.key, within=spec.within)
        else:
            params[spec.key] = inherited[spec.key]
    if law_name == "map":
        params["map"] = _force_map(t, inherited)
        if common["p_max"] > params["map"].p_max * (1 + 1e-12):
            raise t.fail("p_max", f"{common['p_max']:g} Pa is above the highest pressure the "
                         f"map measured ({params['map'].p_max:g} Pa); the map law does not "
                         "extrapolate in pressure")
    lp = LawParams(params)
    if law_name == "sarosi":
        _check_no_tension_at_zero_pressure(t, law, lp, common)
    return law_name, lp


def _force_map(t: Table, inherited: Mapping[str, Any]):  # noqa: ANN202 - ForceMap
    """The ``map`` CSV (relative to the leg file) and its ``map_rest_length``."""
    if "map" not in t.data and "map" in inherited:
        if "map_rest_length" in t.data:
            raise t.fail("map_rest_length", "give it with the map it belongs to (this table "
                         "uses [pam]'s map)")
        return inherited["map"]
    name = t.string("map")
    rest = t.optional_number("map_rest_length", positive=True, within=R.LENGTH)
    path = Path(name)
    if not path.is_absolute() and t.base_dir is not None:
        path = t.base_dir / path
    try:
        return force_map_from_data(read_force_data(path), rest, source=name)
    except ForceDataError as exc:
        raise t.fail("map", str(exc)) from None


def _check_no_tension_at_zero_pressure(t: Table, law: Any, lp: LawParams,
                                       common: Mapping[str, Any]) -> None:
    """Sárosi's ``b exp(c eps) + f`` must be <= 0 from rest length to ``max_contraction``.

    The stretched side (``eps < 0``) is checked once the muscle's path is known,
    over the stretch it reaches (:func:`check_no_tension_when_stretched`).
    """
    peak = _tension_at_zero_pressure(law, _Probe(lp, common), 0.0, common["max_contraction"])
    if peak is not None:
        S, eps = peak
        raise t.fail("f", f"the law gives {S:.3g} N of tension at zero pressure (b exp(c "
                     f"eps) + f > 0 at contraction {eps:.3g}); a muscle gives none "
                     "without pressure")


def _tension_at_zero_pressure(law: Any, muscle: Any, lo: float, hi: float
                              ) -> tuple[float, float] | None:
    """The largest ``S(eps, 0)`` of `law` on ``[lo, hi]`` and where, if it is tension."""
    eps = np.linspace(lo, hi, 201)[:, None]
    S = law.surface(eps, np.zeros_like(eps), [muscle])[0][:, 0]
    i = int(np.argmax(S))
    return (float(S[i]), float(eps[i, 0])) if S[i] > 1e-9 else None


def check_no_tension_when_stretched(source: str, table: str, muscle: Muscle,
                                    longest: float) -> None:
    """A law must give no tension at zero pressure over the stretch the muscle reaches.

    A law fitted to measured data (Sárosi's) is checked from rest length to
    ``max_contraction`` when the leg is read; where the muscle is found
    longer than ``l0`` over the joint limits, its law must give no tension at
    0 Pa there too (else the tension would jump as the pressure leaves 0).

    Parameters
    ----------
    source : str
    table : str
        Table for the message.
    muscle : Muscle
    longest : float, m
        The muscle's longest length over the joint limits.

    Raises
    ------
    LegError
        Naming `table` and ``l0``.
    """
    law = LAWS[muscle.law]
    stretch = (muscle.l0 - longest) / muscle.l0
    if stretch >= 0.0 or not hasattr(law, "surface"):
        return
    peak = _tension_at_zero_pressure(law, muscle, max(stretch, -STRETCH_TOLERANCE), 0.0)
    if peak is not None:
        S, eps = peak
        raise LegError(source, table, "l0",
                       f"the muscle is stretched to {longest:.4g} m over the joint limits "
                       f"(contraction {eps:.3g}), where its {muscle.law} law gives "
                       f"{S:.3g} N of tension at zero pressure; a muscle gives none without "
                       "pressure: lengthen l0 or fit the law with that stretch")


class _Probe:
    """The parameters of a muscle being read, for evaluating its law before it exists."""

    def __init__(self, law_params: LawParams, common: Mapping[str, Any]):
        self.law_params = law_params
        self.l0 = 1.0
        for k, v in common.items():
            setattr(self, k, v)


def attachment(t: Table, key: str) -> Attachment:
    """The attachment point `key` of a muscle's table: ``{ body = ..., at = [along, across] }``.

    Parameters
    ----------
    t : Table
        The muscle's table.
    key : str
        The key of the point in it.

    Returns
    -------
    Attachment
        The body and the point on it (m along and across the segment).

    Raises
    ------
    LegError
        When the entry is missing or malformed.
    """
    raw = t.data.get(key)
    t.used.add(key)
    if raw is None:
        raise t.fail(key, "missing (an inline table { body = ..., at = [along, across] })")
    sub = Table(t.source, t.name, raw) if isinstance(raw, dict) else None
    if sub is None:
        raise t.fail(key, f"must be an inline table {{ body = ..., at = [along, across] }}, "
                     f"got {raw!r}")
    try:
        body = sub.string("body", choices=BODIES)
        along, across = sub.vector("at", 2, within=R.ATTACHMENT)
        sub.finish()
    except LegError as exc:
        raise t.fail(f"{key}.{exc.key}", exc.what) from None
    return Attachment(body, along, across)


def read_muscles(source: str, tables: Any, pam: Mapping[str, Any] | None,
                 base_dir: Path | None = None) -> tuple[Muscle, ...]:
    """Read the ``[[muscle]]`` array of tables.

    Parameters
    ----------
    source : str
        File name for error messages.
    tables : list of dict
        The parsed array.
    pam : mapping or None
        Defaults from ``[pam]`` (see :func:`pam_parameters`).
    base_dir : Path, optional
        Folder a ``map`` path is relative to (the leg file's).

    Returns
    -------
    tuple of Muscle
        In file order.

    Raises
    ------
    LegError
        Naming ``muscle[i]`` (1-based) and the key.
    """
    if not isinstance(tables, list) or not tables:
        raise LegError(source, "muscle", None, "must be an array of tables ([[muscle]])")
    if len(tables) > R.MAX_MUSCLES:
        raise LegError(source, "muscle", None, f"a leg has at most {R.MAX_MUSCLES} muscles "
                       f"(docs/leg-file.md), this file gives {len(tables)}")
    muscles: list[Muscle] = []
    for i, data in enumerate(tables, start=1):
        t = Table(source, f"muscle[{i}]", data)
        t.base_dir = base_dir
        name = t.string("name")
        if not _NAME.match(name):
            raise t.fail("name", f"must be letters, digits, '_' or '-', got {name!r}")
        if any(m.name == name for m in muscles):
            raise t.fail("name", f"duplicate muscle name {name!r}")
        t.name = f"muscle[{i}] {name}"
        origin, insertion = attachment(t, "origin"), attachment(t, "insertion")
        if origin.body == insertion.body:
            raise t.fail("insertion", f"both ends are on the {origin.body}: a muscle must span "
                         "a joint")
        l0 = t.number("l0", positive=True, within=R.LENGTH)
        params = pam_parameters(t, pam if pam is not None else {})
        t.finish()
        muscles.append(Muscle(name, origin, insertion, l0, **params))
    return tuple(muscles)


def read_springs(source: str, tables: Any) -> tuple[Spring, ...]:
    """Read the ``[[spring]]`` array of tables (``joint``, ``k``, optional ``rest_deg``).

    Parameters
    ----------
    source : str
    tables : list of dict

    Returns
    -------
    tuple of Spring
    """
    if not isinstance(tables, list):
        raise LegError(source, "spring", None, "must be an array of tables ([[spring]])")
    if len(tables) > R.MAX_SPRINGS:
        raise LegError(source, "spring", None, f"a leg has at most {R.MAX_SPRINGS} springs "
                       f"(docs/leg-file.md), this file gives {len(tables)}")
    springs = []
    for i, data in enumerate(tables, start=1):
        t = Table(source, f"spring[{i}]", data)
        joint = t.string("joint", choices=JOINTS)
        springs.append(Spring(joint, t.number("k", nonnegative=True, within=R.SPRING_K),
                              math.radians(t.number("rest_deg", 0.0, within=R.ANGLE_DEG))))
        t.finish()
    return tuple(springs)


def legacy_muscles(l2: float, pam: Mapping[str, float], knee: Any, hip: Any
                   ) -> tuple[tuple[Muscle, ...], tuple[Spring, ...]]:
    """The paper's layout as a muscle set: muscles ``knee`` and ``hip``, two springs.

    Fig. 4 (ERRATA 3): the knee PAM runs from ``(t1, r2)`` on the thigh, ``r2``
    above the knee and ``t1`` behind the thigh axis, to a lever ``t2`` that
    points up from the knee along the shank.  Fig. 5: the hip PAM runs from
    ``(h1, h2)`` on the body, ``h2`` above the hip and ``h1`` forward, to a
    lever ``t4`` pointing up from the hip along the thigh.  The law of cosines
    of :func:`pamleg.geometry.paper_lever.pam_length` is these paths' length.

    Parameters
    ----------
    l2 : float, m
        Thigh length.
    pam : mapping
        ``d0``, ``alpha0``, ``p_max``, ``max_contraction``.
    knee, hip : JointGeometry
        The ``[knee]`` and ``[hip]`` tables.

    Returns
    -------
    muscles : tuple of Muscle
    springs : tuple of Spring
    """
    kp, hp = knee.params, hip.params
    muscles = (
        Muscle("knee", Attachment("thigh", l2 - kp["r2"], -kp["t1"]),
               Attachment("shank", -kp["t2"], 0.0), knee.l0, **pam),
        Muscle("hip", Attachment("trunk", -hp["h2"], hp["h1"]),
               Attachment("thigh", -hp["t4"], 0.0), hip.l0, **pam),
    )
    springs = (Spring("knee", knee.k, knee.spring_rest), Spring("hip", hip.k, hip.spring_rest))
    return muscles, springs


def check_taut_somewhere(source: str, table: str, muscle: Muscle, shortest: float,
                         longest: float) -> None:
    """A muscle must be able to pull somewhere over the box of joint limits.

    Its length there spans ``[shortest, longest]`` (a path's length is
    continuous in the joint angles).  No longer than ``l0 (1 +
    STRETCH_TOLERANCE)`` (checked before), the muscle is ``ok`` on an interval
    of lengths that reaches up to that bound, so it can pull somewhere if and
    only if it is ``ok`` at `longest`; otherwise it is over-contracted or slack
    at every posture the leg can take and every number about it would be NaN.

    Parameters
    ----------
    source : str
    table : str
        Table for the message (``'knee'``, ``'muscle[2] bi'``).
    muscle : Muscle
    shortest, longest : float, m
        Extremes of the muscle's length over the joint limits.

    Raises
    ------
    LegError
        Naming `table` and ``l0``.
    """
    law = LAWS[muscle.law]
    # the 'ok' lengths are one interval; for Chou's law it reaches up to the
    # stretch bound, for a measured map only up to the map's longest length
    lengths = taut_lengths(shortest, longest)[:, None]
    states = law.state(lengths, np.zeros_like(lengths), [muscle])[:, 0]
    if np.any(states == MuscleState.OK):
        return
    pull = min(muscle.max_contraction, float(law.free_contraction([muscle])[0]))
    raise never_taut(source, table, muscle.l0, shortest, longest, int(states[0]), pull)


def taut_lengths(shortest: Any, longest: Any) -> np.ndarray:
    """The lengths :func:`check_taut_somewhere` tries, from `longest` down to `shortest`.

    Parameters
    ----------
    shortest, longest : float or ndarray, m
        Broadcast against each other (a batch of muscles).

    Returns
    -------
    ndarray, m, ``(65,) + broadcast shape``
    """
    return np.linspace(shortest, longest, 65)[::-1]


def never_taut(source: str, table: str, l0: float, shortest: float, longest: float,
               state: int, pull: float) -> LegError:
    """The error of :func:`check_taut_somewhere` for a muscle that is never taut.

    Parameters
    ----------
    source, table : str
    l0 : float, m
    shortest, longest : float, m
        Extremes of its length over the joint limits.
    state : int
        Its :class:`MuscleState` at `longest` (zero pressure).
    pull : float
        Largest contraction at which it pulls (``min(max_contraction, free contraction)``).

    Returns
    -------
    LegError
        Naming `table` and ``l0``.
    """
    return LegError(source, table, "l0",
                    f"the PAM is never taut over the joint limits: {state_names(state)} "
                    f"everywhere (its length {shortest:.4g}-{longest:.4g} m is a contraction "
                    f"of at least {100 * (1 - longest / l0):.3g} % of rest length "
                    f"{l0:g} m; it pulls only below {100 * pull:.3g} %, set by "
                    "max_contraction and alpha0_deg)")


def _segment_distance(o: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance from points `o` to segments `p`-`q`, all ``(..., 2)``."""
    pq, po = q - p, o - p
    s = np.clip(np.einsum("...c,...c", po, pq) / np.maximum(np.einsum("...c,...c", pq, pq),
                                                               1e-300), 0.0, 1.0)
    return np.linalg.norm(po - s[..., None] * pq, axis=-1)


def _closest_axis(muscle: Muscle, l2: float, knee: float, hip: float) -> str:
    """The spanned joint whose axis the path of `muscle` passes closest to at one posture."""
    pts = attachment_points(path_arrays([muscle], l2), knee, hip)[:, 0, :]
    centres = {"hip": np.zeros(2), "knee": l2 * np.array([-np.sin(hip), -np.cos(hip)])}
    return min(muscle.joints, key=lambda j: float(_segment_distance(centres[j], pts[0],
                                                                     pts[1])))


def path_faults(value: np.ndarray, l0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which paths break which rule of :func:`check_muscle_paths`, from their extremes.

    Parameters
    ----------
    value : ndarray, m, ``(..., M, 3)``
        Longest, shortest length and closest clearance
        (:func:`pamleg.geometry._extremes.path_extremes`).
    l0 : ndarray, m, ``(..., M)``
        Rest lengths.

    Returns
    -------
    overstretched, coincide, through_axis : ndarray of bool, ``(..., M)``
        Longer than ``l0 (1 + STRETCH_TOLERANCE)``; ends within
        :data:`AXIS_CLEARANCE`; path closer than that to a spanned axis.
    """
    value = np.asarray(value, float)
    return (value[..., LONGEST] > np.asarray(l0, float) * (1.0 + STRETCH_TOLERANCE),
            value[..., SHORTEST] <= AXIS_CLEARANCE, value[..., CLOSEST] < AXIS_CLEARANCE)


def check_path_extremes(source: str, table: str, muscle: Muscle, l2: float,
                        value: np.ndarray, where: np.ndarray) -> None:
    """The checks of :func:`check_muscle_paths` for one muscle, given its path's extremes.

    Parameters
    ----------
    source : str
    table : str
        Table for the message (``'muscle[2] bi'``).
    muscle : Muscle
    l2 : float, m
    value : ndarray, m, ``(3,)``
        Longest, shortest length, closest clearance.
    where : ndarray, rad, ``(3, 2)``
        The (knee, hip) posture of each.

    Raises
    ------
    LegError
        Naming `table` and the key (``l0``, ``insertion``, ``origin``).
    """
    overstretched, coincide, through_axis = path_faults(value[None], [muscle.l0])
    longest, shortest, closest = (float(v) for v in value)
    deg = np.degrees(np.asarray(where, float))
    if overstretched[0]:
        kq, hq = deg[LONGEST]
        raise LegError(source, table, "l0",
                       f"the PAM cannot reach its attachment points: it must span "
                       f"{longest:.4g} m at knee {kq:.1f} deg, hip {hq:.1f} deg but rest "
                       f"length {muscle.l0:g} m stretches to at most "
                       f"{muscle.l0 * (1 + STRETCH_TOLERANCE):.4g} m")
    if coincide[0]:
        kq, hq = deg[SHORTEST]
        raise LegError(source, table, "insertion",
                       f"the attachment points coincide (within {shortest:.2g} m) at knee "
                       f"{kq:.1f} deg, hip {hq:.1f} deg")
    if through_axis[0]:
        kq, hq = deg[CLOSEST]
        axis = _closest_axis(muscle, l2, *(float(x) for x in where[CLOSEST]))
        raise LegError(source, table, "origin",
                       f"the path passes {closest * 1e3:.2g} mm from the {axis} axis at knee "
                       f"{kq:.1f} deg, hip {hq:.1f} deg (it must clear every joint it spans "
                       f"by {AXIS_CLEARANCE * 1e3:g} mm)")
    check_taut_somewhere(source, table, muscle, shortest, longest)
    check_no_tension_when_stretched(source, table, muscle, longest)


def check_muscle_paths(source: str, muscles: Sequence[Muscle], l2: float,
                       limits: Mapping[str, tuple[float, float]]) -> None:
    """Every muscle must reach its attachments and clear the joint axes over the joint range.

    Over the whole box of joint limits (the extremes of
    :func:`pamleg.geometry._extremes.path_extremes`, to 1e-9 m) a muscle must
    not be longer than ``l0 (1 + STRETCH_TOLERANCE)``, its ends must not meet,
    and its path must stay :data:`AXIS_CLEARANCE` away from the axis of every
    joint it spans; it must be taut somewhere (:func:`check_taut_somewhere`).

    Parameters
    ----------
    source : str
    muscles : sequence of Muscle
    l2 : float, m
    limits : mapping
        ``{'knee': (lo, hi), 'hip': (lo, hi)}``, rad.

    Raises
    ------
    LegError
        Naming ``muscle[i] name`` and the key (``l0``, ``origin``).
    """
    geometry = path_arrays(muscles, l2)
    value, where = path_extremes(geometry.body, geometry.local[None], [l2],
                                 [[limits["knee"], limits["hip"]]])
    for i, m in enumerate(muscles, start=1):
        check_path_extremes(source, f"muscle[{i}] {m.name}", m, l2, value[0, i - 1],
                            where[0, i - 1])
