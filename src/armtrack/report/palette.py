"""One palette and one naming table for planners and controllers, read by every figure.

The matplotlib figures (:mod:`armtrack.report.figures`, :mod:`armtrack.report.paper`)
and the plotly ones (:mod:`armtrack.report.interactive`, :mod:`armtrack.report.animation`)
take a planner's or a controller's colour and name from here alone, as ``"#rrggbb"``
strings both libraries read, so AFNNC is the same red and the quintic B-spline the same
green in every figure of a report. A name not in the tables (a user's own controller) gets
a colour derived from the name itself: the same in every figure and on every run, whatever
else the figure draws.
"""

from __future__ import annotations

import colorsys
import zlib

__all__ = ["CYCLE", "PLANNER_LABELS", "CONTROLLER_LABELS", "PLANNER_COLORS", "CONTROLLER_COLORS",
           "planner_color", "controller_color", "planner_label", "controller_label", "cycle_color"]

#: matplotlib's default colour cycle (``tab10``: ``C0`` … ``C9``) as hex, for curves that
#: are neither planners nor controllers (the settings of one sensitivity row).
CYCLE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
         "#17becf")

#: What a figure calls each planner.
PLANNER_LABELS = {"cubic": "cubic", "quintic": "quintic", "bspline5": "quintic B-spline (5-B)"}
#: What a figure calls each controller: the paper's names, ours in brackets where they differ.
CONTROLLER_LABELS = {"afnnc": "AFNNC", "rbf": "RBF", "ntsm": "NTS (ntsm)", "smc": "MAC (smc)", "ctc": "ctc",
                     "pd": "pd"}
#: Each planner's colour (never drawn beside a controller, so the two tables may share colours).
PLANNER_COLORS = {"cubic": CYCLE[0], "quintic": CYCLE[1], "bspline5": CYCLE[2]}
#: Each controller's colour.
CONTROLLER_COLORS = {"afnnc": CYCLE[3], "rbf": CYCLE[0], "ntsm": CYCLE[2], "smc": CYCLE[1], "ctc": CYCLE[4],
                     "pd": CYCLE[7]}


def _from_name(name: str) -> str:
    """A colour of ``name`` alone: its hue from the name's CRC-32 (not ``hash()``, which
    Python salts per process), at a saturation and lightness that read on white."""
    hue = zlib.crc32(name.encode("utf-8")) / 2**32
    r, g, b = colorsys.hls_to_rgb(hue, 0.42, 0.65)
    return f"#{round(255 * r):02x}{round(255 * g):02x}{round(255 * b):02x}"


def planner_color(name: str) -> str:
    """The colour of planner ``name`` (``"#rrggbb"``)."""
    return PLANNER_COLORS.get(name) or _from_name(name)


def controller_color(name: str) -> str:
    """The colour of controller ``name`` (``"#rrggbb"``); an unknown name's is derived from it."""
    return CONTROLLER_COLORS.get(name) or _from_name(name)


def planner_label(name: str) -> str:
    """What a figure calls planner ``name`` (the name itself when not in the table)."""
    return PLANNER_LABELS.get(name, name)


def controller_label(name: str) -> str:
    """What a figure calls controller ``name`` (the name itself when not in the table)."""
    return CONTROLLER_LABELS.get(name, name)


def cycle_color(i: int) -> str:
    """The ``i``-th colour of :data:`CYCLE` (wrapping), for curves of neither table."""
    return CYCLE[i % len(CYCLE)]
