"""Frames and chains (issue 29): a tool frame named like a joint and a link resolves to the
link; the arm is the path from the base to the tool frame (else the longest path of movable
joints, ties refused); a name pattern never locks a joint that carries the gripper; every
locked joint is said, with why. Fixtures in tests/robots/fixtures/chains (written for these
tests, shaped like Unitree Z1's tip and the SO-101 arm)."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armtrack.robots as robots
from armtrack.errors import InputError

FIX = Path(__file__).parent / "fixtures" / "chains"
Z1 = FIX / "z1_like.urdf"
SO101 = FIX / "so101_like.urdf"
MAST = FIX / "arm_and_mast.urdf"


def test_z1_tool_frame_shared_by_joint_and_link_resolves_to_the_link():
    full = pin.buildModelFromUrdf(str(Z1))
    with pytest.raises(Exception, match="Several frames match"):  # what Pinocchio alone does
        full.getFrameId("gripperStator")
    r = robots.from_urdf(Z1, tool_frame="gripperStator")
    assert r.joint_names == ("joint1", "joint2", "joint3") and r.tool_frame == "gripperStator"
    link = full.frames[full.getFrameId("gripperStator", pin.FrameType.BODY)]
    q = np.array([0.3, -0.4, 0.5])
    data = full.createData()
    qf = np.concatenate([q, [0.0]])
    pin.framesForwardKinematics(full, data, qf)
    np.testing.assert_allclose(r.fk(q), data.oMf[full.getFrameId("gripperStator", pin.FrameType.BODY)].homogeneous,
                               atol=1e-14)
    assert link.type == pin.FrameType.BODY
    assert any("'gripperStator' names both a joint and a link" in n and "the link's frame is used" in n for n in r.notes)
    assert all("\n" not in n for n in r.notes)


def test_z1_gripper_joint_locked_and_said_why():
    r = robots.from_urdf(Z1)
    assert r.dof == 3 and r.tool_frame == "gripperStator"
    assert r.notes == ("joint 'jointGripper' locked at 0: gripper joint: its name holds 'gripper'",)


def test_so101_wrist_roll_carrying_gripper_link_stays_in_the_arm():
    r = robots.from_urdf(SO101)
    assert r.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")
    assert r.tool_frame == "gripper_frame_link"
    assert r.notes == ("joint 'gripper' locked at 0: gripper joint: its name holds 'gripper'",)


def test_tool_frame_sets_the_chain_and_names_never_lock_a_joint_on_it():
    # the jaw's link as the tool: the jaw joint "gripper" is on the path, so it is actuated
    r = robots.from_urdf(SO101, tool_frame="moving_jaw_so101_v1_link")
    assert r.joint_names[-1] == "gripper" and r.dof == 6 and r.notes == ()
    # a frame part-way up the arm: the joints below it are locked, off the path
    r = robots.from_urdf(SO101, tool_frame="upper_arm_link")
    assert r.joint_names == ("shoulder_pan", "shoulder_lift")
    assert "joint 'elbow_flex' locked at 0: off the path from the base to tool frame 'upper_arm_link'" in r.notes
    assert len(r.notes) == 4


def test_longest_path_wins_and_the_shorter_branch_is_locked():
    r = robots.from_urdf(MAST)
    assert r.joint_names == ("arm_1", "arm_2", "arm_3")
    assert r.notes == ("joint 'mast_pan' locked at 0: off the longest chain arm_1..arm_3",)
    r = robots.from_urdf(MAST, tool_frame="mast")
    assert r.joint_names == ("mast_pan",)


def test_tied_longest_paths_refused_in_one_line(tmp_path):
    text = MAST.read_text().replace('<joint name="mast_pan"', '<joint name="mast_pan"')
    extra = ('<joint name="mast_tilt" type="revolute"><parent link="mast"/><child link="mast_2"/><axis xyz="0 1 0"/>'
             '<limit lower="-1" upper="1" effort="5" velocity="1"/></joint><link name="mast_2"/>'
             '<joint name="mast_roll" type="revolute"><parent link="mast_2"/><child link="mast_3"/><axis xyz="1 0 0"/>'
             '<limit lower="-1" upper="1" effort="5" velocity="1"/></joint><link name="mast_3"/>')
    p = tmp_path / "tie.urdf"
    p.write_text(text.replace("</robot>", extra + "</robot>"))
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    msg = str(ei.value)
    assert "\n" not in msg
    assert "must be a serial arm, got 2 branches" in msg and "2 of them longest (3 joints)" in msg
    assert "mast_pan..mast_roll" in msg and "arm_1..arm_3" in msg


def test_two_links_cannot_clash_but_a_missing_tool_frame_is_named():
    with pytest.raises(InputError, match="tool_frame: must be a frame of URDF .* got 'nope'"):
        robots.from_urdf(Z1, tool_frame="nope")
    with pytest.raises(InputError, match="tool_frame: must be carried by a movable joint, got 'link00'"):
        robots.from_urdf(Z1, tool_frame="link00")


def test_cli_robots_says_locked_joints_and_the_tool_frame_choice(capsys):
    from armtrack.cli import main

    assert main(["robots", "--robot", str(Z1), "--tool-frame", "gripperStator"]) == 0
    out = capsys.readouterr().out
    assert "note: tool frame 'gripperStator' names both a joint and a link" in out
    assert "note: joint 'jointGripper' locked at 0: off the path from the base to tool frame 'gripperStator'" in out
