"""Write a finished reproduction into a folder: figures, scenarios, results.json, index.html.

The folder's layout (``armtrack reproduce`` stages it in a temporary sibling and renames
it into place)::

    index.html          the report (self-contained; relative links only)
    results.json        every number of the report (schema: RESULTS_SCHEMA_DOC)
    figures/*.png|svg   the figures
    scenarios/*.toml    the resolved scenario of every run a table or figure shows
    runs/*.csv          the time series of the shared-gain runs (every k-th sample)
    studies/<name>/     the studies' run stores (written by the pipeline itself)

``timings.json`` (wall times, machine load) is written by the caller: it is the one file
that differs between two runs of the same inputs.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np

from armtrack.experiments import published
from armtrack.experiments.claims import FRICTION_STEP_S
from armtrack.experiments.reproduce import CONTROLLERS, SENSITIVITY_ROWS, Reproduction
from armtrack.report import arms_page, figures, html, paper

__all__ = ["write_report", "results_json", "interactive_figures", "CSV_MAX_SAMPLES", "RECTANGLE_ARM"]

#: A shown run's CSV holds at most about this many samples (every k-th): the full series
#: re-runs from its scenario file.
CSV_MAX_SAMPLES = 2000
#: The plan the arm follows in the rectangle's animation (the paper's recommended planner).
RECTANGLE_ARM = "bspline5"


def results_json(data: dict) -> str:
    """The canonical text of results.json (stable key order, no NaN)."""
    return json.dumps(data, indent=1, ensure_ascii=False, allow_nan=False) + "\n"


def _sens_runs(rep: Reproduction, row: str):
    labels = dict((r, lab) for r, _, lab in SENSITIVITY_ROWS)[row]
    return [(f"{k}: {labels[k - 1]}", rep.series.get(("sensitivity", row, k))) for k in (1, 2, 3)]


def _fig5(result, pc, path):
    return figures.plot_rectangle_cartesian_error(result, path, paper=pc)


def _figure_tasks(rep: Reproduction, figs_dir: Path) -> list:
    """(function, args) of every figure; independent, so they may run in parallel."""
    d = rep.data
    pc = published.rectangle()["max_cartesian_error_cm"]
    return [
        (figures.plot_rectangle_joint1, (rep.rectangle_curves["figure_result"], figs_dir / "fig4_joint1.png")),
        (_fig5, (rep.rectangle_curves["figure_result"], pc, figs_dir / "fig5_cartesian_error.png")),
        (paper.spacing_study, (d["spacing_study"], pc, figs_dir)),
        (paper.sensitivity_figure, ("fig6_w_init", [("Ŵ(0)", _sens_runs(rep, "w_init"))], figs_dir)),
        (paper.sensitivity_figure, ("fig7_c_init", [("c(0), κ(0)", _sens_runs(rep, "c_init"))], figs_dir)),
        (paper.sensitivity_figure, ("fig8_gamma", [("(a) Γ_w", _sens_runs(rep, "gamma_w")),
                                                   ("(b) Γ_c = Γ_κ", _sens_runs(rep, "gamma_c"))], figs_dir)),
        (paper.fig9_friction, ({c: rep.series.get(("friction_step", c)) for c in CONTROLLERS},
                               d["friction_step"]["events"], figs_dir)),
        (paper.fig10_load, ({c: rep.series.get(("load_change", c)) for c in ("afnnc", "rbf")},
                            d["load_change"]["events"], figs_dir)),
        (paper.fig10_zoom, ({c: rep.series.get(("load_change", c)) for c in ("afnnc", "rbf")},
                            d["load_change"]["events"], figs_dir)),
        *_arm_figure_tasks(rep, figs_dir),
    ]


def _arm_figure_tasks(rep: Reproduction, figs_dir: Path) -> list:
    """The other arms' figures (Fig. 9 and Fig. 10(b) on each), when the report has them."""
    arms = rep.data.get("arms")
    if not arms:
        return []
    out = []
    for arm, a in arms["arms"].items():
        who = arms_page.ROBOT_NAMES.get(arm, arm)
        runs = {exp: {c: rep.series.get(("arms", arm, exp, c)) for c in a[exp]["nominal"]}
                for exp in ("friction_step", "load_change")}
        out.append((partial(paper.arm_friction, stem=f"arm_{arm}_friction", robot=who,
                            gains=_gains_words(a["friction_step"])),
                    (runs["friction_step"], figs_dir)))
        out.append((partial(paper.arm_load, stem=f"arm_{arm}_load", robot=who, gains=_gains_words(a["load_change"])),
                    (runs["load_change"], figs_dir)))
    return out


def _gains_words(exp: dict) -> str:
    untuned = [f"{published.paper_name(c)} at the scenario's own: {why}" for c, why in exp["untuned"].items()]
    return "at its tuned gains" + (f" ({'; '.join(untuned)})" if untuned else "")


def _arm_animations(folder: Path, rep: Reproduction) -> None:
    """Each arm's load change (AFNNC, nominal plant) animated on its own page."""
    from armtrack import robots
    from armtrack.report.animation import animate_result

    arms = rep.data.get("arms")
    for arm, a in (arms or {}).get("arms", {}).items():
        res = rep.series.get(("arms", arm, "load_change", "afnnc"))
        if res is None or not len(res.t) or not a.get("animation"):
            continue
        path = folder / a["animation"]
        path.parent.mkdir(parents=True, exist_ok=True)
        animate_result(robots.load(arm), res, path,
                       title=f"Load change on the {arms_page.ROBOT_NAMES.get(arm, arm)} "
                             f"({arms_page.afnnc_gains_words(a['load_change'])}), the arm, its tool path and |e|(t)")


