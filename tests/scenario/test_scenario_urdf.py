"""Scenario files on URDF arms: the robot table, the shipped Panda example with every
controller, and resolved files that re-run from any folder."""

import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from armtrack import control
from armtrack.scenario import ScenarioError, builtin_scenario_path, load_scenario, parse_scenario, resolve

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "robots" / "fixtures"


def _panda_short(duration_s=0.3) -> dict:
    data = tomllib.loads(builtin_scenario_path("panda_tracking").read_text())
    data["duration_s"] = duration_s
    data["events"] = [{"time_s": 0.1, "kind": "payload_mass_kg", "value": 0.5}]
    data["metrics"] = {}
    return data


def test_panda_example_is_the_7dof_arm_with_rotor_inertia():
    sc = load_scenario(ROOT / "examples" / "panda_tracking.toml")
    assert sc.robot.dof == 7 and sc.robot.tool_frame == "panda_hand_tcp" and sc.robot.base_frame == "panda_link0"
    np.testing.assert_array_equal(sc.robot.armature, np.full(7, 0.1))
    assert (ROOT / "examples" / "panda_tracking.toml").read_bytes() == builtin_scenario_path("panda_tracking").read_bytes()


# the built-in controllers: a test elsewhere registers a constant-torque one of its own
@pytest.mark.parametrize("controller", control.names(builtin=True))
def test_panda_scenario_simulates_with_every_controller(controller):
    sc = resolve(parse_scenario(_panda_short(1.0))).with_controller(controller)
    res = sc.run()
    assert res.status.value == "ok" and res.t[-1] == pytest.approx(1.0)
    err = np.abs(res.q - res.q_ref)
    assert err[-1].max() < err[0].max()  # the 0.02 rad initial offset shrinks


def test_robot_table_options_reach_from_urdf(tmp_path):
    data = _panda_short()
    data["robot"] = {
        "urdf": "package://armtrack/robots/data/panda/panda.urdf",
        "tool_frame": "panda_hand",
        "locked": {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
    }
    sc = resolve(parse_scenario(data))
    assert sc.robot.tool_frame == "panda_hand" and "panda_finger_joint1=0.04" in sc.robot.source


def test_resolved_urdf_scenario_reruns_from_any_folder(tmp_path, monkeypatch):
    """A relative URDF path is relative to the scenario file; the resolved file stores it absolute."""
    work = tmp_path / "project"
    (work / "robots").mkdir(parents=True)
    shutil.copy(FIXTURES / "ur5" / "ur5_robot.urdf", work / "robots" / "ur5.urdf")
    data = {
        "robot": {"urdf": "robots/ur5.urdf", "tool_frame": "tool0"},
        "duration_s": 0.2,
        "reference": {"segment_s": 1.0, "waypoints": [[0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [0.2, -1.2, 1.2, 0.1, 0.4, 0.1]]},
        "armature_kgm2": 0.05,
        "controller": {"name": "pd"},
    }
    (work / "sc.toml").write_text(tomli_w.dumps(data))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sc = load_scenario(work / "sc.toml")
    resolved = sc.to_toml()
    robot = tomllib.loads(resolved)["robot"]
    assert robot == {"urdf": str((work / "robots" / "ur5.urdf").resolve()), "tool_frame": "tool0"}
    out = elsewhere / "deeper"
    out.mkdir()
    (out / "resolved.toml").write_text(resolved)
    again = load_scenario(out / "resolved.toml")
    assert again.to_toml() == resolved
    np.testing.assert_array_equal(again.run().q, sc.run().q)


def test_resolved_plain_urdf_string_becomes_absolute(tmp_path):
    shutil.copy(FIXTURES / "ur5" / "ur5_robot.urdf", tmp_path / "ur5.urdf")
    data = {"robot": "ur5.urdf", "duration_s": 0.1, "reference": {"segment_s": 1.0, "waypoints": [[0.0] * 6, [0.1] * 6]}}
    (tmp_path / "sc.toml").write_text(tomli_w.dumps(data))
    sc = load_scenario(tmp_path / "sc.toml")
    assert tomllib.loads(sc.to_toml())["robot"] == str((tmp_path / "ur5.urdf").resolve())


@pytest.mark.parametrize(
    "robot, expected",
    [
        ({"urdf": "package://armtrack/robots/data/panda/panda.urdf", "tool": "x"}, "robot.tool: unknown key; valid keys: joints, limits, locked, tool_frame, urdf"),
        ({"urdf": "package://armtrack/robots/data/panda/panda.urdf", "joints": ["panda_joint1", "nope"]}, "robot: joints[1]: must be a movable joint"),
        ({"urdf": str(FIXTURES / "solo12" / "solo12.urdf")}, "robot: path: must be a serial arm, got 4 branches"),
        ({"tool_frame": "tool0"}, "robot.urdf: required key is missing"),
    ],
)
def test_bad_robot_tables_name_the_key(robot, expected):
    data = _panda_short()
    data["robot"] = robot
    with pytest.raises(ScenarioError) as ei:
        resolve(parse_scenario(data))
    assert str(ei.value).startswith(expected), str(ei.value)


def test_scenario_robot_by_name_panda():
    data = _panda_short()
    data["robot"] = "panda"
    sc = resolve(parse_scenario(data))
    assert sc.robot.name == "panda" and sc.robot.dof == 7 and sc.robot.tool_frame == "panda_hand_tcp"
