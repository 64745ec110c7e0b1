"""Running a design search (pamleg.design.run): the same result on any number of workers,
a killed worker, an interrupted and resumed run, a candidate whose evaluation raises."""

from __future__ import annotations

import logging
import os
import signal

import numpy as np
import pytest

import pamleg.design.evaluate as ev
import pamleg.design.run as run_mod
from pamleg.design.result import CandidateStatus
from pamleg.design.run import RunError, run_design
from pamleg.io.designspec import spec_from_dict

distributed = pytest.importorskip("distributed")

SPEC = {
    "base": "biarticular",
    "vary": {"spring.knee.k": [0.0, 1.0], "spring.hip.k": [0.0, 1.0],
             "muscle.bi.insertion.at": [[0.035, 0.012], [0.040, 0.016]]},
    "constraints": {"muscles_ok": True},
    "objectives": {"realised_fraction": "max", "peak_pressure": "min", "error_mean": "min"},
}
N = 24


@pytest.fixture(scope="module")
def spec():
    return spec_from_dict(SPEC, "spec.toml")


@pytest.fixture(scope="module")
def reference(spec):
    """The run in this process, in one batch per candidate: the result to match."""
    return run_design(spec, N, 5, inline=True, batch_seconds=1e-9)


def _same(a, b):
    np.testing.assert_array_equal(a.params, b.params)
    np.testing.assert_array_equal(a.metrics, b.metrics)
    np.testing.assert_array_equal(a.status, b.status)
    assert a.reasons == b.reasons
    np.testing.assert_array_equal(a.feasible, b.feasible)
    np.testing.assert_array_equal(a.pareto, b.pareto)
    assert a.best == b.best


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None, silence_logs=logging.ERROR,
                                 scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    client = distributed.Client(c)
    yield c, client
    client.close()
    c.close()


def test_the_reference_run_scores_every_candidate(reference):
    assert reference.samples == N and np.all(reference.status >= 0)
    assert reference.evaluated == N and reference.feasible.sum() > 0
    assert reference.best in reference.pareto
    # the figures vary between candidates: the comparisons below are not of constants
    assert np.unique(reference.metric("error_mean")).size > N // 2


def test_one_and_two_workers_give_the_same_result(spec, reference, cluster):
    _, client = cluster
    two = run_design(spec, N, 5, client=client, inline=False, batch_seconds=1e-9)
    _same(two, reference)
    one = run_design(spec, N, 5, workers=1, inline=False, batch_seconds=0.05)
    _same(one, reference)


def test_a_worker_killed_mid_run_loses_and_repeats_no_candidate(spec, reference, cluster):
    c, client = cluster
    seen = []

    def kill_one(p):
        seen.append(p.done)
        if len(seen) == 3:  # some batches done, most on the workers: kill one of them
            addr = sorted(client.scheduler_info()["workers"])[0]
            pid = client.run(os.getpid, workers=[addr])[addr]
            os.kill(pid, signal.SIGKILL)

    got = run_design(spec, N, 5, client=client, inline=False, batch_seconds=1e-9,
                     progress=kill_one)
    _same(got, reference)  # every candidate exactly once (a repeat raises in the collector)
    assert seen[-1] == N
    client.wait_for_workers(2, timeout=300)


def test_an_interrupted_run_resumes_to_the_same_result(spec, reference, tmp_path):
    out = tmp_path / "run"
    calls = []

    def interrupt(p):
        calls.append(p.done)
        if p.done >= 8:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out, progress=interrupt)
    written = sorted(f.name for f in out.glob("batch-*.npz"))
    assert written, "finished batches are written as they finish"
    done_before = calls[-1]
    first = []
    resumed = run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out, resume=True,
                         progress=lambda p: first.append(p.done))
    assert first[0] == done_before  # nothing written is computed again
    _same(resumed, reference)
    # a resumed run of other settings is refused
    with pytest.raises(RunError, match="another spec"):
        run_design(spec, N, 6, inline=True, folder=out, resume=True)


def test_a_candidate_whose_evaluation_raises_is_marked_failed(spec, reference, monkeypatch):
    """The batched path raises for candidate 7's batch; the batch is redone one by one,
    where candidate 7 raises again, alone."""
    real, real_static = ev.leg_metrics, ev.static_metrics
    bad = reference.params[7]

    def broken(spec_, leg, takeoff=None, wanted=None):
        if abs(leg.springs[0].k - bad[0]) < 1e-15:
            raise ZeroDivisionError("injected")
        return real(spec_, leg, takeoff, wanted)

    def broken_static(batch, *args, **kwargs):
        if np.any(np.abs(batch.spring_k[:, 0] - bad[0]) < 1e-15):
            raise ZeroDivisionError("injected in the batch")
        return real_static(batch, *args, **kwargs)

    monkeypatch.setattr(ev, "leg_metrics", broken)
    monkeypatch.setattr(ev, "static_metrics", broken_static)
    got = run_design(spec, N, 5, inline=True, batch_seconds=0.5)
    assert got.status[7] == CandidateStatus.FAILED
    assert got.reasons[7].startswith("ZeroDivisionError: injected (")
    others = np.arange(N) != 7
    np.testing.assert_array_equal(got.metrics[others], reference.metrics[others])
    assert np.all(np.isnan(got.metrics[7])) and not got.feasible[7]


def test_a_task_that_fails_on_the_cluster_is_split_to_find_its_candidate(spec, reference,
                                                                         monkeypatch):
    real = run_mod._task

    def task(spec_, X, start):
        if start <= 9 < start + len(X):
            raise MemoryError("injected on the worker")
        return real(spec_, X, start)

    monkeypatch.setattr(run_mod, "_task", task)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None, silence_logs=logging.ERROR,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as c, \
            distributed.Client(c) as client:
        got = run_design(spec, N, 5, client=client, inline=False, batch_seconds=0.3)
    assert got.status[9] == CandidateStatus.FAILED
    assert "its task failed on the cluster: MemoryError: injected on the worker" in got.reasons[9]
    others = np.arange(N) != 9
    np.testing.assert_array_equal(got.metrics[others], reference.metrics[others])
