"""Output safety for the command line: whole output folders, checked before any work.

Every command that writes a folder (``rectangle``, ``simulate``, ``compare``,
``reproduce``; ``sweep`` only through :func:`check_folder_target`, since it writes in
place and resumes) goes through :class:`OutputDir`:

* the target is checked *before* any computation: it must not be a file, its parent
  must be writable, and an existing folder must be empty or hold armtrack output (a
  marker file :data:`MARKER` naming the command that wrote it); a user's own folder
  (``.``, ``~/data``) is refused unless ``force=True``;
* the output is built in a temporary sibling folder and renamed into place at the end,
  so an interrupted or failed command leaves the previous output whole, or nothing;
* with ``force=True`` on a folder that is not armtrack output, the files are moved in
  one by one (each rename atomic) and the user's other files are left alone; no marker
  is written there, so a later run will not replace that folder wholesale.

:func:`check_memory` refuses a run whose estimated memory exceeds half of what the
machine has available, before anything is allocated.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from armtrack.errors import InputError

__all__ = ["MARKER", "OutputDir", "available_memory_bytes", "check_disk", "check_file_target", "check_folder_target",
           "check_out_dir",
           "check_memory", "format_bytes", "marker_command", "write_atomic"]

#: Name of the file, in every output folder armtrack writes, that says so (it holds the command).
MARKER = ".armtrack-output"


def _writable_dir(folder: Path, arg: str) -> None:
    if not folder.is_dir():
        raise InputError(f"{arg}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{arg}: folder {str(folder)!r} is not writable")


def _existing_ancestor(path: Path) -> Path:
    p = path.absolute()
    while not p.exists():
        p = p.parent
    return p


def check_file_target(path, arg: str = "--out") -> Path:
    """Check that ``path`` can be written as a file (its folder exists and is writable,
    it is not a folder, an existing file is writable); before any computation."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{arg}: {str(path)!r} is a folder; give a file name")
    _writable_dir(path.parent, arg)
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{arg}: file {str(path)!r} exists and is not writable")
    return path


def is_armtrack_output(folder: Path) -> bool:
    return (Path(folder) / MARKER).is_file()


def marker_command(folder) -> str | None:
    """The command line (e.g. ``reproduce --quick``) that wrote ``folder``, or None."""
    m = Path(folder) / MARKER
    return m.read_text(encoding="utf-8", errors="replace").strip() if m.is_file() else None


def check_folder_target(path, command: str, *, force: bool = False, arg: str = "--out") -> Path:
    """For a command that writes in place (``sweep``): before any work, check that ``path``
    is not a file, that it (or the folder it will be made in) is writable, and that an
    existing non-empty folder holds armtrack output of the same command, unless ``force``.
    Creates the folder with its marker; returns it."""
    t = Path(path)
    if t.exists() and not t.is_dir():
        raise InputError(f"{arg}: {str(t)!r} exists and is not a folder")
    if t.is_dir():
        _writable_dir(t, arg)
        held = marker_command(t)
        if any(t.iterdir()) and held is None and not force:
            raise InputError(f"{arg}: folder {str(t)!r} exists and does not hold armtrack output (no {MARKER} file); "
                             f"choose a new folder, or pass --force to write into it")
        if held is not None and held.split()[0] != command and not force:
            raise InputError(f"{arg}: folder {str(t)!r} holds the output of 'armtrack {held}', not of "
                             f"'armtrack {command}'; choose another folder, or pass --force")
    else:
        anc = _existing_ancestor(t.parent)
        if not anc.is_dir():
            raise InputError(f"{arg}: {str(anc)!r} is not a folder")
        _writable_dir(anc, arg)
        t.parent.mkdir(parents=True, exist_ok=True)
        # made with its marker under a temporary name, then renamed: a second command
        # started at the same moment finds a complete folder of the same command
        _stale_siblings(t.parent, t.name)
        tmp = Path(tempfile.mkdtemp(dir=t.parent, prefix=f".{t.name}.partial-{os.getpid()}-"))
        _usual_mode(tmp, 0o777)
        (tmp / MARKER).write_text(command + "\n", encoding="utf-8")
        try:
            os.rename(tmp, t)
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)
            if not t.is_dir():
                raise
            return check_folder_target(path, command, force=force, arg=arg)
    if marker_command(t) is None and not any(t.iterdir()):
        (t / MARKER).write_text(command + "\n", encoding="utf-8")
    return t


