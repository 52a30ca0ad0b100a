"""Interactive figures (plotly) where a reader needs to zoom, beside the static PNG/SVG.

The static figures (:mod:`armtrack.report.figures`, :mod:`armtrack.report.paper`) stay
for print; these are the same data, drawn so that a reader can zoom into a 0.03 s response
after a load jump or read an error of 1e-6 rad beside a 0.05 rad start offset. Each
function returns a plotly figure dict; :func:`armtrack.report.plotly_page.fragment` makes
it an HTML fragment (plotly.js included only in the first of a page), and
:func:`tracking_page` / :func:`comparison_page` write the pages ``simulate --html`` and
``compare --html`` leave beside their PNGs.

The data preparation is the static figures': :func:`~armtrack.report.series.tracking_series`
(per-bin envelopes of at most a few thousand points), and events with their labels from
:func:`~armtrack.report.series.event_marks`. The paper's figures reduce a long curve to
one bin per pixel column of its panel (:data:`PLOT_WIDTH_PX`), the max or the min and max
of each: what a screen can show, at a fraction of the bytes and of the browser's time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from armtrack.report.palette import controller_color, controller_label, cycle_color
from armtrack.report.plotly_page import event_lines, log_range, page_title, plot_text, typed, write_page
from armtrack.report.series import (E_FLOOR_RAD, envelope_max, envelope_min_max, event_marks,
                                    tracking_series)
from armtrack.sim.result import RunStatus

__all__ = ["tracking_figure", "comparison_figure", "fig9_friction", "fig10_load", "sensitivity_figure",
           "tracking_page", "comparison_page"]

#: The widest a page draws a figure [px] (the report's column, ``max-width`` of its body):
#: a panel's long curve is reduced to one bin per pixel column of its share of it, the max
#: (|e|) or the min and the max (a signed signal) of each, so every spike stays drawn.
PLOT_WIDTH_PX = 1100


def _grid(row_cols, *, top=0.93, bottom=0.07, gap_x=0.08, gap_y=0.09, heights=None):
    """Axes for rows of panels (``row_cols[r]`` panels in row r), row-major: the layout's
    axis entries and each panel's ``(xref, yref)``."""
    n_rows = len(row_cols)
    h = np.asarray(heights if heights is not None else [1.0] * n_rows, float)
    span = top - bottom - gap_y * (n_rows - 1)
    layout, cells, k, y_top = {}, [], 0, top
    for r, cols in enumerate(row_cols):
        hr = span * h[r] / h.sum()
        w = (1.0 - gap_x * (cols - 1)) / cols
        for c in range(cols):
            k += 1
            sfx = "" if k == 1 else str(k)
            layout[f"xaxis{sfx}"] = {"domain": [c * (w + gap_x), c * (w + gap_x) + w], "anchor": f"y{sfx}"}
            layout[f"yaxis{sfx}"] = {"domain": [y_top - hr, y_top], "anchor": f"x{sfx}"}
            cells.append((f"x{sfx}", f"y{sfx}"))
        y_top -= hr + gap_y
    return layout, cells


def _axis(layout, ref: str) -> dict:
    return layout[("xaxis" if ref[0] == "x" else "yaxis") + ref[1:]]


def _pixel_bins(layout, xref: str) -> int:
    """Bins of a curve on the panel of x axis ``xref``: its pixel columns at :data:`PLOT_WIDTH_PX`."""
    lo, hi = _axis(layout, xref)["domain"]
    return max(1, math.ceil(PLOT_WIDTH_PX * (hi - lo)))


def _share_x(layout, ref: str, with_: str = "x") -> None:
    """Zoom the x axis ``ref`` with ``with_`` (not itself: plotly refuses a self-match)."""
    if ref != with_:
        _axis(layout, ref)["matches"] = with_


def _line(x, y, ref, name, color, *, group=None, legend=True, width=1.1, dash=None):
    # float32: 7 significant digits are more than a screen shows, at half the bytes
    d = {"type": "scatter", "mode": "lines", "x": typed(x, "f4"), "y": typed(y, "f4"), "xaxis": ref[0], "yaxis": ref[1],
         "name": name, "line": {"color": color, "width": width}, "showlegend": legend,
         "legendgroup": group or name}
    if dash:
        d["line"]["dash"] = dash
    return d


