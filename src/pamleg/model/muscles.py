"""Muscles and springs as data (no physics).

Frames (a contract of the leg file, ``docs/leg-file.md``): the world is the
frame of Eq. (10), origin at the hip, ``x`` forward, ``y`` up.  Each body's
frame has its origin at its proximal joint (trunk and thigh: the hip; shank:
the knee); ``along`` points from that joint toward the segment's distal end
(trunk: straight down, ``-y``; thigh: toward the knee,
``(-sin q3, -cos q3)``; shank: toward the ankle,
``(-sin(q2+q3), -cos(q2+q3))``); ``across`` is ``along`` turned +90 deg
counter-clockwise (the trunk's ``across`` is ``+x``).

A muscle is the straight line between its two attachment points and spans
every joint between its two bodies: trunk-thigh the hip, thigh-shank the
knee, trunk-shank both (bi-articular).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .forcemap import LawParams

__all__ = ["BODIES", "JOINTS", "Attachment", "Muscle", "Spring", "spanned_joints"]

#: Joint names in the order of Eq. (10)-(11): index 0 is the knee (theta2),
#: index 1 the hip (theta3).  Every joint vector and matrix uses this order.
JOINTS: tuple[str, str] = ("knee", "hip")

#: Bodies from the world outward: the trunk (fixed), the thigh (rotates with
#: the hip), the shank (rotates with hip and knee).
BODIES: tuple[str, str, str] = ("trunk", "thigh", "shank")


def spanned_joints(body_a: str, body_b: str) -> tuple[str, ...]:
    """The joints a muscle between `body_a` and `body_b` spans, in :data:`JOINTS` order.

    Parameters
    ----------
    body_a, body_b : str
        Names from :data:`BODIES`, different from each other.

    Returns
    -------
    tuple of str
        ``('hip',)`` for trunk-thigh, ``('knee',)`` for thigh-shank,
        ``('knee', 'hip')`` for trunk-shank.
    """
    i, j = sorted((BODIES.index(body_a), BODIES.index(body_b)))
    # body i+1 is attached to body i through joint ("hip", "knee")[i]
    between = {("hip", "knee")[k] for k in range(i, j)}
    return tuple(name for name in JOINTS if name in between)


@dataclass(frozen=True)
class Attachment:
    """A muscle end: a point fixed in one body.

    Attributes
    ----------
    body : str
        One of :data:`BODIES`.
    along, across : float, m
        Coordinates in that body's frame (see the module docstring).
    """

    body: str
    along: float
    across: float


@dataclass(frozen=True)
class Muscle:
    """One pneumatic artificial muscle: its path, rest length and force-law parameters.

    Attributes
    ----------
    name : str
        Unique within the leg (letters, digits, ``_`` and ``-``).
    origin, insertion : Attachment
        The two ends, on different bodies.
    l0 : float, m
        Rest length.
    d0 : float, m
        Initial inner diameter.
    alpha0 : float, rad
        Initial braid angle.
    p_max : float, Pa
        Highest admissible gauge pressure.
    max_contraction : float
        Largest contraction the muscle reaches (fraction of ``l0``).
    law : str
        Name of the force law in :data:`pamleg.forcelaw.LAWS` (``'chou'``, Eq. 2).
    law_params : LawParams
        The law's own parameters beyond the ones above (empty for ``'chou'``).
    """

    name: str
    origin: Attachment
    insertion: Attachment
    l0: float
    d0: float
    alpha0: float
    p_max: float
    max_contraction: float
    law: str = "chou"
    law_params: LawParams = field(default_factory=LawParams)

    @property
    def joints(self) -> tuple[str, ...]:
        """Joints this muscle spans, in :data:`JOINTS` order."""
        return spanned_joints(self.origin.body, self.insertion.body)

    @property
    def biarticular(self) -> bool:
        """True if the muscle spans both knee and hip."""
        return len(self.joints) == 2


@dataclass(frozen=True)
class Spring:
    """A torsional spring at one joint: ``tau = -k (q - rest)``.

    Attributes
    ----------
    joint : str
        ``'knee'`` or ``'hip'``.
    k : float, N m/rad
        Spring constant.
    rest : float, rad
        Angle at which the spring exerts no torque.
    """

    joint: str
    k: float
    rest: float = 0.0