class StagedFiles:
    """A command's files (or new folders), each written in a temporary folder beside its
    target, then all renamed into place by :meth:`commit`: an error or Ctrl-C before it,
    in any writer, leaves every previous file whole and nothing temporary behind. An
    ``OSError`` names the option and the file the user gave, not a temporary one."""

    def __init__(self):
        self._staged: list[tuple[Path, Path]] = []  # (temporary folder, target)

    def __enter__(self):
        return self

    def add(self, path, writer, arg: str = "--out", *, folder: bool = False) -> Path:
        """Stage ``path`` (a new folder with ``folder``), written by ``writer(tmp_path)``."""
        path = Path(path)
        if not folder:
            check_file_target(path, arg)
        try:
            tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
            self._staged.append((tmp, path))
            writer(tmp / path.name)
        except OSError as exc:
            raise InputError(f"{arg}: cannot write {str(path)!r} ({exc.strerror or exc})") from None
        return path

    def commit(self) -> None:
        for tmp, path in self._staged:
            os.replace(tmp / path.name, path)

    def __exit__(self, *exc) -> None:
        for tmp, _ in self._staged:
            shutil.rmtree(tmp, ignore_errors=True)


def write_atomic(path, writer, arg: str = "--out") -> Path:
    """Write a file through a temporary one beside it, then rename it into place:
    ``writer(tmp_path)`` writes; an error or Ctrl-C leaves the previous file whole."""
    with StagedFiles() as files:
        files.add(path, writer, arg)
        files.commit()
    return Path(path)


def check_disk(size_bytes: float, what: str, path, arg: str = "--out") -> None:
    """Refuse ``size_bytes`` of output that would not fit on the disk of ``path``; warn
    (stderr) above 1 GB."""
    import sys

    if size_bytes <= 0:
        return
    free = shutil.disk_usage(_existing_ancestor(Path(path))).free
    if size_bytes > free:
        raise InputError(f"{arg}: {what} would take about {format_bytes(size_bytes)}, "
                         f"more than the {format_bytes(free)} free there")
    if size_bytes > 1e9:
        print(f"armtrack: warning: {what} will take about {format_bytes(size_bytes)} on disk", file=sys.stderr)


