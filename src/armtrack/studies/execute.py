"""Running a sweep: one coordinator, any ``concurrent.futures``-style executor.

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

Executors: a local :class:`~concurrent.futures.ProcessPoolExecutor` (default, all cores;
built by :func:`process_pool`, whose workers end with their coordinator), a Dask
``distributed.Client`` (run through :class:`DaskTasks`; its ``get_executor()`` is taken
too; :func:`dask_executor` makes one on loopback, or connects over ``tcp://`` or
``tls://``), or any object with ``submit(fn, *args) -> Future``.
"""

from __future__ import annotations

import functools
import json
import logging
import math
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, InvalidStateError, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from pathlib import Path
from typing import Callable

from armtrack._validate import check_workers
from armtrack.errors import ArmtrackError, InfrastructureError, InputError
from armtrack.sim.result import RunStatus
from armtrack.studies.store import RunStore, StoreError
from armtrack.studies.sweep import SCHEMA_VERSION, RunSpec, Sweep, file_digests

__all__ = ["run", "run_one", "warm_worker", "SweepSummary", "dask_executor", "MAX_LOSSES", "LossRule", "ClusterWatch",
           "lost_record", "process_pool", "scheduler_url", "is_loopback", "require_distributed"]

#: Times a run may be lost with its worker before it is stored ``failed`` (other runs
#: finished meanwhile) or the sweep stops (none did).
MAX_LOSSES = 3


# ------------------------------------------------------------------------------ the local pool
def process_pool(workers: int, *, start_method: str = "spawn", initializer: Callable | None = None,
                 initargs: tuple = ()) -> ProcessPoolExecutor:
    """The one recipe of a local process pool: ``workers`` processes that end with their
    coordinator, however it dies (``kill -9``, the out-of-memory killer).

    A pool worker holds both ends of its call queue's pipe, so it never sees its parent
    go; on Linux each worker asks the kernel for SIGKILL when its parent dies
    (``PR_SET_PDEATHSIG``). The kernel sends it when the *thread* that started the worker
    ends, so every worker is started here, by the thread that owns the pool, not later by
    whichever thread submits first (reproduce's feeder threads). multiprocessing's
    resource tracker ends by itself once no process holds its pipe.

    Parameters
    ----------
    workers : int, number of processes
    start_method : ``"spawn"`` or ``"fork"``
    initializer, initargs : called in each worker once started, as ProcessPoolExecutor's
    """
    import multiprocessing as mp

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(start_method),
                               initializer=_pool_worker_start,
                               initargs=(os.getpid(), initializer, initargs, user_modules()))
    # back-to-back submissions find no idle worker, so each starts one (a process takes far
    # longer to start than this loop); their results are not waited for
    for _ in range(workers):
        pool.submit(os.getpid)
    return pool


def _pool_worker_start(parent_pid: int, initializer, initargs, modules: tuple[str, ...] = ()) -> None:
    import sys

    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before the request was made
            os._exit(1)
    import_user_modules(modules)  # before the initializer: it may make the user's controller
    if initializer is not None:
        initializer(*initargs)


# ------------------------------------------------------------------------------ the user's modules
# Kept apart from the coordinator: the modules given with --import (armtrack._user_modules)
# reach every worker, the pool's through its initializer, Dask's with every task.
def user_modules() -> tuple[str, ...]:
    """The user's modules this process imported (``--import``): what every worker imports."""
    from armtrack._user_modules import imported

    return imported()


def import_user_modules(modules: tuple[str, ...], where: str = "") -> None:
    """Import the user's ``modules`` in a worker (nothing to do when there are none)."""
    if modules:
        from armtrack._user_modules import import_modules

        import_modules(modules, where=where)


def with_user_modules(modules: tuple[str, ...], fn, *args):
    """``fn(*args)`` once the user's ``modules`` are imported here (a Dask task: a worker
    that joins late, or replaces a lost one, imports them with its first task)."""
    import_user_modules(modules, where=f"on the Dask worker at {os.uname().nodename}")
    return fn(*args)


# ------------------------------------------------------------------------------ worker
def warm_worker() -> None:
    """Import and compile (or load from numba's cache) the simulation kernels once per
    worker process, before its first task: a 10 ms planar2 run."""
    from armtrack.sim import warm_up

    warm_up(["afnnc"])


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


@functools.lru_cache(maxsize=4)
def _worker_sweep(sweep_json: str, base_dir: str | None) -> Sweep:
    """The sweep of a task, rebuilt once per worker process from its normalized JSON."""
    return Sweep.from_normalized(json.loads(sweep_json), Path(base_dir) if base_dir else None)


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
    sweep = _worker_sweep(sweep_json, base_dir)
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


def _n_workers(executor, workers: int | None, client=None) -> int:
    if workers:
        return int(workers)
    if client is not None:
        try:
            info = client.scheduler_info()["workers"]
            return max(1, sum(w.get("nthreads", 1) for w in info.values()))
        except Exception:  # noqa: BLE001 - any failure: fall back to a guess
            return 1
    return int(getattr(executor, "_max_workers", 0) or os.cpu_count() or 1)


