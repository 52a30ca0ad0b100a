"""Figures of a tune (matplotlib, Agg, PNG) in ``DIR/report/``: each controller's best
so far against finished trials, Optuna's parameter importances (PED-ANOVA) and slice
plots (``optuna.visualization.matplotlib``)."""

from __future__ import annotations

import json
import math
import textwrap
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.ticker import FuncFormatter, MaxNLocator, NullFormatter

from armtrack.report.figures import _save  # one way to save a figure (Agg, no timestamp)

__all__ = ["plot_convergence", "plot_importances", "write_figures"]


def plot_convergence(summary: dict, path) -> Path:
    """Best feasible objective so far against finished trials, one line per controller."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c, e in summary["controllers"].items():
        pts = [(i, v) for i, _, v in e["convergence"] if v is not None]
        if pts:
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            if e["convergence"][-1][0] > xs[-1]:  # the best so far holds to the last finished trial
                xs, ys = xs + [e["convergence"][-1][0]], ys + [ys[-1]]
            # a mark at each value: a best found at the last trial is a point, not a line
            ax.step(xs, ys, where="post", label=c, marker="o", markersize=3, markevery=list(range(len(pts))))
    ax.set_xlabel("finished trials")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    obj = summary["objective"]
    ax.set_ylabel(f"best {obj['aggregate']} of {obj['metric']}")
    if any(ln.get_ydata().size for ln in ax.get_lines()):
        ax.set_yscale("log")
        _round_log_ticks(ax.yaxis)  # a few labels: the minor ones ran into the axis label
        ax.legend(loc="best", fontsize=8)  # not over a line's last point
    ax.grid(True, which="both", alpha=0.3)
    unseen = [c for c, e in summary["controllers"].items() if all(v is None for _, _, v in e["convergence"])]
    ax.set_title(f"{summary['tune'] or 'tune'}: convergence" + (
        f"\n(no feasible trial: {', '.join(unseen)})" if unseen else ""), fontsize="medium" if unseen else None)
    fig.tight_layout()
    return _save(fig, path)


def plot_importances(summary: dict, path) -> Path:
    """PED-ANOVA importances of each controller's parameters (bars)."""
    rows = [(c, e["importances"]) for c, e in summary["controllers"].items() if e.get("importances")]
    fig, axes = plt.subplots(1, max(1, len(rows)), figsize=(2.6 * max(1, len(rows)) + 1, 3.6), squeeze=False)
    for ax, (c, imp) in zip(axes[0], rows):
        keys = list(imp)
        ax.barh(keys, [imp[k] for k in keys])
        n = ((summary["controllers"][c].get("trials") or {}).get("complete"))
        ax.set_title(c if n is None else f"{c} ({n} complete trials)", fontsize="medium")
        ax.set_xlim(0, 1)
        ax.tick_params(axis="y", labelsize=7)
    if not rows:
        axes[0][0].text(0.5, 0.5, "too few complete trials (two at least)", ha="center", va="center")
        axes[0][0].set_axis_off()
    few = [c for c, e in summary["controllers"].items() if not e.get("importances")]
    line = f"too few complete trials (two at least): {', '.join(few)}" if few and rows else ""
    # wrapped to the figure's width (about 7 pixels a character at this size)
    fig.suptitle("\n".join(["parameter importances (PED-ANOVA)",
                            *textwrap.wrap(line, int(fig.get_figwidth() * fig.dpi / 7.5))]),
                 fontsize="medium" if line else None)
    fig.tight_layout()
    return _save(fig, path)


def _log_ticks(lo: float, hi: float, most: int = 4) -> list[float]:
    """At most ``most`` ticks in [lo, hi] at 1-2-5 × 10^k (thinned to decades over a wide
    range), or, over less than a factor 5, three ticks evenly spaced in log."""
    e0, e1 = math.floor(math.log10(lo)), math.ceil(math.log10(hi))

    def at(subs):
        return [m * 10.0 ** e for e in range(e0, e1 + 1) for m in subs if lo <= m * 10.0 ** e <= hi]

    ticks = at((1.0, 2.0, 5.0))
    if len(ticks) > most and len(at((1.0,))) >= 2:
        ticks = at((1.0,))
    if len(ticks) > most:
        ticks = ticks[::math.ceil(len(ticks) / most)]
    if len(ticks) < 2:
        ticks = [float(f"{lo * (hi / lo) ** f:.2g}") for f in (0.15, 0.5, 0.85)]
    return ticks


