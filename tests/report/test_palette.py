"""One palette: a planner or a controller has one colour in every figure, matplotlib's and plotly's."""

import re
from types import SimpleNamespace

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np

from armtrack.report import figures, interactive, paper, palette
from armtrack.sim.result import SimResult

LOAD_EVENTS = ({"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0},
               {"time_s": 17.0, "kind": "payload_mass_kg", "value": 2.0})
FRICTION_EVENTS = ({"time_s": 10.0, "kind": "friction_coefficient", "value": 1.0},)


def _run(controller, seed=0, events=LOAD_EVENTS, n=2, duration_s=20.0, dt=0.002):
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    q_ref = np.sin(np.outer(t, np.linspace(0.5, 1.0, n)))
    e = 1e-4 * rng.standard_normal((len(t), n)) * np.exp(-t)[:, None] + 1e-6 * rng.standard_normal((len(t), n))
    f = np.column_stack([np.where(t >= 5.0, 20.0, 10.0) + np.sin(t)] * n)
    z = np.zeros((len(t), n))
    return SimResult(t=t, q=q_ref + e, dq=z, q_ref=q_ref, dq_ref=z, ddq_ref=z, tau=100 * e, tau_command=100 * e,
                     saturated=z.astype(bool), f_true=f, f_hat=f - 1e-3 * rng.standard_normal(f.shape),
                     controller=controller, joint_names=tuple(f"j{i + 1}" for i in range(n)), events=events,
                     info={"plant_initial": {"payload_mass_kg": 2.0, "friction_coefficient": 0.75}})


def _reproduction():
    """A small Reproduction holding every run and curve the report's figures draw."""
    from armtrack import robots
    from armtrack.experiments.reproduce import CONTROLLERS, SENSITIVITY_ROWS, Reproduction
    from armtrack.planning import plan

    robot = robots.load("ur5")
    corners_cm = np.array([[40.0, -4.0, 40.1], [40.0, 25.0, 40.1], [10.0, 25.0, 40.1], [10.0, -4.0, 40.1]])
    q0 = robot.ik(corners_cm[0] / 100)
    waypoints = [q0] + [robot.ik(c / 100, q0=q0) for c in corners_cm[1:]] + [q0]
    methods = ("cubic", "quintic", "bspline5")
    plans = {m: plan([0.0, 1.0, 2.0, 3.0, 4.0], waypoints, m) for m in methods}
    tw, ts = np.linspace(2.0, 3.0, 50), np.linspace(0.0, 4.0, 40)
    curve = SimpleNamespace(joint1_t=tw, joint1_q=np.sin(tw), joint1_dq=np.cos(tw), joint1_ddq=-np.sin(tw),
                            max_cartesian_error_cm=0.03, dense_cartesian_error_cm=np.abs(np.sin(ts)) / 30,
                            cartesian_error_cm=np.abs(np.sin(ts)) / 30)
    rect = SimpleNamespace(methods={m: curve for m in methods}, dense_times=ts, sample_times=ts,
                           ideal_joint1_q=np.sin(tw), ideal_joint1_dq=np.cos(tw), corner_times=[1.0, 2.0, 3.0],
                           robot="ur5", base_frame="base_link", spacing_cm=1.0, corners_cm=corners_cm)
    series = {("friction_step", c): _run(c, seed=i, events=FRICTION_EVENTS) for i, c in enumerate(CONTROLLERS)}
    series.update({("load_change", c): _run(c, seed=i) for i, c in enumerate(("afnnc", "rbf"))})
    series.update({("sensitivity", row, k): _run("afnnc", seed=k) for row, _, _ in SENSITIVITY_ROWS for k in (1, 2, 3)})
    data = {"spacing_study": {"spacings_cm": [10.0, 1.0],
                              "max_cartesian_error_cm": {m: [1.0, 0.01] for m in methods}},
            "friction_step": {"events": list(FRICTION_EVENTS)}, "load_change": {"events": list(LOAD_EVENTS)}}
    return Reproduction(data=data, series=series, scenarios={},
                        rectangle_curves={"plans": plans, "figure_result": rect})


# every name a figure may show for an entity: its key and its label, longest first
_NAMES = sorted([(n, ("planner", k)) for k, lab in palette.PLANNER_LABELS.items() for n in (k, lab)]
                + [(n, ("controller", k)) for k, lab in palette.CONTROLLER_LABELS.items() for n in (k, lab)],
                key=lambda p: -len(p[0]))


def _entity(label: str):
    for name, entity in _NAMES:
        if re.search(rf"(?<![\w]){re.escape(name)}(?![\w])", label):
            return entity
    return None


def _collect(colors: dict, stem: str, label: str, color) -> None:
    entity = _entity(str(label))
    if entity is not None and color is not None:
        colors.setdefault(entity, set()).add((mcolors.to_hex(color), stem))


def test_every_figure_of_the_report_draws_a_planner_or_controller_in_one_colour(tmp_path, monkeypatch):
    from armtrack.report import reproduction

    drawn = []  # the figures as drawn, not written (their files are other tests' concern)
    monkeypatch.setattr(paper, "save", lambda fig, folder, stem: drawn.append((stem, fig)) or stem)
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.append((str(path), fig)) or path)
    rep = _reproduction()
    for fn, args in reproduction._figure_tasks(rep, tmp_path):
        fn(*args)
    colors = {}
    assert len(drawn) == len(paper.FIGURES)
    for stem, fig in drawn:
        for ax in fig.axes:
            for line in ax.get_lines():
                _collect(colors, "png:" + stem.rsplit("/", 1)[-1].removesuffix(".png"), line.get_label(),
                         line.get_color())
        plt.close(fig)
    plots = reproduction.interactive_figures(rep)
    assert {"rectangle_animation", "fig9_friction", "fig10_load"} <= set(plots)
    for stem, fig in plots.items():
        for trace in fig["data"]:
            _collect(colors, "html:" + stem, trace.get("name", ""), (trace.get("line") or {}).get("color"))
    for entity, table in (("planner", palette.PLANNER_COLORS), ("controller", palette.CONTROLLER_COLORS)):
        for name, expected in table.items():
            seen = colors.get((entity, name), set())
            assert {c for c, _ in seen} == {expected}, (entity, name, sorted(seen))
    # every planner is drawn by both libraries, every controller too
    for m in palette.PLANNER_COLORS:
        assert {"png:fig4_joint1", "png:fig5_cartesian_error", "png:spacing_study", "html:rectangle_animation"} \
            <= {s for _, s in colors[("planner", m)]}, m
    for c in palette.CONTROLLER_COLORS:
        assert {"png:fig9_friction", "html:fig9_friction"} <= {s for _, s in colors[("controller", c)]}, c
    for c in ("afnnc", "rbf"):
        assert {"png:fig10_load", "png:fig10_zoom", "html:fig10_load"} <= {s for _, s in colors[("controller", c)]}


