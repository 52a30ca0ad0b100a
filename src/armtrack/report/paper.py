"""Figures of the paper's evaluation (``armtrack reproduce``), each as PNG and SVG.

Every function takes plain data (the ``results.json`` dict of
:mod:`armtrack.experiments.reproduce`, or logged runs) and a folder, writes
``<stem>.png`` and ``<stem>.svg`` there and returns the stem. Output is byte-stable:
PNGs carry no software tag, SVGs no date, and SVG element ids come from a fixed salt.
Long time series are reduced to a per-bin envelope before plotting by
:mod:`armtrack.report.series` (the one reducer of every figure: the max of |e| per bin
keeps every band and peak visible at a fraction of the file size).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armtrack.report.palette import (controller_color, controller_label, cycle_color, planner_color,  # noqa: E402
                                     planner_label)
from armtrack.report.figures import _save  # noqa: E402
from armtrack.report.series import envelope_max, envelope_min_max, event_marks  # noqa: E402

__all__ = [
    "FIGURES",
    "save",
    "spacing_study",
    "sensitivity_figure",
    "fig9_friction",
    "fig10_load",
    "fig10_zoom",
    "arm_friction",
    "arm_load",
]

#: Stem -> caption of every figure the report shows.
FIGURES = {
    "fig4_joint1": "Fig. 4: joint 1 position, velocity and acceleration over the first second of the rectangle "
                   "(drawn by report.figures, as armtrack rectangle draws it).",
    "fig5_cartesian_error": "Fig. 5: Cartesian error of the three planned trajectories along the rectangle, with the "
                            "paper's maxima (drawn by report.figures, as armtrack rectangle draws it).",
    "spacing_study": "Spacing study: max Cartesian error against waypoint spacing (log–log); dashed: the paper's figures.",
    "fig6_w_init": "Fig. 6: tracking error with the three initial weight matrices Ŵ(0) (D, E, F).",
    "fig7_c_init": "Fig. 7: tracking error with the three initial Gaussian centres and widths c(0), κ(0).",
    "fig8_gamma": "Fig. 8: tracking error with the three Γ_w (a) and the three Γ_c = Γ_κ (b).",
    "fig9_friction": "Fig. 9: tracking error around the friction step (k_f 0.75 → 1.0 at 10 s).",
    "fig10_load": "Fig. 10: lumped unknown torque F and the networks' estimates F̂ (a), approximation error F − F̂ (b).",
    "fig10_zoom": "Fig. 10 zoomed: F − F̂ over the half-second after each load jump (the paper's 0.03 s against ours).",
}
_RC = {"svg.hashsalt": "armtrack", "svg.fonttype": "path", "font.size": 9}


def save(fig, folder, stem: str) -> str:
    """Write ``stem.svg`` and ``stem.png`` (:func:`armtrack.report.figures._save`) into
    ``folder`` (byte-stable) and close ``fig``."""
    folder = Path(folder)
    with plt.rc_context(_RC):
        fig.savefig(folder / f"{stem}.svg", metadata={"Date": None, "Creator": None})
        _save(fig, folder / f"{stem}.png")
    plt.close(fig)
    return stem


def _figure(*args, **kw):
    with plt.rc_context(_RC):
        return plt.subplots(*args, **kw)


def _envelope(t, y):
    """Per-bin max of |y| (:func:`armtrack.report.series.envelope_max`)."""
    return envelope_max(np.asarray(t), np.abs(np.asarray(y)))


def _label_events(ax, events, labels, *, y=0.97) -> None:
    """Dotted lines at the events, each labelled with what it changed."""
    trans = matplotlib.transforms.blended_transform_factory(ax.transData, ax.transAxes)
    for ev, text in zip(events, labels):
        ax.axvline(ev["time_s"], color="k", lw=0.6, ls=":")
        ax.text(ev["time_s"], y, " " + text, transform=trans, rotation=90, va="top", ha="right", fontsize=7,
                color="0.2", bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))


def _marks(runs):
    first = next((r for r in runs.values() if r is not None and len(r.t)), None)
    return event_marks(first) if first is not None else ([], [])


def _floor(y, lo=1e-9):
    return np.maximum(y, lo)


def _log_axis(ax, lo=None, hi=None):
    """Log y axis with decade ticks only: minor-tick labels on a wide log range cost
    seconds of layout per figure and say nothing."""
    ax.set_yscale("log")
    if lo is not None and hi is not None and hi > lo > 0:
        ax.set_ylim(lo, hi)
    ax.yaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10.0, numticks=6))
    ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def _limits(arrays, floor=1e-9):
    vals = [np.asarray(a)[np.isfinite(a)] for a in arrays if a is not None and np.size(a)]
    vals = [v[v > 0] for v in vals if v.size]
    vals = [v for v in vals if v.size]
    if not vals:
        return 1e-9, 1.0  # nothing drawn (every run stopped): an empty axis, still a log one
    hi = max(float(v.max()) for v in vals)
    lo = max(floor, min(float(np.percentile(v, 1)) for v in vals))
    return 10 ** np.floor(np.log10(lo)), 10 ** np.ceil(np.log10(hi))


# ----------------------------------------------------------------------------- rectangle
def spacing_study(study: dict, paper: dict, folder) -> str:
    fig, ax = _figure(figsize=(6.5, 4.2))
    sp = study["spacings_cm"]
    for m, ls in zip(("cubic", "quintic", "bspline5"), ("--", "-.", ":")):
        ax.plot(sp, study["max_cartesian_error_cm"][m], "o-", color=planner_color(m), label=planner_label(m))
        ax.axhline(paper[m], color=planner_color(m), ls=ls, lw=1.0, label=f"paper, {planner_label(m)}: {paper[m]:g} cm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(sp, [f"{x:g}" for x in sp])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.invert_xaxis()
    ax.set_xlabel("waypoint spacing [cm] (finer →)")
    ax.set_ylabel("max Cartesian error [cm]")
    ax.set_title("Rectangle: max Cartesian error against waypoint spacing")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, folder, "spacing_study")


# ----------------------------------------------------------------------------- sensitivity
def sensitivity_figure(stem: str, panels: list, folder) -> str:
    """``panels``: list of (title, [(label, SimResult or None), ...]); one row of two axes
    (joint 1, joint 2) per panel, |e| on a log scale."""
    fig, axes = _figure(len(panels), 2, figsize=(9, 2.9 * len(panels)), squeeze=False)
    for (title, runs), row in zip(panels, axes):
        drawn = []
        for k, (label, res) in enumerate(runs):
            if res is None or len(res.t) == 0:
                continue
            t, y = _envelope(res.t, res.e)
            drawn.append(y)
            for j in range(2):
                row[j].plot(t, _floor(y[:, j]), lw=0.9, color=cycle_color(k), label=label)
        lo, hi = _limits(drawn)
        for j in range(2):
            _log_axis(row[j], lo, hi)
            row[j].set_title(f"{title}: joint {j + 1}", fontsize=9)
            row[j].set_ylabel("|e| [rad]")
            row[j].grid(alpha=0.3, which="both")
        row[0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout()
    return save(fig, folder, stem)


# ----------------------------------------------------------------------------- friction, load
def _errors_from(axes, runs: dict, t_from: float, *, lw: float) -> list:
    """Each run's per-bin max of |e| from ``t_from`` on, one joint per axis; the envelopes
    drawn (for the shared log limits)."""
    drawn = []
    for c, res in runs.items():
        if res is None or len(res.t) == 0:
            continue
        mask = res.t >= t_from
        t, y = _envelope(res.t[mask], res.e[mask])
        drawn.append(y)
        for j, ax in enumerate(axes):
            ax.plot(t, _floor(y[:, j]), lw=lw, color=controller_color(c), label=controller_label(c))
    return drawn


def fig9_friction(runs: dict, events: list, folder) -> str:
    t_event = min(e["time_s"] for e in events)
    marks = _marks(runs)
    fig, axes = _figure(2, 1, figsize=(8, 6), sharex=True)
    drawn = _errors_from(axes, runs, t_event - 1.0, lw=0.9)
    lo, hi = _limits(drawn)
    for j in range(2):
        _label_events(axes[j], *marks)
        _log_axis(axes[j], lo, hi)
        axes[j].set_ylabel(f"|e{j + 1}| [rad]")
        axes[j].grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title(f"Friction step at {t_event:g} s (planar2; per-bin max of |e|)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return save(fig, folder, "fig9_friction")


def fig10_load(runs: dict, events: list, folder, *, t_from_s: float = 1.0) -> str:
    """F and F̂ (top) and F − F̂ (bottom) per joint, from ``t_from_s`` on (the start-up
    transient, hundreds of N·m while the initial error is taken up, would hide the jumps)."""
    marks = _marks(runs)
    fig, axes = _figure(2, 2, figsize=(10, 6), sharex=True)
    for c in ("afnnc", "rbf"):
        res = runs.get(c)
        if res is None or len(res.t) == 0:
            continue
        keep = res.t >= t_from_s
        tt = res.t[keep]
        for j in range(2):
            if c == "afnnc":
                t, f = envelope_min_max(tt, res.f_true[keep, j])
                axes[0, j].plot(t, f, color="k", lw=1.6, label="F (true)")
            t, fh = envelope_min_max(tt, res.f_hat[keep, j])
            axes[0, j].plot(t, fh, color=controller_color(c), lw=0.8, label=f"F̂ {controller_label(c)}")
            t, err = envelope_min_max(tt, res.f_true[keep, j] - res.f_hat[keep, j])
            axes[1, j].plot(t, err, color=controller_color(c), lw=0.8, label=controller_label(c))
    for j in range(2):
        axes[0, j].set_title(f"joint {j + 1} (from {t_from_s:g} s)")
        axes[0, j].set_ylabel("torque [N·m]")
        axes[1, j].set_ylabel("F − F̂ [N·m]")
        axes[1, j].axhspan(-2.0, 2.0, color="0.88", zorder=0, label="±2 N·m")
        axes[1, j].set_xlabel("time [s]")
        for r, ax in enumerate(axes[:, j]):
            if r == 0:
                _label_events(ax, *marks)
            else:
                for ev in marks[0]:
                    ax.axvline(ev["time_s"], color="k", lw=0.6, ls=":")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    fig.tight_layout()
    return save(fig, folder, "fig10_load")


def fig10_zoom(runs: dict, events: list, folder, *, span_s: float = 0.5, band_nm: float = 2.0) -> str:
    """F − F̂ of each estimating controller over ``span_s`` after each load jump (one
    column per jump, one row per joint; every sample drawn), with the ±``band_nm`` band and
    the paper's 0.03 s response time marked."""
    marks, labels = _marks(runs)
    jumps = marks or sorted(events, key=lambda e: e["time_s"])
    labels = labels or [""] * len(jumps)
    fig, axes = _figure(2, len(jumps), figsize=(5 * len(jumps), 5.5), squeeze=False)
    for k, (ev, lab) in enumerate(zip(jumps, labels)):
        te = ev["time_s"]
        for c in ("afnnc", "rbf"):
            res = runs.get(c)
            if res is None or len(res.t) == 0:
                continue
            keep = (res.t >= te - 0.05) & (res.t <= te + span_s)
            for j in range(2):
                axes[j, k].plot(res.t[keep] - te, res.f_true[keep, j] - res.f_hat[keep, j], color=controller_color(c),
                                lw=1.0, label=controller_label(c))
        for j in range(2):
            ax = axes[j, k]
            ax.axhspan(-band_nm, band_nm, color="0.88", zorder=0, label=f"±{band_nm:g} N·m")
            ax.axvline(0.0, color="k", lw=0.6, ls=":")
            ax.axvline(0.03, color="C3", lw=0.8, ls="--", label="paper: 0.03 s")
            ax.set_title(f"joint {j + 1}, after {lab or f'the jump at {te:g} s'} at {te:g} s", fontsize=8)
            ax.set_ylabel("F − F̂ [N·m]")
            ax.grid(alpha=0.3)
        axes[-1, k].set_xlabel(f"time after {te:g} s [s]")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return save(fig, folder, "fig10_zoom")


