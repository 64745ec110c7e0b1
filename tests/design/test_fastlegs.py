"""The fast candidate batch (pamleg.design.fastlegs) against the leg reader and plan_takeoff.

For 256 scrambled Sobol samples (fixed seed) of the contract spec
(docs/design.md, on ``biarticular``) and of a spec varying the
``antagonistic`` leg's segments, attachments, rest lengths, a diameter and a
spring: every candidate's verdict and reason equal what
:func:`pamleg.design.candidate_leg` + :func:`pamleg.motion.takeoff.plan_takeoff`
give, and the batch of the accepted ones equals
:func:`pamleg.design.batch.leg_batch_from_legs` of their legs (1e-12).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from twins import assert_same_leg_batch, one_by_one

from pamleg.design import sample_parameters
from pamleg.design.batch import leg_batch_from_legs
from pamleg.design.fastlegs import candidate_batch, fast_eligibility
from pamleg.io.designspec import spec_from_dict

N = 256
SEED = 12

CONTRACT = {
    "base": "biarticular",
    "vary": {"segments.l1": [0.22, 0.28], "muscle.bi.l0": [0.30, 0.45],
             "muscle.bi.insertion.at": [[0.02, 0.02], [0.06, 0.06]]},
    "constraints": {"muscles_ok": True},
    "objectives": {"realised_fraction": "max", "peak_pressure": "min"},
}

ANTAGONISTIC = {
    "base": "antagonistic",
    "vary": {
        "segments.l1": [0.23, 0.27], "segments.l2": [0.26, 0.30], "segments.l3": [0.04, 0.06],
        "muscle.knee_ext.origin.at": [[-0.07, 0.01], [-0.04, 0.04]],
        "muscle.knee_flex.insertion.at": [[0.22, 0.02], [0.25, 0.05]],
        "muscle.hip_ext.l0": [0.20, 0.26],
        "muscle.hip_flex.l0": [0.20, 0.26],
        "muscle.bi.origin.at": [[-0.07, -0.06], [-0.03, -0.03]],
        "muscle.bi.l0": [0.33, 0.42], "muscle.bi.d0": [0.012, 0.025],
        "spring.knee.k": [0.0, 3.0],
    },
    "objectives": {"realised_fraction": "max"},
}


@pytest.fixture(scope="module", params=["contract", "antagonistic"])
def case(request):
    doc = CONTRACT if request.param == "contract" else ANTAGONISTIC
    spec = spec_from_dict(doc, f"<{request.param}>")
    X = sample_parameters(spec, N, SEED)
    index = np.arange(N) + 3 * N          # labels need not start at 0
    return spec, X, index, one_by_one(spec, X, index)


def test_both_specs_are_eligible(case):
    assert fast_eligibility(case[0]) is None


def test_verdicts_and_reasons_equal_the_reader_and_takeoff(case):
    spec, X, index, (_, _, ok, reasons) = case
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, index)
    assert np.array_equal(fast_ok, ok)
    assert fast_reasons == reasons
    # the samples exercise both outcomes and more than one kind of refusal
    assert 0 < ok.sum() < N
    assert len({r.split(":")[1] for r in reasons if r}) >= 2


def test_batch_equals_leg_batch_from_legs(case):
    spec, X, index, (legs, takeoffs, ok, _) = case
    batch, _, _ = candidate_batch(spec, X, index)
    ref = leg_batch_from_legs(legs, takeoffs)
    assert batch.size == ok.sum()
    assert_same_leg_batch(batch, ref)


def test_postures_equal_plan_takeoff(case):
    spec, X, index, (legs, takeoffs, ok, _) = case
    batch, _, _ = candidate_batch(spec, X, index)
    for c, tk in enumerate(takeoffs):
        np.testing.assert_allclose(batch.knee[c], tk.knee, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.hip[c], tk.hip, rtol=0, atol=1e-12)


SHARED = {
    "base": "biarticular",
    "vary": {"muscle.bi.l0": [0.30, 0.45], "muscle.bi.d0": [0.012, 0.025],
             "spring.knee.k": [0.0, 3.0]},
    "objectives": {"realised_fraction": "max"},
}


def test_a_shared_takeoff_and_paths_equal_each_candidates_own():
    """No segment or attachment varied: the take-off, its torque and the paths are found
    once, and every candidate's batch row is still what its own leg gives."""
    spec = spec_from_dict(SHARED, "<shared>")
    X = sample_parameters(spec, 64, SEED)
    legs, takeoffs, ok, reasons = one_by_one(spec, X, np.arange(64))
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, np.arange(64))
    assert np.array_equal(fast_ok, ok) and fast_reasons == reasons
    assert 0 < ok.sum() < 64
    ref = leg_batch_from_legs(legs, takeoffs)
    for f in dataclasses.fields(ref):
        a, b = getattr(batch, f.name), getattr(ref, f.name)
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape, f.name
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=f.name)


