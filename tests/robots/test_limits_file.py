"""Limits and listing (issue 29): MoveIt's joint_limits.yaml through ``limits_file=`` /
``--limits FILE``, each limit's origin, and the joint-type column of ``armtrack robots``."""

from pathlib import Path

import numpy as np
import pytest

import armtrack.robots as robots
from armtrack.cli import main
from armtrack.errors import InputError
from armtrack.robots.limits_file import read_joint_limits

FIX = Path(__file__).parent / "fixtures"
KINOVA = FIX / "kinova" / "kinova.urdf"
UR10 = FIX / "ur10" / "ur10_robot.urdf"

MOVEIT = """# joint_limits.yaml as moveit_setup_assistant writes it
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1
joint_limits:
  shoulder_pan_joint:
    has_velocity_limits: true
    max_velocity: 1.5
    has_acceleration_limits: true
    max_acceleration: 4.0
    has_jerk_limits: true
    max_jerk: 100
  elbow_joint:
    has_position_limits: true
    min_position: -2.5
    max_position: 2.0
    has_velocity_limits: false
    max_velocity: 0
    has_acceleration_limits: true
    max_acceleration: 3
    has_effort_limits: true
    max_effort: 150
  ee_fixed_joint:
    has_velocity_limits: true
    max_velocity: 1.0
"""


