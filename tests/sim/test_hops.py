"""Repeated hops (pamleg.sim.hops and ``simulate_jump(..., hops=N)``).

The way back is the rest-to-rest quintic: checked against its closed form
(symbolic), by finite differences and by its properties; its torque is the
inverse dynamics of the path (whose own peer is MuJoCo's ``mj_inverse``,
tests/motion/test_inverse_dynamics.py) and ends in the static torque of the
start posture.  The hops themselves: the first is the single jump, the leg
is back at rest in the start posture before each next take-off, and each
hop is measured on its own rows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import pamleg
from pamleg.motion.inverse_dynamics import inverse_dynamics
from pamleg.motion.takeoff import plan_takeoff
from pamleg.sim.hops import MAX_HOPS, RETURN_PHASE, apex_spread, rest_to_rest, return_path
from pamleg.sim.jump import simulate_jump
from pamleg.sim.landing_target import landing_target, static_torque
from pamleg.sim.mjcf import build_model
from pamleg.sim.recorder import PHASES

Q0, Q1 = np.array([1.9, -0.7]), np.array([2.4, -1.1])


def test_rest_to_rest_is_the_minimum_jerk_quintic():
    """Symbolic: q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5) and its two derivatives."""
    t, T = sp.symbols("t T", positive=True)
    s = t / T
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    Tv = 0.37
    ts = np.linspace(0.0, Tv, 23)
    q, qd, qdd = rest_to_rest(Q0, Q1, ts, Tv)
    for expr, got in ((shape, q), (sp.diff(shape, t), qd), (sp.diff(shape, t, 2), qdd)):
        f = sp.lambdify(t, expr.subs(T, Tv), "numpy")
        want = Q0 * (got is q) + np.outer(np.broadcast_to(f(ts), ts.shape), Q1 - Q0)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_rest_to_rest_derivatives_by_finite_differences():
    T, h = 0.5, 1e-6
    ts = np.linspace(0.05, 0.45, 9)
    q_p, qd_p, _ = rest_to_rest(Q0, Q1, ts + h, T)
    q_m, qd_m, _ = rest_to_rest(Q0, Q1, ts - h, T)
    _, qd, qdd = rest_to_rest(Q0, Q1, ts, T)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), qd, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((qd_p - qd_m) / (2 * h), qdd, rtol=1e-6, atol=1e-6)


def test_rest_to_rest_starts_and_ends_at_rest_and_is_monotone():
    T = 0.4
    ts = np.linspace(0.0, T, 401)
    q, qd, qdd = rest_to_rest(Q0, Q1, ts, T)
    np.testing.assert_allclose(q[0], Q0, atol=1e-12)
    np.testing.assert_allclose(q[-1], Q1, atol=1e-12)
    for end in (0, -1):
        np.testing.assert_allclose(qd[end], 0.0, atol=1e-9)
        np.testing.assert_allclose(qdd[end], 0.0, atol=1e-7)
    step = np.diff(q, axis=0) * np.sign(Q1 - Q0)
    assert np.all(step >= -1e-12)
    # the peak rate of the minimum-jerk path: 15/8 of the mean
    np.testing.assert_allclose(np.max(np.abs(qd), axis=0), 1.875 * np.abs(Q1 - Q0) / T,
                               rtol=1e-4)


@pytest.fixture(scope="module")
def ant_sim():
    return build_model(pamleg.shipped_leg("antagonistic"))


def test_return_path_torque_is_the_paths_inverse_dynamics(ant_sim):
    leg = ant_sim.leg
    tk = plan_takeoff(leg)
    target = landing_target(ant_sim, tk.q[-1])
    path = return_path(ant_sim, target, target.q, tk.q[0], 0.3)
    dt = float(ant_sim.model.opt.timestep)
    assert path.t.size == round(0.3 / dt) + 1
    np.testing.assert_allclose(path.q_ref[0], target.q, atol=1e-12)
    np.testing.assert_allclose(path.q_ref[-1], tk.q[0], atol=1e-12)
    ident = inverse_dynamics(leg, path.q_ref, path.qd_ref,
                             rest_to_rest(target.q, tk.q[0], path.t, path.t[-1])[2])
    np.testing.assert_allclose(path.tau_ff, ident.torque, rtol=1e-12, atol=1e-12)
    # at rest in each end posture: the static torque that holds the body there
    hold, _, _ = static_torque(ant_sim, np.stack([path.q_ref[0], path.q_ref[-1]]))
    np.testing.assert_allclose(path.tau_ff[[0, -1]], hold, rtol=1e-9, atol=1e-9)
    # the landing's foot stiffness along the way, the springs' share taken out
    np.testing.assert_allclose(path.K, np.swapaxes(path.K, -1, -2), atol=1e-9)
    assert np.all(np.linalg.eigvalsh(path.K) > 0.0)
    np.testing.assert_allclose(path.K - path.K_feedback,
                               np.broadcast_to(path.K[0] - path.K_feedback[0], path.K.shape))


def test_return_path_refuses_a_non_positive_duration(ant_sim):
    target = landing_target(ant_sim, np.array([2.0, -1.0]))
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="duration"):
            return_path(ant_sim, target, Q0, Q1, bad)


def test_apex_spread():
    assert apex_spread([0.05]) == 0.0
    assert apex_spread([0.04, 0.05, 0.06]) == pytest.approx(0.4)
    assert apex_spread([0.05, 0.05]) == 0.0
    assert apex_spread([-0.01, 0.01]) is None
    a = np.array([0.048, 0.05, 0.051])
    assert apex_spread(a) == pytest.approx(apex_spread(a[::-1])) == pytest.approx(
        apex_spread(3.0 * a))


@pytest.fixture(scope="module")
def three_hops(hops_leg):
    s = hops_leg.study
    return simulate_jump(hops_leg, s.a, s.b, s.theta_e, controller="impedance", hops=3)


def test_the_first_of_several_hops_is_the_single_jump(hops_leg, three_hops):
    s = hops_leg.study
    one = simulate_jump(hops_leg, s.a, s.b, s.theta_e, controller="impedance")
    d1, d3 = one.to_dict(), three_hops.to_dict()
    for key in ("planned", "achieved", "landing"):
        assert d3[key] == d1[key]
    assert d3["hops"][0] == d1["hops"][0]
    assert d3["hop_summary"]["requested"] == 3


def test_every_hop_lands_and_jumps_alike(three_hops):
    hs = three_hops.hop_summary
    assert hs["completed"] == 3 and hs["stopped"] is None
    assert hs["all_stable"] and all(h["landing"]["stable"] for h in three_hops.hops)
    apex = [h["achieved"]["apex_height"] for h in three_hops.hops]
    assert hs["apex_spread"] == pytest.approx(apex_spread(apex))
    assert hs["apex_spread"] < 0.05
    p = three_hops.planned
    for h in three_hops.hops:
        assert h["achieved"]["apex_height"] == pytest.approx(p["apex_height"], rel=0.1)


def test_each_hop_starts_at_rest_in_the_take_off_start_posture(three_hops):
    tr, q0 = three_hops.trajectory, three_hops.motion.q[0]
    assert PHASES[RETURN_PHASE] == "return"
    back = np.flatnonzero(tr.phase == RETURN_PHASE)
    assert back.size
    # the last row of each way back: the leg at rest in the start posture, on the ground
    ends = back[np.r_[np.flatnonzero(np.diff(back) > 1), back.size - 1]]
    assert ends.size == 2
    for k in ends:
        np.testing.assert_allclose(tr.q[k], q0, atol=math.radians(1.0))
        assert np.max(np.abs(tr.qd[k])) < 0.05
        assert tr.on_ground[k]
    starts = [h["start_time"] for h in three_hops.hops]
    assert starts[0] == 0.0 and starts == sorted(starts)
    for h in three_hops.hops[1:]:
        assert h["start_time"] > three_hops.hops[0]["landing"]["touchdown_time"]
        assert h["landing"]["touchdown_time"] > h["achieved"]["liftoff_time"] > h["start_time"]


def test_a_hop_is_measured_on_its_own_rows(three_hops):
    tr = three_hops.trajectory
    h2 = three_hops.hops[1]
    k = int(np.searchsorted(tr.t, h2["achieved"]["liftoff_time"]))
    np.testing.assert_allclose(h2["achieved"]["liftoff_velocity"], tr.com_velocity[k],
                               rtol=0, atol=0)


def test_trajectory_rows_cut_every_field(three_hops):
    tr = three_hops.trajectory
    part = tr.rows(10, 20)
    assert part.names == tr.names
    np.testing.assert_array_equal(part.t, tr.t[10:20])
    np.testing.assert_array_equal(part.muscle_points, tr.muscle_points[10:20])
    np.testing.assert_array_equal(part.com, tr.com[10:20])
    with pytest.raises(ValueError):
        tr.rows(5, 5)


@pytest.mark.parametrize("bad", [0, MAX_HOPS + 1, 2.0, True])
def test_hops_outside_the_range_is_refused(hops_leg, bad):
    with pytest.raises(ValueError, match="hops"):
        simulate_jump(hops_leg, controller="impedance", hops=bad)


def test_pam_hops_run_open_loop(hops_leg):
    """The open-loop baseline ramps its pressures back; each hop is reported, stable or not."""
    s = hops_leg.study
    r = simulate_jump(hops_leg, s.a, s.b, s.theta_e, controller="pam", hops=2)
    hs = r.hop_summary
    assert hs["requested"] == 2 and 1 <= hs["completed"] <= 2
    assert (hs["completed"] == 2) == (hs["stopped"] is None)
    assert len(r.hops) == hs["completed"]
