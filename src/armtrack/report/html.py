"""The ``armtrack reproduce`` report page: one self-contained ``index.html``.

The page needs nothing outside its folder: styles are inline, figures are files in
``figures/`` (PNG shown, SVG linked), every link is relative. Where the report gives a
figure's interactive version (plotly; :func:`render`'s ``plots``), that is shown instead,
and the PNG is kept for print and for a reader without scripts; plotly.js is then inlined
once, in the head, and the rectangle and the load change are animated. It opens with the
headline numbers (the paper's beside ours, with the range over draws) and three sentences of
caveats, then the count of the paper's claims and the table of verdicts; then, for each
experiment, what was run, the figures, our table beside the paper's, and each claim with
its rule, its alternatives, its numbers and its evidence; then every run's status and
the files.
"""

from __future__ import annotations

from pathlib import Path

from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments.claims import fmt
from armtrack.sim.result import RunStatus
from armtrack.experiments import published
from armtrack.report import arms_page
from armtrack.report.html_parts import PNG_ONLY
from armtrack.report.html_parts import Raw as _Raw
from armtrack.report.html_parts import badge as _badge
from armtrack.report.html_parts import e as _e
from armtrack.report.html_parts import name as _name
from armtrack.report.html_parts import ours as _ours
from armtrack.report.html_parts import static_figure as _static_figure
from armtrack.report.html_parts import status_cell as _status
from armtrack.report.html_parts import table as _table

__all__ = ["render", "write", "headline_markdown", "fmt"]

_CSS = """
body{font-family:Georgia,'DejaVu Serif',serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #bbb;padding-bottom:.2em;margin-top:2em}h3{margin-top:1.4em}
table{border-collapse:collapse;margin:.8em 0;font-size:.86em;font-family:'DejaVu Sans',Arial,sans-serif}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right;vertical-align:top}th{background:#f0f0f0}
td.l,th.l{text-align:left}td.paper{color:#555;background:#fafafa}
.wrap{overflow-x:auto;max-width:100%}
.n{white-space:nowrap}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.88em;color:#444}
.verdict{white-space:nowrap;font-family:'DejaVu Sans',Arial,sans-serif;font-weight:bold;padding:.05em .45em;border-radius:.3em;font-size:.85em}
.confirmed{background:#d7f0d7;color:#135e13}.not-confirmed{background:#f8d8d3;color:#8a1c0c}
.inconclusive{background:#fdf0c8;color:#6b5000}.cannot-fail{background:#e3e3f6;color:#2d2d7a}.not-judged{background:#eee;color:#555}
.claim{border-left:4px solid #ccc;padding:.3em .8em;margin:1em 0;background:#fcfcfc}
.claim .rule,.claim .evidence,.claim .flips{font-size:.9em;color:#333}
.failed{color:#8a1c0c;font-weight:bold}.limited{color:#8a5a00;font-weight:bold}
.note{background:#fff8e0;border:1px solid #ecd98b;padding:.5em .8em}
.caveats{background:#f3f6fb;border:1px solid #c5d3ea;padding:.5em .8em}
code{background:#f4f4f4;padding:0 .2em}
.words{font-style:italic}
.plot,.anim{margin:1em 0;border:1px solid #ddd}.plot figcaption,.anim figcaption{padding:.2em .5em}
.static{display:none}
@media print{.plot,.anim{display:none}.static{display:block}}
"""
# without scripts, the static figures stand in for the interactive ones
_NOSCRIPT = "<noscript><style>.plot,.anim{display:none}.static{display:block}</style></noscript>"




def _figure(stem: str, caption: str, plots: dict | None = None) -> str:
    """The figure ``stem``: its interactive version where ``plots`` has one (the static
    image kept for print and for a reader without scripts), else the static image."""
    plot = (plots or {}).get(stem)
    if plot is None:
        return _static_figure(stem, caption)
    files = f'<a href="figures/{stem}.png">PNG</a>'
    if stem not in PNG_ONLY:
        files += f', <a href="figures/{stem}.svg">SVG</a>'
    return (f'<figure class="plot" data-plot="{_e(stem)}">{plot}<figcaption>{_e(caption)} Interactive: drag to '
            f"zoom, double-click to zoom out, click a legend entry to hide its curve; the static figure: {files}."
            f'</figcaption></figure><div class="static">{_static_figure(stem, caption)}</div>')


def _animation(key: str, caption: str, plots: dict | None) -> str:
    """The animation ``key`` of ``plots`` with its caption ('' where there is none)."""
    plot = (plots or {}).get(key)
    if plot is None:
        return ""
    return f'<figure class="anim" data-plot="{_e(key)}">{plot}<figcaption>{_e(caption)}</figcaption></figure>'


