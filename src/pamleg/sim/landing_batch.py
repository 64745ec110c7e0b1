"""Landing trials in batches: several legs in one MuJoCo model, one step for all.

:func:`batch_model` compiles ``n`` copies of a leg's model
(:func:`pamleg.sim.mjcf.mjcf_xml`) into one ``MjModel`` with one floor.  The
copies never touch one another (their geoms collide with the floor only:
``contype = 2``, ``conaffinity = 0``, the floor's ``conaffinity = 2``) and
MuJoCo's constraint islands solve each copy's contacts and limits on their
own, so a copy moves as the leg alone does (to rounding: the same states to
about 1e-15 m over a landing in the tests).

:func:`run_batched` lands a list of trials (:mod:`pamleg.sim.landing_trials`'s
jobs) ``pam`` and ``impedance`` on such a model, each copy a slot that takes
the next trial when its own ends (trials end at different times).  Each step
is ``mj_step1``, one compiled call of :func:`pamleg.sim.engine`'s force kernel
for every muscle of every copy (the lag and the muscle's law), ``mj_step2``,
and one compiled call that records every slot's row (what
:func:`pamleg.sim.landing_verdict.landing_metrics` reads), decides each slot's
touchdown, settling and end as :func:`pamleg.sim.landing_trials.land` does,
and sets the next step's impedance landing torque
(:meth:`pamleg.sim.control.ImpedanceController.landing_torque`, the same
``tau = offset + (K_land - K_springs)(q_land - q) - D qd``).  Each finished
trial is judged by ``landing_metrics`` as a single landing is.

A trial that a single landing would end with an error (no touchdown, a body
too deep, a torque NaN or huge, a state MuJoCo would reset as diverged) is
run again alone by the caller, so its result is the single landing's.  The
batched model does not reset itself (``mjDSBL_AUTORESET``): each copy's
positions, velocities and accelerations are tested after every step as
MuJoCo tests them (NaN or above ``mjMAXVAL``, 1e10), and a diverged copy is
parked before the next step, so the others go on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..core.jit import JIT, compile_once
from ..forcelaw.kernel_set import law_set
from . import contact_sums as cs
from . import engine
from .control import ImpedanceController
from .engine import MAX_PENETRATION, SimulationError, Simulator, sim_settings, step_time
from .mjcf import SimModel, mjcf_xml
from .recorder import Recorder

__all__ = ["BATCH_SLOTS", "BatchModel", "batch_model", "run_batched"]

#: Legs per batched model (slots): the Python work of a step is shared by this many.
BATCH_SLOTS = 16

#: A park height for a slot without a trial, m: it falls freely, far from the floor.
_PARK_HEIGHT = 1000.0

#: The smallest model whose running trials move to one of half as many copies
#: (below, compiling the smaller model costs about what its steps save).
_MIN_MOVE = 8

# slot status after a step
_RUNNING, _SETTLED, _ENDED, _ALONE = 0, 1, 2, 3


@dataclass(frozen=True)
class BatchModel:
    """``n`` copies of a leg in one MuJoCo model, and each copy's indices.

    Attributes
    ----------
    sim : SimModel
        The single leg's model (copy ``i``'s part ``x`` is named ``c{i}_x``, copy 0 as alone).
    model : mujoco.MjModel
    n : int
    qpos0, dof0 : ndarray of int, ``(n,)``
        Each copy's first ``qpos`` and ``qvel`` index (its joints follow in the leg's order).
    tendon, actuator : ndarray of int, ``(n, M)``
        Each copy's muscle tendons and their motors.
    motor : ndarray of int, ``(n, 2)``
        Each copy's knee and hip motors.
    foot_site : ndarray of int, ``(n,)``
    geom_slot, geom_kind : ndarray of int, ``(ngeom,)``
        The copy of each geom and its kind (:func:`pamleg.sim.contact_sums.geom_tables`).
    """

    sim: SimModel
    model: mujoco.MjModel
    n: int
    qpos0: NDArray
    dof0: NDArray
    tendon: NDArray
    actuator: NDArray
    motor: NDArray
    foot_site: NDArray
    geom_slot: NDArray
    geom_kind: NDArray


def batch_model(sim: SimModel, n: int) -> BatchModel:
    """Compile `n` copies of `sim`'s leg into one model with one floor.

    Parameters
    ----------
    sim : SimModel
        A free (not fixed-base) leg's model.
    n : int
        Copies, at least 1.

    Returns
    -------
    BatchModel
    """
    xml = mjcf_xml(sim.leg)
    spec = mujoco.MjSpec.from_string(xml)
    for i in range(1, n):
        child = mujoco.MjSpec.from_string(xml)
        child.delete(child.geom("floor"))
        spec.worldbody.add_frame().attach_body(child.body("trunk"), f"c{i}_", "")
    model = spec.compile()
    # a diverging copy must not reset the others: each copy's state is checked instead
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    pre = ["" if i == 0 else f"c{i}_" for i in range(n)]
    first = min(sim.joint_qpos, key=sim.joint_qpos.get)
    names = sim.leg.muscle_names
    kinds = (("trunk", cs.TRUNK), ("thigh", cs.OTHER), ("shank", cs.OTHER), ("foot", cs.FOOT))
    slot, kind = cs.geom_tables(model.ngeom, model.geom("floor").id,
                                [{model.geom(p + g).id: k for g, k in kinds} for p in pre])
    return BatchModel(
        sim=sim, model=model, n=n,
        qpos0=np.array([model.joint(p + first).qposadr[0] for p in pre], np.int64),
        dof0=np.array([model.joint(p + first).dofadr[0] for p in pre], np.int64),
        tendon=np.array([[model.tendon(p + m).id for m in names] for p in pre], np.int64),
        actuator=np.array([[model.actuator(f"{p}pam_{m}").id for m in names] for p in pre],
                          np.int64).reshape(n, len(names)),
        motor=np.array([[model.actuator(f"{p}torque_{j}").id for j in ("knee", "hip")]
                        for p in pre], np.int64),
        foot_site=np.array([model.site(p + "foot").id for p in pre], np.int64),
        geom_slot=slot, geom_kind=kind)


# --------------------------------------------------------------------------- compiled parts


def _torques(s, active, imp, qpos, qvel, qpos0, dof0, iq, iv, on_last, ql, K, Dg, Df, og,
             of, motor, ctrl, status):  # pragma: no cover - compiled
    """The impedance landing torque of slot `s` for the next step (``landing_torque``)."""
    if not (active[s] and imp[s]):
        ctrl[motor[s, 0]] = 0.0
        ctrl[motor[s, 1]] = 0.0
        return
    e0 = ql[s, 0] - qpos[qpos0[s] + iq[0]]
    e1 = ql[s, 1] - qpos[qpos0[s] + iq[1]]
    w0 = qvel[dof0[s] + iv[0]]
    w1 = qvel[dof0[s] + iv[1]]
    if on_last[s]:
        D, off = Dg, og
    else:
        D, off = Df, of
    t0 = off[s, 0] + (K[s, 0, 0] * e0 + K[s, 0, 1] * e1) - (D[s, 0, 0] * w0 + D[s, 0, 1] * w1)
    t1 = off[s, 1] + (K[s, 1, 0] * e0 + K[s, 1, 1] * e1) - (D[s, 1, 0] * w0 + D[s, 1, 1] * w1)
    if not (abs(t0) < 1e10 and abs(t1) < 1e10):  # NaN fails too: the single landing raises
        status[s] = 3
    ctrl[motor[s, 0]] = t0
    ctrl[motor[s, 1]] = t1


def _record(active, qpos, qvel, qacc, site_xpos, geom, dist, frame, dim, efc_adr, efc_force,
            geom_slot, geom_kind, floor, qpos0, dof0, foot_site, nq1, nv1, R_qpos, R_qvel, R_foot,
            R_grf, R_on, R_trunk, krow, touchdown, below, settle, imp, iq, iv, ql, K, Dg, Df, og,
            of, motor, ctrl, status):  # long: one pass over the slots
    # pragma: no cover - compiled
    """Every active slot's row after a step, its touchdown, settling and end; next torques.

    The contacts' sums per slot come from :func:`pamleg.sim.contact_sums.contact_sums`.
    ``settle``: ``n_wait, n_land, dt, hold, settle_speed, vx, vz`` (vx, vz
    the trunk's local dof indices, as floats).
    """
    S = active.shape[0]
    ended = 0
    fx = np.zeros(S)
    fz = np.zeros(S)
    on = np.zeros(S, np.bool_)
    trunk = np.zeros(S, np.bool_)
    depth = np.zeros(S)
    cs.contact_sums(geom, dist, frame, dim, efc_adr, efc_force, floor, geom_slot, geom_kind, fx,
                    fz, on, trunk, depth)
    n_wait, n_land, dt, hold, speed_limit = (int(settle[0]), int(settle[1]), settle[2],
                                             settle[3], settle[4])
    vx, vz = int(settle[5]), int(settle[6])
    for s in range(S):
        if not active[s] or status[s] != 0:
            continue
        bad = depth[s] > settle[7]
        for x in range(nv1):  # MuJoCo's own test of a diverged state (mjMAXVAL)
            j = dof0[s] + x
            if not (abs(qvel[j]) <= 1e10 and abs(qacc[j]) <= 1e10):
                bad = True
        for x in range(nq1):
            if not abs(qpos[qpos0[s] + x]) <= 1e10:
                bad = True
        if bad:  # too deep, or diverged: the single landing raises
            status[s] = 3
            ended += 1
            continue
        k = krow[s]
        R_qpos[s, k] = qpos[qpos0[s]:qpos0[s] + nq1]
        R_qvel[s, k] = qvel[dof0[s]:dof0[s] + nv1]
        R_foot[s, k] = site_xpos[foot_site[s]]
        R_grf[s, k, 0] = fx[s]
        R_grf[s, k, 1] = fz[s]
        R_on[s, k] = on[s]
        R_trunk[s, k] = trunk[s]
        krow[s] = k + 1
        if touchdown[s] < 0:
            if on[s]:
                touchdown[s] = k
            elif k + 1 > n_wait:
                status[s] = 3  # no touchdown: the single landing raises
                ended += 1
                continue
        else:
            if math.hypot(qvel[dof0[s] + vx], qvel[dof0[s] + vz]) < speed_limit:
                below[s] += dt
                if below[s] >= hold - 0.5 * dt:
                    status[s] = 1
            else:
                below[s] = 0.0
            if status[s] == 0 and k - touchdown[s] >= n_land:
                status[s] = 2
        if status[s] == 0 and k >= n_wait + n_land:
            status[s] = 1 if below[s] >= hold - 0.5 * dt else 2
        if status[s] == 0:
            _torques(s, active, imp, qpos, qvel, qpos0, dof0, iq, iv, R_on[:, k], ql, K, Dg,
                     Df, og, of, motor, ctrl, status)
        ended += status[s] != 0
    return ended


_compiled: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    global _torques, _record
    if not engine.compile_kernels():
        return False
    _torques = njit(**JIT)(_torques)
    _record = njit(**JIT)(_record)
    return True


def _compile() -> bool:
    return compile_once(_compiled, _build)


@lru_cache(maxsize=8)
def _times(n: int, dt: float) -> NDArray:
    """Each row's time, as the single landing's clock (:func:`pamleg.sim.engine.step_time`)."""
    return np.array([step_time(j, dt) for j in range(n)])


# --------------------------------------------------------------------------- the batch


class _Batch:
    """The slots' state: the model's data, the compiled calls' arrays, each slot's trial."""

    def __init__(self, bm: BatchModel, rows: int, start_state: Callable, single: Simulator):
        sim, leg, n = bm.sim, bm.sim.leg, bm.n
        self.bm, self.rows, self.start_state = bm, rows, start_state
        self.data = d = mujoco.MjData(bm.model)
        # views into MuJoCo's memory (valid as long as `data` lives), as the engine keeps them
        self.qpos, self.qvel, self.qacc, self.site_xpos = d.qpos, d.qvel, d.qacc, d.site_xpos
        self.ten_length, self.ctrl = d.ten_length, d.ctrl
        self.single = single
        laws = law_set(leg.muscles)
        M = len(leg.muscles)
        self.laws = (np.tile(laws.code, n), np.tile(laws.prm, (n, 1)), laws.P, laws.E, laws.Q)
        f = self.single.forces
        self.lo, self.hi = np.tile(f.lo, n), np.tile(f.hi, n)
        self.ten_idx = np.ascontiguousarray(bm.tendon.reshape(-1))
        self.act_idx = np.ascontiguousarray(bm.actuator.reshape(-1))
        self.pressure, self.cmd, self.tension = np.zeros(n * M), np.zeros(n * M), np.zeros(n * M)
        self.M = M
        nq1, nv1 = sim.model.nq, sim.model.nv
        self.R = (np.zeros((n, rows, nq1)), np.zeros((n, rows, nv1)), np.zeros((n, rows, 3)),
                  np.zeros((n, rows, 2)), np.zeros((n, rows), np.bool_),
                  np.zeros((n, rows), np.bool_))
        self.krow, self.touchdown = np.zeros(n, np.int64), np.full(n, -1, np.int64)
        self.below, self.status = np.zeros(n), np.zeros(n, np.int64)
        self.active, self.imp = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
        self.ql, self.og, self.of = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
        self.K, self.Dg, self.Df = np.zeros((n, 2, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2, 2))
        qa, va = sim.joint_qpos, sim.joint_dof
        q0, v0 = min(qa.values()), min(va.values())
        self.iq = np.array([qa["knee"] - q0, qa["hip"] - q0], np.int64)
        self.iv = np.array([va["knee"] - v0, va["hip"] - v0], np.int64)
        self.park_z = qa["trunk_z"] - q0
        self.job: list[int | None] = [None] * n
        self.running = 0
        for s in range(n):
            self.park(s)

    def park(self, s: int) -> None:
        """Slot `s` without a trial: high above the floor, at rest, no force."""
        bm, d, M = self.bm, self.data, self.M
        nq1, nv1 = self.bm.sim.model.nq, self.bm.sim.model.nv
        d.qpos[bm.qpos0[s]:bm.qpos0[s] + nq1] = bm.sim.model.qpos0
        d.qpos[bm.qpos0[s] + self.park_z] = _PARK_HEIGHT
        d.qvel[bm.dof0[s]:bm.dof0[s] + nv1] = 0.0
        d.qacc_warmstart[bm.dof0[s]:bm.dof0[s] + nv1] = 0.0  # a diverged copy's may be NaN
        self.pressure[s * M:(s + 1) * M] = 0.0
        self.cmd[s * M:(s + 1) * M] = 0.0
        d.ctrl[bm.motor[s]] = 0.0
        self.running -= int(self.active[s])
        self.active[s], self.imp[s], self.job[s] = False, False, None

    def start(self, s: int, index: int, state, q: NDArray, cmd: NDArray | None,  # noqa: ANN001
              ctl: ImpedanceController | None) -> None:
        """Slot `s` takes trial `index`: the single landing's start state and first row."""
        one, d, bm, M = self.single, self.data, self.bm, self.M
        self.start_state(one, state, q, cmd)
        c = one.contact()  # SimulationError (too deep) goes to the caller: run alone
        nq1, nv1 = bm.sim.model.nq, bm.sim.model.nv
        d.qpos[bm.qpos0[s]:bm.qpos0[s] + nq1] = one.data.qpos
        d.qvel[bm.dof0[s]:bm.dof0[s] + nv1] = one.data.qvel
        d.qacc_warmstart[bm.dof0[s]:bm.dof0[s] + nv1] = one.data.qacc_warmstart
        self.pressure[s * M:(s + 1) * M] = one.pressure
        self.cmd[s * M:(s + 1) * M] = 0.0 if cmd is None else cmd
        R = self.R
        R[0][s, 0], R[1][s, 0] = one.data.qpos, one.data.qvel
        R[2][s, 0], R[3][s, 0] = one.data.site_xpos[bm.sim.foot_site], c.force
        R[4][s, 0], R[5][s, 0] = c.on_ground, c.trunk
        self.krow[s], self.touchdown[s] = 1, 0 if c.on_ground else -1
        self.running += int(not self.active[s])
        self.below[s], self.status[s], self.active[s] = 0.0, _RUNNING, True
        self.imp[s], self.job[s] = ctl is not None, index
        if ctl is not None:
            (self.ql[s], self.K[s], self.Dg[s], self.Df[s], self.og[s],
             self.of[s]) = ctl.landing_terms()
        self.torques(s)

    def fill(self, s: int, queue: list[int], starts: Any, alone: list[int]) -> None:
        """Slot `s` takes the next trial of `queue` that starts well (else it is parked).

        A trial a single landing would end at its start (a body too deep, a
        NaN or huge first torque) goes to `alone`.
        """
        while queue:
            i = queue.pop()
            try:
                self.start(s, i, *starts[i])
            except SimulationError:
                alone.append(i)
                continue
            if self.status[s] == _RUNNING:
                return
            alone.append(i)
            self.park(s)
        self.park(s)

    def torques(self, s: int) -> None:
        bm, d = self.bm, self.data
        _torques(s, self.active, self.imp, d.qpos, d.qvel, bm.qpos0, bm.dof0, self.iq, self.iv,
                 self.R[4][:, 0], self.ql, self.K, self.Dg, self.Df, self.og, self.of, bm.motor,
                 d.ctrl, self.status)

    def step(self, settle: NDArray) -> int:
        """One step of every slot: how many ended (-1: MuJoCo reset every copy, diverged)."""
        m, d, bm = self.bm.model, self.data, self.bm
        t0 = d.time
        mujoco.mj_step1(m, d)
        engine.forces_kernel(self.ten_length, self.ten_idx, self.pressure, self.cmd,
                             self.single.decay, *self.laws, self.lo, self.hi, self.tension,
                             self.ctrl, self.act_idx)
        mujoco.mj_step2(m, d)
        if d.time < t0 + 0.5 * self.single.dt:
            return -1
        con = d.contact
        return _record(self.active, self.qpos, self.qvel, self.qacc, self.site_xpos, con.geom,
                       con.dist, con.frame, con.dim, con.efc_address, d.efc_force, bm.geom_slot,
                       bm.geom_kind,
                       bm.sim.floor_geom, bm.qpos0, bm.dof0, bm.foot_site, bm.sim.model.nq,
                       bm.sim.model.nv, *self.R, self.krow, self.touchdown, self.below, settle,
                       self.imp, self.iq, self.iv, self.ql, self.K, self.Dg, self.Df, self.og,
                       self.of, bm.motor, self.ctrl, self.status)

    def move_to(self, other: _Batch) -> None:
        """Every running trial into the slots of `other` (a smaller model), state and rows.

        The next step starts from the copied positions, velocities, warm start
        (``qacc_warmstart``, the constraint solver's only memory) and controls.
        """
        a, b = self.bm, other.bm
        nq1, nv1, M = a.sim.model.nq, a.sim.model.nv, self.M
        for j, s in enumerate(np.flatnonzero(self.active)):
            for src, dst, i0, i1, n in ((self.qpos, other.qpos, a.qpos0[s], b.qpos0[j], nq1),
                                        (self.qvel, other.qvel, a.dof0[s], b.dof0[j], nv1),
                                        (self.data.qacc_warmstart, other.data.qacc_warmstart,
                                         a.dof0[s], b.dof0[j], nv1),
                                        (self.pressure, other.pressure, s * M, j * M, M),
                                        (self.cmd, other.cmd, s * M, j * M, M)):
                dst[i1:i1 + n] = src[i0:i0 + n]
            other.ctrl[b.motor[j]] = self.ctrl[a.motor[s]]
            for name in ("krow", "touchdown", "below", "status", "active", "imp", "ql", "K",
                         "Dg", "Df", "og", "of"):
                getattr(other, name)[j] = getattr(self, name)[s]
            for src, dst in zip(self.R, other.R, strict=True):
                dst[j] = src[s]
            other.job[j] = self.job[s]
        other.running = self.running

    def result(self, s: int, judge: Callable) -> dict[str, Any]:  # noqa: ANN001
        """The finished trial of slot `s` as the single landing's result."""
        k = int(self.krow[s])
        rec = Recorder(self.single, k, full=False)
        rec.k = k
        rec.t[:] = _times(self.rows, self.single.dt)[:k]
        rec.qpos[:], rec.qvel[:], rec.foot[:] = (self.R[0][s, :k], self.R[1][s, :k],
                                                 self.R[2][s, :k])
        rec.grf[:], rec.on[:], rec.trunk[:] = self.R[3][s, :k], self.R[4][s, :k], self.R[5][s, :k]
        td = int(self.touchdown[s])
        rec.phase[:] = 1
        rec.phase[td:] = 2
        return judge(self.bm.sim, rec, td, bool(self.status[s] == _SETTLED))


def _settle_terms(sim: SimModel, wait: float) -> tuple[int, NDArray]:
    """The rows a trial may need, and :func:`_record`'s ``settle`` array (``[sim]``'s terms)."""
    st = sim_settings(sim.leg)
    dt = float(sim.model.opt.timestep)
    n_wait = int(math.ceil(wait / dt))
    n_land = int(math.ceil(st.landing_time / dt))
    v0 = min(sim.joint_dof.values())
    return 2 + n_wait + n_land, np.array(
        [n_wait, n_land, dt, float(st.settle_hold), float(st.settle_speed),
         sim.joint_dof["trunk_x"] - v0, sim.joint_dof["trunk_z"] - v0, MAX_PENETRATION], float)


def run_batched(models: Callable[[int], BatchModel], slots: int, jobs: Sequence[int],
                starts: Any, *, start_state: Callable, judge: Callable, wait: float,
                simulator: Simulator) -> tuple[dict[int, dict[str, Any]], list[int]]:
    """Land the trials `jobs` in batches; which ones must be run alone.

    Each of `slots` copies takes the next trial when its own ends; once no
    trial is waiting and at most half the copies run, the running trials
    move to a model of half as many copies (from 8 copies up) (their states, controls and rows
    copied: the steps go on as before), so ending trials cost little.

    Parameters
    ----------
    models : callable
        ``models(n) -> BatchModel`` of ``n`` copies (:func:`batch_model`, cached by the caller).
    slots : int
        Copies to start with.
    jobs : sequence of int
        Indices into `starts` (any order).
    starts : mapping or sequence of tuple
        Per trial ``(state, q, cmd, ctl)``: the touchdown state, the start
        posture, the ``pam`` pressures (None for ``impedance``) and the
        ``impedance`` landing controller
        (:meth:`pamleg.sim.control.ImpedanceController.for_landing`; None for ``pam``).
    start_state : callable, keyword-only
        ``start_state(simulator, state, q, cmd)``: the single landing's start
        (:func:`pamleg.sim.landing_trials.start_state`).
    judge : callable, keyword-only
        ``judge(sim, recorder, touchdown_row, settled) -> result dict`` (the
        single landing's verdict).
    wait : float, s, keyword-only
        How long the foot may take to touch the ground
        (:data:`pamleg.sim.landing_trials.TOUCHDOWN_WAIT`).
    simulator : Simulator, keyword-only
        A single leg's simulator (of ``models(n).sim``, the lag pneumatics):
        each trial's start state is made on it.

    Returns
    -------
    results : dict
        Trial index -> result dict.
    alone : list of int
        The trials to run alone (a single landing would end them with an error).
    """
    if not _compile():  # pragma: no cover - the caller checks numba first
        return {}, list(jobs)
    rows, settle = _settle_terms(models(slots).sim, wait)
    queue = list(jobs)[::-1]
    results: dict[int, dict[str, Any]] = {}
    alone: list[int] = []

    def fresh(n: int) -> _Batch:
        b = _Batch(models(n), rows, start_state, simulator)
        for s in range(n):
            b.fill(s, queue, starts, alone)
        return b

    with engine.quiet_mujoco():
        b = fresh(slots)
        while b.running:
            ended = b.step(settle)
            if ended < 0:  # MuJoCo reset every copy: those trials go alone
                alone.extend(j for j in b.job if j is not None)
                b = fresh(b.bm.n)
                continue
            if ended:
                for s in np.flatnonzero(b.status):
                    if b.status[s] == _ALONE:
                        alone.append(b.job[s])
                    else:
                        results[b.job[s]] = b.result(s, judge)
                    b.status[s] = _RUNNING
                    b.park(s)
                    b.fill(s, queue, starts, alone)
            if not queue and b.bm.n >= _MIN_MOVE and 0 < b.running <= b.bm.n // 2:
                smaller = _Batch(models(b.bm.n // 2), rows, start_state, simulator)
                b.move_to(smaller)
                b = smaller
    return results, alone

