"""What `armtrack plan` and `simulate` make of real-world input files (BOM, headers,
typos, locales): every row is read or the file is refused in one line."""

import codecs
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from armtrack.cli import main

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def plan(capsys, tmp_path, content: bytes, *extra):
    wp = tmp_path / "wp.csv"
    wp.write_bytes(content)
    out = tmp_path / "t.csv"
    return (*run(capsys, "plan", "--robot", "planar2", "--waypoints", wp, "--out", out, "--times", "0,1,2", *extra), out)


def test_a_bom_csv_keeps_its_first_waypoint(tmp_path, capsys):
    code, text, err, out = plan(capsys, tmp_path, codecs.BOM_UTF8 + b"0.1,0\n0.5,-0.3\n1,0\n")
    assert code == 0, err
    assert text.startswith("bspline5: 3 waypoints")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[0, 1:3], [0.1, 0.0], atol=1e-15)  # row 1 is the start, not dropped


def test_a_typo_in_row_1_is_refused_not_dropped(tmp_path, capsys):
    code, text, err, out = plan(capsys, tmp_path, b"0.O,0\n0.5,-0.3\n1,0\n")
    assert code == 2 and text == ""
    assert err.strip() == f"armtrack: error: --waypoints: {str(tmp_path / 'wp.csv')!r} row 1, column 1: must be a number, got '0.O'"
    assert not out.exists()


def test_a_header_matches_columns_by_name(tmp_path, capsys):
    code, text, err, out = plan(capsys, tmp_path, b"# planar2\njoint2,q1\n0,0.1\n-0.3,0.5\n0,1\n")
    assert code == 0, err
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[[0, 1000, 2000], 1:3], [[0.1, 0.0], [0.5, -0.3], [1.0, 0.0]], atol=1e-12)


def test_cartesian_header_and_ik_errors_name_the_file_row(tmp_path, capsys):
    wp = tmp_path / "xyz.csv"
    wp.write_text("# tool positions [m]\nz,x,y\n0.401,0.40,-0.04\n5,5,5\n")
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--cartesian", "--waypoints", wp, "--out", tmp_path / "t.csv")
    assert code == 2 and f"--waypoints: {str(wp)!r} row 4: " in err and "unreachable" in err and "closest point found" in err, err


def test_plan_with_a_huge_duration_is_one_line(tmp_path, capsys):
    # 1e9 s at 1 ms would be 1e12 samples: refused before anything is allocated
    code, text, err, out = plan(capsys, tmp_path, b"0,0\n0.5,-0.3\n1,0\n", "--times", "0,5e8,1e9")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith("armtrack: error: --dt: 0.001 s over the 1e+09 s plan gives 1e+12 samples; must give at most"), err
    assert not out.exists()


@pytest.mark.parametrize("dt, rule", [("0", "> 0"), ("-1", "> 0"), ("nan", "finite"), ("inf", "finite")])
def test_bad_dt_is_named(tmp_path, capsys, dt, rule):
    code, _, err, out = plan(capsys, tmp_path, b"0,0\n0.5,-0.3\n1,0\n", "--dt", dt)
    assert code == 2 and err.startswith(f"armtrack: error: --dt: must be {rule}, got "), err


def _ascii_env():
    # A plain C locale without Python's UTF-8 coercion: open() defaults to ASCII there.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LC_", "LANG", "PYTHONUTF8"))}
    env.update(LC_ALL="C", PYTHONCOERCECLOCALE="0", PYTHONUTF8="0", PYTHONIOENCODING="ascii",
               PYTHONPATH=str(SRC), MPLBACKEND="Agg")
    return env