# ----------------------------------------------------------------------------- claims
def _outcome_cell(o: dict) -> _Raw:
    if o["share"] is None:
        return _Raw("—")
    if o.get("low") is None:
        return _Raw(_e(o["reading"]) if o["n"] <= 1 else f'<span class="n">{o["k"]} of {o["n"]}</span>')
    return _Raw(f'<span class="n">{o["k"]} of {o["n"]} [{o["low"]:.2f}, {o["high"]:.2f}]</span> {_e(o["reading"])}')


def _claim_html(c: dict) -> str:
    dec, sh = c["decision"], c.get("shared")
    out = [f'<div class="claim" id="claim-{_e(c["id"])}" data-claim="{_e(c["id"])}" data-kind="{_e(c["kind"])}">',
           f'{_badge(c["verdict"])} <b>{_e(c["kind"]).capitalize()} (Sec. {_e(c["section"])}):</b> '
           f'<span class="words">“{_e(c["words"])}”</span>',
           (f'<div class="rule"><b>Our reading:</b> {_e(c["reading"])}</div>' if c.get("reading") else ""),
           f'<div class="rule"><b>Rule:</b> {_e(c["rule"])} <i>Decided over {_e(dec["basis"])}.</i></div>']
    if c["cannot_fail"]:
        out.append(f'<div class="rule"><b>Cannot fail by construction:</b> {_e(c["cannot_fail"])} '
                   "Not counted as a confirmation.</div>")
    if dec["flips"]:
        out.append(f'<div class="flips"><b>Flips:</b> {_e(dec["flips"])}</div>')
    if len(dec["outcomes"]) > 1 or (dec["outcomes"] and dec["outcomes"][0]["n"] > 1):
        head = ["alternative", "holds" if dec["outcomes"][0]["n"] <= 1 else
                f"holds in [{100 * C.CONFIDENCE_LEVEL:g} % interval of the share]"]
        rows = []
        shared_by = {o["label"]: o for o in (sh or {}).get("outcomes", [])}
        for o in dec["outcomes"]:
            row = [_Raw(_e(o["label"])), _outcome_cell(o)]
            if sh:
                row.append(_outcome_cell(shared_by.get(o["label"], {"share": None, "n": 0})))
            rows.append(row)
        if sh:
            head.append(_e(sh["basis"]))
        out.append(_table(head, rows, tid=f"alternatives-{c['id']}"))
    if dec["numbers"]:
        draws = any(x.get("low") is not None for x in dec["numbers"])
        parts = ([f"median ({100 * C.CONFIDENCE_LEVEL:g} % interval of the median) [range over draws]"]
                 if draws else []) + (
            [dec["numbers_under"]] if len(dec["outcomes"]) > 1 else [])
        head = ["number", "paper", "ours" + (f" ({', '.join(parts)})" if parts else "")]
        shared_nums = {x["label"]: x for x in (sh or {}).get("numbers", [])}
        if sh:
            head.append("ours, " + _e(sh["basis"]))
        rows = []
        for x in dec["numbers"]:
            row = [_Raw(_e(x["label"])), x["paper"], _ours(x)]
            if sh:
                row.append(shared_nums.get(x["label"], {}).get("ours"))
            rows.append(row)
        out.append(_table(head, rows, paper_cols=(1,), tid=f"numbers-{c['id']}"))
    if sh:
        out.append(f'<div class="rule"><b>On {_e(sh["basis"])}</b> (shown, not counted): {_badge(sh["verdict"])}'
                   + (f" — {_e(sh['flips'])}" if sh["flips"] else "") + "</div>")
    for ev in c.get("evidence") or []:
        out.append(f'<div class="evidence" data-evidence="{_e(c["id"])}"><b>Evidence:</b> {_e(ev)}</div>')
    out.append("</div>")
    return "".join(out)


def _claims(d: dict, experiment: str) -> str:
    items = [c for c in d["claims"] if c["experiment"] == experiment]
    paper = [c for c in items if c["kind"] == C.PAPER]
    ext = [c for c in items if c["kind"] == C.EXTENSION]
    out = "<h3>The paper's claims</h3>" + "".join(_claim_html(c) for c in paper)
    if ext:
        out += ("<h3>Our extensions (not counted)</h3>" + "".join(_claim_html(c) for c in ext))
    return out


