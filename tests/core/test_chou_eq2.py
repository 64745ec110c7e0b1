"""Chou's PAM law, Eq. (2), its length derivative and the muscle states (ERRATA 4)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pamleg.core import chou_eq2 as muscle
from pamleg.core.chou_eq2 import (
    MAGIC_ANGLE_DEG,
    STRETCH_TOLERANCE,
    MuscleState,
    beta_coefficients,
    chou_force,
    chou_force_slope,
    free_contraction,
    muscle_state,
    state_names,
)
from pamleg.model.legacy import PAM, JointGeometry
from pamleg.stiffness.paper_joint import evaluate_joint

D0, ALPHA0, L0 = 0.01, math.radians(30.0), 0.2
AREA = math.pi * D0**2 / 4.0


# ------------------------------------------------------------------ constants


@pytest.mark.parametrize(("alpha0_deg", "beta1", "beta2", "eps_free"), [
    # tan 30 = 1/sqrt 3, sin 30 = 1/2 (ERRATA 8: beta1 = 9, beta2 = 4)
    (30.0, 9.0, 4.0, 1.0 / 3.0),
    # tan 45 = 1, sin^2 45 = 1/2
    (45.0, 3.0, 2.0, 1.0 - math.sqrt(2.0 / 3.0)),
    # tan 60 = sqrt 3, sin^2 60 = 3/4: past the magic angle the muscle is slack at rest
    (60.0, 1.0, 4.0 / 3.0, 1.0 - math.sqrt(4.0 / 3.0)),
])
def test_beta_coefficients_and_free_contraction(alpha0_deg, beta1, beta2, eps_free):
    # Closed forms from exact trigonometric values; only rounding separates them (1e-14).
    b1, b2 = beta_coefficients(math.radians(alpha0_deg))
    assert b1 == pytest.approx(beta1, rel=1e-14)
    assert b2 == pytest.approx(beta2, rel=1e-14)
    assert free_contraction(math.radians(alpha0_deg)) == pytest.approx(eps_free, rel=1e-13)


def test_magic_angle_is_where_beta1_equals_beta2():
    assert MAGIC_ANGLE_DEG == pytest.approx(54.7356103172, abs=1e-9)
    b1, b2 = beta_coefficients(math.radians(MAGIC_ANGLE_DEG))
    assert b1 == pytest.approx(b2, rel=1e-13)
    assert abs(free_contraction(math.radians(MAGIC_ANGLE_DEG))) < 1e-13


# ------------------------------------------------------------------ Eq. (2)


@pytest.mark.parametrize(("eps", "pressure", "force"), [
    # Hand-computed from Eq. (2) with beta1 = 9, beta2 = 4, A = pi 1e-4 / 4 m^2;
    # tolerance 1e-12: the same arithmetic, different order.
    (0.0, 3e5, 3e5 * AREA * 5.0),            # 117.8097 N at rest length
    (0.2, 3e5, 3e5 * AREA * (9 * 0.64 - 4)),  # 41.4690 N
    (0.1, 6e5, 6e5 * AREA * (9 * 0.81 - 4)),  # 155.0861 N
    (0.0, 0.0, 0.0),
    (0.4, 3e5, 0.0),                           # past 1/3: slack, no push (ERRATA 4)
    (-0.02, 1e5, 1e5 * AREA * (9 * 1.02**2 - 4)),
])
def test_chou_force_table(eps, pressure, force):
    length = L0 * (1.0 - eps)
    assert chou_force(length, pressure, L0, D0, ALPHA0) == pytest.approx(force, rel=1e-12,
                                                                          abs=1e-12)


@settings(deadline=None, max_examples=80)
@given(eps=st.floats(-0.03, 0.9), p=st.floats(1.0, 1e6),
       alpha0_deg=st.floats(15.0, 54.0))
def test_chou_force_is_eq2_floored_at_zero(eps, p, alpha0_deg):
    alpha0 = math.radians(alpha0_deg)
    beta1 = 3.0 / math.tan(alpha0) ** 2
    beta2 = 1.0 / math.sin(alpha0) ** 2
    expected = p * AREA * (beta1 * (1.0 - eps) ** 2 - beta2)  # Eq. (2) in eps
    got = float(chou_force(L0 * (1.0 - eps), p, L0, D0, alpha0))
    assert got >= 0.0
    scale = p * AREA * beta1  # size of the terms that cancel near the free contraction
    assert got == pytest.approx(max(expected, 0.0), rel=1e-12, abs=1e-12 * scale)


@settings(deadline=None, max_examples=60)
@given(eps=st.floats(-0.03, 0.3), p=st.floats(1e3, 1e6))
def test_chou_force_slope_matches_central_difference(eps, p):
    # F is quadratic in l, so the central difference is exact but for rounding.
    length, h = L0 * (1.0 - eps), 1e-6
    fd = (chou_force(length + h, p, L0, D0, ALPHA0)
          - chou_force(length - h, p, L0, D0, ALPHA0)) / (2 * h)
    slope = chou_force_slope(length, p, L0, D0, ALPHA0)
    assert slope > 0.0
    assert slope == pytest.approx(fd, rel=1e-7)


def test_chou_force_slope_is_zero_where_slack():
    length = L0 * (1.0 - np.array([0.34, 0.5, 0.9]))
    assert np.all(chou_force_slope(length, 3e5, L0, D0, ALPHA0) == 0.0)
    assert np.all(chou_force(length, 3e5, L0, D0, ALPHA0) == 0.0)


def test_chou_force_broadcasts_lengths_by_pressures():
    lengths = np.linspace(0.15, 0.2, 4)[:, None]
    pressures = np.array([0.0, 1e5, 3e5])
    F = chou_force(lengths, pressures, L0, D0, ALPHA0)
    S = chou_force_slope(lengths, pressures, L0, D0, ALPHA0)
    assert F.shape == S.shape == (4, 3)
    for i in range(4):
        for j in range(3):
            assert F[i, j] == chou_force(lengths[i, 0], pressures[j], L0, D0, ALPHA0)
            assert S[i, j] == chou_force_slope(lengths[i, 0], pressures[j], L0, D0, ALPHA0)
    # Linear in pressure (Eq. 2): F(3e5) = 3 F(1e5).
    np.testing.assert_allclose(F[:, 2], 3.0 * F[:, 1], rtol=1e-14)


# ------------------------------------------------------------------ states

P_MAX = 6e5


def test_state_labels():
    assert [s.label for s in MuscleState] == [
        "ok", "slack", "over-contracted", "over-stretched", "over-pressure", "negative-pressure"]
    codes = np.array([[0, 1], [2, 3]], dtype=np.int8)
    assert state_names(codes).tolist() == [["ok", "slack"], ["over-contracted",
                                                                "over-stretched"]]


def _docstring_precedence() -> list[MuscleState]:
    """The precedence order as MuscleState's docstring states it."""
    doc = " ".join(MuscleState.__doc__.split())
    m = re.search(r"first in this order is reported:\s*(.*?)\.", doc)
    assert m, "MuscleState's docstring must state the precedence order"
    labels = re.findall(r"``([a-z-]+)``", m.group(1))
    by_label = {s.label: s for s in MuscleState}
    return [by_label[label] for label in labels]


