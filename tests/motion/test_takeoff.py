"""Take-off: Eq. (1), inverse kinematics, motion space, stiffness range."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath

import pamleg
from pamleg.geometry.kinematics import (
    centroid,
    inverse_kinematics,
    knee_branch,
    motion_space_boundary,
)
from pamleg.motion.takeoff import (
    TakeoffError,
    plan_takeoff,
    quintic_coefficients,
    shaping_coefficients,
    stiffness_range,
    trajectories,
    trajectory,
)
from pamleg.stiffness.paper_joint import evaluate_joint

REPO = Path(__file__).resolve().parents[2]
finite = st.floats(-2.0, 2.0, allow_nan=False)


def _leg(d):
    return pamleg.leg_from_dict(d, "<test>")


@pytest.fixture(scope="module")
def ref():
    return pamleg.reference_leg()


@pytest.fixture(scope="module")
def plan(ref):
    return plan_takeoff(ref)


# ------------------------------------------------------------------ Eq. (1)


@settings(deadline=None, max_examples=60)
@given(st.lists(finite, min_size=6, max_size=6), st.floats(0.05, 2.0))
def test_quintic_meets_its_six_boundary_conditions(bc, T):
    p0, v0, a0, p1, v1, a1 = bc
    c = quintic_coefficients(p0, v0, a0, p1, v1, a1, T)
    P = np.polynomial.polynomial
    got = [P.polyval(0, c), P.polyval(0, P.polyder(c)), P.polyval(0, P.polyder(c, 2)),
           P.polyval(T, c), P.polyval(T, P.polyder(c)), P.polyval(T, P.polyder(c, 2))]
    np.testing.assert_allclose(got, bc, atol=1e-9)


@pytest.mark.parametrize("p,q", [(3, 3), (3, 5), (4, 3), (6, 7)])
def test_shaping_polynomial_equals_eq1_term_symbolically(p, q):
    t, u, T = sp.symbols("t u T")
    expected = sp.Poly(sp.expand(u * t**p * (t - T) ** q), t)
    uu, TT = 1.7, 0.4
    coef = shaping_coefficients(uu, p, q, TT)
    want = [float(expected.coeff_monomial(t**i).subs({u: uu, T: TT})) for i in range(p + q + 1)]
    np.testing.assert_allclose(coef, want, rtol=1e-13, atol=1e-300)


@settings(deadline=None, max_examples=40)
@given(st.floats(-1e4, 1e4), st.integers(3, 8), st.integers(3, 8), st.floats(0.1, 1.0))
def test_shaping_term_vanishes_with_two_derivatives_at_both_ends(u, p, q, T):
    c = shaping_coefficients(u, p, q, T)
    P = np.polynomial.polynomial
    scale = abs(u) * T ** (p + q) + 1e-300
    for d in range(3):
        for t in (0.0, T):
            assert abs(P.polyval(t, P.polyder(c, d))) <= 1e-9 * max(scale / T**d, 1.0)


def test_shaping_leaves_boundary_conditions_unchanged(ref):
    spec = ref.takeoff
    import dataclasses

    flat = dataclasses.replace(spec, u1=0.0, u2=0.0)
    for s in (spec, flat):
        t, pos, vel, acc = trajectory(s, ref.gravity)
        np.testing.assert_allclose(pos[0], spec.start, atol=1e-9)
        np.testing.assert_allclose(pos[-1], spec.liftoff, atol=1e-9)
        np.testing.assert_allclose(vel[0], [0, 0], atol=1e-9)
        np.testing.assert_allclose(vel[-1], spec.liftoff_velocity(ref.gravity), atol=1e-9)
        np.testing.assert_allclose(acc[0], spec.start_acceleration, atol=1e-9)
        np.testing.assert_allclose(acc[-1], spec.liftoff_acceleration(ref.gravity), atol=1e-9)
    # ... while really changing the interior
    assert np.abs(trajectory(spec, 9.81)[1] - trajectory(flat, 9.81)[1]).max() > 1e-3


def test_velocity_and_acceleration_are_the_derivatives_of_position(ref):
    h = 1e-6
    t = np.linspace(0.01, 0.39, 50)
    _, p_plus, *_ = trajectory(ref.takeoff, ref.gravity, t + h)
    _, p_minus, *_ = trajectory(ref.takeoff, ref.gravity, t - h)
    _, pos, vel, acc = trajectory(ref.takeoff, ref.gravity, t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), vel, atol=1e-6)
    np.testing.assert_allclose((p_plus - 2 * pos + p_minus) / h**2, acc, atol=2e-3)


def test_ballistic_liftoff_velocity_reaches_the_wanted_jump(ref):
    spec = ref.takeoff
    g = ref.gravity
    vx, vy = spec.liftoff_velocity(g)
    apex = vy**2 / (2 * g)
    flight = 2 * vy / g
    assert apex == pytest.approx(spec.jump_height, rel=1e-12)
    assert vx * flight == pytest.approx(spec.jump_distance, rel=1e-12)


# ------------------------------------------------------------------ IK, motion space


def test_inverse_kinematics_reproduces_the_path(plan, ref):
    back = centroid(ref.segments, plan.knee, plan.hip)
    assert np.abs(back - plan.centroid).max() < 1e-9
    assert np.all(np.sign(plan.knee) == knee_branch(ref))


@settings(deadline=None, max_examples=80)
@given(st.floats(-2.0, -0.05), st.floats(-1.0, 1.2))
def test_ik_round_trip_on_the_negative_branch(knee, hip):
    seg = pamleg.reference_leg().segments
    ik = inverse_kinematics(seg, centroid(seg, knee, hip), branch=-1)
    assert ik.reachable
    np.testing.assert_allclose(centroid(seg, ik.knee, ik.hip), centroid(seg, knee, hip),
                               atol=1e-9)
    assert ik.knee == pytest.approx(knee, abs=1e-7)


def test_unreachable_point_is_flagged():
    seg = pamleg.reference_leg().segments
    ik = inverse_kinematics(seg, [[0.0, 2.0], [0.0, 0.4]])
    assert ik.reachable.tolist() == [False, True]
    assert np.isnan(ik.knee[0])


def test_motion_space_polygon_agrees_with_joint_limits(ref):
    poly = MplPath(motion_space_boundary(ref, n=400))
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.4, 0.4, 4000), rng.uniform(0.0, 0.6, 4000)])
    ik = inverse_kinematics(ref.segments, pts, knee_branch(ref))
    (k0, k1), (h0, h1) = ref.limits.knee, ref.limits.hip
    with np.errstate(invalid="ignore"):
        margin = np.minimum.reduce([ik.knee - k0, k1 - ik.knee, ik.hip - h0, h1 - ik.hip])
    inside_ik = ik.reachable & (margin > 0)
    clear = ~ik.reachable | (np.abs(np.nan_to_num(margin, nan=1.0)) > 0.01)
    inside_poly = poly.contains_points(pts)
    assert inside_ik[clear].any() and (~inside_ik[clear]).any()
    np.testing.assert_array_equal(inside_poly[clear], inside_ik[clear])


def test_path_stays_inside_the_motion_space(plan, ref):
    poly = MplPath(motion_space_boundary(ref, n=400))
    assert poly.contains_points(plan.centroid).all()
    assert plan.within_limits.all()
    assert np.degrees(np.ptp(plan.knee)) <= 85 and np.degrees(np.ptp(plan.hip)) <= 55


# ------------------------------------------------------------------ limits and bad input


def test_limit_violation_names_joint_time_and_angle(reference_leg_dict):
    reference_leg_dict["takeoff"].update(u1=0.0, u2=1000.0)  # a countermovement dip
    leg = _leg(reference_leg_dict)
    with pytest.raises(TakeoffError, match=r"knee angle .* deg at t = .* s .*outside"):
        plan_takeoff(leg)
    plan = plan_takeoff(leg, allow_violations=True)
    assert plan.violations and plan.violations[0].joint == "knee"
    assert not plan.within_limits.all()
    v = plan.violations[0]
    i = int(np.argmin(np.abs(plan.t - v.t)))
    assert plan.knee[i] == pytest.approx(plan.knee.min()) == pytest.approx(v.angle)



def test_a_resampled_plan_is_the_plan_at_those_times(ref, plan):
    """The motion on a simulation's steps: the same take-off, not a second plan."""
    t = np.arange(0, 401) * 1e-3
    again = plan.resampled(t)
    direct = plan_takeoff(ref, t=t)
    for name in ("t", "centroid", "velocity", "acceleration", "knee", "hip"):
        np.testing.assert_array_equal(getattr(again, name), getattr(direct, name))
    assert again.leg is ref and again.violations == ()


