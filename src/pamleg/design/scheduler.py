"""The address of a Dask scheduler: its form, and a check that what answers there speaks Dask.

``pamleg design --scheduler`` takes ``tcp://HOST:PORT`` only, the address
``dask scheduler`` prints (:func:`parse_scheduler_address`; other protocols
such as ``tls://``, ``ucx://`` or ``inproc://`` are refused before any work).

Before the address goes to ``distributed.Client``, :func:`check_scheduler`
opens one TCP connection of its own and exchanges the first message of Dask's
TCP protocol, the handshake, as ``distributed`` does: both ends send it at
once, framed as an 8-byte length, then the frame count and the frames'
lengths (8 bytes each), then the frames (a msgpack map).  The whole exchange,
resolving the name included, is bounded by one time limit, and the peer's
answer by :data:`MAX_HANDSHAKE` bytes: a peer that announces more, answers
anything but a handshake (an HTTP server's ``HTTP/1.1 400``, an SSH banner),
closes the connection or stays silent is refused in one line, without
reading or allocating what it announces.  The check is of the first
connection only: a peer that speaks Dask there is trusted afterwards, as
``distributed`` trusts it.
"""

from __future__ import annotations

import ipaddress
import pickle
import re
import socket
import struct
import sys
import threading
import time
from typing import Any

from ..errors import PamlegError

__all__ = ["MAX_HANDSHAKE", "SchedulerError", "check_scheduler", "parse_scheduler_address"]

#: Largest handshake accepted from the peer, bytes (a scheduler's is about 60).
MAX_HANDSHAKE = 64 * 1024
#: Most frames a handshake may announce (a scheduler's has one).
_MAX_FRAMES = 16
#: distributed's frame lengths: 8-byte unsigned integers in the machine's order.
_LEN = struct.Struct("Q")
_ADDRESS = re.compile(r"(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://(?P<rest>.*)", re.DOTALL)
_HOSTNAME = re.compile(r"[A-Za-z0-9](?:[A-Za-z0-9_-]{0,62}[A-Za-z0-9])?"
                       r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9_-]{0,62}[A-Za-z0-9])?)*\.?", re.ASCII)
_FORM = "give tcp://HOST:PORT (the address `dask scheduler` prints)"


class SchedulerError(PamlegError):
    """The scheduler's address is malformed, or what answers there is no Dask scheduler."""


def parse_scheduler_address(text: str) -> tuple[str, int]:
    """Split ``tcp://HOST:PORT`` into host and port, refusing every other form.

    Parameters
    ----------
    text : str
        The address: ``tcp://`` then a host name, an IPv4 address or an IPv6
        address in brackets (``tcp://[::1]:8786``), then ``:`` and a port
        1..65535.

    Returns
    -------
    host : str
        The host, without brackets.
    port : int
        The TCP port.

    Raises
    ------
    SchedulerError
        Another protocol, no port, a port outside 1..65535, a path, a user or
        a host that is no name or address (the line says which).
    """
    m = _ADDRESS.fullmatch(text)
    if m is None:
        raise SchedulerError(f"{text!r}: no protocol: {_FORM}")
    scheme, rest = m["scheme"], m["rest"]
    if scheme != "tcp":
        raise SchedulerError(f"{text!r}: {scheme}:// is not supported: {_FORM}")
    if any(c in rest for c in "/?#@") or any(c.isspace() for c in rest):
        raise SchedulerError(f"{text!r}: {_FORM}, nothing else")
    if rest.startswith("["):
        close = rest.find("]")
        host, tail = (rest[1:close], rest[close + 1:]) if close > 0 else (rest[1:], "")
        try:
            host = str(ipaddress.IPv6Address(host))
        except ValueError:
            raise SchedulerError(f"{text!r}: [{host}] is not an IPv6 address") from None
        sep, port_text = tail[:1], tail[1:]
        if sep != ":":
            raise SchedulerError(f"{text!r}: no port: {_FORM}")
    else:
        host, sep, port_text = rest.partition(":")
        if not sep:
            raise SchedulerError(f"{text!r}: no port: {_FORM}")
        if ":" in port_text:
            raise SchedulerError(f"{text!r}: an IPv6 address goes in brackets: "
                                 "tcp://[ADDRESS]:PORT")
        if len(host) > 253 or not _HOSTNAME.fullmatch(host):
            raise SchedulerError(f"{text!r}: {host!r} is not a host name or address: {_FORM}")
    if not port_text.isascii() or not port_text.isdigit() or len(port_text) > 5:
        raise SchedulerError(f"{text!r}: the port {port_text!r} is not a number 1..65535")
    port = int(port_text)
    if not 1 <= port <= 65535:
        raise SchedulerError(f"{text!r}: the port {port} is outside 1..65535")
    return host, port


