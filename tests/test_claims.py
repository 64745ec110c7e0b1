"""The claims table's verdicts (issue 10, item 5): honest about what the leg was made to do.

A row the reference leg was calibrated to, or that compares an input with the
paper's own number, is "consistent by construction" and not counted as
agreement; Conclusion 2's stable jump waits for the dynamics; numbers are
never rounded up to a bound they do not reach.
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

import pamleg
from pamleg.artifacts import CLAIM_VERDICTS, Claim
from pamleg.report import claims as claims_mod
from pamleg.report import compute as compute_mod
from pamleg.studies import Trend

LOW = {"n_values": 31, "n_grid": 301}

#: The rows the reference leg was made to agree with: calibrated to (README, "The
#: reference leg and its calibration"; examples/calibrate_reference_leg.py --check) ...
CALIBRATED = {
    ("Section 4, Conclusion 1", "knee stiffness over the take-off from 3.45 to 9.24 N·m/rad"),
    ("Section 4, Conclusion 1", "hip stiffness over the take-off from 14.64 to 39.01 N·m/rad"),
    *{(f"Section 5.2.{1 if j == 'knee' else 2}",
       f"{j} stiffness {'increases' if (j, p) == ('hip', 'θe') else 'decreases'} as {p} "
       "increases (the other two held)") for j in ("knee", "hip") for p in ("a", "b", "θe")},
    ("Section 5.2 (both joints)",
     "every value of a from 0.13 to 0.16 (printed as N/m) keeps both joints in range"),
}
#: ... and the rows that compare an input of the leg file with the paper's number.
INPUTS = {
    ("Section 2", "knee rotating range 85°, hip 55°"),
    ("Section 2", "take-off phase 0.4 s"),
    ("Section 3", "FESTO PAM: α0 = 30°, d0 = 10 mm, β1 = 3/tan²α0, β2 = 1/sin²α0"),
    ("Section 6, Fig. 11", "five landing states, knee angle increasing and hip decreasing, "
     "the centroid-foot line perpendicular to the ground"),
}


@pytest.fixture(scope="module")
def computation():
    return compute_mod.compute(pamleg.reference_leg(), **LOW)


@pytest.fixture(scope="module")
def rows(computation):
    return claims_mod.claims(computation)


def _row(rows, topic, start):
    (cl,) = [c for c in rows if c.topic == topic and c.paper.startswith(start)]
    return cl


# ------------------------------------------------------------ consistent by construction


def test_by_construction_rows_are_exactly_the_calibrated_ones(rows):
    built = {(c.topic, c.paper) for c in rows if c.verdict == "by_construction"}
    assert len(CALIBRATED) == 9
    assert built == CALIBRATED | INPUTS
    for c in rows:
        if (c.topic, c.paper) in built:
            assert c.agrees is True and c.by_construction
            assert "Consistent by construction" in c.note


def test_by_construction_is_not_counted_as_agreement(rows):
    counts = claims_mod.verdict_counts(rows)
    assert list(counts) == list(CLAIM_VERDICTS) == [
        "agree", "disagree", "cannot_check", "by_construction"]
    assert sum(counts.values()) == len(rows)
    assert counts["by_construction"] == len(CALIBRATED | INPUTS)
    assert counts["agree"] == sum(c.agrees is True for c in rows) - counts["by_construction"]
    assert counts["cannot_check"] == sum(c.agrees is None for c in rows)
    assert counts["disagree"] == sum(c.agrees is False for c in rows)
    text = claims_mod.summary(counts)
    assert re.fullmatch(r"\d+ agree, \d+ disagree, \d+ cannot be checked, "
                        r"\d+ consistent by construction", text)


def test_a_failed_construction_is_a_disagreement():
    cl = Claim("t", "p", "c", False, "n", by_construction=True)
    assert cl.verdict == "disagree"
    assert Claim("t", "p", "c", None, "n", by_construction=True).verdict == "cannot_check"
    assert claims_mod.verdict_words(Claim("t", "p", "c", True, "n", True)) == \
        "consistent by construction"


def test_calibration_is_the_reference_legs(reference_leg_dict):
    ref = pamleg.reference_leg()
    assert claims_mod.calibrated_to_paper(ref)
    # [landing], [plan] and the sweep ranges do not enter the calibrated rows...
    reference_leg_dict["landing"]["p_knee"] = [200000.0]
    reference_leg_dict["study"]["ratios"] = [2.0, 4.0]
    assert claims_mod.calibrated_to_paper(pamleg.leg_from_dict(reference_leg_dict, "<e>"))
    # ...the geometry, the springs and the held ellipse do.
    for table, key in (("knee", "k"), ("segments", "l1"), ("study", "a"), ("takeoff", "u1")):
        edited = dict(reference_leg_dict, **{table: dict(reference_leg_dict[table])})
        edited[table][key] *= 1.01
        assert not claims_mod.calibrated_to_paper(pamleg.leg_from_dict(edited, "<e>")), key
    assert not claims_mod.calibrated_to_paper(replace(ref, study=None))


def test_an_edited_leg_gets_real_verdicts(reference_leg_dict):
    """A leg not calibrated to the paper: its range rows are evidence, its inputs still not."""
    reference_leg_dict["knee"]["k"] *= 1.01  # still within 5 % of the paper's 3.45
    leg = pamleg.leg_from_dict(reference_leg_dict, "<edited>")
    rows = claims_mod.claims(compute_mod.compute(leg, **LOW))
    knee = _row(rows, "Section 4, Conclusion 1", "knee")
    assert knee.verdict == "agree" and "by construction" not in knee.note
    built = {(c.topic, c.paper) for c in rows if c.verdict == "by_construction"}
    assert built == INPUTS


# ------------------------------------------------------------ Conclusion 2: the dynamics


def test_stable_jump_cannot_be_checked_without_the_simulation(rows):
    cl = _row(rows, "Conclusion 2", "with a/b = 4 and θe = 90°")
    assert cl.verdict == "cannot_check"
    assert "pamleg simulate" in cl.note and "landing-study" in cl.note
    assert "dynamics" in cl.note
    # the static interval is context, not the verdict
    assert cl.computed.startswith("not simulated")


@pytest.mark.parametrize("stable,verdict", [(True, "agree"), (False, "disagree")])
def test_stable_jump_rests_on_the_simulation_evidence(computation, stable, verdict):
    ev = claims_mod.JumpEvidence(stable, "landing study: stable at 3 of 5 scales",
                                 "pam controller; stable as defined in [sim]")
    rows = claims_mod.claims(computation, stable_jump=ev)
    cl = _row(rows, "Conclusion 2", "with a/b = 4 and θe = 90°")
    assert cl.verdict == verdict
    assert cl.computed == ev.computed and cl.note == ev.how
    assert [c.paper for c in rows] == [c.paper for c in claims_mod.claims(computation)]
    assert claims_mod.stable_jump_claim(computation, ev) == cl


def test_jump_evidence_needs_a_verdict_and_its_basis():
    with pytest.raises(ValueError):
        claims_mod.JumpEvidence(True, "", "how")
    with pytest.raises(ValueError):
        claims_mod.JumpEvidence(True, "what", " ")
    with pytest.raises(ValueError):
        claims_mod.JumpEvidence(None, "what", "how")  # type: ignore[arg-type]


# ------------------------------------------------------------ wording and digits


def test_coupling_up_to_0997_is_not_printed_as_full(rows):
    cl = _row(rows, "Section 5.1, Eq. (21)", "K_q = Jᵀ K_F J is diagonal")
    assert "up to 0.997 along the sweeps" in cl.computed
    assert "1.00" not in cl.computed


@pytest.mark.parametrize("x,text", [(0.99739, "0.997"), (0.9769, "0.98"), (0.5, "0.50"),
                                    (0.99999, "0.99999"), (1.0, "1.00")])
def test_fractions_below_one_stay_below_one(x, text):
    assert claims_mod._fraction(x) == text


def test_trend_notes_say_what_the_direction_needs(rows):
    hip = _row(rows, "Section 5.2.2", "hip stiffness increases as θe")
    assert ("'increases' needs at least one sample where the stiffness rises and none where "
            "it falls") in hip.note
    assert "'decreases'" not in hip.note
    knee = _row(rows, "Section 5.2.1", "knee stiffness decreases as θe")
    assert ("'decreases' needs at least one sample where the stiffness falls and none where "
            "it rises") in knee.note


def test_trend_note_matches_the_code():
    """'rises at one sample, none falls, within rounding is flat' is what Trend.direction does."""
    t = Trend(None, "hip", np.array([1.0, 1e-20, 0.5]), np.zeros(3), np.full(3, 1e-12))
    assert t.direction == "increases"
    assert replace(t, derivative=np.array([1.0, -1.0, 0.0])).direction == "mixed"
    assert replace(t, derivative=np.zeros(3)).direction == "flat"


def test_interval_rows_say_the_range_is_the_legs(rows):
    for c in rows:
        if "keeps" in c.paper or "whole feasible range" in c.paper:
            assert "this leg's computed stiffness range" in c.computed
            assert "paper-form ranges:" not in c.computed
