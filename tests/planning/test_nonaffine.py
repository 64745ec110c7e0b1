"""Planning with force laws not affine in pressure (Sárosi's, a measured map).

Targets are generated from known pressures with the *true* law
(:func:`pamleg.stiffness.leg_stiffness`), so the planner must find pressures
that realise them exactly; the realised stiffness is checked against the
target with the true law again, never with the planner's linearisation.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

import pamleg
from conftest import DMSP10_MAP, toml_dumps
from pamleg.errors import PlanError
from pamleg.geometry.kinematics import jacobian
from pamleg.io.forcemap_file import force_map_from_data, read_force_data
from pamleg.model import LawParams
from pamleg.motion.takeoff import plan_takeoff
from pamleg.planning import PlanReason, solve_pressures
from pamleg.planning.diagonal import plan_stiffness
from pamleg.planning.joint_pressure import solve_joint_pressure as _solve_pressure
from pamleg.planning.newton import bounded_gauss_newton, pressure_thresholds
from pamleg.stiffness import (
    affine_terms,
    evaluate_muscles,
    leg_stiffness,
    leg_torque,
    linearised_terms,
)
from pamleg.stiffness.paper_joint import joint_posture
from pamleg.studies.realisable import realisable_set

FMAP = force_map_from_data(read_force_data(DMSP10_MAP))
#: Sárosi's law with b = 0 (the leg reader refuses tension at zero pressure, which
#: his published DMSP-20 coefficients give when stretched) and a threshold of
#: about 60-150 kPa over the working contractions.
SAROSI = {"a": -9.2194e-5, "b": 0.0, "c": -34.221, "d": -3.2256e-3, "e": 1.092e-3, "f": -60.0}
LAWS = {"sarosi": SAROSI, "map": {"map": FMAP}}


def with_law(leg, law: str, params: dict):
    """`leg` with every muscle on `law`."""
    muscles = tuple(dataclasses.replace(m, law=law, law_params=LawParams(params))
                    for m in leg.muscles)
    return dataclasses.replace(leg, muscles=muscles)


@pytest.fixture(scope="module")
def bi():
    return pamleg.shipped_leg("biarticular")


@pytest.fixture(scope="module")
def takeoff(bi):
    tk = plan_takeoff(bi)
    step = 4  # every 4th take-off sample: 51 postures keep the tests fast
    knee, hip = tk.knee[::step], tk.hip[::step]
    return knee, hip, jacobian(bi.segments, knee, hip)


def _known(leg, knee, hip, rng, low=0.15):
    """Pressures from the muscles' thresholds + `low` of the span up to 0.95 p_max."""
    st = evaluate_muscles(leg, knee, hip, np.zeros(len(leg.muscles)))
    thr = pressure_thresholds(leg, st.length, st.state != 0)
    p_max = np.array([m.p_max for m in leg.muscles])
    return thr + rng.uniform(low, 0.95, thr.shape) * (p_max - thr)


# ------------------------------------------------------------------ linearisation


@pytest.mark.parametrize("law,params", [("chou", {}), ("tondu", {"k": 1.3})])
def test_linearised_terms_of_an_affine_law_are_its_affine_terms(bi, takeoff, law, params):
    leg = with_law(bi, law, params)
    knee, hip, _ = takeoff
    exact = affine_terms(leg, knee, hip)
    p = np.random.default_rng(0).uniform(0.0, 6e5, knee.shape + (3,))
    lin = linearised_terms(leg, knee, hip, p)
    for name in ("K0", "C", "tau0", "T"):
        a, b = getattr(lin, name), getattr(exact, name)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.abs(b).max(), err_msg=name)


