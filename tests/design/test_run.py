"""Running a design search (pamleg.design.run, pamleg.design.checkpoint): the same result on
any number of workers, a killed worker, an interrupted and resumed run, a candidate whose
evaluation raises, and the checkpoint beside the output folder."""

from __future__ import annotations

import logging
import os
import signal

import numpy as np
import pytest

import pamleg.design.evaluate as ev
import pamleg.design.run as run_mod
from pamleg.design.checkpoint import (
    RUN_FILE,
    RunError,
    RunFolder,
    all_candidates,
    checkpoint_folder,
    run_fingerprint,
)
from pamleg.design.result import CandidateStatus
from pamleg.design.run import run_design
from pamleg.io.designspec import spec_from_dict
from pamleg.io.output import OutputError, output_files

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


def test_a_run_reads_its_base_leg_once(spec, reference, monkeypatch):
    """One batch per candidate, and the base leg is still read once for the whole run."""
    import pamleg.design.fastlegs as fastlegs

    read = []
    real = fastlegs.leg_from_dict

    def counting(data, source, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        read.append(source)
        return real(data, source, *args, **kwargs)

    monkeypatch.setattr(fastlegs, "leg_from_dict", counting)
    got = run_design(spec, N, 5, inline=True, batch_seconds=1e-9)
    _same(got, reference)
    assert read == ["<biarticular leg>"]
    assert reference.best in reference.pareto
    # the figures vary between candidates: the comparisons below are not of constants
    assert np.unique(reference.metric("error_mean")).size > N // 2


def test_one_worker_runs_in_this_process(spec, reference, monkeypatch):
    """A local cluster of one worker would only add its start: the run stays here."""
    import pamleg.design.run as run

    def no_cluster(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("a local cluster was started")

    monkeypatch.setattr(run, "_dask_client", no_cluster)
    monkeypatch.setattr(run, "INLINE_SECONDS", 0.0)  # any work would go to a cluster
    monkeypatch.setattr(run, "_PROBE_SECONDS", 0.0)  # after a probe of three candidates
    _same(run_design(spec, N, 5, workers=1, batch_seconds=1e-9), reference)
    with pytest.raises(AssertionError, match="cluster was started"):
        run_design(spec, N, 5, workers=2, batch_seconds=1e-9)


@pytest.mark.cluster
def test_one_and_two_workers_give_the_same_result(spec, reference, cluster):
    _, client = cluster
    two = run_design(spec, N, 5, client=client, inline=False, batch_seconds=1e-9)
    _same(two, reference)
    one = run_design(spec, N, 5, workers=1, inline=False, batch_seconds=0.05)
    _same(one, reference)


@pytest.mark.cluster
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
    written = sorted(f.name for f in checkpoint_folder(out).glob("batch-*.npz"))
    assert written, "finished batches are written as they finish, beside the output folder"
    assert not out.exists(), "the output folder is written only with the complete set"
    done_before = calls[-1]
    first = []
    resumed = run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out, resume=True,
                         progress=lambda p: first.append(p.done))
    assert first[0] == done_before  # nothing written is computed again
    _same(resumed, reference)
    # a resumed run of other settings is refused
    with pytest.raises(RunError, match="another spec"):
        run_design(spec, N, 6, inline=True, folder=out, resume=True)


def _interrupted(spec, out, batches=3):
    """A run into `out` interrupted (Ctrl-C) right after its first `batches` batches."""
    add = RunFolder.add
    written = []

    def add_then_interrupt(self, outcome):
        add(self, outcome)
        written.append(outcome)
        if len(written) >= batches:
            raise KeyboardInterrupt

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(RunFolder, "add", add_then_interrupt)
        with pytest.raises(KeyboardInterrupt):
            run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out)
    return sum(o.stop - o.start for o in written)


def test_an_output_folder_of_an_older_layout_resumes(spec, reference, tmp_path):
    """A run interrupted by a pamleg that checkpointed inside the output folder resumes:
    its batches are carried into the checkpoint beside it, the folder is left as it was."""
    out = tmp_path / "run"
    kept = _interrupted(spec, out)
    assert 0 < kept < N
    checkpoint_folder(out).rename(out)  # the older layout: the batches inside the folder
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    done = []
    resumed = run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out, resume=True,
                         progress=lambda p: done.append(p.done))
    _same(resumed, reference)
    assert done[0] == kept  # nothing written there is computed again
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    carried = set(output_files(checkpoint_folder(out)))
    assert {n for n in before if n.startswith("batch-")} <= carried
    # where the checkpoint cannot go, the resumed run is refused before any work
    import shutil

    shutil.rmtree(checkpoint_folder(out))
    checkpoint_folder(out).write_text("in the way\n")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        run_design(spec, N, 5, inline=True, folder=out, resume=True,
                   progress=lambda p: pytest.fail("work began"))


@pytest.mark.parametrize(("identity", "fragment"), [
    ("null", "holds null, so it is not a design run's identity"),
    ('"x"', 'holds "x", so it is not'),
    ("[1, 2]", "holds [1, 2], so it is not"),
    ('{"fingerprint": 3, "written_by": "pamleg design"}', 'has no "fingerprint" string'),
    ('{"fingerprint": "ab"}', 'has no "written_by": "pamleg design"'),
    ("{", "not JSON"),
    ("[" * 30_000, "not JSON"),  # nested beyond the JSON parser's depth
    (" " * 100_000, "a design run's identity is at most 65536 bytes"),
])
def test_an_identity_file_that_is_not_a_run_s_is_refused_in_one_line(spec, tmp_path, identity,
                                                                   fragment):
    out = tmp_path / "run"
    _interrupted(spec, out)
    path = checkpoint_folder(out) / RUN_FILE
    path.write_bytes(identity.encode())
    with pytest.raises(RunError) as info:
        run_design(spec, N, 5, inline=True, folder=out, resume=True)
    msg = str(info.value)
    assert msg.startswith(f"{path}: --resume: ") and fragment in msg and "\n" not in msg, msg


def test_a_finished_set_is_kept_until_the_next_complete_set_replaces_it(spec, reference,
                                                                        tmp_path):
    out = tmp_path / "run"
    first = run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out)
    store = RunFolder(out, run_fingerprint(spec, N, 5))
    store.write_final({**store.final_files(all_candidates(first)), "x.txt": b"1"})
    assert not checkpoint_folder(out).exists(), "the checkpoint goes with the complete set"
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    kept = _interrupted(spec, out)  # a new run (not resumed) into the same folder
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    done = []
    resumed = run_design(spec, N, 5, inline=True, batch_seconds=1e-9, folder=out, resume=True,
                         progress=lambda p: done.append(p.done))
    _same(resumed, reference)
    assert done[0] == kept  # resumed from the checkpoint, not from the finished set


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


@pytest.mark.cluster
def test_a_task_that_fails_on_the_cluster_is_split_to_find_its_candidate(spec, reference,
                                                                         monkeypatch):
    real = run_mod._task

    def task(spec_, base, X, start):
        if start <= 9 < start + len(X):
            raise MemoryError("injected on the worker")
        return real(spec_, base, X, start)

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
