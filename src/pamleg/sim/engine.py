"""Stepping the leg in MuJoCo with pamleg's own muscle forces (the exact mode).

Each time step (:meth:`Simulator.step`) is MuJoCo's step split in two:

1. ``mujoco.mj_step1`` computes positions and velocities, hence every
   tendon's length ``data.ten_length``;
2. each muscle's pressure moves towards its command by the leg's
   ``[pneumatics]`` model (:mod:`pamleg.sim.pressure_model`): the first-order
   lag ``dp/dt = (p_cmd - p) / tau``, discretised exactly for a command held
   over the step, ``p(t + dt) = p_cmd + (p(t) - p_cmd) exp(-dt / tau)``
   (``tau = 0``: ``p = p_cmd``); or a proportional valve per muscle with its
   inner pressure loop, ISO 6358 flow and the chamber's air balance at the
   chamber volume of this step's tendon length, in substeps;
3. each muscle's tension is the leg's force law (:mod:`pamleg.forcelaw`, the
   muscle's own ``law``) at that tendon length and the new pressure, pulling
   only: 0 wherever the law's state (:meth:`pamleg.forcelaw.ForceLaw.state`)
   is not ``ok`` (slack, over-contracted, over-stretched);
4. the tension goes to the motor on the tendon, ``ctrl = -T``
   (:mod:`pamleg.sim.mjcf`: a pull shortens the tendon), joint torques (the
   impedance controller) to the hinge motors, and ``mujoco.mj_step2``
   integrates.

The pressure used over a step is the one reached at its end (as MuJoCo's
``actearly``), so that ``tau = 0`` is the ideal muscle with no delay.

Commanded pressures must lie in ``0..p_max`` (the controllers clip them); the
lag keeps the pressure between its start and the command, so the law's
pressure states (``negative-pressure``, ``over-pressure``) never occur and
its ``ok`` set at a given length does not depend on the pressure: it is the
window of lengths ``[lo, hi]`` (:attr:`MuscleForces.lo`, ``hi``) found once,
by refining a bracket on the law's own ``state``.  The valve's chamber
pressure may pass the command a little (the spool closes in its own time, the
air is compressed when the muscle is stretched); the law is then evaluated
at the pressure clipped to ``0..p_max``.

Two implementations give the same numbers: the law's NumPy methods through
the :class:`pamleg.forcelaw.ForceLaw` interface (any law), and, when numba is
available, one compiled call per step that evaluates each muscle's law by
its compiled twin (:func:`pamleg.core.law_kernels.force_terms`; every
registered law, a set with at most one measured map)
(``tests/sim/test_engine.py`` checks both against the law to 1e-12;
``PAMLEG_NO_NUMBA=1`` selects the NumPy path).

Divergence (MuJoCo resets a state holding NaN or huge values; a joint torque
command that is NaN or huge; a body deeper than :data:`MAX_PENETRATION` in
the floor) raises :class:`SimulationError`
naming the time and the cause.
"""

from __future__ import annotations

import contextlib
import decimal
import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core import law_kernels
from ..core.jit import JIT, compile_once
from ..errors import PamlegError
from ..forcelaw.kernel_set import law_set
from ..model.pneumatics import Pneumatics
from ..model.sim_settings import Sim
from . import contact_sums as cs
from . import pressure_model
from .mjcf import SimModel, set_posture
from .muscle_forces import MuscleForces
from .pressure_model import PressureInterval, PressureModel, reachable_pressures, valve_step

__all__ = ["MAX_PENETRATION", "GroundContact", "MuscleForces", "SimulationError", "Simulator",
           "compile_kernels", "forces_kernel", "quiet_mujoco", "sim_settings", "step_time"]

#: A body deeper than this in the floor (m) means the simulation has diverged.
#: A resting foot sinks by about ``g timeconst^2`` (0.4 mm at the default
#: ``solref`` 0.02 s), a hard landing by a few mm: 5 cm is a broken contact.
MAX_PENETRATION = 0.05

#: MuJoCo's mjMAXVAL: a larger control is refused (zeroed with a warning).
_MAX_VALUE = 1e10

_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQACC, "the accelerations became NaN or huge (the step is "
                                       "unstable: try a smaller [sim] timestep)"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "the velocities became NaN or huge"),
    (mujoco.mjtWarning.mjWARN_BADQPOS, "the positions became NaN or huge"),
)


