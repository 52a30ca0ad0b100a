"""Limits as data: velocity, acceleration and jerk limits where their source publishes them."""

import numpy as np
import pytest

from armtrack import robots
from armtrack.errors import InputError
from armtrack.planning import plan_time_optimal

# Franka Control Interface documentation, "Robot and interface specifications", Panda
# joint-space limits (typed here from the table, independently of the package's data file)
FRANKA_DQ = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
FRANKA_DDQ = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
FRANKA_DDDQ = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]


@pytest.fixture(scope="module")
def panda():
    return robots.from_urdf(robots.panda_urdf_path())


def test_the_shipped_panda_carries_frankas_published_limits(panda):
    np.testing.assert_array_equal(panda.velocity_limit, FRANKA_DQ)
    np.testing.assert_array_equal(panda.acceleration_limit, FRANKA_DDQ)
    np.testing.assert_array_equal(panda.jerk_limit, FRANKA_DDDQ)
    assert "Franka Control Interface" in panda.limits_source
    assert not panda.acceleration_limit.flags.writeable
    np.testing.assert_array_equal(panda.with_payload(1.0).jerk_limit, FRANKA_DDDQ)  # kept by copies


@pytest.mark.parametrize("name, says", [("ur5", "Universal Robots publish no joint acceleration or jerk limits"),
                                        ("puma560", "no published joint acceleration or jerk limits"),
                                        ("planar2", "no acceleration or jerk limits are defined for planar2")])
def test_builtin_robots_carry_none_where_none_is_published(name, says):
    r = robots.load(name)
    assert r.acceleration_limit is None and r.jerk_limit is None
    assert says in r.limits_source


def test_limits_table_gives_acceleration_and_jerk_to_any_urdf(panda):
    r = robots.from_urdf(robots.panda_urdf_path(), limits={"panda_joint2": {"acceleration": 3.0, "jerk": 100.0}})
    assert r.acceleration_limit[1] == 3.0 and r.jerk_limit[1] == 100.0
    np.testing.assert_array_equal(np.delete(r.acceleration_limit, 1), np.delete(panda.acceleration_limit, 1))
    assert "overridden by limits=" in r.limits_source
    with pytest.raises(InputError, match=r"^limits\['panda_joint2'\].jerk: must be > 0"):
        robots.from_urdf(robots.panda_urdf_path(), limits={"panda_joint2": {"jerk": 0.0}})


def test_a_robot_refuses_a_non_positive_acceleration_limit():
    import dataclasses

    with pytest.raises(InputError, match=r"^acceleration_limit\[1\] \(joint 2\): must be > 0"):
        dataclasses.replace(robots.load("planar2"), acceleration_limit=[1.0, 0.0])


def test_plan_time_optimal_takes_the_robots_limits_by_default(panda):
    Q = np.array([[0.0, 0.0, 0.0, -1.6, 0.0, 1.6, 0.8], [0.5, 0.3, -0.2, -1.2, 0.3, 1.9, 0.4], [0.9, 0.1, 0.1, -1.9, -0.2, 1.4, 0.0]])
    by_default = plan_time_optimal(Q, robot=panda)
    explicit = plan_time_optimal(Q, FRANKA_DQ, FRANKA_DDQ, FRANKA_DDDQ,
                                 position_lower=panda.position_lower, position_upper=panda.position_upper)
    np.testing.assert_array_equal(by_default.times, explicit.times)
    by_default.check_limits(panda.velocity_limit, panda.acceleration_limit)
    assert np.all(by_default.measures().max_jerk <= np.array(FRANKA_DDDQ) * (1 + 1e-6))


def test_plan_time_optimal_names_a_limit_the_robot_does_not_carry():
    ur5 = robots.load("ur5")
    Q = np.array([np.zeros(6), np.full(6, 0.3)])
    with pytest.raises(InputError, match=r"^max_acceleration: not given, and robot 'ur5' carries no acceleration limits "
                                         r"\(.*Universal Robots publish no joint acceleration or jerk limits\); give max_acceleration"):
        plan_time_optimal(Q, robot=ur5)
    with pytest.raises(InputError, match=r"^max_acceleration: must be given .*or pass robot="):
        plan_time_optimal(Q, 1.0)
    traj = plan_time_optimal(Q, robot=ur5, max_acceleration=5.0)  # the robot's speeds, a given acceleration
    traj.check_limits(ur5.velocity_limit, np.full(6, 5.0))
