"""pamleg: joint and foot stiffness of PAM-driven musculoskeletal robot legs.

Implements "Joint stiffness of a musculoskeletal bionic leg based on the foot
stiffness ellipse model" with the corrections of ``docs/errata.md``.

Quick start
-----------
>>> import numpy as np, pamleg
>>> leg = pamleg.reference_leg()
>>> K_q = pamleg.ellipse_to_joint(leg, 0.15, 0.09, np.pi / 2, np.radians(-60), np.radians(30))
>>> K_q.shape
(2, 2)
"""

from .ellipse import (
    Ellipse,
    JointFromEllipse,
    ellipse_from_stiffness,
    ellipse_to_joint,
    ellipse_to_joint_result,
    foot_stiffness,
    foot_stiffness_from_joint,
    joint_stiffness_from_foot,
    joint_to_ellipse,
)
from .errors import LegError, PamlegError, SingularPostureError
from .joint import JointResult, evaluate_joint
from .kinematics import centroid, foot_position, inverse_kinematics, jacobian, singular
from .leg import Leg, leg_from_dict, load_leg, reference_leg, reference_leg_text
from .muscle import MuscleState, chou_force

__version__ = "0.1.0"

__all__ = [
    "Ellipse",
    "JointFromEllipse",
    "JointResult",
    "Leg",
    "LegError",
    "MuscleState",
    "PamlegError",
    "SingularPostureError",
    "centroid",
    "chou_force",
    "ellipse_from_stiffness",
    "ellipse_to_joint",
    "ellipse_to_joint_result",
    "evaluate_joint",
    "foot_position",
    "foot_stiffness",
    "foot_stiffness_from_joint",
    "inverse_kinematics",
    "jacobian",
    "joint_stiffness_from_foot",
    "joint_to_ellipse",
    "leg_from_dict",
    "load_leg",
    "reference_leg",
    "reference_leg_text",
    "singular",
]
