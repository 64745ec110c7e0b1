"""Every command with ``--out DIR`` checks the folder before any work, and prints its result
only once the folder is written: an unwritable folder or a full disk is one line on stderr,
exit 2, and nothing on stdout."""

from __future__ import annotations

import errno
import os
import subprocess
from pathlib import Path

import pytest

from conftest import DMSP10_MAP, SMALL_DESIGN_SPEC
from pamleg.io import output

#: A folder whose parent takes no new folder, whatever the permission bits say (root included).
UNWRITABLE = "/proc/pamleg-out"

SPEC = SMALL_DESIGN_SPEC

ELLIPSE = ["--a", "0.15", "--b", "0.09", "--theta-e-deg", "90"]


def _argv(command: str, tmp_path: Path) -> list[str]:
    """A valid run of `command` (without --out)."""
    if command == "design":
        spec = tmp_path / "spec.toml"
        spec.write_text(SPEC, encoding="utf-8")
        return ["design", str(spec), "--samples", "4", "--workers", "1"]
    return {
        "simulate": ["simulate"],
        "landing-study": ["landing-study", "--theta-e-deg", "90", "--ratios", "1",
                          "--controllers", "impedance"],
        "realisable": ["realisable", "--knee-deg", "-60", "--hip-deg", "30"],
        "plan": ["plan", *ELLIPSE],
        "fit-pam": ["fit-pam", str(DMSP10_MAP), "--law", "chou"],
        "reproduce": ["reproduce"],
    }[command]


#: Each command's work, replaced in-process by a function that fails the test if called.
WORK = {
    "simulate": ("pamleg.cli.simulate_cmd", "simulate_jump"),
    "landing-study": ("pamleg.cli.landing_cmd", "landing_study"),
    "realisable": ("pamleg.cli.realisable_cmd", "_realisable"),
    "plan": ("pamleg.cli.plan_cmd", "_plan"),
    "fit-pam": ("pamleg.cli.fitpam_cmd", "fit_law"),
    "reproduce": ("pamleg.report.writer", "reproduce"),
    "design": ("pamleg.cli.design_cmd", "run_design"),
}

needs_proc = pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc (Linux)")


def _one_line(r, *needles: str) -> None:
    lines = r.stderr.splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and lines[0].startswith("pamleg: error:"), r.stderr
    assert r.stdout == "", r.stdout[:500]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@needs_proc
@pytest.mark.parametrize("command", list(WORK))
def test_an_unwritable_folder_is_refused_before_any_work(run_main, monkeypatch, tmp_path,
                                                         command):
    import importlib

    module, name = WORK[command]

    def work(*args, **kwargs):
        raise AssertionError(f"{command} started its work before checking --out")

    monkeypatch.setattr(importlib.import_module(module), name, work)
    r = run_main(*_argv(command, tmp_path), "--out", UNWRITABLE)
    _one_line(r, UNWRITABLE, "cannot write to output folder")
    assert not os.path.lexists(UNWRITABLE)


@needs_proc
@pytest.mark.parametrize("command", list(WORK))
def test_an_unwritable_folder_through_the_installed_command(run_pamleg, tmp_path, command):
    _one_line(run_pamleg(*_argv(command, tmp_path), "--out", UNWRITABLE), UNWRITABLE)


def _disk_full_at_first_file(monkeypatch) -> None:
    def full(folder, name, content):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(output, "_write_file", full)


@pytest.mark.slow
@pytest.mark.parametrize("command", ["plan", "realisable", "simulate", "fit-pam"])
def test_a_disk_that_fills_during_the_run_leaves_stdout_empty(run_main, monkeypatch, tmp_path,
                                                              command):
    """The check passes, the work runs, the write fails: the result is not printed."""
    _disk_full_at_first_file(monkeypatch)
    out = tmp_path / "out"
    for extra in ([], ["--json"]):
        r = run_main(*_argv(command, tmp_path), *extra, "--out", out)
        _one_line(r, "No space left on device")
        assert not out.exists() and [p.name for p in tmp_path.iterdir()
                                     if p.name != "spec.toml"] == []


def test_the_result_is_printed_once_the_folder_is_written(run_main, tmp_path):
    out = tmp_path / "out"
    r = run_main(*_argv("plan", tmp_path), "--json", "--out", out)
    assert r.returncode == 0 and r.stdout.count("\n") == 1 and r.stdout.startswith("{")
    assert (out / "plan.csv").is_file()


@pytest.fixture
def full_tmpfs(tmp_path):
    """A 64 KiB tmpfs filled to the last block (root only; skipped elsewhere)."""
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                              capture_output=True, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired):
        pytest.skip("cannot run mount")
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        fd = os.open(mnt / "fill", os.O_WRONLY | os.O_CREAT)
        try:
            while True:
                os.write(fd, b"\0" * 4096)
        except OSError as exc:
            if exc.errno != errno.ENOSPC:
                raise
        finally:
            os.close(fd)
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True, timeout=60, check=False)


def test_a_full_disk_is_refused_before_any_work(run_pamleg, full_tmpfs):
    out = full_tmpfs / "out"
    r = run_pamleg("plan", *ELLIPSE, "--out", out)
    _one_line(r, "No space left on device")
    assert sorted(p.name for p in full_tmpfs.iterdir()) == ["fill"]