def write_report(folder, rep: Reproduction, executor=None) -> Path:
    """Write every file of the report except ``timings.json``; returns ``index.html``'s path.

    ``executor`` (a ``concurrent.futures`` executor), if given, draws the figures in parallel.
    """
    folder = Path(folder)
    figs_dir = folder / "figures"
    scen_dir = folder / "scenarios"
    figs_dir.mkdir(parents=True, exist_ok=True)
    scen_dir.mkdir(parents=True, exist_ok=True)
    tasks = _figure_tasks(rep, figs_dir)
    if executor is None:
        for fn, args in tasks:
            fn(*args)
    else:
        for fut in [executor.submit(fn, *args) for fn, args in tasks]:
            fut.result()
    _arm_animations(folder, rep)
    runs_dir = folder / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    for exp in ("friction_step", "load_change"):
        for c, r in rep.data[exp]["runs"].items():
            res = rep.series.get((exp, c))
            if r.get("csv") and res is not None:
                res.decimated(CSV_MAX_SAMPLES).to_csv(folder / r["csv"])
    names = []
    for stem in sorted(rep.scenarios):
        (scen_dir / f"{stem}.toml").write_text(rep.scenarios[stem], encoding="utf-8")
        names.append(f"{stem}.toml")
    (folder / "results.json").write_text(results_json(rep.data), encoding="utf-8")
    figs = dict(paper.FIGURES)
    for arm in (rep.data.get("arms") or {}).get("arms", {}):
        figs.update(arms_page.figure_stems(arm))
    return html.write(folder, rep.data, figs, names, plots=_plots(rep))


def _plots(rep: Reproduction) -> dict:
    """:func:`interactive_figures` as the page's HTML fragments (plotly.js left to the
    page's head), each at its layout's height, with ids that keep the page's bytes stable,
    each drawn when the reader nears it (a page of seven figures, two animated and one on a
    3-D scene, would otherwise draw them all before its load event)."""
    from armtrack.report.plotly_page import fragment

    return {stem: fragment(fig, div_id=f"plot-{stem}", height=f"{fig['layout'].get('height', 600)}px", lazy=True)
            for stem, fig in interactive_figures(rep).items()}


def interactive_figures(rep: Reproduction) -> dict:
    """The report's interactive figures, ``{stem: plotly figure dict}``: Fig. 6–8 (the
    sensitivity rows), Fig. 9, Fig. 10 (with the zoom after each jump), the load change
    animated on planar2 (``load_change_animation``, from AFNNC's run) and the rectangle
    animated on the UR5 (``rectangle_animation``: the arm follows :data:`RECTANGLE_ARM`'s
    plan, beside the other planners' tool paths and the ideal path). Embed them with
    :func:`armtrack.report.plotly_page.fragment`, ``include_plotlyjs=True`` for the first
    of the page only. Figures whose runs are missing are left out."""
    from armtrack import robots
    from armtrack.report import interactive
    from armtrack.report.animation import animation_figure, rectangle_figure
    from armtrack.report.series import event_marks

    d = rep.data
    out = {
        "fig6_w_init": interactive.sensitivity_figure([("Ŵ(0)", _sens_runs(rep, "w_init"))]),
        "fig7_c_init": interactive.sensitivity_figure([("c(0), κ(0)", _sens_runs(rep, "c_init"))]),
        "fig8_gamma": interactive.sensitivity_figure([("(a) Γ_w", _sens_runs(rep, "gamma_w")),
                                                      ("(b) Γ_c = Γ_κ", _sens_runs(rep, "gamma_c"))]),
        "fig9_friction": interactive.fig9_friction({c: rep.series.get(("friction_step", c)) for c in CONTROLLERS},
                                                   FRICTION_STEP_S),
    }
    load = {c: rep.series.get(("load_change", c)) for c in ("afnnc", "rbf")}
    times = [e["time_s"] for e in d["load_change"]["events"]]
    run = load.get("afnnc")
    labels = event_marks(run)[1] if run is not None and len(run.events) == len(times) else None
    out["fig10_load"] = interactive.fig10_load(load, times, labels=labels)
    if run is not None and len(run.t):
        events, marks = event_marks(run)
        out["load_change_animation"] = animation_figure(
            robots.load("planar2"), run.t, run.q, q_ref=run.q_ref, events=events, labels=marks,
            title="Load change on planar2 (AFNNC): the arm, its tool path and |e|(t)")
    plans = rep.rectangle_curves.get("plans")
    if plans:
        res = rep.rectangle_curves["figure_result"]
        out["rectangle_animation"] = rectangle_figure(
            robots.load(res.robot), plans, np.asarray(res.corners_cm) / 100.0, arm=RECTANGLE_ARM,
            title=f"The rectangle on the {res.robot}: the arm follows the {RECTANGLE_ARM} plan; "
                  "every planner's tool path and the ideal path")
    return {k: v for k, v in out.items() if v["data"]}
