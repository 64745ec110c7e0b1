"""Fixtures of the ``pamleg explore`` tests: a live server on a free loopback port.

This folder is a package (``__init__.py``) so that this conftest is ``server.conftest`` and
does not shadow the top ``conftest`` that other tests import by name."""

from __future__ import annotations

import http.client
import json
import threading
from collections.abc import Callable, Iterator
from typing import Any
from urllib.parse import urlencode

import pytest

from pamleg.cli import COMMAND_SET
from pamleg.server import Api, ExploreServer, make_server


class Live:
    """A server running in a thread: ``get(path) -> (status, headers, body)``."""

    def __init__(self, server: ExploreServer):
        self.server = server
        self.host, self.port = server.server_address[:2]
        self.url = server.url

    def request(self, method: str, path: str, headers: dict[str, str] | None = None,
                body: bytes | None = None) -> tuple[int, dict[str, str], bytes]:
        conn = http.client.HTTPConnection(self.host, self.port, timeout=120)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            r = conn.getresponse()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, r.read()
        finally:
            conn.close()

    def get(self, path: str, **kw: Any) -> tuple[int, dict[str, str], bytes]:
        return self.request("GET", path, **kw)

    def api(self, endpoint: str, query: list[tuple[str, str]] | dict[str, str]
            ) -> tuple[int, Any]:
        status, _, body = self.get(f"/api/{endpoint}?{urlencode(query)}")
        return status, json.loads(body)


def _live(api: Api) -> Iterator[Live]:
    server = make_server(api, "127.0.0.1", 0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield Live(server)
    finally:
        server.shutdown()
        server.server_close()
        thread.join(60)


@pytest.fixture(scope="session")
def live() -> Iterator[Live]:
    """The server of ``pamleg explore`` without ``--leg`` (the reference leg)."""
    yield from _live(Api(COMMAND_SET))


@pytest.fixture(scope="session")
def live_factory() -> Callable[[str | None], Iterator[Live]]:
    """``_live(Api(COMMAND_SET, leg))`` as a generator, for a server with a start-up leg file."""
    return lambda leg: _live(Api(COMMAND_SET, leg))
