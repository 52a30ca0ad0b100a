"""armtrack reproduce end to end (--quick): files, determinism, resume, refusals, Ctrl-C,
and a diverging run reported while the rest is produced."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from armtrack import cli, robots
from armtrack.experiments import published
from armtrack.experiments import reproduce as R
from armtrack.experiments.reproduce_rectangle import rectangle_task
from armtrack.report.html import PNG_ONLY
from armtrack.report.plotly_page import plotly_js_count
from armtrack.scenario import load_scenario

FIGURES = ("fig4_joint1", "fig5_cartesian_error", "spacing_study", "fig6_w_init", "fig7_c_init", "fig8_gamma",
           "fig9_friction", "fig10_load", "fig10_zoom")


def _results(out):
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def test_report_folder_holds_every_part(quick_report):
    out = quick_report
    for name in ("index.html", "results.json", "timings.json", ".armtrack-output"):
        assert (out / name).is_file(), name
    for stem in FIGURES:
        assert (out / "figures" / f"{stem}.png").stat().st_size > 1000
        if stem in PNG_ONLY:
            continue
        svg = (out / "figures" / f"{stem}.svg").read_text(encoding="utf-8")
        assert "<dc:date>" not in svg
    for name in R.STUDY_NAMES:
        assert (out / "studies" / name / "runs.sqlite").is_file()
    d = _results(out)
    assert d["schema"] == R.RESULTS_SCHEMA and d["quick"] is True and d["seed"] == 0
    assert d["paper"] == json.loads(json.dumps(published.load()))
    page = (out / "index.html").read_text(encoding="utf-8")
    for c in d["claims"]:
        assert f'data-claim="{c["id"]}"' in page
        for ev in c["evidence"]:
            assert f'data-evidence="{c["id"]}"' in page
    # plotly.js inlined once, for the interactive figures and the animations; a page well under 15 MB
    assert plotly_js_count(page) == 1
    assert (out / "index.html").stat().st_size < 12e6
    for stem in ("fig6_w_init", "fig7_c_init", "fig8_gamma", "fig9_friction", "fig10_load", "rectangle_animation",
                 "load_change_animation"):
        assert page.count(f'data-plot="{stem}"') == 1 and page.count(f'id="plot-{stem}"') == 1, stem
    # no raw key dumps or Python literals in the page's prose (the figures' data is in its scripts),
    # each evidence paragraph once
    import re

    text = re.sub(r"<script\b.*?</script>", "", page.split("<body>")[1], flags=re.S)

    for bad in ("False", "True", "None", "nan"):
        assert f">{bad}<" not in text and f" {bad} " not in text, bad
    assert not re.search(r"\de-0\d|\d\.\d{3,}e[-+]?\d", re.sub(r"<[^>]+>", " ", text))
    for c in d["claims"]:
        for ev in c["evidence"]:
            import html as _h

            assert page.count(_h.escape(ev, quote=True)) == 1, ev
    # the gains sentence is gone: the paper gives no gains
    assert "the paper gives every controller the same gains" not in page
    # runs that exceeded a limit are counted and shown, never "failed runs 0"
    n_lim = len(d["limits_exceeded"])
    assert f"{n_lim} runs exceeded a limit" in page
    # every shown run has its CSV
    for exp in ("friction_step", "load_change"):
        for c, r in d[exp]["runs"].items():
            assert (out / r["csv"]).is_file(), r["csv"]
    # no address outside the folder, but in plotly.js' own code (its figures ask for none: the browser test)
    from plotly.offline import get_plotlyjs

    own = page.replace(get_plotlyjs(), "")
    assert "http://" not in own.replace("http://www.w3.org", "") and "https://" not in own


def test_the_rectangle_task_returns_its_plans_as_plain_data():
    # the animation's plans cross from the rectangle's worker as data and come back whole
    from armtrack.experiments import rectangle
    from armtrack.planning import Trajectory

    out = rectangle_task(10.0, 1.0, True)
    assert set(out["plans"]) == set(published.PLANNERS)  # the paper's planners, never the Cartesian line
    res = rectangle.run(robots.load("ur5"), spacing_cm=10.0, ik_grid_cm=1.0, cartesian_line=False)
    t = np.linspace(0.0, 10.0, 101)
    for m, d in out["plans"].items():
        again = Trajectory.from_dict(json.loads(json.dumps(d)))
        assert np.array_equal(again(t), res.methods[m].trajectory(t)), m


def test_numbers_match_independent_computations(quick_report):
    d = _results(quick_report)
    # sensitivity base is Table 2's setting 2, not the shipped gains
    t2 = published.table2()
    base = d["sensitivity"]["base"]
    assert (base["gamma_w"], base["w_init"], base["gamma_c"], base["c_init"], base["kappa_init"]) == (
        t2["gamma_w"][1], t2["w_init"][1], t2["gamma_c"][1], t2["c_init"][1], t2["kappa_init"][1])
    assert base["gamma_w"] != load_scenario("examples/planar2_load_change.toml").controller.gamma_w
    rows = d["sensitivity"]["rows"]
    assert [c["params"]["gamma_w"] for c in rows["gamma_w"]] == t2["gamma_w"]
    assert [c["params"]["kappa_init"] for c in rows["c_init"]] == t2["kappa_init"]
    # the spacing ranking is the order of the stored errors
    st = d["spacing_study"]
    for i, rank in enumerate(st["ranking"]):
        errs = [st["max_cartesian_error_cm"][m][i] for m in rank]
        assert errs == sorted(errs)
    # the draws ran at the tuned-gains file's overrides, each of the paper's four over every draw
    assert d["tuned"]["placeholder"] is False  # the shipped tuned_gains.toml holds the tuner's bests
    from armtrack.experiments import tuned

    assert d["tuned"]["gains"] == tuned.load(None, published.PAPER_CONTROLLERS).overrides
    for exp in ("friction_step", "load_change"):
        for c in published.PAPER_CONTROLLERS:
            assert len(d["draws"][exp]["runs"][c]) == d["draws"]["n"]
            assert sum(d["draws"]["status"][exp][c].values()) == d["draws"]["n"]


def test_the_cartesian_line_row_reaches_results_but_no_claim(quick_report):
    d = _results(quick_report)
    rect = d["rectangle"]
    assert set(rect["methods"]) == set(published.PLANNERS)  # the paper's planners only
    line = rect["cartesian_line"]
    assert line["fraction"] == 1.0 and line["segment_durations_s"] == [2.0, 2.0, 2.0, 2.0]
    assert line["max_path_error_cm"] <= 1e-2
    assert line["jerk_squared_integral_total"] == pytest.approx(sum(line["jerk_squared_integral"]))
    for m in published.PLANNERS:  # every row carries its path error, the comparison's measure
        assert rect["methods"][m]["max_path_error_cm"] > line["max_path_error_cm"]
    assert not any("cartesian_line" in json.dumps(c) for c in d["claims"])
    page = (quick_report / "index.html").read_text(encoding="utf-8")
    assert 'data-table="rectangle_cartesian_line"' in page and "<td class=\"l\">cartesian line</td>" in page


def test_consistency_check_against_first_order_kinematics(quick_report):
    # |FK(q + dq) - FK(q)| ~ |J(q) dq| for the paper's small joint errors; the bound
    # |J dq| <= sigma_max(J) |dq| holds to first order at every sample
    d = _results(quick_report)
    ur5 = robots.load("ur5")
    paper = published.table1()["mean_position_error_rad"]["bspline5"]
    q = np.zeros(6)
    q = ur5.ik([0.40, -0.04, 0.401], q0=q)
    disp = np.linalg.norm(ur5.tool_position(q + paper) - ur5.tool_position(q)) * 100
    lin = np.linalg.norm(ur5.jacobian(q)[:3] @ np.asarray(paper)) * 100
    assert disp == pytest.approx(lin, rel=0.3)
    implied = d["table1_consistency"]["implied_max_cartesian_error_cm"]["bspline5"]
    assert implied >= 0.5 * disp  # the max over the path is at least about the value at p1


def test_scenarios_rerun_with_simulate(quick_report, tmp_path):
    d = _results(quick_report)
    name = d["friction_step"]["runs"]["afnnc"]["scenario"]
    rc = cli.main(["simulate", str(quick_report / name), "--out", str(tmp_path / "sim")])
    assert rc == 0
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    band = d["friction_step"]["runs"]["afnnc"]["metrics"]["band.j1"]
    assert m["band_rad"][0] == pytest.approx(band, rel=1e-9)


def test_rerun_resumes_and_gives_identical_bytes(quick_report, tmp_path):
    copy = tmp_path / "again"
    shutil.copytree(quick_report, copy)
    before = {p.relative_to(copy): p.read_bytes() for p in copy.rglob("*")
              if p.is_file() and "studies" not in p.parts and p.name != "timings.json"}
    assert cli.main(["reproduce", "--quick", "--arms", "--out", str(copy), "--workers", "2"]) == 0
    after = {p.relative_to(copy): p.read_bytes() for p in copy.rglob("*")
             if p.is_file() and "studies" not in p.parts and p.name != "timings.json"}
    assert before.keys() == after.keys()
    changed = [str(k) for k in before if before[k] != after[k]]
    assert not changed
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name or ".old-" in p.name]


def test_foreign_folder_refused_then_force_keeps_the_users_files(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    assert cli.main(["reproduce", "--quick", "--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert "does not hold armtrack output" in err and "--force" in err and err.count("\n") == 1
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    (tmp_path / "file").write_text("x")
    assert cli.main(["reproduce", "--out", str(tmp_path / "file")]) == 2
    assert cli.main(["reproduce", "--workers", "0", "--out", str(tmp_path / "w")]) == 2
    assert not (tmp_path / "w").exists()


def test_ctrl_c_leaves_the_previous_report_whole(quick_report, tmp_path, monkeypatch):
    copy = tmp_path / "rep"
    shutil.copytree(quick_report, copy)
    before = sorted(str(p.relative_to(copy)) for p in copy.rglob("*"))
    index = (copy / "index.html").read_bytes()

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "run", interrupted)
    assert cli.main(["reproduce", "--quick", "--out", str(copy)]) == 130
    assert sorted(str(p.relative_to(copy)) for p in copy.rglob("*")) == before
    assert (copy / "index.html").read_bytes() == index
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]
    monkeypatch.setattr(R, "run", interrupted)
    assert cli.main(["reproduce", "--quick", "--out", str(tmp_path / "new")]) == 130
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]


def test_a_first_run_that_stops_keeps_its_finished_studies_for_the_resume(tmp_path, monkeypatch):
    from armtrack.cli._output import marker_command

    def stopped(studies_dir, *a, **k):
        (Path(studies_dir) / "friction_step").mkdir(parents=True)
        (Path(studies_dir) / "friction_step" / "runs.sqlite").write_bytes(b"finished runs")
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "run", stopped)
    out = tmp_path / "new"
    assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 130
    assert (out / "studies" / "friction_step" / "runs.sqlite").read_bytes() == b"finished runs"
    assert marker_command(out) == "reproduce --quick"  # the next run owns the folder and resumes
    assert not (out / "index.html").exists()
    seen = []
    monkeypatch.setattr(R, "run", lambda studies_dir, *a, **k: seen.append(
        (Path(studies_dir) / "friction_step" / "runs.sqlite").read_bytes()) or stopped(tmp_path / "x"))
    assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 130
    assert seen == [b"finished runs"]


def test_diverging_runs_are_reported_and_the_rest_is_produced(quick_report, tmp_path):
    from armtrack.report.reproduction import write_report

    studies = tmp_path / "studies"
    shutil.copytree(quick_report / "studies" / "sensitivity", studies / "sensitivity")  # unchanged: resumed
    settings = R.Settings(quick=True, draws=1,
                          base_overrides=(("plant.saturate", False), ("gains.tau_limit", [1e9, 1e9]),
                                          ("gains.lam", 5000.0)))
    rep = R.run(studies, settings, workers=2)
    fails = rep.data["failures"]
    assert fails and all(f["status"] in ("diverged", "failed") for f in fails)
    assert any("diverged" in f["error"] for f in fails)
    write_report(tmp_path / "out", rep)
    page = (tmp_path / "out" / "index.html").read_text(encoding="utf-8")
    assert 'data-table="failures"' in page and "diverged" in page
    assert all(c["verdict"] for c in rep.data["claims"])
    assert "not judged" in {c["shared"]["verdict"] for c in rep.data["claims"] if c["shared"]}
    assert (tmp_path / "out" / "figures" / "fig9_friction.png").is_file()


def test_a_store_of_another_study_version_is_run_afresh(quick_report, tmp_path):
    from armtrack.studies import StoreError, Sweep
    from armtrack.studies import run as run_sweep

    studies = tmp_path / "studies"
    shutil.copytree(quick_report / "studies", studies)
    other = R.study_definitions(R.Settings(quick=True))["friction_step"]
    other["controllers"] = ["pd"]
    with pytest.raises(StoreError):
        run_sweep(Sweep.from_dict(other), studies / "friction_step", workers=1)
    shutil.rmtree(studies / "friction_step")
    run_sweep(Sweep.from_dict(other), studies / "friction_step", workers=1)  # now a foreign store
    rep = R.run(studies, R.Settings(quick=True), workers=2)
    assert set(rep.data["friction_step"]["runs"]) == set(R.CONTROLLERS)
    assert all(r["status"] == "ok" for r in rep.data["friction_step"]["runs"].values())
