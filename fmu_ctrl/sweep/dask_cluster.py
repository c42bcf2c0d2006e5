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

While runs remain, the same bound holds for the whole sweep: workers that
all leave mid-sweep, or a scheduler that goes quiet after the handshake
(asked how many workers it has, it does not answer in :data:`CONNECT_TIMEOUT`),
left the remaining runs waiting forever.  When no result came and no worker
was seen for :data:`WORKER_TIMEOUT` seconds, :meth:`DaskExecutor.outcomes`
stops and says why in :attr:`DaskExecutor.stopped`; the finished runs stay in
the journal (``--resume`` continues).

The FMU file a worker runs: :mod:`fmu_ctrl.sweep.fmu_cache`.
"""

import time
from collections.abc import Iterator
from pathlib import Path

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.sweep.executor import failed_outcome
from fmu_ctrl.sweep.worker import RunOutcome, RunTask, exception_line, run_task

#: Seconds for the connection to the scheduler, its handshake included.
CONNECT_TIMEOUT = 20.0
#: Seconds to wait for the first worker to join the scheduler, and, while runs
#: remain, with no result and no worker seen.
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
        self.address = address
        #: Why :meth:`outcomes` stopped before every run finished (one line), else None.
        self.stopped: str | None = None

    @property
    def workers(self) -> int:
        """Worker threads on the cluster now."""
        return sum(self.client.nthreads().values())

    def outcomes(self, tasks: list[RunTask]) -> Iterator[RunOutcome]:
        """Yield each task's outcome as it finishes; stop if no worker is seen for too long.

        A run a worker failed (e.g. ``KilledWorker``) is that run's failed outcome.
        """
        futures = self._submitted(tasks)
        by_key = dict(zip((future.key for future in futures), tasks, strict=True))
        for future in self._finished(futures):
            task = by_key[future.key]
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: that run's row
                yield failed_outcome(task, f"Dask worker: {exception_line(exc)}")
            future.release()

    def _submitted(self, tasks: list[RunTask]) -> list:
        """Submit every task (each FMU file scattered to the workers once); return the futures."""
        blobs = {}
        for task in tasks:
            if task.fmu_sha256 is not None and task.fmu_sha256 not in blobs:
                content = Path(task.document["plant"]["fmu"]).read_bytes()
                blobs[task.fmu_sha256] = self.client.scatter(content, broadcast=True)
        submit = self.client.submit
        self._futures = [
            submit(
                run_task,
                task,
                blobs.get(task.fmu_sha256),
                pure=False,
                retries=0,
                key=f"fmu-ctrl-run-{task.run_id}",
            )  # fmt: skip
            for task in tasks
        ]
        return self._futures

    def _finished(self, futures: list) -> Iterator:
        """Yield `futures` as they finish, until none is left or no worker is seen in time.

        Waits in steps of at most a second; after a step without a result the
        scheduler is asked for its workers (bounded: a quiet scheduler counts as none).
        """
        from distributed import wait

        remaining, seen = set(futures), time.monotonic()
        while remaining:
            try:
                done, remaining = wait(remaining, min(1.0, WORKER_TIMEOUT), "FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            yield from done
            if done or self._has_workers():
                seen = time.monotonic()
            elif time.monotonic() - seen >= WORKER_TIMEOUT:
                self.stopped = (
                    f"--dask {self.address}: no worker (or no answer from the scheduler) for "
                    f"{WORKER_TIMEOUT:g} s with {len(remaining)} runs left"
                )
                return

    def _has_workers(self) -> bool:
        """Whether the scheduler says, within :data:`CONNECT_TIMEOUT`, that it has a worker."""
        try:
            identity = self.client.sync(
                self.client.scheduler.identity, n_workers=0, callback_timeout=CONNECT_TIMEOUT
            )
        except Exception:  # noqa: BLE001 - a timeout, or a scheduler gone: no worker to run on
            return False
        return identity.get("n_workers", 0) > 0

    def cancel(self) -> None:
        """Cancel the runs not finished yet."""
        self.client.cancel(self._futures)

    def close(self) -> None:
        """Disconnect from the scheduler (bounded: a quiet scheduler does not hold us)."""
        self._futures = []
        try:
            self.client.close(timeout=CONNECT_TIMEOUT)
        except Exception:  # noqa: BLE001, S110 - a scheduler gone or quiet: nothing to close
            pass
