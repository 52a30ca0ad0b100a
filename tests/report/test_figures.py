"""Figures: |e| on log axes per joint, labelled events, titles naming the scenario,
envelopes that keep every peak, Fig. 4's ideal, Fig. 5's dense grid with its samples."""

import numpy as np
import pytest

from armtrack import control, robots
from armtrack.planning import plan
from armtrack.report import figures as F
from armtrack.scenario import default_plant
from armtrack.sim import Event, SimOptions, simulate

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def captured(monkeypatch):
    """The figures each plot function saves (still open), besides writing the PNG."""
    figs, paths = [], []

    def keep(fig, path):
        figs.append(fig)
        paths.append(path)
        fig.savefig(path, **F._SAVE)
        return path

    monkeypatch.setattr(F, "_save", keep)
    yield figs
    # every figure a test drew was written as a PNG
    assert len(paths) == len(figs)
    for p in paths:
        with open(p, "rb") as fh:
            assert fh.read(8) == PNG, p


@pytest.fixture(scope="module")
def planar2_run():
    r = robots.load("planar2")
    q = np.array([[0, 0], [0.6, -0.4], [0.2, 0.5]])
    ref = plan([0.0, 2.0, 4.0], q, "bspline5")
    ev = [Event(0.2, "payload_mass_kg", 3.0), Event(0.3, "disturbance_step_nm", [3.0, -2.0])]
    return simulate(r, ref, control.make("ctc", 2), plant=default_plant("planar2", 2), events=ev,
                    q0=[0.05, -0.05], options=SimOptions(duration_s=0.4))


