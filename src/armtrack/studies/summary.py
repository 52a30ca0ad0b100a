"""Summaries of a finished (or partly finished) sweep: statistics per controller, paired
win rates, 2-D grid tables and each controller's worst-case plant.

Conventions: every metric is "lower is better". Statistics are over the runs that
produced a value (``n``); a run that diverged or failed (:attr:`RunStatus.is_failure`)
counts in ``failure_rate`` and, in a paired comparison, loses to any run that has a value
(two missing values tie); a run that finished outside the limits is counted beside it
(``limits_exceeded_rate``), not inside it.
``p95`` is numpy's linear-interpolated 95th percentile; ``worst`` the largest value.
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from armtrack.sim.result import RunStatus
from armtrack.studies.results import Results

__all__ = ["controller_stats", "failure_table", "win_rates", "grid_table", "worst_runs", "write_report"]


def _value(rec, metric):
    v = rec.metrics.get(metric)
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


def metric_names(res: Results, per_joint: bool = True) -> list[str]:
    """Metric names in first-seen order (``name.jK`` entries only if ``per_joint``)."""
    seen: dict[str, None] = {}
    for r in res:
        for k in r.metrics:
            if per_joint or ".j" not in k:
                seen.setdefault(k, None)
    return list(seen)


def controller_stats(res: Results, metrics=None) -> list[dict]:
    """Per controller and metric: ``n``, ``median``, ``p95``, ``worst``."""
    metrics = metrics or metric_names(res)
    rows = []
    for c in res.controllers:
        recs = [r for r in res if r.controller == c]
        for m in metrics:
            vals = np.array([v for r in recs if (v := _value(r, m)) is not None])
            row = {"controller": c, "metric": m, "n": int(vals.size)}
            if vals.size:
                row.update(median=float(np.median(vals)), p95=float(np.percentile(vals, 95)), worst=float(vals.max()))
            else:
                row.update(median=None, p95=None, worst=None)
            rows.append(row)
    return rows


def failure_table(res: Results) -> list[dict]:
    """Per controller: runs by status, ``failure_rate`` = (diverged + failed) / runs and,
    beside it, ``limits_exceeded_rate`` = limits_exceeded / runs."""
    rows = []
    for c in res.controllers:
        counts = defaultdict(int)
        for r in res:
            if r.controller == c:
                counts[RunStatus(r.status)] += 1
        n = sum(counts.values())
        bad = sum(k for s, k in counts.items() if s.is_failure)
        row = {"controller": c, "runs": n}
        row.update({s.value: counts[s] for s in RunStatus})
        row.update(failure_rate=bad / n if n else None,
                   limits_exceeded_rate=counts[RunStatus.LIMITS_EXCEEDED] / n if n else None)
        rows.append(row)
    return rows


def _pair_key(rec, common: set[str]):
    p = rec.params
    return (p.get("draw", 0), json.dumps({k: p[k] for k in sorted(common) if k in p}, sort_keys=True))


def win_rates(res: Results, metric: str | None = None) -> list[dict]:
    """Paired comparison of every ordered pair of controllers on ``metric`` (default the
    primary). Runs pair on the draw index and the grid keys both controllers have; where
    a controller has several grid points per pair (its own gains), its best one counts.

    ``win_rate`` = (wins + ties / 2) / pairs of the first controller."""
    metric = metric or res.primary
    keys_of = defaultdict(set)
    for r in res:
        keys_of[r.controller] |= {k for k in r.params if k not in ("grid", "draw") and not k.startswith("mc.")}
    rows = []
    ctrls = res.controllers
    for a in ctrls:
        for b in ctrls:
            if a == b:
                continue
            common = keys_of[a] & keys_of[b]
            best = {a: {}, b: {}}
            for r in res:
                if r.controller in (a, b):
                    k = _pair_key(r, common)
                    v = _value(r, metric)
                    v = math.inf if v is None else v
                    best[r.controller][k] = min(best[r.controller].get(k, math.inf), v)
            keys = sorted(set(best[a]) & set(best[b]))
            wins = sum(1 for k in keys if best[a][k] < best[b][k])
            ties = sum(1 for k in keys if best[a][k] == best[b][k])
            n = len(keys)
            rows.append({"controller": a, "versus": b, "metric": metric, "pairs": n, "wins": wins,
                         "losses": n - wins - ties, "ties": ties,
                         "win_rate": (wins + 0.5 * ties) / n if n else None})
    return rows


def grid_table(res: Results, controller: str, metric: str | None = None):
    """For a controller with exactly two grid keys: ``(key_x, xs, key_y, ys, Z)`` where
    ``Z[i, j]`` is the median of ``metric`` over draws at ``(ys[i], xs[j])``; else None."""
    metric = metric or res.primary
    grid = res.sweep_data["grid"]
    recs = [r for r in res if r.controller == controller]
    keys = [k for k in grid if any(k in r.params for r in recs)]
    if len(keys) != 2:
        return None
    kx, ky = keys
    xs, ys = list(dict.fromkeys(grid[kx])), list(dict.fromkeys(grid[ky]))
    cells = defaultdict(list)
    for r in recs:
        v = _value(r, metric)
        cells[(r.params[ky], r.params[kx])].append(math.inf if v is None else v)
    Z = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if cells.get((y, x)):
                Z[i, j] = float(np.median(cells[(y, x)]))
    return kx, xs, ky, ys, Z


def worst_runs(res: Results, metric: str | None = None) -> dict:
    """Each controller's worst run: a diverged or failed one first, else the largest
    ``metric`` (ties: the first committed)."""
    metric = metric or res.primary
    out = {}
    for c in res.controllers:
        worst, wv = None, -math.inf
        for r in res:
            if r.controller != c:
                continue
            v = _value(r, metric)
            key = math.inf if (v is None or RunStatus(r.status).is_failure) else v
            if key > wv:
                worst, wv = r, key
        if worst is not None:
            out[c] = worst
    return out


def _write_csv(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as f:
        if not rows:
            f.write("")
            return path
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if v is None else (f"{v:.17g}" if isinstance(v, float) else v)) for k, v in row.items()})
    return path


def write_report(res: Results, out_dir) -> list[Path]:
    """Write the summary tables (CSV) and worst-case scenarios (TOML); the figures are
    :func:`armtrack.report.studies.write_figures`'s."""
    import tomli_w

    from armtrack.scenario.core import toml_safe

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [
        _write_csv(out / "summary.csv", controller_stats(res)),
        _write_csv(out / "failures.csv", failure_table(res)),
        _write_csv(out / "win_rates.csv", win_rates(res)),
    ]
    sweep = res.sweep()
    worst_rows = []
    for c, rec in worst_runs(res).items():
        if "trial" in rec.params:  # a tune's run: its trial's values on the base, at its draw
            point = {k: v for k, v in rec.params.items() if k not in ("grid", "draw", "trial") and not k.startswith("mc.")}
            spec = sweep.spec_at(c, point, int(rec.params.get("draw", 0)))
        else:
            spec = sweep.spec(c, int(rec.params.get("grid", 0)), int(rec.params.get("draw", 0)))
        note = ""
        if spec.run_id != rec.run_id:
            # The same grid point and draw, resolved by this armtrack version, which fills
            # in the scenario differently (new keys): say so rather than refuse.
            note = (f"# Note: rebuilt by this armtrack version as run {spec.run_id}; the store's run {rec.run_id} was "
                    "resolved by another version, so a re-run may differ slightly.\n")
        d = dict(spec.scenario_dict)
        d["name"] = f"worst {res.primary} of {c}: run {rec.run_id} ({rec.status})"
        path = out / f"worst_{c}.toml"
        path.write_text(
            f"# Worst-case plant of {c} in sweep {res.sweep_hash[:12]} ({res.primary} = {rec.metrics.get(res.primary)}, "
            f"status {rec.status}).\n# Re-run: armtrack simulate {path.name} --out DIR\n" + note + tomli_w.dumps(toml_safe(d)))
        written.append(path)
        worst_rows.append({"controller": c, "run_id": rec.run_id, "status": rec.status,
                           res.primary: rec.metrics.get(res.primary), "file": path.name,
                           "params": json.dumps(rec.params, sort_keys=True)})
    written.append(_write_csv(out / "worst_cases.csv", worst_rows))
    for c in res.controllers:
        g = grid_table(res, c)
        if g is not None:
            kx, xs, ky, ys, Z = g
            rows = [{ky: y, **{f"{kx}={x}": (None if not math.isfinite(Z[i, j]) else float(Z[i, j]))
                               for j, x in enumerate(xs)}} for i, y in enumerate(ys)]
            written.append(_write_csv(out / f"grid_{c}.csv", rows))
    return written