@pytest.mark.parametrize("doc", [CONTRACT, SHARED], ids=["contract", "shared"])
def test_without_torque_the_batch_is_the_same_but_its_torque(doc):
    spec = spec_from_dict(doc, "<spec>")
    X = sample_parameters(spec, 32, SEED)
    full, ok, _ = candidate_batch(spec, X, np.arange(32))
    bare, bare_ok, _ = candidate_batch(spec, X, np.arange(32), torque=False)
    assert full.torque_needed is not None and bare.torque_needed is None
    assert np.array_equal(ok, bare_ok)
    for f in dataclasses.fields(full):
        if f.name != "torque_needed" and isinstance(getattr(full, f.name), np.ndarray):
            np.testing.assert_array_equal(getattr(bare, f.name), getattr(full, f.name))


def test_a_range_refusal_is_the_readers_line():
    doc = {**CONTRACT, "vary": {"segments.l1": [-0.1, 0.25], "muscle.bi.l0": [0.30, 0.45]}}
    spec = spec_from_dict(doc, "<spec>")
    X = sample_parameters(spec, 32, 1)
    _, ok, reasons = candidate_batch(spec, X, np.arange(32))
    _, _, slow_ok, slow_reasons = one_by_one(spec, X, np.arange(32))
    assert np.array_equal(ok, slow_ok) and reasons == slow_reasons
    assert any("[segments] l1: must be positive" in r for r in reasons)


def test_pam_p_max_is_every_muscles_and_its_range_the_readers():
    doc = {**CONTRACT, "vary": {"pam.p_max": [-2e5, 9e5], "muscle.bi.l0": [0.30, 0.45]}}
    spec = spec_from_dict(doc, "<spec>")
    assert fast_eligibility(spec) is None
    X = sample_parameters(spec, 64, 3)
    legs, takeoffs, ok, reasons = one_by_one(spec, X, np.arange(64))
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, np.arange(64))
    assert np.array_equal(fast_ok, ok) and fast_reasons == reasons
    assert any("[pam] p_max:" in r for r in reasons) and ok.sum() >= 8
    ref = leg_batch_from_legs(legs, takeoffs)
    np.testing.assert_array_equal(batch.p_max, ref.p_max)
    np.testing.assert_array_equal(batch.p_max[:, 0], X[ok, 0])


def test_a_muscles_own_p_max_is_its_alone(tmp_path):
    from pamleg.io.legfile import shipped_leg_text

    text = shipped_leg_text("biarticular").replace('name = "bi"\n',
                                                   'name = "bi"\np_max = 500000.0\n', 1)
    (tmp_path / "leg.toml").write_text(text)
    doc = {**CONTRACT, "base": "leg.toml",
           "vary": {"muscle.bi.p_max": [-1e5, 6e5], "pam.p_max": [4e5, 6e5]}}
    spec = spec_from_dict(doc, str(tmp_path / "spec.toml"), tmp_path)
    assert fast_eligibility(spec) is None
    X = sample_parameters(spec, 32, 4)
    legs, takeoffs, ok, reasons = one_by_one(spec, X, np.arange(32))
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, np.arange(32))
    assert np.array_equal(fast_ok, ok) and fast_reasons == reasons
    assert any("bi] p_max:" in r for r in reasons) and ok.sum() >= 8
    np.testing.assert_array_equal(batch.p_max, leg_batch_from_legs(legs, takeoffs).p_max)
    np.testing.assert_array_equal(batch.p_max[:, 2], X[ok, 0])   # bi keeps its own
    np.testing.assert_array_equal(batch.p_max[:, 0], X[ok, 1])   # the others take [pam]'s


