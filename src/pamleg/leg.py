"""The leg model: validated, immutable objects built from a TOML leg file.

A leg file is TOML in SI units; a key ending in ``_deg`` is in degrees and is
stored here in radians (the attribute drops the suffix).  Tables:

``[segments]`` ``l1`` shank, ``l2`` thigh, ``l3`` foot offset (Eq. 10), m.
``[limits]`` ``knee_deg``, ``hip_deg`` as ``[min, max]``.
``[pam]`` ``d0`` (m), ``alpha0_deg``, ``p_max`` (Pa), ``max_contraction``.
``[[muscle]]`` and ``[[spring]]`` the muscle set (any number of mono- and
bi-articular PAMs, :mod:`pamleg.io.muscles`); or, the paper's layout,
``[knee]`` ``t1``, ``r2``, ``t2``, ``l0`` (m), ``k`` (N m/rad), optional
``spring_rest_deg`` (Fig. 4, ERRATA 3) and
``[hip]`` ``h1``, ``h2``, ``t4``, ``l0``, ``k``, optional ``spring_rest_deg``
(Fig. 5), which mean two muscles ``knee`` and ``hip`` and two springs.
``[takeoff]`` the take-off of Eq. (1), see :class:`Takeoff`.
``[body]`` ``mass`` (kg), optional ``gravity`` (m/s^2).
``[landing]`` the landing states of Section 6, see :class:`Landing`.
``[study]`` the held ellipse and sweep ranges of Section 5.2, see :class:`Study`.
``[plan]`` a foot stiffness schedule over take-off, see :class:`StiffnessSchedule`.
``[mass]`` segment masses of the simulated leg, see :class:`pamleg.model.sim.Mass`.
``[sim]`` simulation settings (time step, contact, stability), see
:class:`pamleg.model.sim.Sim`.

Every key is checked when the leg is built; an unknown table or key, a
missing key, a non-number, NaN, infinity, a value outside its documented range
(:mod:`pamleg.model.ranges`, ``docs/leg-file.md``), an array or file above its
size limit or an unphysical value (such as a muscle that can pull nowhere
inside the joint limits) raises :class:`LegError`, whose message names the
file, the key and what is wrong.
"""


from __future__ import annotations

from .errors import LegError
from .io.legfile import (
    SHIPPED_LEGS,
    leg_from_dict,
    load_leg,
    reference_leg,
    reference_leg_text,
    shipped_leg,
    shipped_leg_text,
)
from .model.leg import (
    Body,
    Landing,
    Leg,
    Limits,
    Segments,
    StiffnessSchedule,
    Study,
    Takeoff,
)
from .model.legacy import PAM, JointGeometry
from .model.sim import Mass, Sim

__all__ = [
    "SHIPPED_LEGS",
    "Body",
    "Landing",
    "Leg",
    "Limits",
    "JointGeometry",
    "LegError",
    "Mass",
    "PAM",
    "Segments",
    "Sim",
    "StiffnessSchedule",
    "Study",
    "Takeoff",
    "leg_from_dict",
    "load_leg",
    "reference_leg",
    "reference_leg_text",
    "shipped_leg",
    "shipped_leg_text",
]

