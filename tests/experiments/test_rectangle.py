"""The rectangle benchmark end to end on ur5, checked against independent computations."""

import numpy as np
import pytest

from armtrack import robots
from armtrack.errors import InputError
from armtrack.experiments import rectangle


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


@pytest.fixture(scope="module")
def result(ur5):
    return rectangle.run(ur5)


def test_waypoints_lie_on_the_rectangle_and_the_branch_never_flips(ur5, result):
    rect = result.waypoint_times >= result.t_start_s
    corners = rectangle.CORNERS_CM / 100
    path = rectangle.rectangle_path(corners, result.t_start_s, result.edge_s)
    p_expected, _ = path(result.waypoint_times[rect])
    for q, p in zip(result.joint_waypoints[rect], p_expected):
        np.testing.assert_allclose(ur5.tool_position(q), p, atol=1e-8)
    # Every corner is a waypoint, and p1 is reached at t = 2 s.
    np.testing.assert_allclose(ur5.tool_position(result.joint_waypoints[1]), corners[0], atol=1e-8)
    assert result.waypoint_times[1] == 2.0 and result.waypoint_times[-1] == 10.0
    # No branch flip: neighbouring 5 cm waypoints stay close in joint space.
    assert result.max_waypoint_step_rad < 0.5
    np.testing.assert_array_equal(result.joint_waypoints[0], 0.0)


def test_half_centimetre_waypoints_step_less_than_005_rad(ur5):
    # docs/method.md §2: seeded position-only IK keeps UR5 joint steps between points 0.5 cm apart
    # below 0.05 rad, i.e. the branch never flips along the path.
    fine = rectangle.run(ur5, spacing_cm=0.5, methods=("bspline5",))
    assert len(fine.waypoint_times) > 230
    assert fine.max_waypoint_step_rad < 0.05


def test_ideal_velocity_matches_finite_differences_of_ideal_positions(result):
    t, q, dq = result.sample_times, result.ideal_q, result.ideal_dq
    fd = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    # Away from the corners (velocity jumps) the two agree closely.
    s = (t[1:-1] - result.t_start_s) / result.edge_s
    smooth = np.abs(s - np.round(s)) > 0.05
    np.testing.assert_allclose(dq[1:-1][smooth], fd[smooth], atol=5e-3)


def test_cartesian_error_is_fk_of_the_plan_against_the_path(ur5, result):
    corners = rectangle.CORNERS_CM / 100
    path = rectangle.rectangle_path(corners, result.t_start_s, result.edge_s)
    p, _ = path(result.sample_times)
    for name, r in result.methods.items():
        q = r.trajectory(result.sample_times)
        err = np.linalg.norm(np.array([ur5.fk(qq)[:3, 3] for qq in q]) - p, axis=1) * 100
        np.testing.assert_allclose(r.cartesian_error_cm, err, atol=1e-9)
        assert r.max_cartesian_error_cm == pytest.approx(err.max())
        # Plans pass through every waypoint, so the error vanishes at the corners.
        assert r.cartesian_error_cm[0] < 1e-6 and r.cartesian_error_cm[-1] < 1e-6


def test_result_shapes_and_serialisation(result):
    d = result.as_dict()
    assert set(d["methods"]) == {"cubic", "quintic", "bspline5"}
    for m in d["methods"].values():
        assert len(m["cartesian_error_cm"]) == 200
        assert len(m["mean_position_error_rad"]) == 6
        assert len(m["joint1_q"]) == len(m["joint1_t"])
        assert m["joint1_t"][0] == 2.0 and m["joint1_t"][-1] == 3.0


def test_denser_waypoints_reduce_the_path_error(ur5, result):
    dense = rectangle.run(ur5, spacing_cm=1.0, methods=("bspline5",))
    assert dense.methods["bspline5"].max_cartesian_error_cm < result.methods["bspline5"].max_cartesian_error_cm


@pytest.mark.parametrize("kw, match", [
    (dict(spacing_cm=0), "spacing_cm: must be > 0"),
    (dict(methods=("linear",)), "methods: unknown planner 'linear'"),
    (dict(n_samples=1), "n_samples"),
])
def test_bad_parameters(ur5, kw, match):
    with pytest.raises(InputError, match=match):
        rectangle.run(ur5, **kw)


@pytest.mark.parametrize("kw, match", [
    (dict(spacing_cm=1e-9), r"^spacing_cm: 1e-09 gives 1\.18e\+11 points on the 118 cm rectangle; at most 100000"),
    (dict(ik_grid_cm=1e-6), r"^ik_grid_cm: 1e-06 gives"),
    (dict(n_samples=10**9), r"^n_samples: 1000000000 gives"),
])
def test_sizes_that_would_exhaust_memory_are_refused(ur5, kw, match):
    with pytest.raises(InputError, match=match):
        rectangle.run(ur5, **kw)


def test_unreachable_rectangle_names_robot_time_and_point():
    from armtrack.errors import IKError

    # p4 lies 10.8 cm from the base axis, inside the PUMA 560's 15 cm shoulder offset.
    with pytest.raises(IKError, match=r"^robot: 'puma560' cannot follow the rectangle at t = [0-9.]+ s \(tool point .* cm\): target: .* unreachable by robot .puma560.: the closest point found is [0-9.e-]+ m away"):
        rectangle.run(robots.load("puma560"), methods=("bspline5",))


