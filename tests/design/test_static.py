"""Static objectives of a candidate batch: static_metrics against the per-leg planner.

The peer is :func:`pamleg.planning.plan_takeoff_pressures` on each candidate
leg (built by the leg reader from a perturbed shipped leg document); the
compiled kernel is also checked against its NumPy twin, and its per-sample
bounded least squares against :func:`pamleg.planning.bvls.bounded_lstsq`.

Tolerances: fractions and the all-``ok`` flag exactly; ``peak_pressure`` to
1e-9 relative; ``error_mean`` to 1e-9 relative plus 1e-12 absolute, since a
sample realised exactly has an error of rounding size (1e-16), different in
every implementation (the exact threshold is 1e-9, three orders above it).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib

import numpy as np
import pytest

from pamleg.design import _plan_kernel, candidate_leg, sample_parameters
from pamleg.design.batch import LegBatch, leg_batch_from_legs
from pamleg.design.static import StaticMetrics, _numpy_metrics, static_metrics
from pamleg.errors import PamlegError
from pamleg.geometry.kinematics import SINGULAR_TOL
from pamleg.io.designspec import spec_from_dict
from pamleg.io.legfile import leg_from_dict, shipped_leg_text
from pamleg.motion.takeoff import plan_takeoff
from pamleg.planning.pressures import EXACT_RTOL
from pamleg.planning.takeoff_pressures import plan_takeoff_pressures
from pamleg.stiffness import affine_terms, muscle_states
from pamleg.stiffness.ellipse import ellipse_from_axes

A, B, THETA = 0.15, 0.09, math.pi / 2
PER_STRUCTURE = 32
compiled = pytest.mark.skipif(not _plan_kernel.available(), reason="numba not usable")


def _perturbed(name: str, count: int, seed: int) -> list:
    """Up to `count` legs: the shipped leg with attachments, l0, l1 and springs moved a little."""
    base = tomllib.loads(shipped_leg_text(name))
    rng = np.random.default_rng(seed)
    legs = []
    for k in range(3 * count):
        doc = copy.deepcopy(base)
        doc["segments"]["l1"] *= 1.0 + rng.uniform(-0.04, 0.04)
        for muscle in doc["muscle"]:
            for end in ("origin", "insertion"):
                muscle[end]["at"] = [v + rng.uniform(-0.004, 0.004) for v in muscle[end]["at"]]
            muscle["l0"] *= 1.0 + rng.uniform(-0.01, 0.02)
        for spring in doc["spring"]:
            spring["k"] *= 1.0 + rng.uniform(-0.3, 0.3)
        try:
            legs.append(leg_from_dict(doc, f"<{name} candidate {k}>"))
        except PamlegError:
            continue  # the reader refuses it: not a candidate
        if len(legs) == count:
            break
    assert len(legs) == count
    return legs


@pytest.fixture(scope="module")
def candidates():
    """{structure: (legs, take-offs, batch)} for the 3- and 5-muscle shipped legs."""
    out = {}
    for seed, name in enumerate(("biarticular", "antagonistic")):
        legs = _perturbed(name, PER_STRUCTURE, seed)
        tks = [plan_takeoff(leg) for leg in legs]
        out[name] = (legs, tks, leg_batch_from_legs(legs, tks))
    return out


def _K_F(batch: LegBatch) -> np.ndarray:
    return np.broadcast_to(ellipse_from_axes(A, B, THETA).K_F, (batch.t.shape[0], 2, 2))


def _reach(leg, tk) -> np.ndarray:  # noqa: ANN001
    """[max_i min_p K_jj, min_i max_p K_jj] per joint from the NumPy affine terms."""
    terms = affine_terms(leg, tk.knee, tk.hip)
    ok = muscle_states(leg.muscles, terms.length, np.zeros_like(terms.length)) == 0
    out = np.empty((2, 2))
    for j in range(2):
        gen = np.where(ok, terms.p_max * terms.C[..., j, j], 0.0)
        out[j] = [(terms.K0[:, j, j] + np.minimum(gen, 0.0).sum(-1)).max(),
                  (terms.K0[:, j, j] + np.maximum(gen, 0.0).sum(-1)).min()]
    return out


def _assert_close(a: np.ndarray, b: np.ndarray, atol: float = 0.0) -> None:
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=atol)


@pytest.mark.parametrize("name", ["biarticular", "antagonistic"])
@pytest.mark.parametrize("loaded", [False, True])
def test_every_metric_is_the_per_leg_planners(candidates, name, loaded):
    legs, tks, batch = candidates[name]
    got = static_metrics(batch, _K_F(batch), loaded=loaded)
    assert isinstance(got, StaticMetrics) and got.size == len(legs)
    assert got.names == legs[0].muscle_names and got.options["loaded"] is loaded
    want = {k: [] for k in ("fraction", "torque", "error", "peak", "ok", "reach")}
    for leg, tk in zip(legs, tks, strict=True):
        plan = plan_takeoff_pressures(leg, A, B, THETA, takeoff=tk, loaded=loaded)
        with_t = plan_takeoff_pressures(leg, A, B, THETA, takeoff=tk, loaded=loaded,
                                        with_torque=True)
        want["fraction"].append(plan.feasible_fraction)
        want["torque"].append(with_t.feasible_fraction)
        want["error"].append(plan.error.mean())
        want["peak"].append(plan.pressures.max())
        want["ok"].append(bool(np.all(plan.state == 0)))
        want["reach"].append(_reach(leg, tk))
    np.testing.assert_array_equal(got.realised_fraction, want["fraction"])
    np.testing.assert_array_equal(got.torque_fraction, want["torque"])
    _assert_close(got.error_mean, want["error"], atol=1e-12)
    _assert_close(got.peak_pressure, want["peak"])
    np.testing.assert_array_equal(got.muscles_ok, want["ok"])
    _assert_close(got.reach, np.array(want["reach"]), atol=1e-9)
    np.testing.assert_array_equal(got.knee_reach, got.reach[:, 0])
    np.testing.assert_array_equal(got.joint_reach("hip"), got.hip_reach)
    assert np.all(got.regular)
    # the perturbed legs are not all alike: the comparison sees both outcomes
    assert len(set(want["fraction"])) > 1 or len(set(np.round(want["error"], 6))) > 1


@compiled
@pytest.mark.parametrize("name", ["biarticular", "antagonistic"])
@pytest.mark.parametrize("loaded", [False, True])
def test_the_compiled_kernel_is_its_numpy_twin(candidates, name, loaded):
    batch = candidates[name][2]
    fast = static_metrics(batch, _K_F(batch), loaded=loaded, torque_weight=0.7)
    slow = _numpy_metrics(batch, _K_F(batch), loaded=loaded, torque_weight=0.7)
    assert fast.options["compiled"] and not slow.options["compiled"]
    np.testing.assert_array_equal(fast.realised_fraction, slow.realised_fraction)
    np.testing.assert_array_equal(fast.torque_fraction, slow.torque_fraction)
    np.testing.assert_array_equal(fast.muscles_ok, slow.muscles_ok)
    _assert_close(fast.error_mean, slow.error_mean, atol=1e-12)
    _assert_close(fast.peak_pressure, slow.peak_pressure)
    _assert_close(fast.reach, slow.reach, atol=1e-9)
    # the torque plan's active-set iterations start from the sample before (a few more with
    # 3 muscles, fewer with 5, bench_design.py); the
    # stiffness plan takes the same steps: its iterations agree (to the odd rounding tie)
    assert fast.iterations.sum() <= 1.05 * slow.iterations.sum()
    stiff = static_metrics(batch, _K_F(batch), loaded=loaded, torque=False)
    stiff_slow = _numpy_metrics(batch, _K_F(batch), loaded=loaded, torque=False)
    assert np.abs(stiff.iterations - stiff_slow.iterations).sum() <= (
        0.01 * stiff_slow.iterations.sum())


def test_a_candidate_does_not_depend_on_the_others(candidates):
    batch = candidates["antagonistic"][2]
    K_F = _K_F(batch)
    whole = static_metrics(batch, K_F, loaded=True)
    perm = np.random.default_rng(5).permutation(batch.size)
    permuted = static_metrics(_take(batch, perm), K_F, loaded=True)
    alone = static_metrics(_take(batch, np.array([7])), K_F, loaded=True)
    for f in ("realised_fraction", "torque_fraction", "error_mean", "peak_pressure",
              "muscles_ok", "reach", "iterations"):
        np.testing.assert_array_equal(getattr(permuted, f), getattr(whole, f)[perm])
        np.testing.assert_array_equal(getattr(alone, f), getattr(whole, f)[[7]])


def _take(batch: LegBatch, idx: np.ndarray) -> LegBatch:
    shared = ("names", "law", "body", "t", "force")
    return dataclasses.replace(batch, **{f.name: getattr(batch, f.name)[idx]
                                         for f in dataclasses.fields(batch)
                                         if f.name not in shared})


def test_a_stiffer_request_is_realised_less(candidates):
    """Property: scaling K_F up past what p_max gives lowers the realised fraction."""
    batch = candidates["biarticular"][2]
    base = static_metrics(batch, _K_F(batch), torque=False)
    stiff = static_metrics(batch, 4.0 * _K_F(batch), torque=False)
    assert np.all(stiff.realised_fraction <= base.realised_fraction)
    assert np.mean(stiff.realised_fraction) < np.mean(base.realised_fraction)
    assert np.all(stiff.peak_pressure >= base.peak_pressure - 1e-6)


def test_without_torque_or_body_the_torque_fraction_is_nan(candidates):
    legs, tks, batch = candidates["biarticular"]
    off = static_metrics(batch, _K_F(batch), torque=False)
    assert np.all(np.isnan(off.torque_fraction)) and not off.options["torque"]
    no_body = dataclasses.replace(batch, force=None)
    got = static_metrics(no_body, _K_F(batch))
    assert np.all(np.isnan(got.torque_fraction))
    np.testing.assert_array_equal(got.realised_fraction, off.realised_fraction)
    with pytest.raises(ValueError, match="loaded needs"):
        static_metrics(no_body, _K_F(batch), loaded=True)


def test_bad_arguments_name_themselves(candidates):
    batch = candidates["biarticular"][2]
    with pytest.raises(ValueError, match="K_F must have shape"):
        static_metrics(batch, np.eye(2))
    bad = np.array(_K_F(batch))
    bad[3, 0, 0] = np.nan
    with pytest.raises(ValueError, match="K_F must be finite"):
        static_metrics(batch, bad)
    with pytest.raises(ValueError, match="torque_weight"):
        static_metrics(batch, _K_F(batch), torque_weight=0.0)


@pytest.mark.parametrize("twin", [False, True])
def test_a_singular_posture_gives_nan_figures(candidates, twin):
    batch = candidates["biarticular"][2]
    knee = batch.knee.copy()
    knee[2, 50] = 0.0  # a straight knee: det J = 0, the planner refuses it
    bent = dataclasses.replace(batch, knee=knee)
    run = _numpy_metrics if twin else static_metrics
    got = run(bent, _K_F(batch))
    good = run(batch, _K_F(batch))
    assert not got.regular[2] and np.all(np.delete(got.regular, 2))
    for f in ("realised_fraction", "torque_fraction", "error_mean", "peak_pressure"):
        assert np.isnan(getattr(got, f)[2])
        np.testing.assert_array_equal(np.delete(getattr(got, f), 2),
                                      np.delete(getattr(good, f), 2))
    assert np.all(np.isnan(got.reach[2])) and not got.muscles_ok[2]


# ------------------------------------------------- the per-sample bounded least squares


def test_the_kernel_uses_the_planners_tolerances():
    # written into the kernel; its bounded least squares is tests/core/test_bvls_kernel.py's
    assert EXACT_RTOL == 1e-9 and SINGULAR_TOL == 1e-6


# ------------------------------------- ties of the antagonistic leg's parallel columns
#
# The antagonistic leg's two one-joint pairs (knee_ext/knee_flex, hip_ext/hip_flex)
# give parallel columns of the plan's system: where the bounded least squares stops
# on a pair, its minimisers form a segment and the multipliers of the pair are equal
# but for rounding, so the end that bvls.py returns (and with it the peak pressure)
# is decided by the last bits of A.  The kernel must build A to the bit as the
# planner does (a kernel with its own sines and paths, equal to 1e-15, gave
# 600 kPa where the planner gives 451 kPa).

#: A design spec whose candidate 2 (48 Sobol points, seed 11) met such a tie.
TIE_SPEC = {"base": "antagonistic",
            "vary": {"segments.l1": [0.24, 0.26],
                     "muscle.bi.insertion.at": [[0.03, 0.0], [0.05, 0.02]],
                     "spring.knee.k": [0.0, 1.0]},
            "objectives": {"peak_pressure": "min"}}


def _kernel_pressures(batch: LegBatch, K_F: np.ndarray, loaded: bool) -> np.ndarray:
    """The compiled stiffness-only plan's pressures, Pa, ``(C, n, M)``."""
    force = np.zeros((batch.t.shape[0], 2)) if batch.force is None else batch.force
    return _plan_kernel.static_plan(batch, K_F, force, loaded, False, 1.0,
                                    pressures=True)["pressures"]


