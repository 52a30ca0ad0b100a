"""Output safety and the simulate/compare outputs: whole folders, --force, interrupts,
broken pipes, --controller, --timeseries, "did you mean", help, the paper's values."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from armtrack.cli.compare import default_controllers
from armtrack.cli._output import MARKER, OutputDir
from armtrack.cli import main

ROOT = Path(__file__).resolve().parents[2]
Q1 = [0, 0.6, 0.2, -0.4, 0.3, 0.8, 0.0, -0.6, 0.2, 0.5, -0.2, 0]
Q2 = [0, -0.4, 0.5, 0.8, -0.2, -0.6, 0.3, 0.7, -0.3, 0.0, 0.4, 0]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def scenario(duration_s=0.2, controller="ctc", events=None, **plant) -> dict:
    return {
        "name": "outputs short",
        "robot": "planar2",
        "duration_s": duration_s,
        "reference": {"method": "bspline5", "segment_s": 2.0, "waypoints": [list(p) for p in zip(Q1, Q2)]},
        "controller": {"name": controller},
        "plant": {"payload_mass_kg": 2.0, **plant},
        "events": [{"time_s": 0.1, "kind": "payload_mass_kg", "value": 3.0}] if events is None else events,
    }


def write(tmp_path, data, name="sc.toml") -> Path:
    p = tmp_path / name
    p.write_text(tomli_w.dumps(data))
    return p


#: A progress line on a pipe ("pd: 40%, ETA 0:01"), shown when a run takes over 1 s.
PROGRESS_LINE = re.compile(r"^[\w.-]+: \d+%")


def messages(err: str) -> list[str]:
    """stderr lines without the progress bar ("\r…" redraws) and the one-off note that
    numba is compiling (first run in a fresh checkout)."""
    from armtrack.sim._kernels import COMPILING_MESSAGE

    text = re.sub(r"\r[^\r\n]*", "", err)
    return [ln for ln in text.split("\n")
            if ln.strip() and ln.strip() != COMPILING_MESSAGE and not PROGRESS_LINE.match(ln)]


def error_line(err: str) -> str:
    lines = messages(err)
    assert len(lines) == 1 and lines[0].startswith("armtrack: error: "), err
    return lines[0]


def no_partials(folder: Path):
    return [p.name for p in folder.iterdir() if ".partial-" in p.name or ".old-" in p.name]


# ------------------------------------------------------------------ --out safety
def test_every_output_folder_carries_the_marker_with_its_command(tmp_path, capsys):
    src = write(tmp_path, scenario())
    for cmd in ("simulate", "compare"):
        extra = ["--controllers", "ctc"] if cmd == "compare" else []
        code, _, err = run(capsys, cmd, src, "--out", tmp_path / cmd, *extra)
        assert code == 0, err
        assert (tmp_path / cmd / MARKER).read_text() == cmd + "\n"
    assert no_partials(tmp_path) == []


def test_a_users_own_folder_is_refused_before_any_computation(tmp_path, capsys, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    monkeypatch.setattr("armtrack.scenario.core.Scenario.run",
                        lambda *a, **k: pytest.fail("the run started before --out was checked"))
    code, text, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", mine)
    assert code == 2 and text == ""
    line = error_line(err)
    assert "--out" in line and "mine" in line and "does not hold armtrack output" in line and "--force" in line
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert no_partials(tmp_path) == []


def test_the_current_folder_is_refused_without_force(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    src = write(tmp_path, scenario())
    code, _, err = run(capsys, "simulate", src, "--out", ".")
    assert code == 2 and "does not hold armtrack output" in error_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sc.toml"]


def test_force_writes_into_a_users_folder_and_keeps_its_files(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", mine, "--force")
    assert code == 0, err
    assert sorted(p.name for p in mine.iterdir()) == ["metrics.json", "notes.txt", "scenario.toml",
                                                      "timeseries.csv", "tracking.png"]
    assert (mine / "notes.txt").read_text() == "my notes"
    assert not (mine / MARKER).exists()  # so that no later run replaces the folder wholesale
    assert no_partials(tmp_path) == []


def test_an_empty_existing_folder_is_fine(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", tmp_path / "empty")
    assert code == 0, err
    assert (tmp_path / "empty" / MARKER).is_file()


def test_previous_armtrack_output_is_replaced_whole(tmp_path, capsys):
    src = write(tmp_path, scenario())
    out = tmp_path / "cmp"
    code, _, err = run(capsys, "compare", src, "--controllers", "ctc,pd", "--timeseries", "--out", out)
    assert code == 0, err
    assert (out / "pd" / "timeseries.csv").is_file()
    code, _, err = run(capsys, "compare", src, "--controllers", "ctc", "--out", out)
    assert code == 0, err
    # nothing of the previous run is left beside the new one
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "comparison.csv", "comparison.json", "comparison.png"]
    assert [r["controller"] for r in json.loads((out / "comparison.json").read_text())["runs"]] == ["ctc"]
    assert no_partials(tmp_path) == []


@pytest.mark.parametrize("stage", ["plot", "interrupt"])
def test_a_failed_or_interrupted_compare_leaves_the_previous_output_whole(tmp_path, capsys, monkeypatch, stage):
    src = write(tmp_path, scenario())
    out = tmp_path / "cmp"
    code, _, err = run(capsys, "compare", src, "--controllers", "ctc,pd", "--out", out)
    assert code == 0, err
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def boom(*a, **k):
        # an interrupt (Ctrl-C) after the CSV and JSON are written, before the figure
        raise KeyboardInterrupt if stage == "interrupt" else OSError(28, "No space left on device")

    monkeypatch.setattr("armtrack.report.figures.plot_comparison", boom)
    code, text, err = run(capsys, "compare", src, "--controllers", "smc", "--out", out)
    if stage == "interrupt":
        assert code == 130 and messages(err) == ["armtrack: interrupted"]
    else:
        assert code == 2 and "No space left on device" in error_line(err)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert no_partials(tmp_path) == []


def test_an_interrupted_first_run_leaves_nothing(tmp_path, capsys, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("armtrack.scenario.core.Scenario.run", interrupted)
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", tmp_path / "new" / "run")
    assert code == 130 and "armtrack: interrupted" in err
    assert not (tmp_path / "new").exists()  # nor the parent it made
    assert no_partials(tmp_path) == []


def test_an_unwritable_out_is_reported_before_any_computation(tmp_path, capsys, monkeypatch):
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    # (the tests may run as root, for whom every folder is writable: simulate the permission)
    monkeypatch.setattr("armtrack.cli._output.os.access", lambda p, mode: False if Path(p) == locked else real_access(p, mode))
    monkeypatch.setattr("armtrack.scenario.core.Scenario.run",
                        lambda *a, **k: pytest.fail("the run started before --out was checked"))
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", locked / "run")
    assert code == 2
    line = error_line(err)
    assert "--out" in line and "locked" in line and "not writable" in line
    assert ".partial" not in line  # names the user's folder, not a hidden temporary


def test_out_below_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", tmp_path / "f" / "run")
    assert code == 2 and "--out" in error_line(err)


def test_plan_out_is_checked_before_planning(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wp.csv").write_text("0,0\n0.5,-0.3\n")
    (tmp_path / "adir").mkdir()
    monkeypatch.setattr("armtrack.planning.plan", lambda *a, **k: pytest.fail("planned before --out was checked"))
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", "wp.csv", "--out", "adir")
    assert code == 2 and "--out: 'adir' is a folder" in error_line(err)


def test_output_dir_swaps_in_place_and_discards_on_error(tmp_path):
    target = tmp_path / "o"
    with OutputDir(target, "simulate") as od:
        (od / "a.txt").write_text("1")
        od.commit()
    assert (target / "a.txt").read_text() == "1"
    with pytest.raises(RuntimeError):
        with OutputDir(target, "simulate") as od:
            (od / "b.txt").write_text("2")
            raise RuntimeError
    assert sorted(p.name for p in target.iterdir()) == [MARKER, "a.txt"]
    assert no_partials(tmp_path) == []


# ------------------------------------------------------------------ broken pipe, Ctrl-C
def test_a_broken_pipe_is_quiet(capsys, monkeypatch):
    class Closed:
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

        def fileno(self):
            return r

    r, w = os.pipe()
    monkeypatch.setattr(sys, "stdout", Closed())
    try:
        code = main(["robots"])
    finally:
        os.close(w)
    assert code == 141
    assert capsys.readouterr().err == ""


def test_a_broken_pipe_in_a_real_pipeline_is_quiet(tmp_path):
    # `armtrack robots | head -c0`: the reader is gone before armtrack writes
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "armtrack.cli", "robots"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert err == ""
    assert proc.returncode == 141


# ------------------------------------------------------------------ simulate --controller, did you mean
def test_simulate_controller_overrides_the_scenarios(tmp_path, capsys):
    src = write(tmp_path, scenario(controller="ctc"))
    code, text, err = run(capsys, "simulate", src, "--controller", "smc", "--out", tmp_path / "a")
    assert code == 0, err
    assert "smc on planar2" in text
    import tomllib

    assert tomllib.loads((tmp_path / "a" / "scenario.toml").read_text())["controller"]["name"] == "smc"
    # the same numbers as compare gives for that controller
    code, _, err = run(capsys, "compare", src, "--controllers", "smc", "--out", tmp_path / "c")
    assert code == 0, err
    sim = json.loads((tmp_path / "a" / "metrics.json").read_text())
    cmp = json.loads((tmp_path / "c" / "comparison.json").read_text())["runs"][0]
    assert sim == cmp


@pytest.mark.parametrize("argv, expect", [
    (["simulate", "SRC", "--controller", "afnn"], "--controller: unknown controller 'afnn' (did you mean 'afnnc'?)"),
    (["compare", "SRC", "--controllers", "ctc,smcc"], "--controllers: unknown controller 'smcc' (did you mean 'smc'?)"),
    (["compare", "SRC", "--controllers", "fuzzy"], "--controllers: unknown controller 'fuzzy'; valid: "),
])
def test_controller_typos_get_a_did_you_mean(tmp_path, capsys, argv, expect):
    src = write(tmp_path, scenario())
    argv = [str(src) if a == "SRC" else a for a in argv]
    code, text, err = run(capsys, *argv, "--out", tmp_path / "o")
    assert code == 2 and text == ""
    line = error_line(err)
    assert expect in line
    for name in ("afnnc", "rbf", "ntsm", "smc", "ctc", "pd"):
        assert name in line
    assert not (tmp_path / "o").exists()


def test_help_shows_defaults_choices_and_what_robot_takes(capsys):
    texts = {}
    for cmd in ("plan", "rectangle", "simulate", "compare"):
        with pytest.raises(SystemExit) as ei:
            main([cmd, "--help"])
        assert ei.value.code == 0
        texts[cmd] = " ".join(capsys.readouterr().out.split())
    for cmd in ("plan", "rectangle"):
        assert "built-in robot name (panda, planar2, puma560, ur5) or URDF path" in texts[cmd]
    assert "(default: ur5)" in texts["rectangle"] and "(default: 5.0)" in texts["rectangle"]
    assert "cubic, quintic, bspline5, trapezoidal (default: bspline5)" in texts["plan"]  # the profiles too
    assert "(default: 0.5)" in texts["plan"] and "(default: 0.001)" in texts["plan"]
    assert "(default: afnnc,rbf,ntsm,smc," in texts["compare"]
    for name in ("afnnc", "rbf", "ntsm", "smc", "ctc", "pd"):
        assert name in texts["simulate"] and name in texts["compare"]
    assert "(default: None)" not in " ".join(texts.values()) and "(default: False)" not in " ".join(texts.values())


# ------------------------------------------------------------------ compare --timeseries, the paper's values
def test_compare_timeseries_writes_one_csv_per_controller_identical_to_simulate(tmp_path, capsys):
    src = write(tmp_path, scenario())
    code, text, err = run(capsys, "compare", src, "--controllers", "ctc,smc", "--timeseries", "--out", tmp_path / "c")
    assert code == 0, err
    assert "ctc/timeseries.csv" in text or "<controller>/timeseries.csv" in text
    for name in ("ctc", "smc"):
        code, _, err = run(capsys, "simulate", src, "--controller", name, "--out", tmp_path / name)
        assert code == 0, err
        assert (tmp_path / "c" / name / "timeseries.csv").read_bytes() == (tmp_path / name / "timeseries.csv").read_bytes()


def test_comparison_json_puts_the_papers_friction_bands_beside_ours(tmp_path, capsys):
    # the paper's friction step (k_f 0.75 → 1, docs/method.md §7), cut short
    d = scenario(duration_s=0.3, events=[{"time_s": 0.1, "kind": "friction_coefficient", "value": 1.0}],
                 friction_coefficient=0.75)
    d["metrics"] = {"band_window_s": [0.15, 0.3]}
    code, text, err = run(capsys, "compare", write(tmp_path, d), "--controllers", "afnnc,ctc", "--out", tmp_path / "c")
    assert code == 0, err
    payload = json.loads((tmp_path / "c" / "comparison.json").read_text())
    pub = payload["published"]
    assert pub["experiment"] == "friction_step" and "Fig. 9" in pub["source"]
    by = {r["controller"]: r for r in payload["runs"]}
    assert pub["controllers"]["afnnc"]["band_rad"] == {"paper": [2e-6, 2e-6], "ours": by["afnnc"]["band_rad"]}
    assert pub["controllers"]["ntsm"]["band_rad"] == {"paper": [None, 4e-5], "ours": None}  # not run here
    assert "paper (" in text and "afnnc" in text


def test_other_scenarios_get_no_published_values(tmp_path, capsys):
    code, _, err = run(capsys, "compare", write(tmp_path, scenario()), "--controllers", "ctc", "--out", tmp_path / "c")
    assert code == 0, err
    assert json.loads((tmp_path / "c" / "comparison.json").read_text())["published"] is None


def test_the_shipped_examples_are_recognised_as_the_papers_experiments():
    from armtrack.experiments.compare import paper_experiment
    from armtrack.scenario import load_scenario

    assert paper_experiment(load_scenario(ROOT / "examples" / "planar2_load_change.toml")) == "load_change"
    assert paper_experiment(load_scenario(ROOT / "examples" / "planar2_friction_step.toml")) == "friction_step"
    assert paper_experiment(load_scenario(ROOT / "examples" / "puma560_tracking.toml")) is None


def test_load_change_published_values_sit_beside_our_max_over_joints():
    from armtrack.experiments import published
    from armtrack.experiments.compare import ControllerRun, published_beside
    from armtrack.scenario import load_scenario

    sc = load_scenario(ROOT / "examples" / "planar2_load_change.toml")
    fake = {"jump_error_rad": {"5": [1e-4, 3e-4], "17": [2e-4, None]}, "steady_state_error_rad": [5e-5, 4e-5]}
    pub = published_beside(sc, [ControllerRun("afnnc", None, fake)])
    row = pub["controllers"]["afnnc"]
    paper = published.table3()["afnnc"]
    assert row["jump_error_rad@5s"] == {"paper": paper[0], "ours": 3e-4}
    assert row["jump_error_rad@17s"] == {"paper": paper[1], "ours": 2e-4}
    assert row["steady_state_error_rad"] == {"paper": paper[2], "ours": 5e-5}
    assert pub["controllers"]["rbf"]["steady_state_error_rad"]["ours"] is None


# ------------------------------------------------------------------ status lines and exit codes
def test_status_lines_and_exit_codes(tmp_path, capsys):
    ok = write(tmp_path, scenario(duration_s=0.5, events=[]), "ok.toml")
    code, text, err = run(capsys, "simulate", ok, "--out", tmp_path / "ok")
    assert code == 0 and messages(err) == [] and "status                 ok" in text
    sat = scenario()
    sat["initial"] = {"q_offset": [0.3, -0.3]}  # PD-like start far off: saturates
    sat["controller"] = {"name": "pd"}
    code, text, err = run(capsys, "simulate", write(tmp_path, sat, "sat.toml"), "--out", tmp_path / "sat")
    lines = messages(err)
    assert code == 0 and len(lines) == 1
    assert lines[0].startswith("armtrack: warning: pd: limits exceeded: joint 1 torque saturated on ")
    assert "status                 limits_exceeded" in text


def test_memory_estimate_refuses_a_run_too_big_for_this_machine(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("armtrack.cli._output.available_memory_bytes", lambda: 40_000_000)
    src = ROOT / "examples" / "planar2_load_change.toml"
    monkeypatch.setattr("armtrack.scenario.core.Scenario.run", lambda *a, **k: pytest.fail("allocated anyway"))
    code, _, err = run(capsys, "compare", src, "--out", tmp_path / "c")
    assert code == 2
    line = error_line(err)
    n_runs = len(default_controllers())  # every registered controller (6 built in)
    assert n_runs >= 6
    assert line.startswith(f"armtrack: error: compare: {n_runs} runs of 22 s at 0.001 s steps would need about ")
    assert "MB of memory, more than half of the 40 MB available" in line
    assert not (tmp_path / "c").exists()


def test_main_writes_to_text_streams_without_an_encoding():
    """main() from Python with stdout redirected to an io.StringIO (encoding None)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["robots"]) == 0
    assert "planar2" in buf.getvalue()