def test_an_unknown_controller_has_one_colour_from_its_name_in_both_libraries(tmp_path, monkeypatch):
    drawn = []
    real = figures._save
    monkeypatch.setattr(figures, "_save", lambda fig, path: (drawn.append(fig), real(fig, path))[1])
    runs = {"pd_plus": _run("pd_plus"), "afnnc": _run("afnnc", seed=1)}
    figures.plot_comparison(runs, tmp_path / "c.png")
    mpl = {line.get_label(): mcolors.to_hex(line.get_color()) for line in drawn[0].axes[0].get_lines()
           if not line.get_label().startswith("_")}
    ply = {t["name"]: t["line"]["color"] for t in interactive.comparison_figure(runs)["data"]}
    assert mpl == ply
    assert mpl["afnnc"] == palette.CONTROLLER_COLORS["afnnc"]
    assert mpl["pd_plus"] == palette.controller_color("pd_plus")
    assert mpl["pd_plus"] not in palette.CONTROLLER_COLORS.values()
    # from the name alone: the same whatever else is drawn, on every run
    alone = interactive.comparison_figure({"pd_plus": runs["pd_plus"]})["data"][0]["line"]["color"]
    assert alone == mpl["pd_plus"]
    assert re.fullmatch(r"#[0-9a-f]{6}", alone)
    assert palette.controller_color("pd_plus") != palette.controller_color("pd_minus")