class DaskTasks:
    """``submit(fn, *args) -> concurrent.futures.Future`` on a Dask ``Client``, each call
    one task (``pure=False``: a run sent again gets a new key, never the lost task's).

    Not ``Client.get_executor()``: the futures of that executor stay pending for ever when
    a task finished, lost the worker holding its result, and erred when recomputed (every
    worker killed at once did it), so a study waited for ever. Here the Dask future's own
    done-callback fetches the outcome, and whatever it is (result, error, loss) reaches the
    returned future.
    """

    def __init__(self, client):
        self.client = client

    def submit(self, fn, *args):
        modules = user_modules()  # the user's modules (--import) go with every task
        if modules:
            fn, args = with_user_modules, (modules, fn, *args)
        dask_future = self.client.submit(fn, *args, pure=False)
        future = Future()
        future.add_done_callback(lambda f: dask_future.cancel() if f.cancelled() else None)
        dask_future.add_done_callback(functools.partial(_transmit, future))
        return future


def _transmit(future: Future, dask_future) -> None:
    """Called in a thread of the Dask client once ``dask_future`` is done."""
    if future.done():  # cancelled by the coordinator
        return
    try:
        try:
            result = dask_future.result()
        except BaseException as exc:  # noqa: BLE001 - every outcome reaches the coordinator
            future.set_exception(exc)
        else:
            future.set_result(result)
    except InvalidStateError:  # the coordinator cancelled it meanwhile (it stops): nothing to tell
        pass


def _as_executor(executor):
    """``(executor, Dask client or None)``: a Dask ``Client`` becomes :class:`DaskTasks`,
    its workers warmed first."""
    if hasattr(executor, "submit") and hasattr(executor, "scheduler_info"):
        executor.run(warm_worker)
        return DaskTasks(executor), executor
    client = getattr(executor, "_client", None)  # a Client's get_executor() given directly
    return executor, client if hasattr(client, "scatter") else None


