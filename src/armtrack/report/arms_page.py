"""The report's section "Beyond the paper: other arms" (``armtrack reproduce --arms``).

One table, claim × arm (each cell: the verdict on that arm with the share of draws where the
claim holds and its confidence interval, on the max over joints and on every joint), the
count per arm, then per arm what was run, its two figures (Fig. 9 and Fig. 10(b) on that
arm), a link to the animated load change on its own page (the main page stays light), the
gains, and each claim's alternatives, numbers and evidence. The verdicts are our
extension: shown apart, never in the paper's count.
"""

from __future__ import annotations

from armtrack.experiments import claims as C
from armtrack.experiments.arm_claims import AXES, JOINT_READINGS, RECOVERY_THRESHOLDS_RAD
from armtrack.report.html_parts import Raw, badge, e, name, ours, static_figure, status_cell, table

__all__ = ["section", "figure_stems", "afnnc_gains_words", "ROBOT_NAMES"]

#: How the page names each arm.
ROBOT_NAMES = {"puma560": "PUMA 560", "ur5": "UR5", "panda": "Franka Emika Panda"}


def afnnc_gains_words(exp: dict) -> str:
    """How AFNNC's gains on one arm's experiment are said: tuned, or the scenario's own."""
    why = exp["untuned"].get("afnnc")
    return f"AFNNC at the scenario's own gains: {why}" if why else "AFNNC at its tuned gains"


def figure_stems(arm: str) -> dict:
    """``{stem: caption}`` of one arm's figures."""
    who = ROBOT_NAMES.get(arm, arm)
    return {f"arm_{arm}_friction": f"Fig. 9 on the {who}: |e| of every joint around the friction step, each "
                                   "controller at its tuned gains, nominal plant.",
            f"arm_{arm}_load": f"Fig. 10(b) on the {who}: F − F̂ of every joint through the load change, AFNNC and "
                               "RBF at their tuned gains, nominal plant."}


def _share(o: dict | None) -> str:
    if not o or o.get("share") is None:
        return "—"
    if o.get("low") is None:
        return f"{o['k']} of {o['n']}"
    return f"{o['k']}/{o['n']} [{o['low']:.2f}, {o['high']:.2f}]"


def _by_joints(dec: dict) -> dict:
    """The outcome under each joints reading, the claim's other axes at their defaults."""
    out = {}
    for o in dec["outcomes"]:
        alt = o["alternative"]
        if all(v == AXES[a][2] for a, v in alt.items() if a != "joints"):
            out[alt.get("joints", JOINT_READINGS[0])] = o
    return out


def _cell(c: dict) -> Raw:
    if c["decision"] is None:
        return Raw(f'{badge(c["verdict"])} <span title="{e(c["not_judged"])}">magnitude</span>')
    by = _by_joints(c["decision"])
    parts = [f'{e(j.split()[0])}: <span class="n">{e(_share(by.get(j)))}</span>' for j in JOINT_READINGS]
    nums = [f'<span class="n">{e(x["label"].split(" ")[0])} {e(C.fmt(x["ours"]))}'
            + (f' [{e(C.fmt(x["low"]))}, {e(C.fmt(x["high"]))}]' if x.get("low") is not None else "") + "</span>"
            for x in _first_metric(c["decision"]["numbers"])]
    return Raw(f'<a href="#arm-{e(c["arm"])}-{e(c["id"])}">{badge(c["verdict"])}</a><br>' + "<br>".join(parts)
               + (f'<br><small>{"<br>".join(nums)}</small>' if nums else ""))


def _first_metric(numbers: list) -> list:
    """The numbers of the claim's first metric (one per controller): the labels that share
    the first one's wording after the controller's name."""
    if not numbers:
        return []
    tail = numbers[0]["label"].split(" ", 1)[-1]
    return [x for x in numbers if x["label"].split(" ", 1)[-1] == tail]


def _table(d: dict) -> str:
    arms = d["arms"]["arms"]
    first = next(iter(arms.values()))
    rows = []
    for i, c in enumerate(first["claims"]):
        row = [Raw(f'<a href="#claim-{e(c["id"])}">{e(c["id"])}</a>'
                   + (" (ours)" if c["kind"] == C.EXTENSION else "")),
               Raw(badge(c["planar2_verdict"]) if c["planar2_verdict"] else "—")]
        for arm, a in arms.items():
            row.append(_cell({**a["claims"][i], "arm": arm}))
        rows.append(row)
    head = ["claim", "planar2 (the paper's arm)"] + [ROBOT_NAMES.get(a, a) for a in arms]
    return table(head, rows, tid="arms_claims", left_cols=tuple(range(len(head))))