def test_rectangle_on_a_urdf_arm_states_its_base_frame_and_follows_the_offset():
    """The example-robot-data UR5 (base_link = DH base turned by pi about z) with
    base_offset = Rz(pi) tracks the rectangle the built-in ur5 tracks."""
    from pathlib import Path

    urdf = robots.from_urdf(Path(__file__).resolve().parents[1] / "robots" / "fixtures" / "ur5" / "ur5_robot.urdf")
    rz = np.diag([-1.0, -1.0, 1.0, 1.0])
    res = rectangle.run(urdf, spacing_cm=10.0, n_samples=20, ik_grid_cm=2.0, methods=("bspline5",), base_offset=rz)
    assert res.base_frame == "base_link" and res.as_dict()["base_frame"] == "base_link"
    np.testing.assert_allclose(res.corners_cm, rectangle.CORNERS_CM * [-1, -1, 1], atol=1e-12)
    way = res.joint_waypoints[1:]
    pts = np.array([urdf.tool_position(q) for q in way]) * 100.0
    np.testing.assert_allclose(pts[0], res.corners_cm[0], atol=1e-7)
    # every waypoint lies on the transformed rectangle's plane z = 40.1 cm
    np.testing.assert_allclose(pts[:, 2], 40.1, atol=1e-7)
    assert res.max_waypoint_step_rad < 1.0  # branch kept between neighbours
    with pytest.raises(InputError, match=r"^base_offset: must be a homogeneous rigid transform"):
        rectangle.run(urdf, base_offset=np.diag([2.0, 1.0, 1.0, 1.0]))


# ------------------------------------------------------------- the Cartesian straight-line row
def test_path_error_is_the_distance_from_the_rectangle():
    corners = rectangle.CORNERS_CM / 100
    on = np.array([corners[0], 0.5 * (corners[0] + corners[1]), corners[3] + [0.1, 0.0, 0.0]])
    np.testing.assert_allclose(rectangle.path_error_m(on, corners), 0.0, atol=1e-15)
    off = np.array([[0.4, 0.1, 0.501], [0.5, 0.3, 0.401]])  # 10 cm above edge p1-p2; beyond corner p2
    np.testing.assert_allclose(rectangle.path_error_m(off, corners), [0.1, np.hypot(0.1, 0.05)], rtol=1e-12)


def test_jerk_integral_over_the_whole_plan_is_the_measures_one(result):
    traj = result.methods["quintic"].trajectory
    whole = rectangle.jerk_squared_integral_between(traj, traj.t0, traj.tf)
    np.testing.assert_allclose(whole, traj.measures().jerk_squared_integral, rtol=1e-12)
    part = rectangle.jerk_squared_integral_between(traj, result.t_start_s, traj.tf)
    np.testing.assert_allclose(part, result.methods["quintic"].jerk_squared_integral_rectangle, rtol=1e-12)
    assert np.all(part < whole)


def test_the_cartesian_line_row_is_on_the_rectangle_timed_like_the_others(ur5, result):
    line = result.cartesian_line
    assert line.fraction == 1.0 and line.stop is None
    np.testing.assert_allclose(line.segment_durations_s, result.edge_s)  # 2 s per edge, like the others
    assert line.trajectory.t0 == result.t_start_s and line.trajectory.tf == pytest.approx(result.t_start_s + 4 * result.edge_s)
    assert line.max_sample_error_m <= 1e-6 and line.max_orientation_error_rad <= 1e-6
    assert line.max_path_error_cm <= 1e-2  # 1e-4 m between the 5 mm samples
    corners = rectangle.CORNERS_CM / 100
    t = np.linspace(line.trajectory.t0, line.trajectory.tf, 777)
    p = np.array([ur5.tool_position(q) for q in line.trajectory(t)])
    # the reported figure is the max over its grid: another grid finds the same to 1 %
    assert rectangle.path_error_m(p, corners).max() * 100 == pytest.approx(line.max_path_error_cm, rel=0.01)
    line.trajectory.check_limits(ur5.velocity_limit)
    np.testing.assert_allclose(line.jerk_squared_integral, line.trajectory.measures().jerk_squared_integral)


def test_every_row_reports_its_path_error_and_the_row_stays_out_of_methods(result):
    for r in result.methods.values():
        # the distance from the path is never more than from the ideal point at the same instant
        assert 0 < r.max_path_error_cm <= r.dense_cartesian_error_cm.max() + 1e-12
        assert r.max_path_error_cm > 100 * result.cartesian_line.max_path_error_cm
    d = result.as_dict()
    assert set(d["methods"]) == {"cubic", "quintic", "bspline5"}
    assert d["cartesian_line"]["fraction"] == 1.0 and "trajectory" not in d["cartesian_line"]
    assert len(d["cartesian_line"]["jerk_squared_integral"]) == 6
    assert rectangle.run(robots.load("ur5"), spacing_cm=10.0, n_samples=20, ik_grid_cm=2.0, methods=("bspline5",),
                         cartesian_line=False).cartesian_line is None