def _title(text: str) -> dict:
    return {"text": text, "x": 0.01, "font": {"size": 14}}


def _events_on(layout, cells, events, labels, label_cells=1):
    shapes, notes = [], []
    for i, (xr, yr) in enumerate(cells):
        s, a = event_lines(events, labels, xr, yr, label=i < label_cells)
        shapes += s
        notes += a
    layout["shapes"] = layout.get("shapes", []) + shapes
    layout["annotations"] = layout.get("annotations", []) + notes


# ------------------------------------------------------------------------------ one run
def tracking_figure(result, *, scenario: str = "") -> dict:
    """|e| (log axis) and τ of every joint of one run, one row per joint, events labelled:
    :func:`armtrack.report.figures.plot_tracking`, zoomable."""
    s = tracking_series(result, scenario=scenario)
    n = s["n"]
    layout, cells = _grid([2] * n, top=1 - 0.09 / max(1, n / 2), bottom=0.06, gap_y=0.05 / max(1, n / 3))
    data = []
    lo_hi = log_range(s["ae"])
    for j, name in enumerate(s["joint_names"]):
        name = plot_text(name)
        e_ref, tau_ref = cells[2 * j], cells[2 * j + 1]
        data.append(_line(s["te"], s["ae"][:, j], e_ref, f"|e{j + 1}| {name}", cycle_color(0), legend=False))
        data.append(_line(s["tt"], s["tau"][:, j], tau_ref, f"τ{j + 1} {name}", cycle_color(1), legend=False,
                          width=0.9))
        _axis(layout, e_ref[1]).update(type="log", range=lo_hi, exponentformat="power",
                                       title={"text": f"|e{j + 1}| [rad]"})
        _axis(layout, tau_ref[1]).update(title={"text": f"τ{j + 1} [N·m]"})
        for ref in (e_ref, tau_ref):
            _share_x(layout, ref[0])
    for ref in cells[-2:]:
        _axis(layout, ref[0]).update(title={"text": "time [s]"})
    _events_on(layout, cells, s["events"], s["event_labels"], label_cells=2)
    layout.update(title=_title(plot_text(s["title"]) + " — |e| = |q − q_d| (left), applied τ (right)"),
                  height=int(200 * n + 160), margin={"l": 70, "r": 20, "t": 60, "b": 50}, showlegend=False,
                  hovermode="x", hoverlabel={"namelength": -1})  # whole names: a cut one may cut a &lt;
    return {"data": data, "layout": layout}