def _count(d: dict) -> str:
    parts = []
    for arm, cnt in d["arms"]["count"].items():
        judged = cnt["n"] - cnt[C.NOT_JUDGED]
        parts.append(f"{ROBOT_NAMES.get(arm, arm)}: of {judged} judged claims of the paper {cnt[C.CONFIRMED]} "
                     f"confirmed, {cnt[C.NOT_CONFIRMED]} not confirmed, {cnt[C.INCONCLUSIVE]} inconclusive "
                     f"({cnt[C.NOT_JUDGED]} magnitude claims not judged)")
    return "; ".join(parts)


def _gains(arm: str, a: dict, meta: dict) -> str:
    rows = []
    for exp in ("friction_step", "load_change"):
        x = a[exp]
        obj = (((meta.get("arms") or {}).get(arm) or {}).get("objectives") or {}).get(exp) or {}
        edge = obj.get("on_edge") or {}
        for c, r in x["nominal"].items():
            g = x["gains"].get(c)
            gtxt = ", ".join(f"{k.split('.', 1)[1]} = {C.fmt(v)}" for k, v in g.items()) if g else \
                f"the scenario's own gains: {x['untuned'].get(c, 'not tuned')}"
            st = x["status"].get(c)
            counts = (", ".join(f"{k.replace('_', ' ')} {v}" for k, v in st.items() if v) if st else "—")
            rows.append([Raw(e(exp.replace("_", " "))), Raw(e(name(c))), Raw(e(gtxt)),
                         Raw(e(", ".join(edge.get(c, [])) or "—")), status_cell(r["status"], r.get("error", "")),
                         Raw(e(counts)),
                         Raw(f'<a href="{e(r["scenario"])}">toml</a>' if r.get("scenario") else "")])
    return table(["experiment", "controller", "tuned gains", "on the edge of its box", "nominal run",
                  "draws", "file"], rows, tid=f"arm_gains_{arm}", left_cols=(0, 1, 2, 3, 5))


def _claim(arm: str, c: dict) -> str:
    out = [f'<div class="claim" id="arm-{e(arm)}-{e(c["id"])}" data-claim="{e(c["id"])}" data-arm="{e(arm)}">',
           f'{badge(c["verdict"])} <b>{e(c["id"])}</b> (Sec. {e(c["section"])}; on planar2: '
           f'{badge(c["planar2_verdict"]) if c["planar2_verdict"] else "—"})']
    if c["decision"] is None:
        out.append(f'<div class="rule"><b>Not judged:</b> {e(c["not_judged"])}.</div></div>')
        return "".join(out)
    dec = c["decision"]
    out.append(f'<div class="rule"><b>Rule:</b> {e(c["rule"])} <i>Decided over {e(dec["basis"])}.</i></div>')
    if dec["flips"]:
        out.append(f'<div class="flips"><b>Flips:</b> {e(dec["flips"])}</div>')
    rows = [[Raw(e(o["label"])), Raw(f'<span class="n">{e(_share(o))}</span> {e(o["reading"] or "")}')]
            for o in dec["outcomes"]]
    out.append(table(["alternative", f"holds in [{100 * C.CONFIDENCE_LEVEL:g} % interval of the share]"], rows,
                     tid=f"arm-alternatives-{arm}-{c['id']}"))
    if dec["numbers"]:
        rows = [[Raw(e(x["label"])), ours(x)] for x in dec["numbers"]]
        out.append(table(["number (" + e(dec["numbers_under"]) + ")",
                          "ours: median (95 % interval of the median) [range over draws]"], rows,
                         tid=f"arm-numbers-{arm}-{c['id']}"))
    for ev in c["evidence"]:
        out.append(f'<div class="evidence"><b>Evidence:</b> {e(ev)}</div>')
    out.append("</div>")
    return "".join(out)


