"""The ``armtrack reproduce`` report page: one self-contained ``index.html``.

The page needs nothing outside its folder: styles are inline, figures are files in
``figures/`` (PNG shown, SVG linked), every link is relative. It reads like the paper's
evaluation section: for each experiment, what was run, the figures, our table beside the
paper's published numbers, and the paper's claims with their computed verdicts; then
"Where we differ from the paper, and why", the failed runs, and the files.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

from armtrack.experiments import published

__all__ = ["render", "write"]

_CSS = """
body{font-family:Georgia,'DejaVu Serif',serif;max-width:1050px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #bbb;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.4em}
table{border-collapse:collapse;margin:.8em 0;font-size:.86em;font-family:'DejaVu Sans',Arial,sans-serif}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right}th{background:#f0f0f0}td.l,th.l{text-align:left}
td.paper{color:#555;background:#fafafa}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.88em;color:#444}
.verdict{white-space:nowrap;font-family:'DejaVu Sans',Arial,sans-serif;font-weight:bold;padding:.05em .45em;border-radius:.3em;font-size:.85em}
.confirmed{background:#d7f0d7;color:#135e13}.not-confirmed{background:#f8d8d3;color:#8a1c0c}.not-judged{background:#eee;color:#555}
.claim{border-left:4px solid #ccc;padding:.3em .8em;margin:.8em 0;background:#fcfcfc}
.claim .rule,.claim .numbers,.claim .evidence{font-size:.88em;color:#333}.claim code{font-size:.95em}
.failed{color:#8a1c0c;font-weight:bold}.note{background:#fff8e0;border:1px solid #ecd98b;padding:.5em .8em}
code{background:#f4f4f4;padding:0 .2em}
"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _f(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return f"{x:.{digits}g}"
    return _e(x)


def _table(header: list[str], rows: list[list], cls_first_left: bool = True, paper_cols=(), tid: str = "") -> str:
    h = "".join(f'<th class="l">{_e(c)}</th>' if i == 0 and cls_first_left else f"<th>{_e(c)}</th>"
                for i, c in enumerate(header))
    body = []
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = []
            if i == 0 and cls_first_left:
                cls.append("l")
            if i in paper_cols:
                cls.append("paper")
            attr = f' class="{" ".join(cls)}"' if cls else ""
            cells.append(f"<td{attr}>{c if isinstance(c, _Raw) else _f(c)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    idattr = f' id="{_e(tid)}"' if tid else ""
    return f'<table{idattr} data-table="{_e(tid)}"><thead><tr>{h}</tr></thead><tbody>' + "".join(body) + "</tbody></table>"


class _Raw(str):
    """Already-escaped HTML for a table cell."""


def _status(s: str, err: str = "") -> _Raw:
    if s in ("ok", "", None):
        return _Raw("ok")
    return _Raw(f'<span class="failed" title="{_e(err)}">{_e(s)}</span>')


def _figure(stem: str, caption: str) -> str:
    return (f'<figure><a href="figures/{stem}.svg"><img src="figures/{stem}.png" alt="{_e(caption)}"></a>'
            f'<figcaption>{_e(caption)} (<a href="figures/{stem}.svg">SVG</a>)</figcaption></figure>')


def _numbers(n) -> str:
    if not n:
        return ""
    try:
        text = json.dumps(n, ensure_ascii=False, default=str)
    except TypeError:
        text = str(n)
    text = _shorten(n)
    return f'<div class="numbers"><b>Numbers:</b> {text}</div>'


def _shorten(n, depth=0) -> str:
    if isinstance(n, dict):
        return "; ".join(f"{_e(k)}: {_shorten(v, depth + 1)}" for k, v in n.items()) if depth == 0 else \
            "{" + ", ".join(f"{_e(k)} {_shorten(v, depth + 1)}" for k, v in n.items()) + "}"
    if isinstance(n, list):
        return "[" + ", ".join(_shorten(v, depth + 1) for v in n) + "]"
    if isinstance(n, float):
        return _f(n)
    return _e(n)


def _claim_html(c: dict) -> str:
    cls = c["verdict"].replace(" ", "-")
    var = f" <i>({_e(c['variant'])})</i>" if c.get("variant") else ""
    ev = ""
    if c["verdict"] != "confirmed":
        ev = (f'<div class="evidence"><b>Why:</b> see <a href="#diff-{_e(c["id"])}">where we differ from the '
              "paper</a>.</div>")
    return (f'<div class="claim" id="claim-{_e(c["id"])}" data-claim="{_e(c["id"])}">'
            f'<span class="verdict {cls}" data-verdict="{_e(c["verdict"])}">{_e(c["verdict"])}</span> '
            f'<b>Paper (Sec. {_e(c["section"])}):</b> {_e(c["claim"])}{var}'
            f'<div class="rule"><b>Rule:</b> {_e(c["rule"])}</div>{_numbers(c.get("numbers"))}{ev}</div>')


def _claims(d: dict, prefix: tuple[str, ...]) -> str:
    items = [c for c in d["claims"] if c["id"].startswith(prefix)]
    return "<h3>The paper's claims</h3>" + "".join(_claim_html(c) for c in items)


def _name(c: str) -> str:
    p = published.paper_name(c)
    return c if p == c else f"{p} ({c})"


def _gains_text(exp: dict) -> str:
    g = exp.get("gains", {})
    a = exp.get("afnnc", {})
    gains = ", ".join(f"{k} = {_f(v)}" for k, v in g.items())
    af = ", ".join(f"{k} = {_f(v) if not isinstance(v, str) else _e(v)}" for k, v in a.items())
    return f"shared gains {gains}; AFNNC {af}; control at {1 / exp.get('control_dt_s', 1e-3):g} Hz"


# ----------------------------------------------------------------------------- sections
def _rectangle(d: dict, figs: dict) -> str:
    r, st, cons = d["rectangle"], d["spacing_study"], d["table1_consistency"]
    paper = published.rectangle()
    out = ['<h2 id="rectangle">1. Trajectory planning: the rectangle (paper Sec. 3.1)</h2>']
    out.append(
        f"<p><b>What was run.</b> Robot <code>{_e(r['robot'])}</code>; the tool centre traces the rectangle "
        "p1 (40, −4, 40.1) → p2 (40, 25, 40.1) → p3 (10, 25, 40.1) → p4 (10, −4, 40.1) cm at constant speed, "
        f"reaching p1 at 2 s from q0 = 0 and spending 2 s per edge; waypoints every ≤ {r['spacing_cm']:g} cm "
        f"({r['n_waypoints']} in all) by position-only IK seeded with the previous solution (largest joint step "
        f"{_f(r['max_waypoint_step_rad'])} rad); the ideal trajectory is the IK of the path on a "
        f"{r['ik_grid_cm']:g} cm grid. Errors are plan − ideal over {r['n_samples']} instants in "
        f"[{r['t_window_s'][0]:g}, {r['t_window_s'][1]:g}] s; joint 1 over "
        f"[{r['joint1_window_s'][0]:g}, {r['joint1_window_s'][1]:g}] s (docs/method.md §2).</p>")
    out.append(_figure("fig4_joint1", figs["fig4_joint1"]))
    out.append(_figure("fig5_cartesian_error", figs["fig5_cartesian_error"]))
    rows = []
    for m in published.PLANNERS:
        x = r["methods"][m]
        rows.append([m, x["max_cartesian_error_cm"], paper["max_cartesian_error_cm"].get(m),
                     x["joint1_displacement_change_rad"], paper["joint1_displacement_change_rad"].get(m),
                     x["joint1_velocity_band_rad_s"], paper["joint1_velocity_band_rad_s"].get(m),
                     x["jerk_squared_integral_total"], x["max_jerk_max"], x.get("max_acceleration_jump_rad_s2")])
    out.append("<h3>Planners, ours beside the paper's</h3>")
    out.append(_table(["planner", "max Cartesian error [cm]", "paper", "joint-1 change [rad]", "paper",
                       "joint-1 max |dq| [rad/s]", "paper", "∫ jerk² (sum of joints)", "max |jerk| [rad/s³]",
                       "max acceleration jump [rad/s²]"], rows, paper_cols=(2, 4, 6), tid="rectangle"))
    t1 = published.table1()
    for key, unit, title in (("mean_position_error_rad", "rad", "mean position error"),
                             ("mean_velocity_error_rad_s", "rad/s", "mean velocity error")):
        rows = []
        for m in published.PLANNERS:
            rows.append([f"{m} (ours)"] + r["methods"][m][key])
            rows.append([_Raw(f"{_e(m)} (paper)")] + [_Raw(f'{_f(v)}') for v in t1[key][m]])
        out.append(f"<h3>Table 1: {title} [{unit}], ours beside the paper's</h3>")
        out.append(_table(["planner"] + [f"joint {j}" for j in range(1, 7)], rows, tid=f"table1_{key}"))
    line = r.get("cartesian_line")
    if line is not None:
        out.append("<h3>Against a Cartesian straight-line plan</h3><p>Not one of the paper's planners, and in no "
                   "claim: the tool on straight lines p1 → p2 → p3 → p4 → p1 with one orientation held, IK every 5 mm "
                   "seeded by the previous sample, at rest at each corner, 2 s per edge. Its time law is not the "
                   "ideal's, so the rows are compared by the <b>path error</b> (largest distance of the tool from the "
                   "rectangle) and by ∫ jerk² over the rectangle part (sum of joints) — what joint-space "
                   "interpolation through the same corners costs against a Cartesian path.</p>")
        rows = [[m, r["methods"][m].get("max_path_error_cm"), r["methods"][m].get("jerk_squared_integral_rectangle_total")]
                for m in published.PLANNERS]
        if line["fraction"] == 1.0:
            rows.append(["cartesian line", line["max_path_error_cm"], line["jerk_squared_integral_total"]])
        else:
            rows.append(["cartesian line", _Raw(f"stopped at fraction {_f(line['fraction'])}: {_e(line['stop'])}"), None])
        out.append(_table(["plan", "path error [cm]", "∫ jerk² over the rectangle"], rows, tid="rectangle_cartesian_line"))
    out.append("<h3>Spacing study</h3><p>The paper calls its waypoints equidistant but gives no spacing. "
               "The same benchmark at each spacing:</p>")
    out.append(_figure("spacing_study", figs["spacing_study"]))
    rows = []
    for i, sp in enumerate(st["spacings_cm"]):
        rows.append([f"{sp:g} cm", st["n_waypoints"][i]] + [st["max_cartesian_error_cm"][m][i] for m in published.PLANNERS]
                    + [_Raw(" < ".join(_e(m) for m in st["ranking"][i]))])
    rows.append([_Raw("paper"), _Raw("?")] + [paper["max_cartesian_error_cm"][m] for m in published.PLANNERS]
                + [_Raw("bspline5 < quintic < cubic")])
    out.append(_table(["spacing", "waypoints", "cubic [cm]", "quintic [cm]", "bspline5 [cm]", "ranking"], rows,
                      tid="spacing_study"))
    reach = st["paper_magnitude_spacing_cm"]
    out.append("<p>" + "; ".join(
        f"<b>{_e(m)}</b> reaches the paper's magnitude (within 2× of {paper['max_cartesian_error_cm'][m]} cm) "
        + (f"from a spacing of {reach[m]:g} cm down" if reach[m] is not None else "at no spacing tried")
        for m in published.PLANNERS) + ".</p>")
    out.append("<h3>Table 1 consistency check</h3><p>What the paper's own mean joint errors imply: the ideal "
               "trajectory displaced by Table 1's mean position error of each joint moves the tool by "
               f"({_e(cons['rule'])}):</p>")
    rows = [[m, cons["implied_max_cartesian_error_cm"][m], cons["paper_max_cartesian_error_cm"][m], cons["ratio"][m]]
            for m in published.PLANNERS]
    out.append(_table(["planner", "implied by Table 1 [cm]", "paper's Fig. 5 max [cm]", "ratio"], rows,
                      paper_cols=(2,), tid="table1_consistency"))
    out.append(_claims(d, ("rect_",)))
    return "".join(out)


def _sensitivity(d: dict, figs: dict) -> str:
    s = d["sensitivity"]
    out = ['<h2 id="sensitivity">2. AFNNC parameters (paper Sec. 3.2, Table 2, Fig. 6–8)</h2>']
    base = ", ".join(f"{k} = {_e(v)}" for k, v in s["base"].items() if k != "name")
    out.append(f'<p><b>What was run.</b> planar2, nominal plant (k_f = 1, payload 2 kg), no events, '
               f'{_f(d["settings"]["sensitivity_duration_s"])} s, the bspline5 reference of docs/method.md §7. '
               f'One Table 2 row varied at a time over its three settings.</p>'
               f'<p class="note">The base is Table 2\'s setting 2 of every row ({base}), as docs/method.md §7 '
               f'defines it — {_e(s["base_note"].split(", not ")[1]) if ", not " in s["base_note"] else ""} '
               f'are <b>not</b> used here.</p>')
    sp = published.sensitivity()
    paper_cols = {
        "w_init": (sp["w_init_mean_error_joint1_3_3p3s"]["values"], sp["w_init_mean_error_joint2_5_5p3s"]["values"]),
        "c_init": (sp["c_init_mean_error_fig7b_3_3p3s"]["values"], sp["c_init_mean_error_fig7a_5_5p3s"]["values"]),
    }
    rows = []
    from armtrack.experiments.reproduce import SENSITIVITY_ROWS

    for row, label, _ in SENSITIVITY_ROWS:
        for k, c in enumerate(s["rows"].get(row, [])):
            m = c.get("metrics", {})
            p1 = paper_cols.get(row, (None, None))[0]
            p2 = paper_cols.get(row, (None, None))[1]
            rows.append([_Raw(f"{_e(label)} = {_e(c['label'])}"), m.get("e1_mean_3s"), p1[k] if p1 else None,
                         m.get("e2_mean_5s"), p2[k] if p2 else None, m.get("convergence_time_s"), m.get("band"),
                         m.get("max_e_1_2s"), _status(c.get("status"), c.get("error", ""))])
    out.append("<h3>Our Table 2 results, beside the paper's numbers</h3>")
    out.append(_table(["setting", "mean |e1| 3–3.3 s [rad]", "paper", "mean |e2| 5–5.3 s [rad]", "paper",
                       "convergence to 1e-3 rad [s]", "band 2–end [rad]", "max |e| 1–2 s [rad]", "status"], rows,
                      paper_cols=(2, 4), tid="table2"))
    out.append(f"<p>The paper's Fig. 8 figures: small Γ_w converges in about {sp['gamma_w_small']['convergence_time_s']} s "
               f"with a band of ±{sp['gamma_w_small']['band_rad']:g} rad, large Γ_w in about "
               f"{sp['gamma_w_large']['convergence_time_s']} s with ±{sp['gamma_w_large']['band_rad']:g} rad; "
               f"Γ_c = Γ_κ = 10 gives max {sp['gamma_c_small']['max_error_rad']:g} rad within 1–2 s. Fig. 7's text "
               "does not name its joints; its 3–3.3 s numbers are set beside joint 1, its 5–5.3 s numbers beside "
               "joint 2. Tables and curves are max over joints unless a joint is named.</p>")
    for stem in ("fig6_w_init", "fig7_c_init", "fig8_gamma"):
        out.append(_figure(stem, figs[stem]))
    out.append(_claims(d, ("sens_",)))
    return "".join(out)


def _friction(d: dict, figs: dict) -> str:
    f = d["friction_step"]
    paper = published.friction_bands()
    out = ['<h2 id="friction">3. Friction step (paper Sec. 3.3, Fig. 9)</h2>']
    out.append(f"<p><b>What was run.</b> planar2; friction coefficient 0.75 → 1.0 at 10 s, unannounced; "
               f"{_f(f['duration_s'])} s; {_gains_text(f)}; every controller at the same shared gains "
               "(scenario files in <a href=\"scenarios/\">scenarios/</a>). Band = max |e| over [10.5 s, end).</p>")
    out.append(_figure("fig9_friction", figs["fig9_friction"]))
    rows = []
    for c, r in f["runs"].items():
        m = r.get("metrics", {})
        pb = paper.get(c, (None, None))
        rows.append([_Raw(_e(_name(c))), m.get("band.j1"), pb[0], m.get("band.j2"), pb[1], m.get("jump_10s"),
                     _status(r.get("status"), r.get("error", "")),
                     _Raw(f'<a href="{_e(r.get("scenario", ""))}">toml</a>') if r.get("scenario") else ""])
    out.append("<h3>Bands after the friction step, ours beside the paper's</h3>")
    out.append(_table(["controller", "band joint 1 [rad]", "paper", "band joint 2 [rad]", "paper",
                       "jump error at 10 s [rad]", "status", "scenario"], rows, paper_cols=(2, 4), tid="friction_bands"))
    out.append(_claims(d, ("friction_",)))
    return "".join(out)


def _load(d: dict, figs: dict) -> str:
    ld = d["load_change"]
    t3 = published.table3()
    ev = [e["time_s"] for e in ld["events"]]
    out = ['<h2 id="load">4. Load change (paper Sec. 3.3, Fig. 10, Table 3)</h2>']
    out.append(f"<p><b>What was run.</b> planar2; payload 2 → 3 kg at {ev[0]:g} s and back to 2 kg at {ev[1]:g} s, "
               f"unannounced (the controllers' model keeps 2 kg); {_f(ld['duration_s'])} s; {_gains_text(ld)}. Jump "
               f"error = max |e| over [t_e, t_e + 0.5 s]; steady state = max |e| over "
               f"[{d['settings']['load_steady_window_s'][0]:g}, {d['settings']['load_steady_window_s'][1]:g}) s; "
               "each the max over joints.</p>")
    out.append(_figure("fig10_load", figs["fig10_load"]))
    rows = []
    for c, r in ld["runs"].items():
        m = r.get("metrics", {})
        p = t3.get(c, (None, None, None))
        rows.append([_Raw(_e(_name(c))), m.get("jump_5s"), p[0], m.get("jump_17s"), p[1], m.get("steady_state"), p[2],
                     _status(r.get("status"), r.get("error", "")),
                     _Raw(f'<a href="{_e(r.get("scenario", ""))}">toml</a>') if r.get("scenario") else ""])
    out.append("<h3>Table 3, ours beside the paper's</h3>")
    out.append(_table(["controller", f"jump at {ev[0]:g} s [rad]", "paper (5 s)", f"jump at {ev[1]:g} s [rad]",
                       "paper (17 s)", "steady state [rad]", "paper", "status", "scenario"], rows,
                      paper_cols=(2, 4, 6), tid="table3"))
    rows = []
    fr = published.fnn_response()
    for c in ("afnnc", "rbf"):
        m = ld["runs"].get(c, {}).get("metrics", {})
        rows.append([_Raw(_e(_name(c))), m.get("approx_response_5s"), m.get("approx_response_17s"),
                     m.get("approx_error_max"), fr["response_time_s"] if c == "afnnc" else None])
    out.append("<h3>Approximation error F − F̂</h3><p>Response time: from the load jump until |F − F̂| is back "
               f"within ±{fr['error_band_nm']:g} N·m and stays there for 0.1 s (docs/method.md §6).</p>")
    out.append(_table(["controller", f"response after {ev[0]:g} s [s]", f"response after {ev[1]:g} s [s]",
                       "max |F − F̂| [N·m]", "paper [s]"], rows, paper_cols=(4,), tid="approximation"))
    out.append(_claims(d, ("load_", "fnn_")))
    return "".join(out)


def _fairness(d: dict, figs: dict) -> str:
    fa = d["fairness"]
    grid = "; ".join(f"{_e(k.split('.', 1)[1])} ∈ {{{', '.join(_f(v) for v in vals)}}}" for k, vals in fa["grid"].items())
    out = ['<h2 id="fairness">5. Fairness check</h2>']
    out.append("<p>The paper gives every controller the same gains, and so do the shipped scenarios; yet each "
               "baseline's result depends on its own robust gains. Every controller's own gains were swept over "
               f"one grid: {grid} (pd and ctc use only K_D and Λ). Budget (grid points run): "
               + ", ".join(f"{_e(c)} {n}" for c, n in fa["budget"].items())
               + f". {_e(fa['rule'])}. The friction-step and load-change claims above are judged at the shared "
               "gains and again at each controller's best.</p>")
    out.append(_figure("fairness", figs["fairness"]))
    for exp, title in (("friction_step", "Friction step (primary: band, max over joints)"),
                       ("load_change", "Load change (primary: steady-state error, max over joints)")):
        f = fa[exp]
        rows = []
        for c in d[exp]["runs"]:
            b = f["best"].get(c)
            shared = d[exp]["runs"][c].get("metrics", {}).get(f["primary"])
            n_fail = sum(1 for r in f["runs"] if r["controller"] == c and r["status"] in ("diverged", "failed"))
            if b:
                params = ", ".join(f"{k.split('.', 1)[1]} = {_f(v)}" for k, v in b["params"].items())
                rows.append([_Raw(_e(_name(c))), shared, b["value"], _Raw(_e(params)), n_fail,
                             _Raw(f'<a href="{_e(b["scenario"])}">toml</a>')])
            else:
                rows.append([_Raw(_e(_name(c))), shared, None, _Raw("no finished run"), n_fail, ""])
        out.append(f"<h3>{_e(title)}</h3>")
        out.append(_table(["controller", "shared gains", "own best", "best grid point", "failed runs", "scenario"],
                          rows, tid=f"fairness_{exp}"))
    return "".join(out)


def _differences(d: dict) -> str:
    out = ['<h2 id="differences">6. Where we differ from the paper, and why</h2>']
    bad = [c for c in d["claims"] if c["verdict"] != "confirmed"]
    if not bad:
        return out[0] + "<p>Every claim is confirmed.</p>"
    out.append("<p>Every claim our numbers do not confirm, with the evidence our runs give about why.</p><ul>")
    for c in bad:
        var = f" ({_e(c['variant'])})" if c.get("variant") else ""
        why = " ".join(_e(x) for x in c.get("evidence") or []) or (
            "not judged: a run it needs failed (see below)" if c["verdict"] == "not judged" else "no explanation found")
        out.append(f'<li id="diff-{_e(c["id"])}" data-difference="{_e(c["id"])}"><span class="verdict {c["verdict"].replace(" ", "-")}">'
                   f'{_e(c["verdict"])}</span> <a href="#claim-{_e(c["id"])}">{_e(c["claim"])}</a>{var}'
                   f"<br><b>Why:</b> {why}</li>")
    out.append("</ul>")
    return "".join(out)


def _failures(d: dict) -> str:
    out = ['<h2 id="failures">7. Failed runs</h2>']
    if not d["failures"]:
        return out[0] + '<p id="no-failures">No run diverged or failed.</p>'
    rows = [[f["study"], f["controller"], _Raw(_e(", ".join(f"{k} = {v}" for k, v in f["params"].items()))),
             _status(f["status"]), _Raw(_e(f["error"]))] for f in d["failures"]]
    out.append("<p>These runs stopped; their partial logs are measured where a window was reached, and every other "
               "number is unaffected.</p>")
    out.append(_table(["study", "controller", "parameters", "status", "error"], rows, tid="failures"))
    return "".join(out)


def _files(d: dict, scenario_files: list[str]) -> str:
    links = " · ".join(f'<a href="scenarios/{_e(n)}">{_e(n)}</a>' for n in scenario_files)
    return ('<h2 id="files">8. Files</h2><p><a href="results.json">results.json</a> holds every number of this '
            'page (its schema is in <code>armtrack.experiments.reproduce.RESULTS_SCHEMA_DOC</code>); wall times are '
            'in <a href="timings.json">timings.json</a>; the studies\' run stores are in <code>studies/</code> '
            '(re-running <code>armtrack reproduce</code> resumes them). Each scenario below re-runs with '
            f'<code>armtrack simulate scenarios/NAME.toml --out DIR</code>:</p><p>{links}</p>')


def render(d: dict, figs: dict, scenario_files: list[str]) -> str:
    """The page as a string (``figs``: stem -> caption of the figures in ``figures/``)."""
    n_ok = sum(c["verdict"] == "confirmed" for c in d["claims"])
    n = len(d["claims"])
    mode = "quick (shortened) run" if d["quick"] else "full run"
    summary = _table(["claim", "section", "variant", "verdict"], [
        [_Raw(f'<a href="#claim-{_e(c["id"])}">{_e(c["claim"][:90])}{"…" if len(c["claim"]) > 90 else ""}</a>'),
         _Raw(_e(c["section"])), _Raw(_e(c.get("variant", ""))),
         _Raw(f'<span class="verdict {c["verdict"].replace(" ", "-")}">{_e(c["verdict"])}</span>')]
        for c in d["claims"]], tid="claims")
    body = [
        f"<h1>Reproducing Liu (JVE 2023): trajectory planning and AFNNC control</h1>",
        f"<p>armtrack {_e(d['armtrack_version'])}, {mode}, seed {d['seed']}. The paper: {_e(published.load()['paper'])}, "
        f"doi:{_e(published.load()['doi'])}. Its published numbers come from the package's data file "
        "<code>experiments/published_values.toml</code> (docs/method.md §8). Each claim below is judged by a rule "
        "computed from our numbers; “at the paper's magnitude” means within 2× of the paper's figure.</p>",
        f"<p><b>{n_ok} of {n} claims confirmed.</b> See <a href=\"#differences\">where we differ, and why</a>.</p>",
        summary,
        _rectangle(d, figs), _sensitivity(d, figs), _friction(d, figs), _load(d, figs), _fairness(d, figs),
        _differences(d), _failures(d), _files(d, scenario_files),
    ]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>armtrack reproduce: Liu (JVE 2023)</title><style>{_CSS}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")


def write(folder, d: dict, figs: dict, scenario_files: list[str]) -> Path:
    """Write ``folder/index.html``."""
    path = Path(folder) / "index.html"
    path.write_text(render(d, figs, scenario_files), encoding="utf-8")
    return path


def headline_markdown(d: dict) -> str:
    """The headline numbers, ours beside the paper's, as a Markdown table (the CLI prints
    it; the README shows it)."""
    pr = published.rectangle()["max_cartesian_error_cm"]
    fb, t3, fr = published.friction_bands(), published.table3(), published.fnn_response()
    rm = d["rectangle"]["methods"]
    f = lambda x: "—" if x is None else (f"{x:.3g}" if abs(x) >= 0.01 else f"{x:.2e}")  # noqa: E731
    slash = lambda xs: " / ".join(f(x) for x in xs)  # noqa: E731
    fr_runs, ld = d["friction_step"]["runs"], d["load_change"]["runs"]
    m = lambda runs, c, k: runs.get(c, {}).get("metrics", {}).get(k)  # noqa: E731
    four = published.PAPER_CONTROLLERS
    n_ok = sum(c["verdict"] == "confirmed" for c in d["claims"])
    rows = [
        (f"max Cartesian error, cubic / quintic / 5-B [cm] ({d['rectangle']['spacing_cm']:g} cm spacing)",
         slash(pr[p] for p in published.PLANNERS), slash(rm[p]["max_cartesian_error_cm"] for p in published.PLANNERS)),
        ("Cartesian error that Table 1's mean joint errors imply, 5-B [cm]", f(pr["bspline5"]),
         f(d["table1_consistency"]["implied_max_cartesian_error_cm"]["bspline5"])),
        ("friction-step band, joint 2, AFNNC / RBF / NTS / MAC [rad]", slash(fb[c][1] for c in four),
         slash(m(fr_runs, c, "band.j2") for c in four)),
        ("load change, jump at 5 s, AFNNC / RBF / NTS / MAC [rad]", slash(t3[c][0] for c in four),
         slash(m(ld, c, "jump_5s") for c in four)),
        ("load change, steady state, AFNNC / RBF / NTS / MAC [rad]", slash(t3[c][2] for c in four),
         slash(m(ld, c, "steady_state") for c in four)),
        ("FNN approximation response time after the jumps [s]", f(fr["response_time_s"]),
         slash((m(ld, "afnnc", "approx_response_5s"), m(ld, "afnnc", "approx_response_17s")))),
        ("the paper's claims confirmed", "—", f"{n_ok} of {len(d['claims'])}"),
    ]
    lines = ["| | paper | ours |", "|---|---|---|"] + [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)