def test_docstring_lists_every_non_ok_state_once():
    order = _docstring_precedence()
    assert sorted(order) == sorted(s for s in MuscleState if s is not MuscleState.OK)


def _active(eps: float, p: float, max_contraction: float) -> set[MuscleState]:
    """Which conditions hold, written from the definitions (ERRATA 4)."""
    active = set()
    if p < 0.0:
        active.add(MuscleState.NEGATIVE_PRESSURE)
    elif not p <= P_MAX:  # also catches NaN
        active.add(MuscleState.OVER_PRESSURE)
    if eps < -STRETCH_TOLERANCE:
        active.add(MuscleState.OVER_STRETCHED)
    if eps > max_contraction:
        active.add(MuscleState.OVER_CONTRACTED)
    if eps > 1.0 / 3.0:  # Chou's bracket 9 (1 - eps)^2 - 4 <= 0 at 30 deg
        active.add(MuscleState.SLACK)
    return active


# Contractions and pressures chosen away from every boundary (boundaries are tested
# one by one below), so that the conditions above are unambiguous.
EPS_GRID = [-0.5, -0.1, -0.031, -0.029, 0.0, 0.1, 0.2, 0.26, 0.3, 0.34, 0.45, 0.6, 0.9]
P_GRID = [-1e5, -1.0, 0.0, 1e5, 3e5, 5.99e5, 6.01e5, 1e6, math.nan, math.inf]