@pytest.mark.parametrize("vary, why", [
    ({"takeoff.samples": [150.0, 250.0]}, '[vary] "takeoff.samples"'),
    ({"pam.d0": [0.008, 0.012]}, '[vary] "pam.d0"'),
])
def test_other_keys_are_not_eligible(vary, why):
    spec = spec_from_dict({**CONTRACT, "vary": vary}, "<spec>")
    reason = fast_eligibility(spec)
    assert reason is not None and why in reason
    with pytest.raises(ValueError, match="does not apply"):
        candidate_batch(spec, sample_parameters(spec, 2, 0), [0, 1])


def test_the_paper_layout_is_not_eligible():
    spec = spec_from_dict({**CONTRACT, "base": "reference",
                           "vary": {"segments.l1": [0.22, 0.28]}}, "<spec>")
    assert "[[muscle]]" in fast_eligibility(spec)


def test_shapes_are_checked():
    spec = spec_from_dict(CONTRACT, "<spec>")
    with pytest.raises(ValueError, match="index"):
        candidate_batch(spec, np.zeros((3, 4)), [0, 1])


def _own_law_keys(folder):
    from pamleg.io.legfile import shipped_leg_text

    text = shipped_leg_text("biarticular").replace(
        'name = "bi"\n', 'name = "bi"\nalpha0_deg = 28.0\nmax_contraction = 0.25\n', 1)
    (folder / "leg.toml").write_text(text)


@pytest.mark.parametrize("base, vary", [
    ("biarticular", {"pam.alpha0_deg": [0.5, 60.0], "pam.max_contraction": [0.05, 0.3]}),
    ("leg.toml", {"muscle.bi.alpha0_deg": [15.0, 56.0], "muscle.bi.max_contraction": [-0.1, 1.1],
                  "pam.alpha0_deg": [25.0, 35.0]}),
], ids=["[pam]'s", "a muscle's own"])
def test_chous_law_keys_are_batched_with_the_readers_lines(tmp_path, base, vary):
    """alpha0_deg and max_contraction of [pam] (every muscle that gives none of its own) and
    of one muscle: the reader's verdicts and lines, and the batch of the accepted legs."""
    _own_law_keys(tmp_path)
    spec = spec_from_dict({**CONTRACT, "base": base, "vary": vary},
                          str(tmp_path / "spec.toml"), tmp_path)
    assert fast_eligibility(spec) is None
    X = sample_parameters(spec, 64, 7)
    legs, takeoffs, ok, reasons = one_by_one(spec, X, np.arange(64))
    batch, fast_ok, fast_reasons = candidate_batch(spec, X, np.arange(64))
    assert np.array_equal(fast_ok, ok) and fast_reasons == reasons
    assert ok.sum() >= 8 and any("alpha0_deg" in r for r in reasons)
    ref = leg_batch_from_legs(legs, takeoffs)
    for f in dataclasses.fields(ref):
        a, b = getattr(batch, f.name), getattr(ref, f.name)
        if isinstance(b, np.ndarray):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=f.name)
    if base == "leg.toml":  # bi keeps its own braid angle; the others take [pam]'s
        np.testing.assert_allclose(batch.beta1[:, 2], 3 / np.tan(np.radians(X[ok, 0])) ** 2)
        np.testing.assert_allclose(batch.beta1[:, 0], 3 / np.tan(np.radians(X[ok, 2])) ** 2)
        np.testing.assert_array_equal(batch.max_contraction[:, 2], X[ok, 1])
