"""Figures (matplotlib, Agg backend, PNG). Only this layer draws; results never plot themselves.

Conventions of the closed-loop figures: the tracking error is drawn as |e| on a log axis
(a 0.05 rad start offset and a 1e-5 rad steady state both stay visible), one panel per
joint; every event is a dotted line labelled with what it changed ("payload 2→3 kg");
every title names the scenario. A log longer than a few thousand samples is drawn as its
per-bin envelope (max |e|; min and max τ), which keeps every peak and bounds the memory
and time a figure takes.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.ticker as mticker
import matplotlib.transforms as mtransforms
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from armtrack.report.palette import controller_color, planner_color, planner_label
# What the figures draw is computed without matplotlib (armtrack.report.series).
from armtrack.report.series import _abs_e, _status_note, envelope_max, event_labels, event_marks, tracking_series
from armtrack.report.series import E_FLOOR_RAD, MAX_POINTS, envelope_min_max  # noqa: F401  (figures' names too)

__all__ = [
    "plot_trajectory",
    "plot_rectangle_joint1",
    "plot_rectangle_cartesian_error",
    "plot_tracking",
    "draw_tracking",
    "plot_comparison",
    "event_labels",
]

#: How every PNG of armtrack is written (the command's figures, the studies' and the
#: paper's alike): one resolution, fixed metadata so the same figure gives the same bytes.
_SAVE = dict(dpi=110, metadata={"Software": None})


def _figure(**kwargs) -> Figure:
    """A figure on the Agg canvas, outside pyplot: nothing needs a screen, the output is a
    deterministic raster, and pyplot's import and figure registry are skipped (start-up time)."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path) -> Path:
    """Write ``fig`` to ``path`` as PNG (:data:`_SAVE`): the one way every figure of
    armtrack is saved (report.studies, report.tuning and report.paper call it). A pyplot
    figure (one with a window manager) is closed after it; an Agg :class:`Figure` made
    outside pyplot needs no closing, and pyplot is not imported for it."""
    path = Path(path)
    fig.savefig(path, **_SAVE)
    if getattr(fig.canvas, "manager", None) is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return path


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


class _PowerOfTen(mticker.LogFormatter):
    """Log-axis tick labels in plain text, ``10⁻⁵`` and ``2×10⁻⁵``: the same labels as
    matplotlib's default, without its mathtext, whose parsing is slow."""

    def _num_to_string(self, x, vmin, vmax):
        fx = math.log10(x)
        exponent = math.floor(fx + 1e-10)
        coeff = round(10 ** (fx - exponent))
        power = "10" + str(exponent).translate(_SUPERSCRIPT)
        return power if coeff == 1 else f"{coeff}×{power}"