def test_scenarios_load_in_an_ascii_locale_with_or_without_bom(tmp_path):
    # The shipped examples hold non-ASCII comments (they used to be "not a text file").
    bom = tmp_path / "bom.toml"
    bom.write_bytes(codecs.BOM_UTF8 + (ROOT / "examples" / "planar2_friction_step.toml").read_bytes())
    # sweep files (armtrack.studies) name a base scenario: they are read by test_sweep_files_load_in_an_ascii_locale
    files = sorted(p for p in (ROOT / "examples").glob("*.toml") if "base" not in tomllib.loads(p.read_text("utf-8"))) + [bom]
    code = "import sys\nfrom armtrack.scenario import load_scenario\nfor p in sys.argv[1:]: print(load_scenario(p).robot.name)"
    proc = subprocess.run([sys.executable, "-c", code, *map(str, files)], env=_ascii_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    from armtrack.scenario import load_scenario

    assert len(files) >= 4
    assert proc.stdout.split() == [load_scenario(p).robot.name for p in files]


def test_plan_reads_a_bom_csv_in_an_ascii_locale(tmp_path):
    wp = tmp_path / "wp.csv"
    wp.write_bytes(codecs.BOM_UTF8 + "# Wegpunkte (rad) — planar2\nq1,q2\n0,0\n0.5,-0.3\n".encode("utf-8"))
    proc = subprocess.run([sys.executable, "-m", "armtrack.cli", "plan", "--robot", "planar2", "--waypoints", str(wp),
                           "--times", "0,1", "--out", str(tmp_path / "t.csv")],
                          env=_ascii_env(), capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("bspline5: 2 waypoints")


def test_simulate_accepts_a_bom_scenario(tmp_path, capsys):
    d = tomllib_load(ROOT / "examples" / "planar2_load_change.toml")
    d.update(duration_s=0.05, events=[])
    d.pop("metrics")  # its windows ([13, 17] s) lie after the shortened run's end
    p = tmp_path / "bom.toml"
    p.write_bytes(codecs.BOM_UTF8 + tomli_w.dumps(d).encode("utf-8"))
    code, text, err = run(capsys, "simulate", p, "--out", tmp_path / "out")
    assert code == 0, err
    assert "0.05 s of 0.05 s logged" in text


def tomllib_load(path):
    import tomllib

    with open(path, "rb") as f:
        return tomllib.load(f)


# ------------------------------------------------------------------ speed options (issue: peak 1.9x the cap)
UR5_PATH = "0.40,-0.04,0.401\n0.40,0.25,0.401\n0.30,0.25,0.5\n"
UR5_SEED = "0,-1.5,1.5,-1.5,-1.5,0"  # elbow-up seed: IK stays on one branch, within limits


def _ur5_plan(capsys, tmp_path, *extra):
    wp = tmp_path / "xyz.csv"
    wp.write_text(UR5_PATH)
    out = tmp_path / "t.csv"
    code, text, err = run(capsys, "plan", "--robot", "ur5", "--cartesian", "--waypoints", wp, "--q0", UR5_SEED,
                          "--out", out, *extra)
    return code, text, err, out


def _peaks(text):
    rows = [line.split() for line in text.splitlines()[2:]]
    return np.array([float(r[1]) for r in rows])


@pytest.mark.parametrize("extra, cap", [
    (["--max-velocity", "1"], np.ones(6)),
    (["--max-velocity", "1,0.5,2,2,2,2"], np.array([1, 0.5, 2, 2, 2, 2.0])),
    ([], 0.5 * np.pi * np.ones(6)),                      # default: half the UR5's pi rad/s
    (["--speed-fraction", "0.2"], 0.2 * np.pi * np.ones(6)),
])
def test_speed_options_cap_the_planned_peak(tmp_path, capsys, extra, cap):
    code, text, err, out = _ur5_plan(capsys, tmp_path, *extra)
    assert code == 0, err
    peak = _peaks(text)
    assert np.all(peak <= cap * (1 + 5e-6)) and np.max(peak / cap) == pytest.approx(1.0, rel=5e-6)  # printed to 6 digits
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.all(np.abs(data[:, 7:13]) <= cap)  # the written dq columns too


def test_a_plan_over_the_robots_limits_is_refused_unless_allowed(tmp_path, capsys):
    code, text, err, out = _ur5_plan(capsys, tmp_path, "--max-velocity", "5")
    assert code == 2 and text == "" and not out.exists()
    assert err.startswith("armtrack: error: joint 1 exceeds its velocity limit 3.14159 rad/s") and "--allow-limit-violation" in err
    assert len(err.strip().splitlines()) == 1
    code, text, err, out = _ur5_plan(capsys, tmp_path, "--max-velocity", "5", "--allow-limit-violation")
    assert code == 0 and out.exists()
    assert err.startswith("armtrack: warning: joint 1 exceeds its velocity limit") and len(err.strip().splitlines()) == 1
    # explicit times that are too fast: the same
    code, _, err, out2 = _ur5_plan(capsys, tmp_path, "--times", "0,0.1,0.2", "--out", tmp_path / "fast.csv")
    assert code == 2 and "exceeds its velocity limit" in err and not (tmp_path / "fast.csv").exists()


def test_max_velocity_with_times_is_refused(tmp_path, capsys):
    code, _, err, out = _ur5_plan(capsys, tmp_path, "--times", "0,1,2", "--max-velocity", "1")
    assert code == 2 and "--max-velocity: allocates the waypoint times, so it cannot be given with --times" in err


def test_sweep_files_load_in_an_ascii_locale(tmp_path):
    files = [p for p in sorted((ROOT / "examples").glob("*.toml"))
             if "base" in (d := tomllib.loads(p.read_text("utf-8"))) and "objective" not in d]
    assert len(files) >= 2
    code = "import sys\nfrom armtrack.studies import Sweep\nfor p in sys.argv[1:]: print(len(Sweep.from_toml(p)))"
    proc = subprocess.run([sys.executable, "-c", code, *map(str, files)], env=_ascii_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["5000", "9"]


def test_tune_files_load_in_an_ascii_locale():
    files = [p for p in sorted((ROOT / "examples").glob("tune_*.toml"))]
    arms = [f"tune_{a}_{e}.toml" for a in ("panda", "puma560", "ur5") for e in ("friction_step", "load_change")]
    assert [p.name for p in files] == sorted(["tune_friction_step.toml", "tune_load_change_robust.toml",
                                              "tune_panda.toml", *arms])
    code = "import sys\nfrom armtrack.studies import TuneSpec\nfor p in sys.argv[1:]: print(len(TuneSpec.from_toml(p).controllers))"
    proc = subprocess.run([sys.executable, "-c", code, *map(str, files)], env=_ascii_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    want = {"tune_friction_step.toml": "6", "tune_load_change_robust.toml": "6", "tune_panda.toml": "2"}
    assert proc.stdout.split() == [want.get(p.name, "6") for p in files]


def test_plan_refuses_a_sampling_that_would_not_fit_in_memory(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("armtrack.cli._output.available_memory_bytes", lambda: 1_000_000)  # 1 MB free
    code, text, err, out = plan(capsys, tmp_path, b"0,0\n0.5,-0.3\n1,0\n", "--times", "0,5,10")
    # 10001 samples x (1 + 4 x 2) columns x 8 bytes x 3 copies = 2.16 MB > half of 1 MB
    assert code == 2 and text == "" and not out.exists()
    assert err.strip() == ("armtrack: error: --dt: sampling the 10 s plan every 0.001 s (1e+04 samples) would need "
                           "about 2.16 MB of memory, more than half of the 1 MB available; use a larger --dt or shorter --times")
    code, _, err, out = plan(capsys, tmp_path, b"0,0\n0.5,-0.3\n1,0\n", "--times", "0,5,10", "--dt", "0.01")
    assert code == 0, err  # 216 kB fits


def test_memory_helpers():
    from armtrack.cli._output import available_memory_bytes, check_memory, format_bytes

    avail = available_memory_bytes()
    assert isinstance(avail, int) and avail > 0  # Linux: /proc/meminfo
    assert [format_bytes(x) for x in (512, 2.16e6, 7.9e9)] == ["512 B", "2.16 MB", "7.9 GB"]
    check_memory(499, "x", arg="--n", hint="less", available=1000)
    with pytest.raises(Exception, match=r"^--n: x would need about 501 B of memory, more than half of the 1 kB available; less$"):
        check_memory(501, "x", arg="--n", hint="less", available=1000)
