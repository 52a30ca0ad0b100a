"""The run store: one SQLite database per sweep, ``DIR/runs.sqlite``.

Table ``runs`` holds one row per finished run (see :class:`RunRecord`); table ``meta`` the
schema version, the hash of the resolved sweep and the sweep itself (so that a report can
rebuild any run's scenario). The database is in WAL mode and each run is committed in its
own transaction, so a process killed at any moment loses at most the runs it had not yet
committed. Only the coordinating process writes.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from armtrack.errors import InputError

__all__ = ["RunStore", "StoreError", "RunRecord", "STATUSES", "DB_NAME"]

DB_NAME = "runs.sqlite"
STATUSES = ("ok", "limits_exceeded", "diverged", "failed")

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
    """The run store cannot be used (corrupt, another sweep's, another schema)."""


@dataclass(frozen=True)
class RunRecord:
    """One finished run: a row of table ``runs``.

    Attributes
    ----------
    run_id : str
    controller : str
    params : dict, the varied values (``grid`` and ``draw`` indices among them)
    metrics : dict, metric name -> value (None where it could not be computed)
    status : "ok", "limits_exceeded", "diverged" or "failed"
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
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


class RunStore:
    """Open (or create) ``DIR/runs.sqlite`` for the sweep with hash ``sweep_hash``.

    Parameters
    ----------
    out : folder of the store (created if missing)
    sweep_hash : str, or None to open read-only whatever sweep it holds
    sweep : dict, the normalized sweep stored in ``meta`` on creation
    schema_version : int

    Raises
    ------
    StoreError
        If the file is not an SQLite database or not a run store, or belongs to another
        sweep or schema version.
    """

    def __init__(self, out, sweep_hash: str | None, *, sweep: dict | None = None, schema_version: int = 1,
                 base_dir: Path | None = None):
        self.out = Path(out)
        self.path = self.out / DB_NAME
        readonly = sweep_hash is None
        if readonly:
            if not self.path.is_file():
                raise StoreError(f"{self.path}: no run store here (run `armtrack sweep FILE --out {self.out}` first)")
        else:
            if self.out.exists() and not self.out.is_dir():
                raise StoreError(f"--out {self.out}: exists and is not a folder")
            self.out.mkdir(parents=True, exist_ok=True)
        fresh = not self.path.exists() or self.path.stat().st_size == 0
        try:
            self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            if not fresh:
                tables = {r[0] for r in self.conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
                if not {"meta", "runs"} <= tables:
                    raise StoreError(f"{self.path}: not an armtrack run store (no 'meta' and 'runs' tables); "
                                     "use another --out folder")
            elif readonly:
                raise StoreError(f"{self.path}: empty file, not a run store")
            if not readonly:
                self.conn.execute("PRAGMA journal_mode = WAL")
                self.conn.execute("PRAGMA synchronous = NORMAL")
            self.conn.executescript(_SCHEMA) if fresh else None
            meta = dict(self.conn.execute("SELECT key, value FROM meta"))
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a usable run store ({exc}); use another --out folder") from None
        if fresh:
            now = _now()
            with self.conn:
                self.conn.execute("BEGIN")
                self.conn.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("schema_version", str(schema_version)),
                    ("sweep_hash", sweep_hash),
                    ("sweep", json.dumps(sweep or {}, sort_keys=True)),
                    ("base_dir", str(base_dir.resolve()) if base_dir else ""),
                    ("created_at", now),
                ])
            meta = dict(self.conn.execute("SELECT key, value FROM meta"))
        if meta.get("schema_version") != str(schema_version):
            raise StoreError(f"{self.path}: run store schema version {meta.get('schema_version')!r}, this armtrack "
                             f"writes version {schema_version}; use another --out folder")
        if not readonly and meta.get("sweep_hash") != sweep_hash:
            raise StoreError(f"{self.path}: holds another sweep (hash {meta.get('sweep_hash', '?')[:12]}…, this sweep "
                             f"{sweep_hash[:12]}…); results are never mixed: use another --out folder or delete it")
        self.meta = meta
        # stores written before the reference_outside_limits column: every run was inside
        columns = {r[1] for r in self.conn.execute("PRAGMA table_info(runs)")}
        self._flag = "reference_outside_limits" if "reference_outside_limits" in columns else "0"
        if self._flag == "0" and not readonly:
            self.conn.execute("ALTER TABLE runs ADD COLUMN reference_outside_limits INTEGER NOT NULL DEFAULT 0")
            self._flag = "reference_outside_limits"
        self.conn.execute("PRAGMA query_only = ON") if readonly else None

    # ------------------------------------------------------------------ writes
    def add(self, rec: dict) -> None:
        """Commit one finished run in its own transaction (a repeated run_id is ignored)."""
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.execute(
                "INSERT OR IGNORE INTO runs (run_id, controller, params, metrics, status, error, wall_s, finished_at, "
                "reference_outside_limits) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (rec["run_id"], rec["controller"], _json(rec["params"]), _json(rec["metrics"]), rec["status"],
                 rec.get("error") or "", float(rec.get("wall_s") or 0.0), _now(),
                 int(bool(rec.get("reference_outside_limits")))),
            )
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    # ------------------------------------------------------------------ reads
    def has(self, run_id: str) -> bool:
        return self.conn.execute("SELECT 1 FROM runs WHERE run_id = ?", (run_id,)).fetchone() is not None

    def count(self) -> tuple[int, int]:
        """(runs stored, of which diverged or failed)."""
        n, bad = self.conn.execute(
            "SELECT COUNT(*), COALESCE(SUM(status IN ('diverged', 'failed')), 0) FROM runs").fetchone()
        return int(n), int(bad)

    def records(self):
        for row in self.conn.execute(
                "SELECT run_id, controller, params, metrics, status, error, wall_s, finished_at, "
                f"{self._flag} FROM runs ORDER BY rowid"):
            yield RunRecord(row[0], row[1], json.loads(row[2]), json.loads(row[3]), row[4], row[5] or "", row[6], row[7],
                            bool(row[8]))

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")
