"""Contract of the compiled law kernels: each agrees with its NumPy law, over the registry.

For every law of :data:`pamleg.forcelaw.LAWS`, four muscles of different
parameters are evaluated at random lengths and pressures (including exactly
0 Pa, negative pressures and pressures above ``p_max``) by the compiled
kernels of :mod:`pamleg.core.law_kernels` and by the law's NumPy methods:
the force and its three derivatives, the state, and the pressure threshold.

Tolerance.  Kernel and NumPy evaluate the same formula in a different order
of operations (scalar against broadcast, ``math.exp`` against ``np.exp``).
Each value is a sum of at most about 40 rounded operations (the map's 16
Hermite terms and their products, Sárosi's six terms); each rounding errs
by at most ``eps = 2.2e-16`` of a term, and no term exceeds the largest
value of that quantity over the sample by more than about 10 (Chou's bracket
``beta1 r^2 - beta2`` with ``beta1 <= 4 beta2`` at these braid angles, the
map's basis weights below 1.2).  So the difference is below
``40 * 10 * eps * max|value| ~ 1e-13 max|value|``, per muscle; the test
allows 1e-12 of the column's largest value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DMSP10_MAP
from pamleg.core import law_kernels as lk
from pamleg.forcelaw import LAWS, get_law
from pamleg.forcelaw.kernel_set import law_set
from pamleg.io.forcemap_file import force_map_from_data, read_force_data
from pamleg.model import Attachment, LawParams, Muscle
from pamleg.planning.newton import pressure_thresholds

RTOL = 1e-12  # of each column's largest value (module docstring)

_MAP = force_map_from_data(read_force_data(DMSP10_MAP))
_SAROSI = {"a": -9.2194e-5, "b": 203.70, "c": -34.221, "d": -3.2256e-3, "e": 1.092e-3,
           "f": -208.37}
PARAMS = {
    "chou": [{}] * 4,
    "tondu": [{"k": 1.0}, {"k": 1.3}, {"k": 1.6}, {"k": 1.15}],
    "sarosi": [_SAROSI, {**_SAROSI, "e": 1.0e-3}, {**_SAROSI, "c": -30.0},
               {**_SAROSI, "b": 150.0, "f": -160.0}],
    "map": [{"map": _MAP}] * 4,
}


def _muscles(name: str) -> list[Muscle]:
    ends = (Attachment("thigh", 0.1, 0.0), Attachment("shank", 0.05, 0.0))
    rows = [(0.20, 0.010, 30.0, 6e5, 0.25), (0.15, 0.012, 25.0, 5e5, 0.20),
            (0.30, 0.008, 35.0, 6.5e5, 0.30), (0.25, 0.015, 20.0, 4e5, 0.15)]
    return [Muscle(f"m{i}", *ends, l0, d0, math.radians(a), p_max, c, law=name,
                   law_params=LawParams(extra))
            for i, ((l0, d0, a, p_max, c), extra) in enumerate(zip(rows, PARAMS[name],
                                                                   strict=True))]


def _loop(fn):
    """`fn(laws, m, l, p)` over arrays ``(n, M)``: compiled when numba is there."""
    def run(laws, length, pressure, out):
        for i in range(length.shape[0]):
            for m in range(length.shape[1]):
                r = fn(laws, m, length[i, m], pressure[i, m])
                for k in range(out.shape[2]):
                    out[i, m, k] = r[k]

    if lk.compile_kernels():
        from numba import njit

        return njit(run)
    return run


@pytest.fixture(scope="module")
def kernels():
    lk.compile_kernels()

    def terms(laws, m, l, p):
        return lk.force_terms(laws, m, l, p)

    def state(laws, m, l, p):
        return (float(lk.muscle_state(laws, m, l, p)),)

    def threshold(laws, m, l, p):
        return (lk.pressure_threshold(laws, m, l, 50),)

    if lk.compile_kernels():
        from numba import njit

        terms, state, threshold = njit(terms), njit(state), njit(threshold)
    return {"terms": _loop(terms), "state": _loop(state), "threshold": _loop(threshold)}


def _sample(muscles, seed, n=3000):
    """Lengths 0.5-1.1 l0; pressures -0.1 to 1.2 p_max, a sixth of them exactly 0."""
    rng = np.random.default_rng(seed)
    l0 = np.array([m.l0 for m in muscles])
    p_max = np.array([m.p_max for m in muscles])
    length = rng.uniform(0.5, 1.1, (n, len(muscles))) * l0
    pressure = rng.uniform(-0.1, 1.2, (n, len(muscles))) * p_max
    pressure[rng.random(pressure.shape) < 1 / 6] = 0.0
    return length, pressure


def _close(got, want):
    scale = np.max(np.abs(want), axis=0)
    err = np.abs(got - want) / np.where(scale > 0.0, scale, 1.0)
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err[worst] <= RTOL, (worst, got[worst], want[worst], err[worst])


def test_every_registered_law_has_a_kernel():
    assert set(LAWS) == set(lk.LAW_CODES) == set(PARAMS)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_force_and_its_derivatives_match_the_numpy_law(kernels, name):
    muscles = _muscles(name)
    law = get_law(name)
    laws = law_set(muscles)
    length, pressure = _sample(muscles, 1)
    out = np.empty(length.shape + (4,))
    kernels["terms"](laws, length, pressure, out)
    want = (law.force(length, pressure, muscles),
            law.force_length_slope(length, pressure, muscles),
            law.force_pressure_slope(length, pressure, muscles),
            law.force_length_pressure_slope(length, pressure, muscles))
    for k, w in enumerate(want):
        assert np.any(w != 0.0)
        _close(out[..., k], w)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_state_matches_the_numpy_law(kernels, name):
    muscles = _muscles(name)
    law = get_law(name)
    length, pressure = _sample(muscles, 2)
    length[:50] *= np.array([0.1, 0.3, 2.0, 1.5])  # far outside: over-contracted, over-stretched
    pressure[50:60] = np.nan
    pressure[60:70] = np.inf
    out = np.empty(length.shape + (1,))
    kernels["state"](law_set(muscles), length, pressure, out)
    want = law.state(length, pressure, muscles)
    np.testing.assert_array_equal(out[..., 0].astype(np.int8), want)
    assert len(np.unique(want)) >= 5


@pytest.mark.parametrize("name", sorted(LAWS))
def test_pressure_threshold_matches_the_numpy_bisection(kernels, name):
    muscles = _muscles(name)
    length, _ = _sample(muscles, 3, n=400)

    class _Leg:  # pressure_thresholds reads the muscles only
        pass

    leg = _Leg()
    leg.muscles = tuple(muscles)
    out = np.empty(length.shape + (1,))
    kernels["threshold"](law_set(muscles), length, np.zeros_like(length), out)
    want = pressure_thresholds(leg, length, np.zeros(length.shape, bool))
    # the same bisection on the same force: the same halvings unless the force's
    # sign at a midpoint flips within the force's rounding, which moves the result
    # by one bisection step p_max 2^-50 at most
    p_max = np.array([m.p_max for m in muscles])
    np.testing.assert_allclose(out[..., 0], want, rtol=0, atol=float(np.max(p_max)) * 2.0**-45)
    if not get_law(name).pressure_affine:
        assert np.any(want > 0.0)


def test_a_set_with_two_maps_or_none_is_left_to_numpy():
    other = force_map_from_data(read_force_data(DMSP10_MAP))
    muscles = _muscles("map")
    assert law_set([]) is None
    assert law_set(muscles) is not None
    two = muscles[:1] + [Muscle("m9", *(Attachment("thigh", 0.1, 0.0),
                                        Attachment("shank", 0.05, 0.0)),
                                0.2, 0.01, math.radians(30), 6e5, 0.25, law="map",
                                law_params=LawParams({"map": _scaled(other)}))]
    assert law_set(two) is None


def _scaled(fmap):
    import dataclasses

    return dataclasses.replace(fmap, forces=fmap.forces * 1.01)


def test_a_mixed_set_matches_each_law(kernels):
    muscles = [_muscles(name)[i] for i, name in enumerate(sorted(LAWS))]
    laws = law_set(muscles)
    length, pressure = _sample(muscles, 4)
    out = np.empty(length.shape + (4,))
    kernels["terms"](laws, length, pressure, out)
    for i, m in enumerate(muscles):
        law = get_law(m.law)
        _close(out[:, i:i + 1, 0], law.force(length[:, i:i + 1], pressure[:, i:i + 1], [m]))
        _close(out[:, i:i + 1, 1],
               law.force_length_slope(length[:, i:i + 1], pressure[:, i:i + 1], [m]))


def test_map_root_is_the_zero_of_the_surface_and_the_bisection_threshold():
    """:func:`map_root`: the zero of the map's cubic in pressure at a fixed contraction.

    Symbolic: the NumPy surface (:func:`pamleg.forcelaw.map.map_surface`) vanishes
    there; finite differences: it changes sign across it (monotone in pressure);
    peer: the bisection of :func:`pressure_threshold` gives the same pressure.
    """
    from pamleg.forcelaw.map import hermite_table, map_surface

    muscles = _muscles("map")
    laws = law_set(muscles)
    P = hermite_table(_MAP)[0]
    p_max = 6e5
    rng = np.random.default_rng(11)
    eps = np.concatenate([rng.uniform(_MAP.contractions[0], _MAP.contractions[-1], 400),
                          _MAP.contractions])  # on the grid lines too
    m = 0
    l0 = muscles[m].l0
    roots, bisect = np.empty(eps.size), np.empty(eps.size)
    root, thr = lk.map_root, lk.pressure_threshold
    if lk.compile_kernels():
        from numba import njit

        @njit
        def _both(laws, eps, roots, bisect):  # pragma: no cover - compiled
            for k in range(eps.shape[0]):
                pr = lk.prepare_contraction(laws, 0, eps[k])
                roots[k] = lk.map_root(laws.P, laws.Q, pr, 6e5)
                bisect[k] = lk.pressure_threshold(laws, 0, l0 * (1.0 - eps[k]), 60)
        _both(laws, eps, roots, bisect)
    else:  # pragma: no cover - numba missing
        for k, e in enumerate(eps):
            roots[k] = root(laws.P, laws.Q, lk.prepare_contraction(laws, m, e), p_max)
            bisect[k] = thr(laws, m, l0 * (1.0 - e), 60)
    found = roots >= 0.0
    assert found.mean() > 0.5 and np.all(roots[found] <= p_max)
    scale = float(np.max(np.abs(_MAP.forces)))
    S = map_surface(_MAP, eps[found], roots[found])[0]
    assert np.all(np.abs(S) <= 1e-9 * scale)
    d = 1e-3 * (P[1] - P[0])
    below = map_surface(_MAP, eps[found], np.maximum(roots[found] - d, 0.0))[0]
    above = map_surface(_MAP, eps[found], roots[found] + d)[0]
    assert np.all(below <= 1e-9 * scale) and np.all(above > 0.0)
    # where the muscle does not pull at 0+, the bisection's threshold is the root
    pos = found & (bisect > 0.0)
    assert pos.mean() > 0.5
    np.testing.assert_allclose(roots[pos], bisect[pos], rtol=0, atol=1e-6)
