"""The batched take-off stage (pamleg.design.fast_takeoff) against each candidate read and planned.

A spec that varies ``[takeoff]`` keys is evaluated on the batched path: every
candidate's verdict and reason equal what :func:`pamleg.design.candidate_leg`
+ :func:`pamleg.motion.takeoff.plan_takeoff` give (the reader's line for a
refused table, the take-off's for a point out of reach or a limit broken), its
batch row equals :func:`pamleg.design.batch.leg_batch_from_legs` of its leg
(1e-12), and its figures equal the one-by-one path's (1e-9), for every key
family: duration, start and lift-off points, the jump (height, distance, or the
lift-off velocity), the end accelerations, and the shaping terms.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from twins import assert_same_figures, assert_same_leg_batch, one_by_one

from pamleg.design import sample_parameters
from pamleg.design.batch import leg_batch_from_legs
from pamleg.design.evaluate import evaluate_batch
from pamleg.design.fastlegs import candidate_batch, fast_eligibility
from pamleg.io.designspec import spec_from_dict
from pamleg.io.legfile import shipped_leg_text

ALL = {"realised_fraction": "max", "torque_fraction": "max", "error_mean": "min",
       "peak_pressure": "min"}

#: Each key family, with ranges that accept most candidates and refuse some.
FAMILIES = {
    "duration and points": ("biarticular", {
        "takeoff.duration": [0.2, 0.6], "takeoff.start": [[-0.01, 0.36], [0.01, 0.40]],
        "takeoff.liftoff": [[0.0, 0.49], [0.04, 0.53]]}),
    "the jump": ("biarticular", {
        "takeoff.jump_height": [-0.01, 0.3], "takeoff.jump_distance": [-0.2, 0.3]}),
    "accelerations, 5 muscles": ("antagonistic", {
        "takeoff.start_acceleration": [[-2.0, -1.0], [2.0, 1.0]],
        "takeoff.duration": [0.3, 0.5]}),
    "shaping": ("biarticular", {
        "takeoff.u1": [-1500.0, 300.0], "takeoff.u2": [-1500.0, 0.0]}),
    "lift-off velocity": ("velocity.toml", {
        "takeoff.liftoff_velocity": [[0.2, 0.7], [0.6, 1.4]],
        "takeoff.liftoff_acceleration": [[-1.0, -12.0], [1.0, -6.0]]}),
}


def _leg_files(folder):
    text = shipped_leg_text("biarticular")
    velocity = re.sub(r"\njump_(height|distance) = [^\n]*", "", text)
    velocity = velocity.replace("[takeoff]\n", "[takeoff]\nliftoff_velocity = [0.5, 1.0]\n"
                                "liftoff_acceleration = [0.0, -9.81]\n", 1)
    (folder / "velocity.toml").write_text(velocity)


@pytest.fixture(scope="module", params=list(FAMILIES))
def family(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("legs")
    _leg_files(folder)
    base, vary = FAMILIES[request.param]
    doc = {"base": base, "vary": vary, "constraints": {"muscles_ok": True}, "objectives": ALL}
    spec = spec_from_dict(doc, str(folder / "spec.toml"), folder)
    X = sample_parameters(spec, 64, 5)
    return request.param, spec, X


def test_every_take_off_key_family_is_batched(family):
    assert fast_eligibility(family[1]) is None


def test_verdicts_reasons_and_batch_equal_the_reader_and_takeoff(family):
    name, spec, X = family
    index = np.arange(64) + 500
    legs, takeoffs, ok, reasons = one_by_one(spec, X, index)
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, index)
    assert np.array_equal(fast_ok, ok)
    assert fast_reasons == reasons
    assert ok.sum() >= 8, name
    ref = leg_batch_from_legs(legs, takeoffs)
    assert_same_leg_batch(batch, ref)


def test_figures_equal_the_one_by_one_path(family):
    _, spec, X = family
    fast = evaluate_batch(spec, X, 0, fast=True)
    slow = evaluate_batch(spec, X, 0, fast=False)
    assert_same_figures(fast, slow)


def test_the_refusals_are_of_several_kinds():
    """The reader's range and whole-number lines and the take-off's reach and limit lines."""
    kinds = set()
    whole = {"takeoff.lambda1": [2.5, 5.5], "takeoff.u1": [-900.0, -300.0]}
    for base, vary in (FAMILIES["duration and points"], FAMILIES["the jump"],
                       ("biarticular", whole)):
        spec = spec_from_dict({"base": base, "vary": vary, "objectives": ALL}, "<spec>")
        X = sample_parameters(spec, 64, 5)
        _, _, reasons = candidate_batch(spec, X, np.arange(64))
        kinds |= {r.split(":")[1].strip() for r in reasons if r}
    assert {"[takeoff] jump_height", "[takeoff] lambda1", "[takeoff]"} <= kinds
    assert len(kinds) >= 4


def test_a_duration_with_the_base_legs_schedule_is_not_batched(tmp_path):
    text = shipped_leg_text("biarticular") + (
        '\n[plan]\nt = [0.0, 0.4]\na = [0.15, 0.15]\nb = [0.09, 0.09]\n'
        'theta_e_deg = [90.0, 90.0]\n')
    (tmp_path / "leg.toml").write_text(text)
    doc = {"base": "leg.toml", "vary": {"takeoff.duration": [0.3, 0.5]},
           "objectives": {"realised_fraction": "max"}}
    spec = spec_from_dict(doc, str(tmp_path / "spec.toml"), tmp_path)
    assert "schedule" in fast_eligibility(spec)
    with_plan = spec_from_dict({**doc, "plan": {"a": 0.15, "b": 0.09, "theta_e_deg": 90.0}},
                               str(tmp_path / "spec.toml"), tmp_path)
    assert fast_eligibility(with_plan) is None