@pytest.mark.parametrize("max_contraction", [0.25, 0.5])
def test_state_precedence_follows_docstring(max_contraction):
    order = _docstring_precedence()
    eps = np.array(EPS_GRID)[:, None]
    p = np.array(P_GRID)[None, :]
    got = muscle_state(L0 * (1.0 - eps), p, L0, ALPHA0, P_MAX, max_contraction)
    assert got.shape == (len(EPS_GRID), len(P_GRID))
    seen_combinations = set()
    for i, e in enumerate(EPS_GRID):
        for j, pj in enumerate(P_GRID):
            active = _active(e, pj, max_contraction)
            seen_combinations.add(frozenset(active))
            expected = next((s for s in order if s in active), MuscleState.OK)
            assert got[i, j] == expected, (e, pj, active)
    # The grid really exercises the conflicts the precedence resolves.
    S = MuscleState
    must_see = {frozenset({S.OVER_PRESSURE, S.OVER_STRETCHED}),
                frozenset({S.OVER_PRESSURE, S.OVER_CONTRACTED, S.SLACK})
                if max_contraction < 1 / 3 else frozenset({S.OVER_PRESSURE, S.SLACK}),
                frozenset({S.OVER_CONTRACTED, S.SLACK}) if max_contraction < 1 / 3
                else frozenset({S.SLACK}),
                frozenset()}
    assert must_see <= seen_combinations


@pytest.mark.parametrize(("eps", "pressure", "state"), [
    (0.1, 3e5, "ok"),
    (0.1, 0.0, "ok"),
    (0.1, P_MAX, "ok"),                           # p == p_max is admissible
    (0.1, P_MAX * (1 + 1e-9), "over-pressure"),
    (0.1, -1e-3, "negative-pressure"),
    (0.1, math.nan, "over-pressure"),
    (0.26, 3e5, "over-contracted"),               # beyond max_contraction = 0.25
    (0.24, 3e5, "ok"),
    (-STRETCH_TOLERANCE * (1 - 1e-6), 3e5, "ok"),  # just inside the tolerance
    (-STRETCH_TOLERANCE * (1 + 1e-6), 3e5, "over-stretched"),
    (0.4, 3e5, "over-contracted"),                # slack too, but over-contracted wins
    (0.4, 7e5, "over-pressure"),
    (-0.1, -1.0, "negative-pressure"),
])
def test_state_table(eps, pressure, state):
    code = muscle_state(L0 * (1.0 - eps), pressure, L0, ALPHA0, P_MAX, 0.25)
    assert state_names(code).item() == state


def test_slack_alone_when_max_contraction_is_past_free_contraction():
    code = muscle_state(L0 * (1.0 - 0.4), 3e5, L0, ALPHA0, P_MAX, 0.5)
    assert state_names(code).item() == "slack"


def test_stretch_tolerance_is_a_small_fraction():
    # The tolerance beyond the rest length is *small*.
    assert 0.0 < STRETCH_TOLERANCE <= 0.05


def test_slack_joint_gives_zero_force_and_spring_stiffness():
    # A knee whose PAM is far longer than its attachment span: contraction > 1/3.
    pam = PAM(d0=D0, alpha0=ALPHA0, p_max=P_MAX, max_contraction=0.7)
    joint = JointGeometry.knee(t1=0.02, r2=0.2, t2=0.04, l0=0.35, k=3.45, spring_rest=-0.6)
    theta = np.radians([-90.0, -60.0, -40.0])
    r = evaluate_joint(joint, pam, theta, 4e5)
    assert r.state_name.tolist() == ["slack"] * 3
    assert np.all(r.contraction > 1.0 / 3.0)
    assert np.all(r.force == 0.0)
    assert np.all(r.torque_pam == 0.0)
    np.testing.assert_array_equal(r.stiffness, 3.45)
    np.testing.assert_array_equal(r.stiffness_paper, 3.45)
    np.testing.assert_allclose(r.torque, -3.45 * (theta + 0.6), rtol=1e-14)


def test_over_stretched_joint_is_flagged_not_hidden():
    pam = PAM(d0=D0, alpha0=ALPHA0, p_max=P_MAX, max_contraction=0.25)
    joint = JointGeometry.knee(t1=0.02, r2=0.2, t2=0.04, l0=0.15, k=3.45)
    r = evaluate_joint(joint, pam, np.radians(-120.0), 3e5)
    assert r.contraction < -STRETCH_TOLERANCE
    assert r.state_name.item() == "over-stretched"
    assert not r.ok
    # The number is still Chou's law at that length, reported with its state.
    assert r.force == pytest.approx(float(chou_force(r.length, 3e5, 0.15, D0, ALPHA0)))


def test_module_exports_what_it_documents():
    for name in muscle.__all__:
        assert hasattr(muscle, name), name


# --------------------------------------------------- the per-pascal form and the geometric state


