"""Frozen data of a leg: its muscles, springs and the names of its joints and bodies.

Nothing here computes physics; :mod:`pamleg.io`-level readers build these
objects from a leg file and the physics packages (:mod:`pamleg.geometry`,
:mod:`pamleg.forcelaw`, :mod:`pamleg.stiffness`) evaluate them.
"""

from .forcemap import ForceData, ForceMap, LawParams
from .muscles import BODIES, JOINTS, Attachment, Muscle, Spring, spanned_joints

__all__ = ["BODIES", "JOINTS", "Attachment", "ForceData", "ForceMap", "LawParams", "Muscle",
           "Spring", "spanned_joints"]
