"""Jobs run through Dask distributed: an embedded ``LocalCluster``, a cluster at an address, or this process.

A :class:`Jobs` context runs one function over a list of picklable jobs and hands back each job's outcome as
it finishes. With one worker (or ``serial``) no cluster is made and the jobs run here, in order; otherwise a
``LocalCluster`` of worker processes (one thread each) is started for the context, or a ``dask.distributed``
client connects to ``scheduler``. Dask reruns the job of a worker that died on another worker; a job that
keeps killing workers comes back as its exception. Nothing of Dask is imported until a cluster is asked for.
"""

from __future__ import annotations

import logging
import os
import re
import sys
from typing import Callable, Iterable

__all__ = ["Jobs", "SchedulerUnreachable"]

#: A scheduler address: ``tcp://host:port`` (or tls, ws, wss), or ``host:port``.
ADDRESS = re.compile(r"^((tcp|tls|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[^:/\s\[\]]+):\d{1,5}$")
#: Seconds to wait for a scheduler given by address before calling it unreachable (environment variable
#: ``SWARMPLAN_CONNECT_TIMEOUT`` overrides it).
CONNECT_TIMEOUT = 5.0


class SchedulerUnreachable(RuntimeError):
    """No Dask scheduler answered at the address given."""


class _Tidy:
    """A Dask worker plugin: when a worker closes (the cluster stopped, Ctrl-C), the temporary files of the
    atomic writes it has in progress (roadmap cache files) are removed, as a pool worker's SIGTERM does."""

    name = "swarmplan-tidy"

    def setup(self, worker) -> None:
        """Nothing to set up."""

    def teardown(self, worker) -> None:
        """Remove the worker's temporary files of writes under way."""
        from .files import discard_in_flight

        discard_in_flight()


class Jobs:
    """Where jobs run: ``with Jobs(workers=2) as jobs: jobs.run(fn, items, done)``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the embedded ``LocalCluster``; default the number
        of cores. 1 runs the jobs in this process (as ``serial``).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); ``workers``
        is then not used.
    serial : bool, optional
        Run the jobs in this process, one after the other, with no cluster.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, serial: bool = False):
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be at least 1 (got {workers})")
        self.scheduler = scheduler
        self.serial = scheduler is None and (serial or workers == 1)
        self.workers = workers or os.cpu_count() or 1
        self.client = None
        self.cluster = None

    @property
    def mode(self) -> str:
        """``serial``, ``local N`` or the scheduler's address."""
        if self.serial:
            return "serial"
        return self.scheduler if self.scheduler else f"local {self.workers}"

    def __enter__(self) -> "Jobs":
        if self.serial:
            return self
        from distributed import Client, LocalCluster

        if self.scheduler:
            if not ADDRESS.match(self.scheduler):
                raise SchedulerUnreachable(f"{self.scheduler}: not a scheduler address (give tcp://host:8786)")
            try:
                timeout = float(os.environ.get("SWARMPLAN_CONNECT_TIMEOUT", CONNECT_TIMEOUT))
                self.client = Client(self.scheduler, timeout=timeout, set_as_default=False)
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                raise SchedulerUnreachable(f"{self.scheduler}: no Dask scheduler answers there ({_short(exc)})") from None
            self._tidy()
            return self
        import dask

        # the workers' statistical profiler samples every 10 ms, and Dask's MALLOC_TRIM_THRESHOLD_=65536 makes
        # glibc hand freed memory back at once: time a planning trial does not have (docs/design/study.md,
        # 'Workers as fast as the serial process'); None unsets the variable, a user's own value is kept
        with dask.config.set({"distributed.worker.profile.enabled": False,
                              "distributed.worker.multiprocessing-method": _start_method(dask),
                              "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                        dashboard_address=":0", silence_logs=logging.ERROR)
        self.client = Client(self.cluster, set_as_default=False)
        self._tidy()
        return self

    def _tidy(self) -> None:
        from distributed.diagnostics.plugin import WorkerPlugin

        plugin = type("SwarmplanTidy", (_Tidy, WorkerPlugin), {})
        self.client.register_plugin(plugin())

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def worker_pids(self) -> dict[str, int]:
        """The process id of each of the cluster's workers, by worker address (none when serial)."""
        if self.client is None:
            return {}
        return dict(self.client.run(os.getpid))

    def run(self, fn: Callable, items: Iterable, done: Callable[[int, bool, object], None], *, name: str = "job",
            costs: Iterable[float] | None = None) -> None:
        """Run ``fn(item)`` for every item; ``done(index, ok, value)`` as each finishes (in this process).

        ``ok`` is False when the job raised (or kept killing its workers): ``value`` is then the exception.
        In serial mode an exception of ``fn`` is handed over the same way. An exception of ``done``, or an
        interruption (Ctrl-C), cancels the jobs not yet finished and is raised. ``costs`` (a guess of each
        job's work) makes a cluster start the dearest jobs first, so that no long job is left for the end
        while the other workers idle; results do not depend on it.
        """
        items = list(items)
        if self.serial:
            for i, item in enumerate(items):
                try:
                    value, ok = fn(item), True
                except Exception as exc:  # the job's failure is its outcome
                    value, ok = exc, False
                done(i, ok, value)
            return
        from distributed import as_completed

        costs = [0.0] * len(items) if costs is None else list(costs)
        # dearest first: a job's priority is the rank of its cost (Dask runs higher priorities first)
        rank = {i: r for r, i in enumerate(sorted(range(len(items)), key=lambda i: (costs[i], -i)))}
        futures = [self.client.submit(fn, item, key=f"{name}-{i}-{os.getpid()}-{id(items)}", pure=False,
                                      priority=rank[i])
                   for i, item in enumerate(items)]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures, loop=self.client.loop):
                if future.status == "finished":
                    done(index[future.key], True, future.result())
                else:
                    done(index[future.key], False, future.exception())
                future.release()
        except BaseException:
            self.client.cancel(futures)
            raise


def _start_method(dask) -> str:
    """How the embedded cluster starts its workers: ``fork`` on Linux, so that a worker begins with the planner
    this process has already imported (docs/design/study.md, 'Workers forked'); elsewhere, or when the user's
    Dask config names another method than the default ``spawn``, that one."""
    chosen = dask.config.get("distributed.worker.multiprocessing-method", "spawn")
    return "fork" if chosen == "spawn" and sys.platform.startswith("linux") else chosen


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."