@pytest.mark.parametrize("law", sorted(LAWS))
def test_linearised_terms_are_the_tangent_of_the_true_law(bi, takeoff, law):
    leg = with_law(bi, law, LAWS[law])
    knee, hip, _ = takeoff
    p = _known(leg, knee, hip, np.random.default_rng(1), low=0.2)
    lin = linearised_terms(leg, knee, hip, p)
    # at p_k the terms give the true stiffness and torque
    K = lin.K0 + np.einsum("nm,nmij->nij", p, lin.C)
    tau = lin.tau0 + np.einsum("nm,nmi->ni", p, lin.T)
    np.testing.assert_allclose(K, leg_stiffness(leg, knee, hip, p), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tau, leg_torque(leg, knee, hip, p), rtol=1e-12, atol=1e-12)
    # C_m and T_m are the pressure derivatives (central differences, 1 Pa)
    for m in range(3):
        e = np.zeros(3)
        e[m] = 1.0
        dK = (leg_stiffness(leg, knee, hip, p + e) - leg_stiffness(leg, knee, hip, p - e)) / 2
        dT = (leg_torque(leg, knee, hip, p + e) - leg_torque(leg, knee, hip, p - e)) / 2
        np.testing.assert_allclose(lin.C[:, m], dK, atol=1e-6 * np.abs(dK).max())
        np.testing.assert_allclose(lin.T[:, m], dT, atol=1e-6 * np.abs(dT).max())


def test_sarosi_thresholds_are_where_the_affine_part_crosses_zero(bi, takeoff):
    leg = with_law(bi, "sarosi", SAROSI)
    knee, hip, _ = takeoff
    st = evaluate_muscles(leg, knee, hip, np.zeros(3))
    thr = pressure_thresholds(leg, st.length, st.state != 0)
    eps = st.contraction
    x = np.exp(SAROSI["c"] * eps)
    slope = SAROSI["a"] * x + SAROSI["d"] * eps + SAROSI["e"]
    closed = -(SAROSI["b"] * x + SAROSI["f"]) / slope  # S = slope p + (b x + f) = 0
    np.testing.assert_allclose(thr, closed, rtol=1e-9)
    assert np.all(thr > 5e4)  # a real threshold, so the Newton steps must handle it


# ------------------------------------------------------------------ recovery


def test_sarosi_recovers_known_pressures(bi, takeoff):
    leg = with_law(bi, "sarosi", SAROSI)
    knee, hip, J = takeoff
    p_known = _known(leg, knee, hip, np.random.default_rng(2))
    plan = solve_pressures(leg, knee, hip, J, leg_stiffness(leg, knee, hip, p_known))
    assert np.all(plan.exact) and np.all(plan.reason == PlanReason.OK)
    np.testing.assert_allclose(plan.pressures, p_known, rtol=0, atol=1e-6)


def test_map_realises_targets_from_known_pressures(bi, takeoff):
    """The measured map's dF/dl is not monotone in p: the solution may not be unique,
    but it must realise the target exactly, by the true law."""
    leg = with_law(bi, "map", LAWS["map"])
    knee, hip, J = takeoff
    p_known = _known(leg, knee, hip, np.random.default_rng(3))
    K_t = leg_stiffness(leg, knee, hip, p_known)
    plan = solve_pressures(leg, knee, hip, J, K_t)
    assert np.all(plan.exact) and np.all(plan.reason == PlanReason.OK)
    assert np.all((plan.pressures >= 0.0) & (plan.pressures <= 6e5))
    K = leg_stiffness(leg, knee, hip, plan.pressures)
    np.testing.assert_allclose(plan.K_q_realised, K, rtol=0, atol=1e-9)
    np.testing.assert_allclose(K, K_t, rtol=0, atol=1e-8 * np.abs(K_t).max())


@pytest.mark.parametrize("law", sorted(LAWS))
def test_torque_targets_are_realised_too(bi, takeoff, law):
    """With the torque rows the system is 5 x 3: a target made from known pressures
    (stiffness and torque) is still met exactly."""
    leg = with_law(bi, law, LAWS[law])
    knee, hip, J = takeoff
    p_known = _known(leg, knee, hip, np.random.default_rng(4))
    st = evaluate_muscles(leg, knee, hip, p_known)
    plan = solve_pressures(leg, knee, hip, J, st.K_q, torque_needed=st.torque)
    assert np.mean(plan.exact) > 0.95
    np.testing.assert_allclose(plan.torque_realised[plan.exact], st.torque[plan.exact],
                               atol=1e-8)


