"""Output work done beside a command, on the machine's second core.

Why: a warm ``armtrack simulate`` spent about a third of its time, one step after the
other, importing matplotlib (~0.3 s), drawing its figure (~0.25 s) and writing its CSV
(~0.2 s). None of these needs the others, so:

* :class:`Helper` forks a process at the start of the command, before the heavy imports,
  that imports a module (the figures) and then runs the calls it is sent, in order. The
  command sends small arguments only (a figure's envelopes, :mod:`armtrack.report.series`),
  never a run's logs.
* :func:`forked` runs one call in a process forked *after* the run: it sees the logs in
  the memory it shares with the command, copied by nobody (a CSV of a long run).

Results never depend on either: a call that fails in a helper is run again in the
command itself, which then raises the error as it would have; on a single core or where
``fork`` is not the platform's way (macOS, Windows) every call simply runs in place.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import sys
import warnings

__all__ = ["Helper", "forked", "available", "usable_cpus"]

#: Seconds a helper may take to answer for one call before the call is run in place instead.
HELPER_TIMEOUT_S = 60.0


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity: a container's limit, not the machine's)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


def available() -> bool:
    """Whether helpers run in processes of their own here (Linux, two usable CPUs or more)."""
    return sys.platform.startswith("linux") and usable_cpus() >= 2


@contextlib.contextmanager
def _quiet_fork():
    """Python 3.12+ warns when a process with threads forks (numpy's BLAS keeps a pool): the
    children here make one call that takes none of those threads' locks (drawing, writing)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*fork.*", category=DeprecationWarning)
        yield


def _call(job):
    module, name, args, kwargs = job
    return getattr(importlib.import_module(module), name)(*args, **kwargs)


def _serve(conn, preload: str) -> None:
    """The helper's loop: import ``preload``, then run each job received, answer whether it ran."""
    try:
        importlib.import_module(preload)
        while True:
            try:
                job = conn.recv()
            except EOFError:
                break
            if job is None:
                break
            try:
                _call(job)
                conn.send(True)
            except BaseException:  # noqa: BLE001 (the command runs the job again, and raises)
                conn.send(False)
    finally:
        conn.close()
        os._exit(0)  # nothing of the command's (atexit, open outputs) runs here


class Helper:
    """A process that imports ``preload`` and runs the calls given to :meth:`submit`.

    >>> helper = Helper("armtrack.report.figures")      # before the heavy imports
    >>> helper.submit("armtrack.report.figures", "draw_tracking", series, path)
    >>> helper.finish()                                 # waits; re-runs a failed call here
    """

    def __init__(self, preload: str):
        self._jobs: list = []
        self._proc = self._conn = None
        if not available():
            return
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, preload), daemon=True)
        try:
            with _quiet_fork():
                self._proc.start()
        except OSError:
            self._proc = self._conn = None
        child.close()

    def submit(self, module: str, name: str, *args, **kwargs) -> None:
        """Run ``module.name(*args, **kwargs)`` in the helper (or here, if there is none)."""
        job = (module, name, args, kwargs)
        if self._proc is None:
            _call(job)
            return
        try:
            self._conn.send(job)
            self._jobs.append(job)
        except (OSError, EOFError, ValueError):  # the helper is gone: do it here
            _call(job)

    def finish(self) -> None:
        """Wait for every submitted call; one that failed in the helper runs here (and raises
        here, if it fails again)."""
        pending, self._jobs = self._jobs, []
        failed = []
        for k, job in enumerate(pending):
            try:
                # a helper that stops answering (a call takes it a second) is given up on
                answered = self._conn.poll(HELPER_TIMEOUT_S)
                ok = answered and self._conn.recv()
            except (OSError, EOFError):
                answered = ok = False
            if not answered:  # gone or stuck: this call and the rest run here
                failed.extend(pending[k:])
                break
            if not ok:
                failed.append(job)
        self.close()
        for job in failed:
            _call(job)

    def close(self) -> None:
        """Stop the helper (at once: whatever it was doing is not wanted any more)."""
        if self._proc is not None:
            try:
                self._conn.send(None)
                self._conn.close()
            except (OSError, ValueError):
                pass
            self._proc.join(timeout=5)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
            self._proc = None

    def __enter__(self) -> "Helper":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Forked:
    """One call running in a forked process (see :func:`forked`)."""

    def __init__(self, fn, args, kwargs):
        self._job = lambda: fn(*args, **kwargs)
        self._pid = None
        if not available():
            self._job()
            return
        gc.freeze()  # the collector would otherwise touch, and so copy, every object in the child
        try:
            with _quiet_fork():
                pid = os.fork()
        except OSError:
            self._job()
            return
        if pid == 0:  # the child: the call, then out, whatever happens
            code = 1
            try:
                self._job()
                code = 0
            finally:
                os._exit(code)
        self._pid = pid

    def wait(self) -> None:
        """Wait for the call; if it failed (or was killed), run it here."""
        if self._pid is None:
            return
        pid, self._pid = self._pid, None
        _, status = os.waitpid(pid, 0)
        if not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0):
            self._job()

    def kill(self) -> None:
        if self._pid is not None:
            try:
                os.kill(self._pid, 9)
                os.waitpid(self._pid, 0)
            except OSError:
                pass
            self._pid = None


def forked(fn, *args, **kwargs) -> _Forked:
    """Start ``fn(*args, **kwargs)`` in a process forked from this one; ``.wait()`` for it
    (``.kill()`` it if it is not wanted any more). The child sees this process's memory as
    it is now, without a copy."""
    return _Forked(fn, args, kwargs)
