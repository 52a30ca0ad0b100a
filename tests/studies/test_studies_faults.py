"""Sweeps on machines that fail: Dask workers and schedulers killed with SIGKILL, a pool
process killed, runs lost again and again. A lost run is never stored as the
controller's failure; the sweep either completes or stops with InfrastructureError, and
the same command then completes it, every run identical to an undisturbed one."""

import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor

import pytest
from conftest import Flaky, KilledWorker, killer, short_base

from armtrack import errors
from armtrack.studies import Sweep, load_results, run
from armtrack.studies.execute import run_one

pytestmark = pytest.mark.usefixtures("deadline")


def _sweep(samples=5) -> Sweep:
    # 2 controllers x samples draws, runs of 0.5 s
    return Sweep.from_dict({"base": short_base(0.5), "controllers": ["afnnc", "smc"],
                            "monte_carlo": {"samples": samples, "seed": 5,
                                            "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}})


@pytest.fixture(scope="module")
def sweep():
    return _sweep()


@pytest.fixture(scope="module")
def reference(sweep):
    """Every run measured in this process, one after the other: the undisturbed sweep."""
    return {s.run_id: (r["status"], r["metrics"]) for s in sweep.runs()
            for r in [run_one(s, sweep.metrics["named"], None, None)]}


def _stored(out):
    return {r.run_id: (r.status, r.metrics) for r in load_results(out)}


def test_all_dask_workers_killed_come_back_and_the_sweep_completes(sweep, reference, tmp_path):
    """F1: every worker of a --dask-local cluster killed at once; the nannies restart them
    and every run is stored once, as an undisturbed sweep stores it."""
    from armtrack.studies import dask_executor

    client = dask_executor(local_workers=2)
    try:
        pids = list(client.run(os.getpid).values())
        progress, state = killer(2, lambda: [os.kill(p, signal.SIGKILL) for p in pids])
        summary = run(sweep, tmp_path, client, progress=progress, batch_size=1)
    finally:
        client.close()
        client.cluster.close(timeout=30)
    assert state["killed"] and len(pids) == 2
    assert summary["done"] == len(sweep) and summary["failed"] == 0 and summary["retried"] >= 1
    assert _stored(tmp_path) == reference


def test_no_dask_worker_comes_back_stops_then_resumes(sweep, reference, tmp_path, external):
    """The only worker killed, and none comes back within the timeout: the sweep stops in
    one line with the count still to do; nothing lost is stored; a re-run completes it."""
    cl = external(nanny=False)
    client = cl.client()
    out = tmp_path / "out"
    try:
        progress, state = killer(2, lambda: os.kill(cl.worker.pid, signal.SIGKILL))
        t0 = time.monotonic()
        with pytest.raises(errors.InfrastructureError) as info:
            run(sweep, out, client, progress=progress, batch_size=1, worker_timeout_s=3.0,
                resume=f"armtrack sweep FILE --out {out}")
        waited = time.monotonic() - t0
        msg = str(info.value)
        assert "every Dask worker was lost and none came back within 3 s" in msg and "\n" not in msg
        stored = _stored(out)
        assert info.value.remaining == len(sweep) - len(stored) > 0
        assert f"{info.value.remaining} of {len(sweep)} runs still to do" in msg
        assert msg.endswith(f"to resume: armtrack sweep FILE --out {out}")
        assert all(stored[k] == reference[k] for k in stored)  # no run stored as failed
        assert waited < 120
        cl.add_worker()  # the cluster is mended: the same call completes the sweep
        client.wait_for_workers(1, timeout=120)
        summary = run(sweep, out, client)
    finally:
        client.close()
    assert summary["skipped"] == len(stored) and summary["failed"] == 0
    assert _stored(out) == reference


def test_dask_scheduler_killed_stops_then_resumes(sweep, reference, tmp_path, external):
    """F2: the scheduler killed mid-sweep: one line naming it, nothing lost stored as a
    failure, and the same command on a new scheduler completes the sweep."""
    cl = external(nanny=True)
    client = cl.client(timeout="3s")
    out = tmp_path / "out"
    try:
        progress, state = killer(2, lambda: os.kill(cl.scheduler.pid, signal.SIGKILL))
        with pytest.raises(errors.InfrastructureError) as info:
            run(sweep, out, client, progress=progress, batch_size=1)
    finally:
        client.close()
        cl.close()
    msg = str(info.value)
    assert msg.startswith("lost the Dask scheduler at tcp://") and "\n" not in msg
    stored = _stored(out)
    assert 2 <= len(stored) < len(sweep) and info.value.remaining == len(sweep) - len(stored)
    assert all(stored[k] == reference[k] for k in stored)
    cl2 = external(nanny=False)
    client = cl2.client()
    try:
        summary = run(sweep, out, client)
    finally:
        client.close()
    assert summary["skipped"] == len(stored) and summary["done"] == len(sweep) and summary["failed"] == 0
    assert _stored(out) == reference


# ------------------------------------------------------------------------------ the local pool
def test_killed_pool_process_stops_in_one_line_then_resumes(sweep, reference, tmp_path):
    import multiprocessing as mp

    before = {p.pid for p in mp.active_children()}

    def kill_one():
        pool = [p for p in mp.active_children() if p.name.startswith("SpawnProcess") and p.pid not in before]
        os.kill(pool[0].pid, signal.SIGKILL)

    progress, state = killer(2, kill_one)
    with pytest.raises(errors.InfrastructureError) as info:
        run(sweep, tmp_path, workers=2, progress=progress, batch_size=1)
    msg = str(info.value)
    assert msg.startswith("a process of the local pool died (BrokenProcessPool") and "\n" not in msg
    stored = _stored(tmp_path)
    assert info.value.remaining == len(sweep) - len(stored) > 0
    assert all(stored[k] == reference[k] for k in stored)
    with ThreadPoolExecutor(2) as ex:
        summary = run(sweep, tmp_path, ex)
    assert summary["skipped"] == len(stored) and summary["failed"] == 0
    assert _stored(tmp_path) == reference


# ------------------------------------------------------------------------------ the retry rule
def test_a_run_that_kills_its_worker_three_times_is_stored_failed(sweep, reference, tmp_path):
    killer = next(iter(sweep.runs())).run_id
    with Flaky({killer}, after_another=True) as ex:
        summary = run(sweep, tmp_path, ex, batch_size=1)
    assert ex.lost[killer] == 3
    stored = load_results(tmp_path)
    rec = next(r for r in stored if r.run_id == killer)
    assert rec.status == "failed" and rec.error.startswith("worker died running it ×3 (last: KilledWorker")
    assert summary["failed"] == 1 and summary["retried"] == 2 and summary["done"] == len(sweep)
    assert {r.run_id: (r.status, r.metrics) for r in stored if r.run_id != killer} == \
        {k: v for k, v in reference.items() if k != killer}


def test_a_run_lost_twice_then_run_is_stored_as_if_undisturbed(sweep, reference, tmp_path):
    first = [s.run_id for s in sweep.runs()][:3]
    with Flaky(first, times=2, delay_s=0.05) as ex:
        summary = run(sweep, tmp_path, ex, batch_size=2)
    assert all(ex.lost[i] == 2 for i in first)
    assert summary["failed"] == 0 and summary["retried"] >= 6
    assert _stored(tmp_path) == reference


def test_every_task_lost_with_no_run_finishing_is_the_infrastructure(sweep, tmp_path):
    with Flaky((), everything=True, delay_s=0.01) as ex:
        with pytest.raises(errors.InfrastructureError) as info:
            run(sweep, tmp_path, ex)
    msg = str(info.value)
    assert "was lost with its worker 3 times and no run finished in between (last: KilledWorker" in msg
    assert f"{len(sweep)} of {len(sweep)} runs still to do" in msg and "\n" not in msg
    assert len(load_results(tmp_path)) == 0  # nothing lost was stored as a failure


# ------------------------------------------------------------------------------ Dask futures
class _DaskFuture:
    """Stands for a distributed.Future: done at once, with ``outcome`` (a value or an
    exception) once fetched."""

    def __init__(self, outcome):
        self.outcome, self.cancelled = outcome, False

    def add_done_callback(self, fn):
        fn(self)

    def result(self):
        if isinstance(self.outcome, BaseException):
            raise self.outcome
        return self.outcome

    def cancel(self):
        self.cancelled = True


class _Client:
    def __init__(self, outcome):
        self.outcome, self.futures = outcome, []

    def submit(self, fn, *args, pure=True):
        assert pure is False  # a run sent again must get a new key
        self.futures.append(_DaskFuture(self.outcome))
        return self.futures[-1]


@pytest.mark.parametrize("outcome", [[{"run_id": "x"}], KilledWorker("lost while recomputed"),
                                     errors.InputError("robot file changed")])
def test_every_outcome_of_a_dask_task_reaches_the_coordinators_future(outcome):
    from armtrack.studies.execute import DaskTasks

    fut = DaskTasks(_Client(outcome)).submit(run_one, None)
    assert fut.done()
    if isinstance(outcome, BaseException):
        assert fut.exception() is outcome
    else:
        assert fut.result() is outcome


def test_cancelling_the_coordinators_future_cancels_the_dask_task():
    from armtrack.studies.execute import DaskTasks

    class Later(_DaskFuture):
        def add_done_callback(self, fn):
            self.fn = fn

    client = _Client(None)
    client.submit = lambda fn, *a, pure=True: client.futures.append(Later(None)) or client.futures[-1]
    fut = DaskTasks(client).submit(run_one, None)
    assert fut.cancel() and client.futures[0].cancelled
    client.futures[0].fn(client.futures[0])  # Dask reports it done later: nothing breaks
    assert fut.cancelled()


# ------------------------------------------------------------------------------ the command line: one line
def _sweep_file(tmp_path, samples=8):
    import tomli_w

    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps({  # the sweep of _sweep()
        "base": short_base(0.5), "controllers": ["afnnc", "smc"],
        "monte_carlo": {"samples": samples, "seed": 5, "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}}))
    return path


def test_the_command_line_says_a_lost_scheduler_in_one_line(tmp_path, external):
    """The scheduler killed under ``armtrack sweep --scheduler``: besides its progress lines,
    stderr holds one line, the last (what was lost, what is left, the command that
    resumes), no traceback and no log line of distributed; exit 1."""
    from conftest import ENV, armtrack, messages, wait_for_rows

    cl = external(nanny=True)
    path, out = _sweep_file(tmp_path), tmp_path / "out"
    proc = armtrack("sweep", path, "--out", out, "--scheduler", cl.address,
                    env=dict(ENV, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="3s"))
    try:
        assert wait_for_rows(proc, out / "runs.sqlite", 2) >= 2 and proc.poll() is None
        os.kill(cl.scheduler.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    said = messages(err, "sweep")
    assert len(said) == 1 and said[0] == err.strip().splitlines()[-1], err
    assert "Traceback" not in err
    assert said[0].startswith(f"armtrack: error: lost the Dask scheduler at {cl.address} (it stopped answering); ")
    assert said[0].endswith(f"to resume: armtrack sweep {path} --out {out} --scheduler {cl.address}")


def test_the_command_line_says_nothing_of_dask_workers_killed_and_restarted(tmp_path):
    """Every worker of ``--dask-local`` killed at once: the sweep completes, and stderr holds
    its progress lines only (distributed's warnings of the workers' and nannies' deaths are
    not the user's business)."""
    import psutil
    from conftest import armtrack, messages, wait_for_rows

    path, out = _sweep_file(tmp_path), tmp_path / "out"
    proc = armtrack("sweep", path, "--out", out, "--dask-local", "2")
    try:
        assert wait_for_rows(proc, out / "runs.sqlite", 2) >= 2 and proc.poll() is None
        workers = [p for p in psutil.Process(proc.pid).children()  # (the nannies are in the coordinator)
                   if "resource_tracker" not in " ".join(p.cmdline())]
        assert len(workers) == 2, workers
        for p in workers:
            p.kill()
        stdout, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert messages(err, "sweep") == [] and "Traceback" not in err, err
    assert stdout.startswith("16 of 16 runs in ") and "0 failed" in stdout, stdout


def test_a_task_cancelled_while_its_outcome_is_fetched_is_left_so():
    """The coordinator stops (and cancels its futures) while Dask's thread fetches a lost
    task's outcome: nothing is raised in that thread (distributed logged InvalidStateError
    and its traceback before the one line)."""
    from armtrack.studies.execute import DaskTasks

    class Racing(_DaskFuture):
        def add_done_callback(self, fn):
            self.fn = fn

        def result(self):
            coordinator.cancel()  # the coordinator's cancel lands between the check and the set
            raise KilledWorker("scheduler-connection-lost")

    client = _Client(None)
    client.submit = lambda fn, *a, pure=True: client.futures.append(Racing(None)) or client.futures[-1]
    coordinator = DaskTasks(client).submit(run_one, None)
    client.futures[0].fn(client.futures[0])  # raised InvalidStateError before
    assert coordinator.cancelled()


def test_the_command_line_says_every_worker_lost_in_one_line(tmp_path, external):
    """The only worker of the cluster killed, none comes back: after the 60 s wait, one line
    (what was lost, the command that resumes), no traceback, no log line; exit 1."""
    from conftest import armtrack, messages, wait_for_rows

    cl = external(nanny=False)
    path, out = _sweep_file(tmp_path), tmp_path / "out"
    proc = armtrack("sweep", path, "--out", out, "--scheduler", cl.address)
    try:
        assert wait_for_rows(proc, out / "runs.sqlite", 2) >= 2 and proc.poll() is None
        os.kill(cl.worker.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    said = messages(err, "sweep")
    assert len(said) == 1 and said[0] == err.strip().splitlines()[-1] and "Traceback" not in err, err
    assert said[0].startswith("armtrack: error: every Dask worker was lost and none came back within 60 s; ")
    assert said[0].endswith(f"to resume: armtrack sweep {path} --out {out} --scheduler {cl.address}")