def _resolve(host: str, port: int, timeout: float) -> list[Any]:
    """``getaddrinfo`` within `timeout` s (the resolver has no time limit of its own)."""
    out: list[Any] = []
    err: list[BaseException] = []

    def work() -> None:
        try:
            out.extend(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM))
        except (OSError, UnicodeError) as exc:
            err.append(exc)

    t = threading.Thread(target=work, name="pamleg-resolve", daemon=True)
    t.start()
    t.join(timeout)
    if t.is_alive():
        raise SchedulerError(f"cannot connect: cannot resolve {host} within {timeout:g} s")
    if err or not out:
        reason = (getattr(err[0], "strerror", None) or str(err[0])) if err else "no address"
        raise SchedulerError(f"cannot connect: cannot resolve {host}: {reason}")
    return out


def _handshake() -> bytes:
    """The handshake a ``distributed`` client sends, framed."""
    import msgpack  # distributed's own dependency

    frame = msgpack.packb({"compression": None, "python": tuple(sys.version_info)[:3],
                           "pickle-protocol": pickle.HIGHEST_PROTOCOL}, use_bin_type=True)
    prelude = _LEN.pack(1) + _LEN.pack(len(frame))
    return _LEN.pack(len(prelude) + len(frame)) + prelude + frame


def _recv_exactly(sock: socket.socket, n: int, deadline: float, timeout: float) -> bytes:
    """`n` bytes from `sock` before `deadline` (monotonic s); `n` is at most MAX_HANDSHAKE."""
    buf = bytearray()
    while len(buf) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise SchedulerError(f"no Dask handshake within {timeout:g} s (is a Dask "
                                 "scheduler listening there?)")
        sock.settimeout(left)
        try:
            chunk = sock.recv(n - len(buf))
        except TimeoutError:
            continue
        if not chunk:
            raise SchedulerError("the peer closed the connection without a Dask handshake "
                                 "(is a Dask scheduler listening there?)")
        buf += chunk
    return bytes(buf)


def _not_dask(why: str) -> SchedulerError:
    return SchedulerError(f"the peer does not speak Dask's protocol ({why}); is a Dask "
                          "scheduler listening there?")


def _check_answer(sock: socket.socket, deadline: float, timeout: float) -> None:
    """Read the peer's handshake, bounded, and check it is one."""
    (total,) = _LEN.unpack(_recv_exactly(sock, _LEN.size, deadline, timeout))
    if total > MAX_HANDSHAKE:
        raise _not_dask(f"its first message would be {total} bytes; a handshake is at most "
                        f"{MAX_HANDSHAKE}")
    if total <= 2 * _LEN.size:
        raise _not_dask(f"its first message of {total} bytes is too short for a handshake")
    body = _recv_exactly(sock, total, deadline, timeout)
    (nframes,) = _LEN.unpack_from(body)
    prelude = _LEN.size * (1 + nframes)
    if not 1 <= nframes <= _MAX_FRAMES or prelude >= total:
        raise _not_dask(f"its first message announces {nframes} frames")
    sizes = struct.unpack_from(f"{nframes}Q", body, _LEN.size)
    if sum(sizes) != total - prelude:
        raise _not_dask("its first message's frame lengths do not add up")
    import msgpack

    try:
        info = msgpack.unpackb(body[prelude:prelude + sizes[0]], raw=False,
                               strict_map_key=False)
    except Exception:  # noqa: BLE001 - msgpack raises several kinds on bad bytes
        info = None
    if not isinstance(info, dict) or "pickle-protocol" not in info:
        raise _not_dask("its first message is not a handshake")


def check_scheduler(address: str, timeout: float) -> None:
    """Check that a Dask scheduler answers at `address`, within `timeout` seconds.

    Resolve the host, connect, send a client's handshake and read the peer's,
    reading at most :data:`MAX_HANDSHAKE` bytes, then close the connection.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` (:func:`parse_scheduler_address`).
    timeout : float
        Time limit of the whole check, s.

    Raises
    ------
    SchedulerError
        The address is malformed, cannot be resolved or connected to (closed
        port, unreachable host), the peer stays silent for `timeout` s, closes
        the connection, or answers with anything but a Dask handshake.
    """
    host, port = parse_scheduler_address(address)
    deadline = time.monotonic() + timeout
    infos = _resolve(host, port, timeout)
    last: OSError | None = None
    for family, kind, proto, _, sockaddr in infos:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        sock = socket.socket(family, kind, proto)
        try:
            sock.settimeout(left)
            try:
                sock.connect(sockaddr)
            except TimeoutError:
                raise SchedulerError(f"cannot connect within {timeout:g} s") from None
            except OSError as exc:
                last = exc
                continue
            try:
                sock.sendall(_handshake())
            except TimeoutError:
                raise SchedulerError(f"cannot send the Dask handshake within {timeout:g} s"
                                     ) from None
            except OSError as exc:
                raise SchedulerError(f"the connection failed: {exc.strerror or exc}"
                                     ) from None
            try:
                return _check_answer(sock, deadline, timeout)
            except OSError as exc:  # reset by the peer
                raise SchedulerError(f"the connection failed: {exc.strerror or exc} (is a "
                                     "Dask scheduler listening there?)") from None
        finally:
            sock.close()
    if last is None:
        raise SchedulerError(f"cannot connect within {timeout:g} s")
    raise SchedulerError(f"cannot connect: {last.strerror or last}")
