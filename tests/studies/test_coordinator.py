"""The one coordinator's machines: the pool recipe's Ctrl-C policy, the warm-up of Dask
workers that join after the study started."""

import os
import signal
import sys
import time

import pytest

from armtrack.studies.coordinator import machines, process_pool


def test_pool_workers_ignore_ctrl_c_which_is_the_coordinators():
    """Ctrl-C reaches the whole process group: a worker goes on (the coordinator stops the
    study and shuts the pool down), it does not die with a traceback. (Started with Python's
    own Ctrl-C handler: a shell's background job inherits SIGINT ignored, and so would the
    workers.)"""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        pool = process_pool(1)
    finally:
        signal.signal(signal.SIGINT, before)
    try:
        pid = pool.submit(os.getpid).result(timeout=60)
        os.kill(pid, signal.SIGINT)
        time.sleep(0.5)
        assert pool.submit(os.getpid).result(timeout=60) == pid
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _kernels_loaded() -> bool:
    return "armtrack.sim" in sys.modules and "numba" in sys.modules


def test_a_dask_worker_that_joins_later_is_warmed_too(tmp_path):
    pytest.importorskip("distributed")
    from armtrack.studies import dask_executor

    client = dask_executor(local_workers=1)
    try:
        where = machines(client)
        assert where.workers == 1 and all(client.run(_kernels_loaded).values())
        client.cluster.scale(2)
        client.wait_for_workers(2, timeout=120)
        warm = client.run(_kernels_loaded)
        assert len(warm) == 2 and all(warm.values())
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


def test_a_worker_rebuilds_each_of_a_dozen_interleaved_studies_once():
    """reproduce feeds its twelve studies to one pool at once, so a worker's tasks come
    from all of them in turn: each sweep is rebuilt once per worker (up to a second for
    the sensitivity grids), not once per task."""
    import json

    from armtrack.studies import Sweep
    from armtrack.studies.coordinator import worker_sweep

    from conftest import mc_sweep

    texts = [json.dumps(Sweep.from_dict(mc_sweep(samples=1 + k)).normalized()) for k in range(12)]
    worker_sweep.cache_clear()
    for _ in range(3):
        for text in texts:
            worker_sweep(text, None)
    assert worker_sweep.cache_info().misses == 12


def test_a_warm_worker_imports_nothing_heavy_for_its_first_task():
    """A warmed worker still spent about 1 s importing scipy.interpolate, scipy.stats and the
    scenario schema when its first task (a tuner's or a sweep's) was unpickled: idle time
    counted inside the study's clock, as if the pool could not keep its workers busy."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from armtrack.studies.coordinator import warm_worker\n"
            "warm_worker(('afnnc',))\n"
            "before = set(sys.modules)\n"
            "import armtrack.studies.execute, armtrack.studies.tuning\n"
            "new = set(sys.modules) - before\n"
            "print(sorted(m for m in new if m.split('.')[0] in ('scipy', 'pydantic', 'numba', 'pinocchio')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
