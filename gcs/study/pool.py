"""The one job runner of ``gcs compare``, ``gcs sweep`` and ``gcs tune``: local processes or
a Dask cluster, the same tasks either way.

A task is a picklable function of one item (a module-level function, or a
:func:`functools.partial` of one) that does not raise: it returns its result, failures
included. :class:`TaskPool` maps tasks over items and returns the results in the order of
the items, whatever order they finished in, so a result never depends on where or when a
task ran.

* ``TaskPool(workers=1)``: serially, in this process.
* ``TaskPool(workers=N)``: N local processes (:class:`~concurrent.futures.ProcessPoolExecutor`),
  kept for every :meth:`TaskPool.map` until the pool closes (a tune maps one batch per round).
* ``TaskPool(scheduler="tcp://HOST:PORT")``: a ``dask.distributed`` cluster the user started
  (``dask scheduler``; ``dask worker tcp://HOST:PORT``); each item is one task (``pure=False``:
  equal items still run). Needs the ``cluster`` extra.
"""

from __future__ import annotations

import os
import socket
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from types import TracebackType
from typing import Any, TypeVar

from gcs.errors import UsageError

__all__ = ["TaskPool", "worker_id", "progress_bar"]

T = TypeVar("T")
R = TypeVar("R")


def worker_id() -> str:
    """Who is running this task: the Dask worker's address inside a Dask worker, else
    ``host:pid`` (a local pool's process, or this process)."""
    dist = sys.modules.get("distributed")
    if dist is not None:  # only a Dask worker has imported it to run us
        try:
            return str(dist.get_worker().address)
        except ValueError:  # imported, but not in a worker (the client side)
            pass
    return f"{socket.gethostname()}:{os.getpid()}"


def progress_bar(done: int, total: int, t0: float, what: str = "runs", width: int = 30) -> str:
    """``"\\r[####......] 3/10 runs    4.2 s"``: one carriage-return line for stderr."""
    filled = int(width * done / total) if total else width
    return f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {what}  {time.perf_counter() - t0:6.1f} s"


class TaskPool:
    """Run tasks locally (``workers``; default the CPU count) or on ``scheduler`` (Dask).

    Use as a context manager; :attr:`slots` is how many tasks run at once (local: the
    worker processes; Dask: the cluster's threads when the pool opened).

    Raises
    ------
    gcs.errors.UsageError
        ``workers`` < 1, both ``workers`` and ``scheduler``, Dask not installed, or the
        scheduler not reachable (one line each).
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, *,
                 connect_timeout_s: float = 10.0) -> None:
        if workers is not None and workers < 1:
            raise UsageError(f"--workers must be at least 1, got {workers}")
        if workers is not None and scheduler is not None:
            raise UsageError("give --workers (local processes) or --scheduler (a Dask cluster), not both")
        self.scheduler = scheduler
        self._workers = workers or os.cpu_count() or 1
        self._timeout_s = connect_timeout_s
        self._executor: Executor | None = None
        self._client: Any = None

    def __enter__(self) -> TaskPool:
        if self.scheduler is not None:
            self._client = _dask_client(self.scheduler, self._timeout_s)
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Shut the local processes down, or disconnect from the cluster (which stays up)."""
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
        if self._client is not None:
            self._client.close()
            self._client = None

    @property
    def where(self) -> str:
        """Where the tasks run, for reports: ``"4 local processes"``, ``"dask tcp://..."``."""
        if self.scheduler is not None:
            return f"Dask cluster at {self.scheduler} ({self.slots} threads)"
        return "this process" if self._workers == 1 else f"{self._workers} local processes"

    @property
    def slots(self) -> int:
        """Tasks that run at the same time."""
        if self._client is not None:
            threads = self._client.nthreads()
            return max(1, sum(int(n) for n in threads.values()))
        return self._workers

    def map(self, fn: Callable[[T], R], items: Sequence[T], progress: bool = True, what: str = "runs") -> list[R]:
        """``[fn(item) for item in items]``, run in parallel; a progress bar on stderr."""
        total = len(items)
        done = 0
        t0 = time.perf_counter()

        def tick() -> None:
            if progress:
                sys.stderr.write(progress_bar(done, total, t0, what))
                sys.stderr.flush()

        tick()
        out: dict[int, R] = {}
        if self._client is not None:
            from distributed import as_completed as dask_completed

            futs = self._client.map(fn, list(items), pure=False)
            index = {f.key: i for i, f in enumerate(futs)}
            with self._client.as_current():  # not the process-wide default client: ours
                for fut in dask_completed(futs):
                    out[index[fut.key]] = fut.result()
                    done += 1
                    tick()
        elif self._workers == 1 or total <= 1:
            for i, item in enumerate(items):
                out[i] = fn(item)
                done += 1
                tick()
        else:
            if self._executor is None:
                self._executor = ProcessPoolExecutor(max_workers=self._workers)
            lfuts = {self._executor.submit(fn, item): i for i, item in enumerate(items)}
            for lfut in as_completed(lfuts):
                out[lfuts[lfut]] = lfut.result()
                done += 1
                tick()
        if progress:
            sys.stderr.write("\n")
        return [out[i] for i in range(total)]


def _dask_client(address: str, timeout_s: float) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise UsageError("--scheduler needs dask.distributed: pip install -e \".[cluster]\"") from None
    if "://" not in address:
        raise UsageError(f"--scheduler: expected tcp://HOST:PORT, got {address!r}")
    try:
        return Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"--scheduler {address}: cannot connect ({' '.join(str(exc).split())[:160]})") from None
