"""Small HTML pieces shared by the report's pages (:mod:`armtrack.report.html`,
:mod:`armtrack.report.arms_page`): escaping, numbers, tables, status cells, verdict badges,
static figures."""

from __future__ import annotations

import html

from armtrack.experiments import claims as C
from armtrack.experiments import published
from armtrack.experiments.claims import fmt
from armtrack.sim.result import RunStatus

__all__ = ["e", "n", "Raw", "table", "status_cell", "static_figure", "badge", "name", "ours", "PNG_ONLY"]


def e(x) -> str:
    return html.escape(str(x), quote=True)


def n(x, digits: int = 3) -> str:
    return f'<span class="n">{e(fmt(x, digits))}</span>'


class Raw(str):
    """Already-escaped HTML for a table cell."""


def table(header: list[str], rows: list[list], paper_cols=(), tid: str = "", left_cols=(0,)) -> str:
    h = "".join(f'<th class="l">{e(c)}</th>' if i in left_cols else f"<th>{e(c)}</th>" for i, c in enumerate(header))
    body = []
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = (["l"] if i in left_cols else []) + (["paper"] if i in paper_cols else [])
            attr = f' class="{" ".join(cls)}"' if cls else ""
            text = c if isinstance(c, Raw) else (e(c) if isinstance(c, str) else n(c))
            cells.append(f"<td{attr}>{text}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    idattr = f' id="{e(tid)}"' if tid else ""
    return (f'<div class="wrap"><table{idattr} data-table="{e(tid)}"><thead><tr>{h}</tr></thead><tbody>'
            + "".join(body) + "</tbody></table></div>")


def status_cell(s: str, err: str = "") -> Raw:
    if s in (RunStatus.OK, "", None):
        return Raw(RunStatus.OK.value)
    cls = "limited" if s == RunStatus.LIMITS_EXCEEDED else "failed"
    return Raw(f'<span class="{cls}" title="{e(err)}">{e(s.replace("_", " "))}</span>')


#: Figures drawn as PNG only (by report.figures, the CLI's figures).
PNG_ONLY = ("fig4_joint1", "fig5_cartesian_error")


def static_figure(stem: str, caption: str) -> str:
    if stem in PNG_ONLY:
        return (f'<figure><img src="figures/{stem}.png" alt="{e(caption)}">'
                f'<figcaption>{e(caption)}</figcaption></figure>')
    return (f'<figure><a href="figures/{stem}.svg"><img src="figures/{stem}.png" alt="{e(caption)}"></a>'
            f'<figcaption>{e(caption)} (<a href="figures/{stem}.svg">SVG</a>)</figcaption></figure>')


def badge(v: str) -> Raw:
    return Raw(f'<span class="verdict {v.replace(" ", "-")}" data-verdict="{e(v)}">{e(v)}</span>')


def name(c: str) -> str:
    p = published.paper_name(c)
    return c if p == c else f"{p} ({c})"


def ours(num: dict) -> Raw:
    """Median with its range over draws, or a single run's number."""
    if num.get("low") is None:
        return Raw(n(num.get("ours")))
    ci = ""
    if num.get("median_low") is not None:
        ci = (f' <span class="n" title="{100 * C.CONFIDENCE_LEVEL:g} % interval of the median (distribution-free)">'
              f'(median {e(fmt(num["median_low"]))}–{e(fmt(num["median_high"]))})</span>')
    return Raw(f'{n(num["ours"])}{ci} <span class="n" title="2.5–97.5 % range over draws">'
                f'[{e(fmt(num["low"]))}, {e(fmt(num["high"]))}]</span>')
