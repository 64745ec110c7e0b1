"""Muscle paths: length ``l(q)``, moment arms ``g = dl/dq`` and ``H = d2l/dq2``.

A muscle is the straight line between two points fixed in two bodies of the
planar chain trunk -(hip)- thigh -(knee)- shank (frames in
:mod:`pamleg.model.muscles`).  With ``d = P_ins(q) - P_org(q)`` and
``l = |d|`` (ERRATA 3 and 4 generalised to any muscle set, ERRATA 23):

    g_i  = d . d_i / l
    H_ij = (d_i . d_j + d . d_ij - g_i g_j) / l

where ``d_i = dd/dq_i``.  A point at ``(u, v)`` (along, across) in a body
turned by ``phi`` sits at ``u a + v c`` with ``a = (-sin phi, -cos phi)``,
``c = (cos phi, -sin phi)``; ``da/dphi = -c``, ``dc/dphi = a``.  The thigh
turns by ``phi = q_hip``, the shank by ``q_knee + q_hip`` about the knee at
``l2 a_thigh``.  Joint vectors are ordered (knee, hip) as in Eq. (10)-(11).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..model import BODIES, Muscle

__all__ = ["MuscleGeometry", "MusclePaths", "attachment_points", "muscle_paths",
           "path_arrays", "paths_from_geometry"]


class _HasMuscles(Protocol):
    @property
    def segments(self):  # noqa: ANN201 - any object with l2
        ...

    @property
    def muscles(self) -> tuple[Muscle, ...]: ...


@dataclass(frozen=True)
class MuscleGeometry:
    """The attachment data of a muscle set as arrays along the muscle axis.

    Attributes
    ----------
    names : tuple of str
        Muscle names, the labels of the muscle axis.
    body : ndarray of int, ``(2, M)``
        Body index (:data:`pamleg.model.BODIES`) of origin (row 0) and insertion (row 1).
    local : ndarray, m, ``(2, M, 2)``
        ``(along, across)`` of origin and insertion in their bodies' frames.
    l2 : float, m
        Thigh length (hip to knee).
    """

    names: tuple[str, ...]
    body: NDArray
    local: NDArray
    l2: float


def path_arrays(muscles: Sequence[Muscle], l2: float) -> MuscleGeometry:
    """Gather a muscle set's attachments into arrays.

    Parameters
    ----------
    muscles : sequence of Muscle
    l2 : float, m
        Thigh length.

    Returns
    -------
    MuscleGeometry
    """
    ends = [(m.origin, m.insertion) for m in muscles]
    body = np.array([[BODIES.index(e[k].body) for e in ends] for k in (0, 1)],
                    dtype=np.intp).reshape(2, len(ends))
    local = np.array([[(e[k].along, e[k].across) for e in ends] for k in (0, 1)],
                     dtype=float).reshape(2, len(ends), 2)
    return MuscleGeometry(tuple(m.name for m in muscles), body, local, float(l2))


def _body_frames(knee: NDArray, hip: NDArray, l2: float):
    """Per body: (origin, d origin/dq, d2 origin/dq2, a, c, dphi/dq) with shapes (..., 2)."""
    sh, ch = np.sin(hip), np.cos(hip)
    ss, cs = np.sin(knee + hip), np.cos(knee + hip)
    zero, one = np.zeros_like(sh), np.ones_like(sh)
    a_t = np.stack([-sh, -ch], -1)
    c_t = np.stack([ch, -sh], -1)
    a_s = np.stack([-ss, -cs], -1)
    c_s = np.stack([cs, -ss], -1)
    z2 = np.zeros(sh.shape + (2,))
    # body frames: trunk fixed, thigh turned by hip, shank by knee + hip about the knee
    a = np.stack([np.broadcast_to(np.array([0.0, -1.0]), a_t.shape), a_t, a_s], -2)
    c = np.stack([np.broadcast_to(np.array([1.0, 0.0]), a_t.shape), c_t, c_s], -2)
    origin = np.stack([z2, z2, l2 * a_t], -2)                     # (..., 3, 2)
    # d origin / d(knee, hip): (..., 3, 2 coords, 2 joints); only the knee point moves (hip)
    d_origin = np.zeros(sh.shape + (3, 2, 2))
    d_origin[..., 2, :, 1] = -l2 * c_t
    dd_origin = np.zeros(sh.shape + (3, 2))                       # d2/dhip2 only
    dd_origin[..., 2, :] = -l2 * a_t
    # d phi / d(knee, hip) per body: trunk (0, 0), thigh (0, 1), shank (1, 1)
    dphi = np.stack([np.stack([zero, zero], -1), np.stack([zero, one], -1),
                     np.stack([one, one], -1)], -2)               # (..., 3, 2)
    return origin, d_origin, dd_origin, a, c, dphi


def attachment_points(geometry: MuscleGeometry, knee: ArrayLike, hip: ArrayLike
                      ) -> NDArray:
    """World positions of every muscle's origin and insertion.

    Parameters
    ----------
    geometry : MuscleGeometry
    knee, hip : array_like, rad

    Returns
    -------
    ndarray, m, ``broadcast(knee, hip).shape + (2, M, 2)``
        ``[..., 0, m]`` the origin, ``[..., 1, m]`` the insertion of muscle m, as (x, y).
    """
    knee, hip = np.broadcast_arrays(np.asarray(knee, float), np.asarray(hip, float))
    origin, _, _, a, c, _ = _body_frames(knee, hip, geometry.l2)
    b = geometry.body                                              # (2, M)
    u = geometry.local[..., 0, None]                               # (2, M, 1)
    v = geometry.local[..., 1, None]
    return origin[..., b, :] + u * a[..., b, :] + v * c[..., b, :]


def _points(geometry: MuscleGeometry, knee: NDArray, hip: NDArray):
    """Points, first and second derivatives of both ends: (..., 2, M, 2[, 2[, 2]])."""
    origin, d_origin, dd_origin, a, c, dphi = _body_frames(knee, hip, geometry.l2)
    b = geometry.body
    u = geometry.local[..., 0, None]                               # (2, M, 1)
    v = geometry.local[..., 1, None]
    A, C = a[..., b, :], c[..., b, :]                              # (..., 2, M, 2)
    w = u * A + v * C                                              # point rel. body origin
    w1 = -u * C + v * A                                            # d w / d phi
    P = origin[..., b, :] + w
    dphi_b = dphi[..., b, :]                                       # (..., 2, M, 2 joints)
    # dP/dq_j = d origin/dq_j + w1 dphi/dq_j                       (..., 2, M, 2 coords, 2 joints)
    dP = d_origin[..., b, :, :] + w1[..., :, None] * dphi_b[..., None, :]
    # d2P/dq_i dq_j = d2 origin + (-w) dphi_i dphi_j               (..., 2, M, 2, 2, 2)
    ddP = -w[..., :, None, None] * (dphi_b[..., None, :, None] * dphi_b[..., None, None, :])
    ddP[..., :, 1, 1] += dd_origin[..., b, :]
    return P, dP, ddP


@dataclass(frozen=True)
class MusclePaths:
    """Lengths and moment arms of a muscle set at given postures.

    Axes: posture shape ``S = broadcast(knee, hip).shape``, then ``M`` muscles
    (labels :attr:`names`), then joints (knee, hip).

    Attributes
    ----------
    names : tuple of str
    length : ndarray, m, ``S + (M,)``
    moment_arm : ndarray, m/rad, ``S + (M, 2)``
        ``g = dl/dq``; the muscle's torque is ``-F g``.
    hessian : ndarray, m/rad^2, ``S + (M, 2, 2)``
        ``H = d2l/dq2``, symmetric.
    """

    names: tuple[str, ...]
    length: NDArray
    moment_arm: NDArray
    hessian: NDArray

    def index(self, name: str) -> int:
        """Position of muscle `name` on the muscle axis.

        Parameters
        ----------
        name : str

        Returns
        -------
        int
        """
        return self.names.index(name)


def muscle_paths(leg: _HasMuscles, knee: ArrayLike, hip: ArrayLike) -> MusclePaths:
    """Length, moment arms and Hessian of every muscle of `leg` (ERRATA 23).

    Parameters
    ----------
    leg : Leg
        Any object with ``segments`` (for ``l2``) and ``muscles``.
    knee, hip : array_like, rad
        Joint angles theta2, theta3 of Eq. (10).

    Returns
    -------
    MusclePaths
        Arrays of shape ``broadcast(knee, hip).shape + (M, ...)``.
    """
    geometry = path_arrays(leg.muscles, leg.segments.l2)
    return paths_from_geometry(geometry, knee, hip)


def paths_from_geometry(geometry: MuscleGeometry, knee: ArrayLike, hip: ArrayLike
                        ) -> MusclePaths:
    """:func:`muscle_paths` on gathered arrays (see :func:`path_arrays`).

    Parameters
    ----------
    geometry : MuscleGeometry
    knee, hip : array_like, rad

    Returns
    -------
    MusclePaths
    """
    knee, hip = np.broadcast_arrays(np.asarray(knee, float), np.asarray(hip, float))
    P, dP, ddP = _points(geometry, knee, hip)
    d = P[..., 1, :, :] - P[..., 0, :, :]                          # (..., M, 2)
    dd = dP[..., 1, :, :, :] - dP[..., 0, :, :, :]                 # (..., M, 2c, 2j)
    ddd = ddP[..., 1, :, :, :, :] - ddP[..., 0, :, :, :, :]        # (..., M, 2c, 2j, 2j)
    l = np.sqrt(np.einsum("...c,...c->...", d, d))
    g = np.einsum("...c,...cj->...j", d, dd) / l[..., None]
    H = (np.einsum("...ci,...cj->...ij", dd, dd) + np.einsum("...c,...cij->...ij", d, ddd)
         - g[..., :, None] * g[..., None, :]) / l[..., None, None]
    return MusclePaths(geometry.names, l, g, H)
