"""``pamleg design`` through the command line: the JSON contract, --out, --resume, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pamleg.cli import main

#: The smallest spec a design needs (a contract), as in tests/io/test_designspec.py.
SMALLEST = '''base = "biarticular"
[vary]
"segments.l1" = [0.22, 0.28]
"muscle.bi.l0" = [0.30, 0.45]          # muscle by name
"muscle.bi.insertion.at" = [[0.02, 0.02], [0.06, 0.06]]   # per component: [mins], [maxs]
[constraints]
muscles_ok = true                       # every muscle `ok` over the take-off
[objectives]                            # "max" or "min"
realised_fraction = "max"               # also: torque_fraction, error_mean, peak_pressure
peak_pressure = "min"
'''

#: A cheap spec: the paper-layout reference leg (no [[muscle]] path search per candidate).
CHEAP = '''base = "reference"
[vary]
"knee.t2" = [0.035, 0.05]
"hip.t4" = [0.06, 0.075]
"knee.l0" = [0.2262, 0.235]
"hip.l0" = [0.1532, 0.17]
[plan]
a = 0.15
b = 0.09
theta_e_deg = 90
[objectives]
peak_pressure = "min"
error_mean = "min"
'''


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _spec(tmp_path, text=SMALLEST, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_the_command_reads_its_base_leg_once(tmp_path, capsys, monkeypatch):
    """The run and the base leg's own score share one read of the base leg."""
    import pamleg.design.fastlegs as fastlegs

    read = []
    real = fastlegs.leg_from_dict

    def counting(data, source, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        read.append(source)
        return real(data, source, *args, **kwargs)

    monkeypatch.setattr(fastlegs, "leg_from_dict", counting)
    code, out, err = _run(["design", _spec(tmp_path), "--samples", "8", "--seed", "2",
                           "--workers", "1", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["base"]["params"]  # the base leg was scored
    assert read == ["<biarticular leg>"]


def test_the_json_contract_on_the_smallest_spec(tmp_path, capsys):
    code, out, err = _run(["design", _spec(tmp_path), "--samples", "16", "--seed", "2",
                           "--workers", "1", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    for key in ("evaluated", "feasible", "pareto", "best", "seconds", "rate"):
        assert key in d
    assert d["samples"] == 16 and d["evaluated"] + d["refused"] + d["failed"] == 16
    assert d["evaluated"] >= d["feasible"] >= len(d["pareto"])
    names = ["segments.l1", "muscle.bi.l0", "muscle.bi.insertion.at[0]",
             "muscle.bi.insertion.at[1]"]
    for m in d["pareto"]:
        assert list(m["params"]) == names
        assert list(m["objectives"]) == ["realised_fraction", "peak_pressure"]
    if d["pareto"]:
        assert d["best"]["index"] in [m["index"] for m in d["pareto"]]
    assert d["rate"] > 0 and d["seconds"] > 0
    # refused candidates say why, with the leg reader's line
    assert all(f["reason"].startswith(f"<candidate {f['index']}>: ") for f in d["failures"])
    assert d["base"]["params"]["segments.l1"] == 0.25


#: A spec on the bi-articular leg, most candidates feasible.
SPRINGS = '''base = "biarticular"
[vary]
"spring.knee.k" = [0.0, 1.0]
"spring.hip.k" = [0.0, 1.0]
"muscle.bi.insertion.at" = [[0.035, 0.012], [0.040, 0.016]]
[objectives]
realised_fraction = "max"
peak_pressure = "min"
'''


def test_out_writes_candidates_front_and_checkpoint(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = _run(["design", _spec(tmp_path, SPRINGS), "--samples", "32", "--workers",
                         "1", "--out", str(out)], capsys)
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    figures = {f"design_{f}.{x}" for f in ("front", "parameters", "best_leg")
               for x in ("png", "svg", "csv")}
    assert {"design.json", "design-run.json", "candidates.npz", "candidates.parquet",
            "candidates.csv", "refused.csv", "front.csv", "best_leg.toml"} | figures <= names
    d = json.loads((out / "design.json").read_text())
    assert d["evaluated"] == 32
    legs = sorted(out.glob("leg_*.toml"))
    assert [int(p.stem[4:]) for p in legs] == [m["index"] for m in d["pareto"]]
    # a front member's leg file is a leg for --leg, and scores what the front says
    import pyarrow.parquet as pq

    table = pq.read_table(out / "candidates.parquet").to_pydict()
    assert table["index"] == list(range(32))
    best = d["best"]["index"]
    code, text, err = _run(["plan", "--leg", str(out / "best_leg.toml"), "--a", "0.15",
                            "--b", "0.09", "--theta-e-deg", "90", "--json"], capsys)
    assert code == 0, err
    plan = json.loads(text)
    peak = max(max(v) for v in plan["pressures"].values())
    assert peak == pytest.approx(d["best"]["objectives"]["peak_pressure"], rel=1e-12)
    assert table["peak_pressure (Pa)"][best] == pytest.approx(peak, rel=1e-12)
    # the same command again replaces the set; --resume of a finished run computes nothing
    code, text, err = _run(["design", _spec(tmp_path, SPRINGS), "--samples", "32", "--workers",
                            "1", "--out", str(out), "--resume", "--json"], capsys)
    assert code == 0, err
    again = json.loads(text)
    for key in ("evaluated", "feasible", "pareto", "best"):
        assert again[key] == d[key]


def _without_timing(d):
    return {k: v for k, v in d.items() if k not in ("seconds", "rate", "ran_on")}


@pytest.mark.slow
def test_interrupted_by_sigint_and_resumed_gives_the_same_result(tmp_path):
    """A complete set in DIR survives an interrupted run into DIR byte for byte (the
    checkpoint is beside it), and --resume then completes as an uninterrupted run."""
    from pamleg.design.checkpoint import checkpoint_folder

    spec = _spec(tmp_path, CHEAP)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    pamleg = [str(Path(sys.executable).parent / "pamleg")]
    full = subprocess.run([*pamleg, "design", spec, "--samples", "1024", "--workers", "1",
                           "--json"], capture_output=True, text=True, env=env, timeout=600)
    assert full.returncode == 0, full.stderr
    out = tmp_path / "out"
    first = subprocess.run([*pamleg, "design", spec, "--samples", "8", "--workers", "1",
                            "--out", str(out)], capture_output=True, text=True, env=env,
                           timeout=600)
    assert first.returncode == 0, first.stderr
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    checkpoint = checkpoint_folder(out)
    assert not checkpoint.exists()
    proc = subprocess.Popen([*pamleg, "design", spec, "--samples", "1024", "--workers", "1",
                             "--out", str(out), "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(checkpoint.glob("batch-*.npz"))) >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    assert stdout == "" and "Traceback" not in stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the previous set
    kept = len(list(checkpoint.glob("batch-*.npz")))
    assert kept >= 2
    resumed = subprocess.run([*pamleg, "design", spec, "--samples", "1024", "--workers", "1",
                              "--out", str(out), "--resume", "--json"], capture_output=True,
                             text=True, env=env, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert _without_timing(json.loads(resumed.stdout)) == _without_timing(json.loads(full.stdout))
    z = np.load(out / "candidates.npz")
    assert z["status"].shape == (1024,) and np.all(z["status"] == 0)
    assert not checkpoint.exists(), "the checkpoint goes once the complete set is in place"


@pytest.mark.parametrize("body, where", [
    ('base = "biarticular"\n[vary]\n"segments.l9" = [0.2, 0.3]\n[objectives]\n'
     'peak_pressure = "min"\n', '[vary] "segments.l9"'),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.3, 0.2]\n[objectives]\n'
     'peak_pressure = "min"\n', "empty range"),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.2, 0.3]\n[objectives]\n'
     'peak_pressure = "up"\n', "[objectives] peak_pressure"),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.2, 0.3]\n[constraints]\n'
     'wobbly = true\n[objectives]\npeak_pressure = "min"\n', "[constraints] wobbly"),
    ('base = "biarticular"\nsurprise = 1\n', "surprise: unknown key"),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.2, 0.3]\n[plan]\na = 0.1\n'
     '[objectives]\npeak_pressure = "min"\n', "[plan] b"),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.2, 0.3]\n[constraints]\n'
     'knee_stiffness = [9, 3]\n[objectives]\npeak_pressure = "min"\n',
     "[constraints] knee_stiffness"),
    ('base = "biarticular"\n[vary]\n"segments.l1" = [0.2, 0.3]\n[landing]\n'
     'ratios = [0.5]\n[objectives]\npeak_pressure = "min"\n', "[landing] ratios"),
])
def test_a_bad_spec_is_one_line(tmp_path, capsys, body, where):
    code, out, err = _run(["design", _spec(tmp_path, body), "--samples", "4", "--json"], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and where in err, err


def test_a_constraint_the_base_leg_cannot_give_is_refused(tmp_path, capsys):
    text = (Path(__file__).parents[2] / "src/pamleg/data/biarticular_leg.toml").read_text()
    body_less = text.replace("[body]", "[nobody]").replace("mass = 3.0", "").replace(
        "gravity = 9.81", "")
    body_less = body_less.split("[nobody]")[0]
    # without [body] the take-off cannot plan the whole-body centre of mass: plan the hip
    body_less = body_less.replace('centroid = "com"', 'centroid = "hip"')
    (tmp_path / "leg.toml").write_text(body_less)
    spec = _spec(tmp_path, 'base = "leg.toml"\n[vary]\n"segments.l1" = [0.2, 0.3]\n'
                           '[objectives]\ntorque_fraction = "max"\n')
    code, out, err = _run(["design", spec, "--samples", "4"], capsys)
    assert code == 2 and "[objectives] torque_fraction: cannot be evaluated" in err, err


@pytest.mark.parametrize("argv, where", [
    (["--resume"], "--resume: give --out DIR"),
    (["--scheduler", "tcp://127.0.0.1:9", "--workers", "2"], "--workers sizes the local"),
    (["--samples", "0"], "--samples"),
    (["--samples", "many"], "--samples"),
    (["--workers", "0"], "--workers"),
])
def test_bad_flags_are_one_line(tmp_path, capsys, argv, where):
    code, out, err = _run(["design", _spec(tmp_path), *argv], capsys)
    assert code == 2 and out == "" and where in err and len(err.strip().splitlines()) == 1, err


def test_resume_of_another_run_or_no_run_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    spec = _spec(tmp_path, CHEAP)
    code, _, err = _run(["design", spec, "--samples", "8", "--out", str(out), "--resume"],
                        capsys)
    assert code == 2 and "no interrupted design run here" in err
    assert _run(["design", spec, "--samples", "8", "--out", str(out)], capsys)[0] == 0
    code, _, err = _run(["design", spec, "--samples", "8", "--seed", "1", "--out", str(out),
                         "--resume"], capsys)
    assert code == 2 and "another spec" in err and len(err.strip().splitlines()) == 1


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("pamleg.design.run.CONNECT_TIMEOUT", 1.0)
    code, out, err = _run(["design", _spec(tmp_path, CHEAP), "--samples", "8", "--scheduler",
                           "tcp://127.0.0.1:9"], capsys)
    assert code == 2 and out == "" and "--scheduler tcp://127.0.0.1:9: cannot connect" in err
    assert len(err.strip().splitlines()) == 1


def test_the_scheduler_flag_takes_tcp_only(tmp_path, capsys):
    """tls://, ucx://, no port: one line from the flag's parsing, before any work."""
    for address in ("tls://127.0.0.1:1", "ucx://127.0.0.1:1", "tcp://127.0.0.1"):
        code, out, err = _run(["design", _spec(tmp_path, CHEAP), "--samples", "8",
                               "--scheduler", address], capsys)
        assert code == 2 and out == "" and len(err.splitlines()) == 1, err
        assert err.startswith("pamleg: error: design: argument --scheduler: ")
        assert "give tcp://HOST:PORT" in err


def test_the_progress_line_on_a_terminal(tmp_path, monkeypatch):
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    err = Tty()
    monkeypatch.setattr(sys, "stderr", err)
    out = io.StringIO()
    monkeypatch.setattr(sys, "stdout", out)
    assert main(["design", _spec(tmp_path, CHEAP), "--samples", "64", "--workers", "1",
                 "--json"]) == 0
    lines = err.getvalue().split("\r")
    last = lines[-1].strip()
    assert last.startswith("[##############################] 64/64 candidates, ")
    assert "/s, front " in last and json.loads(out.getvalue())["evaluated"] == 64
    assert any(" 0/64 candidates" in x for x in lines)  # it started from nothing


def test_no_progress_line_when_stderr_is_not_a_terminal(tmp_path, capsys):
    code, out, err = _run(["design", _spec(tmp_path, CHEAP), "--samples", "8", "--json"], capsys)
    assert code == 0 and err == ""


@pytest.mark.cluster
def test_on_an_existing_cluster_by_its_scheduler_address(tmp_path, capsys):
    """--scheduler tcp://...: the same result as the local run, computed on that cluster."""
    import logging

    import distributed

    spec = _spec(tmp_path, SPRINGS)
    code, text, err = _run(["design", spec, "--samples", "2048", "--workers", "1", "--json"],
                           capsys)
    assert code == 0, err
    local = json.loads(text)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as c:
        assert c.scheduler_address.startswith("tcp://127.0.0.1:")
        with distributed.Client(c) as client:
            def count(dask_scheduler):
                return dask_scheduler.transition_counter

            before = client.run_on_scheduler(count)
            code, text, err = _run(["design", spec, "--samples", "2048", "--scheduler",
                                    c.scheduler_address, "--json"], capsys)
            assert code == 0, err
            remote = json.loads(text)
            assert remote["ran_on"] == f"the cluster at {c.scheduler_address}"
            # the cluster did the work (beyond the probe in the command's own process)
            assert client.run_on_scheduler(count) > before + 8
    assert _without_timing(remote) == _without_timing(local)
