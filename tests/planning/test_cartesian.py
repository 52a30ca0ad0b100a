"""plan_cartesian: the tool on straight lines between waypoint poses, as a joint trajectory."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation, Slerp

from armtrack import robots
from armtrack.errors import IKError, InputError
from armtrack.planning import Trajectory
from armtrack.planning.cartesian import DEFAULT_MAX_STEP, plan_cartesian, segment_pose
from armtrack.planning.poses import pose_matrices, read_tool_waypoints, rpy_matrix

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ur5_tool_poses.csv"
UR5 = robots.load("ur5")
# the rectangle benchmark's corners p1 p2 p3 p4 p1 [m]
CORNERS = np.array([[0.40, -0.04, 0.401], [0.40, 0.25, 0.401], [0.10, 0.25, 0.401], [0.10, -0.04, 0.401], [0.40, -0.04, 0.401]])


def _poses(R):
    return pose_matrices(CORNERS, np.repeat(R[None], len(CORNERS), axis=0))


@pytest.fixture(scope="module")
def rectangle():
    poses = read_tool_waypoints(EXAMPLE).poses
    traj, fraction, info = plan_cartesian(UR5, poses, return_info=True)
    return poses, traj, fraction, info


def _line_errors(poses, T_tool, seg_index):
    """Distance of a tool pose from segment seg_index (position on the line, orientation
    from scipy's Slerp at the same path parameter)."""
    a, b = poses[seg_index, :3, 3], poses[seg_index + 1, :3, 3]
    d = b - a
    s = float(np.clip((T_tool[:3, 3] - a) @ d / (d @ d), 0.0, 1.0))
    pos = float(np.linalg.norm(T_tool[:3, 3] - (a + s * d)))
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(poses[seg_index:seg_index + 2, :3, :3]))
    rot = float((slerp([s]) .inv() * Rotation.from_matrix(T_tool[:3, :3])).magnitude()[0])
    return pos, rot


def test_segment_pose_is_the_line_and_scipy_slerp():
    Ra, Rb = rpy_matrix(0.3, -0.2, 1.0), rpy_matrix(-2.0, 0.9, -2.5)
    pa, pb = np.array([0.1, 0.2, 0.3]), np.array([-0.4, 0.0, 0.5])
    s = np.linspace(0.0, 1.0, 11)
    T = segment_pose(pa, Ra, pb, Rb, s)
    np.testing.assert_allclose(T[:, :3, 3], pa + s[:, None] * (pb - pa), atol=1e-15)
    ref = Slerp([0.0, 1.0], Rotation.from_matrix([Ra, Rb]))(s).as_matrix()
    np.testing.assert_allclose(T[:, :3, :3], ref, atol=1e-12)


def test_the_rectangle_with_one_tool_orientation_is_achieved_whole(rectangle):
    poses, traj, fraction, info = rectangle
    assert fraction == 1.0 and info.stop is None
    assert traj.method == "cartesian_line" and traj.n_dof == 6
    np.testing.assert_allclose(traj(traj.times), traj.waypoints, atol=1e-12)
    # every step is at most max_step: 1.18 m of perimeter at 5 mm
    steps = np.linalg.norm(np.diff(info.sample_poses[:, :3, 3], axis=0), axis=1)
    assert steps.max() <= DEFAULT_MAX_STEP + 1e-12 and len(traj.times) == 237


def test_the_tool_is_on_the_segment_at_every_ik_sample(rectangle):
    poses, traj, _, info = rectangle
    corners = np.searchsorted(info.sample_times, np.cumsum(np.r_[0.0, info.segment_durations_s]) - 1e-12)
    worst_p = worst_r = 0.0
    for k, q in enumerate(traj.waypoints):
        seg = min(int(np.searchsorted(corners, k, side="right")) - 1, 3)
        p, r = _line_errors(poses, UR5.fk(q), seg)
        worst_p, worst_r = max(worst_p, p), max(worst_r, r)
    assert worst_p <= 1e-6 and worst_r <= 1e-6


