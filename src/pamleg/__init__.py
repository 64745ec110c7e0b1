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
from .geometry import MusclePaths, muscle_paths
from .joint import JointResult, evaluate_joint
from .kinematics import centroid, foot_position, inverse_kinematics, jacobian, singular
from .leg import (
    SHIPPED_LEGS,
    Leg,
    leg_from_dict,
    load_leg,
    reference_leg,
    reference_leg_text,
    shipped_leg,
    shipped_leg_text,
)
from .model import Attachment, Muscle, Spring
from .muscle import MuscleState, chou_force
from .planning import PressurePlan, plan_takeoff_pressures, solve_pressures
from .stiffness import MuscleSetState, evaluate_muscles, leg_stiffness, leg_torque
from .studies.realisable import RealisableSet, realisable_set

__version__ = "0.1.0"

__all__ = [
    "SHIPPED_LEGS",
    "Attachment",
    "Ellipse",
    "JointFromEllipse",
    "JointResult",
    "Leg",
    "LegError",
    "Muscle",
    "MusclePaths",
    "MuscleSetState",
    "MuscleState",
    "PamlegError",
    "PressurePlan",
    "RealisableSet",
    "SingularPostureError",
    "Spring",
    "centroid",
    "chou_force",
    "ellipse_from_stiffness",
    "ellipse_to_joint",
    "ellipse_to_joint_result",
    "evaluate_joint",
    "evaluate_muscles",
    "foot_position",
    "foot_stiffness",
    "foot_stiffness_from_joint",
    "inverse_kinematics",
    "jacobian",
    "joint_stiffness_from_foot",
    "joint_to_ellipse",
    "leg_from_dict",
    "leg_stiffness",
    "leg_torque",
    "load_leg",
    "muscle_paths",
    "plan_takeoff_pressures",
    "realisable_set",
    "reference_leg",
    "reference_leg_text",
    "shipped_leg",
    "shipped_leg_text",
    "singular",
    "solve_pressures",
]
