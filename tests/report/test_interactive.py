"""Interactive figures (plotly dicts): what they draw, their zooms, plotly.js once per page."""

import base64

import numpy as np
import pytest

from armtrack.report import interactive
from armtrack.report.plotly_page import fragment, page, plotly_js_count
from armtrack.sim.result import SimResult

EVENTS = ({"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0},
          {"time_s": 17.0, "kind": "payload_mass_kg", "value": 2.0})


def _decode(d):
    return np.frombuffer(base64.b64decode(d["bdata"]), "<" + d["dtype"])


def _run(n=2, duration_s=22.0, dt=0.001, seed=0, controller="afnnc", events=EVENTS):
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    q_ref = np.sin(np.outer(t, np.linspace(0.5, 1.0, n)))
    e = 1e-4 * rng.standard_normal((len(t), n)) * np.exp(-t)[:, None] + 1e-6 * rng.standard_normal((len(t), n))
    f = np.column_stack([np.where(t >= 5.0, 20.0, 10.0) + np.sin(t)] * n)
    f_hat = f - np.exp(-np.mod(t - 5.0, 12.0) / 0.03)[:, None]
    z = np.zeros((len(t), n))
    return SimResult(t=t, q=q_ref + e, dq=z, q_ref=q_ref, dq_ref=z, ddq_ref=z, tau=100 * e, tau_command=100 * e,
                     saturated=z.astype(bool), f_true=f, f_hat=f_hat, controller=controller,
                     joint_names=tuple(f"j{i + 1}" for i in range(n)), events=events,
                     info={"plant_initial": {"payload_mass_kg": 2.0}})


def test_tracking_figure_draws_every_joint_and_labels_the_events():
    r = _run(n=3)
    fig = interactive.tracking_figure(r, scenario="demo")
    names = [d["name"] for d in fig["data"]]
    assert names == ["|e1| j1", "τ1 j1", "|e2| j2", "τ2 j2", "|e3| j3", "τ3 j3"]
    for j in range(3):
        y = _decode(fig["data"][2 * j]["y"])
        assert len(y) <= 4000 and y.max() == np.float32(np.abs(r.e[:, j]).max())
    assert fig["layout"]["yaxis"]["type"] == "log"
    texts = [a["text"] for a in fig["layout"]["annotations"]]
    assert texts == ["payload 2→3 kg", "payload 3→2 kg"] * 2  # labelled on the top row's two panels
    assert len(fig["layout"]["shapes"]) == 2 * 6  # a line at each event on every panel


def test_comparison_figure_has_one_legend_entry_per_controller():
    runs = {c: _run(n=4, seed=i, controller=c) for i, c in enumerate(("afnnc", "rbf", "pd"))}
    fig = interactive.comparison_figure(runs, scenario="demo")
    shown = [d["name"] for d in fig["data"] if d["showlegend"]]
    assert shown == ["afnnc", "rbf", "pd"]
    assert len(fig["data"]) == 3 * 4
    assert {d["yaxis"] for d in fig["data"]} == {"y", "y2", "y3", "y4"}


def test_fig10_zooms_on_every_sample_after_each_jump():
    runs = {"afnnc": _run(), "rbf": _run(seed=1, controller="rbf")}
    fig = interactive.fig10_load(runs, [5.0, 17.0], labels=["payload 2→3 kg", "payload 3→2 kg"])
    r = runs["afnnc"]
    for k, te in enumerate((5.0, 17.0)):
        for j in range(2):
            ax = f"x{5 + 2 * k + j}"
            assert fig["layout"][f"xaxis{5 + 2 * k + j}"]["range"] == [te - 0.025, te + 0.5]
            zoom = [d for d in fig["data"] if d["xaxis"] == ax and d["name"] == "F̂ AFNNC"]
            w = (r.t >= te - 0.025) & (r.t <= te + 0.5)
            assert len(zoom) == 1
            assert np.array_equal(_decode(zoom[0]["y"]), r.f_hat[w, j].astype(np.float32))  # not decimated
    assert "±2 N·m" in fig["layout"]["title"]["text"]


def test_fig9_and_sensitivity_skip_missing_runs():
    runs = {"afnnc": _run(), "rbf": None}
    fig9 = interactive.fig9_friction(runs, 10.0)
    assert {d["name"] for d in fig9["data"]} == {"AFNNC"}
    assert _decode(fig9["data"][0]["x"]).min() >= 9.0  # from a second before the step
    fs = interactive.sensitivity_figure([("Ŵ(0)", [("D", _run()), ("E", None)]), ("Γ_w", [("a", _run(seed=2))])])
    assert [d["name"] for d in fs["data"]] == ["D", "D", "a", "a"]


def test_a_page_of_several_figures_holds_plotly_js_once(tmp_path):
    figs = [interactive.fig9_friction({"afnnc": _run()}, 10.0), interactive.tracking_figure(_run())]
    text = page(figs, title="two")
    assert plotly_js_count(text) == 1
    assert text.count('class="plotly-graph-div"') == 2
    assert plotly_js_count(fragment(figs[0])) == 0
    out = interactive.tracking_page(_run(), tmp_path / "tracking.html")
    assert plotly_js_count(out.read_text(encoding="utf-8")) == 1
    assert out.stat().st_size <= 6e6


@pytest.mark.parametrize("bad", [{}, {"afnnc": None}])
def test_fig10_without_runs_is_an_empty_figure(bad):
    fig = interactive.fig10_load(bad, [5.0])
    assert fig["data"] == []


def test_the_reproductions_interactive_figures_come_from_its_runs():
    from armtrack.experiments.reproduce import Reproduction
    from armtrack.report.reproduction import interactive_figures

    series = {("load_change", "afnnc"): _run(), ("load_change", "rbf"): _run(seed=1, controller="rbf"),
              ("friction_step", "afnnc"): _run(events=({"time_s": 10.0, "kind": "friction_coefficient", "value": 1.0},)),
              ("sensitivity", "w_init", 1): _run(seed=3)}
    rep = Reproduction(data={"load_change": {"events": list(EVENTS)}}, series=series, scenarios={},
                       rectangle_curves={})
    figs = interactive_figures(rep)
    assert set(figs) == {"fig6_w_init", "fig9_friction", "fig10_load", "load_change_animation"}  # others have no runs
    notes = [a["text"] for a in figs["fig10_load"]["layout"]["annotations"]]
    assert "payload 2→3 kg" in notes and "payload 3→2 kg" in notes
    assert len(figs["load_change_animation"]["frames"]) == 667
    text = page(list(figs.values()), title="report")
    assert plotly_js_count(text) == 1


def test_the_reproductions_rectangle_is_animated_from_its_plans():
    from types import SimpleNamespace

    from armtrack import robots
    from armtrack.experiments.reproduce import Reproduction
    from armtrack.planning import plan
    from armtrack.report.reproduction import RECTANGLE_ARM, interactive_figures

    robot = robots.load("ur5")
    corners_cm = np.array([[40.0, -4.0, 40.1], [40.0, 25.0, 40.1], [10.0, 25.0, 40.1], [10.0, -4.0, 40.1]])
    q0 = robot.ik(corners_cm[0] / 100)
    waypoints = [q0] + [robot.ik(c / 100, q0=q0) for c in corners_cm[1:]] + [q0]
    plans = {m: plan([0.0, 1.0, 2.0, 3.0, 4.0], waypoints, m) for m in ("cubic", "quintic", "bspline5")}
    rep = Reproduction(data={"load_change": {"events": []}}, series={}, scenarios={},
                       rectangle_curves={"plans": plans,
                                         "figure_result": SimpleNamespace(robot="ur5", corners_cm=corners_cm)})
    fig = interactive_figures(rep)["rectangle_animation"]
    names = [d.get("name") for d in fig["data"]]
    assert {f"{RECTANGLE_ARM} tool path (the arm's)", "ideal path", "cubic tool path", "quintic tool path"} <= set(names)
    ideal = fig["data"][names.index("ideal path")]
    assert np.array_equal(_decode(ideal["z"]), np.full(5, 0.401))  # the corners in metres, the path closed
    # the arm is drawn from its plan: at the start, its tool is FK of that plan at t = 0
    tool = fig["data"][names.index("tool point")]
    assert np.allclose([_decode(tool[k])[0] for k in "xyz"], robot.tool_position(plans[RECTANGLE_ARM](0.0)),
                       atol=1e-12)


def test_the_papers_figures_draw_a_long_run_at_one_bin_per_pixel_column_and_keep_its_spikes():
    spiky = _run(duration_s=22.0, dt=0.0005)  # 44 001 samples
    k = 30_001  # one sample at 15.0005 s: a spike in |e1| and in F − F̂
    spiky.q[k, 0] += 0.5
    spiky.f_hat[k, 1] = spiky.f_true[k, 1] + 40.0
    peak = np.float32(np.abs(spiky.e[:, 0]).max())
    assert abs(peak - 0.5) < 1e-3
    fig9 = interactive.fig9_friction({"afnnc": spiky}, 10.0)
    fig10 = interactive.fig10_load({"afnnc": spiky}, [5.0, 17.0])
    sens = interactive.sensitivity_figure([("row", [("1", spiky)])])
    for fig in (fig9, fig10, sens):
        for tr in fig["data"]:
            lo, hi = fig["layout"]["xaxis" + tr["xaxis"][1:]]["domain"]
            x = _decode(tr["x"])
            if x[0] < 5.0 - 0.05:  # a whole-run curve (not the zoom on one jump's every sample)
                assert len(x) <= 2 * (np.ceil(interactive.PLOT_WIDTH_PX * (hi - lo)) + 1), tr["name"]
    e1 = _decode(fig9["data"][0]["y"])
    assert e1.max() == peak
    assert _decode(sens["data"][0]["y"]).max() == peak
    err2 = next(tr for tr in fig10["data"] if tr["name"].startswith("F − F̂") and tr["yaxis"] == "y4")
    assert _decode(err2["y"]).min() == np.float32(spiky.f_true[k, 1] - spiky.f_hat[k, 1])  # about −40 N·m


def test_a_lazy_fragment_is_drawn_by_the_heads_armtrackplot_and_cannot_end_its_script():
    from armtrack.report.plotly_page import head_html

    fig = interactive.fig9_friction({"afnnc": _run()}, 10.0)
    fig["data"][0]["name"] = "</script><b>x</b>"
    text = fragment(fig, div_id="plot-fig9", height="620px", lazy=True)
    assert plotly_js_count(text) == 0
    assert text.startswith('<div id="plot-fig9" class="plotly-graph-div" style="height:620px; width:100%;"></div>')
    assert text.count("<script>") == 1 and text.count("</script>") == 1 and "<b>" not in text
    assert 'armtrackPlot("plot-fig9", ' in text
    assert "function armtrackPlot(" in head_html()
    assert fragment(fig, div_id="plot-fig9", height="620px", lazy=True) == text  # byte-stable
    with pytest.raises(ValueError, match="div_id"):
        fragment(fig, lazy=True)