def test_between_samples_the_tool_stays_within_1e_4_m_of_the_segment(rectangle):
    poses, traj, _, info = rectangle
    t = traj.times
    # the middle of every sample interval and three more points in each
    probe = (t[:-1, None] + np.diff(t)[:, None] * np.array([0.2, 0.4, 0.5, 0.8])).ravel()
    ends = np.cumsum(np.r_[0.0, info.segment_durations_s])
    worst_p = worst_r = 0.0
    for tt, q in zip(probe, traj(probe)):
        seg = min(int(np.searchsorted(ends, tt, side="right")) - 1, 3)
        p, r = _line_errors(poses, UR5.fk(q), seg)
        worst_p, worst_r = max(worst_p, p), max(worst_r, r)
    assert worst_p <= 1e-4 and worst_r <= 1e-6
    assert worst_p > 1e-9  # the interpolation is measured, not the samples again


def test_joint_derivatives_move_the_tool_along_the_line(rectangle):
    # J q̇ is the path twist times ds/dt, and the tool's acceleration (finite differences of
    # FK along the trajectory) is along the line: d²q/ds² carries the J̇ term exactly
    poses, traj, _, info = rectangle
    d = poses[1, :3, 3] - poses[0, :3, 3]
    ends = np.cumsum(np.r_[0.0, info.segment_durations_s])
    for tt in np.linspace(ends[0] + 0.05, ends[1] - 0.05, 7):
        q, dq = traj(tt), traj(tt, 1)
        v = UR5.jacobian(q) @ dq
        np.testing.assert_allclose(np.cross(v[:3], d) / np.linalg.norm(d), 0.0, atol=2e-5 * np.linalg.norm(v[:3]))
        np.testing.assert_allclose(v[3:], 0.0, atol=1e-5 * np.linalg.norm(v[:3]))  # one orientation held
        h = 1e-4
        p = [UR5.fk(traj(tt + k * h))[:3, 3] for k in (-1, 0, 1)]
        acc = (p[0] - 2 * p[1] + p[2]) / h**2
        np.testing.assert_allclose(np.cross(acc, d) / np.linalg.norm(d), 0.0, atol=1e-3 * max(1.0, np.linalg.norm(acc)))


def test_the_timing_keeps_the_limits_and_reaches_one(rectangle):
    _, traj, _, info = rectangle
    traj.check_limits(UR5.velocity_limit)
    m = traj.measures()
    assert np.max(m.max_velocity / UR5.velocity_limit) == pytest.approx(1.0, abs=1e-6)
    # rest at every corner
    corners = np.cumsum(np.r_[0.0, info.segment_durations_s])
    np.testing.assert_allclose(traj(corners, 1), 0.0, atol=1e-12)
    np.testing.assert_allclose(traj(corners, 2), 0.0, atol=1e-9)


def test_acceleration_tool_speed_and_segment_floor_are_kept():
    poses = read_tool_waypoints(EXAMPLE).poses
    traj, fraction = plan_cartesian(UR5, poses, max_acceleration=2.0, tool_speed=0.1)
    assert fraction == 1.0
    traj.check_limits(UR5.velocity_limit, np.full(6, 2.0))
    t = np.linspace(traj.t0, traj.tf, 4001)
    speed = np.array([np.linalg.norm((UR5.jacobian(q) @ dq)[:3]) for q, dq in zip(traj(t), traj(t, 1))])
    assert speed.max() <= 0.1 * (1 + 1e-4)
    slow, _, info = plan_cartesian(UR5, poses, min_segment_s=[3.0, 0.0, 0.0, 0.0], return_info=True)
    assert info.segment_durations_s[0] == 3.0
    turn = pose_matrices(CORNERS[:2] * [1, 0, 1] + [0, 0.1, 0], [rpy_matrix(0, -np.pi / 2, 0), rpy_matrix(0.5, -np.pi / 2, 0)])
    _, f, info = plan_cartesian(UR5, turn, tool_angular_speed=0.2, return_info=True)
    assert f == 1.0 and info.segment_durations_s[0] >= 1.875 * np.linalg.norm(pin.log3(turn[0, :3, :3].T @ turn[1, :3, :3])) / 0.2 - 1e-12


def test_a_singularity_on_the_way_stops_the_path_naming_sample_joint_and_jump():
    # tool pointing down: on the edge x = 0.10 m a joint would jump, the path stops there
    traj, fraction, info = plan_cartesian(UR5, _poses(rpy_matrix(np.pi, 0.0, 0.0)), return_info=True)
    assert 0.0 < fraction < 1.0
    stop = info.stop
    assert stop.segment == 2 and stop.joint is not None and stop.jump_rad > 0.1
    assert f"sample {stop.sample} of 236" in stop.message and f"joint {stop.joint + 1} would jump" in stop.message
    assert fraction == pytest.approx((stop.sample - 1) / 236)
    # the achieved part ends at rest on its last sample, no flip inside it
    assert len(traj.times) == stop.sample
    np.testing.assert_allclose(traj(traj.tf, 1), 0.0, atol=1e-12)
    assert np.max(np.abs(np.diff(traj.waypoints, axis=0))) <= 0.1
    # a looser threshold lets the same path go further
    _, further = plan_cartesian(UR5, _poses(rpy_matrix(np.pi, 0.0, 0.0)), jump_threshold=stop.jump_rad * 1.01)
    assert further > fraction


