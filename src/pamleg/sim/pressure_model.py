"""Each muscle's pressure in the simulation: a first-order lag, or a proportional valve.

:class:`PressureModel` holds what the simulator's step needs of the leg's
``[pneumatics]`` (:class:`pamleg.model.pneumatics.Pneumatics`); the
simulator (:class:`pamleg.sim.engine.Simulator`) holds the state:
the gauge pressure ``p`` of every muscle and, for the valve, its spool
position ``s`` in [-1, 1] and its chamber volume ``V``.

``lag``
    ``dp/dt = (p_cmd - p) / tau``, exact for a command held over the step:
    ``p <- p_cmd + (p - p_cmd) exp(-dt / tau)`` (the simulator's own lines,
    unchanged).

``valve``
    a proportional 3/3-way valve per muscle: ``s > 0`` opens supply -> chamber
    with the conductance ``s C``, ``s < 0`` chamber -> atmosphere with
    ``|s| C`` (ISO 6358 flow, :func:`pamleg.core.airflow.mass_flow`).  The
    chamber is the muscle's braid volume at its length
    (:func:`pamleg.forcelaw.chamber.chamber_volume`, the length clipped to the
    muscle's ``ok`` window, where a slack or over-contracted muscle sits) plus
    the dead volume; its pressure follows the balance of
    :func:`pamleg.core.airflow.chamber_pressure_rate` with ``dV/dt`` the
    volume's change over the step.  Each step is :attr:`PressureModel.substeps`
    explicit substeps ``h``; per substep, with ``P`` absolute:

    1. the flows at full opening, ``a_in = mdot(P_s -> P)`` and
       ``a_out = mdot(P -> P_atm)``, and ``k = n R T / V``,
       ``c = n P (dV/dt) / V``;
    2. the inner pressure loop (a proportional valve with its pressure
       sensor) inverts the flow: the spool position ``s*`` that brings the
       pressure to the command over the substep and the spool's closing after
       it (its first-order coast, ``spool_tau`` long, adds ``k a s* spool_tau``),
       ``s* = (p_cmd - p + c (h + spool_tau)) / (k a (h + spool_tau))`` with
       ``a = a_in`` or ``a_out`` by the sign, saturated to [-1, 1].  With
       ``spool_tau = 0`` the command is reached in one substep whenever the
       flow can; else the error decays by ``spool_tau / (h + spool_tau)`` per
       substep (about ``exp(-t / spool_tau)``), with no offset while the
       volume changes;
    3. the spool moves by its exact first-order response towards the command
       that lands it on ``s*`` (saturated to [-1, 1]);
    4. ``p <- p + h (k mdot - c)``, ``mdot = s a_in`` or ``s a_out``.

    The substep keeps ``h k L <= 1`` with ``L`` the flow's largest slope
    (:func:`pamleg.core.airflow.flow_slope_bound`) and ``V`` the smallest
    chamber volume over the window, so a saturated fill or exhaust never
    overshoots the supply or the atmosphere (at the default 1 ms step and
    valve, 6-10 substeps for a DMSP-10).

:func:`reachable_pressures` gives per muscle the pressures reachable within
a time ``T`` (a control period) from the current state, for a controller that
plans through the pneumatics.  It and the valve step have compiled twins
(numba, :func:`pamleg.core.jit.compile_once`); ``tests/sim/test_pressure_model.py``
checks that both give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core import airflow
from ..core.chou_eq2 import STRETCH_TOLERANCE, beta_coefficients, piston_area
from ..core.jit import compile_once, jit_all
from ..forcelaw.chamber import chamber_volume
from ..model import Muscle
from ..model.pneumatics import Pneumatics

__all__ = ["PressureInterval", "PressureModel", "compile_kernels", "lag_window",
           "reachable_pressures", "valve_step", "valve_volume"]

# Columns of PressureModel.params (one row per muscle), read by the compiled kernels.
_COEF, _B, _GAIN, _PSUP, _PATM, _NRT, _N, _TAUS = range(8)
_L0, _AREA, _BETA1, _BETA2, _LLO, _LHI, _DEAD, _PMAX = range(8, 16)
_NPARAM = 16


@dataclass(frozen=True)
class PressureInterval:
    """Per muscle, the pressures reachable within a time from the current state.

    Attributes
    ----------
    low, high : ndarray, Pa, ``(M,)``
        Gauge pressures after full exhaust and after full supply (``lag``:
        command 0 and ``p_max``), within ``0..p_max``.
    period : float, s
        The time they are reached in.
    """

    low: NDArray
    high: NDArray
    period: float


class PressureModel:
    """The pressure model of a leg's muscles for a simulation step `dt` (module docstring).

    Parameters
    ----------
    pneumatics : Pneumatics
        ``[pneumatics]`` of the leg.
    muscles : sequence of Muscle, length ``M``
    dt : float, s
        The simulation's time step.
    lo, hi : array_like, m, ``(M,)``
        Each muscle's ``ok`` window of lengths (``lo``, ``hi`` of
        :class:`pamleg.sim.muscle_forces.MuscleForces`); the chamber's
        length is clipped to it (and to ``l0 (1 + STRETCH_TOLERANCE)``).

    Attributes
    ----------
    pneumatics : Pneumatics
    valve : bool
    dt : float, s
    p_max : ndarray, Pa, ``(M,)``
    decay : float
        ``lag``: ``exp(-dt / tau)`` (0 for ``tau = 0``).
    substeps : int
        ``valve``: substeps per step.
    h : float, s
        ``valve``: the substep, ``dt / substeps``.
    rate_bound : float, 1/s
        ``valve``: ``max k L`` over the muscles; a substep is at most its inverse.
    params : ndarray, ``(M, 16)``
        Each muscle's constants (the valve's, the chamber's, the window), as
        the compiled kernels read them.

    Raises
    ------
    ValueError
        If a muscle's chamber (with the dead volume) has no volume somewhere
        in its window (a braid angle below 14 deg stretched to ``l0 (1 + 3 %)``
        with ``dead_volume = 0``).
    """

    def __init__(self, pneumatics: Pneumatics, muscles: Sequence[Muscle], dt: float,
                 lo: ArrayLike, hi: ArrayLike):
        self.pneumatics = pn = pneumatics
        self.valve = pn.is_valve
        self.dt = float(dt)
        self.p_max = np.array([m.p_max for m in muscles], float)
        self.decay = math.exp(-self.dt / pn.tau) if pn.tau > 0.0 else 0.0
        self.substeps, self.h, self.rate_bound = 1, self.dt, 0.0
        self.params = P = np.zeros((len(muscles), _NPARAM))
        l0 = np.array([m.l0 for m in muscles], float)
        d0 = np.array([m.d0 for m in muscles], float)
        alpha0 = np.array([m.alpha0 for m in muscles], float)
        self._geometry = (l0, d0, alpha0)
        P[:, _L0], P[:, _AREA] = l0, piston_area(d0)
        P[:, _BETA1], P[:, _BETA2] = beta_coefficients(alpha0)
        P[:, _LLO] = np.maximum(np.asarray(lo, float), 0.0)
        P[:, _LHI] = np.minimum(np.asarray(hi, float), l0 * (1.0 + STRETCH_TOLERANCE))
        P[:, _DEAD] = pn.dead_volume if self.valve else 0.0
        P[:, _PMAX] = self.p_max
        if self.valve:
            self._build_valve(muscles)

    def _build_valve(self, muscles: Sequence[Muscle]) -> None:
        pn = self.pneumatics
        P = self.params
        P[:, _COEF] = airflow.flow_coefficient(pn.C, pn.temperature)
        P[:, _B] = pn.b
        P[:, _GAIN] = airflow.laminar_gain(pn.b)
        P[:, _PSUP] = pn.supply + pn.atmosphere
        P[:, _PATM] = pn.atmosphere
        P[:, _NRT] = pn.n * airflow.GAS_CONSTANT * pn.temperature
        P[:, _N] = pn.n
        P[:, _TAUS] = pn.spool_tau
        # V is a concave cubic in l: its least value over the window is at an end
        v_min = np.minimum(self.volume(P[:, _LLO]), self.volume(P[:, _LHI]))
        if np.any(v_min <= 0.0):
            name = muscles[int(np.argmin(v_min))].name
            raise ValueError(f"muscle {name!r}: the chamber has no volume at the end of its "
                             "length window; give [pneumatics] dead_volume > 0")
        slope = airflow.flow_slope_bound(pn.C, pn.b, pn.temperature)
        self.rate_bound = float(np.max(P[:, _NRT] * slope / v_min))
        self.substeps = max(1, math.ceil(self.dt * self.rate_bound))
        self.h = self.dt / self.substeps

    def volume(self, length: ArrayLike) -> NDArray:
        """Chamber volume with the dead volume, the length clipped to the window, m^3.

        Parameters
        ----------
        length : array_like, m, ``(..., M)``
            Tendon lengths.

        Returns
        -------
        ndarray, m^3, ``(..., M)``
        """
        P = self.params
        length = np.clip(np.asarray(length, float), P[:, _LLO], P[:, _LHI])
        return np.maximum(chamber_volume(length, *self._geometry), 0.0) + P[:, _DEAD]

    def spool_decay(self, h: float) -> float:
        """``exp(-h / spool_tau)``, the spool's exact first-order factor over `h` (0 if ideal).

        Parameters
        ----------
        h : float, s

        Returns
        -------
        float
        """
        tau = self.pneumatics.spool_tau
        return math.exp(-h / tau) if tau > 0.0 else 0.0


# --------------------------------------------------------------------------- NumPy twins


def valve_step(model: PressureModel, pressure: NDArray, spool: NDArray, volume: NDArray,
               new_volume: NDArray, command: NDArray) -> None:
    """One simulation step of every muscle's valve and chamber (module docstring), in place.

    Parameters
    ----------
    model : PressureModel
        A ``valve`` model.
    pressure : ndarray, Pa, ``(M,)``
        Gauge pressures; updated.
    spool : ndarray, ``(M,)``
        Spool positions in [-1, 1]; updated.
    volume, new_volume : ndarray, m^3, ``(M,)``
        Chamber volumes at the step's start and end (:meth:`PressureModel.volume`).
    command : ndarray, Pa, ``(M,)``
        Commanded gauge pressures.
    """
    P, K, h = model.params, model.substeps, model.h
    e = model.spool_decay(h)
    patm, nrt, taus = P[:, _PATM], P[:, _NRT], P[:, _TAUS]
    vdot = (new_volume - volume) / model.dt
    p, s = pressure, spool
    for k in range(K):
        V = volume + (k * h) * vdot
        pa = p + patm
        a_in = airflow.mass_flow_with(P[:, _PSUP], pa, P[:, _COEF], P[:, _B], P[:, _GAIN])
        a_out = airflow.mass_flow_with(pa, patm, P[:, _COEF], P[:, _B], P[:, _GAIN])
        # the balance of airflow.chamber_pressure_rate, dp/dt = kk mdot - c, in its two
        # terms: the loop below inverts the first
        kk = nrt / V
        c = P[:, _N] * pa * vdot / V
        need = command - p + c * (h + taus)
        a = np.where(need > 0.0, a_in, a_out)
        open_ = (need != 0.0) & (a > 0.0)
        target = np.where(open_, need / (kk * np.where(open_, a, 1.0) * (h + taus)), 0.0)
        target = np.minimum(np.maximum(target, -1.0), 1.0)
        if e > 0.0:
            u = np.minimum(np.maximum((target - s * e) / (1.0 - e), -1.0), 1.0)
            s[:] = u + (s - u) * e
        else:
            s[:] = target
        mdot = np.where(s >= 0.0, s * a_in, s * a_out)
        p += h * (kk * mdot - c)


def lag_window(pressure: NDArray, p_max: NDArray, decay: float, *,
               out: tuple[NDArray, NDArray] | None = None) -> tuple[NDArray, NDArray]:
    """The pressures the first-order lag reaches from `pressure` with the commands 0 and ``p_max``.

    The lag's own step ``p_cmd + (p - p_cmd) decay`` held over a time ``T``
    (``decay = exp(-T / tau)``, 0 for ``tau = 0``): ``[p decay, p_max + (p - p_max)
    decay]``, every pressure between reached by a command between.

    Parameters
    ----------
    pressure : ndarray, Pa, ``(M,)``
    p_max : ndarray, Pa, ``(M,)``
    decay : float
        In ``[0, 1]``.
    out : pair of ndarray, optional, keyword-only
        Written in place and returned if given (a controller calls this every period).

    Returns
    -------
    low, high : ndarray, Pa, ``(M,)``
    """
    if out is None:
        return pressure * decay, p_max + (pressure - p_max) * decay
    low, high = out
    np.multiply(pressure, decay, out=low)
    np.subtract(pressure, p_max, out=high)
    high *= decay
    high += p_max
    return low, high


def _reachable_numpy(model: PressureModel, pressure: NDArray, volume: NDArray | None,
                     spool: NDArray | None, period: float) -> tuple[NDArray, NDArray]:
    p = np.asarray(pressure, float)
    if not model.valve:
        tau = model.pneumatics.tau
        return lag_window(p, model.p_max, math.exp(-period / tau) if tau > 0.0 else 0.0)
    P = model.params
    K = max(1, math.ceil(period * model.rate_bound))
    h = period / K
    e = model.spool_decay(h)
    kk = P[:, _NRT] / np.asarray(volume, float)
    full = np.array([[-1.0], [1.0]])                     # (2, 1): exhaust, supply
    q = np.stack([p, p])                                 # (2, M)
    s = np.stack([spool, spool]).astype(float)
    for _ in range(K):
        s = full + (s - full) * e
        pa = q + P[:, _PATM]
        a_in = airflow.mass_flow_with(P[:, _PSUP], pa, P[:, _COEF], P[:, _B], P[:, _GAIN])
        a_out = airflow.mass_flow_with(pa, P[:, _PATM], P[:, _COEF], P[:, _B], P[:, _GAIN])
        q = q + h * (kk * np.where(s >= 0.0, s * a_in, s * a_out))
    q = np.clip(q, 0.0, model.p_max)
    return q[0], q[1]


def reachable_pressures(model: PressureModel, pressure: ArrayLike, period: float, *,
                        volume: ArrayLike | None = None, spool: ArrayLike | None = None,
                        compiled: bool | None = None) -> PressureInterval:
    """Per muscle, the pressure interval reachable within `period` from the current state.

    ``lag``: the exact lag from `pressure` towards 0 and towards ``p_max``.
    ``valve``: the valve held fully open to the atmosphere and fully open to
    the supply over `period` (the spool moving from `spool` by its first-order
    response), the chamber at its current `volume` (rigid over the period),
    by the substeps of the simulation step (module docstring); each end
    clipped to ``0..p_max``.  A controller plans within these.

    Parameters
    ----------
    model : PressureModel
    pressure : array_like, Pa, ``(M,)``
        Current gauge pressures (``Simulator.pressure``).
    period : float, s
        The time, e.g. a control period; > 0.
    volume : array_like, m^3, ``(M,)``, keyword-only
        ``valve``: current chamber volumes (``Simulator.volume``); required.
    spool : array_like, ``(M,)``, keyword-only
        ``valve``: current spool positions (``Simulator.spool``; default 0).
    compiled : bool, optional, keyword-only
        Use the compiled twin (with numba); default: when numba is usable.

    Returns
    -------
    PressureInterval

    Raises
    ------
    ValueError
        If `period` is not positive and finite, or `volume` is missing for a valve.
    """
    period = float(period)
    if not (math.isfinite(period) and period > 0.0):
        raise ValueError(f"period must be positive and finite, got {period}")
    p = np.ascontiguousarray(pressure, dtype=float)
    M = p.shape[0]
    if model.valve:
        if volume is None:
            raise ValueError("the valve model needs the chamber volumes (volume=...)")
        volume = np.ascontiguousarray(volume, dtype=float)
        spool = np.zeros(M) if spool is None else np.ascontiguousarray(spool, dtype=float)
    use = compile_kernels() if compiled is None else bool(compiled) and compile_kernels()
    if not use:
        low, high = _reachable_numpy(model, p, volume, spool, period)
        return PressureInterval(low, high, period)
    low, high = np.empty(M), np.empty(M)
    if model.valve:
        K = max(1, math.ceil(period * model.rate_bound))
        h = period / K
        _reachable_valve_kernel(model.params, p, volume, spool, K, h, model.spool_decay(h),
                                low, high)
    else:
        tau = model.pneumatics.tau
        _reachable_lag_kernel(p, model.p_max, math.exp(-period / tau) if tau > 0.0 else 0.0,
                              low, high)
    return PressureInterval(low, high, period)


# --------------------------------------------------------------------------- compiled twins


def valve_volume(prm, m, length):  # pragma: no cover - compiled
    """:meth:`PressureModel.volume` of muscle `m` at one tendon `length` (m), m^3.

    Parameters
    ----------
    prm : ndarray
        :attr:`PressureModel.params`.
    m : int
        The muscle.
    length : float
        Its tendon length (m).

    Returns
    -------
    float
        Chamber volume with the dead volume (m^3).
    """
    ell = min(max(length, prm[m, _LLO]), prm[m, _LHI])
    l0 = prm[m, _L0]
    v = prm[m, _AREA] * ell * (prm[m, _BETA2] - prm[m, _BETA1] * (ell / l0) ** 2 / 3.0)
    return max(v, 0.0) + prm[m, _DEAD]


def valve_muscle_step(prm, m, p, s, v0, v1, cmd, K, h, e, dt):  # pragma: no cover - compiled
    """:func:`valve_step` of one muscle: its pressure and spool after one step.

    Parameters
    ----------
    prm : ndarray
        :attr:`PressureModel.params`.
    m : int
        The muscle.
    p, s : float
        Gauge pressure (Pa) and spool position at the step's start.
    v0, v1 : float
        Chamber volumes at the step's start and end (m^3).
    cmd : float
        Commanded gauge pressure (Pa).
    K : int
        Substeps.
    h : float
        The substep (s).
    e : float
        :meth:`PressureModel.spool_decay` of `h`.
    dt : float
        The step (s).

    Returns
    -------
    tuple of float
        ``(p, s)`` at the step's end.
    """
    coef, b, gain = prm[m, _COEF], prm[m, _B], prm[m, _GAIN]
    psup, patm, nrt, n, taus = prm[m, _PSUP], prm[m, _PATM], prm[m, _NRT], prm[m, _N], \
        prm[m, _TAUS]
    vdot = (v1 - v0) / dt
    for k in range(K):
        V = v0 + (k * h) * vdot
        pa = p + patm
        a_in = airflow.mass_flow_scalar(psup, pa, coef, b, gain)
        a_out = airflow.mass_flow_scalar(pa, patm, coef, b, gain)
        kk = nrt / V                      # airflow.chamber_pressure_rate = kk mdot - c
        c = n * pa * vdot / V
        need = cmd - p + c * (h + taus)
        a = a_in if need > 0.0 else a_out
        target = need / (kk * a * (h + taus)) if need != 0.0 and a > 0.0 else 0.0
        target = min(max(target, -1.0), 1.0)
        if e > 0.0:
            u = min(max((target - s * e) / (1.0 - e), -1.0), 1.0)
            s = u + (s - u) * e
        else:
            s = target
        mdot = s * a_in if s >= 0.0 else s * a_out
        p += h * (kk * mdot - c)
    return p, s


def _reachable_valve_kernel(prm, p, volume, spool, K, h, e, low,
                            high):  # pragma: no cover - compiled
    """The valve's :func:`reachable_pressures` (both ends, every muscle) into `low`, `high`."""
    for m in range(p.shape[0]):
        coef, b, gain = prm[m, _COEF], prm[m, _B], prm[m, _GAIN]
        psup, patm, pmax = prm[m, _PSUP], prm[m, _PATM], prm[m, _PMAX]
        kk = prm[m, _NRT] / volume[m]
        for side in range(2):
            full = -1.0 if side == 0 else 1.0
            q, s = p[m], spool[m]
            for _ in range(K):
                s = full + (s - full) * e
                pa = q + patm
                a_in = airflow.mass_flow_scalar(psup, pa, coef, b, gain)
                a_out = airflow.mass_flow_scalar(pa, patm, coef, b, gain)
                q = q + h * (kk * (s * a_in if s >= 0.0 else s * a_out))
            q = min(max(q, 0.0), pmax)
            if side == 0:
                low[m] = q
            else:
                high[m] = q


def _reachable_lag_kernel(p, p_max, decay, low, high):  # pragma: no cover - compiled
    """The lag's :func:`reachable_pressures` into `low`, `high`."""
    for m in range(p.shape[0]):
        low[m] = 0.0 + (p[m] - 0.0) * decay
        high[m] = p_max[m] + (p[m] - p_max[m]) * decay


_compiled: list[bool] = []


def _build(njit) -> bool:  # noqa: ANN001
    if not airflow.compile_kernels():
        return False
    jit_all(njit, globals(), plain=("_reachable_valve_kernel", "_reachable_lag_kernel"),
            inline=("valve_volume", "valve_muscle_step"))
    return True


def compile_kernels() -> bool:
    """Compile this module's kernels (once); whether numba is usable.

    Numba code of :mod:`pamleg.sim.engine` calls :func:`valve_volume` and
    :func:`valve_muscle_step` once this has run.

    Returns
    -------
    bool
    """
    return compile_once(_compiled, _build)
