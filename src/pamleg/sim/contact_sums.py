"""The floor's force on each foot from MuJoCo's contacts, summed per leg (compiled).

One pass over ``data.contact`` gives, for every leg of a model (one leg, or
the copies of :mod:`pamleg.sim.landing_batch`), the ground reaction on its
foot in world ``(x, z)``, whether the foot carries a normal force, whether a
trunk geom touches the floor, and the deepest penetration of its contacts.

A contact's force in its own frame is ``efc_force[efc_address : +dim]``
with the elliptic friction cone every pamleg model uses (what
``mujoco.mj_contactForce`` returns there; a pyramidal cone would need its
conversion): the normal ``f0`` and the tangential ``f1, f2``.  The frame's
rows are the normal (from geom 1 to geom 2) and the two tangents, so the
force geom 1 exerts on geom 2 is ``f0 n + f1 t1 + f2 t2`` in world
coordinates; on the foot it has the sign ``-1`` where the foot is geom 1.
MuJoCo's documentation, "Contact" (``mjContact``) and ``mj_contactForce``.

:class:`pamleg.sim.engine.Simulator` (its :meth:`~pamleg.sim.engine.Simulator.contact`)
and the batched landings' compiled record call it (plain Python without
numba); ``tests/sim/test_contact_sums.py`` compares it with MuJoCo's
``mj_contactForce`` contact by contact.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..core.jit import JIT, compile_once

__all__ = ["FOOT", "NOT_A_LEG", "OTHER", "TRUNK", "compile_kernels", "contact_sums",
           "geom_tables"]

#: :func:`contact_sums`' kinds of geom: a leg's other geoms, its foot, its trunk.
OTHER, FOOT, TRUNK = 0, 1, 2
#: The slot of a geom on no leg (the floor).
NOT_A_LEG = -1


def contact_sums(geom, dist, frame, dim, efc_address, efc_force, floor, geom_slot, geom_kind,
                 fx, fz, on, trunk, depth) -> None:  # pragma: no cover - compiled
    """Per leg: foot force ``(fx, fz)`` N, ``on``, ``trunk``, ``depth`` m (written in place).

    Parameters
    ----------
    geom : ndarray of int, ``(ncon, 2)``
        ``data.contact.geom``.
    dist : ndarray, m, ``(ncon,)``
        ``data.contact.dist`` (negative: penetration).
    frame : ndarray, ``(ncon, 9)``
        ``data.contact.frame``.
    dim : ndarray of int, ``(ncon,)``
        ``data.contact.dim``.
    efc_address : ndarray of int, ``(ncon,)``
        ``data.contact.efc_address`` (-1: the contact has no constraint rows).
    efc_force : ndarray, N
        ``data.efc_force``.
    floor : int
        The floor's geom.
    geom_slot : ndarray of int, ``(ngeom,)``
        The leg each geom belongs to (:data:`NOT_A_LEG` for the floor).
    geom_kind : ndarray of int, ``(ngeom,)``
        :data:`OTHER`, :data:`FOOT` or :data:`TRUNK`.
    fx, fz, depth : ndarray, ``(S,)``
        Out: per leg.
    on, trunk : ndarray of bool, ``(S,)``
        Out: per leg.
    """
    for s in range(fx.shape[0]):
        fx[s] = fz[s] = depth[s] = 0.0
        on[s] = trunk[s] = False
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        other = g2 if g1 == floor else g1
        s = geom_slot[other]
        if s < 0:
            continue
        depth[s] = max(depth[s], -dist[i])
        if floor != g1 and floor != g2:
            continue
        if geom_kind[other] == FOOT:
            a = efc_address[i]
            b0 = b1 = b2 = 0.0
            if a >= 0:
                b0 = efc_force[a]
                if dim[i] >= 3:
                    b1, b2 = efc_force[a + 1], efc_force[a + 2]
            sign = -1.0 if g1 == other else 1.0
            fx[s] += sign * (b0 * frame[i, 0] + b1 * frame[i, 3] + b2 * frame[i, 6])
            fz[s] += sign * (b0 * frame[i, 2] + b1 * frame[i, 5] + b2 * frame[i, 8])
            on[s] = on[s] or b0 > 0.0
        elif geom_kind[other] == TRUNK:
            trunk[s] = True


def geom_tables(ngeom: int, floor: int, legs: list[dict[int, int]]) -> tuple[NDArray, NDArray]:
    """:func:`contact_sums`' ``geom_slot`` and ``geom_kind`` for a model's legs.

    Parameters
    ----------
    ngeom : int
        The model's geoms.
    floor : int
        The floor's geom.
    legs : list of dict
        Per leg, geom -> kind (:data:`OTHER`, :data:`FOOT`, :data:`TRUNK`).

    Returns
    -------
    geom_slot, geom_kind : ndarray of int, ``(ngeom,)``
    """
    slot = np.full(ngeom, NOT_A_LEG, np.int64)
    kind = np.full(ngeom, OTHER, np.int64)
    for s, geoms in enumerate(legs):
        for g, k in geoms.items():
            slot[g], kind[g] = s, k
    slot[floor] = NOT_A_LEG
    return slot, kind


_compiled: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    global contact_sums
    contact_sums = njit(**JIT)(contact_sums)
    return True


def compile_kernels() -> bool:
    """Compile :func:`contact_sums`, once.

    Returns
    -------
    bool
        Whether numba is usable (else it stays plain Python).
    """
    return compile_once(_compiled, _build)
