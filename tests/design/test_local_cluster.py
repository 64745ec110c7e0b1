"""The local Dask cluster of ``pamleg design`` keeps off the well-known dashboard port.

Its scheduler starts an HTTP server even without a dashboard; on 8787 by
default, with a UserWarning on stderr when another cluster (a notebook's, a
second run, a parallel test) holds that port.
"""

from __future__ import annotations

import socket
import warnings

import pytest

from pamleg.design.run import _dask_client


@pytest.mark.slow
@pytest.mark.cluster
def test_the_local_cluster_takes_a_free_port_without_a_warning():
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen()
    except OSError:  # pragma: no cover - someone else holds it: the same situation
        holder.close()
        holder = None
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with _dask_client(None, 1) as client:
                port = client.cluster.scheduler.http_server.port
                host = client.cluster.scheduler.http_server.address
        assert [str(w.message).splitlines()[0] for w in caught] == []
        assert port != 8787 and host == "127.0.0.1"
    finally:
        if holder is not None:
            holder.close()