# ----------------------------------------------------------------------------- head
def _headline_rows(d: dict) -> list[tuple[str, str, str]]:
    """(what, paper, ours) — ours with the range over draws where there are draws."""
    by = {c["id"]: c for c in d["claims"]}

    def num(cid, label, shared=False):
        src = by[cid]["shared"] if shared else by[cid]["decision"]
        x = next((n for n in (src or {}).get("numbers", []) if n["label"] == label), None)
        if x is None:
            return "—"
        if x.get("low") is None:
            return fmt(x["ours"])
        return f"{fmt(x['ours'])} [{fmt(x['low'])}, {fmt(x['high'])}]"

    pr = published.rectangle()["max_cartesian_error_cm"]
    rm = d["rectangle"]["methods"]
    fb, t3, fr = published.friction_bands(), published.table3(), published.fnn_response()
    rows = [
        (f"max Cartesian error, cubic / quintic / 5-B [cm] ({d['rectangle']['spacing_cm']:g} cm spacing, elbow-up)",
         " / ".join(fmt(pr[p]) for p in published.PLANNERS),
         " / ".join(fmt(rm[p]["max_cartesian_error_cm"]) for p in published.PLANNERS)),
        ("max Cartesian error Table 1's mean joint errors imply, 5-B [cm]", fmt(pr["bspline5"]),
         fmt(d["table1_consistency"]["implied_max_cartesian_error_cm"]["bspline5"])),
    ]
    for j in (1, 2):
        rows.append((f"friction step: AFNNC band, joint {j} [rad]", fmt(fb["afnnc"][j - 1]),
                     num("fric_afnnc_smallest", f"AFNNC band, joint {j} [rad]")))
    rows.append(("friction step: RBF band, joint 2 [rad]", fmt(fb["rbf"][1]),
                 num("fric_afnnc_smallest", "RBF band, joint 2 [rad]")))
    for k, i, lab in (("jump_5s", 0, "jump error at the first load jump"),
                      ("steady_state", 2, "steady-state error")):
        rows.append((f"load change: AFNNC {lab} [rad]", fmt(t3["afnnc"][i]), num("load_table3", f"AFNNC {lab} [rad]")))
    rows.append(("FNN approximation response time after jump 1 [s]", fmt(fr["response_time_s"]),
                 num("fnn_response", "AFNNC response after jump 1 [s]")))
    return rows


def _count_text(d: dict) -> str:
    n = d["count"]
    return (f"{n['confirmed']} confirmed, {n['not confirmed']} not confirmed, {n['inconclusive']} inconclusive, "
            f"{n['cannot fail']} cannot fail" + (f", {n['not judged']} not judged" if n["not judged"] else "")
            + f" — of {n['n']} claims of the paper")


def _caveats(d: dict) -> str:
    t = d["tuned"]
    gains = ("the gains are untuned placeholders (the shipped shared gains; the paper gives no gains at all)"
             if t["placeholder"] else "each controller runs at its own tuned gains (the paper gives no gains at all)")
    return ('<div class="caveats" id="caveats"><b>Caveats.</b> Our arms are not the paper’s: the closed-loop '
            "experiments run on a planar two-link arm (planar2) of our own, the planning on a UR5, since the paper "
            f"names neither its arm nor its parameters. {gains[0].upper() + gains[1:]}. The paper’s MAC comparison "
            "(a dual-arm space-robot planner) is stood in for by a sliding-mode controller with a nominal model "
            "(<code>smc</code>), and NTS by our non-singular terminal sliding mode (<code>ntsm</code>).</div>")


def _rules_text(d: dict) -> str:
    dr = d["draws"]
    return (f"<p><b>How a claim is decided.</b> {_e(C.magnitude_rule_text())} Each claim is re-decided under "
            "every alternative a careful reader would accept for our choices (band as max or 95th percentile, "
            "convergence and recovery thresholds, a bound read with the magnitude rule's slack or strictly, both IK "
            "branches, every waypoint spacing) and, for the friction-step and load-change claims, over "
            f"{dr['n']} seeded draws (Monte Carlo seed {dr['seed']}, draws {dr['indices'][0]}–{dr['indices'][1] - 1}; "
            f"the tuner's seed is {fmt(dr['tuner_seed'])}). {_e(V.decision_rule_text())} "
            f"{_e(V.draws_power_text(dr['n']))} A rule that cannot fail by construction is said to be so and not "
            "counted. Ranges are the 2.5–97.5 % percentiles of the draws, labelled “range over draws”; beside each "
            f"median, its distribution-free {100 * C.CONFIDENCE_LEVEL:g} % interval. Verdicts at the shared gains "
            "(one run) are shown beside, not counted; so are the sensitivity verdicts on the nominal plant (one run "
            "per setting), its counted verdicts being over the same draws of the plant.</p>")


def _flips_short(dec: dict) -> str:
    """The flip in a line: every alternative when there are at most three, else how many
    hold, with one example each way (the claim's card lists them all)."""
    outs = [o for o in dec["outcomes"] if o["reading"] is not None]
    if len(outs) <= 3:
        return dec["flips"]
    hold = [o["label"] for o in outs if o["reading"] == C.HOLDS]
    fail = [o["label"] for o in outs if o["reading"] == C.FAILS]
    mixed = len(outs) - len(hold) - len(fail)
    parts = [f"holds under {len(hold)} of {len(outs)} alternatives" + (f" (e.g. {hold[0]})" if hold else "")]
    if fail:
        parts.append(f"fails under {len(fail)} (e.g. {fail[0]})")
    if mixed:
        parts.append(f"undecided over the draws under {mixed}")
    return "; ".join(parts)