def _usual_mode(path, mode: int) -> None:
    """Give a file or folder made by ``tempfile`` (0600 / 0700) the mode the umask gives
    anything else, ``mode & ~umask``."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


def _stale_siblings(parent: Path, name: str) -> None:
    """Remove staging folders of ``name`` left by a killed armtrack (their PID is dead)."""
    for kind in ("partial", "old"):
        for p in parent.glob(f".{name}.{kind}-*-*"):
            try:
                pid = int(p.name[len(f".{name}.{kind}-"):].split("-")[0])
            except ValueError:
                continue
            if pid != os.getpid() and not _alive(pid):
                shutil.rmtree(p, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def check_out_dir(target, *, force: bool = False, arg: str = "--out") -> bool:
    """The checks of :class:`OutputDir` on the folder the user named, without touching it
    (a command runs them before its heavy imports): not a file, writable, and an existing
    non-empty folder holds armtrack output unless ``force``. Returns whether the output is
    to be merged into it file by file (a foreign folder with ``force``, or the current one)."""
    t = Path(target)
    if t.exists() and not t.is_dir():
        raise InputError(f"{arg}: {str(t)!r} exists and is not a folder")
    merge = False  # move files into a foreign folder one by one
    if t.is_dir() and any(t.iterdir()) and not is_armtrack_output(t):
        if not force:
            raise InputError(
                f"{arg}: folder {str(t)!r} exists and does not hold armtrack output (no {MARKER} file); "
                f"choose a new folder, or pass --force to write into it"
            )
        merge = True
    if t.is_dir():
        cwd = Path.cwd().resolve()
        real = t.resolve()
        if real == cwd or real in cwd.parents:
            merge = True  # never rename away the folder the user is in
        _writable_dir(t, arg)
    anc = _existing_ancestor(t.absolute().parent)
    if not anc.is_dir():
        raise InputError(f"{arg}: {str(anc)!r} is not a folder")
    _writable_dir(anc, arg)
    return merge


class OutputDir:
    """A command's output folder, staged in a temporary sibling and renamed into place.

    Use as a context manager: files are written into :attr:`path` (the staging folder),
    :meth:`commit` puts them in place; leaving the block without a commit (an error, a
    Ctrl-C) removes the staging folder and leaves the target as it was.

    Parameters
    ----------
    target : the folder the user named
    command : name of the command, written into the marker file
    force : allow writing into an existing folder that does not hold armtrack output
    arg : the option's name for messages
    """

    def __init__(self, target, command: str, *, force: bool = False, arg: str = "--out"):
        self.target = Path(target)
        self.command, self.arg = command, arg
        t = self.target
        self.merge = check_out_dir(t, force=force, arg=arg)
        parent = t.absolute().parent
        self._created: list[Path] = []
        p = parent
        missing = []
        while not p.exists():
            missing.append(p)
            p = p.parent
        for m in reversed(missing):
            m.mkdir()
            self._created.append(m)
        _stale_siblings(parent, t.name or "out")
        try:
            self.path = Path(tempfile.mkdtemp(prefix=f".{t.name or 'out'}.partial-{os.getpid()}-", dir=parent))
        except OSError as exc:
            self._remove_created()
            raise InputError(f"{arg}: cannot write in {str(parent)!r}: {exc.strerror}") from None
        _usual_mode(self.path, 0o777)
        self.committed = False

    def __enter__(self) -> "OutputDir":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self.committed:
            self.discard()

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def _remove_created(self) -> None:
        for p in reversed(self._created):
            try:
                p.rmdir()
            except OSError:
                pass

    def discard(self) -> None:
        """Remove the staging folder (and the parents this object created)."""
        shutil.rmtree(self.path, ignore_errors=True)
        if not self.target.exists():
            self._remove_created()

    def redirect(self, target) -> None:
        """Commit into ``target`` instead (checked as the first target was)."""
        self.target = Path(target)
        self.merge = check_out_dir(self.target, arg=self.arg)

    def commit(self) -> Path:
        """Put the staged output in place; returns the target folder."""
        t = self.target
        if self.merge:
            _merge(self.path, t)
            shutil.rmtree(self.path, ignore_errors=True)
        else:
            (self.path / MARKER).write_text(self.command + "\n")
            if t.exists():
                # Swap: the old output is renamed aside, the new one in, the old removed.
                # Between the two renames (microseconds) the target is absent: "the
                # previous output whole, or nothing", never a mix of two runs.
                old = Path(tempfile.mkdtemp(prefix=f".{t.name}.old-{os.getpid()}-", dir=t.absolute().parent))
                os.rmdir(old)
                os.rename(t, old)
                os.rename(self.path, t)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.rename(self.path, t)
        self.committed = True
        return t


def _merge(src: Path, dest: Path) -> None:
    """Move ``src``'s files into ``dest`` one by one (each rename atomic), keeping what
    else ``dest`` holds; sub-folders are merged the same way."""
    dest.mkdir(exist_ok=True)
    for item in sorted(src.iterdir()):
        to = dest / item.name
        if item.is_dir() and not item.is_symlink():
            if to.exists() and not to.is_dir():
                to.unlink()
            _merge(item, to)
        else:
            if to.is_dir() and not to.is_symlink():
                shutil.rmtree(to)
            os.replace(item, to)


# ------------------------------------------------------------------------------ memory
def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _cgroup_available() -> int | None:
    """Room left under a cgroup v2 memory limit (containers), if there is one."""
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit == "max":
            return None
        used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
        return max(0, int(limit) - used)
    except (OSError, ValueError):
        return None


def available_memory_bytes() -> int | None:
    """Memory available to this process now [bytes]: MemAvailable (or free pages), and
    the room under a container's memory limit if smaller; None if unknown."""
    cands = [_meminfo_available(), _cgroup_available()]
    if cands[0] is None:
        try:
            cands[0] = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            pass
    known = [c for c in cands if c is not None]
    return min(known) if known else None


def format_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1000.0
    return f"{n:.3g} TB"  # pragma: no cover


def check_memory(estimate_bytes: float, what: str, *, arg: str | None = None,
                 hint: str = "shorten duration_s, or raise control_dt_s", available: int | None = None) -> None:
    """Refuse (one-line :class:`InputError`) work estimated to need more than half the
    available memory (:func:`available_memory_bytes`, which respects a container's limit).

    ``what`` is the work, ``arg`` the argument to change (first in the message, if given),
    ``hint`` how to need less; ``available`` overrides the measured figure (tests).
    """
    avail = available_memory_bytes() if available is None else available
    if avail is not None and estimate_bytes > 0.5 * avail:
        lead = f"{arg}: " if arg else ""
        raise InputError(
            f"{lead}{what} would need about {format_bytes(estimate_bytes)} of memory, more than half of the "
            f"{format_bytes(avail)} available; {hint}"
        )
