"""CLI on URDF arms: --tool-frame/--joints, the robots listing with base frames, refusals
in one line, the rectangle's base frame and base offset."""

import json
from pathlib import Path

import numpy as np

from armtrack import robots
from armtrack.cli import main

FIX = Path(__file__).resolve().parents[1] / "robots" / "fixtures"
PANDA = str(robots.panda_urdf_path())


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_lists_base_frames(capsys):
    code, out, _ = run(capsys, "robots")
    assert code == 0
    assert "base frame" in out.splitlines()[0]
    assert "DH frame 0 (joint 1 axis = z)" in out


def test_robots_describes_a_urdf_arm(capsys):
    code, out, _ = run(capsys, "robots", "--robot", PANDA)
    assert code == 0
    assert out.startswith("panda.urdf: 7 joints, base frame panda_link0, tool frame panda_hand_tcp\n")
    assert "panda_joint4" in out and "-0.0698" in out
    code, out, _ = run(capsys, "robots", "--robot", PANDA, "--tool-frame", "panda_hand", "--joints",
                       ",".join(f"panda_joint{k}" for k in range(1, 7)))
    assert code == 0 and out.startswith("panda.urdf: 6 joints, base frame panda_link0, tool frame panda_hand")


def test_solo12_refused_in_one_line(capsys):
    code, out, err = run(capsys, "robots", "--robot", str(FIX / "solo12" / "solo12.urdf"))
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("armtrack: error: path: must be a serial arm, got 4 branches")
    code, out, err = run(capsys, "robots", "--robot", str(FIX / "solo12" / "solo12.urdf"), "--joints", "FL_HAA,FL_HFE,FL_KFE")
    assert code == 0 and "3 joints" in out and "tool frame FL_FOOT" in out


def test_urdf_options_refused_for_builtin_robots(capsys):
    code, _, err = run(capsys, "robots", "--robot", "ur5", "--tool-frame", "tool0")
    assert code == 2 and err == "armtrack: error: --tool-frame: must be used with a URDF --robot, got 'tool0' with built-in robot 'ur5'\n"


def test_plan_cartesian_on_panda_with_tool_frame(tmp_path, capsys):
    panda = robots.from_urdf(PANDA, tool_frame="panda_hand")
    from armtrack.robots.ik import default_seed

    q = default_seed(panda)
    p0 = panda.tool_position(q)
    wp = tmp_path / "wp.csv"
    wp.write_text("\n".join(",".join(f"{v:.6f}" for v in p0 + d) for d in ([0, 0, 0], [0.05, 0, 0], [0.05, 0.05, 0])) + "\n")
    out = tmp_path / "traj.csv"
    code, text, err = run(capsys, "plan", "--robot", PANDA, "--tool-frame", "panda_hand", "--cartesian",
                          "--waypoints", str(wp), "--times", "0,1,2", "--out", str(out))
    assert code == 0, err
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    q_end = data[-1, 1:8]
    np.testing.assert_allclose(panda.tool_position(q_end), p0 + [0.05, 0.05, 0], atol=1e-6)
    panda.check_joint_positions(data[:, 1:8])


def test_rectangle_states_base_frame_and_moves_corners(tmp_path, capsys):
    code, out, err = run(capsys, "rectangle", "--robot", str(FIX / "ur5" / "ur5_robot.urdf"), "--base-offset", "0,0,0,180",
                         "--spacing-cm", "10", "--out", str(tmp_path / "r"))
    assert code == 0, err
    res = json.loads((tmp_path / "r" / "rectangle.json").read_text())
    assert res["base_frame"] == "base_link" and res["robot"] == "ur5_robot.urdf"
    np.testing.assert_allclose(res["corners_cm"][0], [-40.0, 4.0, 40.1], atol=1e-9)
    np.testing.assert_allclose(res["corners_cm_paper_frame"][0], [40.0, -4.0, 40.1])
    urdf = robots.from_urdf(FIX / "ur5" / "ur5_robot.urdf")
    q_p1 = np.array(res["joint_waypoints_rad"][1])  # first waypoint after the start: corner p1
    np.testing.assert_allclose(urdf.tool_position(q_p1) * 100, res["corners_cm"][0], atol=1e-6)
    code, _, err = run(capsys, "rectangle", "--base-offset", "1,2", "--out", str(tmp_path / "x"))
    assert code == 2 and "--base-offset: must be x,y,z[,yaw_deg]" in err


def test_robot_by_name_and_by_package_path(capsys):
    """``--robot panda`` and ``--robot package://armtrack/...`` (its ``//`` kept) are the shipped Panda."""
    code, out, err = run(capsys, "robots", "--robot", "panda")
    assert code == 0 and out.startswith("panda: 7 joints, base frame panda_link0, tool frame panda_hand_tcp\n"), err
    code, out, err = run(capsys, "robots", "--robot", "package://armtrack/robots/data/panda/panda.urdf")
    assert code == 0 and out.startswith("panda.urdf: 7 joints, base frame panda_link0"), err
    code, out, _ = run(capsys, "robots")
    assert code == 0 and any(line.startswith("panda ") and " 7 " in line for line in out.splitlines())


def test_urdf_options_apply_to_the_panda_by_name(capsys):
    code, out, err = run(capsys, "robots", "--robot", "panda", "--tool-frame", "panda_hand",
                         "--joints", ",".join(f"panda_joint{k}" for k in range(1, 7)))
    assert code == 0 and out.startswith("panda: 6 joints, base frame panda_link0, tool frame panda_hand\n"), err
