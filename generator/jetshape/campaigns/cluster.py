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
the same jetshape installed. A cluster that cannot do the work is a
ClusterError, never a wait without end: a port out of range or a refused
connection at once, a scheduler that does not answer after
CONNECT_TIMEOUT_S, one without workers (or whose workers all leave during
a run) after WORKER_TIMEOUT_S.
"""
from __future__ import annotations

import logging
import os
import socket
import uuid
from typing import Callable, Iterator

from ..util import signals
from ..util.errors import ClusterError

RETRIES = 3
IN_PROCESS = "in-process"
CONNECT_TIMEOUT_S = 10  # for the scheduler to answer
WORKER_TIMEOUT_S = 30  # for a first worker to join, and for one to come back when all have left
POLL_S = 1.0


def _probe(address: str) -> None:
    """Refuse at once what dask would retry until its time-out: a port out of range, a refused connection.

    Only tcp:// addresses (and bare host:port, which dask reads as tcp) are
    probed; dask checks the others itself.
    """
    scheme, sep, rest = address.rpartition("://")
    if sep and scheme != "tcp":
        return
    host, colon, port_text = rest.rpartition(":")
    if not colon or not host or not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ClusterError(address, "is not a scheduler address tcp://HOST:PORT with PORT 1 .. 65535")
    try:
        socket.create_connection((host.strip("[]"), int(port_text)), timeout=CONNECT_TIMEOUT_S).close()
    except socket.timeout:
        raise ClusterError(address, f"no answer within {CONNECT_TIMEOUT_S} s") from None
    except OSError as e:  # refused, no route, unknown host
        raise ClusterError(address, e.strerror or str(e)) from None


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
            # A task's error reaches the client as its exception; what the workers would log besides is
            # noise on the user's terminal, such as the heartbeat tracebacks of a cluster stopped by a signal.
            self._cluster = LocalCluster(n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                                         processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL)
            # The scheduler, in this process, hooks a diagnosis into every garbage collection; a SIGINT
            # landing in that hook is printed as an ignored exception with its traceback (the signal
            # itself is not lost: signals.py raises it again). It only times collections: off.
            from distributed.gc import disable_gc_diagnosis

            disable_gc_diagnosis(force=True)
            self._client = Client(self._cluster)
        else:
            _probe(self.scheduler)
            try:
                self._client = Client(self.scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
            except (OSError, ValueError, TypeError) as e:  # a time-out, a malformed address
                raise ClusterError(self.scheduler, str(e) or type(e).__name__) from None
            self._wait_for_a_worker(f"no worker joined within {WORKER_TIMEOUT_S} s")
        return self

    def _workers(self) -> dict:
        return self._client.scheduler_info()["workers"]

    def _wait_for_a_worker(self, message: str) -> None:
        try:
            self._client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except (TimeoutError, OSError) as e:
            self.__exit__()
            raise ClusterError(self.scheduler, message if isinstance(e, TimeoutError) else str(e)) from None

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
        n = len(self._workers())
        where = "a local cluster" if self._cluster is not None else self.scheduler
        return f"{where} ({n} workers)"

    def map(self, fn: Callable, tasks: list[tuple], on_done: Callable | None = None) -> list:
        """[fn(*t) for t in tasks], on_done(index, result) as each comes out of results()."""
        out = []
        for i, r in enumerate(self.results(fn, tasks)):
            out.append(r)
            if on_done:
                on_done(i, r)
        return out

    def results(self, fn: Callable, tasks: list[tuple]) -> Iterator:
        """fn(*t) for each task, in task order, whatever order they finish in.

        At most `window` tasks (two per worker thread) run or wait ahead of
        the oldest result not yet taken, so however many tasks there are the
        futures and the finished results held here stay within the window.
        """
        if self.in_process:
            for t in tasks:
                signals.check()
                yield fn(*t)
            return
        from distributed import wait

        window = 2 * (sum(w["nthreads"] for w in self._workers().values()) or 1)
        run = uuid.uuid4().hex[:12]
        name = getattr(fn, "__name__", "task")
        running, finished = {}, {}
        submitted = taken = 0
        while taken < len(tasks):
            signals.check()
            while submitted < len(tasks) and submitted < taken + window:
                running[submitted] = self._client.submit(fn, *tasks[submitted], key=f"{name}-{run}-{submitted}",
                                                         retries=RETRIES, pure=False)
                submitted += 1
            try:
                done = wait(list(running.values()), timeout=POLL_S, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                if not self._workers():
                    self._wait_for_a_worker(f"every worker left and none joined again within {WORKER_TIMEOUT_S} s")
                continue
            for i in [i for i, f in running.items() if f in done]:
                future = running.pop(i)
                finished[i] = future.result()
                future.release()
            while taken in finished:
                yield finished.pop(taken)
                taken += 1
