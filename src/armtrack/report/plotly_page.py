"""Plotly figures as plain dicts, written as HTML that opens offline.

Every interactive figure of armtrack is a plotly figure *dict* (``{"data", "layout",
"frames"}``), never a ``plotly.graph_objects.Figure``: building the graph objects validates
every property, which for an animation of a thousand frames takes seconds. The dicts are
written with ``plotly.io.to_html(..., validate=False)``.

A page carries plotly.js once: :func:`page` inlines it before the first figure only, and
:func:`fragment` gives a figure's ``<div>`` and script without it, for a page that already
has it (in its head: :func:`head_html`; :data:`PLOTLY_JS_MARK` counts it in a page's text).

plotly is imported by the functions that write, not by this module, so that a command
which writes no HTML never imports it.
"""

from __future__ import annotations

import base64
import html as _html
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["PLOTLY_JS_MARK", "CONFIG", "plot_text", "page_title", "typed", "log_range", "event_lines", "fragment",
           "head_html", "page", "write_page", "plotly_js_count"]

#: A string plotly.js's bundle holds once (its licence banner): counts the copies in a page.
PLOTLY_JS_MARK = "plotly.js v"
#: Plotly's page config: no link to the plotly cloud, the mode bar's image button kept.
CONFIG = {"displaylogo": False, "responsive": True}


def plot_text(text) -> str:
    """``text`` (a name from a file: a robot's, a joint's, a scenario's, a controller's) as
    plotly shows it literally: plotly.js reads its titles, legend names, hover labels and
    hover templates as HTML-like markup (``<b>``, ``<br>``, ``<a href>``) and templates
    (``%{y}``), and decodes the character references ``&amp;``, ``&lt;``, ``&gt;`` and
    numeric ones (not ``&quot;``; quotes need none once no tag can open). Every user
    string enters a figure through here; armtrack's own markup (``<extra>``) is added
    around it."""
    return _html.escape(str(text), quote=False).replace("%", "&#37;")


def page_title(fig: dict) -> str:
    """The plain text of ``fig``'s title (its :func:`plot_text` decoded), for the page's
    ``<title>``, which :func:`page` escapes as HTML."""
    return _html.unescape(fig["layout"]["title"]["text"])


def typed(values, dtype: str = "f8") -> dict:
    """``values`` as a plotly.js typed array (``{"dtype", "bdata"}``: base64 of the
    little-endian bytes): a float64 in 10.7 characters instead of up to 24 in JSON text.

    ``dtype`` ``"f8"`` keeps every bit; ``"f4"`` (7 significant digits) is for curves
    that are only looked at."""
    a = np.ascontiguousarray(values, dtype="<" + dtype)
    return {"dtype": dtype, "bdata": base64.b64encode(a.tobytes()).decode("ascii")}