# ------------------------------------------------------------------ infeasible


@pytest.mark.parametrize("law", sorted(LAWS))
def test_reasons_above_p_max_and_negative(bi, takeoff, law):
    leg = with_law(bi, law, LAWS[law])
    knee, hip, J = takeoff
    rng = np.random.default_rng(6)
    p = _known(leg, knee, hip, rng, low=0.5)
    # one muscle above p_max (inside the measured map, up to 650 kPa); for the map the
    # knee's: the bi-articular muscle's dF/dl is flat there, so 640 kPa ~ 500 kPa
    m = 2 if law == "sarosi" else 0
    p[:, m] = 6.4e5
    plan = solve_pressures(leg, knee, hip, J, leg_stiffness(leg, knee, hip, p))
    # Sarosi's law is affine above its threshold: the solution is unique, so none is
    # exact; the map's need not be (another pressure triple may realise it)
    assert np.mean(plan.exact) < (0.01 if law == "sarosi" else 0.5)
    bad = ~plan.exact
    assert np.all(plan.reason[bad] != PlanReason.OK)
    assert np.mean(plan.reason[bad] == PlanReason.ABOVE_P_MAX) > 0.9
    assert np.mean(plan.reason_muscle[plan.reason == PlanReason.ABOVE_P_MAX] == m) > 0.9
    i = int(np.argmax((plan.reason == PlanReason.ABOVE_P_MAX) & (plan.reason_muscle == m)))
    assert f"above p_max ({plan.names[m]}" in plan.describe(i)
    # the bounded fit is inside the box, the bi-articular muscle at p_max
    assert np.all((plan.pressures >= 0.0) & (plan.pressures <= 6e5))
    assert np.mean(plan.active[bad, m] == 1) > 0.9
    # less than the springs give: a negative diagonal
    springs = leg_stiffness(leg, knee, hip, np.zeros(3))
    low = springs - np.array([[1.0, 0.0], [0.0, 1.0]])
    plan = solve_pressures(leg, knee, hip, J, low)
    assert not np.any(plan.exact)
    assert np.all(np.isin(plan.reason, [PlanReason.NEGATIVE_PRESSURE,
                                        PlanReason.COUPLING_SIGN]))
    assert np.any(plan.reason == PlanReason.NEGATIVE_PRESSURE)
    assert "negative pressure" in plan.describe(int(np.argmax(
        plan.reason == PlanReason.NEGATIVE_PRESSURE)))


def test_fit_residual_never_exceeds_that_at_p_max(bi, takeoff):
    leg = with_law(bi, "map", LAWS["map"])
    knee, hip, J = takeoff
    rng = np.random.default_rng(5)
    K_t = leg_stiffness(leg, knee, hip, rng.uniform(0, 6e5, knee.shape + (3,)))
    K_t = K_t * rng.uniform(0.3, 2.5, knee.shape)[:, None, None]
    plan = solve_pressures(leg, knee, hip, J, K_t)
    from pamleg.planning.pressure_system import foot_rows as _rows
    Jinv = np.linalg.inv(J)
    r_max = _rows(Jinv, leg_stiffness(leg, knee, hip, np.full(3, 6e5)) - K_t)
    assert np.all(plan.residual <= np.linalg.norm(r_max, axis=-1) * (1 + 1e-12))
    assert np.any(~plan.exact) and np.any(plan.exact)


def test_gauss_newton_on_a_scalar_threshold_problem():
    """r(x) = max(0, x - 1)^2 - c on [0, 4]: the lower bound 1 (the threshold)."""
    c = np.array([0.25, 4.0, 9.0 + 1.0])

    def lin(x, x_jac, idx):
        r = np.maximum(0.0, x - 1.0) ** 2 - c[idx, None]
        return r, (2.0 * np.maximum(0.0, x_jac - 1.0))[..., None]

    sol = bounded_gauss_newton(lin, np.full((3, 1), 4.0), np.ones((3, 1)), np.full((3, 1), 4.0),
                               atol=np.full(3, 1e-12))
    np.testing.assert_allclose(sol.x[:2, 0], [1.5, 3.0], atol=1e-9)
    assert sol.x[2, 0] == 4.0 and sol.residual[2] == pytest.approx(1.0)
    assert np.all(sol.converged)