def _summary(d: dict) -> str:
    rows = []
    for c in d["claims"]:
        if c["kind"] != C.PAPER:
            continue
        sh = c.get("shared")
        rows.append([_Raw(f'<a href="#claim-{_e(c["id"])}">{_e(c["words"])}</a>'), _Raw(_e(c["section"])),
                     _badge(c["verdict"]),
                     _Raw(_e(_flips_short(c["decision"])) if c["verdict"] == C.INCONCLUSIVE else ""),
                     _badge(sh["verdict"]) if sh else _Raw("")])
    return _table(["the paper's claim (its words)", "section", "verdict", "flips under", "shared gains"], rows,
                  tid="claims", left_cols=(0, 1, 3))


# ----------------------------------------------------------------------------- sections
def _rectangle(d: dict, figs: dict, plots: dict | None = None) -> str:
    r, st, cons = d["rectangle"], d["spacing_study"], d["table1_consistency"]
    paper = published.rectangle()
    out = ['<h2 id="rectangle">1. Trajectory planning: the rectangle (paper Sec. 3.1)</h2>']
    out.append(
        f"<p><b>What was run.</b> Robot <code>{_e(r['robot'])}</code>; the tool centre traces the rectangle "
        "p1 (40, −4, 40.1) → p2 (40, 25, 40.1) → p3 (10, 25, 40.1) → p4 (10, −4, 40.1) cm at constant speed, "
        f"reaching p1 at 2 s from q0 = 0 and spending 2 s per edge; waypoints every ≤ {r['spacing_cm']:g} cm "
        f"({r['n_waypoints']} in all) by position-only IK seeded with the previous solution (largest joint step "
        f"{fmt(r['max_waypoint_step_rad'])} rad); the ideal trajectory is the IK of the path on a "
        f"{r['ik_grid_cm']:g} cm grid. Errors are plan − ideal over {r['n_samples']} instants in "
        f"[{r['t_window_s'][0]:g}, {r['t_window_s'][1]:g}] s; joint 1 over "
        f"[{r['joint1_window_s'][0]:g}, {r['joint1_window_s'][1]:g}] s. Two IK branches are valid: "
        + "; ".join(f"<b>{_e(b)}</b>, {_e(x['seed'])}, first solution q = ("
                    + ", ".join(fmt(v) for v in x["first_solution_rad"]) + ") rad" for b, x in d["ik_branches"].items())
        + ". Figures and tables show the elbow-up branch; the claims are decided on both.</p>")
    out.append(_figure("fig4_joint1", figs["fig4_joint1"]))
    out.append(_figure("fig5_cartesian_error", figs["fig5_cartesian_error"]))
    out.append(_animation("rectangle_animation", f"The rectangle animated on the {r['robot']}: the arm follows the "
                          "plan named in the title; the ideal path (dotted) and the three planners' tool paths; "
                          "beside it, that plan's joint positions q_i(t). ▶ plays (at 0.5×, 1×, 2×), the slider sets "
                          "the time; drag the scene to turn it.", plots))
    rows = []
    for m in published.PLANNERS:
        x = r["methods"][m]
        rows.append([m, x["max_cartesian_error_cm"], paper["max_cartesian_error_cm"].get(m),
                     x["joint1_displacement_change_rad"], paper["joint1_displacement_change_rad"].get(m),
                     x["joint1_velocity_band_rad_s"], paper["joint1_velocity_band_rad_s"].get(m),
                     x["jerk_squared_integral_total"], x["max_jerk_max"], x.get("max_acceleration_jump_rad_s2")])
    out.append("<h3>Planners, ours beside the paper's</h3>")
    out.append(_table(["planner", "max Cartesian error [cm]", "paper", "joint-1 change [rad]", "paper",
                       "joint-1 max |dq1| [rad/s]", "paper", "∫ jerk² (sum of joints)", "max |jerk| [rad/s³]",
                       "max acceleration jump [rad/s²]"], rows, paper_cols=(2, 4, 6), tid="rectangle"))
    t1 = published.table1()
    for key, unit, title in (("mean_position_error_rad", "rad", "mean position error"),
                             ("mean_velocity_error_rad_s", "rad/s", "mean velocity error")):
        rows = []
        for m in published.PLANNERS:
            rows.append([f"{m} (ours)"] + r["methods"][m][key])
            rows.append([_Raw(f"{_e(m)} (paper)")] + t1[key][m])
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
            rows.append(["cartesian line", _Raw(f"stopped at fraction {_e(fmt(line['fraction']))}: {_e(line['stop'])}"),
                         None])
        out.append(_table(["plan", "path error [cm]", "∫ jerk² over the rectangle"], rows, tid="rectangle_cartesian_line"))
    out.append("<h3>Spacing study</h3><p>The paper calls its waypoints equidistant but gives no spacing. "
               "The same benchmark at each spacing (elbow-up):</p>")
    out.append(_figure("spacing_study", figs["spacing_study"]))
    rows = []
    for i, sp in enumerate(st["spacings_cm"]):
        rows.append([_Raw(f"{sp:g} cm"), st["n_waypoints"][i]]
                    + [st["max_cartesian_error_cm"][m][i] for m in published.PLANNERS]
                    + [_Raw(" < ".join(_e(m) for m in st["ranking"][i]))])
    rows.append([_Raw("paper"), _Raw("not given")] + [paper["max_cartesian_error_cm"][m] for m in published.PLANNERS]
                + [_Raw("bspline5 < quintic < cubic")])
    out.append(_table(["spacing", "waypoints", "cubic [cm]", "quintic [cm]", "bspline5 [cm]", "ranking"], rows,
                      tid="spacing_study", left_cols=(0, 5)))
    out.append("<h3>Table 1 consistency check</h3><p>What the paper's own mean joint errors imply: the ideal "
               "trajectory displaced by Table 1's mean position error of each joint moves the tool by "
               f"({_e(cons['rule'])}); read as degrees instead of radians:</p>")
    rows = [[m, cons["implied_max_cartesian_error_cm"][m], cons["implied_if_degrees_cm"][m],
             cons["paper_max_cartesian_error_cm"][m], cons["ratio"][m]] for m in published.PLANNERS]
    out.append(_table(["planner", "implied, Table 1 in rad [cm]", "implied, Table 1 in degrees [cm]",
                       "paper's Fig. 5 max [cm]", "ratio (rad)"], rows, paper_cols=(3,), tid="table1_consistency"))
    out.append(_claims(d, "rectangle"))
    return "".join(out)