def _log_y(ax) -> None:
    """A log y axis labelled by :class:`_PowerOfTen`."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(_PowerOfTen())
    ax.yaxis.set_minor_formatter(_PowerOfTen(labelOnlyBase=False))


def _fixed_margins(fig, *, left, right, bottom, top, wspace=0.0, hspace=0.0, rows=1, cols=1) -> None:
    """Place a grid of axes by margins and gaps given in inches: the layout of a figure of
    known contents, instead of measuring every text as ``tight_layout`` does (slow)."""
    w, h = fig.get_size_inches()
    ax_w = (w - left - right - (cols - 1) * wspace) / cols
    ax_h = (h - bottom - top - (rows - 1) * hspace) / rows
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        wspace=wspace / ax_w, hspace=hspace / ax_h)


# ------------------------------------------------------------------------------ helpers
def _mark_events(axes_rows, result, *, label_row=0) -> None:
    """Dotted lines at every event on every axis; labels on the axes of ``label_row``."""
    _draw_events(axes_rows, *event_marks(result), label_row=label_row)


def _draw_events(axes_rows, events, labels, *, label_row=0) -> None:
    for r, row in enumerate(axes_rows):
        for ax in row:
            trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
            for ev, text in zip(events, labels):
                ax.axvline(ev["time_s"], color="k", ls=":", lw=0.9, zorder=1)
                if r == label_row:
                    ax.text(ev["time_s"], 0.97, " " + text, transform=trans, rotation=90, va="top", ha="right",
                            fontsize=7, color="0.2",
                            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))


def _grid(n: int):
    """Rows × columns of one panel per joint: one column up to 3 joints, else two."""
    cols = 1 if n <= 3 else 2
    return math.ceil(n / cols), cols


# ------------------------------------------------------------------------------ planning
def plot_trajectory(traj, path, *, n_points: int = 1000) -> Path:
    """Position, velocity, acceleration and jerk of every joint (one panel per order)."""
    t = np.linspace(traj.t0, traj.tf, n_points)
    fig = _figure(figsize=(8, 9))
    axes = fig.subplots(4, 1, sharex=True)
    labels = ("position [rad]", "velocity [rad/s]", "acceleration [rad/s²]", "jerk [rad/s³]")
    for nu, (ax, lab) in enumerate(zip(axes, labels)):
        y = traj(t, nu)
        for j in range(traj.n_dof):
            ax.plot(t, y[:, j], lw=1.2, label=f"joint {j + 1}")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].plot(traj.times, traj.waypoints, "k.", ms=4)
    axes[0].legend(loc="best", fontsize=8, ncol=min(traj.n_dof, 6))
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(f"{traj.method} trajectory through {len(traj.times)} waypoints")
    fig.tight_layout()
    return _save(fig, path)


def plot_rectangle_joint1(result, path) -> Path:
    """Paper Fig. 4: joint-1 position, velocity and acceleration over [2, 3] s of each
    plan, with the ideal (IK of the path, and its velocity J⁺ṗ) where it is known."""
    fig = _figure(figsize=(7.5, 8.5))
    axes = fig.subplots(3, 1, sharex=True)
    for m, r in result.methods.items():
        for ax, y in zip(axes, (r.joint1_q, r.joint1_dq, r.joint1_ddq)):
            ax.plot(r.joint1_t, y, lw=1.4, color=planner_color(m), label=planner_label(m))
    t_w = next(iter(result.methods.values())).joint1_t
    if result.ideal_joint1_q is not None:
        axes[0].plot(t_w, result.ideal_joint1_q, "k--", lw=1.2, label="ideal (IK of the path)")
        axes[1].plot(t_w, result.ideal_joint1_dq, "k--", lw=1.2, label="ideal (J⁺ṗ)")
    for ax, lab in zip(axes, ("q1 [rad]", "dq1 [rad/s]", "ddq1 [rad/s²]")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    fig.suptitle(f"Fig. 4, rectangle benchmark: joint 1 of the {result.robot}\n"
                 f"base frame {result.base_frame}, {result.spacing_cm:g} cm waypoint spacing", fontsize=10)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return _save(fig, path)


def plot_rectangle_cartesian_error(result, path, *, paper: dict | None = None) -> Path:
    """Paper Fig. 5: Cartesian error |FK(q(t)) − p_ideal(t)| of each plan [cm], on a dense
    grid, with the paper's 200 evaluation samples marked and the corner instants.

    ``paper`` (``{planner: max error [cm]}``), if given, draws the paper's published
    maxima as labelled horizontal lines, one line style each. ``armtrack rectangle`` and
    ``armtrack reproduce`` draw Fig. 5 with this one function (the CLI and the report).
    """
    fig = _figure(figsize=(8, 4.5))
    ax = fig.subplots()
    dense = result.dense_times is not None
    for m, r in result.methods.items():
        color = planner_color(m)
        label = f"{planner_label(m)} (max over samples {r.max_cartesian_error_cm:.3g} cm)"
        if dense:
            ax.plot(result.dense_times, r.dense_cartesian_error_cm, lw=1.1, color=color, label=label)
            ax.plot(result.sample_times, r.cartesian_error_cm, "o", ms=2.2, color=color, mfc="none", mew=0.7)
        else:
            ax.plot(result.sample_times, r.cartesian_error_cm, lw=1.3, color=color, label=label)
    ax.plot([], [], "o", ms=3, color="0.3", mfc="none", label=f"the {len(result.sample_times)} evaluation samples")
    for (m, v), ls in zip((paper or {}).items(), ("--", "-.", ":", (0, (5, 1)))):
        ax.axhline(v, color=planner_color(m), ls=ls, lw=1.1, label=f"paper's max, {planner_label(m)}: {v:g} cm")
    if result.corner_times is not None:
        trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
        for k, tc in enumerate(result.corner_times):
            ax.axvline(tc, color="k", ls=":", lw=0.9)
            ax.text(tc, 0.98, f" p{k % 4 + 1}", transform=trans, va="top", ha="left", fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("Cartesian error [cm]")
    ax.set_ylim(bottom=0)
    ax.set_title(f"Fig. 5, rectangle benchmark: tool path error of the {result.robot}\n"
                 f"base frame {result.base_frame}, {result.spacing_cm:g} cm waypoint spacing", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, frameon=False)
    fig.tight_layout()
    return _save(fig, path)


# ------------------------------------------------------------------------------ closed loop
def plot_tracking(result, path, *, scenario: str = "") -> Path:
    """|e| (log axis) and τ of every joint of one run, one row per joint, events labelled.

    Parameters
    ----------
    result : SimResult
    path : PNG to write
    scenario : the scenario's name, for the title
    """
    return draw_tracking(tracking_series(result, scenario=scenario), path)


def draw_tracking(series: dict, path) -> Path:
    """:func:`plot_tracking` from its :func:`~armtrack.report.series.tracking_series`."""
    n = series["n"]
    fig = _figure(figsize=(11, 1.75 * n + 1.3))
    axes = fig.subplots(n, 2, sharex=True, squeeze=False)
    te, ae, tt, tau = series["te"], series["ae"], series["tt"], series["tau"]
    for j, name in enumerate(series["joint_names"]):
        _log_y(axes[j, 0])
        axes[j, 0].plot(te, ae[:, j], lw=0.9, color="C0")
        axes[j, 0].set_ylabel(f"|e{j + 1}| [rad]")
        axes[j, 1].plot(tt, tau[:, j], lw=0.8, color="C1")
        axes[j, 1].set_ylabel(f"τ{j + 1} [N·m]")
        axes[j, 0].set_title(name, fontsize=8, loc="left", color="0.3", y=1.0)
        for ax in axes[j]:
            ax.grid(alpha=0.3)
    _draw_events(axes, series["events"], series["event_labels"])
    axes[0, 0].set_title("tracking error |e| = |q − q_d|", fontsize=10, y=1.0)
    axes[0, 1].set_title("applied torque τ", fontsize=10, y=1.0)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(series["title"], fontsize=11, y=1 - 0.1 / fig.get_figheight())
    # margins [in]: tick labels and y label at the left of each column, titles above
    _fixed_margins(fig, left=0.85, right=0.2, bottom=0.55, top=0.65, wspace=0.95, hspace=0.35, rows=n, cols=2)
    return _save(fig, path)


def plot_comparison(results: dict, path, *, scenario: str = "") -> Path:
    """|e| (log axis) of every controller, one panel per joint, events labelled.

    Parameters
    ----------
    results : ``{controller name: SimResult}`` of one scenario
    path : PNG to write
    scenario : the scenario's name, for the title
    """
    first = max(results.values(), key=lambda r: len(r.events))  # a diverged run saw fewer events
    n = first.n_dof
    rows, cols = _grid(n)
    fig = _figure(figsize=(8 if cols == 1 else 12, 2.5 * rows + 1.4))
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    for ax in axes.flat[:n]:
        _log_y(ax)
    for name, r in results.items():
        te, ae = envelope_max(r.t, _abs_e(r))
        label = name + _status_note(r)
        for j in range(n):
            axes.flat[j].plot(te, ae[:, j], lw=0.9, color=controller_color(name), label=label)
    for j in range(n):
        ax = axes.flat[j]
        ax.set_ylabel(f"|e{j + 1}| [rad]")
        ax.grid(alpha=0.3)
        ax.set_title(f"joint {j + 1}", fontsize=9, loc="left", y=1.0)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    _mark_events([list(axes.flat[: cols])] + [list(axes.flat[k * cols:(k + 1) * cols]) for k in range(1, rows)], first)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=min(len(results), 6), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1 - 0.3 / fig.get_figheight()))
    head = f"{scenario}: " if scenario else ""
    fig.suptitle(f"{head}tracking error |q − q_d| per controller", fontsize=11, y=1 - 0.1 / fig.get_figheight())
    # margins [in]: the title and the legend above the panels, tick labels and y label left
    _fixed_margins(fig, left=0.85, right=0.2, bottom=0.55, top=0.85, wspace=0.95, hspace=0.35, rows=rows, cols=cols)
    return _save(fig, path)
