"""Bad inputs raise armtrack errors naming the argument, the index and the value."""

import numpy as np
import pytest

import armtrack.robots as robots
from armtrack.errors import InputError, InputTypeError, LimitError


def test_unknown_robot_lists_valid_names():
    with pytest.raises(InputError) as ei:
        robots.load("ur10")
    assert str(ei.value) == "name: unknown robot 'ur10'; valid: panda, planar2, puma560, ur5"
    with pytest.raises(InputError, match=r"^name: unknown robot 'puma56' \(did you mean 'puma560'\?\)"):
        robots.load("puma56")
    with pytest.raises(InputTypeError):
        robots.load(5)


def test_wrong_shapes_and_non_finite(all_robots):
    rob = all_robots["ur5"]
    with pytest.raises(InputError, match=r"^q: must have shape \(6,\), got shape \(5,\)$"):
        rob.mass_matrix(np.zeros(5))
    with pytest.raises(InputError, match=r"^dq\[1\] \(joint 2\): must be finite, got nan$"):
        rob.coriolis_matrix(np.zeros(6), [0, np.nan, 0, 0, 0, 0])
    with pytest.raises(InputError, match=r"tau\[5\].*inf"):
        rob.forward_dynamics(np.zeros(6), np.zeros(6), [0, 0, 0, 0, 0, np.inf])
    with pytest.raises(InputError, match=r"ddq: must have shape"):
        rob.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros((6, 1)))
    with pytest.raises(InputTypeError, match="q"):
        rob.fk("zeros")
    with pytest.raises(InputError, match=r"q: must have shape \(6,\)"):
        rob.jacobian(np.zeros((2, 6)))
    with pytest.raises(InputError):
        rob.gravity([0.0] * 7)


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_bad_payload(bad, all_robots):
    with pytest.raises(InputError, match="mass_kg"):
        all_robots["planar2"].with_payload(bad)
    with pytest.raises(InputTypeError, match="mass_kg"):
        all_robots["planar2"].with_payload("2 kg")


def test_waypoints_outside_limits(all_robots):
    rob = all_robots["puma560"]
    Q = np.zeros((4, 6))
    rob.check_joint_positions(Q)  # inside: no error
    Q[2, 1] = -1.0  # joint 2 lower limit is -45 deg
    with pytest.raises(LimitError) as ei:
        rob.check_joint_positions(Q)
    msg = str(ei.value)
    assert "waypoints[2, 1]" in msg and "joint 2" in msg and "-1" in msg
    with pytest.raises(LimitError, match=r"q_start\[4\].*joint 5"):
        rob.check_joint_positions([0, 0, 0, 0, 2.0, 0], name="q_start")
    with pytest.raises(InputError, match="waypoints"):
        rob.check_joint_positions(np.zeros((3, 5)))
    with pytest.raises(InputError, match=r"^waypoints\[0, 3\] \(joint 4\): must be finite, got nan$"):
        rob.check_joint_positions([[0, 0, 0, np.nan, 0, 0]])