def _sensitivity(d: dict, figs: dict, plots: dict | None = None) -> str:
    s = d["sensitivity"]
    out = ['<h2 id="sensitivity">2. AFNNC parameters (paper Sec. 3.2, Table 2, Fig. 6–8)</h2>']
    base = ", ".join(f"{k} = {_e(fmt(v))}" for k, v in s["base"].items() if k not in ("name", "seed"))
    out.append(f'<p><b>What was run.</b> planar2, nominal plant (k_f = 1, payload 2 kg), no events, '
               f'{fmt(d["settings"]["sensitivity_duration_s"])} s, the bspline5 reference. One Table 2 row varied '
               f'at a time over its three settings; the others at setting 2 ({base}).</p>')
    sp = published.sensitivity()
    paper_cols = {
        "w_init": (sp["w_init_mean_error_joint1_3_3p3s"]["values"], sp["w_init_mean_error_joint2_5_5p3s"]["values"]),
        "c_init": (sp["c_init_mean_error_fig7b_3_3p3s"]["values"], sp["c_init_mean_error_fig7a_5_5p3s"]["values"]),
    }
    from armtrack.experiments.reproduce import SENSITIVITY_ROWS

    thr = C.AXES["threshold_rad"][2]
    rows = []
    for row, label, _ in SENSITIVITY_ROWS:
        for k, c in enumerate(s["rows"].get(row, [])):
            m = c.get("metrics", {})
            p1, p2 = paper_cols.get(row, (None, None))
            rows.append([_Raw(f"{_e(label)} = {_e(c['label'])}"), m.get("e1_mean_3s"), p1[k] if p1 else None,
                         m.get("e2_mean_5s"), p2[k] if p2 else None, m.get(f"convergence_time_s@{C.tag(thr)}"),
                         m.get("band"), m.get("band_p95"), m.get("max_e_1_2s"),
                         _status(c.get("status"), c.get("error", ""))])
    w1, w2 = C.MEAN_WINDOW_J1_S, C.MEAN_WINDOW_J2_S
    out.append("<h3>Our Table 2 results, beside the paper's numbers</h3>")
    out.append(_table(["setting", f"mean |e1| {w1[0]:g}–{w1[1]:g} s [rad]", "paper",
                       f"mean |e2| {w2[0]:g}–{w2[1]:g} s [rad]", "paper", f"convergence to {fmt(thr)} rad [s]",
                       f"band {C.SENSITIVITY_BAND_FROM_S:g} s–end, max [rad]", "band, p95 [rad]",
                       "max |e| 1–2 s [rad]", "status"], rows, paper_cols=(2, 4), tid="table2"))
    out.append("<p>Fig. 7's text does not name its joints; its 3–3.3 s numbers are set beside joint 1, its 5–5.3 s "
               "numbers beside joint 2. Tables and curves are max over joints unless a joint is named.</p>")
    for stem in ("fig6_w_init", "fig7_c_init", "fig8_gamma"):
        out.append(_figure(stem, figs[stem], plots))
    out.append(_claims(d, "sensitivity"))
    return "".join(out)


def _gains_text(exp: dict) -> str:
    g = ", ".join(f"{k} = {fmt(v)}" for k, v in exp.get("gains", {}).items() if not isinstance(v, str))
    return f"shared gains {g}; control at {1 / exp.get('control_dt_s', 1e-3):g} Hz"


