"""Reading a leg file: TOML -> validated :class:`pamleg.model.leg.Leg`, and the shipped legs.

Every key is checked when the leg is built (see :mod:`pamleg.model.leg`).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable, Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..core.chou_eq2 import STRETCH_TOLERANCE
from ..errors import LegError
from ..geometry.paper_lever import pam_length
from ..model import ranges as R
from ..model.leg import (
    DEFAULT_LANDING_SINK,
    MIN_TAKEOFF_SAMPLES,
    STANDARD_GRAVITY,
    TAKEOFF_CENTROIDS,
    Body,
    Landing,
    Leg,
    Limits,
    Segments,
    StiffnessSchedule,
    Study,
    Takeoff,
)
from ..model.legacy import PAM, JointGeometry
from ..model.sim_settings import Mass, Sim
from .leg_checks import check_tables
from .muscle_tables import (
    check_muscle_paths,
    check_no_tension_when_stretched,
    check_taut_somewhere,
    legacy_muscles,
    pam_parameters,
    read_muscles,
    read_springs,
)
from .pneumatics_table import read_pneumatics
from .tables import Table
from .userfile import UserFileError, read_user_text

_rad = math.radians

__all__ = ["DATA_DIR", "SHIPPED_LEGS", "leg_from_dict", "load_leg", "read_takeoff",
           "reference_leg", "reference_leg_text", "shipped_leg", "shipped_leg_text"]

def _segments(t: Table) -> Segments:
    return Segments(*(t.number(key, positive=True, within=R.LENGTH)
                      for key in ("l1", "l2", "l3")))


def _limits(t: Table) -> Limits:
    # Each limit within [-180, 180] deg: at most one turn wide, so every check
    # over the range (reach, grids) does bounded work.
    knee = tuple(map(_rad, t.interval("knee_deg", within=R.LIMIT_DEG)))
    hip = tuple(map(_rad, t.interval("hip_deg", within=R.LIMIT_DEG)))
    return Limits(knee=knee, hip=hip)  # type: ignore[arg-type]


def _pam(t: Table) -> PAM:
    return PAM(**pam_parameters(t, None))


def _joint_keys(t: Table, offsets: tuple[str, str, str]) -> tuple[float, ...]:
    return (*(t.number(key, positive=True, within=R.OFFSET) for key in offsets),
            t.number("l0", positive=True, within=R.LENGTH),
            t.number("k", nonnegative=True, within=R.SPRING_K),
            _rad(t.number("spring_rest_deg", 0.0, within=R.ANGLE_DEG)))


def _knee(t: Table) -> JointGeometry:
    return JointGeometry.knee(*_joint_keys(t, ("t1", "r2", "t2")))


def _hip(t: Table) -> JointGeometry:
    return JointGeometry.hip(*_joint_keys(t, ("h1", "h2", "t4")))


def _takeoff(t: Table) -> Takeoff:
    duration = t.number("duration", positive=True, within=R.DURATION)
    samples = t.integer("samples", minimum=MIN_TAKEOFF_SAMPLES,
                        maximum=R.MAX_TAKEOFF_SAMPLES)
    start = t.vector("start", 2, within=R.POSITION)
    liftoff = t.vector("liftoff", 2, within=R.POSITION)
    lambdas = tuple(t.number(f"lambda{i}", 3.0) for i in range(1, 5))
    for i, lam in enumerate(lambdas, start=1):
        if lam < 3.0:
            raise t.fail(f"lambda{i}", f"must be >= 3 (Eq. 1), got {lam:g}")
        if lam != int(lam):
            raise t.fail(f"lambda{i}", f"must be a whole number: (t - t_f)^lambda of Eq. (1) "
                         f"is not real before t_f otherwise, got {lam:g}")
        t.check_range(f"lambda{i}", lam, R.LAMBDA)
    height = t.optional_number("jump_height", positive=True, within=R.JUMP_HEIGHT)
    distance = t.optional_number("jump_distance", within=R.JUMP_DISTANCE)
    velocity = None
    if "liftoff_velocity" in t.data:
        if height is not None or distance is not None:
            raise t.fail("liftoff_velocity", "give either liftoff_velocity or "
                         "jump_height/jump_distance, not both")
        velocity = t.vector("liftoff_velocity", 2, within=R.VELOCITY)
    else:
        t.used.add("liftoff_velocity")
        if height is None:
            raise t.fail("jump_height", "missing (or give liftoff_velocity)")
    accel = (t.vector("liftoff_acceleration", 2, within=R.ACCELERATION)
             if "liftoff_acceleration" in t.data else None)
    t.used.add("liftoff_acceleration")
    shaping = []
    for key, (la, lb) in (("u1", lambdas[:2]), ("u2", lambdas[2:])):
        u = t.number(key, 0.0)
        # Largest |u t^la (t - T)^lb| on [0, T], at t = T la / (la + lb); in logs
        # so that no power overflows.
        if u != 0.0:
            log_peak = (math.log(abs(u)) + (la + lb) * math.log(duration)
                        + la * math.log(la) + lb * math.log(lb) - (la + lb) * math.log(la + lb))
            if log_peak > math.log(R.SHAPING_PEAK.hi):
                peak = f"{math.exp(log_peak):.3g}" if log_peak < 700 else "over 1e300"
                raise t.fail(key, f"the shaping term u t^lambda (t - T)^lambda of Eq. (1) "
                             f"would move the centroid by {peak} m; at most "
                             f"{R.SHAPING_PEAK.hi:g} m is accepted (docs/leg-file.md)")
        shaping.append(u)
    return Takeoff(
        duration=duration, samples=samples, start=start, liftoff=liftoff,  # type: ignore[arg-type]
        start_acceleration=t.vector("start_acceleration", 2, [0.0, 0.0],  # type: ignore[arg-type]
                                    within=R.ACCELERATION),
        u1=shaping[0], u2=shaping[1],
        lambdas=lambdas,  # type: ignore[arg-type]
        given_velocity=velocity,  # type: ignore[arg-type]
        given_liftoff_acceleration=accel,  # type: ignore[arg-type]
        jump_height=height, jump_distance=0.0 if height is not None and distance is None
        else distance,
        centroid=t.string("centroid", "hip", choices=TAKEOFF_CENTROIDS),
    )


def read_takeoff(source: str, data: Any) -> Takeoff:
    """A leg file's ``[takeoff]`` table alone, read and checked as :func:`leg_from_dict` reads it.

    Parameters
    ----------
    source : str
        The file (or text) named in an error message.
    data : Mapping
        The table's keys (durations in s, positions in m, docs/leg-file.md).

    Returns
    -------
    Takeoff

    Raises
    ------
    LegError
        On the first invalid or unknown key (the reader's own line).
    """
    table = Table(source, "takeoff", data)
    takeoff = _takeoff(table)
    table.finish()
    return takeoff


def _body(t: Table) -> Body:
    return Body(mass=t.number("mass", positive=True, within=R.MASS),
                gravity=t.number("gravity", STANDARD_GRAVITY, positive=True, within=R.GRAVITY))


def _landing(t: Table) -> Landing:
    knee = tuple(map(_rad, t.vector("knee_deg", None, within=R.ANGLE_DEG,
                                    max_entries=R.MAX_LANDING_STATES)))
    hip = tuple(map(_rad, t.vector("hip_deg", None, within=R.ANGLE_DEG,
                                   max_entries=R.MAX_LANDING_STATES)))
    n = len(knee)
    if len(hip) != n:
        raise t.fail("hip_deg", f"must have as many entries as knee_deg ({n}), got {len(hip)}")

    def per_state(table: Table, key: str, label: str) -> tuple[float, ...]:
        values = table.vector(key, None, max_entries=R.MAX_LANDING_STATES)
        if len(values) == 1:
            values = values * n
        if len(values) != n:
            raise t.fail(label, f"must have 1 or {n} entries, got {len(values)}")
        if any(v < 0.0 for v in values):
            raise t.fail(label, f"pressures must not be negative, got {list(values)}")
        for v in values:
            if not R.LANDING_PRESSURE.contains(v):
                raise t.fail(label, f"{v:g} is outside the range {R.LANDING_PRESSURE} that "
                             "pamleg accepts (docs/leg-file.md)")
        return values

    if "pressure" in t.data:
        for key in ("p_knee", "p_hip"):
            if key in t.data:
                raise t.fail(key, "give the pressures either as p_knee/p_hip or as a "
                             "pressure table, not both")
        t.used.add("pressure")
        sub = Table(t.source, t.name, t.data["pressure"])
        if len(sub.data) > R.MAX_MUSCLES:
            raise t.fail("pressure", f"names {len(sub.data)} muscles; a leg has at most "
                         f"{R.MAX_MUSCLES}")
        pressures = {name: per_state(sub, name, f"pressure.{name}") for name in sub.data}
        sub.used.update(sub.data)
    else:
        pressures = {"knee": per_state(t, "p_knee", "p_knee"),
                     "hip": per_state(t, "p_hip", "p_hip")}
    return Landing(knee=knee, hip=hip, pressures=MappingProxyType(pressures),
                   **_landing_ellipse(t))


def _landing_ellipse(t: Table) -> dict[str, float]:
    """``[landing]``'s foot ellipse: ``a``, ``b``, ``theta_e_deg`` together, or ``sink``."""
    axes = ("a", "b", "theta_e_deg")
    given = [key for key in axes if key in t.data]
    if given and "sink" in t.data:
        raise t.fail("sink", f"give either sink or the ellipse ({', '.join(axes)}), not both")
    if not given:
        return {"sink": t.number("sink", DEFAULT_LANDING_SINK, positive=True,
                                 within=R.LANDING_SINK_FRACTION)}
    t.used.add("sink")
    missing = [key for key in axes if key not in t.data]
    if missing:
        raise t.fail(missing[0], f"missing: the landing ellipse needs all of {', '.join(axes)}")
    return {"a": t.number("a", positive=True, within=R.SEMI_AXIS),
            "b": t.number("b", positive=True, within=R.SEMI_AXIS),
            "theta_e": _rad(t.number("theta_e_deg", within=R.ANGLE_DEG))}


def _study(t: Table) -> Study:
    a_range = t.interval("a_range")
    b_range = t.interval("b_range")
    for key, (lo, _) in (("a_range", a_range), ("b_range", b_range)):
        if lo <= 0.0:
            raise t.fail(key, f"semi-axes must be positive, got min {lo:g}")
    for key, bounds in (("a_range", a_range), ("b_range", b_range)):
        for v in bounds:
            t.check_range(key, v, R.SEMI_AXIS)
    return Study(
        a=t.number("a", positive=True, within=R.SEMI_AXIS),
        b=t.number("b", positive=True, within=R.SEMI_AXIS),
        theta_e=_rad(t.number("theta_e_deg", within=R.ANGLE_DEG)),
        a_range=a_range, b_range=b_range,
        theta_e_range=tuple(map(_rad, t.interval(  # type: ignore[arg-type]
            "theta_e_range_deg", within=R.ANGLE_DEG))),
        ratios=t.vector("ratios", None, positive=True, within=R.RATIO,
                        max_entries=R.MAX_RATIOS),
    )


# ---------------------------------------- [plan]: stiffness schedule (pamleg.planning.diagonal)


def _plan(t: Table) -> StiffnessSchedule:
    times = t.vector("t", None, within=R.TIME, max_entries=R.MAX_SCHEDULE_POINTS)
    n = len(times)
    if times[0] < 0.0:
        raise t.fail("t", f"times must not be negative, got {times[0]:g}")
    if any(t1 <= t0 for t0, t1 in zip(times, times[1:], strict=False)):
        raise t.fail("t", f"times must increase strictly, got {list(times)}")
    values = {}
    for key in ("a", "b", "theta_e_deg"):
        v = t.vector(key, None, positive=key != "theta_e_deg",
                     within=R.ANGLE_DEG if key == "theta_e_deg" else R.SEMI_AXIS,
                     max_entries=R.MAX_SCHEDULE_POINTS)
        if len(v) == 1:
            v = v * n
        if len(v) != n:
            raise t.fail(key, f"must have 1 or {n} entries (as many as t), got {len(v)}")
        values[key] = v
    return StiffnessSchedule(t=times, a=values["a"], b=values["b"],
                             theta_e=tuple(map(_rad, values["theta_e_deg"])),
                             source=f"{t.source} [plan]")


# ------------------------------------------------ end of [plan]


def _mass(t: Table) -> Mass:
    def centre(key: str) -> float | None:
        return t.optional_number(key, nonnegative=True, within=R.LENGTH)

    return Mass(thigh=t.number("thigh", positive=True, within=R.SEGMENT_MASS),
                shank=t.number("shank", positive=True, within=R.SEGMENT_MASS),
                thigh_com=centre("thigh_com"), shank_com=centre("shank_com"),
                trunk_inertia=t.optional_number("trunk_inertia", positive=True,
                                                within=R.TRUNK_INERTIA))


def _sim(t: Table) -> Sim:
    d = Sim()
    timestep = t.number("timestep", d.timestep, positive=True, within=R.SIM_TIMESTEP)
    timeconst, dampratio = t.vector("solref", 2, list(d.solref))
    t.check_range("solref", timeconst, R.SIM_TIMECONST)
    t.check_range("solref", dampratio, R.SIM_DAMPRATIO)
    if timeconst < 2.0 * timestep:
        raise t.fail("solref", f"time constant {timeconst:g} s must be at least two time "
                     f"steps ({2.0 * timestep:g} s): MuJoCo would stiffen a softer contact "
                     "on its own")
    t.used.add("pressure_tau")  # the lag of [pneumatics]: read_pneumatics
    t.used.add("trunk_pitch")
    pitch = t.data.get("trunk_pitch", d.trunk_pitch)
    if not isinstance(pitch, bool):
        raise t.fail("trunk_pitch", f"must be true or false, got {pitch!r}")
    # default: 1 ms, or one time step where the step is longer
    period = t.number("control_period", max(d.control_period, timestep), positive=True,
                      within=R.SIM_CONTROL_PERIOD)
    if period < timestep * (1.0 - 1e-9):
        raise t.fail("control_period", f"{period:g} s must be at least one time step "
                     f"({timestep:g} s)")
    return Sim(
        timestep=timestep,
        friction=t.number("friction", d.friction, nonnegative=True, within=R.SIM_FRICTION),
        solref=(timeconst, dampratio),
        trunk_pitch=pitch,
        landing_time=t.number("landing_time", d.landing_time, positive=True,
                              within=R.SIM_WINDOW),
        max_air_after_touchdown=t.number("max_air_after_touchdown",
                                         d.max_air_after_touchdown, positive=True,
                                         within=R.SIM_WINDOW),
        settle_speed=t.number("settle_speed", d.settle_speed, positive=True,
                              within=R.SIM_SETTLE_SPEED),
        settle_within=t.number("settle_within", d.settle_within, positive=True,
                               within=R.SIM_WINDOW),
        settle_hold=t.number("settle_hold", d.settle_hold, positive=True,
                             within=R.SIM_WINDOW),
        fall_pitch=_rad(t.number("fall_pitch_deg", math.degrees(d.fall_pitch),
                                 positive=True, within=R.SIM_FALL_PITCH_DEG)),
        impedance_damping_ratio=t.number("impedance_damping_ratio",
                                         d.impedance_damping_ratio, nonnegative=True,
                                         within=R.SIM_DAMPING_RATIO),
        # a whole number of time steps: the nearest one
        control_period=round(period / timestep) * timestep,
        return_time=t.number("return_time", d.return_time, positive=True, within=R.SIM_WINDOW),
        hop_rest=t.number("hop_rest", d.hop_rest, nonnegative=True, within=R.SIM_REST),
    )


_REQUIRED_TABLES: dict[str, Callable[[Table], Any]] = {"segments": _segments, "limits": _limits}
_LEGACY_TABLES: dict[str, Callable[[Table], Any]] = {"pam": _pam, "knee": _knee, "hip": _hip}
_OPTIONAL_TABLES: dict[str, Callable[[Table], Any]] = {
    "takeoff": _takeoff, "body": _body, "landing": _landing, "study": _study,
    "plan": _plan, "mass": _mass, "sim": _sim,
}
_MUSCLE_ARRAYS = ("muscle", "spring")
_PNEUMATICS = "pneumatics"  # read after the muscles (read_pneumatics)


def _check_reach(leg: Leg) -> None:
    """The PAM must reach its attachment points over the joint's whole range.

    The longest muscle length over ``[min, max]`` must not exceed
    ``l0 (1 + STRETCH_TOLERANCE)``; the attachment points must not coincide;
    and the PAM must be able to pull somewhere in the range
    (:func:`pamleg.io.muscle_tables.check_taut_somewhere`).
    """
    for joint, (lo, hi), key, muscle in ((leg.knee, leg.limits.knee, "knee_deg", leg.muscles[0]),
                                         (leg.hip, leg.limits.hip, "hip_deg", leg.muscles[1])):
        # l(theta) is largest where theta + phi = pi (mod 2 pi), smallest where
        # theta + phi = 0 (mod 2 pi), else at an end.  The limits lie within one
        # turn ([limits]), so each family holds at most two candidates.
        turns = np.arange(math.floor((lo + joint.phi) / (2 * math.pi)) - 1,
                          math.ceil((hi + joint.phi) / (2 * math.pi)) + 2)
        inner = np.concatenate([math.pi - joint.phi + 2 * math.pi * turns,
                                -joint.phi + 2 * math.pi * turns])
        candidates = np.concatenate([[lo, hi], inner[(inner >= lo) & (inner <= hi)]])
        lengths = pam_length(candidates, joint.R, joint.t, joint.phi)[0]
        longest = float(lengths.max())
        where = math.degrees(candidates[int(lengths.argmax())])
        if longest > joint.l0 * (1.0 + STRETCH_TOLERANCE):
            raise LegError(leg.source, joint.name, "l0",
                           f"the PAM cannot reach its attachment points: it must span "
                           f"{longest:.4g} m at {where:.1f} deg ([limits] {key}) but rest "
                           f"length {joint.l0:g} m stretches to at most "
                           f"{joint.l0 * (1 + STRETCH_TOLERANCE):.4g} m")
        # l(theta) = |R - t| is zero where theta + phi = 0 (mod 2 pi) if R = t.
        n = math.ceil((lo + joint.phi) / (2 * math.pi))
        if math.isclose(joint.R, joint.t, rel_tol=1e-12) and 2 * math.pi * n - joint.phi <= hi:
            raise LegError(leg.source, joint.name, None,
                           "the PAM attachment points coincide inside the joint range")
        check_taut_somewhere(leg.source, joint.name, muscle, float(lengths.min()), longest)
        check_no_tension_when_stretched(leg.source, joint.name, muscle, longest)


def leg_from_dict(data: Mapping[str, Any], source: str = "<dict>",
                  base_dir: str | Path | None = None) -> Leg:
    """Build and validate a :class:`Leg` from a parsed leg file.

    Parameters
    ----------
    data : Mapping
        The TOML document as a mapping of tables.
    source : str
        Name used in error messages (the file path).
    base_dir : str or Path, optional
        Folder that relative paths (a ``map`` CSV) are relative to; by
        default the current directory.

    Returns
    -------
    Leg

    Raises
    ------
    LegError
        On the first missing, unknown or invalid table or key.
    """
    base_dir = None if base_dir is None else Path(base_dir)
    known = {*_REQUIRED_TABLES, *_LEGACY_TABLES, *_OPTIONAL_TABLES, *_MUSCLE_ARRAYS,
             _PNEUMATICS}
    unknown = sorted(set(data) - known)
    if unknown:
        raise LegError(source, unknown[0], None, "unknown table (check its spelling)")
    muscle_layout = any(name in data for name in _MUSCLE_ARRAYS)
    if muscle_layout:
        for name in ("knee", "hip"):
            if name in data:
                raise LegError(source, name, None, "a leg file holds either [[muscle]] and "
                               "[[spring]] tables or the [knee]/[hip] layout, not both")
        if "muscle" not in data:
            raise LegError(source, "muscle", None, "table is missing ([[spring]] needs "
                           "[[muscle]] tables)")
        required = {**_REQUIRED_TABLES}
        optional = {"pam": _pam, **_OPTIONAL_TABLES}
    else:
        required = {**_REQUIRED_TABLES, **_LEGACY_TABLES}
        optional = _OPTIONAL_TABLES
    parts: dict[str, Any] = {}
    for name, reader in {**required, **optional}.items():
        if name not in data:
            if name in required:
                raise LegError(source, name, None, "table is missing")
            continue
        table = Table(source, name, data[name])
        table.base_dir = base_dir
        parts[name] = reader(table)
        table.finish()
    pam = parts.get("pam")
    pam_defaults = ({f.name: getattr(pam, f.name) for f in dataclasses.fields(pam)}
                    if pam is not None else None)
    if muscle_layout:
        muscles = read_muscles(source, data["muscle"], pam_defaults, base_dir)
        springs = read_springs(source, data.get("spring", []))
        limits = parts["limits"]
        check_muscle_paths(source, muscles, parts["segments"].l2,
                           {"knee": limits.knee, "hip": limits.hip})
    else:
        muscles, springs = legacy_muscles(parts["segments"].l2, pam_defaults, parts["knee"],
                                          parts["hip"])
    check_tables(source, parts)
    pneumatics = read_pneumatics(source, data, muscles)
    leg = Leg(**parts, muscles=muscles, springs=springs, pneumatics=pneumatics, source=source)
    if leg.landing is not None:
        for name in leg.landing.pressures:
            if name not in leg.muscle_names:
                key = "pressure." + name if muscle_layout else f"p_{name}"
                raise LegError(source, "landing", key, f"no muscle {name!r}; the leg has "
                               f"{', '.join(leg.muscle_names)}")
    if leg.legacy:
        _check_reach(leg)
    return leg


def load_leg(path: str | Path) -> Leg:
    """Read and validate a TOML leg file.

    Parameters
    ----------
    path : str or Path
        The leg file.

    Returns
    -------
    Leg

    Raises
    ------
    LegError
        If the file is missing, is not TOML, or any table or key is invalid.
    """
    path = Path(path)
    return _parse(_read_leg_text(path), str(path), path.parent)


def _read_leg_text(path: Path) -> str:
    """The text of a leg file: :func:`pamleg.io.userfile.read_user_text`, at most
    ``LEG_FILE_BYTES``; its refusals as a :class:`LegError` naming the file."""
    try:
        return read_user_text(path, what="a leg file", limit=R.LEG_FILE_BYTES)
    except UserFileError as exc:
        raise LegError(exc.path, None, None, exc.reason) from None


def _parse(text: str, source: str, base_dir: Path | None = None) -> Leg:
    # A UTF-8 byte-order mark (some Windows editors write one) is not TOML: drop it.
    text = text.removeprefix("\ufeff")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise LegError(source, None, None, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise LegError(source, None, None, "not a leg file: arrays or inline tables nested "
                       "too deeply for the TOML parser (a leg file nests only a few levels)"
                       ) from None
    return leg_from_dict(data, source, base_dir)


#: The folder of pamleg's data files: a shipped leg's relative paths start here.
#: The folder of the data files the package ships (legs, design specifications).
DATA_DIR = Path(str(resources.files("pamleg").joinpath("data")))

#: The legs pamleg ships (``pamleg leg --list``), name -> file in ``pamleg/data``.
SHIPPED_LEGS: Mapping[str, str] = MappingProxyType({
    "reference": "reference_leg.toml",
    "biarticular": "biarticular_leg.toml",
    "antagonistic": "antagonistic_leg.toml",
    "dmsp10": "dmsp10_leg.toml",
})


def shipped_leg_text(name: str = "reference") -> str:
    """A shipped leg file as text, with its comments (``pamleg leg NAME``).

    Parameters
    ----------
    name : str
        One of :data:`SHIPPED_LEGS`.

    Returns
    -------
    str

    Raises
    ------
    LegError
        If pamleg ships no leg of that name.
    """
    if name not in SHIPPED_LEGS:
        raise LegError(name, None, None, f"no shipped leg of that name; pamleg ships "
                       f"{', '.join(SHIPPED_LEGS)}")
    try:
        return resources.files("pamleg").joinpath(f"data/{SHIPPED_LEGS[name]}").read_text(
            "utf-8")
    except FileNotFoundError:  # an installation without its data files
        raise LegError(name, None, None, "the shipped leg file is missing from this "
                       "installation of pamleg") from None


@cache
def shipped_leg(name: str = "reference") -> Leg:
    """A shipped leg, validated (immutable: the same object on every call).

    Parameters
    ----------
    name : str
        One of :data:`SHIPPED_LEGS`.

    Returns
    -------
    Leg
    """
    return _parse(shipped_leg_text(name), f"<{name} leg>", DATA_DIR)


def reference_leg_text() -> str:
    """The reference leg file as shipped, with its comments.

    Returns
    -------
    str
        A valid leg file a user can copy and edit (``pamleg leg``).
    """
    return shipped_leg_text("reference")


@cache
def reference_leg() -> Leg:
    """The documented reference leg (``src/pamleg/data/reference_leg.toml``).

    Returns
    -------
    Leg
        Calibrated to the paper's reported ranges (ERRATA 8); immutable, so
        the same object is returned on every call.
    """
    return shipped_leg("reference")

