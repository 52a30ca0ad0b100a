"""``armtrack sweep`` and ``armtrack sweep-report``, in-process through ``main``."""

import csv
import json
import sys
import tomllib

import tomli_w

from armtrack.cli import main
from armtrack.scenario import builtin_scenario_path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _base():
    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    d["duration_s"] = 0.5
    d["events"] = [{"time_s": 0.2, "kind": "payload_mass_kg", "value": 3.0}]
    d["metrics"] = {"steady_state_window_s": [0.3, 0.5], "band_window_s": [0.1, 0.5], "jump_span_s": 0.1}
    return d


def _write(tmp_path, **extra):
    (tmp_path / "base.toml").write_text(tomli_w.dumps(_base()))
    data = {"base": "base.toml", "controllers": ["afnnc", "smc"], **extra}
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def test_sweep_and_report(tmp_path, capsys):
    path = _write(tmp_path, grid={"controller.gamma_w": [1e4, 1e5], "gains.lam": [30.0, 50.0]},
                  monte_carlo={"samples": 2, "seed": 1, "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}})
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "sweep", path, "--out", out, "--workers", "1")
    assert code == 0, err
    assert "12 of 12 runs" in stdout
    assert "12/12 done, 0 failed, 0 remaining" in err
    # re-running resumes: nothing left to do
    code, stdout, _ = run(capsys, "sweep", path, "--out", out, "--workers", "1")
    assert code == 0 and "(12 from before" in stdout
    code, stdout, err = run(capsys, "sweep-report", out)
    assert code == 0, err
    rep = out / "report"
    rows = list(csv.DictReader(open(rep / "summary.csv")))
    assert {r["controller"] for r in rows} == {"afnnc", "smc"}
    ss = {r["controller"]: r for r in rows if r["metric"] == "steady_state_error_rad"}
    assert int(ss["afnnc"]["n"]) == 8 and int(ss["smc"]["n"]) == 4
    assert float(ss["afnnc"]["median"]) <= float(ss["afnnc"]["p95"]) <= float(ss["afnnc"]["worst"])
    wins = list(csv.DictReader(open(rep / "win_rates.csv")))
    ab = next(r for r in wins if r["controller"] == "afnnc")
    ba = next(r for r in wins if r["controller"] == "smc")
    # pairs: 2 draws x 2 lam (afnnc's best gamma_w per pair); the two views agree
    assert int(ab["pairs"]) == 4 and float(ab["win_rate"]) + float(ba["win_rate"]) == 1.0
    fails = list(csv.DictReader(open(rep / "failures.csv")))
    assert [f["failure_rate"] for f in fails] == ["0", "0"]
    grid = list(csv.DictReader(open(rep / "grid_afnnc.csv")))
    assert len(grid) == 2 and set(grid[0]) == {"gains.lam", "controller.gamma_w=10000.0", "controller.gamma_w=100000.0"}
    for name in ("box_steady_state_error_rad.png", "heatmap_afnnc.png"):
        assert (rep / name).read_bytes()[:4] == b"\x89PNG"
    assert not (rep / "heatmap_smc.png").exists()  # smc has one grid key only
    assert "paired win rate of afnnc" in stdout
    # each controller's worst plant re-runs with `armtrack simulate` and gives its stored metric
    worst = {r["controller"]: r for r in csv.DictReader(open(rep / "worst_cases.csv"))}
    code, _, err = run(capsys, "simulate", rep / "worst_smc.toml", "--out", tmp_path / "sim")
    assert code == 0, err
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert max(m["steady_state_error_rad"]) == float(worst["smc"]["steady_state_error_rad"])


def test_sweep_errors(tmp_path, capsys, monkeypatch):
    path = _write(tmp_path, grid={})
    code, _, err = run(capsys, "sweep", path, "--out", tmp_path / "o")
    assert code == 2 and err.strip().splitlines() == ["armtrack: error: grid: empty; give at least one dot-path key "
                                                      "with a list of values, or drop [grid]"]
    path = _write(tmp_path)
    code, _, err = run(capsys, "sweep", path, "--out", tmp_path / "o", "--workers", "1", "--dask-local", "1")
    assert code == 2 and "give one of --workers, --dask-local, --scheduler" in err
    code, _, err = run(capsys, "sweep", path, "--out", tmp_path / "o", "--workers", "0")
    assert code == 2 and "--workers: must be an integer >= 1, got 0" in err
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if dask were not installed
    code, _, err = run(capsys, "sweep", path, "--out", tmp_path / "o", "--scheduler", "tcp://127.0.0.1:8786")
    assert code == 2 and "pip install 'armtrack[cluster]'" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "sweep-report", tmp_path / "nothing")
    assert code == 2 and "no run store here" in err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "runs.sqlite").write_text("garbage" * 100)
    code, _, err = run(capsys, "sweep-report", tmp_path / "bad")
    assert code == 2 and "not a usable run store" in err


