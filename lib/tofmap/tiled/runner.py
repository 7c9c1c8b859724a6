"""Where the tiled work runs: a Dask scheduler, chosen once per comparison, with progress.

`Runner(scheduler)`: None runs a local `distributed.LocalCluster` (one single-threaded worker
per core, or `n_workers`, each limited to `memory_limit`), unless the Dask configuration names
a scheduler (``scheduler-address``: then that cluster); an address ("tcp://host:8786") runs on
that existing cluster; a `distributed.Client` is used as it is; "synchronous" and "threads"
are Dask's local schedulers (no cluster; for tests and small maps). Every stage is a list of
tasks, `map`ped with one bar step per finished task (`tofmap.progress`: stderr, terminals
only). The workers must see the scratch folder: on a remote cluster, give a shared one.
"""
from __future__ import annotations

import functools

from ..io.files import need

LOCAL = ("synchronous", "threads")


class Runner:
    """Run lists of tasks on a Dask scheduler (see the module's notes); use as a context
    manager so a cluster it started is closed.

    Examples
    --------
    >>> with Runner("synchronous") as run:
    ...     run.map(pow, [(2, 3), (3, 2)], "powers")
    [8, 9]

    Without ``with``, `close` ends a cluster the runner started (Dask's local schedulers
    have none: nothing to close):

    >>> run = Runner("synchronous")
    >>> run.workers, run.map(max, [(1, 5)])
    (1, [5])
    >>> run.close()
    """

    def __init__(self, scheduler=None, n_workers: int | None = None, memory_limit=None,
                 quiet: bool = False):
        self.scheduler, self.quiet = scheduler, quiet
        self.client = self._cluster = None
        if isinstance(scheduler, str) and scheduler in LOCAL:
            need("dask")
            return
        distributed = need("distributed")
        if scheduler is None:
            import dask

            scheduler = dask.config.get("scheduler-address", None)
        if scheduler is None:
            import os

            workers = n_workers or max(1, os.cpu_count() or 1)
            self._cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                memory_limit=memory_limit or "auto", silence_logs=50)
            self.client = distributed.Client(self._cluster)
        elif isinstance(scheduler, str):
            try:
                self.client = distributed.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                                 f"({exc})") from None
        else:
            self.client = scheduler

    @property
    def workers(self) -> int:
        """Worker threads available (1 for the synchronous scheduler)."""
        if self.client is not None:
            return max(1, sum(self.client.nthreads().values()))
        import os

        return 1 if self.scheduler == "synchronous" else (os.cpu_count() or 1)

    def map(self, fn, args: list, desc: str = "") -> list:
        """[fn(*a) for a in args], as Dask tasks, in order; a task's error is raised as it is."""
        from ..progress import progress

        if not args:
            return []
        with progress(len(args), desc, "task", self.quiet) as bar:
            if self.client is None:
                import dask
                from dask.callbacks import Callback

                # a partial is opaque to dask: the arguments (arrays, boxes) are not traversed
                tasks = [dask.delayed(functools.partial(fn, *a), pure=False)() for a in args]

                class _Bar(Callback):
                    def _posttask(self, key, result, dsk, state, id):
                        bar.update()

                with _Bar():
                    return list(dask.compute(*tasks, scheduler=self.scheduler))
            from distributed import as_completed

            futures = [self.client.submit(functools.partial(fn, *a), pure=False) for a in args]
            try:
                for future in as_completed(futures):
                    if future.status == "error":
                        future.result()  # raises the task's own exception
                    bar.update()
                return self.client.gather(futures)
            finally:
                for future in futures:
                    future.release()

    def close(self) -> None:
        if self._cluster is not None:
            self.client.close()
            self._cluster.close()
            self.client = self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


__all__ = ["Runner", "LOCAL"]
