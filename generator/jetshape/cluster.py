"""Where the campaigns and sweeps run: a dask.distributed cluster, or this process.

`Engine` maps a function over a list of argument tuples and returns the
results in list order, whatever order they finish in. On a cluster at most
`window` tasks are submitted at a time (a 10^6-sample campaign is a few
hundred tasks, never a future per sample), each with RETRIES retries; a
task whose worker dies is rerun by the scheduler on another one, so a lost
worker loses no work. The functions are pure: a task's result depends on its
arguments only, which is what makes a cluster run equal an in-process one.

Without an address, Engine starts a LocalCluster on this machine: a
scheduler and one single-threaded worker process per core. With
`scheduler="tcp://host:port"` it joins that cluster, whose workers must have
the same jetshape installed.
"""
from __future__ import annotations

import logging
import os
import uuid
from typing import Callable

from .errors import SpecError

RETRIES = 3
IN_PROCESS = "in-process"
CONNECT_TIMEOUT = "20s"


class Engine:
    """Context manager: `with Engine(...) as e: e.map(fn, tasks, on_done)`.

    scheduler: None (a LocalCluster), "in-process", or a scheduler address.
    workers: worker processes of a LocalCluster (default: one per core).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        self.scheduler = scheduler
        self.workers = workers
        self._cluster = None
        self._client = None

    @property
    def in_process(self) -> bool:
        return self.scheduler == IN_PROCESS

    def __enter__(self) -> "Engine":
        if self.in_process:
            return self
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            self._cluster = LocalCluster(n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                                         processes=True, dashboard_address=":0", silence_logs=logging.ERROR)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, ValueError, TypeError) as e:  # a refused connection, a time-out, a malformed address
                raise SpecError("--scheduler", f"cannot use the dask scheduler {self.scheduler!r}: {e}") from None
        return self

    def __exit__(self, *exc) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    @property
    def client(self):
        """The dask Client (None in process)."""
        return self._client

    def describe(self) -> str:
        if self.in_process:
            return "in process"
        n = len(self._client.scheduler_info()["workers"])
        where = "a local cluster" if self._cluster is not None else self.scheduler
        return f"{where} ({n} workers)"

    def map(self, fn: Callable, tasks: list[tuple], on_done: Callable | None = None) -> list:
        """[fn(*t) for t in tasks], on_done(index, result) as each finishes."""
        results = [None] * len(tasks)
        if self.in_process:
            for i, t in enumerate(tasks):
                results[i] = fn(*t)
                if on_done:
                    on_done(i, results[i])
            return results
        from distributed import as_completed

        threads = sum(w["nthreads"] for w in self._client.scheduler_info()["workers"].values()) or 1
        window = 2 * threads
        run = uuid.uuid4().hex[:12]
        index = {}
        pending = iter(enumerate(tasks))

        def submit():
            i, t = next(pending, (None, None))
            if i is None:
                return None
            f = self._client.submit(fn, *t, key=f"{getattr(fn, '__name__', 'task')}-{run}-{i}",
                                    retries=RETRIES, pure=False)
            index[f.key] = i
            return f

        running = as_completed([f for f in (submit() for _ in range(window)) if f is not None])
        for future in running:
            i = index.pop(future.key)
            results[i] = future.result()
            future.release()
            if on_done:
                on_done(i, results[i])
            nxt = submit()
            if nxt is not None:
                running.add(nxt)
        return results
