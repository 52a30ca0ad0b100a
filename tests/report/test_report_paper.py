"""Report figures: the envelope reductions keep every extreme; files are byte-stable."""

import numpy as np

from armtrack.report import paper


def test_report_figures_reduce_with_the_one_envelope_of_report_series():
    from armtrack.report import series

    rng = np.random.default_rng(3)
    t = np.linspace(0, 10, 20001)
    y = rng.normal(size=(t.size, 2))
    tc, yc = paper._envelope(t, y)
    ts, ys = series.envelope_max(t, np.abs(y))
    np.testing.assert_array_equal(tc, ts)
    np.testing.assert_array_equal(yc, ys)
    assert yc.max(axis=0).tolist() == np.abs(y).max(axis=0).tolist()
    assert not hasattr(paper, "_minmax")


def test_spacing_figure_is_ticked_at_its_spacings_and_names_the_papers_lines(tmp_path, monkeypatch):
    drawn = []
    real = paper.save
    monkeypatch.setattr(paper, "save", lambda fig, folder, stem: (drawn.append(fig), real(fig, folder, stem))[1])
    study = {"spacings_cm": [10.0, 5.0, 2.0, 1.0, 0.5, 0.2],
             "max_cartesian_error_cm": {m: [1.0, 0.5, 0.2, 0.1, 0.05, 0.02] for m in ("cubic", "quintic", "bspline5")}}
    pc = {"cubic": 0.037, "quintic": 0.028, "bspline5": 0.026}
    paper.spacing_study(study, pc, tmp_path)
    ax = drawn[-1].axes[0]
    assert sorted(ax.get_xticks()) == sorted(study["spacings_cm"])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sum(lab.startswith("paper") for lab in labels) == 3


def test_figures_are_byte_stable(tmp_path):
    study = {"spacings_cm": [10.0, 1.0], "max_cartesian_error_cm": {"cubic": [1.0, 0.01], "quintic": [2.0, 0.02],
                                                                     "bspline5": [3.0, 0.005]}}
    pc = {"cubic": 0.037, "quintic": 0.028, "bspline5": 0.026}
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    paper.spacing_study(study, pc, a)
    paper.spacing_study(study, pc, b)
    for ext in ("png", "svg"):
        assert (a / f"spacing_study.{ext}").read_bytes() == (b / f"spacing_study.{ext}").read_bytes()
    svg = (a / "spacing_study.svg").read_text()
    assert "<dc:date>" not in svg