def test_a_resampled_plan_checks_its_samples(reference_leg_dict):
    reference_leg_dict["takeoff"].update(u1=0.0, u2=1000.0)  # a countermovement dip
    plan = plan_takeoff(_leg(reference_leg_dict), allow_violations=True)
    with pytest.raises(TakeoffError, match=r"knee angle .* deg at t = .* s .*outside"):
        plan.resampled(np.linspace(0.0, plan.t[-1], 101))

BAD_TAKEOFF = [
    ("lambda1", 2, "lambda1"),
    ("lambda3", 3.5, "lambda3"),
    ("duration", 0.0, "duration"),
    ("duration", -0.4, "duration"),
    ("samples", 3, "samples"),
    ("samples", 100.5, "samples"),
    ("start", [0.0, 0.9], "start"),          # beyond reach
    ("liftoff", [0.0, 0.13], "liftoff"),     # reachable, outside the motion space
    ("start", [0.0, float("nan")], "start"),
    ("colour", 3, "colour"),                  # unknown key
]


@pytest.mark.parametrize("key,value,named", BAD_TAKEOFF)
def test_bad_takeoff_input_exits_2_with_one_line(key, value, named, reference_leg_dict,
                                                 write_leg, run_main):
    reference_leg_dict["takeoff"][key] = value
    path = write_leg(reference_leg_dict)
    r = run_main("takeoff", "--leg", path, "--json")
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and named in lines[0]
    assert "Traceback" not in r.stderr


