"""The compiled muscle-set kernels (pamleg.stiffness._kernels) against their NumPy twin."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pamleg
from pamleg.stiffness import _kernels, affine_terms, evaluate_muscles, leg_stiffness

DRAFT = Path(__file__).parent / "data" / "legs" / "biarticular_draft.toml"
N = 2 * _kernels.MIN_BATCH + 17  # above the batch threshold, not a multiple of the block

needs_kernel = pytest.mark.skipif(not _kernels._compile(), reason="numba is not usable")


def _legs():
    return [pamleg.reference_leg(), pamleg.load_leg(DRAFT)]


def _postures(leg, n, rng, spread=1.0):
    (k0, k1), (h0, h1) = leg.limits.knee, leg.limits.hip
    return rng.uniform(k0, k1, n) * spread, rng.uniform(h0, h1, n) * spread


@needs_kernel
@pytest.mark.parametrize("leg", _legs(), ids=["reference", "biarticular-draft"])
def test_leg_stiffness_kernel_equals_numpy(leg):
    rng = np.random.default_rng(1)
    knee, hip = _postures(leg, N, rng)
    p = rng.uniform(-1e5, 7e5, (N, len(leg.muscles)))  # also below 0 and above p_max
    K = leg_stiffness(leg, knee, hip, p)
    K_np = evaluate_muscles(leg, knee, hip, p).K_q
    np.testing.assert_allclose(K, K_np, rtol=1e-12, atol=1e-12 * np.abs(K_np).max())
    assert np.array_equal(K[..., 0, 1], K[..., 1, 0])


@needs_kernel
def test_kernel_takes_math_sin_out_of_polynomial_range():
    # angles beyond 8 pi take the libm branch of the kernel; same numbers
    leg = pamleg.load_leg(DRAFT)
    rng = np.random.default_rng(2)
    knee, hip = _postures(leg, N, rng)
    knee = knee + 10 * np.pi * 2  # the same postures, 20 pi later
    p = rng.uniform(0, 6e5, (N, 3))
    K = leg_stiffness(leg, knee, hip, p)
    np.testing.assert_allclose(K, evaluate_muscles(leg, knee, hip, p).K_q, rtol=1e-9,
                               atol=1e-9)


@needs_kernel
def test_non_finite_pressure_falls_back_to_numpy():
    leg = pamleg.load_leg(DRAFT)
    rng = np.random.default_rng(3)
    knee, hip = _postures(leg, N, rng)
    p = rng.uniform(0, 6e5, (N, 3))
    p[5, 1] = np.nan
    assert _kernels.joint_stiffness(leg, knee, hip, p, np.zeros(2)) is None
    K = leg_stiffness(leg, knee, hip, p)
    assert np.isnan(K[5]).any() and np.isfinite(K[6]).all()


@needs_kernel
@pytest.mark.parametrize("leg", _legs(), ids=["reference", "biarticular-draft"])
def test_affine_kernel_equals_numpy(leg, monkeypatch):
    rng = np.random.default_rng(4)
    knee, hip = _postures(leg, N, rng)
    fast = affine_terms(leg, knee, hip)
    monkeypatch.setattr(_kernels, "MIN_BATCH", 10**12)  # force the NumPy path
    slow = affine_terms(leg, knee, hip)
    for name in ("K0", "C", "tau0", "T", "length"):
        a, b = getattr(fast, name), getattr(slow, name)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(np.abs(b).max(), 1e-300),
                                   err_msg=name)


def test_small_batches_do_not_use_the_kernel():
    leg = pamleg.load_leg(DRAFT)
    knee, hip = np.full(10, -1.0), np.full(10, 0.5)
    assert _kernels.joint_stiffness(leg, knee, hip, np.zeros((10, 3)), np.zeros(2)) is None
    assert _kernels.affine_coefficients(leg, knee, hip) is None