def _two_commands(path, out, *extra):
    """Two ``armtrack sweep`` processes on ``out``, started at the same moment."""
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    cmd = [sys.executable, "-m", "armtrack.cli", "sweep", str(path), "--out", str(out), "--workers", "1", *extra]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    return [(p.pid, p.returncode, o, e) for p in procs for o, e in [p.communicate(timeout=300)]]


def test_a_second_sweep_on_the_same_fresh_folder_is_told_who_writes_there(tmp_path):
    import socket

    path = _write(tmp_path, monte_carlo={"samples": 3, "seed": 1, "payload": {"low": 1.0, "high": 3.0,
                                                                              "apply": "absolute"}})
    out = tmp_path / "out"
    first, second = sorted(_two_commands(path, out), key=lambda r: r[1])
    assert first[1] == 0 and "6 of 6 runs" in first[2], first[3]
    assert second[1] == 2 and second[3].splitlines()[-1] == (
        f"armtrack: error: {out}: another sweep (PID {first[0]} on host {socket.gethostname()}) is writing there; "
        "wait for it to end (--wait), or use another --out folder"), second[3]
    # with --wait the second one waits, then finds nothing left to do
    out2 = tmp_path / "out2"
    runs = _two_commands(path, out2, "--wait")
    assert [r[1] for r in runs] == [0, 0], runs
    assert sorted("(6 from before" in r[2] for r in runs) == [False, True]


def test_report_of_a_partial_store_says_so(tmp_path, capsys):
    import sqlite3

    path = _write(tmp_path, monte_carlo={"samples": 2, "seed": 1, "payload": {"low": 1.0, "high": 3.0,
                                                                              "apply": "absolute"}})
    out = tmp_path / "out"
    assert run(capsys, "sweep", path, "--out", out, "--workers", "1")[0] == 0
    con = sqlite3.connect(out / "runs.sqlite")
    con.execute("DELETE FROM runs WHERE rowid > 3")
    con.commit()
    con.close()
    code, stdout, err = run(capsys, "sweep-report", out, "--no-figures")
    assert code == 0, err
    assert stdout.splitlines()[0].startswith("partial: 3 of 4 runs")
    assert "fail %  limits %" in stdout
    assert sorted(p.name for p in out.iterdir()) == [".armtrack-output", ".lock", "report", "runs.sqlite"]


def test_sweep_report_never_writes_into_a_folder_that_is_not_its_own(tmp_path, capsys):
    """``--out`` onto a user's folder overwrote its summary.csv with exit 0."""
    path = _write(tmp_path, grid={"gains.lam": [30.0]})
    out = tmp_path / "out"
    assert run(capsys, "sweep", path, "--out", out, "--workers", "1")[0] == 0
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.csv").write_text("my data\n")
    for target in (mine, path):  # a user's folder; a file
        code, stdout, err = run(capsys, "sweep-report", out, "--out", target, "--no-figures")
        assert code == 2 and err.count("\n") == 1 and err.startswith("armtrack: error: --out: "), err
    assert (mine / "summary.csv").read_text() == "my data\n"
    code, _, err = run(capsys, "sweep-report", out, "--out", mine, "--no-figures", "--force")
    assert code == 0, err
    again = tmp_path / "rep"  # its own folder, written twice
    for _ in range(2):
        assert run(capsys, "sweep-report", out, "--out", again, "--no-figures")[0] == 0
    assert run(capsys, "sweep-report", out, "--no-figures")[0] == 0  # the default DIR/report, twice
    assert run(capsys, "sweep-report", out, "--no-figures")[0] == 0