def _run_links(r: dict) -> _Raw:
    links = []
    if r.get("scenario"):
        links.append(f'<a href="{_e(r["scenario"])}">toml</a>')
    if r.get("csv"):
        links.append(f'<a href="{_e(r["csv"])}">csv</a>')
    return _Raw(" · ".join(links))


def _draw_status(d: dict, exp: str) -> str:
    st = d["draws"]["status"][exp]
    gains = d["tuned"]["gains"][exp]
    rows = []
    for c, n in st.items():
        g = ", ".join(f"{k.split('.', 1)[1]} = {fmt(v)}" for k, v in gains.get(c, {}).items())
        rows.append([_Raw(_e(_name(c))), _Raw(_e(g)), *(n[s.value] for s in RunStatus)])
    kind = "placeholder (shipped) gains" if d["tuned"]["placeholder"] else "tuned gains"
    return (f"<h3>The {d['draws']['n']} draws at the {kind}: each run's status</h3>"
            + _table(["controller", "gains", "ok", "limits exceeded", "diverged", "failed"], rows,
                     tid=f"draw_status_{exp}", left_cols=(0, 1))
            + "<p>A run that exceeded a limit (velocity or torque) is counted in the shares above and marked here; "
              "a run that diverged or failed is left out of them.</p>")


def _friction(d: dict, figs: dict, plots: dict | None = None) -> str:
    f = d["friction_step"]
    paper = published.friction_bands()
    out = ['<h2 id="friction">3. Friction step (paper Sec. 3.3, Fig. 9)</h2>']
    out.append(f"<p><b>What was run.</b> planar2; friction coefficient 0.75 → 1.0 at {C.FRICTION_STEP_S:g} s, "
               f"unannounced; {fmt(f['duration_s'])} s. The counted verdicts use the {d['draws']['n']} draws at "
               f"each controller's gains; the figure and the table below are the single runs at the {_gains_text(f)}. "
               f"Band = max |e| (or its 95th percentile) over [{C.FRICTION_BAND_FROM_S:g} s, end).</p>")
    out.append(_figure("fig9_friction", figs["fig9_friction"], plots))
    rows = []
    for c, r in f["runs"].items():
        m = r.get("metrics", {})
        pb = paper.get(c, (None, None))
        rows.append([_Raw(_e(_name(c))), m.get("band.j1"), m.get("band_p95.j1"), pb[0], m.get("band.j2"),
                     m.get("band_p95.j2"), pb[1], m.get("jump_10s"), _status(r.get("status"), r.get("error", "")),
                     _run_links(r)])
    out.append("<h3>Bands after the friction step at the shared gains, ours beside the paper's</h3>")
    out.append(_table(["controller", "band j1, max [rad]", "band j1, p95 [rad]", "paper", "band j2, max [rad]",
                       "band j2, p95 [rad]", "paper", f"jump error at {C.FRICTION_STEP_S:g} s [rad]", "status",
                       "files"], rows, paper_cols=(3, 6), tid="friction_bands"))
    out.append(_draw_status(d, "friction_step"))
    out.append(_claims(d, "friction_step"))
    return "".join(out)


def _load(d: dict, figs: dict, plots: dict | None = None) -> str:
    ld = d["load_change"]
    t3 = published.table3()
    ev = [e["time_s"] for e in ld["events"]]
    out = ['<h2 id="load">4. Load change (paper Sec. 3.3, Fig. 10, Table 3)</h2>']
    out.append(f"<p><b>What was run.</b> planar2; payload 2 → 3 kg at {ev[0]:g} s and back to 2 kg at {ev[1]:g} s, "
               f"unannounced (the controllers' model keeps 2 kg); {fmt(ld['duration_s'])} s. Jump error = max |e| "
               f"over [t_e, t_e + 0.5 s]; steady state = max |e| over [{d['settings']['load_steady_window_s'][0]:g}, "
               f"{d['settings']['load_steady_window_s'][1]:g}) s; each the max over joints. The table and the "
               f"figure are the single runs at the {_gains_text(ld)}.</p>")
    out.append(_figure("fig10_load", figs["fig10_load"], plots))
    out.append(_figure("fig10_zoom", figs["fig10_zoom"]))
    out.append(_animation("load_change_animation", "The load change animated (AFNNC's run at the shared gains): "
                          "planar2 in its plane, the reference and the tool path; beside it, |e_i|(t) on a log axis "
                          "with the payload changes marked and a cursor at the time shown. ▶ plays (at 0.5×, 1×, 2×), "
                          "the slider sets the time.", plots))
    rows = []
    for c, r in ld["runs"].items():
        m = r.get("metrics", {})
        p = t3.get(c, (None, None, None))
        rows.append([_Raw(_e(_name(c))), m.get("jump_5s"), p[0], m.get("jump_17s"), p[1], m.get("steady_state"), p[2],
                     _status(r.get("status"), r.get("error", "")), _run_links(r)])
    out.append("<h3>Table 3 at the shared gains, ours beside the paper's</h3>")
    out.append(_table(["controller", f"jump at {ev[0]:g} s [rad]", "paper (5 s)", f"jump at {ev[1]:g} s [rad]",
                       "paper (17 s)", "steady state [rad]", "paper", "status", "files"], rows,
                      paper_cols=(2, 4, 6), tid="table3"))
    rows = []
    fr = published.fnn_response()
    for c in ("afnnc", "rbf"):
        m = ld["runs"].get(c, {}).get("metrics", {})
        rows.append([_Raw(_e(_name(c))), m.get("approx_response_5s"), m.get("approx_response_17s"),
                     m.get("approx_error_max"), fr["response_time_s"] if c == "afnnc" else None])
    out.append("<h3>Approximation error F − F̂ at the shared gains</h3><p>Response time: from the load jump until "
               f"|F − F̂| is back within ±{fr['error_band_nm']:g} N·m and stays there for 0.1 s.</p>")
    out.append(_table(["controller", f"response after {ev[0]:g} s [s]", f"response after {ev[1]:g} s [s]",
                       "max |F − F̂| [N·m]", "paper [s]"], rows, paper_cols=(4,), tid="approximation"))
    out.append(_draw_status(d, "load_change"))
    out.append(_claims(d, "load_change"))
    return "".join(out)