@pytest.fixture(scope="module")
def tie_leg():
    spec = spec_from_dict(TIE_SPEC, "<tie spec>")
    # the tie was found on the hip's take-off of the antagonistic leg, before it planned
    # its whole-body centre of mass: keep those postures
    base = copy.deepcopy(dict(spec.base_data))
    base["takeoff"] = {**base["takeoff"], "centroid": "hip", "start": [0.02, 0.41],
                       "liftoff": [0.03, 0.55]}
    spec = dataclasses.replace(spec, base_data=base)
    leg, why = candidate_leg(spec, sample_parameters(spec, 48, 11)[2])
    assert leg is not None, why
    tk = plan_takeoff(leg)
    K_F = np.broadcast_to(ellipse_from_axes(leg.study.a, leg.study.b, leg.study.theta_e).K_F,
                          (tk.knee.shape[0], 2, 2))
    return leg, tk, K_F, plan_takeoff_pressures(leg, leg.study.a, leg.study.b,
                                                leg.study.theta_e, takeoff=tk)


@pytest.mark.parametrize("twin", [False, True])
def test_a_tie_between_parallel_columns_breaks_as_in_the_planner(tie_leg, twin):
    leg, tk, K_F, plan = tie_leg
    # the planner's figures on this candidate (sample 0 is coupling-sign)
    assert plan.pressures.max() == pytest.approx(451442.76984682, rel=1e-9)
    assert plan.reason_labels[0] == "coupling-sign"
    run = _numpy_metrics if twin else static_metrics
    got = run(leg_batch_from_legs([leg], [tk]), K_F)
    assert got.options["compiled"] is (not twin and _plan_kernel.available())
    _assert_close(got.peak_pressure, [plan.pressures.max()])       # was 600000 Pa
    np.testing.assert_array_equal(got.realised_fraction, [plan.feasible_fraction])
    _assert_close(got.error_mean, [plan.error.mean()], atol=1e-12)