def test_event_labels_say_what_changed():
    ev = [{"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0},
          {"time_s": 17.0, "kind": "payload_mass_kg", "value": 2.0},
          {"time_s": 8.0, "kind": "disturbance_step_nm", "value": [3.0, -2.0]},
          {"time_s": 9.0, "kind": "coulomb_scale", "value": 0.5},
          {"time_s": 10.0, "kind": "friction_coefficient", "value": 1.0}]
    init = {"payload_mass_kg": 2.0, "disturbance_step_nm": [0.0, 0.0], "coulomb_scale": 1.0,
            "friction_coefficient": 0.75}
    assert F.event_labels(ev, init) == ["payload 2→3 kg", "step d (0, 0)→(3, -2) N·m", "Coulomb ×1→0.5",
                                        "friction k_f 0.75→1", "payload 3→2 kg"]
    assert F.event_labels(ev[:1]) == ["payload →3 kg"]  # without the initial state


def test_envelope_keeps_every_bins_peak_and_bounds_the_points():
    rng = np.random.default_rng(0)
    t = np.arange(100_003) * 1e-3
    y = rng.random((len(t), 2))
    y[54_321, 1] = 7.0
    tb, yb = F.envelope_max(t, y)
    assert len(tb) <= F.MAX_POINTS + 1 and yb.shape == (len(tb), 2)
    b = int(np.ceil(len(t) / F.MAX_POINTS))
    np.testing.assert_array_equal(yb[:-1], y[: (len(tb) - 1) * b].reshape(-1, b, 2).max(axis=1))
    assert yb[:, 1].max() == 7.0 and tb[54_321 // b] <= t[54_321] < tb[54_321 // b + 1]
    tm, ym = F.envelope_min_max(t, y[:, :1])
    assert ym.min() == y[:, 0].min() and ym.max() == y[:, 0].max()
    short_t, short_y = F.envelope_max(t[:100], y[:100])
    assert short_y is y[:100] or np.array_equal(short_y, y[:100])


def test_tracking_figure_log_error_per_joint_events_and_title(planar2_run, captured, tmp_path):
    path = F.plot_tracking(planar2_run, tmp_path / "t.png", scenario="my scenario")
    assert path.read_bytes()[:8] == PNG
    fig = captured[-1]
    axes = fig.axes
    assert len(axes) == 4  # 2 joints × (|e|, τ)
    err_axes = axes[0::2]
    assert all(ax.get_yscale() == "log" for ax in err_axes)
    assert [ax.get_ylabel() for ax in err_axes] == ["|e1| [rad]", "|e2| [rad]"]
    # |e| drawn is |q − q_d| (short run: not decimated), start offset and the small error both visible
    y = err_axes[0].lines[0].get_ydata()
    np.testing.assert_allclose(y, np.maximum(np.abs(planar2_run.e[:, 0]), F.E_FLOOR_RAD))
    lo, hi = err_axes[0].get_ylim()
    assert lo < np.abs(planar2_run.e[-1, 0]) and hi >= 0.05
    texts = [t.get_text().strip() for ax in axes for t in ax.texts]
    assert "payload 2→3 kg" in texts and "step d (0, 0)→(3, -2) N·m" in texts
    assert fig._suptitle.get_text().startswith("my scenario: ctc")


def _assert_laid_out(fig):
    """Nothing clipped, nothing overlapping: every panel (with its tick labels, axis labels
    and titles) inside the figure, no two panels' extents, the title or a legend overlap."""
    r = fig.canvas.get_renderer()
    boxes = [ax.get_tightbbox(r) for ax in fig.axes if ax.get_visible()]
    for b in boxes:
        assert fig.bbox.x0 <= b.x0 and b.x1 <= fig.bbox.x1 and fig.bbox.y0 <= b.y0 and b.y1 <= fig.bbox.y1
    above = [fig._suptitle.get_window_extent(r)] + [lg.get_window_extent(r) for lg in fig.legends]
    for i, b in enumerate(boxes):
        assert not any(b.overlaps(c) for c in boxes[i + 1:] + above)


def test_log_axes_label_powers_of_ten_in_plain_text(planar2_run, captured, tmp_path):
    fmt = F._PowerOfTen()
    assert [fmt._num_to_string(x, 1e-9, 1.0) for x in (1e-5, 1.0, 100.0, 2e-5, 3e7)] == \
        ["10⁻⁵", "10⁰", "10²", "2×10⁻⁵", "3×10⁷"]
    F.plot_tracking(planar2_run, tmp_path / "t.png", scenario="my scenario")
    fig = captured[-1]
    fig.canvas.draw()
    labels = [t.get_text() for ax in fig.axes[0::2] for t in ax.get_yticklabels() if t.get_text()]
    assert labels and all(t.startswith(("10", "2×", "5×")) and "$" not in t for t in labels)
    assert not any("$" in t.get_text() for ax in fig.axes for t in ax.texts + ax.get_yticklabels() + ax.get_xticklabels())


def test_figures_are_laid_out_without_clipping_or_overlap(planar2_run, captured, tmp_path):
    F.plot_tracking(planar2_run, tmp_path / "t.png", scenario="a long scenario name for a title")
    _assert_laid_out(captured[-1])
    r = robots.load("puma560")
    q_a = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0])
    ref = plan([0.0, 1.0], np.stack([q_a, q_a + 0.2]), "quintic")
    run = simulate(r, ref, control.make("pd", 6), options=SimOptions(duration_s=0.05))
    for plot in (F.plot_tracking, F.plot_comparison):
        arg = run if plot is F.plot_tracking else {"pd": run, "pd again": run}
        plot(arg, tmp_path / "p.png", scenario="puma")
        _assert_laid_out(captured[-1])
    F.plot_comparison({"ctc": planar2_run, "ctc again": planar2_run}, tmp_path / "c.png", scenario="planar2")
    _assert_laid_out(captured[-1])


def test_comparison_figure_six_joints_in_a_grid_log_axes_no_symlog(captured, tmp_path):
    r = robots.load("puma560")
    q_a = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0])
    ref = plan([0.0, 1.0], np.stack([q_a, q_a + 0.2]), "quintic")
    kw = dict(options=SimOptions(duration_s=0.1), events=[Event(0.05, "payload_mass_kg", 1.0)])
    runs = {name: simulate(r, ref, control.make(name, 6, kd=[20, 20, 20, 0.01, 0.01, 0.01], lam=10.0), **kw)
            for name in ("smc", "pd")}
    F.plot_comparison(runs, tmp_path / "c.png", scenario="puma short")
    fig = captured[-1]
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 6
    rows = sorted({round(ax.get_position().y0, 3) for ax in panels})
    cols = sorted({round(ax.get_position().x0, 3) for ax in panels})
    assert (len(rows), len(cols)) == (3, 2)
    assert all(ax.get_yscale() == "log" for ax in panels)
    assert all(len(ax.lines) >= 2 for ax in panels)
    assert "puma560" not in fig._suptitle.get_text() and fig._suptitle.get_text().startswith("puma short:")
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["smc", "pd"] or \
        all(t.get_text().split()[0] in ("smc", "pd") for t in fig.legends[0].get_texts())
    assert any("payload 0→1 kg" in t.get_text() for ax in panels for t in ax.texts)


