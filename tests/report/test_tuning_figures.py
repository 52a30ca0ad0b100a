"""The tune figures: log-axis ticks few, inside the axis, readable at any box width; the slice
plot's title inside the figure for any number of parameters."""

import pytest

from armtrack.report.tuning import _log_ticks


@pytest.mark.parametrize("lo, hi", [(150.0, 330.0), (800.0, 3e5), (1e3, 1e7), (0.5, 3.0), (0.9, 1.1), (1e-3, 0.1)])
def test_a_log_axis_gets_two_to_four_ticks_inside_it(lo, hi):
    ticks = _log_ticks(lo, hi)
    assert 2 <= len(ticks) <= 4
    assert all(lo * 0.99 <= t <= hi * 1.01 for t in ticks) and ticks == sorted(set(ticks))


def test_round_values_are_preferred_where_the_axis_holds_them():
    assert _log_ticks(0.5, 3.0) == [0.5, 1.0, 2.0]
    assert _log_ticks(800.0, 3e5) == [1e3, 1e4, 1e5]
    # five 1-2-5 values but one decade: thinned round values, not three odd ones (0.00035, 0.0014)
    assert _log_ticks(1.9e-4, 9.3e-3) == [2e-4, 1e-3, 5e-3]


@pytest.mark.parametrize("n_params", [1, 2, 5])
def test_the_slice_figures_title_fits_inside_it_for_any_number_of_parameters(n_params):
    """Optuna sizes the slice plot by its parameters: a title on one line ran past both
    edges of a figure of two."""
    optuna = pytest.importorskip("optuna")
    from armtrack.report.tuning import slice_figure

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    dists = {f"gains.k{i}": optuna.distributions.FloatDistribution(1.0, 100.0, log=True) for i in range(n_params)}
    for _ in range(3):
        t = study.ask(dists)
        study.tell(t, sum(t.params.values()))
    fig = slice_figure(study, "pd")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    (title,) = [t for t in fig.texts if "objective against each parameter" in t.get_text()]
    box = title.get_window_extent(renderer)
    assert 0 <= box.x0 and box.x1 <= fig.bbox.x1 and box.y1 <= fig.bbox.y1
    assert "3 of 3 trials complete" in title.get_text()


def _study_with_long_ticks(optuna, n_params: int, pruned=(1,)):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    dists = {f"gains.k{i}": optuna.distributions.FloatDistribution(1.0, 100.0, log=True) for i in range(n_params)}
    for i in range(4):
        t = study.ask(dists)
        if i in pruned:
            study.tell(t, state=optuna.trial.TrialState.PRUNED)
        else:  # values near 8e-3 apart by 1e-5: tick labels as long as a real band's ("0.0086")
            study.tell(t, 8.2e-3 + 1e-5 * i)
    return study


@pytest.mark.parametrize("n_params", [1, 2, 5])
def test_every_label_of_the_slice_figure_is_inside_it_and_the_y_axis_names_the_objective(n_params):
    """With a real band's tick labels, Optuna's "Objective Value" was cut at the left edge."""
    optuna = pytest.importorskip("optuna")
    from armtrack.report.tuning import slice_figure

    fig = slice_figure(_study_with_long_ticks(optuna, n_params), "pd", objective="mean of band_rad")
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    plots = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    assert plots[0].get_ylabel() == "mean of band_rad"
    for a in fig.axes:  # what is drawn of each panel and of the colour bar: labels, ticks
        box = a.get_tightbbox(r)
        assert box.x0 >= 0 and box.x1 <= fig.bbox.x1 and box.y0 >= 0, (a.get_label(), a.get_xlabel(), box)
    (bar,) = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert all(a.get_position().x1 < bar.get_position().x0 for a in plots)  # beside the panels, not over one


