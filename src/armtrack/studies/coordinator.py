"""The one coordinator of sweeps, tunes and ``reproduce``: where a study's runs go, and
the loop that sends them, waits for them and commits them.

Machines (:func:`machines`): a local process pool (:func:`process_pool`, the one recipe),
a Dask ``distributed.Client`` (through :class:`DaskTasks`, its workers warmed by a worker
plugin, so also those that join later), or any ``concurrent.futures``-style executor
(``submit(fn, *args) -> Future``).

The loop (:meth:`Coordinator.drive`) serves a *work*: an object that hands out tasks and
takes back their records, so that a sweep (:func:`armtrack.studies.execute.run`) and the
tuner (:func:`armtrack.studies.tuning.tune`: ask a batch, run its draws, tell) share one
loop and one rule for what a lost worker means:

- ``next_task()`` -> :class:`Task` or None: the next task to send now (None: none now);
- ``commit(task, record)``: a finished run, in the order its records arrive;
- ``resend(task, run_id)``: the run was lost with its worker; send it again, alone;
- ``left()`` -> ``(remaining, total, unit)``: quoted when the machines are lost;
- ``finished()`` -> bool: asked when nothing is in flight and nothing is to send.

A run's own failure (it raised, diverged) comes back as its record. A run lost with its
worker is never stored as the controller's: :class:`LossRule` sends it again up to
:data:`MAX_LOSSES` times in all; if its worker died each time while other runs finished
in between, the run itself kills workers and is committed ``failed``; if no run finished
in between, the machines are at fault and the loop stops with
:class:`~armtrack.errors.InfrastructureError`, as it does at once when the local pool
breaks, the Dask scheduler is lost, or no Dask worker is left for ``worker_timeout_s``.
"""

from __future__ import annotations

import functools
import json
import os
import time
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Future, InvalidStateError, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from armtrack.errors import ArmtrackError, InfrastructureError
from armtrack.sim.result import RunStatus

__all__ = ["MAX_LOSSES", "Coordinator", "ClusterWatch", "DaskTasks", "LossRule", "Machines", "Task", "default_workers",
           "lost_record", "machines", "process_pool", "warm_worker", "what", "worker_sweep", "user_modules",
           "import_user_modules", "with_user_modules"]

#: Times a run may be lost with its worker before it is stored ``failed`` (other runs
#: finished meanwhile) or the study stops (none did).
MAX_LOSSES = 3


# ------------------------------------------------------------------------------ workers
def warm_worker(controllers: Sequence[str] | None = ("afnnc",)) -> None:
    """Import and compile (or load from numba's cache) the simulation kernels once per
    worker process, before its first task: a 10 ms planar2 run of each controller
    (``None``: every registered one with a kernel); and import what every study's task
    imports (its sweep's run specs: the scenario schema, the planners, the Monte Carlo
    draws), about 1 s that the first task of each worker spent importing otherwise."""
    from armtrack.sim import warm_up

    warm_up(None if controllers is None else list(controllers))
    import armtrack.studies.sweep  # noqa: F401 - imported for the worker's first task


# reproduce feeds its 12 studies (a tune's evaluation 5 per controller) to one pool at once:
# with fewer entries than studies, every task rebuilt its sweep (up to 1 s for a grid)
@functools.lru_cache(maxsize=32)
def worker_sweep(sweep_json: str, base_dir: str | None):
    """The sweep of a task, rebuilt once per worker process from its normalized JSON."""
    from armtrack.studies.sweep import Sweep

    return Sweep.from_normalized(json.loads(sweep_json), Path(base_dir) if base_dir else None)


def default_workers(cap: int | None = None) -> int:
    """Every core of this machine (at most ``cap``)."""
    n = os.cpu_count() or 1
    return min(n, cap) if cap else n


# ------------------------------------------------------------------------------ the user's modules
# The modules given with --import (armtrack._user_modules) reach every worker: the pool's
# through its initializer, Dask's with every task.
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


