"""A first run compiles the dynamics kernels in a helper process, beside the loop.

Why: the first run after an install spends most of its time in numba compiling, in one
thread. Its two halves are independent and of about the same size: the dynamics kernels
(forward dynamics; M, C, g and their payload derivatives), and the loop with the
controller's kernel, which calls the dynamics through function pointers
(:func:`armtrack.sim._kernels._loop_entry`). So when numba's cache lacks the dynamics
kernels, :func:`start` launches ``python -m armtrack.sim._precompile``, which compiles
them into the cache, while this process compiles the loop; :func:`finish` waits for the
helper, and the caller then loads the kernels from the cache. Should the helper fail or
never start, the caller compiles them itself: results never depend on it.

Only the main process of a program starts a helper (a study's workers warm up together
and would start one each), and only on a machine with more than one core.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

from armtrack._background import usable_cpus

__all__ = ["start", "early", "finish", "stop", "is_cached"]

#: Seconds to wait for a helper before compiling here instead (a cold compile takes ~6 s).
HELPER_TIMEOUT_S = 300.0


def is_cached(dispatcher, args) -> bool:
    """Whether numba's on-disk cache holds ``dispatcher`` compiled for the argument types ``args``.

    Reads the cache index through numba's internal cache object (there is no public
    query); on anything unexpected it answers True, so that no helper is started.
    """
    try:
        cache = dispatcher._cache
        key = cache._index_key(tuple(args), dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 (numba internals changed: behave as if cached)
        return True


class _Early:
    """The helper :func:`early` launched, until a run takes it (per process)."""

    helper: subprocess.Popen | None = None


@contextlib.contextmanager
def early():
    """Launch the helper now, if the cache lacks the dynamics kernels, for the first run in
    the block to take over: a command enters this before its imports and planning, which
    take the first second of a run. A helper no run took (the command failed before its
    first run) is stopped when the block ends: nothing is left running behind a command."""
    from armtrack.sim._kernels import CHAIN_TYPE, dynamics_signatures

    if _Early.helper is None:
        _Early.helper = start(dynamics_signatures(CHAIN_TYPE))
    try:
        yield
    finally:
        helper, _Early.helper = _Early.helper, None
        stop(helper)


def start(signatures) -> subprocess.Popen | None:
    """Launch the helper if any of ``signatures`` (``(dispatcher, numba signature)`` pairs of
    :func:`armtrack.sim._kernels.dynamics_signatures`) is missing from numba's cache; or
    hand over the one :func:`early` launched."""
    if _Early.helper is not None:
        helper, _Early.helper = _Early.helper, None
        return helper
    if multiprocessing.current_process().name != "MainProcess" or usable_cpus() < 2:
        return None
    # compiled (or loaded) in this process already: every run after the first, no disk read
    if all(tuple(s.args) in d.overloads for d, s in signatures):
        return None
    if all(is_cached(d, s.args) for d, s in signatures):
        return None
    from numba.core import config

    env = dict(os.environ)
    if config.CACHE_DIR:  # armtrack._jit's fallback folder, or the user's NUMBA_CACHE_DIR
        env["NUMBA_CACHE_DIR"] = config.CACHE_DIR
    # the helper must compile these very sources, wherever this process found them
    src = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    try:
        return subprocess.Popen([sys.executable, "-m", "armtrack.sim._precompile"], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    except OSError:
        return None


def stop(helper: subprocess.Popen | None) -> None:
    """Stop ``helper`` now (its work is not wanted); never raises."""
    if helper is not None:
        helper.kill()
        helper.wait()


def finish(helper: subprocess.Popen | None) -> None:
    """Wait for ``helper``, stopping it after :data:`HELPER_TIMEOUT_S` (the caller then
    compiles the kernels itself); Ctrl-C here stops it too, and propagates."""
    if helper is None:
        return
    try:
        helper.wait(timeout=HELPER_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        stop(helper)
    except BaseException:
        stop(helper)
        raise


def main() -> None:
    from armtrack import _jit
    from armtrack.sim._kernels import CHAIN_TYPE, dynamics_signatures

    with _jit.kernel_compile_settings():
        for dispatcher, sig in dynamics_signatures(CHAIN_TYPE):
            dispatcher.compile(sig.args)


if __name__ == "__main__":
    main()
