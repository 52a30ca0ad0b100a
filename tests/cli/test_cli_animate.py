"""``armtrack animate``, ``simulate --html/--animate`` and ``compare --html``."""

import subprocess
import sys

import pytest

from armtrack.cli import main
from armtrack.report.plotly_page import plotly_js_count

from test_cli_sim import run, scenario, write


def _page(path):
    text = path.read_text(encoding="utf-8")
    assert plotly_js_count(text) == 1
    return text


def test_simulate_animate_writes_both_pages_and_animate_reads_the_run_back(tmp_path, capsys):
    sc = write(tmp_path, scenario(duration_s=0.5))
    code, out, _ = run(capsys, "simulate", sc, "--out", tmp_path / "run", "--animate")
    assert code == 0
    assert "tracking.png, tracking.html, animation.html" in out
    for name in ("tracking.html", "animation.html"):
        _page(tmp_path / "run" / name)
    code, out, err = run(capsys, "animate", tmp_path / "run", "--out", tmp_path / "again.html")
    assert code == 0, err
    assert "wrote" in out and "MB" in out
    assert '"name":"tool point"' in _page(tmp_path / "again.html")


def test_simulate_html_writes_only_the_tracking_page(tmp_path, capsys):
    sc = write(tmp_path, scenario(duration_s=0.2))
    assert run(capsys, "simulate", sc, "--out", tmp_path / "run", "--html")[0] == 0
    assert (tmp_path / "run" / "tracking.html").is_file()
    assert not (tmp_path / "run" / "animation.html").exists()


def test_a_plain_simulate_does_not_import_plotly(tmp_path):
    sc = write(tmp_path, scenario(duration_s=0.2))
    code = ("import sys; from armtrack.cli import main; "
            f"assert main(['simulate', {str(sc)!r}, '--out', {str(tmp_path / 'run')!r}]) == 0; "
            "assert 'plotly' not in sys.modules, 'plotly imported'")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    assert not (tmp_path / "run" / "tracking.html").exists()


def test_compare_html(tmp_path, capsys):
    sc = write(tmp_path, scenario(duration_s=0.2))
    code, out, _ = run(capsys, "compare", sc, "--controllers", "afnnc,pd", "--out", tmp_path / "cmp", "--html")
    assert code == 0 and "comparison.html" in out
    text = _page(tmp_path / "cmp" / "comparison.html")
    assert '"name":"afnnc' in text and '"name":"pd' in text  # one legend entry each (with a status if not ok)


def test_animate_a_scenario_and_a_plan(tmp_path, capsys):
    sc = write(tmp_path, scenario(duration_s=0.3))
    assert run(capsys, "animate", sc, "--out", tmp_path / "sc.html")[0] == 0
    _page(tmp_path / "sc.html")
    wp = tmp_path / "wp.csv"
    wp.write_text("0,0\n0.5,-0.3\n0.2,0.4\n")
    assert main(["plan", "--robot", "planar2", "--waypoints", str(wp), "--out", str(tmp_path / "plan.csv"),
                 "--save", str(tmp_path / "plan.json")]) == 0
    capsys.readouterr()
    code, _, err = run(capsys, "animate", tmp_path / "plan.json", "--out", tmp_path / "plan.html")
    assert code == 2 and "--robot: a plan does not name its robot" in err
    assert run(capsys, "animate", tmp_path / "plan.json", "--robot", "planar2", "--out", tmp_path / "plan.html")[0] == 0
    assert '"name":"q1"' in _page(tmp_path / "plan.html")


@pytest.mark.parametrize("argv, message", [
    (["animate", "{tmp}/nothing", "--out", "{tmp}/a.html"], "source: '{tmp}/nothing' does not exist"),
    (["animate", "{tmp}", "--out", "{tmp}/a.png"], "--out: must name an .html file"),
    (["animate", "{tmp}", "--robot", "ur5", "--out", "{tmp}/a.html"], "--robot: only a plan JSON needs a robot"),
    (["animate", "{tmp}", "--out", "{tmp}/a.html"], "is not a folder written by armtrack simulate"),
])
def test_animate_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    code, _, err = run(capsys, *[a.format(tmp=tmp_path) for a in argv])
    assert code == 2
    assert message.format(tmp=tmp_path) in err and "Traceback" not in err
    assert not (tmp_path / "a.html").exists()


def test_animate_refuses_a_cut_short_time_series_keeps_the_good_page_and_draws_it_with_partial(tmp_path, capsys):
    sc = write(tmp_path, scenario(duration_s=0.5))
    assert run(capsys, "simulate", sc, "--out", tmp_path / "run")[0] == 0
    assert run(capsys, "animate", tmp_path / "run", "--out", tmp_path / "run.html")[0] == 0
    good = (tmp_path / "run.html").read_bytes()
    csv = tmp_path / "run" / "timeseries.csv"
    lines = csv.read_text(encoding="utf-8").splitlines(keepends=True)
    csv.write_text("".join(lines[:201]), encoding="utf-8")  # header + 200 of 501 samples: a copy cut short
    code, _, err = run(capsys, "animate", tmp_path / "run", "--out", tmp_path / "run.html")
    assert code == 2 and err.count("\n") == 1
    assert "holds 0.199 s of its 0.5 s run" in err and "the file is cut short" in err and "with --partial" in err
    assert (tmp_path / "run.html").read_bytes() == good  # the good page stays
    code, _, err = run(capsys, "animate", tmp_path / "run", "--out", tmp_path / "part.html", "--partial")
    assert code == 0 and "partial: drawing 0.199 s of its 0.5 s run" in err
    assert "(partial: 0.199 s of 0.5 s)" in _page(tmp_path / "part.html")
    csv.write_text(lines[0], encoding="utf-8")  # the header alone
    code, _, err = run(capsys, "animate", tmp_path / "run", "--out", tmp_path / "run.html")
    assert code == 2 and err.count("\n") == 1 and "holds no samples (its header alone)" in err
    assert "Warning" not in err and (tmp_path / "run.html").read_bytes() == good
    assert run(capsys, "animate", sc, "--partial", "--out", tmp_path / "x.html")[2].startswith("armtrack: error: --partial")


def test_animate_a_header_only_time_series_is_one_line_without_a_numpy_warning(tmp_path):
    sc = write(tmp_path, scenario(duration_s=0.2))
    env = dict(__import__("os").environ, PYTHONPATH=__import__("os").pathsep.join(sys.path), PYTHONWARNINGS="default")
    assert subprocess.run([sys.executable, "-m", "armtrack.cli", "simulate", str(sc), "--out", str(tmp_path / "run")],
                          env=env, capture_output=True).returncode == 0
    csv = tmp_path / "run" / "timeseries.csv"
    csv.write_text(csv.read_text(encoding="utf-8").splitlines(keepends=True)[0], encoding="utf-8")
    out = subprocess.run([sys.executable, "-m", "armtrack.cli", "animate", str(tmp_path / "run"), "--out",
                          str(tmp_path / "a.html")], env=env, capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.splitlines() == [f"armtrack: error: run_dir: '{csv}' holds no samples (its header alone)"]
