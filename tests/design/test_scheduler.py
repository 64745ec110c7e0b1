"""``--scheduler``: only ``tcp://HOST:PORT``, a time limit, and a peer that must speak Dask.

Every peer here listens on 127.0.0.1 only; every loop is bounded in count and time.
"""

from __future__ import annotations

import http.server
import logging
import re
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from pamleg.cli import main
from pamleg.design.scheduler import (
    MAX_HANDSHAKE,
    SchedulerError,
    check_scheduler,
    parse_scheduler_address,
)

SPEC = '''base = "reference"
[vary]
"knee.t2" = [0.035, 0.05]
[plan]
a = 0.15
b = 0.09
theta_e_deg = 90
[objectives]
peak_pressure = "min"
'''

#: Time limit given to the check in these tests, s.
LIMIT = 2.0


class Peer:
    """A TCP server on 127.0.0.1 answering each connection with ``answer(conn)``.

    At most 8 connections are served and the server stops after 120 s or at ``close``.
    """

    def __init__(self, answer: Callable[[socket.socket], None]):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{self.port}"
        self._answer, self._stop, self._held = answer, threading.Event(), []
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        end, served = time.monotonic() + 120, 0
        while not self._stop.is_set() and time.monotonic() < end and served < 8:
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            served += 1
            conn.settimeout(5)
            self._held.append(conn)  # kept open until close(): a silent peer stays silent
            try:
                self._answer(conn)
            except OSError:
                pass

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        for c in self._held:
            c.close()
        self.sock.close()


def _huge_length(conn: socket.socket) -> None:
    conn.sendall(struct.pack("Q", 3 * 2**60) + b"\0" * 64)


def _http_400(conn: socket.socket) -> None:
    conn.recv(4096)
    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")


def _ssh_banner(conn: socket.socket) -> None:
    conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")


def _silent(conn: socket.socket) -> None:
    pass


def _hangs_up(conn: socket.socket) -> None:
    conn.close()


def _bad_frames(conn: socket.socket) -> None:
    # a small, plausible length whose prelude announces a frame far larger than the message
    conn.sendall(struct.pack("QQQ", 24, 1, 2**40) + bytes(8))


def _too_short(conn: socket.socket) -> None:
    conn.sendall(struct.pack("QQ", 8, 1))


def _not_a_handshake(conn: socket.socket) -> None:
    frame = b"\xa5hello"  # msgpack's "hello": a string, not the handshake's map
    conn.sendall(struct.pack("QQQ", 16 + len(frame), 1, len(frame)) + frame)


PEERS = {
    "announces a 3 EiB frame": (_huge_length, "first message would be"),
    "an HTTP server's 400": (_http_400, "first message would be"),
    "an SSH banner": (_ssh_banner, "first message would be"),
    "frame lengths beyond the message": (_bad_frames, "do not add up"),
    "too short": (_too_short, "too short for a handshake"),
    "a msgpack string": (_not_a_handshake, "not a handshake"),
    # a close with our handshake unread may arrive as a reset
    "hangs up": (_hangs_up, "closed the connection|Connection reset"),
    "silent": (_silent, f"no Dask handshake within {LIMIT:g} s"),
}


@pytest.fixture
def peer(request: pytest.FixtureRequest) -> Iterator[Peer]:
    p = Peer(request.param)
    try:
        yield p
    finally:
        p.close()


