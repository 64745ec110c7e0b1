"""Candidates of a design search as arrays along a candidate axis (the batched evaluation's input).

A :class:`LegBatch` holds ``C`` legs that share one structure (the same
muscles on the same bodies, the same force law kind, the same tables) and
differ in numbers: segment lengths, attachment points, rest lengths, spring
constants, and the take-off postures those give.  The batched evaluation
(:mod:`pamleg.design.evaluate`) computes every candidate's figures from it in
one pass.  :func:`leg_batch_from_legs` builds one from validated legs and
their take-offs (the slow, obviously right way, also the twin of the fast
construction from a spec's samples).

Axes: candidates ``C``, take-off samples ``n``, muscles ``M`` (labels
:attr:`LegBatch.names`), joints (knee, hip), ends (origin, insertion).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.chou_eq2 import beta_coefficients, piston_area
from ..forcelaw import parameter
from ..geometry.paths import path_arrays
from ..model import JOINTS
from ..model.leg import Leg
from ..motion.inverse_dynamics import takeoff_dynamics
from ..planning.loads import ground_reaction

__all__ = ["LegBatch", "leg_batch_from_legs"]


@dataclass(frozen=True)
class LegBatch:
    """``C`` candidate legs of one structure, as arrays.

    Attributes
    ----------
    names : tuple of str
        Muscle names (the muscle axis).
    law : str
        The force law every muscle uses (``'chou'``).
    body : ndarray of int, ``(2, M)``
        Body index (:data:`pamleg.model.BODIES`) of each muscle's origin
        (row 0) and insertion (row 1); the same for every candidate.
    local : ndarray, m, ``(C, 2, M, 2)``
        ``(along, across)`` of origin and insertion in their bodies' frames.
    l1, l2, l3 : ndarray, m, ``(C,)``
        Shank, thigh, foot offset (Eq. 10).
    l0 : ndarray, m, ``(C, M)``
        Rest lengths.
    area : ndarray, m^2, ``(C, M)``
        ``pi d0^2 / 4`` (Eq. 2).
    beta1, beta2 : ndarray, ``(C, M)``
        Chou's braid coefficients of ``alpha0`` (Eq. 2).
    p_max : ndarray, Pa, ``(C, M)``
    max_contraction : ndarray, ``(C, M)``
    spring_k : ndarray, N m/rad, ``(C, 2)``
        Summed spring constants at (knee, hip).
    spring_rest_torque : ndarray, N m, ``(C, 2)``
        ``sum k rest`` per joint: a spring's torque is ``-k q + k rest``.
    t : ndarray, s, ``(n,)`` or ``(C, n)``
        Take-off sample times: shared, or each candidate's where their take-off
        durations differ.
    knee, hip : ndarray, rad, ``(C, n)``
        Take-off postures (inverse kinematics of each candidate's segments).
    force : ndarray, N, ``(n, 2)`` or ``(C, n, 2)``, or None
        Ground reaction on the foot over the take-off: shared, or each
        candidate's where their take-offs differ (None without ``[body]``).
    torque_needed : ndarray, N m, ``(C, n, 2)``, or None
        What muscles and springs must give for each candidate's take-off, the
        inverse dynamics of its simulated masses
        (:attr:`pamleg.motion.inverse_dynamics.InverseDynamics.total_torque`;
        None without ``[body]``).
    """

    names: tuple[str, ...]
    law: str
    body: NDArray
    local: NDArray
    l1: NDArray
    l2: NDArray
    l3: NDArray
    l0: NDArray
    area: NDArray
    beta1: NDArray
    beta2: NDArray
    p_max: NDArray
    max_contraction: NDArray
    spring_k: NDArray
    spring_rest_torque: NDArray
    t: NDArray
    knee: NDArray
    hip: NDArray
    force: NDArray | None
    torque_needed: NDArray | None = None

    @property
    def size(self) -> int:
        """Number of candidates ``C``."""
        return int(self.l1.shape[0])


def _springs(leg: Leg) -> tuple[NDArray, NDArray]:
    k, rest = np.zeros(2), np.zeros(2)
    for s in leg.springs:
        j = JOINTS.index(s.joint)
        k[j] += s.k
        rest[j] += s.k * s.rest
    return k, rest


def leg_batch_from_legs(legs: Sequence[Leg], takeoffs: Sequence) -> LegBatch:
    """Stack validated legs of one structure and their take-offs into a :class:`LegBatch`.

    Parameters
    ----------
    legs : sequence of Leg
        At least one; the same muscle names, bodies and force law (``'chou'``).
    takeoffs : sequence of TakeoffPlan
        :func:`pamleg.motion.takeoff.plan_takeoff` of each leg (the same number of samples).

    Returns
    -------
    LegBatch

    Raises
    ------
    ValueError
        If the legs differ in structure or the take-offs in their number of samples.
    """
    if not legs or len(legs) != len(takeoffs):
        raise ValueError("one take-off per leg, at least one leg")
    first = legs[0]
    names = first.muscle_names
    geo = [path_arrays(leg.muscles, leg.segments.l2) for leg in legs]
    for leg, g, tk in zip(legs, geo, takeoffs, strict=True):
        if leg.muscle_names != names or not np.array_equal(g.body, geo[0].body):
            raise ValueError("every leg of a batch has the same muscles on the same bodies")
        if any(m.law != "chou" for m in leg.muscles):
            raise ValueError("a batch holds legs whose muscles all follow Chou's law")
        if tk.t.shape != takeoffs[0].t.shape:
            raise ValueError("every take-off of a batch has the same number of samples")
    springs = [_springs(leg) for leg in legs]
    betas = [beta_coefficients(parameter(leg.muscles, "alpha0")) for leg in legs]
    body = first.body
    same_t = all(np.array_equal(tk.t, takeoffs[0].t) for tk in takeoffs)
    same = same_t and all(np.array_equal(tk.acceleration, takeoffs[0].acceleration)
                          for tk in takeoffs)
    force = (None if body is None else ground_reaction(takeoffs[0], body) if same
             else np.stack([ground_reaction(tk, body) for tk in takeoffs]))
    torque = (None if body is None
              else np.stack([takeoff_dynamics(tk).total_torque for tk in takeoffs]))
    return LegBatch(
        names=names, law="chou", body=geo[0].body.copy(),
        local=np.stack([g.local for g in geo]),
        l1=np.array([leg.segments.l1 for leg in legs]),
        l2=np.array([leg.segments.l2 for leg in legs]),
        l3=np.array([leg.segments.l3 for leg in legs]),
        l0=np.stack([parameter(leg.muscles, "l0") for leg in legs]),
        area=np.stack([piston_area(parameter(leg.muscles, "d0")) for leg in legs]),
        beta1=np.stack([np.asarray(b[0], float) for b in betas]),
        beta2=np.stack([np.asarray(b[1], float) for b in betas]),
        p_max=np.stack([parameter(leg.muscles, "p_max") for leg in legs]),
        max_contraction=np.stack([parameter(leg.muscles, "max_contraction") for leg in legs]),
        spring_k=np.stack([s[0] for s in springs]),
        spring_rest_torque=np.stack([s[1] for s in springs]),
        t=(np.asarray(takeoffs[0].t, float).copy() if same_t
           else np.stack([np.asarray(tk.t, float) for tk in takeoffs])),
        knee=np.stack([tk.knee for tk in takeoffs]),
        hip=np.stack([tk.hip for tk in takeoffs]),
        force=force, torque_needed=torque)