def step_time(steps: int, dt: float) -> float:
    """The time after `steps` steps of `dt`: ``steps * dt`` rounded to `dt`'s decimals.

    MuJoCo adds the step to its clock each step, so after 98 steps of 0.002 s
    its clock reads 0.19600000000000015; this gives 0.196.  The decimals are
    those of `dt`'s shortest representation (3 for 0.002, 6 for 1e-06), so
    every time is a short decimal equal to a whole number of steps.

    Parameters
    ----------
    steps : int
        Steps since the start.
    dt : float, s
        The time step.

    Returns
    -------
    float, s
    """
    return round(int(steps) * float(dt), _decimals(float(dt)))


@functools.lru_cache(maxsize=64)
def _decimals(dt: float) -> int:
    """The decimals of `dt`'s shortest representation (once per step size: every step asks)."""
    exponent = decimal.Decimal(repr(dt)).as_tuple().exponent
    return -exponent if isinstance(exponent, int) and exponent < 0 else 0


class SimulationError(PamlegError):
    """A simulation that diverged or cannot be run to its end (one line, exit 2)."""


@contextlib.contextmanager
def quiet_mujoco() -> Iterator[list[str]]:
    """MuJoCo's warnings go to a list instead of the terminal while the block runs.

    A diverging step makes MuJoCo print a warning of its own; pamleg reports
    divergence as one line (:class:`SimulationError`), so the print is held
    back.  The handler is process-wide; the previous one is restored.

    Yields
    ------
    list of str
        The warnings MuJoCo gave.
    """
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(caught.append)
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def sim_settings(leg) -> Sim:  # noqa: ANN001 - Leg
    """The leg's ``[sim]`` settings, or their documented defaults.

    Parameters
    ----------
    leg : Leg

    Returns
    -------
    pamleg.model.sim_settings.Sim
    """
    return leg.sim if getattr(leg, "sim", None) is not None else Sim()


# --------------------------------------------------------------------------- compiled step


def forces_kernel(ten_length, ten_idx, p, cmd, decay, code, prm, P, E, Q, lo, hi, tension,
                  ctrl, act_idx) -> None:  # pragma: no cover - compiled
    """Lag, tension (the muscle's law, 0 outside the ok window) and ctrl = -T, per muscle.

    Compiled by :func:`compile_kernels`; :mod:`pamleg.sim.landing_batch`
    calls it for the muscles of every leg of a batched model at once.  The
    law set comes as its arrays, not as the named tuple: numba types a tuple
    argument on every call, which would add microseconds to each step.

    Parameters
    ----------
    ten_length : ndarray, m
        MuJoCo's tendon lengths (``data.ten_length``).
    ten_idx, act_idx : ndarray of int, ``(M,)``
        Each muscle's tendon and its motor.
    p : ndarray, Pa, ``(M,)``
        The pressures, lagged in place towards `cmd`.
    cmd : ndarray, Pa, ``(M,)``
    decay : float
        ``exp(-dt / tau)`` (0 without lag).
    code, prm, P, E, Q : ndarray
        The muscles' :class:`~pamleg.core.law_kernels.LawSet`, as its arrays.
    lo, hi : ndarray, m, ``(M,)``
        The ``ok`` windows (:class:`MuscleForces`).
    tension : ndarray, N, ``(M,)``
        Out: each muscle's tension.
    ctrl : ndarray
        MuJoCo's controls (``data.ctrl``): ``-T`` on each muscle's motor.
    """
    laws = law_kernels.LawSet(code, prm, P, E, Q)
    for m in range(p.shape[0]):
        pm = cmd[m] + (p[m] - cmd[m]) * decay
        p[m] = pm
        length = ten_length[ten_idx[m]]
        F = 0.0
        if length >= lo[m] and length <= hi[m] and pm > 0.0:
            F = law_kernels.force_terms(laws, m, length, pm)[0]
        tension[m] = F
        ctrl[act_idx[m]] = -F


def _valve_forces_kernel(ten_length, ten_idx, p, spool, volume, cmd, vprm, K, h, e, dt,
                         code, prm, P, E, Q, lo, hi, p_max, tension, ctrl,
                         act_idx):  # pragma: no cover - compiled
    """Valve and chamber (:func:`pamleg.sim.pressure_model.valve_muscle_step`), tension, ctrl."""
    laws = law_kernels.LawSet(code, prm, P, E, Q)
    for m in range(p.shape[0]):
        length = ten_length[ten_idx[m]]
        v1 = pressure_model.valve_volume(vprm, m, length)
        p[m], spool[m] = pressure_model.valve_muscle_step(vprm, m, p[m], spool[m], volume[m],
                                                          v1, cmd[m], K, h, e, dt)
        volume[m] = v1
        pm = min(max(p[m], 0.0), p_max[m])
        F = 0.0
        if length >= lo[m] and length <= hi[m] and pm > 0.0:
            F = law_kernels.force_terms(laws, m, length, pm)[0]
        tension[m] = F
        ctrl[act_idx[m]] = -F


