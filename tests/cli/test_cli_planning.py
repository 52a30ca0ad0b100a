"""The planning commands of the CLI, run in-process through ``main``."""

import json
import os

import numpy as np
import pytest

from armtrack.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_table(capsys):
    code, out, _ = run(capsys, "robots")
    assert code == 0
    for name in ("planar2", "puma560", "ur5"):
        assert name in out


def test_plan_joint_waypoints_writes_csv_and_plot(tmp_path, capsys):
    wp = tmp_path / "wp.csv"
    wp.write_text("q1,q2\n0,0\n0.5,-0.3\n0.2,0.4\n")
    out, png = tmp_path / "traj.csv", tmp_path / "traj.png"
    code, text, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", str(wp), "--method", "quintic",
                          "--times", "0,1,2.5", "--out", str(out), "--plot", str(png))
    assert code == 0, err
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    header = out.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q1", "q2"] and len(header) == 9
    np.testing.assert_allclose(data[[0, 1000, 2500], 1:3], [[0, 0], [0.5, -0.3], [0.2, 0.4]], atol=1e-12)
    assert png.stat().st_size > 1000


def test_plan_cartesian_waypoints_through_ik(tmp_path, capsys):
    wp = tmp_path / "xyz.csv"
    wp.write_text("0.40,-0.04,0.401\n0.40,0.0,0.401\n0.36,0.0,0.401\n")
    out = tmp_path / "traj.csv"
    code, text, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", str(wp), "--cartesian", "--out", str(out))
    assert code == 0, err
    assert out.exists()
    # With --times the waypoint rows are known: the planned joints at those instants put
    # the tool on the given positions (IK to 1e-9 m; the CSV is written losslessly).
    out2 = tmp_path / "traj2.csv"
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", str(wp), "--cartesian",
                       "--times", "0,1,2", "--method", "cubic", "--out", str(out2))
    assert code == 0, err
    from armtrack import robots

    ur5 = robots.load("ur5")
    data = np.loadtxt(out2, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[[0, 1000, 2000], 0], [0.0, 1.0, 2.0], atol=1e-12)
    xyz = np.loadtxt(wp, delimiter=",")
    for row, p in zip(data[[0, 1000, 2000]], xyz):
        np.testing.assert_allclose(ur5.tool_position(row[1:7]), p, atol=1e-9)


def test_rectangle_command(tmp_path, capsys):
    code, text, err = run(capsys, "rectangle", "--out", str(tmp_path / "r"))
    assert code == 0, err
    d = json.loads((tmp_path / "r" / "rectangle.json").read_text())
    assert d["robot"] == "ur5" and set(d["methods"]) == {"cubic", "quintic", "bspline5"}
    assert (tmp_path / "r" / "fig4_joint1.png").exists() and (tmp_path / "r" / "fig5_cartesian_error.png").exists()
    assert "paper" in text and "0.026" in text


@pytest.mark.parametrize("argv, match", [
    (["rectangle", "--robot", "ur10", "--out", "x"],
     "--robot: unknown robot 'ur10'; valid: panda, planar2, puma560, ur5, a .urdf or .xacro file or package://armtrack/..."),
    (["plan", "--robot", "planar2", "--waypoints", "missing.csv", "--out", "t.csv"], "file 'missing.csv' does not exist"),
    (["plan", "--robot", "bad/path.urdf", "--waypoints", "w.csv", "--out", "t.csv"], "bad/path.urdf"),
    (["nonsense"], "invalid choice"),
])
def test_user_mistakes_exit_2_with_one_line(tmp_path, monkeypatch, capsys, argv, match):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert match in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "x").exists()


@pytest.mark.parametrize("content, extra, match", [
    ("0,0\n1,1,1\n", [], r"row 2: must have 2 columns \(one angle \[rad\] per joint of robot planar2\), got 3"),
    ("0,0\n5,0\n", ["--times", "0,1"], r"joint 1"),  # outside planar2's |q| <= pi
    ("0,0,0\n1,1,1\n", [], r"row 1: must have 2 columns .*, got 3"),
    ("0,0\n1,1\n", ["--times", "0,0"], r"times\[1\]: must be strictly increasing"),
    ("0,0\n1,1\n", ["--method", "linear", "--times", "0,1"], "valid: cubic, quintic, bspline5"),
])
def test_bad_waypoint_files(tmp_path, capsys, content, extra, match):
    wp = tmp_path / "wp.csv"
    wp.write_text(content)
    out = tmp_path / "t.csv"
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", str(wp), "--out", str(out), *extra)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert __import__("re").search(match, err), err
    assert not out.exists()


