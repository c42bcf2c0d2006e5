"""``fmu-ctrl sweep --dask`` against what is no usable scheduler: one line, exit 2, bounded.

Issue 24: a peer that accepts a connection and never speaks, or an HTTP
server, hung the sweep (distributed's client bounds the connection, not the
handshake); a scheduler without workers waited forever; ``tls://`` and
``ucx://`` gave tracebacks.  The bounds are lowered here, not waited for.
"""

import http.server
import socket
import threading

import pytest
from distributed import LocalCluster
from helpers.sweep_cases import small_sweep, sweep

import fmu_ctrl.sweep.dask_cluster as dask_cluster


@pytest.fixture
def short_bounds(monkeypatch):
    monkeypatch.setattr(dask_cluster, "CONNECT_TIMEOUT", 1.0)
    monkeypatch.setattr(dask_cluster, "WORKER_TIMEOUT", 1.0)


@pytest.fixture
def silent_peer():
    """A TCP server that accepts every connection and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    held = []

    def accept() -> None:
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:  # closed at the end of the test
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for connection in held:
        connection.close()


class QuietHandler(http.server.BaseHTTPRequestHandler):
    """Answers every request with an HTTP error, and logs nothing."""

    def log_message(self, *_: object) -> None:
        pass


@pytest.fixture
def http_server():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), QuietHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def refused(tmp_path, capsys, address: str) -> str:
    """Run the sweep against `address`; return its one error line (exit 2, nothing written)."""
    assert sweep(small_sweep(tmp_path), tmp_path / "out", "--dask", address) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"fmu-ctrl: error: --dask {address}: ")
    assert not (tmp_path / "out" / "runs.csv").exists()
    return err


def test_a_peer_that_never_speaks_is_refused_within_the_bound(
    tmp_path, capsys, short_bounds, silent_peer
):
    assert "no Dask scheduler answered within 1 s" in refused(tmp_path, capsys, silent_peer)


def test_an_http_server_is_refused_within_the_bound(tmp_path, capsys, short_bounds, http_server):
    err = refused(tmp_path, capsys, http_server)
    assert "no Dask scheduler answered within 1 s" in err or "cannot connect" in err


@pytest.mark.parametrize(
    ("address", "need"),
    [("tls://127.0.0.1:1", "tls:// needs TLS certificates"), ("ucx://127.0.0.1:1", "ucx://")],
)
def test_tls_and_ucx_addresses_without_their_setup_are_one_line(
    tmp_path, capsys, short_bounds, address, need
):
    assert need in refused(tmp_path, capsys, address)


def test_a_scheduler_without_workers_is_refused_after_the_bound(tmp_path, capsys, short_bounds):
    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        err = refused(tmp_path, capsys, cluster.scheduler_address)
    assert "no worker joined the scheduler within 1 s" in err