def test_the_slice_figure_colours_a_trial_alike_in_every_panel_visibly_with_whole_trial_ticks():
    """Each panel had its own colour scale (one complete trial: white in one panel, blue in
    the next, on a colour bar from 0.9 to 1.1), and the first trial was white on grey."""
    optuna = pytest.importorskip("optuna")
    import numpy as np

    from armtrack.report.tuning import slice_figure

    for pruned in ((1,), (0, 2, 3)):  # three complete trials; one (trial 1)
        fig = slice_figure(_study_with_long_ticks(optuna, 2, pruned), "pd")
        fig.canvas.draw()
        plots = [a for a in fig.axes if a.get_label() != "<colorbar>"]
        colours = []
        for a in plots:
            (sc,) = [c for c in a.collections if c.get_array() is not None]
            colours.append(np.asarray(sc.get_facecolors()))
            assert np.asarray(sc.get_facecolors())[:, :3].min(axis=1).max() < 0.85  # not white on the grey
        assert all(np.array_equal(colours[0], c) for c in colours[1:])
        (bar,) = [a for a in fig.axes if a.get_label() == "<colorbar>"]
        ticks = [float(t) for t in bar.get_yticks() if bar.get_ylim()[0] <= t <= bar.get_ylim()[1]]
        assert ticks and all(t == int(t) for t in ticks)


def test_no_slice_figure_without_a_complete_trial():
    optuna = pytest.importorskip("optuna")
    from armtrack.report.tuning import slice_figure

    assert slice_figure(optuna.create_study(), "pd") is None


def test_the_convergence_shows_a_controller_whose_one_feasible_trial_is_the_last(monkeypatch, tmp_path):
    from armtrack.report import tuning

    figs = []
    monkeypatch.setattr(tuning, "_save", lambda fig, path: figs.append(fig) or path)
    summary = {"tune": "t", "objective": {"aggregate": "mean", "metric": "band_rad"}, "controllers": {
        "pd": {"convergence": [[1, 0, None], [2, 1, 8e-3]]},
        "ntsm": {"convergence": [[1, 0, 3e-4], [2, 1, 2e-4], [3, 2, 2e-4], [4, 3, 2e-4]]}}}
    tuning.plot_convergence(summary, tmp_path / "c.png")
    lines = {ln.get_label(): ln for ln in figs[0].axes[0].get_lines()}
    pd, ntsm = lines["pd"], lines["ntsm"]
    assert pd.get_marker() == "o" and list(pd.get_xdata()) == [2] and list(pd.get_ydata()) == [8e-3]
    assert list(ntsm.get_xdata()) == [1, 2, 3, 4] and list(ntsm.get_ydata()) == [3e-4, 2e-4, 2e-4, 2e-4]


def test_the_tune_figures_name_each_controller_they_cannot_show(monkeypatch, tmp_path):
    """A controller without a feasible trial had no line and no word in the convergence
    figure (as if it had not been tuned); one with too few complete trials, no panel of
    importances and no word either."""
    from armtrack.report import tuning

    figs = []
    monkeypatch.setattr(tuning, "_save", lambda fig, path: figs.append(fig) or path)
    summary = {"tune": "t", "objective": {"aggregate": "mean", "metric": "band_rad"}, "controllers": {
        **{c: {"convergence": [[1, 0, None], [2, 1, None]], "trials": {"complete": 0}}
           for c in ("afnnc", "rbf", "smc", "ctc")},
        "pd": {"convergence": [[1, 0, None], [2, 1, 8e-3]], "trials": {"complete": 1}},
        "ntsm": {"convergence": [[1, 0, 3e-4], [2, 1, 2e-4]], "trials": {"complete": 2},
                 "importances": {"gains.kd": 0.7, "gains.lam": 0.3}}}}
    tuning.plot_convergence(summary, tmp_path / "c.png")
    tuning.plot_importances(summary, tmp_path / "i.png")
    conv, imp = figs
    words = " ".join(t.get_text() for t in [*conv.texts, *(a.title for a in conv.axes)])
    assert "no feasible trial: afnnc" in words and "pd" not in words.split("no feasible trial")[1]
    words = " ".join(t.get_text() for t in [*imp.texts, *(a.title for a in imp.axes)])
    assert "too few complete trials" in words and "afnnc" in words and "pd" in words
    for fig in figs:  # and the titles saying so fit in their figures
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        for t in [*fig.texts, *(a.title for a in fig.axes)]:
            box = t.get_window_extent(r)
            assert box.x0 >= 0 and box.x1 <= fig.bbox.x1 and box.y1 <= fig.bbox.y1, t.get_text()