@pytest.fixture
def closed_port() -> Iterator[int]:
    """A loopback port bound but not listening: a connection there is refused."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        yield s.getsockname()[1]


def _spec(tmp_path: Path) -> str:
    p = tmp_path / "spec.toml"
    p.write_text(SPEC)
    return str(p)


# ------------------------------------------------------------------ the address's form
@pytest.mark.parametrize(("text", "why"), [
    ("tls://127.0.0.1:1", "tls:// is not supported"),
    ("ucx://127.0.0.1:1", "ucx:// is not supported"),
    ("inproc://192.0.2.2/8987/1", "inproc:// is not supported"),
    ("TCP://127.0.0.1:8786", "TCP:// is not supported"),
    ("127.0.0.1:8786", "no protocol"),
    ("tcp://127.0.0.1", "no port"),
    ("tcp://[::1]", "no port"),
    ("tcp://127.0.0.1:", "the port '' is not a number"),
    ("tcp://127.0.0.1:99999", "the port 99999 is outside 1..65535"),
    ("tcp://127.0.0.1:0", "the port 0 is outside 1..65535"),
    ("tcp://127.0.0.1:-1", "is not a number"),
    ("tcp://::1:8786", "an IPv6 address goes in brackets"),
    ("tcp://[nonsense]:8786", "is not an IPv6 address"),
    ("tcp://:8786", "is not a host name or address"),
    ("tcp://bad_host!:8786", "is not a host name or address"),
    ("tcp://127.0.0.1:8786/path", "nothing else"),
    ("tcp://user@127.0.0.1:8786", "nothing else"),
    ("tcp://127.0.0.1:87\n86", "nothing else"),
])
def test_only_tcp_host_port_is_accepted(tmp_path, capsys, text, why):
    with pytest.raises(SchedulerError, match="give tcp://|port|IPv6|nothing else") as e:
        parse_scheduler_address(text)
    assert why in str(e.value)
    # on the command line: one line, exit 2, before any work (the spec is not even read)
    code = main(["design", str(tmp_path / "no-such-spec.toml"), "--scheduler", text])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert err.startswith("pamleg: error: design: argument --scheduler: ") and why in err


@pytest.mark.parametrize(("text", "host", "port"), [
    ("tcp://127.0.0.1:8786", "127.0.0.1", 8786),
    ("tcp://localhost:1", "localhost", 1),
    ("tcp://node-7.cluster.example:65535", "node-7.cluster.example", 65535),
    ("tcp://[::1]:8786", "::1", 8786),
])
def test_a_tcp_address_is_split(text, host, port):
    assert parse_scheduler_address(text) == (host, port)


# ------------------------------------------------------------------ what answers there
@pytest.mark.parametrize(("peer", "why"), list(PEERS.values()), indirect=["peer"],
                         ids=list(PEERS))
def test_a_peer_that_does_not_speak_dask_is_refused(peer, why):
    t0 = time.monotonic()
    with pytest.raises(SchedulerError) as e:
        check_scheduler(peer.address, LIMIT)
    assert time.monotonic() - t0 < LIMIT + 3  # the time limit holds, with slack for load
    assert re.search(why, str(e.value)) and "\n" not in str(e.value)


def test_a_closed_port_is_refused_at_once(closed_port):
    t0 = time.monotonic()
    with pytest.raises(SchedulerError, match="cannot connect: Connection refused"):
        check_scheduler(f"tcp://127.0.0.1:{closed_port}", 30.0)
    assert time.monotonic() - t0 < 10  # no retrying until the time limit


def test_the_handshake_read_is_bounded():
    assert MAX_HANDSHAKE <= 2**20  # what a peer may make the command read, bytes


@pytest.mark.parametrize("peer", [_huge_length, _http_400, _silent], indirect=True,
                         ids=["3 EiB frame", "HTTP 400", "silent"])
def test_the_command_refuses_such_a_peer_in_one_line(tmp_path, capsys, monkeypatch, peer):
    monkeypatch.setattr("pamleg.design.run.CONNECT_TIMEOUT", LIMIT)
    code = main(["design", _spec(tmp_path), "--samples", "8", "--scheduler", peer.address])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert err.startswith(f"pamleg: error: --scheduler {peer.address}: ")
    assert "allocate" not in err and "Traceback" not in err


@pytest.mark.parametrize("peer", [_http_400], indirect=True)
def test_the_installed_command_refuses_an_http_server(tmp_path, peer):
    """The installed command, end to end: an HTTP server answers the handshake with 400."""
    script = Path(sys.executable).with_name("pamleg")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "pamleg.cli"]
    r = subprocess.run([*cmd, "design", _spec(tmp_path), "--samples", "8", "--scheduler",
                        peer.address], capture_output=True, text=True, timeout=600,
                       check=False)
    assert r.returncode == 2 and r.stdout == "", r.stderr
    assert r.stderr == (f"pamleg: error: --scheduler {peer.address}: the peer does not speak "
                        "Dask's protocol (its first message would be "
                        f"{struct.unpack('Q', b'HTTP/1.1')[0]} bytes; a handshake is at most "
                        f"{MAX_HANDSHAKE}); is a Dask scheduler listening there?\n")


def test_a_real_http_server_is_refused_within_the_limit():
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    server.timeout = 0.2
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1},
                              daemon=True)
    thread.start()
    try:
        t0 = time.monotonic()
        with pytest.raises(SchedulerError, match="Dask"):
            check_scheduler(f"tcp://127.0.0.1:{server.server_address[1]}", LIMIT)
        assert time.monotonic() - t0 < LIMIT + 3
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5)


@pytest.mark.cluster
def test_a_dask_scheduler_passes_the_check():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as c:
        assert c.scheduler_address.startswith("tcp://127.0.0.1:")
        check_scheduler(c.scheduler_address, 30.0)
        check_scheduler(c.scheduler_address.replace("127.0.0.1", "localhost"), 30.0)


@pytest.mark.cluster
def test_a_worker_address_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    """A Dask worker speaks Dask, but is no scheduler: one line, not the client's traceback."""
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr("pamleg.design.run.CONNECT_TIMEOUT", 30.0)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.CRITICAL) as c:
        worker = next(iter(c.scheduler_info["workers"]))
        assert worker.startswith("tcp://127.0.0.1:")
        code = main(["design", _spec(tmp_path), "--samples", "8", "--scheduler", worker])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert err.startswith(f"pamleg: error: --scheduler {worker}: not a Dask scheduler")