def test_the_per_pascal_form_times_a_pressure_is_chou_s_law_and_its_slope():
    rng = np.random.default_rng(3)
    length = rng.uniform(0.55 * L0, 1.02 * L0, 2000)
    p = rng.uniform(0.0, 6e5, 2000)
    beta1, beta2 = muscle.beta_coefficients(ALPHA0)
    f, df = muscle.chou_unit(length, L0, AREA, beta1, beta2)
    # the same products in another order: a few roundings of the force's size apart
    F = muscle.chou_force(length, p, L0, D0, ALPHA0)
    dF = muscle.chou_force_slope(length, p, L0, D0, ALPHA0)
    np.testing.assert_allclose(p * f, F, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(p * df, dF, rtol=1e-14, atol=1e-6)
    assert np.any(f == 0.0) and np.any(f > 0.0)  # both sides of the free contraction drawn


def test_the_per_pascal_slope_is_the_derivative_of_the_force():
    beta1, beta2 = muscle.beta_coefficients(ALPHA0)
    length = np.linspace(0.7 * L0, 1.01 * L0, 50)  # taut: the bracket is smooth there
    h = 1e-7
    f_plus, _ = muscle.chou_unit(length + h, L0, AREA, beta1, beta2)
    f_minus, _ = muscle.chou_unit(length - h, L0, AREA, beta1, beta2)
    _, df = muscle.chou_unit(length, L0, AREA, beta1, beta2)
    # central difference: error h^2 f''' / 6 = 0 (f is quadratic) plus rounding f eps / h
    np.testing.assert_allclose((f_plus - f_minus) / (2 * h), df, rtol=1e-6)


def test_the_geometric_state_is_the_muscle_state_at_an_admissible_pressure():
    rng = np.random.default_rng(4)
    length = rng.uniform(0.5 * L0, 1.05 * L0, 5000)
    beta1, beta2 = muscle.beta_coefficients(ALPHA0)
    geo = muscle.geometric_state(length, L0, beta1, beta2, 0.4)  # slack from 1/3
    full = muscle.muscle_state(length, 3e5, L0, ALPHA0, 6e5, 0.4)
    np.testing.assert_array_equal(geo, full)
    assert set(np.unique(geo)) == {0, 1, 2, 3}  # ok, slack, over-contracted, over-stretched


def test_the_bracket_and_the_area_are_eq2_symbolically():
    """``p A bracket`` is Eq. (2) written with the braid angle (sympy)."""
    sp = pytest.importorskip("sympy")
    l, l0, d0, a0, p = sp.symbols("l l0 d0 alpha0 p", positive=True)
    eq2 = p * sp.pi * d0**2 / 4 * (3 * (l / l0) ** 2 / sp.tan(a0) ** 2 - 1 / sp.sin(a0) ** 2)
    b1, b2 = 3 / sp.tan(a0) ** 2, 1 / sp.sin(a0) ** 2
    ours = p * sp.pi * d0**2 / 4 * (b1 * (l / l0) ** 2 - b2)
    assert sp.simplify(eq2 - ours) == 0
    rng = np.random.default_rng(5)
    for _ in range(5):
        vals = {l: rng.uniform(0.1, 0.3), l0: 0.3, d0: rng.uniform(0.005, 0.02),
                a0: rng.uniform(0.3, 0.7), p: rng.uniform(1e5, 6e5)}
        beta1, beta2 = beta_coefficients(float(vals[a0]))
        got = (vals[p] * muscle.piston_area(vals[d0])
               * muscle.chou_bracket(vals[l], vals[l0], beta1, beta2))
        assert float(got) == pytest.approx(float(eq2.subs(vals)), rel=1e-12)


@given(st.floats(0.3, 0.75), st.floats(0.05, 0.5))
def test_the_bracket_is_zero_at_the_free_length_and_grows_with_length(alpha0, l0):
    beta1, beta2 = beta_coefficients(alpha0)
    free = l0 * math.sqrt(beta2 / beta1)
    assert muscle.chou_bracket(free, l0, beta1, beta2) == pytest.approx(0.0, abs=1e-12)
    lengths = np.linspace(0.5 * free, l0, 50)
    b = muscle.chou_bracket(lengths, l0, beta1, beta2)
    assert np.all(np.diff(b) > 0.0)
    # its slope by central differences: 2 beta1 l / l0^2
    h = 1e-7 * l0
    fd = (muscle.chou_bracket(lengths + h, l0, beta1, beta2)
          - muscle.chou_bracket(lengths - h, l0, beta1, beta2)) / (2 * h)
    np.testing.assert_allclose(fd, 2 * beta1 * lengths / l0**2, rtol=1e-6)


def test_the_piston_area_of_a_dmsp10():
    assert muscle.piston_area(0.010) == pytest.approx(7.853981633974483e-05, rel=1e-15)
    np.testing.assert_allclose(muscle.piston_area([0.01, 0.02]), [7.853981633974483e-05,
                                                                  3.141592653589793e-04])
