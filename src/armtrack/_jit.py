"""Where numba caches armtrack's compiled kernels, decided before the first ``@njit``.

numba caches a ``cache=True`` function in ``__pycache__`` beside its source, or, when the
package folder is read-only (a system-wide or container install), in the user's cache
folder (``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``). When neither is writable (a
service account without a home, a read-only container), numba refuses to *define* the
function, and ``import armtrack`` would fail with "cannot cache function …: no locator
available". In that case only, armtrack points numba at a per-user folder under the
system's temporary directory, so the kernels compile once per boot instead of failing;
since numba unpickles its cache, that folder is used only if it is the user's own and no
one else may write it (else a fresh private folder, removed at exit).
``NUMBA_CACHE_DIR``, when set, always wins.

Every module that defines kernels imports this one first.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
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


def _uid() -> int | None:
    return os.getuid() if hasattr(os, "getuid") else None


def _shared_name(uid: int | None) -> str:
    return f"armtrack-numba-cache-{uid if uid is not None else 'user'}"


def _private(folder: Path, uid: int | None) -> bool:
    """Whether ``folder`` is a folder (not a link) of user ``uid`` that no one else may write."""
    try:
        st = os.lstat(folder)
    except OSError:
        return False
    return (stat.S_ISDIR(st.st_mode) and (uid is None or st.st_uid == uid)
            and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def choose_cache_dir(environ=os.environ, package: Path = _PACKAGE, user_cache: Path | None = None,
                     can_write: Callable[[Path], bool] = _can_write, *, tmp: Path | None = None,
                     uid: int | None = None) -> str | None:
    """The folder to give numba as its cache, or ``None`` to keep numba's own choice.

    ``None`` when ``NUMBA_CACHE_DIR`` is set, or when numba can cache beside the sources
    (``<package>/__pycache__``) or in the user's cache folder; otherwise
    ``<tmp>/armtrack-numba-cache-<uid>`` (made with mode 0o700 if missing), but only if it
    is a folder of this user that no one else may write: numba unpickles its cache's
    index, so a folder another user could plant files in would run their code. Else a
    fresh private folder ``<tmp>/armtrack-numba-cache-<uid>-XXXXXXXX``
    (:func:`tempfile.mkdtemp`): the kernels compile in each process, and nothing
    another user left is read.

    ``tmp`` (default the system's temporary folder) and ``uid`` (default this process's
    user) are for tests.
    """
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    if can_write(package / "__pycache__") or can_write(user_cache or _user_cache()):
        return None
    uid = _uid() if uid is None else uid
    root = Path(tmp) if tmp is not None else Path(tempfile.gettempdir())
    name = _shared_name(uid)
    shared = root / name
    with contextlib.suppress(OSError):  # exists (checked below), or cannot be made (a fresh one then)
        shared.mkdir(mode=0o700)
    if _private(shared, uid):
        return str(shared)
    return tempfile.mkdtemp(prefix=name + "-", dir=root)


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
        import atexit

        from numba.core import config

        config.CACHE_DIR = folder  # read by numba when each cache=True function is defined
        if Path(folder).name != _shared_name(_uid()):
            atexit.register(shutil.rmtree, folder, ignore_errors=True)  # a fresh folder: this process's alone


_configure()
