"""A sweep on a Dask cluster, connected within bounds.

``distributed.Client`` bounds the TCP connection by its timeout
but not the handshake after it: a peer that accepts a connection and never
speaks (or an HTTP server) kept ``fmu-ctrl sweep --dask`` waiting forever,
and a scheduler without workers held every run queued without a word.  So
:class:`DaskExecutor` first makes one connection of its own with
distributed's ``connect`` and the security settings of dask's configuration
(as the client would), the handshake included, bounded by
:data:`CONNECT_TIMEOUT`; a scheme that cannot be used as given (``tls://``
without a TLS configuration, ``ucx://`` without UCX) is refused there too, in
one line.  Then it waits at most :data:`WORKER_TIMEOUT` seconds for a worker.

The FMU file a worker runs: :mod:`fmu_ctrl.sweep.fmu_cache`.
"""

from collections.abc import Iterator
from pathlib import Path

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.sweep.executor import failed_outcome
from fmu_ctrl.sweep.worker import RunOutcome, RunTask, exception_line, run_task

#: Seconds for the connection to the scheduler, its handshake included.
CONNECT_TIMEOUT = 20.0
#: Seconds to wait for the first worker to join the scheduler.
WORKER_TIMEOUT = 60.0


#: What a scheme needs that a bare address does not give (said with the reason).
SCHEME_NEEDS = {
    "tls": "tls:// needs TLS certificates in dask's configuration (distributed.comm.tls)",
    "ucx": "ucx:// needs UCX support for dask.distributed (the distributed-ucxx package)",
}


def probe_scheduler(address: str, timeout: float | None = None) -> None:
    """Connect to `address` and complete distributed's handshake within `timeout` seconds.

    Parameters
    ----------
    address : str
    timeout : float, optional
        :data:`CONNECT_TIMEOUT` by default.

    Raises
    ------
    InputError
        One line: no answer in time, refused, or an address that cannot be used.
    """
    import asyncio

    from distributed.comm import connect
    from distributed.security import Security

    timeout = CONNECT_TIMEOUT if timeout is None else timeout

    async def handshake() -> None:
        arguments = Security().get_connection_args("client")
        comm = await asyncio.wait_for(connect(address, timeout=timeout, **arguments), timeout)
        await comm.close()

    try:
        asyncio.run(handshake())
    except TimeoutError:
        raise InputError(
            f"--dask {address}: no Dask scheduler answered within {timeout:g} s"
        ) from None
    except Exception as exc:  # noqa: BLE001 - distributed raises OSError, TypeError, ValueError...
        need = SCHEME_NEEDS.get(address.partition("://")[0]) if "://" in address else None
        reason = f"{need} ({exception_line(exc)})" if need and not isinstance(exc, OSError) else exc
        raise InputError(f"--dask {address}: cannot connect: {exception_line(reason)}") from None


class DaskExecutor:
    """Runs on a ``dask.distributed`` cluster at `address` (``tcp://host:8786``).

    Raises
    ------
    InputError
        Without dask.distributed, for an address no scheduler answers at in
        :data:`CONNECT_TIMEOUT`, or a scheduler no worker joins in :data:`WORKER_TIMEOUT`.
    """

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--dask needs dask.distributed: pip install 'fmu-ctrl[dask]'"
            ) from None
        probe_scheduler(address)
        try:
            self.client = Client(address, timeout=f"{CONNECT_TIMEOUT}s")
        except Exception as exc:  # noqa: BLE001 - as in probe_scheduler
            raise InputError(f"--dask {address}: cannot connect: {exception_line(exc)}") from None
        try:
            self.client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
        except TimeoutError:
            self.client.close()
            raise InputError(
                f"--dask {address}: no worker joined the scheduler within {WORKER_TIMEOUT:g} s"
            ) from None
        self._futures: list = []

    @property
    def workers(self) -> int:
        """Worker threads on the cluster now."""
        return sum(self.client.nthreads().values())

    def outcomes(self, tasks: list[RunTask]) -> Iterator[RunOutcome]:
        """Yield each task's outcome as it finishes."""
        from distributed import as_completed

        blobs = {}
        for task in tasks:
            if task.fmu_sha256 is not None and task.fmu_sha256 not in blobs:
                content = Path(task.document["plant"]["fmu"]).read_bytes()
                blobs[task.fmu_sha256] = self.client.scatter(content, broadcast=True)
        by_key = {}
        self._futures = futures = []
        for task in tasks:
            future = self.client.submit(
                run_task, task, blobs.get(task.fmu_sha256), key=f"fmu-ctrl-run-{task.run_id}",
                pure=False, retries=0,
            )  # fmt: skip
            by_key[future.key] = task
            futures.append(future)
        for future in as_completed(futures):
            task = by_key[future.key]
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: that run's row
                yield failed_outcome(task, f"Dask worker: {exception_line(exc)}")
            future.release()

    def cancel(self) -> None:
        """Cancel the runs not finished yet."""
        self.client.cancel(self._futures)

    def close(self) -> None:
        """Disconnect from the scheduler."""
        self.client.close()
