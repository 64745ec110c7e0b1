"""The HTTP server of ``pamleg explore``: routing, request limits, the page's files.

Standard library only (:class:`http.server.ThreadingHTTPServer`).  ``GET /``
is the page (``static/index.html``, ``app.js``, ``style.css``, shipped in the
package: no network needed), ``GET /api/<endpoint>?...`` the JSON API of
:mod:`pamleg.server.api`.  Refused: a request line longer than
:data:`MAX_URL` characters (414), a body (413), a method other than GET and
HEAD (405), a ``Host`` header that is not the address served (421, against
DNS rebinding).  Every refusal and every bad input is a JSON object
``{"error": LINE}`` with LINE the one line ``pamleg`` would print; no
traceback ever reaches the page.
"""

from __future__ import annotations

import json
import sys
import traceback
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from .api import Api, ApiError

__all__ = ["LOOPBACK", "MAX_URL", "STATIC_FILES", "ExploreServer", "make_server"]

#: Longest request target accepted, characters (a plan query is about 60).
MAX_URL = 2048
#: Files of the page, name -> content type; nothing else is served.
STATIC_FILES = {"index.html": "text/html; charset=utf-8",
                "app.js": "text/javascript; charset=utf-8",
                "style.css": "text/css; charset=utf-8"}
_SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
                               "frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


#: Addresses that keep the server on this machine.
LOOPBACK = ("127.0.0.1", "localhost")


class _AnyHost(set):
    """Every Host header (the user chose to serve beyond loopback)."""

    def __contains__(self, item: object) -> bool:
        return True


def _static(name: str) -> bytes:
    return resources.files(__package__).joinpath("static", name).read_bytes()


class _Handler(BaseHTTPRequestHandler):
    server: ExploreServer
    server_version = "pamleg-explore"
    sys_version = ""
    protocol_version = "HTTP/1.1"
    # headers and body go out as two writes: without TCP_NODELAY a kept-alive
    # connection waits for the delayed ACK (about 40 ms) between them
    disable_nagle_algorithm = True

    # ------------------------------------------------------------------ plumbing
    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        for k, v in _SECURITY_HEADERS.items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            try:
                self.wfile.write(body)
            except (BrokenPipeError, ConnectionResetError):  # the page went away
                self.close_connection = True

    def _send_json(self, status: int, obj: Any) -> None:
        body = json.dumps(obj, allow_nan=False).encode("utf-8")
        self._send(status, body, "application/json; charset=utf-8")

    def _refuse(self, status: int, line: str) -> None:
        self._send_json(status, {"error": line})

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - base signature
        if self.server.verbose:
            sys.stderr.write("pamleg explore: " + (format % args) + "\n")

    def send_error(self, code: int, message: str | None = None, explain: str | None = None
                   ) -> None:
        # the base class's HTML error page (bad request line, header too long, ...)
        self.close_connection = True
        self._refuse(code, f"pamleg: error: HTTP {code}: "
                           f"{message or HTTPStatus(code).phrase}")

    # ------------------------------------------------------------------ methods
    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        if len(self.path) > MAX_URL:
            self.close_connection = True
            return self._refuse(414, f"pamleg: error: the request is longer than {MAX_URL} "
                                     "characters")
        if self.headers.get("Content-Length", "0") not in ("", "0") or \
                self.headers.get("Transfer-Encoding"):
            self.close_connection = True
            return self._refuse(413, "pamleg: error: a request has no body here")
        host = self.headers.get("Host", "")
        if host not in self.server.hosts:
            return self._refuse(421, f"pamleg: error: Host {host!r} is not this server")
        url = urlsplit(self.path)
        if url.path == "/":
            return self._send(200, _static("index.html"), STATIC_FILES["index.html"])
        if url.path.startswith("/static/") and url.path[8:] in STATIC_FILES:
            name = url.path[8:]
            return self._send(200, _static(name), STATIC_FILES[name])
        if url.path.startswith("/api/"):
            return self._api(url.path[5:], url.query)
        return self._refuse(404, f"pamleg: error: no page {url.path[:80]!r}")

    do_HEAD = do_GET  # noqa: N815

    def _api(self, endpoint: str, query: str) -> None:
        try:
            pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=False,
                              errors="strict", max_num_fields=64)
        except (ValueError, UnicodeDecodeError):
            return self._refuse(400, "pamleg: error: the query is not valid (percent-encoded "
                                     "UTF-8 key=value pairs, at most 64)")
        try:
            obj = self.server.api.answer(endpoint, pairs)
            body = json.dumps(obj, allow_nan=False).encode("utf-8")
        except ApiError as exc:
            return self._refuse(exc.status, exc.line)
        except Exception as exc:  # noqa: BLE001 - the page gets one line, stderr the trace
            traceback.print_exc(file=sys.stderr)
            return self._refuse(500, "pamleg: error: internal error "
                                     f"({type(exc).__name__}); please report it")
        self._send(200, body, "application/json; charset=utf-8")

    def _not_allowed(self) -> None:
        self.close_connection = True
        self._refuse(405, f"pamleg: error: method {self.command} is not allowed (GET only)")

    do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _not_allowed  # noqa: N815


class ExploreServer(ThreadingHTTPServer):
    """The HTTP server: an :class:`~pamleg.server.api.Api` behind the request handler.

    Parameters
    ----------
    address : tuple of (str, int)
        Host and port (0: any free port).
    api : Api
    verbose : bool
        Log every request on stderr.
    """

    daemon_threads = True

    def __init__(self, address: tuple[str, int], api: Api, *, verbose: bool = False):
        self.api, self.verbose = api, verbose
        super().__init__(address, _Handler)
        port = self.server_address[1]
        #: Host headers answered: the loopback names, or any when serving beyond loopback.
        self.hosts: set[str] = ({f"127.0.0.1:{port}", f"localhost:{port}"}
                                if address[0] in LOOPBACK else _AnyHost())

    @property
    def url(self) -> str:
        """The page's address, ``http://HOST:PORT/``."""
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"


def make_server(api: Api, host: str = "127.0.0.1", port: int = 0, *,
                verbose: bool = False) -> ExploreServer:
    """Bind the server (not yet serving: call ``serve_forever``).

    Parameters
    ----------
    api : Api
    host : str
        Address to listen on (``127.0.0.1`` keeps it on this machine).
    port : int
        TCP port, 0 for any free one.
    verbose : bool

    Returns
    -------
    ExploreServer

    Raises
    ------
    OSError
        The address cannot be bound (e.g. the port is in use).
    """
    return ExploreServer((host, port), api, verbose=verbose)