def test_path_leaving_the_motion_space_fails_then_shows_with_flag(reference_leg_dict,
                                                                 write_leg, run_pamleg):
    reference_leg_dict["takeoff"]["u2"] = 1000.0  # a dip below the crouch
    path = write_leg(reference_leg_dict)
    r = run_pamleg("takeoff", "--leg", path)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1
    assert "t = " in r.stderr and ("knee" in r.stderr or "hip" in r.stderr)
    assert "Traceback" not in r.stderr
    r = run_pamleg("takeoff", "--leg", path, "--json", "--ignore-limits")
    assert r.returncode == 0
    assert json.loads(r.stdout)["t"]
    assert "outside its limits" in r.stderr


def test_path_leaving_the_reach_names_the_time(reference_leg_dict, write_leg, run_main):
    reference_leg_dict["takeoff"]["u2"] = 6000.0  # the centroid would pass below the ankle
    r = run_main("takeoff", "--leg", write_leg(reference_leg_dict), "--ignore-limits")
    assert r.returncode == 2 and r.stdout == ""
    assert "leaves the leg's reach at t = " in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_missing_takeoff_table_is_named(reference_leg_dict, write_leg, run_main):
    del reference_leg_dict["takeoff"]
    path = write_leg(reference_leg_dict)
    r = run_main("stiffness-range", "--leg", path)
    assert r.returncode == 2 and "[takeoff]" in r.stderr and r.stdout == ""


def test_velocity_given_twice_is_rejected(reference_leg_dict):
    reference_leg_dict["takeoff"]["liftoff_velocity"] = [0.0, 1.0]
    with pytest.raises(pamleg.LegError, match="liftoff_velocity"):
        _leg(reference_leg_dict)


def test_velocity_given_directly(reference_leg_dict):
    del reference_leg_dict["takeoff"]["jump_height"]
    del reference_leg_dict["takeoff"]["jump_distance"]
    reference_leg_dict["takeoff"]["liftoff_velocity"] = [-0.5, 0.9]
    plan = plan_takeoff(_leg(reference_leg_dict))
    np.testing.assert_allclose(plan.velocity[-1], [-0.5, 0.9], atol=1e-9)


# ------------------------------------------------------------------ stiffness range (Fig. 6)


def test_reference_leg_reproduces_the_paper_ranges_within_5_percent(ref):
    rng = stiffness_range(ref)
    for joint, want in (("knee", (3.45, 9.24)), ("hip", (14.64, 39.01))):
        got = rng.bounds(joint, "paper")
        np.testing.assert_allclose(got, want, rtol=0.05)
        assert rng.not_ok(joint) == 0
        # the exact form differs (a finding, not a failure): its top is higher
        assert rng.bounds(joint, "exact")[1] > got[1] * 1.02


def test_range_bounds_match_a_brute_force_search(ref, plan):
    rng = stiffness_range(ref, plan, n_pressures=5)
    p = np.linspace(0.0, ref.pam.p_max, 401)
    for joint, geom, angle in (("knee", ref.knee, plan.knee), ("hip", ref.hip, plan.hip)):
        r = evaluate_joint(geom, ref.pam, angle[:, None], p)
        for form, K in (("exact", r.stiffness), ("paper", r.stiffness_paper)):
            K = np.where(r.ok, K, np.nan)
            np.testing.assert_allclose(rng.bounds(joint, form), (np.nanmin(K), np.nanmax(K)),
                                       rtol=1e-12)
        lo, hi = rng.where(joint, "paper")
        assert lo["pressure"] == 0.0 and lo["stiffness"] == pytest.approx(geom.k)
        assert hi["pressure"] == ref.pam.p_max


def test_changing_a_lever_changes_the_range(reference_leg_dict):
    base = stiffness_range(_leg(reference_leg_dict)).bounds("knee", "paper")
    reference_leg_dict["knee"]["t2"] *= 0.9
    assert stiffness_range(_leg(reference_leg_dict)).bounds("knee", "paper")[1] < base[1]