# ------------------------------------------------------------------------------ the local pool
def process_pool(workers: int, *, fork: bool = False, controllers: Sequence[str] | None = ("afnnc",)
                 ) -> ProcessPoolExecutor:
    """The one recipe of a local process pool: ``workers`` processes, warm, started and
    ready when it returns, that ignore Ctrl-C and end with their coordinator.

    - Start: spawned (a clean process, no copy of the caller's state: a library caller
      may hold threads, connections, a Dask client), each warming ``controllers`` before
      its first task. With ``fork``, the kernels are warmed here once and the workers
      forked warm (a spawned worker spends seconds importing numba and Pinocchio and
      loading the kernels), where the platform can fork and this process runs a single
      thread (forking a threaded process can copy a held lock); spawned otherwise.
    - Ctrl-C: SIGINT reaches the whole foreground process group; the workers ignore it, the
      coordinator stops the study (its runs committed, the pool shut down).
    - Death: a pool worker holds both ends of its call queue's pipe, so it never sees its
      parent go; on Linux each asks the kernel for SIGKILL when its parent dies
      (``PR_SET_PDEATHSIG``). The kernel sends it when the *thread* that started the
      worker ends, so every worker is started here, by the thread that owns the pool, not
      later by whichever thread submits first (reproduce's feeder threads).
    - Ready: every worker has run a task before this returns (the clock of a study's
      busy share starts with warm workers).

    Parameters
    ----------
    workers : int, number of processes
    fork : bool, fork warm workers where it is safe (see above)
    controllers : names warmed (None: every registered one with a kernel)
    """
    import multiprocessing as mp
    import threading

    if workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    forked = fork and "fork" in mp.get_all_start_methods() and threading.active_count() == 1
    if forked:
        warm_worker(controllers)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork" if forked else "spawn"),
                               initializer=_pool_worker_start,
                               initargs=(os.getpid(), None if controllers is None else tuple(controllers), forked,
                                         user_modules()))
    # back-to-back submissions find no idle worker, so each starts one (a process takes far
    # longer to start than this loop); a short hold spreads them over the workers
    wait_futures([pool.submit(time.sleep, 0.05) for _ in range(workers)])
    return pool


def _pool_worker_start(parent_pid: int, controllers: tuple | None, forked: bool,
                       modules: tuple[str, ...] = ()) -> None:
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the coordinator's to handle
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before the request was made
            os._exit(1)
    import_user_modules(modules)  # before the warm-up: it may make the user's controller
    if not forked:
        warm_worker(controllers)


# ------------------------------------------------------------------------------ Dask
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


def _is_dask_client(executor) -> bool:
    return hasattr(executor, "submit") and hasattr(executor, "scheduler_info") and hasattr(executor, "register_plugin")


# ------------------------------------------------------------------------------ machines
@dataclass
class Machines:
    """Where a study's tasks go.

    Attributes
    ----------
    tasks : object with ``submit(fn, *args) -> Future``
    workers : int, the parallelism assumed (2 × it tasks are kept in flight)
    client : the Dask ``Client``, or None
    own : bool, the pool was made here (and is shut down by :meth:`close`)
    """

    tasks: object
    workers: int
    client: object | None = None
    own: bool = False

    def close(self) -> None:
        if self.own:
            self.tasks.shutdown(wait=True, cancel_futures=True)


def machines(executor=None, workers: int | None = None, *, controllers: Sequence[str] | None = ("afnnc",)) -> Machines:
    """The machines of a study: ``executor`` (a Dask ``Client`` or a
    ``concurrent.futures``-style executor), or a new local pool of ``workers`` processes
    (default every core) warmed with ``controllers``.

    ``workers`` is the parallelism assumed for a given executor; default the Dask
    cluster's threads, or every core of this machine for any other executor.
    """
    if executor is None:
        n = workers or default_workers()
        return Machines(process_pool(n, controllers=controllers), n, None, True)
    if _is_dask_client(executor):
        from armtrack.studies.dask_warm import WarmWorkers

        # a worker plugin reaches the workers there now and every worker that joins later
        executor.register_plugin(WarmWorkers(controllers))
        return Machines(DaskTasks(executor), int(workers) if workers else _dask_threads(executor), executor, False)
    return Machines(executor, int(workers) if workers else default_workers(), None, False)


def _dask_threads(client) -> int:
    try:
        info = client.scheduler_info()["workers"]
        return max(1, sum(w.get("nthreads", 1) for w in info.values()))
    except Exception:  # noqa: BLE001 - any failure: fall back to a guess
        return 1


# ------------------------------------------------------------------------------ losses
def what(exc: BaseException) -> str:
    """``Type: first line of the message`` of ``exc``, for one-line messages."""
    text = str(exc).strip().splitlines()
    return type(exc).__name__ + (f": {text[0]}" if text else "")