# ---- every output path checked before any work; no folder of the user's taken over
def test_sweep_refuses_a_folder_that_is_not_armtrack_output_unless_forced(tmp_path, capsys, monkeypatch):
    from armtrack.scenario import builtin_scenario_path

    mine = tmp_path / "examples"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    (tmp_path / "sw.toml").write_text(tomli_w.dumps({
        "base": str(builtin_scenario_path("planar2_load_change")), "controllers": ["pd"],
        "overrides": {"duration_s": 0.05, "events": [], "metrics.steady_state_window_s": [0.0, 0.05],
                      "metrics.band_window_s": [0.0, 0.05]}}))
    monkeypatch.setattr("armtrack.studies.run", lambda *a, **k: pytest.fail("ran before --out was checked"))
    code, _, err = run(capsys, "sweep", tmp_path / "sw.toml", "--out", mine, "--workers", "1")
    assert code == 2 and "does not hold armtrack output" in error_line(err) and "--force" in err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    monkeypatch.undo()
    code, _, err = run(capsys, "sweep", tmp_path / "sw.toml", "--out", mine, "--workers", "1", "--force")
    assert code == 0, err
    assert (mine / "runs.sqlite").is_file() and (mine / "notes.txt").read_text() == "keep me"
    # a folder written by another armtrack command is not a sweep's either
    other = tmp_path / "sim"
    other.mkdir()
    (other / MARKER).write_text("simulate\n")
    (other / "metrics.json").write_text("{}")
    code, _, err = run(capsys, "sweep", tmp_path / "sw.toml", "--out", other, "--workers", "1")
    assert code == 2 and "'armtrack simulate'" in error_line(err)


