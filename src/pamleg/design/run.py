"""Running a design search: batches of candidates on Dask, checkpoints, resume, the front.

The candidates are the first ``samples`` points of the spec's scrambled Sobol
sequence (:func:`pamleg.design.sample_parameters`); candidate ``i`` is
always the same leg for the same spec and seed.  They go out in *batches*
(contiguous index ranges), each evaluated vectorised by one task
(:func:`pamleg.design.evaluate.evaluate_batch`), sized from a measured probe
so that a task takes about :data:`BATCH_SECONDS` (Dask's own cost per task is
0.2-1 ms: one task per candidate would drown in it).  A candidate's figures
depend on it alone, so the result is the same whatever the batch sizes, the
number of workers or the order batches finish in.

With an output folder ``DIR`` every finished batch is written at once into
the run's checkpoint folder, ``.DIR.pamleg-checkpoint`` beside ``DIR``
(:func:`checkpoint_folder`; each file atomic and listed in its manifest,
:func:`pamleg.output.add_output_file`), so an interrupted run resumed from it
recomputes nothing already written and loses nothing, and ``DIR`` keeps its
previous complete set until the run's own set replaces it
(:meth:`RunFolder.write_final`), after which the checkpoint is removed.

A worker that dies mid-batch costs only its batch, which Dask runs again
elsewhere; a batch whose task still fails is split into one task per
candidate, and a candidate that fails alone is marked ``failed`` with
the error.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import logging
import math
import os
import re
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import PamlegError
from ..io.userfile import UserFileError, read_user_bytes
from ..model.design import DesignSpec
from ..output import MANIFEST, add_output_file, check_output_dir, output_files, write_output
from .candidates import sample_parameters
from .evaluate import METRICS, BatchOutcome, constraints_met, evaluate_batch, failure_reason
from .pareto import best_index, pareto_front
from .result import CandidateStatus, DesignResult
from .scheduler import SchedulerError, check_scheduler

__all__ = ["BATCH_SECONDS", "CHECKPOINT_FILE_BYTES", "RUN_FILE", "RUN_FILE_BYTES", "Progress",
           "RunError", "RunFolder", "all_candidates", "checkpoint_folder", "run_design",
           "run_fingerprint"]

#: Target wall time of one task, s.
BATCH_SECONDS = 1.0
#: Below this estimated total work (s of one core) the run is evaluated in
#: this process: starting a local cluster would take longer than the run.
INLINE_SECONDS = 2.0
#: The run's identity in a checkpoint folder.
RUN_FILE = "design-run.json"
#: The consolidated candidates of a finished run (also a checkpoint).
ALL_FILE = "candidates.npz"
#: The largest identity file (:data:`RUN_FILE`) read, bytes.
RUN_FILE_BYTES = 64 << 10
#: The largest checkpoint file (a batch, or :data:`ALL_FILE`) read, bytes; a larger
#: one is treated as damaged and its candidates are evaluated again.
CHECKPOINT_FILE_BYTES = 1 << 30
#: The checkpoint folder of output folder ``DIR``: ``.DIR`` + this, beside it.
CHECKPOINT_SUFFIX = ".pamleg-checkpoint"
_BATCH = re.compile(r"^batch-(\d{9})-(\d{9})\.npz$")
_STALE = re.compile(r"^\.(batch-\d{9}-\d{9}\.npz|\.pamleg-manifest\.json)\.\w+\.tmp$")
#: Seconds to wait for a scheduler given by address.
CONNECT_TIMEOUT = 10.0
_PROBE_SECONDS = 0.5
_PROBE_MAX = 256
_PROBE_MIN = 16


class RunError(PamlegError):
    """A checkpoint folder that does not belong to this run, or a cluster that cannot be reached."""


@dataclass(frozen=True)
class Progress:
    """How far a run is.

    Attributes
    ----------
    done, total : int
        Candidates finished (this run and resumed) and in all.
    seconds : float, s
        Wall time of this run so far.
    rate : float, 1/s
        Candidates finished by this run per second.
    front : int
        Size of the Pareto front of the candidates finished so far.
    """

    done: int
    total: int
    seconds: float
    rate: float
    front: int


def run_fingerprint(spec: DesignSpec, samples: int, seed: int) -> str:
    """SHA-256 of what decides a run's candidates and figures.

    Parameters
    ----------
    spec : DesignSpec
    samples, seed : int

    Returns
    -------
    str
        Hex digest of the base leg document, the variables, constraints,
        objectives, plan and landing settings, the sample count and the seed.
    """
    doc = {"base": spec.base_data, "variables": [(v.name, v.lo, v.hi) for v in spec.variables],
           "constraints": {k: list(v) if isinstance(v, tuple) else v
                           for k, v in spec.constraints.items()},
           "objectives": dict(spec.objectives), "plan": repr(spec.plan),
           "landing": repr(spec.landing), "samples": samples, "seed": seed,
           "metrics": list(METRICS)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _npz(outcome: BatchOutcome) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, start=np.int64(outcome.start), metrics=outcome.metrics,
             status=outcome.status, reasons=np.array(outcome.reasons, dtype=str),
             seconds=np.float64(outcome.seconds), metric_names=np.array(METRICS, dtype=str))
    return buf.getvalue()


def _from_npz(data: bytes) -> BatchOutcome:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        if tuple(str(m) for m in z["metric_names"]) != METRICS:
            raise ValueError("a checkpoint of other figures")
        return BatchOutcome(int(z["start"]), z["metrics"].astype(float),
                            z["status"].astype(np.int8), tuple(str(r) for r in z["reasons"]),
                            float(z["seconds"]))


def checkpoint_folder(out: str | Path) -> Path:
    """Where a run into output folder `out` keeps its checkpoint until the run completes.

    The hidden sibling ``.NAME.pamleg-checkpoint`` of `out` (symbolic links
    resolved, as :func:`pamleg.output.write_output` resolves them): beside the
    output folder, so the output folder keeps its previous complete set while
    a run is under way or interrupted.

    Parameters
    ----------
    out : str or Path
        The output folder (``--out DIR``); need not exist.

    Returns
    -------
    Path
    """
    target = Path(os.path.realpath(out))
    return target.parent / f".{target.name}{CHECKPOINT_SUFFIX}"


class RunFolder:
    """The checkpoint of a run into an output folder: its identity, its finished batches.

    The checkpoint lives in :func:`checkpoint_folder` of `path` while the run
    is under way; :meth:`write_final` puts the complete set in `path` and
    removes it.  A finished set in `path` holds the run's identity and every
    candidate too, so ``--resume`` of a finished run computes nothing.

    Parameters
    ----------
    path : str or Path
        The output folder.
    fingerprint : str
        :func:`run_fingerprint` of the run.
    """

    def __init__(self, path: str | Path, fingerprint: str):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.checkpoint = checkpoint_folder(path)
        self._started = False  # the checkpoint folder holds this run's identity
        self._carried: list[BatchOutcome] = []  # resumed from the output folder itself

    def _identity(self) -> bytes:
        return (json.dumps({"written_by": "pamleg design", "fingerprint": self.fingerprint},
                           indent=1) + "\n").encode()

    @staticmethod
    def clean_stale(path: str | Path) -> None:
        """Remove the temporary files a kill left in a run's folders (none elsewhere).

        The output folder `path` and its checkpoint folder are cleaned, each only
        if pamleg wrote it (it has a valid manifest).

        Parameters
        ----------
        path : str or Path
            The output folder.
        """
        for folder in (Path(path), checkpoint_folder(path)):
            if output_files(folder) is None:
                continue
            for entry in folder.iterdir():
                if _STALE.match(entry.name):
                    entry.unlink(missing_ok=True)

    def begin(self) -> None:
        """Start a new run: the checkpoint folder is replaced by the run's identity alone.

        The output folder is not touched.

        Raises
        ------
        OutputError
            The checkpoint folder cannot be written.
        """
        write_output(self.checkpoint, {RUN_FILE: self._identity()}, command="design")
        self._started = True

    def _source(self) -> tuple[Path, dict[str, str]]:
        """The folder to resume from: the checkpoint of an unfinished run, else the output
        folder (a finished run's set, or the checkpoint of an older pamleg), and its files."""
        for folder in (self.checkpoint, self.path):
            listed = output_files(folder)
            if listed is not None and RUN_FILE in listed and os.path.lexists(folder / RUN_FILE):
                return folder, listed
        raise RunError(f"{self.path}: --resume: no interrupted design run here (no "
                       f"{RUN_FILE}); start one with --out {self.path}")

    def _check_identity(self, folder: Path) -> None:
        """Refuse an identity file that is unreadable, not this layout, or of another run."""
        where = f"{folder / RUN_FILE}: --resume"
        try:
            data = read_user_bytes(folder / RUN_FILE, what="a design run's identity",
                                   limit=RUN_FILE_BYTES)
        except UserFileError as exc:
            raise RunError(f"{where}: {exc.reason}") from None
        try:
            ident = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise RunError(f"{where}: not JSON; the folder is not a design run's (start anew "
                           "without --resume)") from None
        if not isinstance(ident, dict):
            wrong = f"holds {json.dumps(ident)[:40]}"
        elif ident.get("written_by") != "pamleg design":
            wrong = 'has no "written_by": "pamleg design"'
        elif not isinstance(ident.get("fingerprint"), str):
            wrong = 'has no "fingerprint" string'
        else:
            wrong = None
        if wrong is not None:
            raise RunError(f"{where}: {wrong}, so it is not a design run's identity (an object "
                           'with "written_by": "pamleg design" and the run\'s "fingerprint"); '
                           "start anew without --resume")
        if ident["fingerprint"] != self.fingerprint:
            raise RunError(f"{self.path}: --resume: the folder holds a run of another spec, "
                           "base leg, --samples or --seed; give the same ones, or start anew "
                           "without --resume")

    def resume(self) -> list[BatchOutcome]:
        """The batches an earlier run of the same spec, samples and seed finished.

        From the checkpoint folder if a run was interrupted, else from the
        output folder (a finished run: every candidate).  A checkpoint file that
        is damaged, unreadable or not a regular file is skipped: its candidates
        are evaluated again.

        Returns
        -------
        list of BatchOutcome

        Raises
        ------
        RunError
            No design run there; an identity file that cannot be read or is
            not a design run's; a run of another spec, sample count or seed.
        OutputError
            Resumed from the output folder, whose checkpoint folder could not
            be written (checked before any work).
        """
        folder, listed = self._source()
        self._check_identity(folder)
        self.clean_stale(self.path)
        out = []
        for name, digest in sorted(listed.items()):
            if not (_BATCH.match(name) or name == ALL_FILE):
                continue
            try:
                data = read_user_bytes(folder / name, what="a checkpoint file",
                                       limit=CHECKPOINT_FILE_BYTES)
            except UserFileError:
                continue  # missing, not a regular file, too large: evaluated again
            if hashlib.sha256(data).hexdigest() != digest:
                continue  # damaged: its candidates are evaluated again
            try:
                out.append(_from_npz(data))
            except (ValueError, KeyError, OSError, EOFError):
                continue
        if folder == self.checkpoint:
            for extra in folder.iterdir():  # written but never listed: evaluated again
                if _BATCH.match(extra.name) and extra.name not in listed:
                    extra.unlink(missing_ok=True)
            self._started = True
        else:  # the checkpoint starts with them at the first new batch
            check_output_dir(self.checkpoint)  # (before any work: it can be written)
            self._carried = out
        return out

    def add(self, outcome: BatchOutcome) -> None:
        """Write one finished batch into the checkpoint folder.

        Parameters
        ----------
        outcome : BatchOutcome

        Raises
        ------
        OutputError
            The checkpoint folder cannot be written.
        """
        if not self._started:
            self.begin()
            for o in self._carried:
                self._write(o)
            self._carried = []
        self._write(outcome)

    def _write(self, outcome: BatchOutcome) -> None:
        name = f"batch-{outcome.start:09d}-{outcome.stop:09d}.npz"
        add_output_file(self.checkpoint, name, _npz(outcome), command="design")

    def final_files(self, outcome: BatchOutcome) -> dict[str, bytes]:
        """The run's identity and every candidate in one checkpoint, for the final set.

        Parameters
        ----------
        outcome : BatchOutcome
            All candidates (start 0).

        Returns
        -------
        dict of str to bytes
        """
        return {RUN_FILE: self._identity(), ALL_FILE: _npz(outcome)}

    def write_final(self, files: dict[str, bytes], *, leg: str | None = None) -> None:
        """Replace the output folder by the run's complete set, then remove the checkpoint.

        Parameters
        ----------
        files : dict of str to bytes
            The complete set (with :meth:`final_files`).
        leg : str, optional, keyword-only
            Where the base leg came from, for the manifest.

        Raises
        ------
        OutputError
            The output folder cannot be written; the checkpoint is kept, so
            ``--resume`` still finds it.
        """
        write_output(self.path, files, command="design", leg=leg)
        self._remove_checkpoint()

    def _remove_checkpoint(self) -> None:
        """Delete the checkpoint folder (if pamleg wrote it), the identity first and the
        manifest last, so that a kill midway leaves a folder that is no run to resume and
        still only holds files its manifest lists."""
        folder = self.checkpoint
        listed = output_files(folder)
        if listed is None or not folder.is_dir() or folder.is_symlink():
            return
        with contextlib.suppress(OSError):
            for name in (RUN_FILE, *sorted(set(listed) - {RUN_FILE})):
                (folder / name).unlink(missing_ok=True)
            for entry in folder.iterdir():
                if _STALE.match(entry.name):
                    entry.unlink(missing_ok=True)
            (folder / MANIFEST).unlink(missing_ok=True)
            folder.rmdir()


def _first_run(todo: NDArray) -> int:
    """Length of the contiguous run of indices `todo` (ascending) starts with."""
    breaks = np.flatnonzero(np.diff(todo) != 1)
    return int(breaks[0]) + 1 if breaks.size else int(todo.size)


def _ranges(todo: NDArray, size: int) -> list[tuple[int, int]]:
    """Contiguous runs of the indices `todo` cut into pieces of at most `size`."""
    out = []
    if todo.size == 0:
        return out
    starts = np.flatnonzero(np.r_[True, np.diff(todo) != 1])
    ends = np.r_[starts[1:], todo.size]
    for s, e in zip(starts, ends, strict=True):
        a, b = int(todo[s]), int(todo[e - 1]) + 1
        for lo in range(a, b, size):
            out.append((lo, min(lo + size, b)))
    return out


@contextmanager
def _dask_client(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A ``distributed.Client``: on the scheduler at `scheduler`, else on a new local cluster."""
    if scheduler is not None:
        # the address's form and a bounded Dask handshake first: distributed's own
        # connection allocates whatever frame length the peer announces
        try:
            check_scheduler(scheduler, CONNECT_TIMEOUT)
        except SchedulerError as exc:
            raise RunError(f"--scheduler {scheduler}: {exc}") from None
        from distributed import Client

        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise RunError(f"--scheduler {scheduler}: cannot connect: "
                           f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        except Exception as exc:  # noqa: BLE001 - a peer that speaks Dask but is no scheduler
            what = " ".join(str(exc).split())[:200] or type(exc).__name__
            raise RunError(f"--scheduler {scheduler}: not a Dask scheduler, or another dask "
                           f"version ({type(exc).__name__}: {what}); a worker's address? give "
                           "the scheduler's") from None
        try:
            yield client
        finally:
            client.close()
        return
    from distributed import Client, LocalCluster

    # no dashboard; the scheduler's HTTP server (which it starts regardless) on a free
    # loopback port: by default it takes 8787 and warns on stderr when that is in use
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR,
                           worker_dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def _pin_threads() -> None:
    """One thread per worker for NumPy's BLAS: the workers are the parallelism."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _task(spec: DesignSpec, X: NDArray, start: int) -> BatchOutcome:
    """One Dask task: a batch (module level, so that workers import it by name)."""
    return evaluate_batch(spec, X, start)


class _Collector:
    """Finished batches, by candidate, with the running front for the progress line."""

    def __init__(self, spec: DesignSpec, X: NDArray):
        self.spec, self.X = spec, X
        n = X.shape[0]
        self.metrics = np.full((n, len(METRICS)), np.nan)
        self.status = np.full(n, -1, np.int8)
        self.reasons = [""] * n
        self.new = 0
        self._front = np.empty(0, np.intp)

    def add(self, o: BatchOutcome, new: bool = True) -> None:
        if np.any(self.status[o.start:o.stop] >= 0):
            raise AssertionError(f"candidates {o.start}..{o.stop - 1} finished twice")
        self.metrics[o.start:o.stop] = o.metrics
        self.status[o.start:o.stop] = o.status
        self.reasons[o.start:o.stop] = o.reasons
        if new:
            self.new += o.stop - o.start
        # the front of the union is the front of the old front and the new candidates
        rows = np.r_[self._front, np.arange(o.start, o.stop)]
        obj = self._objectives()[rows]
        take = self.feasible(rows)
        self._front = rows[pareto_front(obj, tuple(self.spec.objectives.values()), take)]
        self._front.sort()

    @property
    def done(self) -> int:
        return int(np.sum(self.status >= 0))

    def todo(self) -> NDArray:
        return np.flatnonzero(self.status < 0)

    def feasible(self, rows: NDArray | None = None) -> NDArray:
        m = self.metrics if rows is None else self.metrics[rows]
        st = self.status if rows is None else self.status[rows]
        values = {k: m[:, j] for j, k in enumerate(METRICS)}
        ok = (st == CandidateStatus.EVALUATED) & constraints_met(self.spec, values)
        obj = m[:, [METRICS.index(k) for k in self.spec.objectives]]
        return ok & np.all(np.isfinite(obj), axis=1)

    def _objectives(self) -> NDArray:
        return self.metrics[:, [METRICS.index(k) for k in self.spec.objectives]]

    def front(self) -> NDArray:
        return self._front


def run_design(spec: DesignSpec, samples: int, seed: int, *, scheduler: str | None = None,
               workers: int | None = None, client: Any = None, folder: str | Path | None = None,
               resume: bool = False, progress: Callable[[Progress], None] | None = None,
               batch_seconds: float = BATCH_SECONDS, inline: bool | None = None
               ) -> DesignResult:
    """Evaluate `samples` candidates of `spec` and keep the Pareto front.

    Parameters
    ----------
    spec : DesignSpec
    samples : int
        Number of candidates (the first `samples` Sobol points).
    seed : int
        Seed of the Sobol scrambling.
    scheduler : str, optional, keyword-only
        Address of a running Dask scheduler, ``tcp://HOST:PORT`` only; checked
        by :func:`pamleg.design.scheduler.check_scheduler` (a Dask handshake
        within :data:`CONNECT_TIMEOUT` s) before any work.  Default a new local
        cluster of `workers` processes.
    workers : int, optional, keyword-only
        Local cluster size (default ``os.cpu_count()``).
    client : distributed.Client, optional, keyword-only
        An existing client to run on (then `scheduler` and `workers` are unused).
    folder : str or Path, optional, keyword-only
        The run's output folder: every finished batch is written to its
        checkpoint folder beside it (:func:`checkpoint_folder`); the output
        folder itself is written only by :meth:`RunFolder.write_final`.
    resume : bool, keyword-only
        Continue the run checkpointed for `folder` (same spec, samples, seed).
    progress : callable, optional, keyword-only
        Called with a :class:`Progress` after each batch (and once at the start).
    batch_seconds : float, s, keyword-only
        Target wall time of a task.
    inline : bool, optional, keyword-only
        True: evaluate in this process, no cluster; False: always use Dask;
        default: in this process when the measured work is under
        :data:`INLINE_SECONDS` of one core and no scheduler or client is given.

    Returns
    -------
    DesignResult

    Raises
    ------
    RunError
        A checkpoint of another run, or one that is not a design run's; a
        malformed scheduler address, an unreachable scheduler or a peer there
        that does not speak Dask.
    OutputError
        The checkpoint folder cannot be written.
    """
    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples}")
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if resume and folder is None:
        raise ValueError("resume needs a checkpoint folder")
    with ExitStack() as stack:
        if client is None and scheduler is not None:  # connect first: fail before any work
            client = stack.enter_context(_dask_client(scheduler, workers))
        return _run(spec, samples, seed, client=client, workers=workers, folder=folder,
                    resume=resume, progress=progress, batch_seconds=batch_seconds,
                    inline=inline)


def _run(spec: DesignSpec, samples: int, seed: int, *, client: Any, workers: int,
         folder: str | Path | None, resume: bool, progress: Callable[[Progress], None] | None,
         batch_seconds: float, inline: bool | None) -> DesignResult:
    """:func:`run_design` once connected."""
    t0 = time.perf_counter()
    X = sample_parameters(spec, samples, seed)
    got = _Collector(spec, X)
    store = None if folder is None else RunFolder(folder, run_fingerprint(spec, samples, seed))
    if store is not None:
        if resume:
            for o in store.resume():
                got.add(o, new=False)
        else:
            store.begin()

    last = [0.0]

    def report(force: bool = False) -> None:
        if progress is None:
            return
        now = time.perf_counter() - t0
        if not force and now - last[0] < 0.25 and got.done < samples:
            return
        last[0] = now
        progress(Progress(got.done, samples, now, got.new / now if now > 0 else 0.0,
                          int(got.front().size)))

    def finish(o: BatchOutcome) -> None:
        got.add(o)
        if store is not None:
            store.add(o)
        report()

    report(force=True)
    _evaluate(spec, X, got, finish, client=client, workers=workers, inline=inline,
              batch_seconds=batch_seconds)
    report(force=True)
    return _result(spec, samples, seed, got, time.perf_counter() - t0)


def _evaluate(spec: DesignSpec, X: NDArray, got: _Collector,
              finish: Callable[[BatchOutcome], None], *, client: Any, workers: int,
              inline: bool | None, batch_seconds: float) -> None:
    """Evaluate what `got` lacks: a probe here, then batches here or on Dask."""
    # a probe in this process: warms up compiled kernels, measures the cost per candidate
    todo = got.todo()
    per, size, spent = None, 1, 0.0
    # (bound for a cluster: a short probe, for the batch size only; the cluster does the rest)
    on_cluster = inline is False or (inline is None and client is not None)
    cap = min(_PROBE_MIN, max(1, todo.size // 8)) if on_cluster else _PROBE_MAX
    while todo.size and spent < _PROBE_SECONDS and size <= cap:
        lo = int(todo[0])
        hi = lo + min(size, _first_run(todo))
        o = evaluate_batch(spec, X[lo:hi], lo)
        finish(o)
        if size > 1 or hi - lo == todo.size:  # the first one pays the warm-up
            spent += o.seconds
            per = o.seconds / (hi - lo)
        size *= 2
        todo = got.todo()
    if not todo.size:
        return
    per = batch_seconds if per is None else per
    size = max(1, math.ceil(batch_seconds / max(per, 1e-9)))
    run_inline = inline if inline is not None else (
        client is None and per * todo.size < INLINE_SECONDS)
    if run_inline:
        for lo, hi in _ranges(todo, size):
            finish(evaluate_batch(spec, X[lo:hi], lo))
        return
    _pin_threads()
    if client is not None:
        n = max(1, len(client.scheduler_info().get("workers", {})))
        _on_dask(client, spec, X, _ranges(todo, min(size, _share(todo.size, n))), finish)
        return
    with _dask_client(None, workers) as c:
        _on_dask(c, spec, X, _ranges(todo, min(size, _share(todo.size, workers))), finish)


def _share(n: int, workers: int) -> int:
    """Largest batch that still gives every worker about four tasks."""
    return max(1, math.ceil(n / (4 * workers)))


def _on_dask(client: Any, spec: DesignSpec, X: NDArray, ranges: list[tuple[int, int]],
             finish: Callable[[BatchOutcome], None]) -> None:
    """Run the batches `ranges` on `client`, splitting a batch whose task fails."""
    from distributed import as_completed

    [spec_f] = client.scatter([spec], broadcast=True, hash=False)
    futures = {client.submit(_task, spec_f, X[lo:hi], lo, pure=False): (lo, hi)
               for lo, hi in ranges}
    pending = as_completed(list(futures))
    for fut in pending:
        lo, hi = futures.pop(fut)
        try:
            outcome = fut.result()
        except Exception as exc:  # noqa: BLE001 - a worker lost too often, or a crash
            if hi - lo > 1:  # find the candidate: one task each
                for i in range(lo, hi):
                    f = client.submit(_task, spec_f, X[i:i + 1], i, pure=False)
                    futures[f] = (i, i + 1)
                    pending.add(f)
                continue
            outcome = _failed(spec, lo, exc)
        finish(outcome)


def _failed(spec: DesignSpec, index: int, exc: BaseException) -> BatchOutcome:
    return BatchOutcome(index, np.full((1, len(METRICS)), np.nan),
                        np.array([CandidateStatus.FAILED], np.int8),
                        (f"its task failed on the cluster: {failure_reason(exc)}",), 0.0)


def _result(spec: DesignSpec, samples: int, seed: int, got: _Collector, seconds: float
            ) -> DesignResult:
    feasible = got.feasible()
    front = got.front()
    obj = got.metrics[:, [METRICS.index(k) for k in spec.objectives]]
    best = best_index(obj, tuple(spec.objectives.values()), front)
    return DesignResult(spec=spec, samples=samples, seed=seed, params=got.X,
                        metrics=got.metrics, metric_names=METRICS, status=got.status,
                        reasons=tuple(got.reasons), feasible=feasible, pareto=front, best=best,
                        seconds=seconds)


def all_candidates(result: DesignResult) -> BatchOutcome:
    """Every candidate of `result` as one batch (the final checkpoint).

    Parameters
    ----------
    result : DesignResult

    Returns
    -------
    BatchOutcome
    """
    return BatchOutcome(0, result.metrics, result.status, result.reasons, result.seconds)
