"""The Pareto front and the recommended member (pamleg.design.pareto)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pamleg.design.pareto import best_index, dominates, pareto_front


def _brute_front(v, directions, take):
    """O(n^2) definition: feasible rows no feasible row dominates."""
    idx = np.flatnonzero(take)
    return np.array([i for i in idx
                     if not any(dominates(v[j], v[i], directions) for j in idx if j != i)],
                    dtype=int)


_dirs = st.lists(st.sampled_from(["max", "min"]), min_size=1, max_size=4)


@settings(max_examples=150, deadline=None)
@given(data=st.data(), directions=_dirs)
def test_front_is_the_set_no_feasible_candidate_dominates(data, directions):
    K = len(directions)
    n = data.draw(st.integers(0, 60))
    # few distinct values, so that ties and duplicates are common
    v = data.draw(arrays(float, (n, K), elements=st.integers(-3, 3).map(float)))
    take = data.draw(arrays(bool, (n,)))
    front = pareto_front(v, directions, take)
    np.testing.assert_array_equal(front, _brute_front(v, directions, take))
    # every feasible candidate off the front is dominated by a front member
    for i in np.flatnonzero(take):
        if i not in front:
            assert any(dominates(v[j], v[i], directions) for j in front)


def test_front_across_blocks_matches_brute_force():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(5000, 2))
    v[:, 1] = -v[:, 0] + 0.05 * rng.normal(size=5000)  # a dense front
    take = rng.random(5000) < 0.9
    front = pareto_front(v, ("min", "min"), take)
    # brute force with a vectorised pairwise check
    w = v[take]
    dom = np.all(w[None] <= w[:, None], -1) & np.any(w[None] < w[:, None], -1)
    expect = np.flatnonzero(take)[~dom.any(axis=1)]
    np.testing.assert_array_equal(front, expect)
    assert front.size > 50


def test_directions_and_permutation():
    v = np.array([[1.0, 5.0], [2.0, 4.0], [3.0, 3.0], [2.0, 2.0]])
    assert list(pareto_front(v, ("max", "max"))) == [0, 1, 2]
    assert list(pareto_front(v, ("min", "min"))) == [0, 3]
    assert list(pareto_front(v, ("max", "min"))) == [2, 3]
    perm = np.array([3, 1, 0, 2])
    back = np.sort(perm[pareto_front(v[perm], ("max", "max"))])
    np.testing.assert_array_equal(back, pareto_front(v, ("max", "max")))


def test_equal_candidates_all_stay_on_the_front():
    v = np.array([[1.0, 1.0], [1.0, 1.0], [0.0, 0.0]])
    assert list(pareto_front(v, ("max", "max"))) == [0, 1]


def test_the_best_member_is_nearest_the_ideal_point_of_the_scaled_front():
    # front (max, min): (1, 10) (0.9, 2) (0.2, 1): scaled to the front's ranges,
    # (0, 1) (0.125, 1/9) (1, 0): the middle one is nearest (0, 0)
    v = np.array([[1.0, 10.0], [0.9, 2.0], [0.2, 1.0], [0.1, 50.0]])
    d = ("max", "min")
    front = pareto_front(v, d)
    assert list(front) == [0, 1, 2]
    assert best_index(v, d, front) == 1
    # one objective: the best candidate; ties: the lowest index
    assert best_index(v[:, :1], ("max",), pareto_front(v[:, :1], ("max",))) == 0
    w = np.array([[1.0], [1.0]])
    assert best_index(w, ("max",), pareto_front(w, ("max",))) == 0
    assert best_index(v, d, np.array([], int)) is None


def test_bad_input():
    with pytest.raises(ValueError, match="finite"):
        pareto_front(np.array([[np.nan, 1.0]]), ("max", "min"))
    with pytest.raises(ValueError, match="direction"):
        pareto_front(np.zeros((2, 1)), ("up",))
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        pareto_front(np.zeros((2, 1)), ("max", "min"))


def test_three_objectives_across_blocks_match_brute_force():
    rng = np.random.default_rng(2)
    v = np.round(rng.normal(size=(3000, 3)), 1)  # ties and duplicates across blocks
    take = rng.random(3000) < 0.8
    front = pareto_front(v, ("min", "max", "min"), take)
    w = v[take] * np.array([1.0, -1.0, 1.0])
    dom = np.all(w[None] <= w[:, None], -1) & np.any(w[None] < w[:, None], -1)
    np.testing.assert_array_equal(front, np.flatnonzero(take)[~dom.any(axis=1)])