def _arm(arm: str, a: dict, d: dict) -> str:
    who = ROBOT_NAMES.get(arm, arm)
    fr, ld = a["friction_step"], a["load_change"]
    out = [f'<h3 id="arm-{e(arm)}">{e(who)} ({a["n_joints"]} joints, rated payload {a["rated_payload_kg"]:g} kg)</h3>',
           f'<p><b>What was run.</b> <code>{e(fr["scenario"])}</code> and <code>{e(ld["scenario"])}</code> '
           "(re-run any of them with <code>armtrack simulate</code>; each row's resolved scenario is linked in the "
           "table below, and <code>scenarios/arms_*_draw0.toml</code> is each controller's first draw).</p>"]
    for stem, cap in figure_stems(arm).items():
        out.append(static_figure(stem, cap))
    if a.get("animation"):
        out.append(f'<p><a href="{e(a["animation"])}">The load change animated on the {e(who)}</a> '
                   f"({e(afnnc_gains_words(ld))}, nominal plant; its own page).</p>")
    out.append(_gains(arm, a, d["tuned"]["meta"]))
    out.extend(_claim(arm, c) for c in a["claims"])
    return "".join(out)


def section(d: dict) -> str:
    """The section's HTML, or a pointer to ``--arms`` when the report has none."""
    head = '<h2 id="arms">Beyond the paper: other arms</h2>'
    s = d.get("arms")
    if not s:
        return (head + "<p>Not run: <code>armtrack reproduce --arms</code> adds the paper's control claims re-decided "
                "on the PUMA 560, the UR5 and the Panda, each controller at its own tuned gains.</p>")
    thr = ", ".join(C.tag(t) for t in RECOVERY_THRESHOLDS_RAD)
    out = [head, '<p class="note">Our extension: the paper judges its AFNNC on one 2-DoF arm. These verdicts are '
           "shown apart and are not in the paper's count.</p>",
           f"<p><b>What was run.</b> On each arm the paper's friction step (every joint's Coulomb and viscous "
           "friction scaled by k_f 0.75 → 1.0 at 10 s) and load change (a payload step within the arm's rated "
           "payload at 5 s and back at 17 s); the reference is 5-B through 12 waypoints every 2 s inside the arm's "
           f"limits. Each controller runs at its own tuned gains (<code>{e(s['tuned_source'])}</code>, "
           "<code>[arms]</code>; the tune files <code>examples/tune_&lt;arm&gt;_&lt;experiment&gt;.toml</code>, "
           "the same rules as planar2's at a smaller budget). The paper's four run over the same "
           f"{s['draws']} seeded draws as planar2's (seed {s['seed']}), and each claim is decided by the same share "
           f"rule and confidence ({_rule()}). An order claim is read on the max over joints and on every joint (it "
           "must hold on each), as two alternatives; a claim that gives a number of the paper's 2-DoF arm is not "
           "judged. Two of planar2's settings are magnitudes of its arm and get arm-sized alternatives: the "
           f"recovery thresholds after the friction step ({thr} rad) and the band of the approximation's response "
           f"time ({', '.join(f'±{b:g}' for b in AXES['approx_band_nm'][1])} N·m).</p>"]
    if s["quick"]:
        out.append(f'<p class="note" id="arms-quick"><b>A shortened section (--quick):</b> {s["draws"]} draws per '
                   "controller, too few for the share's interval to reach the confirming share: no claim can be "
                   "confirmed or rejected here. Run <code>armtrack reproduce --arms</code> for the verdicts.</p>")
    out.append(f'<p id="arms-count"><b>{e(_count(d))}.</b></p>')
    out.append(_table(d))
    out.append("<p>Each cell: the verdict on that arm; below it, the draws where the claim holds and the "
               f"{100 * C.CONFIDENCE_LEVEL:g} % interval of the share, on the max over joints and on every joint (the "
               "claim's other alternatives at their defaults; every alternative is in the arm's claim below); then "
               "the claim's first number for each controller it compares, max over joints: the median over the "
               "draws [2.5–97.5 % range] (all its numbers are in the arm's claim below).</p>")
    for arm, a in s["arms"].items():
        out.append(_arm(arm, a, d))
    return "".join(out)


def _rule() -> str:
    return (f"confirmed when the {100 * C.CONFIDENCE_LEVEL:g} % interval of the share lies above "
            f"{C.SHARE_CONFIRMED:g} under every alternative, not confirmed when it lies below {C.SHARE_REJECTED:g} "
            "under every one, inconclusive otherwise")

