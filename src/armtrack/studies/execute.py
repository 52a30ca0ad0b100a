"""Running a sweep: one coordinator, any ``concurrent.futures``-style executor.

The coordinator walks :meth:`Sweep.runs` lazily, skips runs the store already holds,
submits batches of runs to the executor (a bounded number in flight, so its memory does
not grow with the sweep), and commits each finished run to the store. A task names its
runs by ``(controller, grid index, draw index)`` beside the sweep itself (its normalized
JSON, a few kB, scattered once to a Dask cluster): each worker rebuilds the sweep once
and each run's scenario from it. Workers send back a small record (metrics, status, wall time):
time series never travel back (with ``series = true`` the worker writes them itself to
``DIR/series/<run_id>.npz``, through a temporary name and a rename).

Executors: a local :class:`~concurrent.futures.ProcessPoolExecutor` (default, all cores),
a Dask ``distributed.Client`` (its ``get_executor()``, or the client itself), or any
object with ``submit(fn, *args) -> Future``.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Callable

from armtrack.errors import InputError
from armtrack.studies.store import RunStore
from armtrack.studies.sweep import SCHEMA_VERSION, RunSpec, Sweep

__all__ = ["run", "run_one", "warm_worker", "SweepSummary", "dask_executor"]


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
        rec["error"] = result.message if result.status.value != "ok" else ""
        if series_dir:
            path = Path(series_dir) / f"{spec.run_id}.npz"
            tmp = path.with_name(f".{spec.run_id}.{os.getpid()}.tmp.npz")
            result.save(tmp)
            os.replace(tmp, path)
    except Exception as exc:  # a study goes on: the run is recorded as failed, with why
        rec["metrics"] = {}
        rec["status"] = "failed"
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
              series_dir: str | None) -> list[dict]:
    """Several small runs in one task (one round trip to the executor for all of them).

    ``items``: ``(controller, grid index, draw index, run id)`` of each run of ``sweep_json`` (the
    sweep's :meth:`~Sweep.normalized` form as JSON). A task carries these instead of every
    run's scenario: a Dask scheduler in the coordinating process (``--dask-local``) keeps
    what it was sent, and full scenarios made it grow with every run.
    """
    sweep = _worker_sweep(sweep_json, base_dir)
    records = []
    for c, gi, di, run_id in items:
        spec = sweep.spec(c, gi, di)
        if spec.run_id != run_id:  # never run another scenario under this run's id
            records.append({"run_id": run_id, "controller": c, "params": {"grid": gi, "draw": di}, "metrics": {},
                            "status": "failed", "wall_s": 0.0,
                            "error": f"the worker rebuilt run {spec.run_id} for ({c}, grid {gi}, draw {di}), "
                                     f"not {run_id}: the sweep did not survive its round trip"})
            continue
        records.append(run_one(spec, metric_entries, base_dir, series_dir))
    return records


# ------------------------------------------------------------------------------ coordinator
class SweepSummary(dict):
    """``{"total", "done", "skipped", "ok", "limits_exceeded", "diverged", "failed", "wall_s"}``."""


def _n_workers(executor, workers: int | None) -> int:
    if workers:
        return int(workers)
    client = getattr(executor, "_client", None) or (executor if hasattr(executor, "scheduler_info") else None)
    if client is not None:
        try:
            info = client.scheduler_info()["workers"]
            return max(1, sum(w.get("nthreads", 1) for w in info.values()))
        except Exception:  # noqa: BLE001 - any failure: fall back to a guess
            return 1
    return int(getattr(executor, "_max_workers", 0) or os.cpu_count() or 1)


def _as_executor(executor):
    """``(executor, Dask client or None)``: a Dask ``Client`` becomes its
    ``concurrent.futures`` executor, its workers warmed first."""
    if hasattr(executor, "get_executor") and hasattr(executor, "scheduler_info"):
        executor.run(warm_worker)
        return executor.get_executor(), executor
    client = getattr(executor, "_client", None)  # a Client's executor given directly
    return executor, client if hasattr(client, "scatter") else None


def run(sweep: Sweep, out, executor: Executor | None = None, *, workers: int | None = None,
        progress: Callable[[int, int, int], None] | None = None, batch_size: int | None = None) -> SweepSummary:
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

    Returns
    -------
    SweepSummary

    Raises
    ------
    StoreError
        If ``out`` holds another sweep's store, another schema, or a corrupt file.
    """
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers: must be an integer >= 1, got {workers!r}")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise InputError(f"batch_size: must be an integer >= 1, got {batch_size!r}")
    out = Path(out)
    t_start = time.perf_counter()
    store = RunStore(out, sweep.hash, sweep=sweep.normalized(), schema_version=SCHEMA_VERSION, base_dir=sweep.base_dir)
    series_dir = None
    if sweep.series:
        (out / "series").mkdir(exist_ok=True)
        series_dir = str((out / "series").resolve())
    total = len(sweep)
    done, failed = store.count()
    summary = SweepSummary(total=total, done=done, skipped=done, ok=0, limits_exceeded=0, diverged=0, failed=0)
    if progress:
        progress(done, failed, total)
    if done >= total:
        store.close()
        summary["wall_s"] = time.perf_counter() - t_start
        return summary
    own = executor is None
    if own:
        import multiprocessing as mp

        n = workers or os.cpu_count() or 1
        # spawn: workers start clean (no copy of the coordinator's state), warm once
        executor = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"), initializer=warm_worker)
        client = None
    else:
        executor, client = _as_executor(executor)
    n_workers = _n_workers(executor, workers)
    pending_total = total - done
    if batch_size is None:
        batch_size = max(1, min(8, math.ceil(pending_total / (8 * n_workers))))
    max_in_flight = 2 * n_workers
    entries = sweep.metrics["named"]
    base_dir = str(sweep.base_dir) if sweep.base_dir else None
    # (key order kept: the grid's key order fixes its product order, hence the grid indices)
    sweep_json = json.dumps(sweep.normalized())
    if client is not None:  # sent to every worker once; each task then refers to it
        sweep_json = client.scatter(sweep_json, broadcast=True, hash=False)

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

    it = batches()
    in_flight: dict = {}
    try:
        exhausted = False
        while True:
            while not exhausted and len(in_flight) < max_in_flight:
                b = next(it, None)
                if b is None:
                    exhausted = True
                    break
                items = [(sp.controller, sp.grid_index, sp.draw_index, sp.run_id) for sp in b]
                in_flight[executor.submit(run_batch, sweep_json, items, entries, base_dir, series_dir)] = b
            if not in_flight:
                break
            finished, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
            for fut in finished:
                specs = in_flight.pop(fut)
                try:
                    records = fut.result()
                except Exception as exc:  # the worker itself died: record, go on
                    records = [{"run_id": s.run_id, "controller": s.controller, "params": s.params, "metrics": {},
                                "status": "failed", "error": f"worker lost: {type(exc).__name__}: {exc}", "wall_s": 0.0}
                               for s in specs]
                    if own and "BrokenProcessPool" in type(exc).__name__:
                        raise
                for rec in records:
                    store.add(rec)
                    summary["done"] += 1
                    summary[rec["status"]] += 1
                    if rec["status"] in ("diverged", "failed"):
                        failed += 1
                    if progress:
                        progress(summary["done"], failed, total)
    finally:
        for fut in in_flight:
            fut.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
        store.close()
    summary["wall_s"] = time.perf_counter() - t_start
    return summary


def dask_executor(*, scheduler: str | None = None, local_workers: int | None = None):
    """A Dask ``distributed.Client`` on ``scheduler`` (``tcp://HOST:PORT``) or on a new
    ``LocalCluster`` of ``local_workers`` single-threaded processes.

    Raises
    ------
    InputError
        If ``dask[distributed]`` is not installed (says how to install it).
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("Dask is not installed: pip install 'armtrack[cluster]' (dask[distributed])") from None
    if scheduler:
        return Client(scheduler, timeout="30s")
    cluster = LocalCluster(n_workers=int(local_workers or os.cpu_count() or 1), threads_per_worker=1,
                           processes=True, dashboard_address=":0")
    return Client(cluster)