# ----------------------------------------------------------------------------- other arms
def _joint_grid(n: int, height_per_row: float = 1.9):
    """One axis per joint, two columns from four joints on; the spare axis hidden."""
    cols = 1 if n <= 3 else 2
    rows = -(-n // cols)
    fig, axes = _figure(rows, cols, figsize=(10 if cols == 2 else 8, 1.2 + height_per_row * rows), sharex=True,
                        squeeze=False)
    flat = list(axes.T.flat) if cols == 2 else list(axes.flat)  # joints down the first column, then the second
    for ax in flat[n:]:
        ax.set_visible(False)
    bottoms = [max((k for k in range(n) if k // rows == col), default=None) for col in range(cols)]
    bottoms = [flat[k] for k in bottoms if k is not None]
    for ax in bottoms:  # a column's last joint above a hidden axis keeps its time labels
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel("time [s]")
    return fig, flat[:n], bottoms


def arm_friction(runs: dict, folder, *, stem: str, robot: str, gains: str = "at its tuned gains") -> str:
    """Fig. 9 on another arm: |e| of every joint around the friction step (the runs' first
    event), every controller at its own tuned gains (per-bin max of |e|, log axis)."""
    marks = _marks(runs)
    t_event = min((ev["time_s"] for ev in marks[0]), default=0.0)
    first = next((r for r in runs.values() if r is not None and len(r.t)), None)
    n = first.e.shape[1] if first is not None else 1
    fig, axes, _bottoms = _joint_grid(n)
    drawn = _errors_from(axes, runs, t_event - 1.0, lw=0.8)
    lo, hi = _limits(drawn)
    for j, ax in enumerate(axes):
        _label_events(ax, *marks)
        _log_axis(ax, lo, hi)
        ax.set_ylabel(f"|e{j + 1}| [rad]")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, ncol=3)
    fig.suptitle(f"Friction step at {t_event:g} s on the {robot}, each controller {gains} (per-bin max of |e|)",
                 fontsize=9)
    fig.tight_layout()
    return save(fig, folder, stem)


def arm_load(runs: dict, folder, *, stem: str, robot: str, gains: str = "at its tuned gains",
             band_nm: float = 2.0, t_from_s: float = 1.0) -> str:
    """Fig. 10(b) on another arm: F − F̂ of every joint for the two estimating controllers
    (per-bin min and max), from ``t_from_s`` on, the payload changes marked."""
    marks = _marks(runs)
    first = next((r for r in runs.values() if r is not None and len(r.t)), None)
    n = first.e.shape[1] if first is not None else 1
    fig, axes, _bottoms = _joint_grid(n)
    for c in ("afnnc", "rbf"):
        res = runs.get(c)
        if res is None or len(res.t) == 0:
            continue
        keep = res.t >= t_from_s
        for j in range(n):
            t, err = envelope_min_max(res.t[keep], res.f_true[keep, j] - res.f_hat[keep, j])
            axes[j].plot(t, err, color=controller_color(c), lw=0.8, label=controller_label(c))
    for j, ax in enumerate(axes):
        ax.axhspan(-band_nm, band_nm, color="0.88", zorder=0, label=f"±{band_nm:g} N·m")
        _label_events(ax, *marks)
        ax.set_ylabel(f"F{j + 1} − F̂{j + 1} [N·m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    fig.suptitle(f"Load change on the {robot}: approximation error F − F̂ per joint, each controller {gains} "
                 f"(from {t_from_s:g} s)", fontsize=9)
    fig.tight_layout()
    return save(fig, folder, stem)