def log_range(values, floor: float = 1e-12) -> list[float]:
    """A log axis' range in decades, ``[lo, hi]``: from the 1st percentile of the positive
    finite ``values`` (a dip to 0 would otherwise take the axis down to ``floor``) to their max."""
    v = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in values]) if isinstance(values, (list, tuple)) \
        else np.ravel(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return [-6.0, 0.0]
    lo = math.floor(math.log10(max(float(np.percentile(v, 1)), floor)))
    hi = math.ceil(math.log10(float(v.max())))
    return [float(lo), float(max(hi, lo + 1))]


def event_lines(events, labels, xref: str = "x", yref: str = "y", *, label: bool = True):
    """Layout ``shapes`` and ``annotations``: a dotted line at every event's ``time_s`` on
    the axes ``xref``/``yref``, labelled (``"payload 2→3 kg"``) at its top if ``label``."""
    shapes, notes = [], []
    for ev, text in zip(events, labels):
        te = float(ev["time_s"])
        shapes.append({"type": "line", "xref": xref, "yref": f"{yref} domain", "x0": te, "x1": te, "y0": 0, "y1": 1,
                       "line": {"color": "#333", "width": 1, "dash": "dot"}})
        if label:
            notes.append({"xref": xref, "yref": f"{yref} domain", "x": te, "y": 1, "text": text, "textangle": -90,
                          "showarrow": False, "xanchor": "right", "yanchor": "top",
                          "font": {"size": 10, "color": "#333"}, "bgcolor": "rgba(255,255,255,0.75)"})
    return shapes, notes


def fragment(fig: dict, *, include_plotlyjs: bool = False, div_id: str | None = None,
             height: str = "100%", lazy: bool = False) -> str:
    """One figure as an HTML fragment (``<div>`` and ``<script>``), plotly.js inlined only
    with ``include_plotlyjs``: a page holds it once, before its first figure.

    ``lazy`` draws the figure only when it comes near the window (``armtrackPlot`` of
    :func:`head_html`, which the page must carry; ``div_id`` is then required): a long page
    of figures loads without drawing what the reader has not scrolled to, and each figure
    sets ``data-drawn`` on its ``<div>`` once drawn (frames added)."""
    import plotly.io as pio

    if not lazy:
        return pio.to_html(fig, config=CONFIG, auto_play=False, include_plotlyjs=bool(include_plotlyjs),
                           full_html=False, validate=False, div_id=div_id, default_height=height)
    if include_plotlyjs or not div_id:
        raise ValueError("fragment(lazy=True): needs a div_id and plotly.js in the page's head (head_html)")
    # "<" escaped: no "</script>" can end the script early, whatever a label holds
    text = pio.to_json(fig, validate=False).replace("<", "\\u003c")
    return (f'<div id="{_html.escape(div_id)}" class="plotly-graph-div" style="height:{_html.escape(height)}; '
            f'width:100%;"></div><script>armtrackPlot({json.dumps(div_id)}, {text}, {json.dumps(CONFIG)});</script>')


# A figure of fragment(lazy=True) is drawn once it comes within a screen or so of the
# window; where IntersectionObserver is missing, at once.
_LAZY_PLOT = ("<script>function armtrackPlot(id, fig, config) {"
              "var el = document.getElementById(id); if (!el) return;"
              "var draw = function () { Plotly.newPlot(el, fig.data, fig.layout, config).then(function () {"
              "return fig.frames && fig.frames.length ? Plotly.addFrames(el, fig.frames) : null; })"
              ".then(function () { el.dataset.drawn = '1'; }); };"
              "if (!('IntersectionObserver' in window)) { draw(); return; }"
              "var near = new IntersectionObserver(function (entries) {"
              "if (entries.some(function (e) { return e.isIntersecting; })) { near.disconnect(); draw(); } },"
              "{rootMargin: '600px 0px'}); near.observe(el); }</script>")


# plotly.js rejects the promise of an animation that a newer one interrupts (pause, the
# slider) with no reason, and nothing awaits it: without this, every pause is a console error.
_QUIET_INTERRUPTS = ("<script>window.addEventListener('unhandledrejection',"
                     "e=>{if(e.reason===undefined)e.preventDefault();});</script>")


def head_html() -> str:
    """What the ``<head>`` of a page of :func:`fragment` figures (none with plotly.js)
    needs: plotly.js inlined, once, the handler that keeps a paused animation quiet, and
    ``armtrackPlot``, which draws a ``fragment(lazy=True)`` when it nears the window. For a
    page whose figures are spread over other content (the reproduction report)."""
    from plotly.offline import get_plotlyjs

    return (_QUIET_INTERRUPTS + "<script>window.PlotlyConfig = {MathJaxConfig: 'local'};</script>"
            f'<script charset="utf-8">{get_plotlyjs()}</script>' + _LAZY_PLOT)


def page(figures, *, title: str, intro: str = "", heights=None, heading: bool = True) -> str:
    """A whole self-contained page of ``figures`` (dicts), plotly.js inlined once.

    ``heights`` (CSS lengths, one per figure) default to each figure's layout height;
    ``heading`` puts ``title`` above them too (a single figure has its own)."""
    figures = list(figures)
    heights = list(heights) if heights is not None else [f"{f.get('layout', {}).get('height', 600)}px" for f in figures]
    body = [fragment(f, include_plotlyjs=(i == 0), div_id=f"figure-{i + 1}", height=h)
            for i, (f, h) in enumerate(zip(figures, heights))]
    intro_html = f"<p>{_html.escape(intro)}</p>" if intro else ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_html.escape(title)}</title>{_QUIET_INTERRUPTS}"
            "<style>body{font-family:'DejaVu Sans',Arial,sans-serif;margin:0.5em 1em;color:#222}"
            "h1{font-size:1.2em;margin:0.3em 0}p{font-size:.9em;color:#444;margin:0.2em 0}</style>"
            "</head><body>" + (f"<h1>{_html.escape(title)}</h1>" if heading else "") + f"{intro_html}\n"
            + "\n".join(body) + "\n</body></html>\n")


def write_page(path, figures, *, title: str, intro: str = "", heights=None, heading: bool = True) -> Path:
    """Write :func:`page` to ``path`` (UTF-8); returns the path."""
    path = Path(path)
    path.write_text(page(figures, title=title, intro=intro, heights=heights, heading=heading), encoding="utf-8")
    return path


def plotly_js_count(text: str) -> int:
    """How many copies of plotly.js the page ``text`` holds."""
    return text.count(PLOTLY_JS_MARK)