def test_unreachable_cartesian_waypoint(tmp_path, capsys):
    wp = tmp_path / "xyz.csv"
    wp.write_text("0.4,0,0.4\n5,5,5\n")
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", str(wp), "--cartesian", "--out", str(tmp_path / "t.csv"))
    assert code == 2 and "row 2" in err and "unreachable" in err and "the closest point found is" in err


def test_unparsable_urdf_robot_is_one_line_on_the_real_stderr(tmp_path, capfd):
    # urdfdom writes to file descriptor 2 directly, so check at fd level (capfd).
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    wp = tmp_path / "wp.csv"
    wp.write_text("0,0\n1,1\n")
    code = main(["plan", "--robot", str(bad), "--waypoints", str(wp), "--out", str(tmp_path / "t.csv")])
    out, err = capfd.readouterr()
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("armtrack: error: path: cannot parse URDF")
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("extra, match", [
    (["--dt", "1e-12"], r"--dt: 1e-12 s over the 1 s plan gives 1e\+12 samples"),
    (["--times", "0,1e-300"], r"times: the shortest segment \(1e-300 s\) is too short"),
])
def test_sizes_that_would_crash_are_user_errors(tmp_path, capsys, extra, match):
    wp = tmp_path / "wp.csv"
    wp.write_text("0,0\n1,1\n")
    out = tmp_path / "t.csv"
    args = ["plan", "--robot", "planar2", "--waypoints", str(wp), "--out", str(out)]
    if "--times" not in extra:
        args += ["--times", "0,1"]
    code, _, err = run(capsys, *args, *extra)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert __import__("re").search(match, err), err
    assert not out.exists() and list(tmp_path.iterdir()) == [wp]  # no temp file left behind


def test_rectangle_refuses_a_spacing_that_would_exhaust_memory(tmp_path, capsys):
    code, _, err = run(capsys, "rectangle", "--spacing-cm", "1e-9", "--out", str(tmp_path / "r"))
    assert code == 2 and "--spacing-cm: 1e-09" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("extra, match", [
    (["--plot", "nodir/x.png"], "--plot: folder 'nodir' does not exist"),
    (["--plot", "x.txt"], "--plot: must name a .png file, got 'x.txt'"),
    (["--speed-fraction", "0"], "--speed-fraction: must be > 0, got 0.0"),
    (["--max-velocity", "nan"], r"--max-velocity\[0\] \(joint 1\): must be finite"),
    (["--max-velocity", "1,2,3"], r"--max-velocity: must have shape \(2,\)"),
])
def test_bad_plan_options_name_the_option_and_write_nothing(tmp_path, monkeypatch, capsys, extra, match):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wp.csv").write_text("0,0\n0.5,-0.3\n")
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", "wp.csv", "--out", "t.csv", *extra)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert __import__("re").search(match, err), err
    assert not (tmp_path / "t.csv").exists()


def test_single_max_velocity_applies_to_every_joint_and_files_are_readable(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wp.csv").write_text("0,0\n0.5,-0.3\n")
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", "wp.csv", "--out", "t.csv",
                       "--max-velocity", "0.25", "--method", "cubic")
    assert code == 0, err
    t = np.loadtxt(tmp_path / "t.csv", delimiter=",", skiprows=1)[:, 0]
    assert t[-1] == pytest.approx(3.0)  # 0.5 rad at a peak 0.25 rad/s: cubic peak = 1.5 × mean
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "t.csv").stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600


def test_bad_q0_is_named(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "xyz.csv").write_text("0.4,0,0.4\n")
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", "xyz.csv", "--cartesian", "--q0", "0,0", "--out", "t.csv")
    assert code == 2 and err.startswith("armtrack: error: --q0: must have shape (6,)"), err
