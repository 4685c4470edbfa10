"""Where the runs of a study or a robustness analysis go: dask.distributed or this process.

Shared by :mod:`auvopt.experiments.study` and :mod:`auvopt.experiments.robustness`; it imports
neither the planners nor dask (dask is imported when a client is made), so the command line can
build its parser without them.
"""

from __future__ import annotations

__all__ = ["SYNC", "ClientFor", "check_scheduler"]

SYNC = "sync"
"""``scheduler=SYNC`` runs every task in this process, one after the other (no dask)."""


def check_scheduler(scheduler) -> None:
    """Raise ``ValueError`` unless ``scheduler`` is None, a string (``"sync"`` or an address) or
    a ``distributed.Client``."""
    if scheduler is None or isinstance(scheduler, str):
        return
    from distributed import Client

    if not isinstance(scheduler, Client):
        raise ValueError(
            f"scheduler = {scheduler!r}: expected None, 'sync', an address or a Client"
        )


class ClientFor:
    """Context manager: a ``distributed.Client`` for ``scheduler`` (see
    :func:`auvopt.experiments.study.study`).

    ``processes=False``: the LocalCluster's workers are threads of this process (no start-up of
    worker processes)."""

    def __init__(self, scheduler, n_workers, processes: bool = True):
        self.scheduler, self.n_workers, self.processes = scheduler, n_workers, processes
        self._own: list = []

    def __enter__(self):
        from distributed import Client, LocalCluster

        if isinstance(self.scheduler, Client):
            return self.scheduler
        if self.scheduler is None:
            cluster = LocalCluster(
                n_workers=self.n_workers,
                threads_per_worker=1,
                processes=self.processes,
                dashboard_address=None,
            )
            self._own.append(cluster)
            client = Client(cluster)
        else:
            client = Client(self.scheduler, timeout="10s")
        self._own.insert(0, client)
        return client

    def __exit__(self, *exc):
        for obj in self._own:
            obj.close()
        return False