@pytest.mark.parametrize("option", ["--save", "--ros-yaml", "--plot"])
def test_plan_refuses_an_output_that_is_a_folder_before_planning(tmp_path, capsys, monkeypatch, option):
    wp = tmp_path / "wp.csv"
    wp.write_text("0,0\n0.5,-0.3\n1,0\n")
    folder = tmp_path / "existing"
    folder.mkdir()
    monkeypatch.setattr("armtrack.planning.plan", lambda *a, **k: pytest.fail("planned before the outputs were checked"))
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", wp, "--out", tmp_path / "p.csv",
                       option, folder)
    assert code == 2
    assert error_line(err) == f"armtrack: error: {option}: {str(folder)!r} is a folder; give a file name"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing", "wp.csv"]


def test_reproduce_quick_never_replaces_a_full_report(tmp_path, capsys, monkeypatch):
    import armtrack.experiments.reproduce as R

    monkeypatch.chdir(tmp_path)
    full = tmp_path / "armtrack-report"
    full.mkdir()
    (full / MARKER).write_text("reproduce\n")
    (full / "index.html").write_text("the full report")
    code, _, err = run(capsys, "reproduce", "--quick", "--out", full)
    assert code == 2 and "holds a full report" in error_line(err) and "--force" in err

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(R, "run", interrupted)
    code, _, err = run(capsys, "reproduce", "--quick")  # its own default folder
    assert code == 130
    assert (full / "index.html").read_text() == "the full report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["armtrack-report"]


def test_reproduce_onto_a_read_only_folder_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import armtrack.experiments.reproduce as R

    ro = tmp_path / "ro"
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr("armtrack.cli._output.os.access", lambda p, mode: False if Path(p) == ro else real_access(p, mode))
    monkeypatch.setattr(R, "run", lambda *a, **k: pytest.fail("computed before --out was checked"))
    code, _, err = run(capsys, "reproduce", "--out", ro)
    assert code == 2 and error_line(err) == f"armtrack: error: --out: folder {str(ro)!r} is not writable"
    assert [p.name for p in tmp_path.iterdir()] == ["ro"]


def test_staging_folders_a_killed_command_left_are_removed_by_the_next(tmp_path, capsys):
    import subprocess
    import sys

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    for kind in ("partial", "old"):
        (tmp_path / f".run.{kind}-{dead.pid}-abc123").mkdir()
    (tmp_path / ".run.partial-notapid").mkdir()  # not one of ours: left alone
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", tmp_path / "run")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [".run.partial-notapid", "run", "sc.toml"]
