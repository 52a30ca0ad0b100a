"""Where numba caches armtrack's compiled kernels, decided before the first ``@njit``.

numba caches a ``cache=True`` function in ``__pycache__`` beside its source, or, when the
package folder is read-only (a system-wide or container install), in the user's cache
folder (``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``). When neither is writable (a
service account without a home, a read-only container), numba refuses to *define* the
function, and ``import armtrack`` would fail with "cannot cache function …: no locator
available". In that case only, armtrack points numba at a per-user folder under the
system's temporary directory, so the kernels compile once per boot instead of failing.
``NUMBA_CACHE_DIR``, when set, always wins.

Every module that defines kernels imports this one first.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["choose_cache_dir", "kernel_compile_settings"]

_PACKAGE = Path(__file__).resolve().parent


def _can_write(folder: Path) -> bool:
    """Whether ``folder`` exists or can be created, and a file can be created in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
        return True
    except OSError:
        return False


def _user_cache() -> Path:
    # numba's own rule (numba.misc.appdirs, Linux/macOS): $XDG_CACHE_HOME or ~/.cache, then "numba"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "numba"


def choose_cache_dir(environ=os.environ, package: Path = _PACKAGE, user_cache: Path | None = None,
                     can_write: Callable[[Path], bool] = _can_write) -> str | None:
    """The folder to give numba as its cache, or ``None`` to keep numba's own choice.

    ``None`` when ``NUMBA_CACHE_DIR`` is set, or when numba can cache beside the sources
    (``<package>/__pycache__``) or in the user's cache folder; otherwise
    ``<tmp>/armtrack-numba-cache-<uid>``.
    """
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    if can_write(package / "__pycache__") or can_write(user_cache or _user_cache()):
        return None
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return str(Path(tempfile.gettempdir()) / f"armtrack-numba-cache-{uid}")


@contextlib.contextmanager
def kernel_compile_settings():
    """numba's settings while armtrack's kernels compile (or load from the cache); restored after.

    LLVM's loop vectorizer is off: the kernels' loops run over a few joints (2 to 7), where
    vector code only adds its runtime checks and remainder loops, and the vectorizer is a
    good part of LLVM's time in a first run (``benchmarks/bench_startup.py
    --compile-profile`` measures it). numba reads the
    setting at each compile, so code compiled outside this block keeps the user's. An
    explicit ``NUMBA_LOOP_VECTORIZE`` in the environment is left alone.
    """
    from numba.core import config

    if "NUMBA_LOOP_VECTORIZE" in os.environ:
        yield
        return
    old = config.LOOP_VECTORIZE
    config.LOOP_VECTORIZE = 0
    try:
        yield
    finally:
        config.LOOP_VECTORIZE = old


def _configure() -> None:
    folder = choose_cache_dir()
    if folder is not None:
        from numba.core import config

        config.CACHE_DIR = folder  # read by numba when each cache=True function is defined


_configure()
