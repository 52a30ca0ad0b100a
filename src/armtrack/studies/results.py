"""Reading a run store back: :func:`load_results`."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from armtrack.studies.store import RunRecord, RunStore
from armtrack.studies.sweep import SCHEMA_VERSION, Sweep

__all__ = ["Results", "load_results"]


@dataclass(frozen=True, eq=False)
class Results:
    """The finished runs of a sweep (a sequence of :class:`RunRecord`).

    Attributes
    ----------
    records : tuple of RunRecord, in commit order
    sweep_data : dict, the normalized sweep the store was made for
    sweep_hash : str
    path : Path of the store's folder
    total : int or None, the sweep's number of runs (more than ``len(records)`` while the
        store is partial: still being filled, or left by a sweep that stopped)
    """

    records: tuple[RunRecord, ...]
    sweep_data: dict = field(repr=False)
    sweep_hash: str
    path: Path
    base_dir: Path | None = field(default=None, repr=False)
    total: int | None = None

    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self):
        return iter(self.records)

    def __getitem__(self, i):
        return self.records[i]

    @property
    def partial(self) -> bool:
        """True if the sweep has runs the store does not hold yet."""
        return self.total is not None and len(self.records) < self.total

    @property
    def controllers(self) -> tuple[str, ...]:
        return tuple(self.sweep_data["controllers"])

    @property
    def primary(self) -> str:
        return self.sweep_data["metrics"]["primary"]

    def sweep(self) -> Sweep:
        """The sweep these runs belong to, rebuilt from the store."""
        return Sweep.from_normalized(self.sweep_data, base_dir=self.base_dir)

    def to_pandas(self):
        """One row per run: ``run_id, controller, status, error, wall_s, finished_at,
        reference_outside_limits``, then
        one column per varied parameter (``grid``, ``draw``, grid keys, ``mc.*``) and one
        per metric. Needs pandas."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas() needs pandas: pip install pandas") from None
        rows = []
        for r in self.records:
            row = {"run_id": r.run_id, "controller": r.controller, "status": r.status, "error": r.error,
                   "wall_s": r.wall_s, "finished_at": r.finished_at,
                   "reference_outside_limits": r.reference_outside_limits}
            for k, v in r.params.items():
                row[k] = json.dumps(v) if isinstance(v, (list, dict)) else v
            for k, v in r.metrics.items():
                row[k if k not in row else f"metric:{k}"] = v
            rows.append(row)
        return pd.DataFrame(rows)


def load_results(out) -> Results:
    """Read every finished run of the store in folder ``out`` (``out/runs.sqlite``),
    read-only: a sweep may be writing into it meanwhile.

    Raises
    ------
    StoreError
        If there is no store, or it is corrupt or of another schema version.
    """
    with RunStore(out, None, schema_version=SCHEMA_VERSION) as store:
        records = tuple(store.records())
        meta, total = store.meta, store.total
    base_dir = Path(meta["base_dir"]) if meta.get("base_dir") else None
    return Results(records, json.loads(meta["sweep"]), meta["sweep_hash"], Path(out), base_dir, total)
