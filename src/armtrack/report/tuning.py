"""Figures of a tune (matplotlib, Agg, PNG) in ``DIR/report/``: each controller's best
so far against finished trials, Optuna's parameter importances (PED-ANOVA) and slice
plots (``optuna.visualization.matplotlib``)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import matplotlib.pyplot as plt

from armtrack.report.studies import _save  # one way to save a study's figure (Agg, no timestamp)

__all__ = ["plot_convergence", "plot_importances", "write_figures"]


def plot_convergence(summary: dict, path) -> Path:
    """Best feasible objective so far against finished trials, one line per controller."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c, e in summary["controllers"].items():
        pts = [(i, v) for i, _, v in e["convergence"] if v is not None]
        if pts:
            ax.step([p[0] for p in pts], [p[1] for p in pts], where="post", label=c)
    ax.set_xlabel("finished trials")
    obj = summary["objective"]
    ax.set_ylabel(f"best {obj['aggregate']} of {obj['metric']}")
    if any(ln.get_ydata().size for ln in ax.get_lines()):
        ax.set_yscale("log")
        ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title(f"{summary['tune'] or 'tune'}: convergence")
    fig.tight_layout()
    return _save(fig, path)


def plot_importances(summary: dict, path) -> Path:
    """PED-ANOVA importances of each controller's parameters (bars)."""
    rows = [(c, e["importances"]) for c, e in summary["controllers"].items() if e.get("importances")]
    fig, axes = plt.subplots(1, max(1, len(rows)), figsize=(2.6 * max(1, len(rows)) + 1, 3.6), squeeze=False)
    for ax, (c, imp) in zip(axes[0], rows):
        keys = list(imp)
        ax.barh(keys, [imp[k] for k in keys])
        ax.set_title(c)
        ax.set_xlim(0, 1)
        ax.tick_params(axis="y", labelsize=7)
    if not rows:
        axes[0][0].text(0.5, 0.5, "too few complete trials", ha="center", va="center")
        axes[0][0].set_axis_off()
    fig.suptitle("parameter importances (PED-ANOVA)")
    fig.tight_layout()
    return _save(fig, path)


def write_figures(out_dir, report_dir=None) -> list[Path]:
    """Every figure of the tune in ``out_dir`` into ``report_dir`` (default ``out_dir/report``)."""
    import optuna
    from optuna.visualization.matplotlib import plot_slice

    from armtrack.studies.tuning import STUDY_DB

    out = Path(out_dir)
    rep = Path(report_dir) if report_dir else out / "report"
    rep.mkdir(parents=True, exist_ok=True)
    summary = json.loads((out / "tune_summary.json").read_text(encoding="utf-8"))
    written = [plot_convergence(summary, rep / "convergence.png"), plot_importances(summary, rep / "importances.png")]
    storage = f"sqlite:///{(out / STUDY_DB).resolve()}"
    for c in summary["controllers"]:
        study = optuna.load_study(study_name=c, storage=storage)
        if not any(t.state == optuna.trial.TrialState.COMPLETE for t in study.get_trials(deepcopy=False)):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # optuna's matplotlib backend is "experimental"
            ax = plot_slice(study)
        fig = (ax.flat[0] if hasattr(ax, "flat") else ax).get_figure()
        fig.suptitle(f"{c}: objective against each parameter")
        written.append(_save(fig, rep / f"slice_{c}.png"))
    return written