def _round_log_ticks(axis) -> None:
    """A log ``axis`` labelled at a few round values (:func:`_log_ticks`), no minor labels."""
    axis.set_ticks(_log_ticks(*sorted(axis.get_view_interval())))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def slice_figure(study, name: str, objective: str | None = None):
    """Optuna's slice plot of ``study`` (controller ``name``): the objective (its y label
    ``objective``) against each parameter, with readable log ticks, one colour scale of
    whole trial numbers for every panel and a title that fits; None without a complete trial."""
    import numpy as np
    import optuna
    from matplotlib.colors import ListedColormap, Normalize
    from optuna.visualization.matplotlib import plot_slice

    trials = study.get_trials(deepcopy=False)
    numbers = [t.number for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    complete = len(numbers)
    if not complete:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna's matplotlib backend is "experimental"
        ax = plot_slice(study)
    axes = list(ax.flat) if hasattr(ax, "flat") else [ax]
    # one scale for every panel (optuna's own gives a lone trial another colour in each), its
    # lightest end still visible on the grey background
    norm = Normalize(vmin=min(numbers) - 0.5, vmax=max(numbers) + 0.5)
    cmap = ListedColormap(plt.get_cmap("Blues")(np.linspace(0.3, 1.0, 256)))
    scatters = [c for a in axes for c in a.collections if c.get_array() is not None]
    for c in scatters:
        c.set_cmap(cmap)
        c.set_norm(norm)
    for bar in {id(c.colorbar): c.colorbar for c in scatters if c.colorbar is not None}.values():
        bar.locator = MaxNLocator(integer=True, min_n_ticks=1)  # whole trial numbers, even for one trial
    if objective:
        axes[0].set_ylabel(objective)
    for a in axes:  # a few readable ticks (optuna's log axes label overlapping minor ticks)
        if a.get_xscale() == "log":
            _round_log_ticks(a.xaxis)
        else:
            a.xaxis.set_major_locator(MaxNLocator(4))
    fig = axes[0].get_figure()
    finished = sum(t.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED) for t in trials)
    # two lines: one would run past the edges of a figure of one or two parameters
    fig.suptitle(f"{name}: objective against each parameter\n({complete} of {finished} trials complete; "
                 "pruned and infeasible ones have no value)", fontsize="medium")
    _inside_left(fig)
    return fig


def _inside_left(fig) -> None:
    """Move the panels right until every label clears the figure's left edge (optuna's fixed
    margins cut a y label behind long tick labels)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    left = min(a.get_tightbbox(r).x0 for a in fig.axes)
    pad = 4.0  # pixels
    if left < pad:  # x -> shift + x (1 - shift) for every axes: the colour bar stays beside the panels
        shift = (pad - left) / fig.bbox.width
        for a in fig.axes:
            x0, y0, w, h = a.get_position().bounds
            a.set_position([shift + x0 * (1 - shift), y0, w * (1 - shift), h])


def write_figures(out_dir, report_dir=None) -> list[Path]:
    """Every figure of the tune in ``out_dir`` into ``report_dir`` (default ``out_dir/report``)."""
    import optuna

    from armtrack.studies.tuning import study_storage

    out = Path(out_dir)
    rep = Path(report_dir) if report_dir else out / "report"
    rep.mkdir(parents=True, exist_ok=True)
    summary = json.loads((out / "tune_summary.json").read_text(encoding="utf-8"))
    written = [plot_convergence(summary, rep / "convergence.png"), plot_importances(summary, rep / "importances.png")]
    storage = study_storage(out)
    for c in summary["controllers"]:
        obj = summary["objective"]
        fig = slice_figure(optuna.load_study(study_name=c, storage=storage), c, f"{obj['aggregate']} of {obj['metric']}")
        if fig is not None:
            written.append(_save(fig, rep / f"slice_{c}.png"))
    return written