def _gains_section(d: dict) -> str:
    t = d["tuned"]
    out = ['<h2 id="gains">5. The gains</h2>']
    if t["placeholder"]:
        out.append('<p class="note" id="placeholder-gains"><b>The gains are untuned placeholders.</b> '
                   f"<code>{_e(t['source'])}</code> holds the shipped shared gains (the paper gives no gains): the "
                   "counted verdicts are at these until the tuner's file replaces it.</p>")
    else:
        out.append(f"<p>Each controller's gains come from <code>{_e(t['source'])}</code> "
                   f"(armtrack {_e(t['meta'].get('armtrack_version', '?'))}, "
                   f"<code>{_e(t['meta'].get('command', ''))}</code>, seed {fmt(t['seed'])}).</p>")
    rows = []
    for exp, chk in t["definition_check"].items():
        state = {True: "matches", None: "not recorded",
                 False: ("differs: a --quick run shortens the windows the full run was tuned on" if d["quick"]
                         else "MISMATCH: the file was tuned for another definition")}
        o = t["meta"].get("objectives", {}).get(exp, {})
        budget = (f"{o['trials']} trials × {o['draws']} plants, {o['validation_draws']} held out"
                  if {"trials", "draws", "validation_draws"} <= o.keys() else "not recorded")
        edge = "; ".join(f"{_name(c)}: {', '.join(keys)}" for c, keys in o.get("on_edge", {}).items()) or "none"
        rows.append([_Raw(_e(exp.replace("_", " "))), _Raw(_e(chk["metric"])), _Raw(_e(chk["aggregate"])),
                     _Raw(_e(budget)), _Raw(_e(edge)), _Raw(_e(state[chk["match"]]))])
    out.append(_table(["experiment", "tuner's objective", "aggregate", "budget per controller",
                       "best on the edge of its box", "definition hash"], rows, tid="objectives",
                      left_cols=(0, 1, 2, 3, 4, 5)))
    out.append(_convergence_table(t))
    return "".join(out)


def _convergence_table(t: dict) -> str:
    """Each study's best trial and how its best so far fell (recorded by ``tuned.build``)."""
    from armtrack.experiments.tuned import Convergence

    studies = (t.get("meta") or {}).get("studies") or {}
    if not studies:
        return ("<p>The tuned-gains file records no convergence of its studies (written before it was "
                "recorded, or placeholder gains).</p>")
    rows = []
    for exp, by in studies.items():
        for c, rec in by.items():
            conv = Convergence(int(rec["best_trial"]), tuple(float("inf") if v is None else float(v)
                                                             for v in rec["best_so_far"]))
            marks = sorted({k for k in (10, 20, 40, conv.trials) if k <= conv.trials})
            rows.append([_Raw(_e(exp.replace("_", " "))), _Raw(_e(_name(c))), conv.best_trial, conv.found_after,
                         conv.trials, _Raw(_e(", ".join(f"{k}: {fmt(conv.best_so_far[k - 1])}" for k in marks)))])
    return ("<p>How each study reached its best: the trial that holds it, after how many trials it was "
            "first reached, and the best so far after 10, 20, 40 and all trials (∞: no feasible trial yet).</p>"
            + _table(["experiment", "controller", "best trial", "found after", "trials", "best so far"], rows,
                     tid="convergence", left_cols=(0, 1, 5)))


