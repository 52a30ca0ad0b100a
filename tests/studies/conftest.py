"""Shared pieces of the study tests: short scenarios, sweeps, and machines that fail
(external Dask processes, executors that lose tasks, a deadline for a hang)."""

import copy
import os
import signal
import subprocess
import sys
import threading
import time
import tomllib
from concurrent.futures import Future, ThreadPoolExecutor

import pytest

from armtrack.scenario import builtin_scenario_path


def short_base(duration_s: float = 0.5) -> dict:
    """The planar2 load change, shortened to ``duration_s`` with one payload step at 0.2 s."""
    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    d["duration_s"] = duration_s
    d["events"] = [{"time_s": 0.2, "kind": "payload_mass_kg", "value": 3.0}]
    d["metrics"] = {"steady_state_window_s": [0.3, duration_s], "band_window_s": [0.1, duration_s], "jump_span_s": 0.1}
    return d


@pytest.fixture
def base():
    return short_base()


def mc_sweep(samples: int = 4, **extra) -> dict:
    d = {
        "base": short_base(),
        "controllers": ["afnnc", "smc"],
        "monte_carlo": {
            "samples": samples, "seed": 11,
            "link_mass": {"low": -0.2, "high": 0.2},
            "coulomb_friction": {"dist": "normal", "std": 0.2, "low": -0.5, "high": 0.5},
            "payload": {"low": 1.0, "high": 4.0, "apply": "absolute"},
            "disturbance_amplitude": {"dist": "lognormal", "sigma": 0.3, "apply": "factor"},
            "com_offset": {"low": -0.01, "high": 0.01, "apply": "absolute", "axes": ["y"]},
            "initial_error": {"low": -0.5, "high": 0.5},
        },
    }
    d.update(copy.deepcopy(extra))
    return d


def grid_sweep(**extra) -> dict:
    d = {
        "base": short_base(),
        "controllers": ["afnnc", "smc"],
        "grid": {"controller.gamma_w": [1e4, 1e5], "gains.lam": [30.0, 50.0]},
    }
    d.update(copy.deepcopy(extra))
    return d


# ------------------------------------------------------------------------------ machines that fail
@pytest.fixture
def deadline():
    """A study that hangs on a lost machine ends the test run (exit 1) instead of blocking
    it; ARMTRACK_TEST_DUMP=FILE writes every thread's traceback there."""
    import faulthandler

    faulthandler.dump_traceback_later(300, exit=True, file=open(os.environ.get("ARMTRACK_TEST_DUMP", os.devnull), "w"))
    yield
    faulthandler.cancel_dump_traceback_later()


def killer(after: int, kill):
    """A sweep's progress callback ``(done, failed, total)`` that calls ``kill()`` once,
    when this session has committed ``after`` runs (a tune's ``(done, total, stage)``:
    trials)."""
    state = {"start": None, "killed": False}

    def progress(done, *_):
        if state["start"] is None:
            state["start"] = done
        if not state["killed"] and done - state["start"] >= after:
            state["killed"] = True
            kill()

    return progress, state


ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))


class ExternalCluster:
    """A ``dask scheduler`` and one ``dask worker`` (1 thread), each its own process, on
    127.0.0.1; with ``tls=(ca_file, cert, key)`` they speak TLS only."""

    def __init__(self, folder, *, nanny: bool, tls=None):
        self.file = folder / f"scheduler-{time.monotonic_ns()}.json"
        self.procs = []
        self.tls = [] if tls is None else ["--tls-ca-file", str(tls[0]), "--tls-cert", str(tls[1]),
                                           "--tls-key", str(tls[2])]
        self.scheduler = self._start("distributed.cli.dask_scheduler", "--scheduler-file", str(self.file),
                                     "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                     *(["--protocol", "tls"] if tls else []), *self.tls)
        deadline = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert self.file.exists(), "the Dask scheduler did not start"
        self.nanny = nanny
        self.worker = self.add_worker()

    def _start(self, module, *args):
        p = subprocess.Popen([sys.executable, "-m", module, *args], env=ENV, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        self.procs.append(p)
        return p

    def add_worker(self):
        return self._start("distributed.cli.dask_worker", "--scheduler-file", str(self.file), "--nworkers", "1",
                           "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1", *self.tls,
                           *([] if self.nanny else ["--no-nanny"]))

    @property
    def address(self) -> str:
        import json

        return json.loads(self.file.read_text())["address"]

    def client(self, timeout="30s"):
        import distributed

        c = distributed.Client(scheduler_file=str(self.file), timeout=timeout)
        c.wait_for_workers(1, timeout=120)
        return c

    def close(self):
        for p in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


@pytest.fixture
def external(tmp_path):
    made = []

    def make(**kw):
        made.append(ExternalCluster(tmp_path, **kw))
        return made[-1]

    yield make
    for c in made:
        c.close()


class KilledWorker(Exception):
    """Stands for distributed.KilledWorker: the task's worker died."""


class Flaky(ThreadPoolExecutor):
    """A thread pool whose tasks holding one of ``doomed`` are lost, ``times`` times per
    run at most (None: every time): each such task "dies" after ``delay_s``, or with
    ``after_another``, once another task has finished (as a worker that dies mid-run while
    the others go on)."""

    def __init__(self, doomed, *, times=None, delay_s=0.05, after_another=False, everything=False):
        super().__init__(2)
        self.doomed, self.times, self.delay_s, self.everything = set(doomed), times, delay_s, everything
        self.after_another = after_another
        self.lost = {}
        self.finished = 0
        self.cond = threading.Condition()

    def _counted(self, fn, *args):
        try:
            return fn(*args)
        finally:
            with self.cond:
                self.finished += 1
                self.cond.notify_all()

    def submit(self, fn, *args):
        ids = {item[3] for item in args[1]}
        hit = ids if self.everything else ids & self.doomed
        if hit and (self.times is None or all(self.lost.get(i, 0) < self.times for i in hit)):
            for i in hit:
                self.lost[i] = self.lost.get(i, 0) + 1
            fut = Future()
            seen = self.finished

            def die():
                if self.after_another:
                    with self.cond:
                        self.cond.wait_for(lambda: self.finished > seen, timeout=30)
                else:
                    time.sleep(self.delay_s)
                fut.set_exception(KilledWorker(f"worker died running {sorted(hit)}"))

            super().submit(die)
            return fut
        return super().submit(self._counted, fn, *args)


# ------------------------------------------------------------------------------ the command line, in its own process
def armtrack(*argv, env=None, **popen):
    """``armtrack ARGV…`` in its own process (the installed package of this interpreter)."""
    return subprocess.Popen([sys.executable, "-m", "armtrack.cli", *map(str, argv)], env=env or ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def stored_rows(db) -> int:
    """Runs committed to the run store ``db`` so far (0 before it exists), read-only."""
    import sqlite3

    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"{db.as_uri()}?mode=ro", uri=True, timeout=1.0)
        try:
            return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:  # not created yet
        return 0


def wait_for_rows(proc, db, n: int, timeout_s: float = 240.0) -> int:
    """Wait until ``db`` holds ``n`` runs (or ``proc`` ended); the count then."""
    deadline = time.monotonic() + timeout_s
    while stored_rows(db) < n and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    return stored_rows(db)


def messages(stderr: str, command: str) -> list:
    """The lines of a command's stderr that are not its progress lines (``sweep: …``,
    ``tune: …``): what it said."""
    return [line for line in stderr.splitlines() if line.strip() and not line.startswith(f"{command}: ")]