def test_position_only_waypoints_hold_the_start_orientation():
    traj, fraction, info = plan_cartesian(UR5, CORNERS[:3], return_info=True)
    assert fraction == 1.0
    R0 = info.sample_poses[0, :3, :3]
    q_first = UR5.ik(CORNERS[0], q0=np.zeros(6))
    np.testing.assert_allclose(R0, UR5.fk(q_first)[:3, :3], atol=1e-9)
    for q in traj.waypoints:
        assert np.linalg.norm(pin.log3(R0.T @ UR5.fk(q)[:3, :3])) <= 1e-6


def test_the_plan_feeds_the_joint_space_tools(rectangle, tmp_path):
    _, traj, _, _ = rectangle
    msg = traj.to_joint_trajectory(UR5.joint_names, 0.01)
    assert len(msg["points"]) == int(np.floor(traj.duration / 0.01 + 1e-9)) + 1 + (traj.duration % 0.01 > 1e-9)
    back = Trajectory.load(traj.save(tmp_path / "c.json"))
    t = np.linspace(traj.t0, traj.tf, 301)
    np.testing.assert_array_equal(back(t), traj(t))
    UR5.check_joint_positions(traj.sample(0.01).q)


@pytest.mark.parametrize(
    "robot, poses, kwargs, exc, match",
    [
        ("ur5", CORNERS, dict(max_step=0.0), InputError, r"^max_step: must be > 0, got 0.0"),
        ("ur5", CORNERS, dict(jump_threshold=-1.0), InputError, r"^jump_threshold: must be > 0"),
        ("ur5", CORNERS[:1], {}, InputError, r"^poses: must hold at least two waypoints"),
        ("ur5", np.zeros((3, 2)), {}, InputError, r"^poses: must have shape \(m, 3\)"),
        ("ur5", [[0.4, 0.0, np.nan], [0.4, 0.1, 0.4]], {}, InputError, r"^poses\[0\]: must be finite, got \[0.4, 0.0, nan\]"),
        ("ur5", np.repeat(np.diag([1.0, 1.0, 2.0, 1.0])[None], 2, axis=0), {}, InputError, r"^poses\[0\]: must be a proper rotation"),
        ("ur5", CORNERS, dict(min_segment_s=[1.0, 2.0]), InputError, r"^min_segment_s: must be a number or have shape \(4,\)"),
        ("ur5", CORNERS, dict(tool_speed=0.0), InputError, r"^tool_speed: must be > 0"),
        ("ur5", [[2.0, 0.0, 0.4], [0.4, 0.0, 0.4]], {}, IKError, r"unreachable"),
        ("planar2", CORNERS, {}, InputError, r"^robot: a Cartesian line needs full-pose IK, so at least 6 joints; 'planar2' has 2"),
    ],
)
def test_bad_input_names_the_argument(robot, poses, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        plan_cartesian(robots.load(robot), poses, **kwargs)


def test_a_waypoint_beyond_the_arms_reach_is_refused_by_index_before_any_line():
    from armtrack.robots.ik import reach

    ur5 = robots.load("ur5")
    centre, radius = reach(ur5)
    assert np.array_equal(centre, np.zeros(3)) and radius == pytest.approx(1.192509, abs=1e-9)  # Σ link offsets
    # the bound holds: no configuration puts the tool further from joint 1
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, size=(200, 6))
    assert max(np.linalg.norm(ur5.tool_position(qk)) for qk in q) <= radius
    with pytest.raises(IKError, match=r"^poses\[1\]: unreachable: the tool position \(5\.4, 0, 0\.4\) m is 5\.415 m from "
                                      r"the first joint of robot 'ur5', beyond its reach of 1\.193 m"):
        plan_cartesian(ur5, [[0.4, 0.0, 0.4], [5.4, 0.0, 0.4]])