def _runs(d: dict) -> str:
    out = ['<h2 id="runs">6. Runs that exceeded a limit, diverged or failed</h2>']
    lim, fails = d.get("limits_exceeded", []), d["failures"]
    out.append(f'<p id="run-counts">{len(lim)} runs exceeded a limit (counted, marked); {len(fails)} diverged or '
               "failed (left out of every number).</p>")
    if lim:
        rows = [[_Raw(_e(f["study"])), _Raw(_e(f["controller"])), f["draw"], _status(f["status"]),
                 _Raw(_e(f["error"]))] for f in lim]
        out.append(_table(["study", "controller", "draw", "status", "limit"], rows, tid="limits_exceeded",
                          left_cols=(0, 1, 4)))
    if fails:
        rows = [[_Raw(_e(f["study"])), _Raw(_e(f["controller"])),
                 _Raw(_e(", ".join(f"{k} = {v}" for k, v in f["params"].items()))), _status(f["status"]),
                 _Raw(_e(f["error"]))] for f in fails]
        out.append(_table(["study", "controller", "parameters", "status", "error"], rows, tid="failures",
                          left_cols=(0, 1, 2, 4)))
    return "".join(out)


def _files(d: dict, scenario_files: list[str]) -> str:
    links = " · ".join(f'<a href="scenarios/{_e(n)}">{_e(n)}</a>' for n in scenario_files)
    return ('<h2 id="files">7. Files</h2><p><a href="results.json">results.json</a> holds every number of this '
            'page (its schema is in <code>armtrack.experiments.reproduce.RESULTS_SCHEMA_DOC</code>); wall times are '
            'in <a href="timings.json">timings.json</a>; the studies\' run stores are in <code>studies/</code> '
            '(re-running <code>armtrack reproduce</code> resumes them); <code>runs/*.csv</code> are the shown runs\' '
            'time series (every k-th sample). Each scenario below re-runs with '
            f'<code>armtrack simulate scenarios/NAME.toml --out DIR</code>:</p><p>{links}</p>')


def render(d: dict, figs: dict, scenario_files: list[str], plots: dict | None = None) -> str:
    """The page as a string (``figs``: stem -> caption of the figures in ``figures/``).

    ``plots`` (optional): stem -> HTML fragment of a figure's interactive version
    (:func:`armtrack.report.plotly_page.fragment`, without plotly.js, which the page then
    inlines once in its head), and ``"rectangle_animation"``, ``"load_change_animation"``."""
    mode = "quick (shortened) run" if d["quick"] else "full run"
    head = _table(["", "paper", "ours (median [range over draws])"],
                  [[_Raw(_e(a)), _Raw(_e(b)), _Raw(_e(c))] for a, b, c in _headline_rows(d)], tid="headline",
                  left_cols=(0,))
    body = [
        "<h1>Reproducing Liu (JVE 2023): trajectory planning and AFNNC control</h1>",
        f"<p>armtrack {_e(d['armtrack_version'])}, {mode}, seed {d['seed']}. The paper: "
        f"{_e(published.load()['paper'])}, doi:{_e(published.load()['doi'])}; its numbers come from the package's "
        "<code>experiments/published_values.toml</code>.</p>",
        '<h2 id="headline">The headline</h2>', head, _caveats(d),
        f'<p id="count"><b>{_e(_count_text(d))}.</b> Our extensions are listed apart and not counted.'
        + (' The control claims re-decided on the PUMA 560, the UR5 and the Panda: <a href="#arms">Beyond the '
           "paper: other arms</a> (not in this count).</p>" if d.get("arms") else "</p>"),
        _rules_text(d), _summary(d),
        _rectangle(d, figs, plots), _sensitivity(d, figs, plots), _friction(d, figs, plots), _load(d, figs, plots),
        arms_page.section(d),
        _gains_section(d),
        _runs(d), _files(d, scenario_files),
    ]
    if plots:
        from armtrack.report.plotly_page import head_html

        scripts = _NOSCRIPT + head_html()
    else:
        scripts = ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>armtrack reproduce: Liu (JVE 2023)</title><style>{_CSS}</style>{scripts}</head><body>"
            + "\n".join(body) + "</body></html>\n")


def write(folder, d: dict, figs: dict, scenario_files: list[str], plots: dict | None = None) -> Path:
    """Write ``folder/index.html`` (:func:`render`'s parameters)."""
    path = Path(folder) / "index.html"
    path.write_text(render(d, figs, scenario_files, plots), encoding="utf-8")
    return path


def headline_markdown(d: dict) -> str:
    """The headline numbers, ours beside the paper's, as a Markdown table (the CLI prints
    it; the README shows it)."""
    rows = _headline_rows(d) + [("the paper's claims", "—", _count_text(d))]
    lines = ["| | paper | ours (median [range over draws]) |", "|---|---|---|"]
    return "\n".join(lines + [f"| {a} | {b} | {c} |" for a, b, c in rows])
