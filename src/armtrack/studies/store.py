"""The run store: one SQLite database per sweep, ``DIR/runs.sqlite``.

Table ``runs`` holds one row per finished run (see :class:`RunRecord`); table ``meta`` the
schema version, the hash of the resolved sweep, the sweep itself (so that a report can
rebuild any run's scenario), its number of runs and the sha256 of every file its runs
read. Each run is committed in its own transaction (WAL mode while a sweep writes), so a
process killed at any moment loses at most the runs it had not yet committed.

One coordinator per store: a writer holds ``fcntl.flock`` on ``DIR/.lock`` (released by
the kernel when its process dies, however it dies; unreliable on NFS) and writes its PID
and host into it for the message of a second writer. A store is created under a
temporary name and renamed into place, so it is never seen half made. When the writer
closes, it checkpoints and leaves the file in ``journal_mode = DELETE``; readers open it
read-only (``mode=ro``) and leave no file beside it.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from armtrack._json import json_ready
from armtrack.errors import InputError
from armtrack.sim.result import RunStatus

__all__ = ["RunStore", "StoreError", "StoreBusyError", "run_owned", "RunRecord", "FolderLock", "STATUSES", "DB_NAME", "LOCK_NAME"]

DB_NAME = "runs.sqlite"
LOCK_NAME = ".lock"
#: A run's status in the store: the values of :class:`armtrack.sim.RunStatus`.
STATUSES = tuple(s.value for s in RunStatus)
_FAILURES = tuple(s.value for s in RunStatus if s.is_failure)

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY,
    controller TEXT NOT NULL,
    params TEXT NOT NULL,
    metrics TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({", ".join(repr(s) for s in STATUSES)})),
    error TEXT,
    wall_s REAL,
    finished_at TEXT NOT NULL,
    reference_outside_limits INTEGER NOT NULL DEFAULT 0
);
"""


class StoreError(InputError):
    """The run store cannot be used (corrupt, another sweep's, another schema, a robot
    file changed since it was made)."""


class StoreBusyError(StoreError):
    """Another coordinator (named by its PID and host) is writing into the store."""


def run_owned(run, folder, reset=None):
    """``run()`` on a study folder its caller owns (``reproduce``'s studies and tunes): if
    the folder holds a store of another version or another study (:class:`StoreError`, an
    older armtrack's), it is deleted, ``reset()`` called, and ``run()`` again, rather than
    mixed or refused. A folder another process writes into (:class:`StoreBusyError`) is
    never deleted: that error goes on."""
    import shutil

    try:
        return run()
    except StoreBusyError:
        raise
    except StoreError:
        shutil.rmtree(folder)
        if reset is not None:
            reset()
        return run()


@dataclass(frozen=True)
class RunRecord:
    """One finished run: a row of table ``runs``.

    Attributes
    ----------
    run_id : str
    controller : str
    params : dict, the varied values (``grid`` and ``draw`` indices among them)
    metrics : dict, metric name -> value (None where it could not be computed)
    status : str, a :class:`~armtrack.sim.RunStatus` value: "ok", "limits_exceeded",
        "diverged" or "failed" (the run raised)
    error : str, why a run is not ok ("" when it is)
    wall_s : float, the run's wall time in its worker [s]
    finished_at : str, ISO 8601 UTC time of the commit
    reference_outside_limits : bool, the run's reference left the robot's position limits
        (its scenario says ``allow_limit_violation = true``)
    """

    run_id: str
    controller: str
    params: dict
    metrics: dict
    status: str
    error: str
    wall_s: float
    finished_at: str
    reference_outside_limits: bool = False