@pytest.fixture(scope="module")
def rect():
    from armtrack.experiments import rectangle

    return rectangle.run(robots.load("ur5"), spacing_cm=10.0, ik_grid_cm=0.5, n_dense=801)


def test_fig5_dense_grid_matches_forward_kinematics_and_marks_samples_and_corners(rect, captured, tmp_path):
    from armtrack.experiments.rectangle import CORNERS_CM

    ur5 = robots.load("ur5")
    # the dense error, checked independently at a few instants: |FK(q_plan(t)) − p(t)|
    corners = np.vstack([CORNERS_CM, CORNERS_CM[:1]]) / 100.0
    for m, r in rect.methods.items():
        for i in (0, 137, 400, len(rect.dense_times) - 1):
            t = rect.dense_times[i]
            s = (t - rect.t_start_s) / rect.edge_s
            k = min(int(np.floor(s)), 3)
            p = corners[k] + (s - k) * (corners[k + 1] - corners[k])
            expect = 100 * np.linalg.norm(ur5.tool_position(r.trajectory(t)) - p)
            assert r.dense_cartesian_error_cm[i] == pytest.approx(expect, abs=1e-9)
        # the dense curve passes through the samples, and so reaches their maximum or more
        at = np.searchsorted(rect.dense_times, rect.sample_times)
        np.testing.assert_allclose(rect.dense_times[at], rect.sample_times, rtol=0, atol=0)
        np.testing.assert_allclose(r.dense_cartesian_error_cm[at], r.cartesian_error_cm, rtol=0, atol=1e-12)
        assert r.dense_cartesian_error_cm.max() >= r.max_cartesian_error_cm
    np.testing.assert_allclose(rect.corner_times, rect.t_start_s + rect.edge_s * np.arange(5))
    assert set(np.round(rect.corner_times, 12)) <= set(np.round(rect.dense_times, 12))
    F.plot_rectangle_cartesian_error(rect, tmp_path / "f5.png")
    ax = captured[-1].axes[0]
    markers = [ln for ln in ax.lines if ln.get_marker() == "o" and len(ln.get_xdata()) == 200]
    dense = [ln for ln in ax.lines if len(ln.get_xdata()) == len(rect.dense_times)]
    assert len(markers) == len(rect.methods) == len(dense)
    assert sorted(t.get_text().strip() for t in ax.texts) == ["p1", "p1", "p2", "p3", "p4"]
    # the paper's maxima, when given, are labelled lines (armtrack reproduce draws Fig. 5 here too)
    pc = {"cubic": 0.037, "quintic": 0.028, "bspline5": 0.026}
    F.plot_rectangle_cartesian_error(rect, tmp_path / "f5p.png", paper=pc)
    ax = captured[-1].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert [lab for lab in labels if lab.startswith("paper")] == [
        "paper's max, cubic: 0.037 cm", "paper's max, quintic: 0.028 cm", "paper's max, quintic B-spline (5-B): 0.026 cm"]
    assert ax.get_ylim()[0] == 0 and {
        ln.get_linestyle() for ln in ax.lines if ln.get_label().startswith("paper")} == {"--", "-.", ":"}


def test_fig4_shows_the_ideal_joint1(rect, captured, tmp_path):
    t = rect.methods["bspline5"].joint1_t
    assert len(rect.ideal_joint1_q) == len(t) == len(rect.ideal_joint1_dq)
    # the ideal is the IK of the path, as the waypoints are: equal where they coincide
    on = [k for k, tw in enumerate(rect.waypoint_times) if np.any(np.abs(t - tw) < 1e-12)]
    assert on, "a waypoint instant inside Fig. 4's window"
    for k in on:
        i = int(np.argmin(np.abs(t - rect.waypoint_times[k])))
        assert rect.ideal_joint1_q[i] == pytest.approx(rect.joint_waypoints[k, 0], abs=1e-9)
    # and its velocity is the derivative of its position (J⁺ṗ of the same IK branch)
    np.testing.assert_allclose(np.gradient(rect.ideal_joint1_q, t)[5:-5], rect.ideal_joint1_dq[5:-5], atol=2e-3)
    F.plot_rectangle_joint1(rect, tmp_path / "f4.png")
    axes = captured[-1].axes
    labels = [ln.get_label() for ln in axes[0].lines]
    assert "ideal (IK of the path)" in labels
    ideal_line = axes[0].lines[labels.index("ideal (IK of the path)")]
    np.testing.assert_array_equal(ideal_line.get_ydata(), rect.ideal_joint1_q)
    assert any(ln.get_label().startswith("ideal") for ln in axes[1].lines)
