"""A candidate's figures and constraints (pamleg.design.evaluate), checked against the planner."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from twins import assert_same_figures

from pamleg.design import candidate_leg, sample_parameters
from pamleg.design.evaluate import (
    METRICS,
    constraints_met,
    evaluate_batch,
    leg_metrics,
    needs,
    plan_ellipse,
)
from pamleg.design.result import CandidateStatus
from pamleg.io.designspec import SpecError, spec_from_dict
from pamleg.io.legfile import shipped_leg
from pamleg.motion.takeoff import plan_takeoff
from pamleg.planning import plan_takeoff_pressures
from pamleg.stiffness import affine_terms

ALL = {"realised_fraction": "max", "torque_fraction": "max", "error_mean": "min",
       "peak_pressure": "min"}


def _spec(**extra):
    doc = {"base": "biarticular", "vary": {"spring.knee.k": [0.0, 1.0]}, "objectives": ALL}
    doc.update(extra)
    return spec_from_dict(doc, "spec.toml")


def test_figures_are_the_planners():
    spec = _spec(constraints={"muscles_ok": True, "knee_stiffness": [1.0, 2.0]})
    leg = shipped_leg("biarticular")
    tk = plan_takeoff(leg)
    got = leg_metrics(spec, leg, tk, frozenset(METRICS) - {"landing_stable_fraction"})
    assert set(got) == set(METRICS) - {"landing_stable_fraction"}
    s = leg.study
    plan = plan_takeoff_pressures(leg, s.a, s.b, s.theta_e, takeoff=tk)
    torque = plan_takeoff_pressures(leg, s.a, s.b, s.theta_e, takeoff=tk, with_torque=True)
    assert got["realised_fraction"] == plan.feasible_fraction
    # the calibrated leg (for the hip's take-off; its COM's take-off leaves one sample out)
    assert plan.feasible_fraction >= 200 / 201
    assert got["torque_fraction"] == torque.feasible_fraction
    assert got["error_mean"] == float(np.mean(plan.error))
    assert got["peak_pressure"] == float(plan.pressures.max())
    assert got["muscles_ok"] == 1.0
    # the reach: an affine law has its extremes at the corners, sum of one-sided terms
    terms = affine_terms(leg, tk.knee, tk.hip)
    pm = terms.p_max[..., None, None] * terms.C                       # (n, M, 2, 2)
    for j, name in enumerate(("knee", "hip")):
        c = pm[..., j, j]
        low = terms.K0[:, j, j] + np.minimum(c, 0).sum(-1)
        high = terms.K0[:, j, j] + np.maximum(c, 0).sum(-1)
        assert got[f"{name}_reach_low"] == pytest.approx(low.max(), rel=1e-12)
        assert got[f"{name}_reach_high"] == pytest.approx(high.min(), rel=1e-12)


def test_the_spec_plan_ellipse_and_the_base_default():
    leg = shipped_leg("biarticular")
    assert plan_ellipse(_spec(), leg) == {"a": leg.study.a, "b": leg.study.b,
                                          "theta_e": leg.study.theta_e}
    spec = _spec(plan={"a": 0.2, "b": 0.1, "theta_e_deg": 45.0, "loaded": True})
    assert plan_ellipse(spec, leg) == {"a": 0.2, "b": 0.1, "theta_e": math.radians(45.0)}
    got = leg_metrics(spec, leg)
    plan = plan_takeoff_pressures(leg, 0.2, 0.1, math.radians(45.0), loaded=True)
    assert got["error_mean"] == float(np.mean(plan.error))


def test_needs_and_constraints():
    spec = _spec(constraints={"muscles_ok": True, "hip_stiffness": [5.0, 10.0],
                              "max_peak_pressure": 5e5, "min_realised_fraction": 0.5})
    assert needs(spec) >= {"muscles_ok", "hip_reach_low", "hip_reach_high", "peak_pressure",
                           "realised_fraction"}
    v = {k: np.array([1.0, 1.0, 1.0, 0.0, 1.0]) for k in METRICS}
    v["hip_reach_low"] = np.array([4.0, 6.0, 4.0, 4.0, np.nan])
    v["hip_reach_high"] = np.array([11.0, 11.0, 9.0, 11.0, 11.0])
    v["peak_pressure"] = np.full(5, 4e5)
    v["realised_fraction"] = np.full(5, 0.6)
    np.testing.assert_array_equal(constraints_met(spec, v), [True, False, False, False, False])
    v["peak_pressure"][0] = 5.1e5
    assert not constraints_met(spec, v)[0]


def test_a_batch_marks_refused_candidates_with_the_readers_line():
    spec = spec_from_dict({"base": "biarticular", "vary": {"muscle.bi.l0": [0.30, 0.45]},
                           "objectives": {"realised_fraction": "max"}}, "s.toml")
    X = sample_parameters(spec, 8, 0)
    out = evaluate_batch(spec, X, 100)
    for i in range(8):
        leg, why = candidate_leg(spec, X[i], f"candidate {100 + i}")
        if leg is None:
            assert out.status[i] == CandidateStatus.REFUSED and out.reasons[i] == why
            assert np.all(np.isnan(out.metrics[i]))
        else:
            assert out.status[i] == CandidateStatus.EVALUATED and out.reasons[i] == ""
            assert out.metrics[i, METRICS.index("realised_fraction")] == leg_metrics(
                spec, leg)["realised_fraction"]
    assert {CandidateStatus.REFUSED, CandidateStatus.EVALUATED} <= set(out.status.tolist())


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["pam", "impedance"])
def test_the_landing_figure_is_the_landing_studys(controller):
    """The spec's ``[landing] controller`` is the one that lands (the bi-articular base
    leg cannot push off with ``feedback``: its three PAMs cannot make the torque)."""
    from pamleg.studies.landing_study import LandingGrid, landing_study

    spec = _spec(objectives={"landing_stable_fraction": "max"},
                 landing={"theta_e_deg": [90.0], "ratios": [1.0, 4.0], "controller": controller})
    out = evaluate_batch(spec, np.array([[0.0905]]), 0)
    leg = shipped_leg("biarticular")
    study = landing_study(leg, LandingGrid(theta_e=(math.pi / 2,), ratios=(1.0, 4.0),
                                           scale_factors=(1.0,), paper_scale=False,
                                           controllers=(controller,)), workers=1)
    stable = np.mean([t["landing"]["stable"] for t in study.trials])
    assert out.metrics[0, METRICS.index("landing_stable_fraction")] == stable


@pytest.mark.parametrize("extra, where", [
    ({"plan": {"a": 0.1, "b": 0.1}}, "[plan] theta_e_deg"),
    ({"plan": {"a": -0.1, "b": 0.1, "theta_e_deg": 0.0}}, "[plan] a"),
    ({"plan": {"loaded": 1}}, "[plan] loaded"),
    ({"plan": {"speed": 1}}, "[plan] speed"),
    ({"landing": {"ratios": [2.0, 2.0]}}, "[landing] ratios"),
    ({"landing": {"theta_e_deg": list(range(0, 180, 2))}}, "[landing] theta_e_deg"),
    ({"landing": {"theta_e_deg": [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0],
                  "ratios": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]}}, "[landing]: the"),
    ({"constraints": {"min_realised_fraction": 1.5}}, "[constraints] min_realised_fraction"),
    ({"constraints": {"max_peak_pressure": -1.0}}, "[constraints] max_peak_pressure"),
    ({"constraints": {"hip_stiffness": [1.0]}}, "[constraints] hip_stiffness"),
    ({"constraints": {"muscles_ok": "yes"}}, "[constraints] muscles_ok"),
])
def test_bad_plan_landing_and_constraints(extra, where):
    with pytest.raises(SpecError) as e:
        _spec(**extra)
    assert str(e.value).startswith(f"spec.toml: {where}"), str(e.value)


def test_every_constraint_kind_is_read():
    spec = _spec(constraints={"muscles_ok": False, "knee_stiffness": [1, 2],
                              "min_torque_fraction": 0.0, "max_error_mean": 1,
                              "min_landing_stable_fraction": 0.5})
    assert spec.constraints["knee_stiffness"] == (1.0, 2.0)
    assert "landing_stable_fraction" in needs(spec)
    assert list(itertools.islice(spec.objectives, 1)) == ["realised_fraction"]


_TWIN_SPECS = {
    "smallest": {"base": "biarticular",
                 "vary": {"segments.l1": [0.22, 0.28], "muscle.bi.l0": [0.30, 0.45],
                          "muscle.bi.insertion.at": [[0.02, 0.02], [0.06, 0.06]]},
                 "constraints": {"muscles_ok": True}},
    "near the calibrated leg": {
        "base": "biarticular",
        "vary": {"segments.l1": [0.245, 0.255], "muscle.bi.insertion.at": [[0.035, 0.012],
                                                                            [0.040, 0.016]],
                 "spring.knee.k": [0.0, 1.0], "muscle.knee.l0": [0.2433, 0.25]},
        "constraints": {"knee_stiffness": [4.0, 6.0], "hip_stiffness": [10.0, 20.0]}},
    "antagonistic": {"base": "antagonistic",
                     "vary": {"segments.l1": [0.24, 0.26],
                              "muscle.bi.insertion.at": [[0.03, 0.0], [0.05, 0.02]],
                              "spring.knee.k": [0.0, 1.0]}},
    # no segment and no attachment varied: one take-off, one torque, one set of paths
    "the base leg's take-off": {"base": "biarticular",
                                "vary": {"muscle.bi.l0": [0.30, 0.45],
                                         "spring.hip.k": [0.0, 1.0]},
                                "constraints": {"muscles_ok": True}},
    # [pam]'s p_max: every muscle's, per candidate; below 1 kPa the reader refuses it
    "the muscles' p_max": {"base": "biarticular",
                           "vary": {"pam.p_max": [-1e5, 9e5], "segments.l1": [0.24, 0.26]},
                           "constraints": {"muscles_ok": True}},
    "the muscles' p_max, 5 muscles": {"base": "antagonistic",
                                      "vary": {"pam.p_max": [3e5, 9e5],
                                               "muscle.bi.l0": [0.33, 0.42]}},
    # Chou's law keys of [pam], per candidate: the braid angle and the usable contraction
    "Chou's law keys": {"base": "biarticular",
                        "vary": {"pam.alpha0_deg": [20.0, 56.0],
                                 "pam.max_contraction": [0.1, 0.3],
                                 "segments.l1": [0.24, 0.26]}},
    "Chou's law keys, 5 muscles": {"base": "antagonistic",
                                   "vary": {"pam.alpha0_deg": [24.0, 36.0],
                                            "pam.max_contraction": [0.15, 0.3]}},
    # [takeoff] keys: each candidate its own Eq. (1), ground reaction and torque
    "the take-off's keys": {"base": "biarticular",
                            "vary": {"takeoff.duration": [0.3, 0.5],
                                     "takeoff.liftoff": [[0.01, 0.50], [0.03, 0.52]],
                                     "takeoff.jump_height": [0.02, 0.1]}},
    "the base leg's take-off, 5 muscles": {"base": "antagonistic",
                                           "vary": {"muscle.bi.l0": [0.33, 0.42],
                                                    "muscle.knee_flex.d0": [0.012, 0.025]}},
}


@pytest.mark.parametrize("name", list(_TWIN_SPECS))
def test_the_batched_path_gives_the_one_by_one_figures_and_reasons(name):
    doc = {**_TWIN_SPECS[name], "objectives": ALL}
    spec = spec_from_dict(doc, "spec.toml")
    X = sample_parameters(spec, 48, 11)
    fast = evaluate_batch(spec, X, 1000, fast=True)
    slow = evaluate_batch(spec, X, 1000, fast=False)
    assert_same_figures(fast, slow)
    # a candidate's figures do not depend on its batch: alone it scores the same
    i = int(np.flatnonzero(fast.status == CandidateStatus.EVALUATED)[0])
    alone = evaluate_batch(spec, X[i:i + 1], 1000 + i, fast=True)
    np.testing.assert_array_equal(alone.metrics[0], fast.metrics[i])
