"""armtrack plan --cartesian-line, full-pose --cartesian, --method trapezoidal and the
robots' published limits, through main()."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from armtrack import robots
from armtrack.cli import main
from armtrack.planning.poses import read_tool_waypoints

ROOT = Path(__file__).resolve().parents[2]
UR5 = robots.load("ur5")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _on_lines(points, corners):
    ends = np.vstack([corners, corners[:1]])
    best = np.full(len(points), np.inf)
    for a, b in zip(ends[:-1], ends[1:]):
        d = b - a
        s = np.clip((points - a) @ d / (d @ d), 0, 1)
        best = np.minimum(best, np.linalg.norm(points - a - s[:, None] * d, axis=1))
    return best


def test_done_when_the_example_plans_from_a_fresh_clone(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "p.csv"
    code, text, err = run(capsys, "plan", "--robot", "ur5", "--cartesian-line", "--waypoints", "examples/ur5_tool_poses.csv",
                          "--out", out)
    assert code == 0, err
    assert "cartesian line: 5 waypoints, 237 IK samples" in text
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    poses = read_tool_waypoints(ROOT / "examples" / "ur5_tool_poses.csv").poses
    T = np.array([UR5.fk(q) for q in data[::5, 1:7]])
    assert _on_lines(T[:, :3, 3], poses[:4, :3, 3]).max() <= 1e-4  # every 5 ms sample on the rectangle
    R0 = poses[0, :3, :3]
    assert max(np.linalg.norm(pin.log3(R0.T @ Tk[:3, :3])) for Tk in T) <= 1e-6
    assert np.all(np.abs(data[:, 7:13]) <= 0.5 * np.pi * (1 + 1e-9))  # half the speed limit by default
    np.testing.assert_allclose(data[[0, -1], 7:13], 0.0, atol=1e-12)  # from rest to rest


def test_a_joint_jump_writes_nothing_and_names_sample_joint_and_jump(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "p.csv"  # every target reachable: the jump is what stops the line
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--cartesian-line", "--waypoints", "examples/ur5_tool_poses.csv",
                       "--jump-threshold", "0.002", "--out", out)
    assert code == 2 and not out.exists()
    assert len(err.strip().splitlines()) == 1
    assert "--waypoints: 'examples/ur5_tool_poses.csv' rows 7 to 8: sample 1 of 236 (segment 1" in err
    assert "would jump" in err and "rad from the previous sample (jump_threshold 0.002 rad)" in err
    assert "nothing written" in err and "raise --jump-threshold" in err


def test_a_line_to_a_pose_out_of_reach_names_that_row_not_a_jump(tmp_path, capsys):
    wp = tmp_path / "down.csv"  # the rectangle with the tool pointing down: its corner (0.1, -0.04) is 0.108 m
    # from the base's axis, inside the UR5's shoulder offset (0.109 m), where no pose points the tool down
    wp.write_text("x,y,z,roll,pitch,yaw\n" + "".join(f"{x},{y},0.401,3.141592653589793,0,0\n" for x, y in
                  [(0.4, -0.04), (0.4, 0.25), (0.1, 0.25), (0.1, -0.04), (0.4, -0.04)]))
    out = tmp_path / "p.csv"
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--cartesian-line", "--waypoints", wp, "--out", out)
    assert code == 2 and not out.exists()
    assert len(err.strip().splitlines()) == 1
    assert f"--waypoints: {str(wp)!r} row 5: target: pose at (0.1, -0.04, 0.401) m unreachable by robot 'ur5'" in err
    assert "the line from row 4 stopped at sample " in err and " of 236 (segment 3" in err and "nothing written" in err
    assert "--jump-threshold" not in err


def test_position_only_line_and_bad_options(tmp_path, capsys):
    wp = tmp_path / "xyz.csv"
    wp.write_text("x,y,z\n0.40,-0.04,0.401\n0.40,0.05,0.401\n")
    out = tmp_path / "p.csv"
    code, text, err = run(capsys, "plan", "--robot", "ur5", "--cartesian-line", "--waypoints", wp, "--out", out,
                          "--tool-speed", "0.05", "--max-step", "0.01")
    assert code == 0, err
    assert "10 IK samples" in text  # 9 cm at 1 cm
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data[-1, 0] == pytest.approx(1.875 * 0.09 / 0.05, rel=1e-9)  # the tool speed sets the time
    for extra, match in ((["--max-step", "0"], "--max-step: must be > 0, got 0.0"),
                         (["--jump-threshold", "-1"], "--jump-threshold: must be > 0"),
                         (["--times", "0,1"], "--times: must not be given with --cartesian-line")):
        code, _, err = run(capsys, "plan", "--robot", "ur5", "--cartesian-line", "--waypoints", wp, "--out",
                           tmp_path / "q.csv", *extra)
        assert code == 2 and match in err, err


def test_full_pose_cartesian_waypoints_solve_full_pose_ik(tmp_path, capsys):
    wp = tmp_path / "poses.csv"
    wp.write_text("x,y,z,qx,qy,qz,qw\n0.40,-0.04,0.401,0,-0.7071067811865476,0,0.7071067811865476\n"
                  "0.40,0.05,0.401,0,-0.7071067811865476,0,0.7071067811865476\n0.30,0.05,0.45,0,-0.7071067811865476,0,0.7071067811865476\n")
    out = tmp_path / "p.csv"
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--cartesian", "--waypoints", wp, "--times", "0,1,2",
                       "--method", "quintic", "--out", out)
    assert code == 0, err
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    for row, T in zip(data[[0, 1000, 2000]], read_tool_waypoints(wp).poses):
        F = UR5.fk(row[1:7])
        np.testing.assert_allclose(F[:3, 3], T[:3, 3], atol=1e-9)
        assert np.linalg.norm(pin.log3(F[:3, :3].T @ T[:3, :3])) <= 1e-8


def test_trapezoidal_needs_an_acceleration_the_ur5_does_not_publish(tmp_path, capsys):
    wp = ROOT / "examples" / "ur5_waypoints.csv"
    out = tmp_path / "p.csv"
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", wp, "--method", "trapezoidal", "--out", out)
    assert code == 2 and not out.exists()
    assert "--max-acceleration: must be given with --method trapezoidal: robot 'ur5' carries no acceleration limits" in err
    assert "Universal Robots publish no joint acceleration or jerk limits" in err
    code, text, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", wp, "--method", "trapezoidal",
                          "--max-acceleration", "2", "--out", out)
    assert code == 0, err
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.abs(data[:, 13:19]).max() <= 2.0 * (1 + 1e-9)
    assert np.abs(data[:, 7:13]).max() <= 0.5 * np.pi * (1 + 1e-9)


def test_time_optimal_takes_the_pandas_published_limits(tmp_path, capsys):
    wp = tmp_path / "panda.csv"
    wp.write_text("0,0,0,-1.6,0,1.6,0.8\n0.5,0.3,-0.2,-1.2,0.3,1.9,0.4\n")
    code, text, err = run(capsys, "plan", "--robot", robots.panda_urdf_path(), "--waypoints", wp, "--time-optimal",
                          "--out", tmp_path / "p.csv")
    assert code == 0, err
    assert "/ 15 " in text and "/ 7500" in text  # joint 1's acceleration and jerk caps, Franka's


def test_an_unreachable_line_target_names_its_row_and_the_arms_reach(tmp_path, capsys):
    wp = tmp_path / "far.csv"
    wp.write_text("x,y,z\n0.4,-0.04,0.401\n5.4,-0.04,0.401\n")
    code = main(["plan", "--robot", "ur5", "--cartesian-line", "--waypoints", str(wp), "--q0", "3.14159,-1.5,1.5,-1.5,-1.5,0",
                 "--out", str(tmp_path / "p.csv")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "jump" not in err
    assert (f"--waypoints: {str(wp)!r} row 3: unreachable: the tool position (5.4, -0.04, 0.401) m is 5.415 m from the "
            "first joint of robot 'ur5', beyond its reach of 1.193 m") in err
    assert not (tmp_path / "p.csv").exists()


def test_a_line_stopped_short_of_a_target_it_cannot_reach_says_so(tmp_path, capsys):
    wp = tmp_path / "mid.csv"  # the last target is within the reach bound, but no configuration reaches it
    wp.write_text("x,y,z\n0.4,-0.04,0.401\n0.4,0.25,0.401\n1.1,-0.04,0.401\n")
    code = main(["plan", "--robot", "ur5", "--cartesian-line", "--waypoints", str(wp), "--q0", "3.14159,-1.5,1.5,-1.5,-1.5,0",
                 "--out", str(tmp_path / "p.csv")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--jump-threshold" not in err
    assert f"--waypoints: {str(wp)!r} row 4: target: (1.1, -0.04, 0.401) m unreachable by robot 'ur5'" in err


def test_degrees_in_a_pose_file_are_refused_naming_the_option_or_read_with_it(tmp_path, capsys):
    wp = tmp_path / "deg.csv"
    wp.write_text("x,y,z,roll,pitch,yaw\n0.4,-0.04,0.401,0,-90,0\n0.4,0.25,0.401,0,-90,0\n")
    argv = ["plan", "--robot", "ur5", "--cartesian", "--waypoints", str(wp), "--out", str(tmp_path / "p.csv")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "pitch = -90: can only be degrees" in err and "pass --degrees" in err and "degrees=True" not in err
    assert main(["plan", "--robot", "planar2", "--waypoints", str(wp), "--degrees", "--out", str(tmp_path / "q.csv")]) == 2
    assert "--degrees: reads roll, pitch and yaw of --cartesian" in capsys.readouterr().err
