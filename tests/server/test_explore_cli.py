"""``pamleg explore`` on the command line: the address printed, a port in use, --host."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import urllib.request

import pytest

_MAIN = "import sys; from pamleg.cli import main; sys.exit(main())"


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", _MAIN, "explore", "--no-browser", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})


def _stop(proc: subprocess.Popen) -> tuple[int, str]:
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:  # pragma: no cover - a hung server
        proc.kill()
        _, err = proc.communicate()
    return proc.returncode, err


def test_no_browser_prints_the_url_and_serves_it():
    proc = _start("--port", "0", "--leg", "biarticular")
    try:
        line = proc.stdout.readline()
        assert line.startswith("pamleg explore: serving biarticular on http://127.0.0.1:")
        url = line.split(" on ", 1)[1].split()[0]
        with urllib.request.urlopen(url + "api/legs", timeout=120) as r:
            assert json.load(r)["default"] == "biarticular"
        with urllib.request.urlopen(url, timeout=120) as r:
            assert b"pamleg explore" in r.read()
    finally:
        code, err = _stop(proc)
    assert code == 130 and err.strip().splitlines()[-1] == "pamleg: interrupted"
    assert "Traceback" not in err


def test_other_host_warns_first():
    proc = _start("--port", "0", "--host", "0.0.0.0")
    try:
        assert "serving" in proc.stdout.readline()
    finally:
        code, err = _stop(proc)
    assert err.splitlines()[0].startswith("pamleg: warning: --host 0.0.0.0: ")


def test_port_in_use_is_one_line_exit_2(run_main):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = run_main("explore", "--no-browser", "--port", str(port))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == (f"pamleg: error: --port {port}: already in use on 127.0.0.1 (another "
                        "pamleg explore? pick another with --port, or 0 for any)\n")


@pytest.mark.parametrize(("args", "message"), [
    (["--port", "70000"], "argument --port: 70000 is outside 0..65535"),
    (["--port", "x"], "argument --port: not a port number: 'x'"),
    (["--leg", "nosuch"], "nosuch: no such file"),
])
def test_bad_flags_are_one_line(run_main, args, message):
    r = run_main("explore", "--no-browser", *args)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1
    assert message in r.stderr
