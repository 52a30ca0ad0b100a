"""The user's own modules, named on the command line (``--import MODULE``; private).

A module the user names is imported before the command resolves any name, so that what
it registers (``armtrack.control.register``: a controller) is found by ``--controller``,
``--controllers`` and the controller names of scenario, sweep and tune files. Every
worker of a study (process pool, Dask) imports the same modules before its first run.

A module is named as Python imports it (``mymod``, ``mypkg.controllers``), never by a
file path: it is found on Python's path (installed, or in a folder of ``PYTHONPATH``),
then in the current folder (the command line's ``folder``, as ``python -m`` finds one),
and a worker finds it the same way (a process-pool worker starts with its coordinator's
path; a Dask worker on another machine needs the module on its own). The names come from
the command line of each run and are never stored in a study folder (a study's data
names controllers, never code to import).
"""

from __future__ import annotations

import contextlib
import importlib
import re
import sys

from armtrack.errors import InputError

__all__ = ["import_modules", "imported", "session"]

# The modules of the command running in this process (cli.main's session), in order: what
# its workers import too; empty outside a command
_IMPORTED: list[str] = []

_NAME = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")


def imported() -> tuple[str, ...]:
    """The modules of the command running in this process (its :func:`session`), in order."""
    return tuple(_IMPORTED)


@contextlib.contextmanager
def session(names, *, folder: str | None = None):
    """One command's modules: imported (:func:`import_modules`), and what its workers
    import (:func:`imported`) until the command ends; then the previous list again (a
    process running many commands, a test suite, never hands one command's modules to the
    next one's workers)."""
    before = list(_IMPORTED)
    try:
        if names:
            import_modules(names, folder=folder, remember=True)
        yield
    finally:
        _IMPORTED[:] = before


def import_modules(names, *, option: str = "--import", where: str = "", folder: str | None = None,
                   remember: bool = False) -> None:
    """Import each module of ``names`` (with ``remember``, also what this command's
    workers import: :func:`session` does so).

    Parameters
    ----------
    names : iterable of str
        Dotted module names, as ``import`` takes them.
    option : str
        The option the names came from, for messages.
    where : str
        Where this runs, for messages (``"on the Dask worker at …"``); empty: here.
    folder : str, optional
        A folder searched after Python's path (the command line's current folder).
    remember : bool
        Also add them to :func:`imported` (a command's session; a worker importing its
        coordinator's modules does not).

    Raises
    ------
    InputError
        One line naming the module: not a module name (a file path, say), not found, or
        its import raised (the exception's type and message).
    """
    if folder is not None and folder not in sys.path:
        sys.path.append(folder)  # after Python's own path: a file here never hides an installed module
    for name in names:
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            hint = ""
            if isinstance(name, str) and (name.endswith(".py") or "/" in name or "\\" in name):
                stem = re.split(r"[/\\]", name)[-1].removesuffix(".py")
                hint = (f" (a module name, not a file: {option} {stem}, run from its folder or with the folder "
                        "on PYTHONPATH)" if _NAME.fullmatch(stem) else " (a module name, not a file)")
            raise InputError(f"{option} {name}: not a module name{hint}")
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            missing = exc.name or ""
            if missing == name or name.startswith(missing + "."):
                raise InputError(f"{option} {name}: no module named {missing!r}{' ' + where if where else ''} "
                                 "on Python's path or in the current folder (install it, or put its folder on "
                                 "PYTHONPATH)") from None
            raise InputError(f"{option} {name}: importing it{' ' + where if where else ''} failed: "
                             f"ModuleNotFoundError: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - the user's module raised: said in one line
            raise InputError(f"{option} {name}: importing it{' ' + where if where else ''} raised "
                             f"{type(exc).__name__}: {_first_line(exc)}") from None
        if remember and name not in _IMPORTED:
            _IMPORTED.append(name)


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else "(no message)"