# ------------------------------------------------------------------ legacy planner


def _paper_leg(law: str, params: dict):
    leg = pamleg.reference_leg()
    return dataclasses.replace(leg, pam=dataclasses.replace(leg.pam, law=law,
                                                            law_params=LawParams(params)))


def test_legacy_bisection_equals_the_closed_form_for_chou():
    leg = pamleg.reference_leg()
    theta = np.linspace(math.radians(-100), math.radians(-30), 40)
    posture = joint_posture(leg.knee, leg.pam, theta)
    c, _ = posture.pressure_coefficients()
    K = leg.knee.k + c * np.linspace(-0.2, 1.3, 40) * leg.pam.p_max
    p = _solve_pressure(posture, K, leg.knee.k, leg.pam.p_max)
    np.testing.assert_allclose(p, (K - leg.knee.k) / c, rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("law", sorted(LAWS))
def test_legacy_plan_realises_the_diagonal_with_a_nonaffine_law(law):
    leg = _paper_leg(law, LAWS[law])
    tk = plan_takeoff(leg)
    plan = plan_stiffness(leg, tk.knee, tk.hip, 0.15, 0.09, math.pi / 2)
    ok = plan.feasible
    assert np.mean(ok) > 0.2
    for joint, angle in (("knee", tk.knee), ("hip", tk.hip)):
        posture = joint_posture(getattr(leg, joint), leg.pam, angle[ok])
        K = posture.at(plan.pressure(joint)[ok]).stiffness
        np.testing.assert_allclose(K, plan.stiffness_of(joint)[ok], rtol=1e-9)
    # the infeasible joints are named, with a pressure outside 0..p_max
    for joint in ("knee", "hip"):
        bad = ~plan.feasible_muscles[:, plan.index(joint)]
        p = plan.pressure(joint)[bad]
        assert np.all(~np.isfinite(p) | (p < 0) | (p > leg.pam.p_max))


# ------------------------------------------------------------------ realisable, CLI


def test_realisable_refuses_a_nonaffine_law(bi):
    leg = with_law(bi, "map", LAWS["map"])
    with pytest.raises(PlanError, match="'knee' follows law 'map'.*not affine"):
        realisable_set(leg, -1.0, 0.6, scale=0.1)


def _leg_file(tmp_path, text: str, law_lines: str):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "dmsp.csv").write_bytes(DMSP10_MAP.read_bytes())
    data = tomllib.loads(text)
    data["pam"].update(tomllib.loads(law_lines))
    path = tmp_path / "leg.toml"
    path.write_text(toml_dumps(data), encoding="utf-8")
    return path


def _json(stdout: str):
    return json.loads(stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))


def test_cli_plan_json_on_a_map_muscle_set(run_main, tmp_path, monkeypatch):
    path = _leg_file(tmp_path, pamleg.shipped_leg_text("biarticular"),
                     'law = "map"\nmap = "maps/dmsp.csv"')
    monkeypatch.chdir(tmp_path / "maps")  # the map path is relative to the leg file
    r = run_main("plan", "--leg", path, "--a", "0.15", "--b", "0.09", "--theta-e-deg", "90",
                 "--json")
    assert r.returncode == 0, r.stderr
    out = _json(r.stdout)
    assert set(out["pressures"]) == {"knee", "hip", "bi"}
    p = np.array([out["pressures"][n] for n in ("knee", "hip", "bi")]).T
    assert np.all((p >= 0.0) & (p <= 6e5))
    assert 0 < sum(out["exact"]) < len(out["exact"])  # the map's leg realises part of it
    leg = pamleg.load_leg(path)
    K = leg_stiffness(leg, out["posture"]["knee"], out["posture"]["hip"], p)
    np.testing.assert_allclose(K, out["K_q_realised"], atol=1e-9)
    assert set(out["reason"]) <= {r.label for r in PlanReason}


