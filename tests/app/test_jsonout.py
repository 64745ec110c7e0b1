"""``pamleg.app.jsonout``: NumPy results made JSON-ready, the arrays' fast path included.

A finite float, int or bool array goes out through ``tolist()`` alone; these tests
check that the answer is the element-by-element conversion's, type by type, and
that the non-finite checks still see every array.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pamleg.app.jsonout import NonFiniteResult, json_object, to_jsonable


def _walk(value):
    """The element-by-element conversion, written out here: the fast path's peer."""
    if isinstance(value, dict):
        return {str(k): _walk(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_walk(v) for v in value]
    if isinstance(value, np.ndarray):
        return _walk(value.tolist())
    if isinstance(value, np.generic):
        return _walk(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _same(a, b) -> bool:
    """Equal values of equal Python types, all the way down."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


ARRAYS = [
    np.linspace(-1.0, 1.0, 7),
    np.arange(12, dtype=np.int64).reshape(3, 2, 2),
    np.arange(5, dtype=np.uint8),
    np.array([True, False, True]),
    np.float32([0.1, 2.5]),
    np.array(3.25),                      # 0-d: a scalar
    np.zeros((0, 2)),                     # empty
    np.array([[1.0, np.nan], [np.inf, -2.0]]),
    np.array(["ok", "above-p-max"]),
]


@pytest.mark.parametrize("array", ARRAYS, ids=lambda a: f"{a.dtype}{a.shape}")
def test_arrays_convert_as_element_by_element(array):
    got = to_jsonable({"x": array, "y": [array, np.float64(1.5)]})
    assert _same(got, _walk({"x": array, "y": [array, np.float64(1.5)]}))
    json.dumps(got, allow_nan=False)


def test_a_finite_float_array_is_python_floats():
    out = to_jsonable(np.array([0.1, 1e-300, -3.0]))
    assert out == [0.1, 1e-300, -3.0] and all(type(v) is float for v in out)


def test_non_finite_arrays_still_checked_against_nullable():
    with pytest.raises(NonFiniteResult, match="'?e'?"):
        json_object({"e": np.array([1.0, np.nan])}, ("a",))
    assert json_object({"a": np.array([1.0, np.inf])}, ("a",)) == {"a": [1.0, None]}
    # a finite array anywhere is never refused
    assert json_object({"e": np.array([1.0, 2.0])}, ()) == {"e": [1.0, 2.0]}
