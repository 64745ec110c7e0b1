"""The compiled muscle-set kernels (pamleg.stiffness._muscleset_kernel) against their NumPy twin.

Tolerance.  Kernel and NumPy compute the same sums in another order (and the
kernel's sin/cos is fdlibm's, within 1 ulp of the C library's).  An entry of
``K_q = sum_m F' g g^T + F H + diag(k)`` is a sum over 3-5 muscles of terms
of about 40 rounded operations each (the path's g and H, the law, the
products), so its error is below ``~200 eps`` of the largest term; terms
cancel to an entry at most ~20 times smaller at these postures, hence
``~4000 eps = 1e-12`` of the largest entry (the bound used, with ``rtol``
of the same size for the entries that do not cancel).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import pamleg
from conftest import DMSP10_MAP
from pamleg.io.forcemap_file import force_map_from_data, read_force_data
from pamleg.model import LawParams
from pamleg.stiffness import _muscleset_kernel as _kernels
from pamleg.stiffness import (
    affine_terms,
    evaluate_muscles,
    leg_stiffness,
    spring_stiffness,
)

DRAFT = Path(__file__).parents[1] / "data" / "legs" / "biarticular_draft.toml"
N = 2 * _kernels.MIN_BATCH + 17  # above the batch threshold, not a multiple of the block

needs_kernel = pytest.mark.skipif(not _kernels.compile_kernels(), reason="numba is not usable")


#: Each law but Chou's, with parameters the leg reader accepts (Sárosi's with b = 0).
OTHER_LAWS = {
    "tondu": {"k": 1.2},
    "sarosi": {"a": -9.2194e-5, "b": 0.0, "c": -34.221, "d": -3.2256e-3, "e": 1.092e-3,
               "f": -60.0},
    "map": {"map": force_map_from_data(read_force_data(DMSP10_MAP))},
}


def _with_law(leg, law):
    muscles = tuple(dataclasses.replace(m, law=law, law_params=LawParams(OTHER_LAWS[law]))
                    for m in leg.muscles)
    return dataclasses.replace(leg, muscles=muscles)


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
@pytest.mark.parametrize("law", sorted(OTHER_LAWS))
def test_leg_stiffness_kernel_covers_every_law(law):
    # the compiled K_q evaluates each muscle's own law (its compiled twin)
    leg = _with_law(pamleg.load_leg(DRAFT), law)
    rng = np.random.default_rng(6)
    knee, hip = _postures(leg, N, rng)
    p = rng.uniform(-1e5, 7e5, (N, len(leg.muscles)))
    K = _kernels.joint_stiffness(leg, knee, hip, p, spring_stiffness(leg.springs))
    assert K is not None
    np.testing.assert_array_equal(K, leg_stiffness(leg, knee, hip, p))
    K_np = evaluate_muscles(leg, knee, hip, p).K_q
    assert np.abs(K_np).max() > 0.0
    np.testing.assert_allclose(K, K_np, rtol=1e-12, atol=1e-12 * np.abs(K_np).max())


@needs_kernel
@pytest.mark.parametrize("law", ["chou", "map"])
def test_one_pressure_row_broadcast_equals_the_full_array(law):
    # the kernel reads a broadcast row once; the numbers are those of the (n, M) array
    leg = pamleg.load_leg(DRAFT)
    leg = leg if law == "chou" else _with_law(leg, law)
    rng = np.random.default_rng(9)
    knee, hip = _postures(leg, N, rng)
    row = np.array([1.5e5, 4.0e5, 5.5e5])
    K = leg_stiffness(leg, knee, hip, row)
    full = np.tile(row, (N, 1))
    np.testing.assert_array_equal(K, leg_stiffness(leg, knee, hip, full))
    K_np = evaluate_muscles(leg, knee, hip, full).K_q
    np.testing.assert_allclose(K, K_np, rtol=1e-12, atol=1e-12 * np.abs(K_np).max())
    # a row over a 2-D grid of postures; with a NaN in it, the NumPy path
    K2 = leg_stiffness(leg, knee[:, None], hip[None, :7], row)
    assert K2.shape == (N, 7, 2, 2)
    np.testing.assert_array_equal(K2[:, 3], leg_stiffness(leg, knee, np.full(N, hip[3]), row))
    bad = row.copy()
    bad[1] = np.nan
    assert _kernels.joint_stiffness(leg, knee, hip, np.broadcast_to(bad, (N, 3)),
                                    np.zeros(2)) is None


@needs_kernel
def test_affine_kernel_covers_tondus_law_only_among_the_others():
    leg = _with_law(pamleg.load_leg(DRAFT), "tondu")
    rng = np.random.default_rng(7)
    knee, hip = _postures(leg, N, rng)
    fast = _kernels.affine_coefficients(leg, knee, hip)
    assert fast is not None
    _, f, _, df = pamleg.forcelaw.get_law("tondu").affine_coefficients(fast[0], leg.muscles)
    slow = affine_terms(leg, knee[:100], hip[:100])  # below the batch size: the NumPy path
    np.testing.assert_allclose(fast[0][:100], slow.length, rtol=1e-13)
    np.testing.assert_allclose(fast[2][:100], slow.T, rtol=1e-12,
                               atol=1e-12 * np.abs(slow.T).max())
    assert np.any(f > 0.0) and np.any(df != 0.0)
    for law in ("sarosi", "map"):
        assert _kernels.affine_coefficients(_with_law(leg, law), knee, hip) is None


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


# --------------------------------------------------------------------------- planning


@needs_kernel
@pytest.mark.parametrize("law", ["chou", "tondu"])
@pytest.mark.parametrize("torque", [False, True], ids=["stiffness", "stiffness+torque"])
def test_square_plan_kernel_equals_the_bounded_numpy_path(torque, law, monkeypatch):
    from pamleg.geometry.kinematics import jacobian
    from pamleg.planning import _square_kernel as plan_kernels
    from pamleg.planning import solve_pressures

    leg = pamleg.load_leg(DRAFT)
    if torque:  # five muscles for a square system with torque: two more mono-articular
        leg = pamleg.load_leg(Path(__file__).parents[2] / "benchmarks/legs/five_muscles.toml")
    if law != "chou":  # the kernel covers every law affine in pressure
        leg = _with_law(leg, law)
    rng = np.random.default_rng(5)
    n = plan_kernels.MIN_BATCH + 123
    knee, hip = _postures(leg, n, rng)
    p_max = np.array([m.p_max for m in leg.muscles])
    p = rng.uniform(-0.1, 1.1, (n, len(leg.muscles))) * p_max  # some outside the box
    terms = affine_terms(leg, knee, hip)
    K = terms.K0 + (p[..., None, None] * terms.C).sum(axis=-3)
    tau = terms.tau0 + (p[..., None] * terms.T).sum(axis=-2) if torque else None
    J = jacobian(leg.segments, knee, hip)
    fast = solve_pressures(leg, knee, hip, J, K, torque_needed=tau)
    assert plan_kernels.square_plan(leg, knee, hip, np.linalg.inv(J), K, tau, 1.0,
                                    np.zeros(2), np.zeros((n, 2))) is not None
    monkeypatch.setattr(plan_kernels, "MIN_BATCH", 10**12)  # the NumPy path only
    slow = solve_pressures(leg, knee, hip, J, K, torque_needed=tau)
    inside = np.all((p >= 0) & (p <= p_max), axis=-1)
    assert 0.2 < inside.mean() < 0.9  # both paths are exercised
    np.testing.assert_allclose(fast.pressures, slow.pressures, rtol=1e-8, atol=1e-6)
    np.testing.assert_array_equal(fast.exact, slow.exact)
    np.testing.assert_array_equal(fast.reason, slow.reason)
    np.testing.assert_array_equal(fast.state, slow.state)
    np.testing.assert_allclose(fast.K_q_realised, slow.K_q_realised, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.error, slow.error, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(fast.realised.a, slow.realised.a, rtol=1e-9)
