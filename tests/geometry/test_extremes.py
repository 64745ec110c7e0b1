"""Extremes of muscle paths over the joint-limit box (pamleg.geometry._extremes).

Oracle: a dense grid of the same measures computed with NumPy from
:func:`pamleg.geometry.paths.attachment_points`, refined by SciPy's L-BFGS-B
from the grid's best point.  The oracle's value is attained, so it bounds the
true extreme from the inside; the kernel's value must be at least as good to
1e-9 m, and must itself be attained at the posture it reports (to 1e-12 m).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from pamleg.geometry import _extremes as X
from pamleg.geometry.paths import MuscleGeometry, attachment_points
from pamleg.io.legfile import shipped_leg

#: The oracle's dense grid: points per joint (1D, 2D).
DENSE_1D, DENSE_2D = 4001, 301
#: Bodies of (origin, insertion), spanning the knee, the hip or both.
PAIRS = [(1, 2), (2, 1), (0, 1), (1, 0), (0, 2), (2, 0)]


def _measures(body, local, l2, knee, hip):
    """(length, clearance) of one muscle at postures, NumPy (the oracle's own code)."""
    geo = MuscleGeometry(("m",), np.asarray(body).reshape(2, 1), np.asarray(local).reshape(2, 1, 2),
                         float(l2))
    pts = attachment_points(geo, knee, hip)[..., :, 0, :]
    p, q = pts[..., 0, :], pts[..., 1, :]
    length = np.linalg.norm(q - p, axis=-1)
    hip = np.broadcast_to(np.asarray(hip, float), length.shape)
    centres = []
    lo, hi = min(body), max(body)
    if lo == 0:
        centres.append(np.zeros_like(p))
    if hi == 2:
        centres.append(l2 * np.stack([-np.sin(hip), -np.cos(hip)], -1))
    gaps = []
    for o in centres:
        pq, po = q - p, o - p
        s = np.clip(np.sum(po * pq, -1) / np.maximum(np.sum(pq * pq, -1), 1e-300), 0.0, 1.0)
        gaps.append(np.linalg.norm(po - s[..., None] * pq, axis=-1))
    return length, np.min(gaps, axis=0)


def _oracle(body, local, l2, limits):
    """Best signed value (longest, -shortest, -closest) found by dense grid + L-BFGS-B."""
    (klo, khi), (hlo, hhi) = limits
    lo, hi = min(body), max(body)
    spans_knee, spans_hip = hi == 2, lo == 0
    k = np.linspace(klo, khi, DENSE_2D if spans_hip else DENSE_1D) if spans_knee else [klo]
    h = np.linspace(hlo, hhi, DENSE_2D if spans_knee else DENSE_1D) if spans_hip else [hlo]
    K, H = np.meshgrid(k, h, indexing="ij")
    length, gap = _measures(body, local, l2, K, H)
    box = [(klo, khi) if spans_knee else (klo, klo), (hlo, hhi) if spans_hip else (hlo, hlo)]
    out = []
    for f in (length, -length, -gap):
        j = np.unravel_index(np.argmax(f), f.shape)
        which = len(out)

        def obj(x, which=which):
            L, g = _measures(body, local, l2, x[0], x[1])
            return -float((L, -L, -g)[which])

        res = minimize(obj, [K[j], H[j]], method="L-BFGS-B", bounds=box)
        out.append(max(float(f[j]), -float(res.fun)))
    return np.array(out)


angle = st.floats(-np.pi, np.pi)
coord = st.floats(-0.12, 0.12)


@st.composite
def geometries(draw):
    body = draw(st.sampled_from(PAIRS))
    local = np.array([[draw(coord), draw(coord)], [draw(coord), draw(coord)]])
    l2 = draw(st.floats(0.1, 0.5))
    limits = []
    for _ in range(2):
        a, b = sorted((draw(angle), draw(angle)))
        if b - a < 0.05:
            b = a + 0.05
        limits.append((a, b))
    return body, local, l2, limits


def _kernel(body, local, l2, limits, compiled=True):
    value, where = X.path_extremes(np.array(body).reshape(2, 1), local.reshape(1, 2, 1, 2),
                                   [l2], [limits], compiled=compiled)
    return value[0, 0], where[0, 0]


# derandomized: the same 60 geometries every run (a random draw once found the cusp below)
@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(geometries())
def test_extremes_match_dense_grid_and_scipy(g):
    body, local, l2, limits = g
    value, where = _kernel(body, local, l2, limits)
    signed = value * np.array([1.0, -1.0, -1.0])
    oracle = _oracle(body, local, l2, limits)
    # at least as good as the oracle (which is attained, so bounds the truth)
    assert np.all(signed >= oracle - 1e-9), (signed - oracle)
    # attained at the posture reported, and that posture is inside the box
    for e in range(3):
        k, h = where[e]
        assert limits[0][0] <= k <= limits[0][1] and limits[1][0] <= h <= limits[1][1]
        L, gap = _measures(body, local, l2, k, h)
        np.testing.assert_allclose(value[e], (L, L, gap)[e], rtol=0, atol=1e-12)


def test_a_path_through_the_joint_centre_finds_its_zero_gap_to_micrometres():
    """Where the smallest gap is a cusp at 0 (the path crosses the joint centre), the
    kernel's local search ends within 10 um of it, not to 1e-9 m as on smooth minima."""
    g = ((0, 2), np.array([[-0.0625, -0.03125], [0.0, 0.0078125]]), 0.5,
         [(0.0, 0.05), (-1.5, 0.0)])
    value, _ = _kernel(*g)
    oracle = _oracle(*g)
    assert -oracle[2] < 1e-9  # the oracle finds the crossing
    assert 0.0 <= value[2] < 1e-5
    np.testing.assert_allclose(value[:2] * np.array([1.0, -1.0]), oracle[:2], rtol=0,
                               atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(geometries())
def test_compiled_kernel_equals_its_interpreted_twin(g):
    body, local, l2, limits = g
    v1, _ = _kernel(body, local, l2, limits)
    v2, _ = _kernel(body, local, l2, limits, compiled=False)
    np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-12)


def test_a_path_along_a_valley_of_zero_clearance_ends_and_is_right():
    # A bi-articular path whose shank end sits 1e-8 m from the knee axis (one
    # coordinate subnormal): its clearance from the hip axis is nearly zero along
    # a whole curve of postures, where a pattern search that only halves its step
    # crept along the valley for hours.  Run in a child so that a regression fails
    # instead of hanging the suite (the bound allows a cold numba cache and load).
    body, l2 = (0, 2), 0.43204874095869916
    local = np.array([[0.0, 0.12], [5e-324, 1e-8]])
    limits = [(1.4613905326622731, 2.184941345649287), (-3.141592653589793, 2.038211706673791)]
    code = (
        "import json, sys, numpy as np\n"
        "from pamleg.geometry import _extremes as X\n"
        "body, local, l2, limits = json.loads(sys.argv[1])\n"
        "v, w = X.path_extremes(np.array(body).reshape(2, 1),\n"
        "                       np.array(local).reshape(1, 2, 1, 2), [l2], [limits])\n"
        "print(json.dumps([v[0, 0].tolist(), w[0, 0].tolist()]))\n")
    args = json.dumps([body, local.tolist(), l2, limits])
    proc = subprocess.run([sys.executable, "-c", code, args], capture_output=True, text=True,
                          timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    value, where = (np.array(x) for x in json.loads(proc.stdout))
    signed = value * np.array([1.0, -1.0, -1.0])
    assert np.all(signed >= _oracle(body, local, l2, limits) - 1e-9)
    for e in range(3):
        L, gap = _measures(body, local, l2, *where[e])
        np.testing.assert_allclose(value[e], (L, L, gap)[e], rtol=0, atol=1e-12)


def test_mono_articular_length_matches_the_law_of_cosines():
    # thigh -> shank: l^2 = |w_t - K|^2 ... closed form: the distance between a point
    # fixed in the thigh and one turning about the knee is sqrt(a^2 + b^2 - 2ab cos(angle))
    body, local, l2 = (1, 2), np.array([[0.1, 0.03], [-0.04, -0.05]]), 0.28
    limits = [(-1.9, -0.4), (0.0, 1.0)]
    value, where = _kernel(body, local, l2, limits)
    # in the thigh frame the knee is at along = l2; relative to it the ends are
    a = np.hypot(0.1 - l2, 0.03)
    b = np.hypot(-0.04, -0.05)
    k = np.linspace(*limits[0], 200001)
    L, _ = _measures(body, local, l2, k, 0.0)
    assert abs(value[0] - L.max()) < 1e-9 and abs(value[1] - L.min()) < 1e-9
    assert value[0] <= a + b + 1e-15 and value[1] >= abs(a - b) - 1e-15


def test_a_path_through_an_axis_has_zero_clearance():
    # hip muscle from the trunk point (0, -0.05) to the thigh point 0.1 along: at hip 0
    # both lie on the thigh axis, on either side of ... the same side: clearance is
    # the distance to the nearer end; put the origin above the hip so the path crosses it
    body, local, l2 = (0, 1), np.array([[-0.05, 0.0], [0.1, 0.0]]), 0.3
    value, where = _kernel(body, local, l2, [(-1.0, -0.5), (-0.3, 0.4)])
    assert value[2] < 1e-9
    assert abs(where[2, 1]) < 1e-6  # at hip 0


@pytest.mark.parametrize("name", ["biarticular", "antagonistic"])
def test_shipped_legs_batch_equals_one_by_one(name):
    leg = shipped_leg(name)
    from pamleg.geometry.paths import path_arrays

    g = path_arrays(leg.muscles, leg.segments.l2)
    rng = np.random.default_rng(0)
    C = 7
    local = g.local[None] + rng.uniform(-0.01, 0.01, (C, *g.local.shape))
    l2 = g.l2 + rng.uniform(-0.02, 0.02, C)
    limits = np.repeat([[leg.limits.knee, leg.limits.hip]], C, 0)
    value, where = X.path_extremes(g.body, local, l2, limits)
    for c in range(C):
        v1, w1 = X.path_extremes(g.body, local[c:c + 1], l2[c:c + 1], limits[c:c + 1])
        assert np.array_equal(v1[0], value[c]) and np.array_equal(w1[0], where[c])


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="shapes"):
        X.path_extremes(np.zeros((2, 1), int), np.zeros((1, 2, 2, 2)), [0.3],
                        [[(-1, 0), (0, 1)]])
