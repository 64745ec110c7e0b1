"""Output folders, interruption and a full disk: a run's output
folder holds the previous complete set or the new complete set, never a mix, never a
temporary file; a folder holding files pamleg did not write is refused.

Unit tests drive :func:`pamleg.io.output.write_output` with fault injection (the k-th file
write raising ``OSError(ENOSPC)`` or ``KeyboardInterrupt``); CLI tests run ``main``
in-process with a light build; one subprocess test sends SIGTERM / SIGINT to a running
``pamleg reproduce`` during its write phase.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pamleg
from pamleg.io import output
from pamleg.io.output import (
    MANIFEST,
    OutputError,
    check_output_dir,
    write_output,
)
from pamleg.report import figures as figures_mod
from pamleg.report import writer as writer_mod

OLD = {"report.html": b"old report", "fig02.png": b"old png" * 100, "gap.csv": b"old gap"}
NEW = {"report.html": b"new report", "fig02.png": b"new png" * 200}


def _listing(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def _assert_one_complete_set(folder: Path, *sets: dict[str, bytes]) -> dict[str, bytes]:
    """`folder` is exactly one of `sets` plus its manifest, which lists it (sha256 included);
    no staging or set-aside sibling is left beside it."""
    here = _listing(folder)
    manifest = json.loads(here.pop(MANIFEST))
    assert here in sets, sorted(here)
    assert set(manifest["files"]) == set(here)
    for name, entry in manifest["files"].items():
        assert entry == {"bytes": len(here[name]),
                         "sha256": hashlib.sha256(here[name]).hexdigest()}
    assert _siblings(folder) == []
    return here


def _siblings(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}"))


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", ""])
    proc.wait()
    return proc.pid


@pytest.fixture
def previous(tmp_path):
    """An output folder holding a complete previous set."""
    out = tmp_path / "out"
    write_output(out, OLD, command="test", leg="A")
    return out


def _fail_at(monkeypatch, k: int, exc: BaseException) -> None:
    """Make the k-th file write (0-based; the manifest is the last) raise `exc`."""
    real, calls = output._write_file, {"n": 0}

    def flaky(folder, name, content):
        calls["n"] += 1
        if calls["n"] == k + 1:
            if name:  # leave a half-written file behind, as a real failure would
                (folder / name).write_bytes(content[: len(content) // 2])
            raise exc
        real(folder, name, content)

    monkeypatch.setattr(output, "_write_file", flaky)


# ------------------------------------------------------------------- the swap itself


def test_new_folder_gets_the_set_and_a_manifest(tmp_path):
    out = tmp_path / "deep" / "out"
    written = write_output(out, NEW, command="reproduce", leg="leg.toml")
    assert written == [out / n for n in NEW]
    _assert_one_complete_set(out, NEW)
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["command"] == "reproduce" and manifest["leg"] == "leg.toml"
    assert manifest["written_by"] == "pamleg" and manifest["pamleg_version"]
    assert manifest["time"].endswith("+00:00")


def test_files_a_run_does_not_write_are_not_left_behind(previous):
    """A leg without [body] left the previous run's plan_torque_gap.* beside
    the new report as if current."""
    write_output(previous, NEW, command="test")
    _assert_one_complete_set(previous, NEW)
    assert not (previous / "gap.csv").exists()


def test_the_folder_keeps_its_mode_and_files_get_the_umask_mode(previous):
    previous.chmod(0o750)
    write_output(previous, NEW, command="test")
    assert previous.stat().st_mode & 0o777 == 0o750
    mask = os.umask(0o022)
    os.umask(mask)
    assert (previous / "report.html").stat().st_mode & 0o777 == 0o666 & ~mask


def test_an_empty_existing_folder_is_fine(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    write_output(out, NEW, command="test")
    _assert_one_complete_set(out, NEW)


def test_rename_fallback_without_renameat2(previous, monkeypatch):
    def no_exchange(a, b):
        raise OSError(errno.EINVAL, os.strerror(errno.EINVAL))

    monkeypatch.setattr(output, "_exchange", no_exchange)
    write_output(previous, NEW, command="test")
    _assert_one_complete_set(previous, NEW)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="renameat2 is Linux")
def test_exchange_swaps_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    (b / "y").write_text("b")
    output._exchange(a, b)
    assert [p.name for p in a.iterdir()] == ["y"] and [p.name for p in b.iterdir()] == ["x"]


# ------------------------------------------------------------------- faults


@pytest.mark.parametrize("k", [0, 1, 2, 3])  # the 4th write is the manifest
def test_full_disk_at_the_kth_file_keeps_the_previous_set(previous, monkeypatch, k):
    """A full disk (ENOSPC) printed a traceback and left 25 of 42 files."""
    _fail_at(monkeypatch, k, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    with pytest.raises(OutputError) as info:
        write_output(previous, {**NEW, "more.csv": b"x"}, command="test")
    assert str(info.value) == (f"cannot write to output folder {str(previous)!r}: "
                               "No space left on device")
    _assert_one_complete_set(previous, OLD)


def test_a_failed_run_leaves_no_folder(tmp_path, monkeypatch):
    """A failed run left an empty folder (and now: no empty parents either)."""
    _fail_at(monkeypatch, 1, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    with pytest.raises(OutputError):
        write_output(tmp_path / "deep" / "out", NEW, command="test")
    assert list(tmp_path.iterdir()) == []


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(point=st.sampled_from(["write", "fsync", "swap", "after-swap"]),
       k=st.integers(0, 3))
def test_keyboard_interrupt_at_random_points_leaves_one_complete_set(tmp_path_factory,
                                                                      point, k):
    out = tmp_path_factory.mktemp("ki") / "out"
    write_output(out, OLD, command="test")
    mp = pytest.MonkeyPatch()
    try:
        if point == "write":
            k %= len(NEW) + 1  # the files, then the manifest
            _fail_at(mp, k, KeyboardInterrupt())
        elif point == "fsync":
            real_fsync, calls = output._fsync_dir, {"n": 0}

            def fsync(folder):
                calls["n"] += 1
                if calls["n"] == 1 + k % 2:  # the staging folder's, or the parent's
                    raise KeyboardInterrupt
                real_fsync(folder)

            mp.setattr(output, "_fsync_dir", fsync)
        else:
            real_swap = output._swap

            def swap(staging, target):
                if point == "after-swap":
                    real_swap(staging, target)
                raise KeyboardInterrupt

            mp.setattr(output, "_swap", swap)
        with pytest.raises(KeyboardInterrupt):
            write_output(out, NEW, command="test")
    finally:
        mp.undo()
    got = _assert_one_complete_set(out, OLD, NEW)
    swapped = point == "after-swap" or (point == "fsync" and k % 2 == 1)
    assert got == (NEW if swapped else OLD)


def test_signals_are_deferred_during_the_swap():
    # Python's own handler, whatever an earlier in-process command run left (a run that
    # ends its process leaves SIGINT ignored)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    reached = False
    try:
        with pytest.raises(KeyboardInterrupt):
            with output._signals_deferred():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
                reached = True
        assert reached
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


# ------------------------------------------------------------------- refusals, recovery


def test_a_folder_with_files_pamleg_did_not_write_is_refused(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError, match=r"holds files pamleg did not write"):
        check_output_dir(out)
    with pytest.raises(OutputError):
        write_output(out, NEW, command="test")
    assert _listing(out) == {"thesis.tex": b"precious"}


def test_a_file_added_to_a_pamleg_folder_is_refused(previous):
    (previous / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"holds 'notes.txt', which pamleg did not write"):
        write_output(previous, NEW, command="test")
    assert (previous / "notes.txt").read_text() == "mine"
    assert (previous / "report.html").read_bytes() == OLD["report.html"]


def test_a_file_appearing_during_the_run_is_refused_at_the_swap(previous, monkeypatch):
    real = output._write_file

    def write(folder, name, content):
        real(folder, name, content)
        (previous / "late.txt").write_text("mine")

    monkeypatch.setattr(output, "_write_file", write)
    with pytest.raises(OutputError, match="late.txt"):
        write_output(previous, NEW, command="test")
    assert (previous / "late.txt").exists() and _siblings(previous) == []


@pytest.mark.parametrize(("path", "why"), [
    ("", "the name is empty"),
    (".", r"is \(or holds\) the current folder"),
])
def test_bad_folder_names(path, why):
    with pytest.raises(OutputError, match=why):
        check_output_dir(path)


def test_a_file_is_not_a_folder(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output_dir(f)
    with pytest.raises(OutputError, match="Not a directory"):
        check_output_dir(f / "sub")


def test_the_check_creates_nothing(tmp_path):
    assert check_output_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []


def test_stale_staging_of_a_killed_run_is_cleaned(previous):
    dead = _dead_pid()
    stale = previous.parent / f".out.pamleg-staging-{dead}-abc"
    stale.mkdir()
    (stale / "report.html").write_bytes(b"half")
    live = previous.parent / f".out.pamleg-staging-{os.getpid()}-abc"  # a run in progress
    live.mkdir()
    check_output_dir(previous)
    assert not stale.exists() and live.exists()
    assert _listing(previous).keys() == {*OLD, MANIFEST}


def test_a_set_moved_aside_by_a_killed_fallback_is_put_back(previous):
    """The fallback renames DIR aside, then staging in; killed between the two, the next
    run restores the previous set."""
    aside = previous.parent / f".out.pamleg-old-{_dead_pid()}-abc"
    previous.rename(aside)
    check_output_dir(previous)
    _assert_one_complete_set(previous, OLD)


# ------------------------------------------------------------------- the CLI, in-process


@pytest.fixture(scope="module")
def coarse():
    """The studies of the reference leg on coarse grids, computed once for this module."""
    return writer_mod.compute(pamleg.reference_leg(), n_values=11, n_grid=101)


@pytest.fixture(scope="module")
def real_muscle():
    """The section "A real DMSP-10" (its numbers, without its figures), once for this module."""
    return writer_mod.real_muscle_parts()[1]


@pytest.fixture
def light(monkeypatch, coarse, real_muscle):
    """A light ``reproduce`` (the writer is under test, not the figures): no figures, no
    simulated jumps, the coarse studies; it still writes table1.csv, claims.csv,
    real_muscle.json and report.html."""
    monkeypatch.setattr(figures_mod, "BUILDERS", ())
    monkeypatch.setattr(writer_mod, "_beyond_parts", lambda leg: ([], []))
    monkeypatch.setattr(writer_mod, "_plan_parts", lambda leg: ([], [], None))
    monkeypatch.setattr(writer_mod, "_dynamics_parts", lambda leg, takeoff: ([], None, "stubbed"))
    monkeypatch.setattr(writer_mod, "real_muscle_parts",
                        lambda reference_takeoff=None: ([], real_muscle))
    monkeypatch.setattr(writer_mod, "compute", lambda leg, **kw: coarse)


def test_cli_full_disk_is_one_line_and_keeps_the_previous_set(previous, light, monkeypatch,
                                                               run_main):
    _fail_at(monkeypatch, 2, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    res = run_main("reproduce", "--out", previous)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr == (f"pamleg: error: cannot write to output folder {str(previous)!r}: "
                          "No space left on device\n")
    _assert_one_complete_set(previous, OLD)


def test_cli_ctrl_c_is_one_line_exit_130(previous, light, monkeypatch, run_main):
    """Ctrl-C during reproduce printed a 57-line KeyboardInterrupt traceback."""
    _fail_at(monkeypatch, 3, KeyboardInterrupt())
    res = run_main("reproduce", "--out", previous)
    assert (res.returncode, res.stderr) == (130, "pamleg: interrupted\n")
    _assert_one_complete_set(previous, OLD)


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_cli_signal_is_one_line_and_keeps_the_previous_set(previous, light, monkeypatch,
                                                           run_main, signum, status):
    real = output._write_file

    def write(folder, name, content):
        real(folder, name, content)
        os.kill(os.getpid(), signum)  # a real signal: main's handler (or Python's) raises

    monkeypatch.setattr(output, "_write_file", write)
    before = signal.getsignal(signal.SIGTERM)
    res = run_main("reproduce", "--out", previous)
    assert (res.returncode, res.stderr) == (status, "pamleg: interrupted\n")
    assert signal.getsignal(signal.SIGTERM) is before  # main put the handler back
    _assert_one_complete_set(previous, OLD)


def test_cli_refuses_before_loading_the_leg(tmp_path, run_main):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.csv").write_text("1,2")
    for argv in (("--out", ""), ("--out", mine), ("--out", mine / "data.csv")):
        res = run_main("reproduce", "--leg", tmp_path / "missing.toml", *argv)
        assert res.returncode == 2 and res.stdout == "" and res.stderr.count("\n") == 1
        assert "missing.toml" not in res.stderr, res.stderr
    assert "is a file, not a folder" in res.stderr


def test_cli_realisable_replaces_a_set_another_command_wrote(previous, run_main):
    out = previous
    res = run_main("realisable", "--leg", "antagonistic", "--knee-deg", "-70", "--hip-deg",
                   "30", "--scale", "0.116", "--out", out)
    assert res.returncode == 0, res.stderr
    assert sorted(os.listdir(out)) == [MANIFEST, "realisable.csv", "realisable.png",
                                      "realisable.svg"]
    assert json.loads((out / MANIFEST).read_text())["command"] == "realisable"


# ------------------------------------------------------------------- a real process

_LIGHT_RUN = textwrap.dedent("""
    import sys
    from pamleg.report import figures, writer
    figures.BUILDERS = ()
    writer._beyond_parts = lambda leg: ([], [])
    writer._plan_parts = lambda leg: ([], [], None)
    writer._dynamics_parts = lambda leg, takeoff: ([], None, "stubbed")
    real_muscle = writer.real_muscle_parts
    writer.real_muscle_parts = lambda reference_takeoff=None: ([], real_muscle()[1])
    compute = writer.compute  # reproduce passes its own grids: these replace them
    writer.compute = lambda leg, **kw: compute(leg, n_values=11, n_grid=101)
    from pamleg.cli import main
    sys.exit(main(sys.argv[1:]))
""")

PAUSE = 0.2  # s per file in the write phase (PAMLEG_TEST_WRITE_PAUSE): 4 files, 0.8 s


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_sigterm_during_reproduce_leaves_one_complete_set(tmp_path, seed):
    """SIGTERM during the write phase left 6-7 of 42 files, no report.html and half-written
    temporary files; here the folder is the previous set (or the new one), whole."""
    out = tmp_path / "out"
    write_output(out, OLD, command="test", leg="leg A")
    env = {**os.environ, output.PAUSE_ENV: str(PAUSE), "PAMLEG_NO_NUMBA": "1"}
    proc = subprocess.Popen([sys.executable, "-c", _LIGHT_RUN, "reproduce", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 300
        while not any(".pamleg-staging-" in n for n in _siblings(out)):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.005)
        delay = random.Random(seed).uniform(0, 3 * PAUSE)  # inside the write phase
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert (proc.returncode, stderr, stdout) == (143, "pamleg: interrupted\n", ""), \
        f"signal after {delay:.3f} s"
    _assert_one_complete_set(out, OLD)
    assert not [p for p in out.iterdir() if p.name.startswith(".") and p.name != MANIFEST]