def _what(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return type(exc).__name__ + (f": {text[0]}" if text else "")


def _lost_machine(exc: BaseException | None, client, own: bool) -> str | None:
    """What ``exc`` (from a task or a submission; None: nothing answers) says was lost for
    good, or None if the task alone was lost (its worker died, it was cancelled) and may be
    sent again."""
    why = f" ({_what(exc)})" if exc is not None else ""
    if isinstance(exc, BrokenExecutor):
        return f"a process of the local pool died{why}" if own else f"the executor broke{why}"
    if client is not None:
        status = getattr(client, "status", "running")
        if type(exc).__name__ == "ClosedClientError" or status != "running":
            address = getattr(getattr(client, "scheduler", None), "address", "?")
            return f"lost the Dask scheduler at {address} (it stopped answering)"
    if isinstance(exc, RuntimeError) and "after shutdown" in str(exc):
        return f"the executor was shut down{why}"
    return None


def _dask_workers(client) -> int | None:
    try:
        return len(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 - the scheduler itself is unreachable: said elsewhere
        return None


class LossRule:
    """The retry rule for runs lost with their worker, shared by sweeps and the tuner.

    A lost run is sent again, alone, until it was lost :data:`MAX_LOSSES` times; then, if
    other runs finished since its first loss, it is the run that kills its workers
    (``"failed"``: store it so); if none did, the machines are at fault (``"stop"``).
    """

    def __init__(self):
        self.commits = 0  # runs finished in this session
        self._losses: dict[str, tuple[int, int]] = {}  # run id -> (commits at its first loss, times lost)

    def finished(self, run_id: str) -> None:
        """A run came back with its record."""
        self._losses.pop(run_id, None)
        self.commits += 1

    def lost(self, run_id: str) -> str:
        """``"retry"``, ``"failed"`` or ``"stop"`` for a run whose task was lost."""
        first, n = self._losses.pop(run_id, (self.commits, 0))
        n += 1
        if n < MAX_LOSSES:
            self._losses[run_id] = (first, n)
            return "retry"
        return "failed" if self.commits > first else "stop"

    @staticmethod
    def stop_cause(run_id: str, exc: BaseException) -> str:
        return (f"run {run_id} was lost with its worker {MAX_LOSSES} times and no run finished in between "
                f"(last: {_what(exc)})")


def lost_record(run_id: str, controller: str, params: dict, exc: BaseException) -> dict:
    """The ``failed`` record of a run that killed its worker :data:`MAX_LOSSES` times."""
    return {"run_id": run_id, "controller": controller, "params": params, "metrics": {},
            "status": RunStatus.FAILED.value, "wall_s": 0.0,
            "error": f"worker died running it ×{MAX_LOSSES} (last: {_what(exc)})"}


class ClusterWatch:
    """Whether the machines of a study are gone for good: the local pool broke, the Dask
    scheduler was lost, or no Dask worker has been there for ``worker_timeout_s``."""

    def __init__(self, client, own: bool, worker_timeout_s: float):
        self.client, self.own, self.timeout_s = client, own, worker_timeout_s
        self._no_worker_since = None

    def cause(self, exc: BaseException | None) -> str | None:
        """What the loss of a task (its exception) says was lost for good, or None."""
        return _lost_machine(exc, self.client, self.own)

    def idle(self) -> str | None:
        """Called when no task finished for a while: why the study must stop, or None."""
        client = self.client
        if client is None:
            return None
        if getattr(client, "status", "running") != "running":
            return _lost_machine(None, client, self.own)
        if _dask_workers(client) == 0:
            self._no_worker_since = self._no_worker_since or time.monotonic()
            if time.monotonic() - self._no_worker_since > self.timeout_s:
                return f"every Dask worker was lost and none came back within {self.timeout_s:g} s"
        else:
            self._no_worker_since = None
        return None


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
    own = executor is None
    if own:
        # spawn: workers start clean (no copy of the coordinator's state), warm once
        executor = process_pool(workers or os.cpu_count() or 1, initializer=warm_worker)
        client = None
    else:
        executor, client = _as_executor(executor)
    n_workers = _n_workers(executor, workers, client)
    pending_total = total - done
    if batch_size is None:
        batch_size = max(1, min(8, math.ceil(pending_total / (8 * n_workers))))
    max_in_flight = 2 * n_workers
    entries = sweep.metrics["named"]
    base_dir = str(sweep.base_dir) if sweep.base_dir else None
    # (key order kept: the grid's key order fixes its product order, hence the grid indices)
    sweep_json = json.dumps(sweep.normalized())

    def batches():
        batch = []
        for spec in sweep.runs():
            if store.has(spec.run_id):
                continue
            batch.append(spec)
            if len(batch) >= batch_size:
                yield batch
                batch = []
        if batch:
            yield batch

    def stop(cause: str, exc: BaseException | None = None):
        remaining = total - summary["done"]
        how = resume or f"run the same sweep into {out} again"
        raise InfrastructureError(f"{cause}; {remaining} of {total} runs still to do (every stored run is complete); "
                                  f"to resume: {how}", cause=cause, remaining=remaining) from exc

    def commit(rec):
        nonlocal failed
        store.add(rec)
        summary["done"] += 1
        summary[rec["status"]] += 1
        if RunStatus(rec["status"]).is_failure:
            failed += 1
        if progress:
            progress(summary["done"], failed, total)

    losses = LossRule()
    watch = ClusterWatch(client, own, worker_timeout_s)
    retry: list = []  # lost runs, sent again one per task

    def lost(specs, exc):
        for s in specs:
            verdict = losses.lost(s.run_id)
            if verdict == "retry":
                retry.append(s)
                summary["retried"] += 1
            elif verdict == "failed":
                commit(lost_record(s.run_id, s.controller, s.params, exc))
            else:
                stop(losses.stop_cause(s.run_id, exc), exc)

    def submit(specs):
        items = [(sp.controller, sp.grid_index, sp.draw_index, sp.run_id) for sp in specs]
        try:
            fut = executor.submit(run_batch, sweep_json, items, entries, base_dir, series_dir, files)
        except Exception as exc:  # noqa: BLE001 - the executor itself is gone
            stop(watch.cause(exc) or f"the executor refused a task ({_what(exc)})", exc)
        in_flight[fut] = specs

    it = batches()
    in_flight: dict = {}
    try:
        exhausted = False
        while True:
            while len(in_flight) < max_in_flight and (retry or not exhausted):
                if retry:
                    submit([retry.pop(0)])
                    continue
                b = next(it, None)
                if b is None:
                    exhausted = True
                    break
                submit(b)
            if not in_flight:
                break
            finished, _ = wait_futures(list(in_flight), timeout=1.0, return_when=FIRST_COMPLETED)
            if not finished:
                cause = watch.idle()
                if cause:
                    stop(cause)
            for fut in finished:
                specs = in_flight.pop(fut)
                try:
                    records = fut.result()
                except ArmtrackError:
                    raise  # the user's (a robot file changed): stop with it
                except Exception as exc:  # noqa: BLE001 - the task was lost, not its runs
                    cause = watch.cause(exc)
                    if cause:
                        stop(cause, exc)
                    lost(specs, exc)
                    continue
                for rec in records:
                    losses.finished(rec["run_id"])
                    commit(rec)
    finally:
        for fut in in_flight:
            fut.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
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
            cause = f"cannot reach the Dask scheduler at {scheduler} within {timeout} ({_what(exc)})"
            raise InfrastructureError(cause, cause=cause) from None
        except Exception as exc:  # noqa: BLE001 - what answers there is not a Dask scheduler (seen: a 3 EiB frame)
            cause = f"no Dask scheduler answers at {scheduler} ({_what(exc)})"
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