def test_calibration_script_checks_the_shipped_leg():
    r = subprocess.run([sys.executable, str(REPO / "examples/calibrate_reference_leg.py"),
                        "--check"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "MISS" not in r.stdout


# ------------------------------------------------------------------ CLI contract


def test_takeoff_json_contract(run_pamleg, plan):
    r = run_pamleg("takeoff", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) == {"t", "centroid", "velocity", "acceleration", "knee", "hip"}
    for key in ("centroid", "velocity", "acceleration"):
        assert set(d[key]) == {"x", "y"}
    np.testing.assert_allclose(d["knee"], plan.knee, rtol=1e-12)
    np.testing.assert_allclose(d["centroid"]["y"], plan.centroid[:, 1], rtol=1e-12)
    assert len(d["t"]) == plan.t.size == pamleg.reference_leg().takeoff.samples


def test_stiffness_range_json_contract(run_main, ref):
    r = run_main("stiffness-range", "--json")
    assert r.returncode == 0
    d = json.loads(r.stdout)
    assert d["pressure"] == [0.0, ref.pam.p_max]
    for joint in ("knee", "hip"):
        lo, hi = d[joint]["paper"]
        assert lo < hi and d[joint]["exact"][1] > hi
        assert {"t", "knee", "hip", "pressure"} <= set(d[joint]["paper_at"][1])


def test_takeoff_text_table(run_main):
    r = run_main("takeoff")
    assert r.returncode == 0 and "knee (deg)" in r.stdout and "samples" in r.stdout
    assert math.isfinite(float(r.stdout.splitlines()[2].split()[0]))


# ------------------------------------------------------------------ [takeoff] centroid = "com"


@pytest.mark.parametrize("name", ["antagonistic", "biarticular", "dmsp10"])
def test_com_plan_puts_the_whole_body_com_on_eq1(name):
    """Each posture's COM (summed over the simulated bodies) is the planned point."""
    from pamleg.geometry.mass_kinematics import com_from_hip, mass_model

    leg = pamleg.shipped_leg(name)
    tk = plan_takeoff(leg)
    assert tk.centroid_kind == "com"
    com = tk.hip_position + com_from_hip(mass_model(leg), tk.knee, tk.hip)
    np.testing.assert_allclose(com, tk.centroid, rtol=0, atol=1e-12)
    # the hip is above the COM: the leg's own mass hangs below it
    assert np.all(tk.hip_position[:, 1] > tk.centroid[:, 1])


def test_hip_plan_is_the_hip(plan):
    assert plan.centroid_kind == "hip"
    np.testing.assert_allclose(plan.hip_position, plan.centroid, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["reference", "antagonistic"])
def test_joint_rates_are_the_derivatives_of_the_posture(name):
    """Finite differences of the IK posture against the plan's rates and accelerations."""
    leg = pamleg.shipped_leg(name)
    t = np.linspace(0.0, leg.takeoff.duration, 8001)
    tk = plan_takeoff(leg, t=t)
    h = t[1] - t[0]
    fd = np.gradient(tk.q, h, axis=0)
    np.testing.assert_allclose(tk.qd[1:-1], fd[1:-1], rtol=0, atol=1e-5)
    np.testing.assert_allclose(tk.qdd[2:-2], np.gradient(tk.qd, h, axis=0)[2:-2], rtol=0,
                               atol=1e-3)


def test_trajectories_are_each_take_offs_own_trajectory():
    """Several take-offs at once (their own durations, points, jumps and shaping terms):
    row c is trajectory() of take-off c; mixed sample counts are refused."""
    import dataclasses

    leg = pamleg.shipped_leg("biarticular")
    tk = leg.takeoff
    specs = [dataclasses.replace(tk, duration=0.3 + 0.05 * i, u1=tk.u1 * (1 - 0.3 * i),
                                 lambdas=(3.0 + i, 3.0, 4.0, 3.0 + i),
                                 liftoff=(tk.liftoff[0] + 0.01 * i, tk.liftoff[1]),
                                 jump_height=0.05 + 0.02 * i) for i in range(4)]
    t, pos, vel, acc = trajectories(specs, leg.gravity)
    assert t.shape == (4, tk.samples) and pos.shape == vel.shape == acc.shape == (4, tk.samples, 2)
    for c, s in enumerate(specs):
        for a, b in zip((t[c], pos[c], vel[c], acc[c]), trajectory(s, leg.gravity), strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    # shared times
    t2, pos2, _, _ = trajectories(specs, leg.gravity, t=np.linspace(0.0, 0.2, 11))
    np.testing.assert_allclose(pos2[2], trajectory(specs[2], leg.gravity,
                                                   np.linspace(0.0, 0.2, 11))[1], rtol=1e-13)
    with pytest.raises(ValueError, match="same samples"):
        trajectories([tk, dataclasses.replace(tk, samples=11)], leg.gravity)
    with pytest.raises(ValueError, match="at least one"):
        trajectories([], leg.gravity)
