"""What the design tests compare: a batch against its slow twin, batched figures against
one by one (shared by the tests of the batched path)."""

from __future__ import annotations

import dataclasses

import numpy as np

from pamleg.design import candidate_leg
from pamleg.design.result import CandidateStatus
from pamleg.errors import PamlegError
from pamleg.motion.takeoff import plan_takeoff


def one_by_one(spec, X, index):  # noqa: ANN001, ANN201
    """Each candidate read and its take-off planned alone: legs, take-offs, verdicts, lines."""
    legs, takeoffs, ok, reasons = [], [], [], []
    for n, x in zip(index, X, strict=True):
        leg, why = candidate_leg(spec, x, f"candidate {n}")
        if leg is not None:
            try:
                takeoffs.append(plan_takeoff(leg))
                legs.append(leg)
            except PamlegError as exc:
                why = str(exc)
        ok.append(why is None)
        reasons.append(why or "")
    return legs, takeoffs, np.array(ok), reasons


def assert_same_leg_batch(batch, ref) -> None:  # noqa: ANN001
    """Every field of two :class:`~pamleg.design.batch.LegBatch` equal (arrays to 1e-12)."""
    for f in dataclasses.fields(ref):
        a, b = getattr(batch, f.name), getattr(ref, f.name)
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape, f.name
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=f.name)
        else:
            assert a == b, f.name


def assert_same_figures(fast, slow, evaluated: int = 8) -> None:  # noqa: ANN001
    """The batched and the one-by-one evaluations: same statuses, reasons, figures (1e-9)."""
    np.testing.assert_array_equal(fast.status, slow.status)
    assert fast.reasons == slow.reasons
    np.testing.assert_allclose(fast.metrics, slow.metrics, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(np.isnan(fast.metrics), np.isnan(slow.metrics))
    assert np.sum(fast.status == CandidateStatus.EVALUATED) >= evaluated