@compiled
def test_the_kernel_plans_every_sample_of_the_tie_as_the_planner(tie_leg):
    leg, tk, K_F, plan = tie_leg
    got = _kernel_pressures(leg_batch_from_legs([leg], [tk]), K_F, False)[0]
    # at the tie (sample 188) knee_ext 8.5 kPa and knee_flex 600 kPa realise what
    # knee_flex at 392 kPa alone does: the same error, another minimiser
    np.testing.assert_allclose(got, plan.pressures, rtol=0.0, atol=1e-9 * 600000.0)


def _varied_antagonistic(count: int, seed: int) -> list:
    """`count` antagonistic legs moved as a design search moves them (with springs near 0)."""
    base = tomllib.loads(shipped_leg_text("antagonistic"))
    rng = np.random.default_rng(seed)
    legs = []
    while len(legs) < count:
        doc = copy.deepcopy(base)
        doc["segments"]["l1"] = rng.uniform(0.24, 0.26)
        for muscle in doc["muscle"]:
            for end in ("origin", "insertion"):
                muscle[end]["at"] = [v + rng.uniform(-0.004, 0.004) for v in muscle[end]["at"]]
            muscle["l0"] *= 1.0 + rng.uniform(0.0, 0.02)
        bi = next(m for m in doc["muscle"] if m["name"] == "bi")
        bi["insertion"]["at"] = [rng.uniform(0.03, 0.05), rng.uniform(0.0, 0.02)]
        for spring in doc["spring"]:
            spring["k"] *= rng.choice([rng.uniform(0.0, 0.05), rng.uniform(0.7, 1.3)])
        try:
            legs.append(leg_from_dict(doc, "<antagonistic variant>"))
        except PamlegError:
            continue  # the reader refuses it: not a candidate
    return legs


