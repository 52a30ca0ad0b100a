"""Running a sweep: a work of the one coordinator, on any ``concurrent.futures``-style executor.

The coordinator walks :meth:`Sweep.runs` lazily, skips runs the store already holds,
submits batches of runs to the executor (a bounded number in flight, so its memory does
not grow with the sweep), and commits each finished run to the store. A task names its
runs by ``(controller, grid index, draw index)`` beside the sweep itself (its normalized
JSON, a few kB, sent with every task, so that a worker that joins late, or replaces a
lost one, has all it needs) and the sha256 of the robot files (a worker refuses a file
edited since the store was made): each worker rebuilds the sweep once and each run's
scenario from it. Workers send back a small record (metrics, status, wall time): time
series never travel back (with ``series = true`` the worker writes them itself to
``DIR/series/<run_id>.npz``, through a temporary name and a rename).

A run's own failure (it raised, diverged, exceeded the limits) is stored with its
status. A run lost with its worker is never stored as the controller's: it is sent again,
alone, up to :data:`MAX_LOSSES` times in all; if its worker died each time while other runs
finished in between, the run itself kills workers (a segfault, out of memory on that
plant) and is stored ``failed``; if no run finished in between, the machines are at fault
and the sweep stops with :class:`~armtrack.errors.InfrastructureError`, as it does at once
when the local pool breaks, when the Dask scheduler is lost, or when no Dask worker is
left for ``worker_timeout_s``. The same command then resumes.

The loop, the loss rule and the machines are the one coordinator's
(:mod:`armtrack.studies.coordinator`); a sweep is a work it drives. Executors: a local
process pool (default, all cores: :func:`~armtrack.studies.coordinator.process_pool`,
whose workers end with their coordinator), a Dask ``distributed.Client``
(:func:`dask_executor` makes one on loopback, or connects over ``tcp://`` or ``tls://``),
or any object with ``submit(fn, *args) -> Future``.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
import traceback
from concurrent.futures import Executor
from pathlib import Path
from typing import Callable

from armtrack._validate import check_workers
from armtrack.errors import InfrastructureError, InputError
from armtrack.sim.result import RunStatus
from armtrack.studies.coordinator import (MAX_LOSSES, ClusterWatch, Coordinator, DaskTasks, LossRule, Task, lost_record,
                                          machines, process_pool, warm_worker, what, worker_sweep, with_user_modules)
from armtrack.studies.store import RunStore, StoreError
from armtrack.studies.sweep import SCHEMA_VERSION, RunSpec, Sweep, file_digests

__all__ = ["run", "run_one", "run_batch", "warm_worker", "SweepSummary", "dask_executor", "scheduler_url", "is_loopback",
           "require_distributed",
           # the coordinator's, named here too
           "MAX_LOSSES", "LossRule", "ClusterWatch", "DaskTasks", "lost_record", "process_pool", "with_user_modules"]


# ------------------------------------------------------------------------------ worker
def run_one(spec: RunSpec, metric_entries: dict, base_dir: str | None, series_dir: str | None) -> dict:
    """Simulate one run and measure it; never raises (a failure is a ``failed`` record)."""
    from armtrack.errors import SimulationError
    from armtrack.scenario import parse_scenario, resolve
    from armtrack.scenario.metrics import default_metric_specs, measure, resolve_specs
    from armtrack.studies.sweep import _spec

    t0 = time.perf_counter()
    rec = {"run_id": spec.run_id, "controller": spec.controller, "params": spec.params}
    try:
        sc = resolve(parse_scenario(spec.scenario_dict), base_dir=Path(base_dir) if base_dir else None)
        try:
            result = sc.run()
        except SimulationError as exc:
            result = exc.partial
        named = [_spec(k, v) for k, v in metric_entries.items()]
        specs = resolve_specs(named, sc) if named else default_metric_specs(sc)
        rec["metrics"] = measure(result, specs)
        rec["status"] = result.status.value
        rec["reference_outside_limits"] = sc.reference_outside_limits
        rec["error"] = result.message if result.status != RunStatus.OK else ""
        if series_dir:
            path = Path(series_dir) / f"{spec.run_id}.npz"
            tmp = path.with_name(f".{spec.run_id}.{os.getpid()}.tmp.npz")
            result.save(tmp)
            os.replace(tmp, path)
    except Exception as exc:  # a study goes on: the run is recorded as failed, with why
        rec["metrics"] = {}
        rec["status"] = RunStatus.FAILED.value
        last = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        where = f" ({Path(last.filename).name}:{last.lineno})" if last else ""
        rec["error"] = f"{type(exc).__name__}: {exc}{where}"
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def run_batch(sweep_json: str, items: list, metric_entries: dict, base_dir: str | None,
              series_dir: str | None, files: dict | None = None) -> list[dict]:
    """Several small runs in one task (one round trip to the executor for all of them).

    ``items``: ``(controller, grid index, draw index, run id)`` of each run of ``sweep_json`` (the
    sweep's :meth:`~Sweep.normalized` form as JSON). A task carries these instead of every
    run's scenario: a Dask scheduler in the coordinating process (``--dask-local``) keeps
    what it was sent, and full scenarios made it grow with every run.
    ``files``: ``{path: sha256}`` the runs' files must still have.

    Raises
    ------
    StoreError
        If a file of ``files`` changed or cannot be read here.
    """
    if files:
        try:
            now = file_digests(files)
        except OSError as exc:
            raise StoreError(f"robot file {exc.filename} cannot be read by the worker on {os.uname().nodename} "
                             f"({exc.strerror})") from None
        for path, digest in files.items():
            if now[path] != digest:
                raise StoreError(f"robot file {path} changed since this store was created (the worker read sha256 "
                                 f"{now[path][:12]}…, the store holds {digest[:12]}…): put it back, or run the sweep "
                                 "into another --out folder")
    sweep = worker_sweep(sweep_json, base_dir)
    records = []
    for c, gi, di, run_id in items:
        spec = sweep.spec(c, gi, di)
        if spec.run_id != run_id:  # never run another scenario under this run's id
            records.append({"run_id": run_id, "controller": c, "params": {"grid": gi, "draw": di}, "metrics": {},
                            "status": RunStatus.FAILED.value, "wall_s": 0.0,
                            "error": f"the worker rebuilt run {spec.run_id} for ({c}, grid {gi}, draw {di}), "
                                     f"not {run_id}: the sweep did not survive its round trip"})
            continue
        records.append(run_one(spec, metric_entries, base_dir, series_dir))
    return records


# ------------------------------------------------------------------------------ coordinator
class SweepSummary(dict):
    """``{"total", "done", "skipped", "ok", "limits_exceeded", "diverged", "failed",
    "retried", "wall_s"}`` (``retried``: runs sent again after their worker was lost)."""


def run(sweep: Sweep, out, executor: Executor | None = None, *, workers: int | None = None,
        progress: Callable[[int, int, int], None] | None = None, batch_size: int | None = None,
        wait: bool = False, worker_timeout_s: float = 60.0, resume: str | None = None) -> SweepSummary:
    """Run every run of ``sweep`` not yet in ``out/runs.sqlite``; resumable.

    Parameters
    ----------
    sweep : Sweep
    out : path of the output folder (created; holds ``runs.sqlite`` and ``series/``)
    executor : concurrent.futures.Executor or dask Client, optional
        Default: a local process pool of ``workers`` processes (default all cores), each
        warmed once (:func:`warm_worker`).
    workers : int, optional
        Pool size, or the parallelism assumed for an executor given without it.
    progress : callable ``(done, failed, total)``, optional
        Called after every committed run (and once at the start), with the counts over the
        whole sweep, runs finished in earlier sessions included.
    batch_size : int, optional
        Runs per task; default ``ceil(pending / (8 · workers))`` capped to 1…8.
    wait : bool
        If another sweep writes into ``out``, wait until it ends (then resume what it
        left) instead of raising :class:`~armtrack.studies.StoreBusyError`.
    worker_timeout_s : float
        With Dask: how long to wait for a worker when the cluster has none, before
        stopping with :class:`~armtrack.errors.InfrastructureError` [s].
    resume : str, optional
        The command that resumes this sweep, quoted in an ``InfrastructureError``.

    Returns
    -------
    SweepSummary

    Raises
    ------
    StoreBusyError
        If another sweep writes into ``out`` (and not ``wait``).
    StoreError
        If ``out`` holds another sweep's store, another schema, or a corrupt file, or a
        robot file changed since the store was created.
    InfrastructureError
        If the machines failed (see the module's docstring); every stored run is complete.
    """
    check_workers(workers)
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise InputError(f"batch_size: must be an integer >= 1, got {batch_size!r}")
    if not isinstance(worker_timeout_s, (int, float)) or not worker_timeout_s > 0:
        raise InputError(f"worker_timeout_s: must be a number > 0 [s], got {worker_timeout_s!r}")
    out = Path(out)
    t_start = time.perf_counter()
    files = file_digests(sweep.files)
    total = len(sweep)
    store = RunStore(out, sweep.hash, sweep=sweep.normalized(), schema_version=SCHEMA_VERSION, base_dir=sweep.base_dir,
                     files=files, total=total, wait=wait)
    try:
        return _run(sweep, store, out, executor, workers, progress, batch_size, worker_timeout_s, resume, files,
                    t_start)
    finally:
        store.close()


class _SweepWork:
    """A sweep as the coordinator's work: batches of the runs the store lacks, walked
    lazily; lost runs sent again one per task, first."""

    def __init__(self, sweep, store, summary, failed, progress, batch_size, series_dir, files):
        self.store, self.summary, self.failed, self.progress = store, summary, failed, progress
        self.total = len(sweep)
        self.batches = self._batches(sweep, batch_size)
        self.exhausted = False
        self.retry: list = []  # lost runs, sent again one per task
        base_dir = str(sweep.base_dir) if sweep.base_dir else None
        # (key order kept: the grid's key order fixes its product order, hence the grid indices)
        self.args = (json.dumps(sweep.normalized()), sweep.metrics["named"], base_dir, series_dir, files)

    def _batches(self, sweep, batch_size):
        batch = []
        for spec in sweep.runs():
            if self.store.has(spec.run_id):
                continue
            batch.append(spec)
            if len(batch) >= batch_size:
                yield batch
                batch = []
        if batch:
            yield batch

    def next_task(self) -> Task | None:
        if self.retry:
            specs = [self.retry.pop(0)]
        elif self.exhausted:
            return None
        else:
            specs = next(self.batches, None)
            if specs is None:
                self.exhausted = True
                return None
        sweep_json, entries, base_dir, series_dir, files = self.args
        items = [(sp.controller, sp.grid_index, sp.draw_index, sp.run_id) for sp in specs]
        return Task(run_batch, (sweep_json, items, entries, base_dir, series_dir, files),
                    [(sp.run_id, sp.controller, sp.params) for sp in specs], specs)

    def commit(self, task: Task, rec: dict) -> None:
        self.store.add(rec)
        self.summary["done"] += 1
        self.summary[rec["status"]] += 1
        if RunStatus(rec["status"]).is_failure:
            self.failed += 1
        if self.progress:
            self.progress(self.summary["done"], self.failed, self.total)

    def resend(self, task: Task, run_id: str) -> None:
        self.retry.append(next(sp for sp in task.tag if sp.run_id == run_id))
        self.summary["retried"] += 1

    def left(self) -> tuple[int, int, str]:
        return self.total - self.summary["done"], self.total, "runs"

    def finished(self) -> bool:
        return self.exhausted and not self.retry


def _run(sweep, store, out, executor, workers, progress, batch_size, worker_timeout_s, resume, files, t_start):
    series_dir = None
    if sweep.series:
        (out / "series").mkdir(exist_ok=True)
        series_dir = str((out / "series").resolve())
    total = len(sweep)
    done, failed = store.count()
    summary = SweepSummary(total=total, done=done, skipped=done, ok=0, limits_exceeded=0, diverged=0, failed=0,
                           retried=0)
    if progress:
        progress(done, failed, total)
    if done >= total:
        summary["wall_s"] = time.perf_counter() - t_start
        return summary
    where = machines(executor, workers)
    try:
        if batch_size is None:
            batch_size = max(1, min(8, math.ceil((total - done) / (8 * where.workers))))
        work = _SweepWork(sweep, store, summary, failed, progress, batch_size, series_dir, files)
        Coordinator(where, resume or f"run the same sweep into {out} again", worker_timeout_s).drive(work)
    finally:
        where.close()
    summary["wall_s"] = time.perf_counter() - t_start
    return summary


#: Schemes ``dask_executor`` connects with: plain TCP, or TLS (``distributed.Security``).
SCHEMES = ("tcp", "tls")


def scheduler_url(url: str, name: str = "scheduler") -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a scheduler URL ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.

    Raises
    ------
    InputError
        Naming ``name`` and the URL, for any other scheme, no host, or no port in 1…65535.
    """
    from urllib.parse import urlsplit

    expected = f"{name}: expected tcp://HOST:PORT or tls://HOST:PORT, got {url!r}"
    try:
        parts = urlsplit(url.strip())
        port = parts.port
    except ValueError:  # a port that is not a number, a bracket left open
        raise InputError(expected) from None
    if parts.scheme not in SCHEMES or not parts.hostname or port is None or not 0 < port < 65536 \
            or parts.path or parts.query or parts.fragment or parts.username or parts.password:
        raise InputError(expected)
    return parts.scheme, parts.hostname, port


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine's loopback interface (``localhost``, 127.0.0.0/8,
    ::1); a name is not resolved."""
    import ipaddress

    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def require_distributed():
    """The ``distributed`` module.

    Raises
    ------
    InputError
        If ``dask[distributed]`` is not installed (says how to install it).
    """
    try:
        import distributed
    except ImportError:
        raise InputError("Dask is not installed: pip install 'armtrack[cluster]' (dask[distributed])") from None
    return distributed


def dask_executor(*, scheduler: str | None = None, local_workers: int | None = None, security=None,
                  dashboard: bool = False):
    """A Dask ``distributed.Client`` on ``scheduler`` (``tcp://HOST:PORT`` or
    ``tls://HOST:PORT``) or on a new ``LocalCluster`` of ``local_workers`` single-threaded
    processes, whose scheduler, workers and dashboard listen on 127.0.0.1 only.

    Parameters
    ----------
    scheduler : str, optional
    local_workers : int, optional
    security : distributed.Security, optional
        TLS certificates for ``tls://`` (default: Dask's config, ``distributed.comm.tls``).
    dashboard : bool
        Start the local cluster's dashboard (on 127.0.0.1, a free port); off by default.

    Raises
    ------
    InputError
        If ``dask[distributed]`` is not installed (says how to install it), the URL is not
        one of :func:`scheduler_url`'s, or ``tls://`` is given without certificates.
    InfrastructureError
        If the scheduler cannot be reached within Dask's connect timeout
        (``distributed.comm.timeouts.connect``).
    """
    distributed = require_distributed()
    Client, LocalCluster, Security = distributed.Client, distributed.LocalCluster, distributed.Security
    import dask

    if scheduler:
        scheme, _, _ = scheduler_url(scheduler)
        security = security if security is not None else Security()  # Security() reads Dask's config
        if scheme == "tls" and not (security.tls_ca_file and security.tls_client_cert):
            raise InputError(f"security: {scheduler} needs TLS certificates (the CA file, this client's "
                             "certificate and key): none given, none in Dask's config distributed.comm.tls")
        timeout = dask.config.get("distributed.comm.timeouts.connect")
        try:
            return Client(scheduler, security=security, timeout=timeout)
        except (OSError, TimeoutError) as exc:  # refused, timed out, the TLS handshake failed
            cause = f"cannot reach the Dask scheduler at {scheduler} within {timeout} ({what(exc)})"
            raise InfrastructureError(cause, cause=cause) from None
        except Exception as exc:  # noqa: BLE001 - what answers there is not a Dask scheduler (seen: a 3 EiB frame)
            cause = f"no Dask scheduler answers at {scheduler} ({what(exc)})"
            raise InfrastructureError(cause, cause=cause) from None
    # allowed-failures 0: a task whose worker dies comes back to the coordinator at once,
    # which sends it again itself and tells a run that kills workers from a lost cluster.
    # The scheduler serves HTTP even without its dashboard (/info pages, metrics): without
    # one it serves no page, and every server listens on loopback, on a free port.
    config = {"distributed.scheduler.allowed-failures": 0}
    if not dashboard:
        config["distributed.scheduler.http.routes"] = []
    with dask.config.set(config):
        cluster = LocalCluster(n_workers=int(local_workers or os.cpu_count() or 1), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0" if dashboard else None,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, silence_logs=logging.CRITICAL)
    return Client(cluster)