def _file(tmp_path, text, name="joint_limits.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_moveit_file_replaces_the_urdf_limits_it_declares(tmp_path):
    r = robots.from_urdf(UR10, limits_file=_file(tmp_path, MOVEIT))
    urdf = robots.from_urdf(UR10)
    assert r.velocity_limit[0] == 1.5 and r.velocity_limit[2] == urdf.velocity_limit[2]  # has_velocity_limits false
    assert r.acceleration_limit[0] == 4.0 and r.acceleration_limit[2] == 3.0 and np.isinf(r.acceleration_limit[1])
    assert r.jerk_limit[0] == 100.0 and np.isinf(r.jerk_limit[1:]).all()
    assert (r.position_lower[2], r.position_upper[2]) == (-2.5, 2.0)
    assert r.limit_origins["velocity"][:3] == ("limits file", "URDF", "URDF")
    assert r.limit_origins["lower"][2] == "limits file" and r.limit_origins["acceleration"][1] == "none"
    assert "limits file joint_limits.yaml" in r.limits_source
    # limits= overrides the file in turn
    r2 = robots.from_urdf(UR10, limits_file=_file(tmp_path, MOVEIT), limits={"shoulder_pan_joint": {"velocity": 1.0}})
    assert r2.velocity_limit[0] == 1.0 and r2.limit_origins["velocity"][0] == "limits="
    assert r2.acceleration_limit[0] == 4.0


def test_a_file_completes_a_urdf_for_the_time_optimal_planner(tmp_path):
    from armtrack.planning import plan_time_optimal

    acc = "".join(f"  {j}:\n    has_acceleration_limits: true\n    max_acceleration: 2.0\n" for j in robots.from_urdf(KINOVA).joint_names)
    r = robots.from_urdf(KINOVA, limits_file=_file(tmp_path, "joint_limits:\n" + acc))
    Q = np.array([[0.0, 2.9, 1.5, 0.0, 1.5, 0.0], [0.3, 3.0, 1.6, 0.2, 1.6, 0.1]])
    traj = plan_time_optimal(Q, robot=r)
    assert traj.measures().max_acceleration.max() <= 2.0 * (1 + 1e-6)


@pytest.mark.parametrize("text, match", [
    ("joint_limits:\n  elbow_joint:\n    has_velocity_limits: true\n    max_velocity: fast\n",
     r"joint_limits\.elbow_joint\.max_velocity: must be a finite number, got 'fast'"),
    ("joint_limits:\n  elbow_joint:\n    has_velocity_limits: true\n    max_velocity: -1\n",
     r"joint_limits\.elbow_joint\.max_velocity: must be > 0, got -1"),
    ("joint_limits:\n  elbow_joint:\n    has_acceleration_limits: yes please\n",
     r"joint_limits\.elbow_joint\.has_acceleration_limits: must be true or false"),
    ("joint_limits:\n  elbow_joint:\n    has_jerk_limits: true\n",
     r"joint_limits\.elbow_joint\.max_jerk: must be given, since has_jerk_limits is true"),
    ("joint_limits:\n  elbow_joint:\n    has_position_limits: true\n    min_position: 1\n    max_position: 0\n",
     r"joint_limits\.elbow_joint\.min_position: must be < max_position"),
    ("joint_limits:\n  elbow_joint:\n    max_velocty: 1\n", r"joint_limits\.elbow_joint\.max_velocty: unknown key"),
    ("joint_limits:\n  wrist_9_joint:\n    has_velocity_limits: true\n    max_velocity: 1\n",
     r"joint_limits\.wrist_9_joint: no such joint in URDF"),
    ("velocity: [1, 2\n", r"is not valid YAML"),
    ("- 1\n- 2\n", r"must hold a 'joint_limits:' table"),
    ("joint_limits: !!python/object/apply:os.system ['echo hi']\n", r"is not valid YAML"),  # safe_load: data only
])
def test_bad_files_refused_in_one_line_naming_joint_and_key(tmp_path, text, match):
    with pytest.raises(InputError, match=match) as ei:
        robots.from_urdf(UR10, limits_file=_file(tmp_path, text))
    assert "\n" not in str(ei.value)


def test_cli_limits_option_bad_value_one_line_exit_2(tmp_path, capsys):
    bad = _file(tmp_path, "joint_limits:\n  elbow_joint:\n    has_velocity_limits: true\n    max_velocity: .nan\n")
    (tmp_path / "w.csv").write_text("0,-1.5,1.5,-1.5,-1.5,0\n0.2,-1.4,1.4,-1.5,-1.5,0\n")
    for argv in (["robots", "--robot", str(UR10), "--limits", str(bad)],
                 ["plan", "--robot", str(UR10), "--limits", str(bad), "--waypoints", str(tmp_path / "w.csv"),
                  "--out", str(tmp_path / "p.csv")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1
        assert err.startswith("armtrack: error: --limits: ") and "joint_limits.elbow_joint.max_velocity" in err
    assert main(["robots", "--robot", "ur5", "--limits", str(bad)]) == 2
    assert "--limits: must be used with a URDF --robot" in capsys.readouterr().err


def test_cli_plan_uses_the_file_limits(tmp_path, capsys):
    f = _file(tmp_path, MOVEIT)
    (tmp_path / "w.csv").write_text("0,-1.5,1.5,-1.5,-1.5,0\n1.0,-1.5,1.5,-1.5,-1.5,0\n")
    assert main(["plan", "--robot", str(UR10), "--limits", str(f), "--waypoints", str(tmp_path / "w.csv"),
                 "--out", str(tmp_path / "p.csv"), "--speed-fraction", "1"]) == 0
    out = capsys.readouterr().out
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("1 "))
    assert float(row.split()[1]) == pytest.approx(1.5, rel=1e-6)  # the file's 1.5 rad/s, not the URDF's 2.16


def test_cli_robots_shows_joint_types_limits_and_their_origins(tmp_path, capsys):
    assert main(["robots", "--robot", str(KINOVA)]) == 0
    out = capsys.readouterr().out.splitlines()
    head = next(ln for ln in out if ln.startswith("joint "))
    assert head.split()[:2] == ["joint", "type"]
    j1 = next(ln for ln in out if ln.startswith("j2s6s200_joint_1 "))
    j2 = next(ln for ln in out if ln.startswith("j2s6s200_joint_2 "))
    assert j1.split()[1] == "continuous" and j2.split()[1] == "revolute"
    assert j1.split()[2:4] == ["-inf", "-"] and "0.6283 U" in j1
    assert any(ln.startswith("limit from: U URDF") for ln in out)
    assert main(["robots", "--robot", "panda"]) == 0
    out = capsys.readouterr().out
    assert "15 P" in out and "note: joint 'panda_finger_joint1' locked at 0: gripper joint" in out
    assert main(["robots", "--robot", "ur5"]) == 0
    assert "3.142 B" in capsys.readouterr().out


def test_read_joint_limits_only_declared_values(tmp_path):
    out = read_joint_limits(_file(tmp_path, MOVEIT))
    assert out == {"shoulder_pan_joint": {"velocity": 1.5, "acceleration": 4.0, "jerk": 100.0},
                   "elbow_joint": {"lower": -2.5, "upper": 2.0, "acceleration": 3.0},
                   "ee_fixed_joint": {"velocity": 1.0}}