def _json(obj) -> str:
    return json.dumps(json_ready(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


class FolderLock:
    """``flock`` on ``folder/name``, held until :meth:`release` or the process's death:
    the one writer of a study's folder (a sweep's store, a tune's studies).

    The holder writes its PID and host into the file; a second writer refused at once
    (not ``wait``) reads them back for its message, giving the holder a moment to write
    them (it locks first, then writes).

    Parameters
    ----------
    folder : Path, an existing folder
    name : str, the lock file's name in it (default :data:`LOCK_NAME`)
    wait : bool
        Block until the holder ends instead of raising ``busy``.
    study : str
        The command that writes there (``"sweep"``, ``"tune"``), named in the message.
    busy : type
        The :class:`StoreBusyError` subclass raised when the folder is held.

    Raises
    ------
    StoreBusyError
        (or ``busy``) if another process holds the lock and not ``wait``.
    """

    def __init__(self, folder: Path, name: str = LOCK_NAME, *, wait: bool, study: str = "sweep",
                 busy: type | None = None):
        import fcntl

        self.path = Path(folder) / name
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if wait:
                fcntl.flock(self.fd, fcntl.LOCK_EX)
            else:
                try:
                    fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = self._holder()
                    raise (busy or StoreBusyError)(
                        f"{folder}: another {study} ({holder}) is writing there; wait for it to end "
                        "(--wait), or use another --out folder") from None
            os.ftruncate(self.fd, 0)
            os.pwrite(self.fd, f"PID {os.getpid()} on host {socket.gethostname()}\n".encode(), 0)
        except BaseException:
            os.close(self.fd)
            raise

    def _holder(self) -> str:
        # the holder writes its name just after it locks: give it a moment
        for _ in range(20):
            text = os.pread(self.fd, 512, 0).decode("utf-8", "replace").strip()
            if text:
                return text
            time.sleep(0.01)
        return "PID and host unknown"

    def release(self) -> None:
        """Release the lock (closing the last descriptor releases the flock); idempotent."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    close = release


def _schema_refusal(path: Path, found, version: int, study: str = "sweep") -> StoreError:
    from armtrack.studies.sweep import SCHEMA_CHANGES

    why = "; ".join(SCHEMA_CHANGES[v] for v in sorted(SCHEMA_CHANGES) if found is None or int(found) < v <= version)
    return StoreError(f"{path}: run store schema version {found}, this armtrack reads version {version}"
                      + (f" ({why})" if why else "") + f"; re-run `armtrack {study}` into another --out folder")


class RunStore:
    """Open (or create) ``DIR/runs.sqlite`` for the sweep with hash ``sweep_hash``.

    Parameters
    ----------
    out : folder of the store (created if missing)
    sweep_hash : str, or None to open read-only whatever sweep it holds
    sweep : dict, the normalized sweep stored in ``meta`` on creation
    schema_version : int
    base_dir : folder the sweep's relative paths were read from
    files : dict, ``{path: sha256}`` of the files the runs read (checked against the
        store's on every opening for writing)
    total : int, the sweep's number of runs (kept for reports on a partial store)
    wait : bool
        If another coordinator writes into ``out``, wait for it to end instead of raising
        :class:`StoreBusyError`.
    study : str
        The command that writes this store (``"sweep"`` or ``"tune"``), named in messages.

    Raises
    ------
    StoreBusyError
        If another process writes into ``out`` (and not ``wait``).
    StoreError
        If the file is not an SQLite database or not a run store, or belongs to another
        sweep or schema version, or a file its runs read has changed.
    """

    def __init__(self, out, sweep_hash: str | None, *, sweep: dict | None = None, schema_version: int = 1,
                 base_dir: Path | None = None, files: dict | None = None, total: int | None = None,
                 wait: bool = False, study: str = "sweep"):
        self.out = Path(out)
        self.study = study
        self.path = self.out / DB_NAME
        self.readonly = sweep_hash is None
        self._lock = None
        if self.readonly:
            if not self.path.is_file():
                raise StoreError(f"{self.path}: no run store here (run `armtrack sweep FILE --out {self.out}` first)")
        else:
            if self.out.exists() and not self.out.is_dir():
                raise StoreError(f"--out {self.out}: exists and is not a folder")
            self.out.mkdir(parents=True, exist_ok=True)
            self._lock = FolderLock(self.out, wait=wait, study=study)
        self.conn = None
        try:
            self._open(sweep_hash, sweep, schema_version, base_dir, files or {}, total)
        except BaseException:
            if self.conn is not None:
                self.conn.close()
            self.release()
            raise

    def _open(self, sweep_hash, sweep, schema_version, base_dir, files, total) -> None:
        if self.readonly and self.path.stat().st_size == 0:
            raise StoreError(f"{self.path}: empty file, not a run store")
        if not self.readonly and (not self.path.exists() or self.path.stat().st_size == 0):
            self._create(sweep_hash, sweep, schema_version, base_dir, files, total)
        try:
            if self.readonly:
                self.conn = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro", uri=True, timeout=30.0,
                                            isolation_level=None)
            else:
                self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if not {"meta", "runs"} <= tables:
                raise StoreError(f"{self.path}: not an armtrack run store (no 'meta' and 'runs' tables); "
                                 "use another --out folder")
            meta = dict(self.conn.execute("SELECT key, value FROM meta"))
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a usable run store ({exc}); use another --out folder") from None
        if meta.get("schema_version") != str(schema_version):
            raise _schema_refusal(self.path, meta.get("schema_version"), schema_version,
                                  "tune" if meta.get("kind") == "tune" else self.study)
        if not self.readonly:
            stored = json.loads(meta.get("files", "{}"))
            for path in sorted(set(stored) & set(files)):
                if stored[path] != files[path]:
                    raise StoreError(f"robot file {path} changed since this store was created (sha256 "
                                     f"{stored[path][:12]}… then, {files[path][:12]}… now): put it back, or re-run "
                                     f"`armtrack {self.study}` into another --out folder than {self.out}")
            if meta.get("sweep_hash") != sweep_hash:
                held = "tune" if meta.get("kind") == "tune" else "sweep"
                raise StoreError(f"{self.path}: holds another {held} (hash {meta.get('sweep_hash', '?')[:12]}…, this "
                                 f"one {sweep_hash[:12]}…); results are never mixed: use another --out folder or "
                                 "delete it")
            self.conn.execute("PRAGMA journal_mode = WAL")
            self.conn.execute("PRAGMA synchronous = NORMAL")
        self.meta = meta

    def _create(self, sweep_hash, sweep, schema_version, base_dir, files, total) -> None:
        """Write a complete empty store under a temporary name, then rename it into place
        (this process holds the lock: no other writer can race it)."""
        tmp = self.out / f".{DB_NAME}.creating"
        tmp.unlink(missing_ok=True)  # left by a writer killed while creating
        conn = sqlite3.connect(tmp, isolation_level=None)
        try:
            conn.executescript(_SCHEMA)
            conn.execute("BEGIN")
            conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                ("schema_version", str(schema_version)),
                ("sweep_hash", sweep_hash),
                ("sweep", json.dumps(sweep or {}, sort_keys=True)),
                ("base_dir", str(base_dir.resolve()) if base_dir else ""),
                ("files", json.dumps(files, sort_keys=True)),
                ("total_runs", str(int(total)) if total is not None else ""),
                ("created_at", _now()),
            ])
            conn.execute("COMMIT")
        finally:
            conn.close()
        os.replace(tmp, self.path)

    # ------------------------------------------------------------------ writes
    def add(self, rec: dict) -> None:
        """Commit one finished run in its own transaction (a repeated run_id is ignored)."""
        status = RunStatus(rec["status"]).value
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.execute(
                "INSERT OR IGNORE INTO runs (run_id, controller, params, metrics, status, error, wall_s, finished_at, "
                "reference_outside_limits) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (rec["run_id"], rec["controller"], _json(rec["params"]), _json(rec["metrics"]), status,
                 rec.get("error") or "", float(rec.get("wall_s") or 0.0), _now(),
                 int(bool(rec.get("reference_outside_limits")))),
            )
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    def retag(self, key: str, renamed: dict) -> int:
        """Set ``params[key]`` to ``renamed[v]`` on every run whose ``params[key]`` is a
        key ``v`` of ``renamed``, in one transaction; returns how many runs changed."""
        if not renamed:
            return 0
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            changed = [(_json({**p, key: renamed[p[key]]}), run_id) for run_id, p in
                       ((r, json.loads(text)) for r, text in self.conn.execute("SELECT run_id, params FROM runs"))
                       if p.get(key) in renamed]
            self.conn.executemany("UPDATE runs SET params = ? WHERE run_id = ?", changed)
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        return len(changed)

    # ------------------------------------------------------------------ reads
    @property
    def total(self) -> int | None:
        """The sweep's number of runs, as recorded when the store was created."""
        v = self.meta.get("total_runs")
        return int(v) if v else None

    def has(self, run_id: str) -> bool:
        return self.conn.execute("SELECT 1 FROM runs WHERE run_id = ?", (run_id,)).fetchone() is not None

    def get(self, run_id: str) -> RunRecord | None:
        """The stored run ``run_id``, or None."""
        row = self.conn.execute("SELECT run_id, controller, params, metrics, status, error, wall_s, finished_at "
                                "FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            return None
        return RunRecord(row[0], row[1], json.loads(row[2]), json.loads(row[3]), row[4], row[5] or "", row[6], row[7])

    def count(self) -> tuple[int, int]:
        """(runs stored, of which diverged or failed)."""
        n, bad = self.conn.execute(
            f"SELECT COUNT(*), COALESCE(SUM(status IN ({', '.join('?' * len(_FAILURES))})), 0) FROM runs",
            _FAILURES).fetchone()
        return int(n), int(bad)

    def records(self):
        for row in self.conn.execute(
                "SELECT run_id, controller, params, metrics, status, error, wall_s, finished_at, "
                "reference_outside_limits FROM runs ORDER BY rowid"):
            yield RunRecord(row[0], row[1], json.loads(row[2]), json.loads(row[3]), row[4], row[5] or "", row[6], row[7],
                            bool(row[8]))

    def close(self) -> None:
        """Close; a writer first checkpoints and leaves the file in ``journal_mode =
        DELETE`` (no ``-wal``/``-shm`` beside it), then releases the lock."""
        conn = self.conn
        if conn is not None:
            if not self.readonly:
                try:
                    conn.execute("PRAGMA busy_timeout = 2000")
                    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
                    conn.execute("PRAGMA journal_mode = DELETE")
                except sqlite3.OperationalError:
                    pass  # a reader has it open: it stays in WAL mode, every run committed
            conn.close()
            self.conn = None
        self.release()

    def release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")