#: Requested ellipses (a, b, theta_e): the study's, rounder, flatter, turned.
ELLIPSES = ((0.15, 0.09, math.pi / 2), (0.12, 0.11, math.pi / 2), (0.2, 0.06, math.pi / 3),
            (0.15, 0.09, 2.0 * math.pi / 3))


@compiled
@pytest.mark.parametrize("loaded", [False, True])
def test_many_varied_antagonistic_legs_plan_every_sample_as_the_planner(loaded):
    """Property over 4 x 40 candidates per loading: per-sample pressures, peak, fractions."""
    per = 40
    legs = _varied_antagonistic(len(ELLIPSES) * per, 21 + loaded)
    tks = [plan_takeoff(leg) for leg in legs]
    ties = 0
    for e, (a, b, theta) in enumerate(ELLIPSES):
        sl = slice(e * per, (e + 1) * per)
        batch = leg_batch_from_legs(legs[sl], tks[sl])
        K_F = np.broadcast_to(ellipse_from_axes(a, b, theta).K_F, (batch.t.shape[0], 2, 2))
        got = static_metrics(batch, K_F, loaded=loaded)
        pressures = _kernel_pressures(batch, K_F, loaded)
        for c, (leg, tk) in enumerate(zip(legs[sl], tks[sl], strict=True)):
            plan = plan_takeoff_pressures(leg, a, b, theta, takeoff=tk, loaded=loaded)
            np.testing.assert_allclose(pressures[c], plan.pressures, rtol=0.0,
                                       atol=1e-9 * 600000.0, err_msg=f"ellipse {e} leg {c}")
            assert got.realised_fraction[c] == plan.feasible_fraction
            _assert_close(got.peak_pressure[c], plan.pressures.max())
            _assert_close(got.error_mean[c], plan.error.mean(), atol=1e-12)
            # a pair on the segment of minimisers: both ends give the same K_q
            ties += np.any((plan.pressures[:, 0] > 0.0) & (plan.pressures[:, 1] > 0.0))
    assert ties > 0  # the candidates do meet the co-contraction of a pair
