"""``pamleg reproduce`` through the real command (subprocess) and in-process."""

from __future__ import annotations

import csv
import json
import os
import re

import pytest

from pamleg.io.artifacts import Claim
from pamleg.report import figures as figures_mod
from pamleg.report import writer as writer_mod


@pytest.fixture(scope="module")
def run_once(tmp_path_factory, run_pamleg):
    """One full-resolution run of the installed command on the reference leg."""
    out = tmp_path_factory.mktemp("cli") / "pamleg-out"
    return run_pamleg("reproduce", "--out", out), out


@pytest.mark.slow
def test_reproduce_writes_everything(run_once):
    proc, out = run_once
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no progress bar when stderr is not a terminal
    assert f"to {out}/" in proc.stdout and "claims:" in proc.stdout
    # each verdict counted apart ("consistent by construction" apart from agreement),
    # adding up to the rows
    text = " ".join(proc.stdout.split())
    m = re.search(r"claims: (\d+) agree, (\d+) disagree, (\d+) existence only, (\d+) "
                  r"depends? on the convention, (\d+) consistent by construction, (\d+) "
                  r"cannot be checked, (\d+) findings? beyond the paper", text)
    assert m, proc.stdout
    with open(out / "claims.csv", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert sum(map(int, m.groups())) == len(table)
    assert int(m[5]) == sum(r["verdict"] == "consistent by construction" for r in table) > 0
    names = {p.name for p in out.iterdir()}
    for stem in ("fig02_centroid_path", "fig03_joint_angles", "fig06_stiffness_pressure",
                 "fig08_knee_sweeps", "fig09_hip_sweeps", "fig10_ratio_sweeps",
                 "fig11_landing_postures", "fig12_landing_ellipses"):
        assert {f"{stem}.png", f"{stem}.svg", f"{stem}.csv"} <= names
    assert {"table1.csv", "report.html"} <= names
    assert all(p.stat().st_size > 0 for p in out.iterdir())


@pytest.mark.slow
def test_default_output_folder(tmp_path, run_main, monkeypatch):
    """Without --out the report goes to ./pamleg-out (in-process, a light build: one paper
    figure, coarse grids, no simulated jumps)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(figures_mod, "BUILDERS", ("_fig11_landing_postures",))
    real = writer_mod.compute  # reproduce passes its own grids: these replace them
    monkeypatch.setattr(writer_mod, "compute",
                        lambda leg, **kw: real(leg, n_values=11, n_grid=101))
    monkeypatch.setattr(writer_mod, "_dynamics_parts", lambda leg, takeoff: ([], None, "stubbed"))
    res = run_main("reproduce", "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["out"] == "pamleg-out"
    assert "report.html" in summary["files"] and "fig11_landing_postures.png" in summary["files"]
    assert list(summary["claims"]) == ["agree", "disagree", "existence_only", "by_convention",
                                       "by_construction", "cannot_check", "finding"]
    assert (tmp_path / "pamleg-out" / "report.html").is_file()
    rows = (tmp_path / "pamleg-out" / "claims.csv").read_text("utf-8").splitlines()
    assert sum(summary["claims"].values()) == len(rows) - 1
    assert summary["claims"]["by_construction"] > 0


@pytest.mark.parametrize("json_flag", [False, True])
def test_claim_counts_by_verdict(tmp_path, run_main, monkeypatch, json_flag):
    """Each verdict is counted apart; by construction is not agreement."""
    rows = (Claim("t", "p", "c", True, "n"), Claim("t", "p", "c", True, "n", True),
            Claim("t", "p", "c", True, "n", True), Claim("t", "p", "c", False, "n"),
            Claim("t", "p", "c", None, "n"))

    def fake(leg, out, progress=False):
        return writer_mod.ReproduceResult(out, (), rows, None)

    monkeypatch.setattr(writer_mod, "reproduce", fake)
    res = run_main("reproduce", "--out", tmp_path / "o", *(["--json"] if json_flag else []))
    assert res.returncode == 0, res.stderr
    if json_flag:
        assert json.loads(res.stdout)["claims"] == {
            "agree": 1, "disagree": 1, "existence_only": 0, "by_convention": 0,
            "by_construction": 2, "cannot_check": 1, "finding": 0}
    else:
        assert ("claims: 1 agree, 1 disagree, 0 existence only, 0 depend on the convention, "
                "2 consistent by construction, 1 cannot be checked, 0 findings beyond the "
                "paper") in " ".join(res.stdout.split())


def test_unwritable_output_folder_exits_2_before_any_work(tmp_path, run_pamleg):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    # The leg does not exist either: the folder is checked first, so that is the error.
    proc = run_pamleg("reproduce", "--leg", tmp_path / "missing.toml", "--out", blocker / "out")
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "cannot write to output folder" in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "missing.toml").exists()


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="root can write into a read-only folder")
def test_read_only_output_folder(tmp_path, run_main):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        res = run_main("reproduce", "--out", ro)
    finally:
        ro.chmod(0o700)
    assert res.returncode == 2 and "cannot write to output folder" in res.stderr
    assert list(ro.iterdir()) == []


def test_bad_leg_exits_2(tmp_path, run_main):
    res = run_main("reproduce", "--leg", tmp_path / "missing.toml", "--out", tmp_path / "o")
    assert res.returncode == 2
    assert "missing.toml" in res.stderr and res.stderr.count("\n") == 1


def test_leg_without_landing_table_exits_2(tmp_path, run_main, reference_leg_dict,
                                           write_leg):
    del reference_leg_dict["landing"]
    res = run_main("reproduce", "--leg", write_leg(reference_leg_dict), "--out", tmp_path / "o")
    assert res.returncode == 2
    assert "[landing]: table is missing" in res.stderr
    assert not (tmp_path / "o").exists()  # no empty folder either