_compiled: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    global forces_kernel, _valve_forces_kernel
    if not (law_kernels.compile_kernels() and pressure_model.compile_kernels()
            and cs.compile_kernels()):
        return False
    forces_kernel = njit(**JIT)(forces_kernel)
    _valve_forces_kernel = njit(**JIT)(_valve_forces_kernel)
    return True


def _compile() -> bool:
    return compile_once(_compiled, _build)


def compile_kernels() -> bool:
    """Compile the step's kernels (:func:`forces_kernel` and the valve's), once.

    Returns
    -------
    bool
        Whether numba is usable (else the kernels stay plain Python).
    """
    return _compile()


# --------------------------------------------------------------------------- the simulator


@dataclass(frozen=True)
class GroundContact:
    """What the floor does at one instant.

    Attributes
    ----------
    force : ndarray, N, ``(2,)``
        Ground reaction on the foot, world ``(x, z)`` (pamleg's ``(x, y)``).
    on_ground : bool
        The foot carries a ground force (a normal force above 0).
    trunk : bool
        A trunk geom touches the floor.
    depth : float, m
        Deepest penetration of any contact (0 if none).
    """

    force: NDArray
    on_ground: bool
    trunk: bool
    depth: float


class Simulator:
    """A leg's MuJoCo model stepped with the exact muscle forces (module docstring).

    Parameters
    ----------
    sim : SimModel
        From :func:`pamleg.sim.mjcf.build_model`.
    pressure_tau : float, optional, s
        A first-order lag of this time constant instead of the leg's
        ``[pneumatics]`` (the same as ``pneumatics=Pneumatics(tau=...)``).
    pneumatics : Pneumatics, optional
        The pressure model instead of the leg's ``[pneumatics]``.
    compiled : bool, optional
        Use the compiled step (with numba; every registered law, at most
        one measured map per leg); default: where it applies.

    Attributes
    ----------
    sim : SimModel
    model : mujoco.MjModel
    data : mujoco.MjData
    dt : float, s
    pressure : ndarray, Pa, ``(M,)``
        Current gauge pressures (lagged, or the valve's chamber pressures).
    spool : ndarray, ``(M,)``
        ``valve``: spool positions in [-1, 1] (+ supply, - exhaust); else zeros.
    volume : ndarray, m^3, ``(M,)``
        ``valve``: chamber volumes with the dead volume at the last step's
        tendon lengths; else zeros.
    pressure_model : PressureModel
    tension : ndarray, N, ``(M,)``
        Tensions applied over the last step.
    forces : MuscleForces
    compiled : bool
    """

    def __init__(self, sim: SimModel, *, pressure_tau: float | None = None,
                 pneumatics: Pneumatics | None = None, compiled: bool | None = None):
        self.sim = sim
        self.model = model = sim.model
        self.data = data = mujoco.MjData(model)
        leg = sim.leg
        pn = leg.pneumatics if pneumatics is None else pneumatics
        if pressure_tau is not None:
            if pneumatics is not None:
                raise ValueError("give pressure_tau or pneumatics, not both")
            tau = float(pressure_tau)
            if not (math.isfinite(tau) and tau >= 0.0):
                raise ValueError(f"pressure_tau must be >= 0 and finite, got {tau}")
            pn = Pneumatics(tau=tau)
        self.dt = float(model.opt.timestep)
        self.forces = MuscleForces(leg.muscles)
        self.pressure_model = PressureModel(pn, leg.muscles, self.dt, self.forces.lo,
                                            self.forces.hi)
        self.pressure_tau = pn.tau
        self.decay = self.pressure_model.decay
        M = len(leg.muscles)
        self.pressure = np.zeros(M)
        self.spool = np.zeros(M)
        self.volume = np.zeros(M)
        self._new_volume = np.zeros(M)
        self.tension = np.zeros(M)
        self._zero_cmd = np.zeros(M)
        self._ten_idx = np.ascontiguousarray(sim.tendon, dtype=np.int64)
        self._act_idx = np.ascontiguousarray(sim.actuator, dtype=np.int64)
        self._motor = (int(sim.joint_motor["knee"]), int(sim.joint_motor["hip"]))
        # views into MuJoCo's memory (they stay valid as long as `data` lives)
        self._ten_length = data.ten_length
        self._ctrl = data.ctrl
        laws = law_set(leg.muscles)
        want = laws is not None if compiled is None else bool(compiled)
        if want and laws is None:
            raise ValueError("the compiled step covers a leg with muscles and at most one "
                             "measured force map only")
        self.compiled = bool(want and _compile())
        if self.compiled:
            self._laws = laws
            self._lo = np.ascontiguousarray(self.forces.lo)
            self._hi = np.ascontiguousarray(self.forces.hi)
            self._p_max = np.ascontiguousarray(self.forces.p_max)
        kinds = {g: cs.OTHER for g in range(model.ngeom)}
        kinds.update({g: cs.TRUNK for g in sim.trunk_geoms})
        kinds[sim.foot_geom] = cs.FOOT
        self._geom_slot, self._geom_kind = cs.geom_tables(model.ngeom, sim.floor_geom, [kinds])
        self._sums = (np.zeros(1), np.zeros(1), np.zeros(1, np.bool_), np.zeros(1, np.bool_),
                      np.zeros(1))
        self._warn0 = self._warnings()
        self.steps = 0

    # ------------------------------------------------------------------ state

    def reset(self, knee: float, hip: float, *, foot_at: ArrayLike = (0.0, 0.0),
              pressure: ArrayLike | None = None) -> None:
        """Start at rest in a posture, the foot point on the floor at `foot_at`.

        Parameters
        ----------
        knee, hip : float, rad
        foot_at : array_like, m, ``(2,)``, keyword-only
            World ``(x, z)`` of the foot point (``z = 0``: touching the floor).
        pressure : array_like, Pa, ``(M,)``, optional
            Initial pressures (default 0).
        """
        mujoco.mj_resetData(self.model, self.data)
        set_posture(self.sim, self.data, knee, hip, foot_at=foot_at)
        self.pressure[:] = 0.0 if pressure is None else np.asarray(pressure, float)
        self.tension[:] = 0.0
        self.spool[:] = 0.0
        if self.pressure_model.valve:  # set_posture ran mj_forward: the lengths are current
            self.volume[:] = self.pressure_model.volume(self._ten_length[self._ten_idx])
        self._warn0 = self._warnings()
        self.steps = 0

    @property
    def time(self) -> float:
        """Simulated time since :meth:`reset`, s: the steps times the step (:func:`step_time`)."""
        return step_time(self.steps, self.dt)

    def joint_angles(self) -> NDArray:
        """The joint angles now.

        Returns
        -------
        ndarray, rad, ``(2,)``
            ``(knee, hip)``.
        """
        q = self.sim.joint_qpos
        return np.array([self.data.qpos[q["knee"]], self.data.qpos[q["hip"]]])

    def joint_rates(self) -> NDArray:
        """The joint rates now.

        Returns
        -------
        ndarray, rad/s, ``(2,)``
            ``(knee, hip)``.
        """
        v = self.sim.joint_dof
        return np.array([self.data.qvel[v["knee"]], self.data.qvel[v["hip"]]])

    # ------------------------------------------------------------------ stepping

    def step(self, pressure_command: NDArray | None = None,
             joint_torque: tuple[float, float] | None = None) -> None:
        """Advance one time step with exact muscle forces.

        Parameters
        ----------
        pressure_command : ndarray, Pa, ``(M,)``, optional
            Commanded pressures in ``0..p_max`` (default: 0).
        joint_torque : pair of float, N m, optional
            Knee and hip motor torques (default: 0).

        Raises
        ------
        SimulationError
            If MuJoCo had to reset a diverged state.
        """
        m, d = self.model, self.data
        t0 = d.time
        ctrl = self._ctrl
        if joint_torque is None:
            ctrl[self._motor[0]] = 0.0
            ctrl[self._motor[1]] = 0.0
        else:
            tk, th = joint_torque
            if not (abs(tk) < _MAX_VALUE and abs(th) < _MAX_VALUE):  # NaN fails too
                raise self._diverged(self.time, f"the joint torque became NaN or huge ({tk:.3g}, "
                                         f"{th:.3g} N m)")
            ctrl[self._motor[0]] = tk
            ctrl[self._motor[1]] = th
        cmd = self._zero_cmd if pressure_command is None else pressure_command
        mujoco.mj_step1(m, d)
        if self.pressure_model.valve:
            self._valve_forces(cmd, ctrl)
        elif self.compiled:
            forces_kernel(self._ten_length, self._ten_idx, self.pressure, cmd, self.decay,
                           *self._laws, self._lo, self._hi, self.tension, ctrl, self._act_idx)
        else:
            p = self.pressure
            p -= cmd
            p *= self.decay
            p += cmd
            self.tension[:] = self.forces.tension(self._ten_length[self._ten_idx], p)
            ctrl[self._act_idx] = -self.tension
        mujoco.mj_step2(m, d)
        if d.time < t0 + 0.5 * self.dt:  # MuJoCo reset the state: it diverged
            raise self._diverged(self.time)
        self.steps += 1

    def _valve_forces(self, cmd: NDArray, ctrl: NDArray) -> None:
        pm = self.pressure_model
        if self.compiled:
            _valve_forces_kernel(self._ten_length, self._ten_idx, self.pressure, self.spool,
                                 self.volume, cmd, pm.params, pm.substeps, pm.h,
                                 pm.spool_decay(pm.h), self.dt, *self._laws, self._lo,
                                 self._hi, self._p_max, self.tension, ctrl, self._act_idx)
            return
        length = self._ten_length[self._ten_idx]
        new = self._new_volume
        new[:] = pm.volume(length)
        valve_step(pm, self.pressure, self.spool, self.volume, new, np.asarray(cmd, float))
        self.volume[:] = new
        p = np.clip(self.pressure, 0.0, pm.p_max)
        self.tension[:] = self.forces.tension(length, p)
        ctrl[self._act_idx] = -self.tension

    def reachable_pressures(self, period: float) -> PressureInterval:
        """Per muscle, the pressures reachable within `period` from now.

        :func:`pamleg.sim.pressure_model.reachable_pressures` at the current
        pressures, chamber volumes and spools (compiled when this step is).

        Parameters
        ----------
        period : float, s
            E.g. a controller's period.

        Returns
        -------
        PressureInterval
        """
        return reachable_pressures(self.pressure_model, self.pressure, period,
                                   volume=self.volume, spool=self.spool,
                                   compiled=self.compiled)

    def _warnings(self) -> tuple[int, ...]:
        return tuple(int(self.data.warning[w].number) for w, _ in _WARNINGS)

    def _diverged(self, t: float, cause: str | None = None) -> SimulationError:
        if cause is None:
            now = self._warnings()
            causes = [text for (_, text), a, b in zip(_WARNINGS, self._warn0, now, strict=True)
                      if b > a]
            cause = causes[0] if causes else "MuJoCo reset the state"
        return SimulationError(f"{self.sim.leg.source}: the simulation diverged at "
                               f"t = {t:.4f} s: {cause}")

    # ------------------------------------------------------------------ contact

    def contact(self) -> GroundContact:
        """Ground reaction on the foot and the floor's other contacts, now.

        Returns
        -------
        GroundContact

        Raises
        ------
        SimulationError
            If a contact is deeper than :data:`MAX_PENETRATION`.
        """
        d, s = self.data, self.sim
        fx = fz = depth = 0.0
        on = trunk = False
        if d.ncon:  # pamleg.sim.contact_sums (compiled with the step, else plain Python)
            con, (afx, afz, aon, atr, adp) = d.contact, self._sums
            cs.contact_sums(con.geom, con.dist, con.frame, con.dim, con.efc_address,
                            d.efc_force, s.floor_geom, self._geom_slot, self._geom_kind,
                            afx, afz, aon, atr, adp)
            fx, fz, on, trunk, depth = (float(afx[0]), float(afz[0]), bool(aon[0]),
                                        bool(atr[0]), float(adp[0]))
        f = np.array([fx, fz])
        if depth > MAX_PENETRATION:
            raise self._diverged(self.time, f"a body is {depth:.3g} m deep in the floor "
                                 f"(more than {MAX_PENETRATION:g} m)")
        return GroundContact(f, on, trunk, depth)

    def step_free(self, n: int) -> None:
        """``n`` steps with no pressure and no joint torque (for tests and benchmarks).

        Parameters
        ----------
        n : int
        """
        for _ in range(int(n)):
            self.step()