def comparison_figure(results: dict, *, scenario: str = "") -> dict:
    """|e| (log axis) of every controller, one panel per joint, events labelled:
    :func:`armtrack.report.figures.plot_comparison`, zoomable."""
    first = max(results.values(), key=lambda r: len(r.events))  # a diverged run saw fewer events
    n = first.n_dof
    cols = 1 if n <= 3 else 2
    rows = -(-n // cols)
    layout, cells = _grid([cols] * rows, top=1 - 0.12 / max(1, rows / 2), gap_y=0.06 / max(1, rows / 3))
    cells = cells[:n]
    for extra in range(n, rows * cols):  # an odd joint count leaves one panel empty
        k = extra + 1
        layout.pop(f"xaxis{k}", None)
        layout.pop(f"yaxis{k}", None)
    data, drawn = [], []
    for name, r in results.items():
        te, ae = envelope_max(r.t, np.maximum(np.abs(r.e), E_FLOOR_RAD))
        drawn.append(ae)
        label = plot_text(name) + ("" if r.status == RunStatus.OK else f" [{r.status}]")
        for j in range(n):
            data.append(_line(te, ae[:, j], cells[j], label, controller_color(name), legend=j == 0))
    lo_hi = log_range(drawn)
    for j, ref in enumerate(cells):
        _axis(layout, ref[1]).update(type="log", range=lo_hi, exponentformat="power",
                                     title={"text": f"|e{j + 1}| [rad] (joint {j + 1})"})
        _share_x(layout, ref[0])
    for ref in cells[-cols:]:
        _axis(layout, ref[0]).update(title={"text": "time [s]"})
    _events_on(layout, cells, *event_marks(first), label_cells=cols)
    head = f"{plot_text(scenario)}: " if scenario else ""
    layout.update(title=_title(f"{head}tracking error |q − q_d| per controller"), height=int(260 * rows + 170),
                  margin={"l": 80, "r": 20, "t": 90, "b": 50}, hoverlabel={"namelength": -1},
                  legend={"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom"})
    return {"data": data, "layout": layout}


def tracking_page(result, path, *, scenario: str = "") -> Path:
    """Write ``tracking.html``: :func:`tracking_figure` on a page of its own."""
    fig = tracking_figure(result, scenario=scenario)
    return write_page(path, [fig], title=page_title(fig), heading=False)


def comparison_page(results: dict, path, *, scenario: str = "") -> Path:
    """Write ``comparison.html``: :func:`comparison_figure` on a page of its own."""
    fig = comparison_figure(results, scenario=scenario)
    return write_page(path, [fig], title=page_title(fig), heading=False)


# ------------------------------------------------------------------------------ the paper's
def fig9_friction(runs: dict, t_event: float, *, t_before_s: float = 1.0) -> dict:
    """Paper Fig. 9, zoomable: |e1|, |e2| of every controller from ``t_event − t_before_s``
    on, the friction step marked. ``runs``: ``{controller: SimResult or None}``."""
    layout, cells = _grid([1, 1], top=0.88)
    data, drawn = [], []
    for c, res in runs.items():
        if res is None or len(res.t) == 0:
            continue
        keep = res.t >= t_event - t_before_s
        te, ae = envelope_max(res.t[keep], np.maximum(np.abs(res.e[keep]), E_FLOOR_RAD),
                              max_bins=_pixel_bins(layout, cells[0][0]))
        drawn.append(ae)
        for j in range(2):
            data.append(_line(te, ae[:, j], cells[j], controller_label(c), controller_color(c), legend=j == 0))
    lo_hi = log_range(drawn) if drawn else [-6.0, 0.0]
    for j, ref in enumerate(cells):
        _axis(layout, ref[1]).update(type="log", range=lo_hi, exponentformat="power",
                                     title={"text": f"|e{j + 1}| [rad]"})
        _share_x(layout, ref[0])
    _axis(layout, cells[-1][0]).update(title={"text": "time [s]"})
    _events_on(layout, cells, [{"time_s": t_event}], ["friction step"], label_cells=1)
    layout.update(title=_title(f"Fig. 9: friction step at {t_event:g} s (planar2; per-bin max of |e|)"), height=620,
                  margin={"l": 80, "r": 20, "t": 90, "b": 50}, hoverlabel={"namelength": -1},
                  legend={"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom"})
    return {"data": data, "layout": layout}


def fig10_load(runs: dict, events, *, t_from_s: float = 1.0, zoom_s: float = 0.5, labels=None) -> dict:
    """Paper Fig. 10, zoomable: F and the estimates F̂ (row 1), F − F̂ (row 2) per joint from
    ``t_from_s`` on, and a zoom on the ``zoom_s`` seconds after each jump (row 3: F and F̂ of
    each joint, every logged sample).

    Parameters
    ----------
    runs : ``{"afnnc": SimResult, "rbf": SimResult}`` (either may be None)
    events : times of the load jumps [s] (or event dicts with ``time_s``)
    labels : their labels (default ``"load change"``)
    """
    times = [float(e["time_s"]) if isinstance(e, dict) else float(e) for e in events]
    labels = list(labels) if labels is not None else ["load change"] * len(times)
    zoom_cols = 2 * len(times)
    layout, cells = _grid([2, 2] + ([zoom_cols] if times else []), top=0.9, heights=[1.0, 0.8, 0.9][:3 if times else 2],
                          gap_x=0.06)
    main, err, zoom = cells[:2], cells[2:4], cells[4:]
    bins = _pixel_bins(layout, main[0][0])
    data = []
    for c in ("afnnc", "rbf"):
        res = runs.get(c)
        if res is None or len(res.t) == 0:
            continue
        keep = res.t >= t_from_s
        tt = res.t[keep]
        name, color = f"F̂ {controller_label(c)}", controller_color(c)
        for j in range(2):
            if c == "afnnc":
                t_, f = envelope_min_max(tt, res.f_true[keep, j], max_bins=bins)
                data.append(_line(t_, f, main[j], "F (true)", "#000", legend=j == 0, width=1.6))
            t_, fh = envelope_min_max(tt, res.f_hat[keep, j], max_bins=bins)
            data.append(_line(t_, fh, main[j], name, color, legend=j == 0, width=0.9))
            t_, d = envelope_min_max(tt, res.f_true[keep, j] - res.f_hat[keep, j], max_bins=bins)
            data.append(_line(t_, d, err[j], f"F − F̂ {controller_label(c)}", color, group=name, legend=False, width=0.9))
            for k, te in enumerate(times):  # the zoom: every sample of [t_e − 5 %, t_e + zoom_s]
                w = (res.t >= te - 0.05 * zoom_s) & (res.t <= te + zoom_s)
                ref = zoom[2 * k + j]
                if c == "afnnc":
                    data.append(_line(res.t[w], res.f_true[w, j], ref, "F (true)", "#000", legend=False, width=1.6))
                data.append(_line(res.t[w], res.f_hat[w, j], ref, name, color, group=name, legend=False, width=1.1))
    for j in range(2):
        _axis(layout, main[j][1]).update(title={"text": f"joint {j + 1}: F, F̂ [N·m]"})
        _axis(layout, err[j][1]).update(title={"text": "F − F̂ [N·m]"})
        _axis(layout, err[j][0]).update(title={"text": "time [s]"})
        _share_x(layout, err[j][0], main[j][0])
    for k, te in enumerate(times):
        for j in range(2):
            ref = zoom[2 * k + j]
            _axis(layout, ref[0]).update(range=[te - 0.05 * zoom_s, te + zoom_s],
                                         title={"text": f"joint {j + 1}, {labels[k]} at {te:g} s [s]"})
    layout["shapes"] = []
    for j in range(2):  # the ±2 N·m band of the paper's approximation claim
        layout["shapes"].append({"type": "rect", "xref": f"{err[j][0]} domain", "yref": err[j][1], "x0": 0, "x1": 1,
                                 "y0": -2.0, "y1": 2.0, "fillcolor": "rgba(0,0,0,0.08)", "line": {"width": 0},
                                 "layer": "below"})
    _events_on(layout, main + err, [{"time_s": te} for te in times], labels, label_cells=2)
    _events_on(layout, zoom, [{"time_s": te} for te in times], labels, label_cells=0)
    layout.update(title=_title(f"Fig. 10: lumped unknown torque F and the estimates F̂ (from {t_from_s:g} s), "
                               f"F − F̂ (grey: ±2 N·m), and the {zoom_s:g} s after each jump"),
                  height=860, margin={"l": 80, "r": 20, "t": 90, "b": 50},
                  legend={"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom"})
    return {"data": data, "layout": layout}


def sensitivity_figure(panels: list) -> dict:
    """Paper Fig. 6–8, zoomable. ``panels``: ``[(title, [(label, SimResult or None), ...])]``;
    one row of two panels (joint 1, joint 2) per entry, |e| on a log axis."""
    layout, cells = _grid([2] * len(panels), top=0.9)
    data, drawn = [], []
    for p, (title, runs) in enumerate(panels):
        for k, (label, res) in enumerate(runs):
            if res is None or len(res.t) == 0:
                continue
            te, ae = envelope_max(res.t, np.maximum(np.abs(res.e), E_FLOOR_RAD),
                                  max_bins=_pixel_bins(layout, cells[2 * p][0]))
            drawn.append(ae)
            for j in range(2):
                data.append(_line(te, ae[:, j], cells[2 * p + j], label, cycle_color(k),
                                  group=f"{p}:{label}", legend=j == 0, width=0.9))
    lo_hi = log_range(drawn) if drawn else [-6.0, 0.0]
    for p, (title, _) in enumerate(panels):
        for j in range(2):
            xr, yr = cells[2 * p + j]
            _axis(layout, yr).update(type="log", range=lo_hi, exponentformat="power",
                                     title={"text": f"{title}: |e{j + 1}| [rad]"})
            _share_x(layout, xr)
    for xr, _ in cells[-2:]:
        _axis(layout, xr).update(title={"text": "time [s]"})
    layout.update(title=_title("tracking error |e| per joint"), height=int(330 * len(panels) + 120),
                  margin={"l": 80, "r": 20, "t": 90, "b": 50}, hoverlabel={"namelength": -1},
                  legend={"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom"})
    return {"data": data, "layout": layout}