def test_cli_plan_json_on_a_paper_leg_with_sarosi(run_main, tmp_path):
    law = "\n".join(f"{k} = {v!r}" for k, v in SAROSI.items())
    path = _leg_file(tmp_path, pamleg.reference_leg_text(), f'law = "sarosi"\n{law}')
    r = run_main("plan", "--leg", path, "--a", "0.15", "--b", "0.09", "--theta-e-deg", "90",
                 "--json")
    assert r.returncode == 0, r.stderr
    out = _json(r.stdout)
    assert len(out["pressures"]["knee"]) == len(out["pressures"]["hip"]) > 0


def test_cli_realisable_refuses_a_map_leg_in_one_line(run_main, tmp_path):
    path = _leg_file(tmp_path, pamleg.shipped_leg_text("biarticular"),
                     'law = "map"\nmap = "maps/dmsp.csv"')
    r = run_main("realisable", "--leg", path, "--knee-deg", "-60", "--hip-deg", "30")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "not affine in pressure" in r.stderr


# ------------------------------------------------------------------ compiled twin


@pytest.mark.slow
@pytest.mark.parametrize("law", sorted(LAWS))
def test_compiled_gauss_newton_agrees_with_numpy(bi, law, monkeypatch):
    from pamleg.planning import _newton_kernel

    leg = with_law(bi, law, LAWS[law])
    if not _newton_kernel.applies(leg, 10**6):  # pragma: no cover - numba missing
        pytest.skip("no compiled kernel here")
    tk = plan_takeoff(bi)
    knee, hip = np.tile(tk.knee, 2), np.tile(tk.hip, 2)  # 402 >= MIN_BATCH samples
    J = jacobian(bi.segments, knee, hip)
    p_known = _known(leg, knee, hip, np.random.default_rng(8))
    st = evaluate_muscles(leg, knee, hip, p_known)
    infeasible = np.arange(knee.size) % 7 == 0  # some samples need more than p_max
    K_t = np.where(infeasible[:, None, None], 3.0 * st.K_q, st.K_q)
    for torque in (None, st.torque):
        fast = solve_pressures(leg, knee, hip, J, K_t, torque_needed=torque)
        monkeypatch.setattr(_newton_kernel, "MIN_BATCH", 10**12)
        ref = solve_pressures(leg, knee, hip, J, K_t, torque_needed=torque)
        monkeypatch.undo()
        np.testing.assert_array_equal(fast.exact, ref.exact)
        e = ref.exact
        # exact solutions to 1e-9 p_max; a bounded fit (a stationary point that the
        # iteration approaches linearly, stopped by its step tolerance) to 1e-7
        np.testing.assert_allclose(fast.pressures[e], ref.pressures[e], rtol=0, atol=6e-4)
        np.testing.assert_allclose(fast.pressures[~e], ref.pressures[~e], rtol=0, atol=6e-2)
        # the reasons of the exact samples agree; of a bounded fit, the diagnosis is
        # made at its stationary point (the compiled path's, to 1e-7 p_max), where the
        # final linearisation can be ill-conditioned: a needed pressure below 0 and
        # one above p_max may then swap which is named first
        np.testing.assert_array_equal(fast.reason[e], ref.reason[e])
        assert np.mean(fast.reason == ref.reason) > 0.95
        np.testing.assert_array_equal(fast.state, ref.state)
        np.testing.assert_allclose(fast.K_q_realised[e], ref.K_q_realised[e], rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(fast.K_q_realised, ref.K_q_realised, rtol=1e-6, atol=1e-6)
        if torque is None:  # the map's restarts find nearly all (see bench_forcelaw.py)
            assert np.mean(fast.exact[~infeasible]) > 0.99
            assert not np.any(fast.exact[infeasible] & (law == "sarosi"))
