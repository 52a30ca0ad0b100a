"""The Dask worker plugin that warms each worker's simulation kernels (imported only
where Dask is used: it subclasses ``distributed``'s ``WorkerPlugin``)."""

from __future__ import annotations

from typing import Sequence

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["WarmWorkers"]


class WarmWorkers(WorkerPlugin):
    """Run :func:`armtrack.studies.coordinator.warm_worker` on every worker of the
    cluster, those there when it is registered and every one that joins later (a worker
    that replaces a lost one starts warm, as the pool's do).

    ``idempotent``: registering it again (each sweep of a tune's evaluation does) leaves
    the workers' plugin as it is, with no second warm-up.
    """

    name = "armtrack-warm-kernels"
    idempotent = True

    def __init__(self, controllers: Sequence[str] | None = ("afnnc",)):
        self.controllers = None if controllers is None else tuple(controllers)

    def setup(self, worker) -> None:
        from armtrack.studies.coordinator import warm_worker

        warm_worker(self.controllers)