def _lost_machine(exc: BaseException | None, client, own: bool) -> str | None:
    """What ``exc`` (from a task or a submission; None: nothing answers) says was lost for
    good, or None if the task alone was lost (its worker died, it was cancelled) and may be
    sent again."""
    why = f" ({what(exc)})" if exc is not None else ""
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
    """The retry rule for runs lost with their worker.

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
                f"(last: {what(exc)})")


def lost_record(run_id: str, controller: str, params: dict, exc: BaseException) -> dict:
    """The ``failed`` record of a run that killed its worker :data:`MAX_LOSSES` times."""
    return {"run_id": run_id, "controller": controller, "params": params, "metrics": {},
            "status": RunStatus.FAILED.value, "wall_s": 0.0,
            "error": f"worker died running it ×{MAX_LOSSES} (last: {what(exc)})"}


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


# ------------------------------------------------------------------------------ the loop
@dataclass(eq=False)
class Task:
    """One task: ``fn(*args)`` returns one record per run of ``runs``.

    Attributes
    ----------
    fn, args : what a worker calls
    runs : ``[(run_id, controller, params)]``, what a lost run's ``failed`` record names
    tag : the work's own bookkeeping of the task
    """

    fn: Callable
    args: tuple
    runs: list
    tag: object = None


@dataclass(eq=False)
class Coordinator:
    """The loop of a study on ``machines``: keep 2 × workers tasks in flight, wait for the
    first to finish (1 s at most, then ask the :class:`ClusterWatch`), commit its records,
    apply the :class:`LossRule` to a lost task's runs, stop on lost machines.

    Parameters
    ----------
    machines : Machines
    resume : str, the command that resumes the study, quoted when it stops
    worker_timeout_s : float, with Dask: how long no worker may be there [s]
    """

    machines: Machines
    resume: str
    worker_timeout_s: float = 60.0
    losses: LossRule = field(default_factory=LossRule)

    def __post_init__(self):
        self.watch = ClusterWatch(self.machines.client, self.machines.own, self.worker_timeout_s)

    def stop(self, work, cause: str, exc: BaseException | None = None):
        """Raise the :class:`~armtrack.errors.InfrastructureError` of lost machines."""
        left, total, unit = work.left()
        raise InfrastructureError(f"{cause}; {left} of {total} {unit} still to do (every stored run is complete); "
                                  f"to resume: {self.resume}", cause=cause, remaining=left) from exc

    def drive(self, work) -> None:
        """Run ``work`` (see the module docstring) until it is finished.

        Raises
        ------
        InfrastructureError
            If the machines were lost; every committed run is complete.
        ArmtrackError
            A task's own (a robot file changed under a worker): the study stops with it.
        """
        tasks, max_in_flight = self.machines.tasks, 2 * self.machines.workers
        in_flight: dict[Future, Task] = {}
        try:
            while True:
                while len(in_flight) < max_in_flight:
                    task = work.next_task()
                    if task is None:
                        break
                    try:
                        fut = tasks.submit(task.fn, *task.args)
                    except Exception as exc:  # noqa: BLE001 - a broken pool, a closed client: the machines
                        self.stop(work, self.watch.cause(exc) or f"the executor refused a task ({what(exc)})", exc)
                    in_flight[fut] = task
                if not in_flight:
                    if work.finished():
                        return
                    raise RuntimeError("coordinator: nothing to run and the work not finished (a bug in armtrack)")
                finished, _ = wait_futures(list(in_flight), timeout=1.0, return_when=FIRST_COMPLETED)
                if not finished:
                    cause = self.watch.idle()
                    if cause:
                        self.stop(work, cause)
                for fut in finished:
                    task = in_flight.pop(fut)
                    try:
                        records = fut.result()
                    except ArmtrackError:
                        raise  # the user's (a robot file changed): stop with it
                    except Exception as exc:  # noqa: BLE001 - the task was lost, not its runs
                        self._lost(work, task, exc)
                        continue
                    for rec in records:
                        self.losses.finished(rec["run_id"])
                        work.commit(task, rec)
        finally:
            for fut in in_flight:
                fut.cancel()

    def _lost(self, work, task: Task, exc: BaseException) -> None:
        cause = self.watch.cause(exc)
        if cause:
            self.stop(work, cause, exc)
        for run_id, controller, params in task.runs:
            verdict = self.losses.lost(run_id)
            if verdict == "retry":
                work.resend(task, run_id)
            elif verdict == "failed":  # it kills its workers: stored as its failure
                work.commit(task, lost_record(run_id, controller, params, exc))
            else:
                self.stop(work, self.losses.stop_cause(run_id, exc), exc)
