"""Figures of a sweep (matplotlib, Agg, PNG): box plots per controller, heat maps of 2-D grids."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armtrack.report.figures import _save  # noqa: E402  (one way to save a figure)

__all__ = ["plot_boxes", "plot_heatmap", "write_figures"]



def plot_boxes(res, metric: str, path) -> Path:
    """One box per controller of ``metric`` over its runs (log scale when all values are
    positive and span more than a decade); runs without a value are counted in the label."""
    data, labels = [], []
    for c in res.controllers:
        vals = [r.metrics.get(metric) for r in res if r.controller == c]
        ok = [v for v in vals if isinstance(v, (int, float)) and math.isfinite(v)]
        missing = len(vals) - len(ok)
        data.append(ok if ok else [np.nan])
        labels.append(f"{c}\n({missing} missing)" if missing else c)
    fig, ax = plt.subplots(figsize=(1.4 * len(data) + 2.5, 4.2))
    ax.boxplot(data, whis=(5, 95), showfliers=True)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    flat = np.array([v for d in data for v in d if np.isfinite(v)])
    if flat.size and flat.min() > 0 and flat.max() / flat.min() > 10:
        ax.set_yscale("log")
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} per controller (whiskers: 5th–95th percentile)")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_heatmap(grid, title: str, path) -> Path:
    """``grid = (key_x, xs, key_y, ys, Z)`` as a colour map of log10(Z), values printed."""
    kx, xs, ky, ys, Z = grid
    fig, ax = plt.subplots(figsize=(1.2 * len(xs) + 3, 0.8 * len(ys) + 2.5))
    with np.errstate(divide="ignore", invalid="ignore"):
        L = np.where((Z > 0) & np.isfinite(Z), np.log10(np.where(Z > 0, Z, 1.0)), np.nan)
    im = ax.imshow(L, origin="lower", cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, (int, float)) else str(x) for x in xs])
    ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, (int, float)) else str(y) for y in ys])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    for i in range(len(ys)):
        for j in range(len(xs)):
            v = Z[i, j]
            ax.text(j, i, "fail" if not np.isfinite(v) else f"{v:.2g}", ha="center", va="center", color="w", fontsize=8)
    fig.colorbar(im, ax=ax, label="log10")
    ax.set_title(title)
    fig.tight_layout()
    return _save(fig, path)


def write_figures(res, out_dir) -> list[Path]:
    """A sweep's figures: a box plot per metric, a heat map per controller with a 2-D grid."""
    from armtrack.studies.summary import grid_table, metric_names

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [plot_boxes(res, m, out / f"box_{m}.png") for m in metric_names(res, per_joint=False)]
    for c in res.controllers:
        g = grid_table(res, c)
        if g is not None:
            written.append(plot_heatmap(g, f"{c}: median {res.primary}", out / f"heatmap_{c}.png"))
    return written
