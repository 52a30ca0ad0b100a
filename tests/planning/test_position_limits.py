"""Position limits on every planned curve, checked exactly (extrema of each polynomial piece).

References: dense sampling of the curve (the exact extremum is never below the sampled
one and within round-off of a very dense sample), bounded scalar minimisation (scipy)
around the sampled extremum, and a closed form (q = t - t² peaks at 1/4 at t = 1/2).
"""

import pickle

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from armtrack import LimitError, PositionLimitError, robots
from armtrack.planning import Trajectory, plan, plan_time_optimal, plan_within_velocity
from armtrack.planning.ros import write_ros_bag
from armtrack.planning.trajectory import POSITION_ATOL

PANDA = robots.from_urdf(robots.panda_urdf_path())


def panda_waypoints():
    """Five Panda waypoints, each >= 0.3 rad inside the limits, whose bspline5 at 0.9 of
    the speed limits reaches 5.191 rad on joint 6 (limit 3.7525) and -3.756 rad on joint 1."""
    lo, hi = PANDA.position_lower, PANDA.position_upper
    return np.random.default_rng(7).uniform(lo + 0.3, hi - 0.3, size=(5, PANDA.dof))


def panda_plan():
    return plan(None, panda_waypoints(), "bspline5", max_velocity=0.9 * PANDA.velocity_limit)


@pytest.mark.parametrize("method", ["cubic", "quintic", "bspline5"])
def test_exact_extrema_match_a_dense_sample_and_a_bounded_minimiser(method):
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.0, 1.0, size=(6, 3))
    traj = plan(np.cumsum(rng.uniform(0.5, 1.5, 6)) - 0.5, Q, method)
    ext = traj.position_extrema()
    t = np.linspace(traj.t0, traj.tf, 400_001)
    q = traj(t)
    assert np.all(ext.q_max >= q.max(axis=0)) and np.all(ext.q_min <= q.min(axis=0))
    # a step of 1.5e-5 s misses a smooth extremum by at most ~|q''| h² / 8, far below 1e-8
    np.testing.assert_allclose(ext.q_max, q.max(axis=0), atol=1e-8, rtol=0)
    np.testing.assert_allclose(ext.q_min, q.min(axis=0), atol=1e-8, rtol=0)
    # the reported times are where the curve takes those values
    for j in range(3):
        assert traj(ext.t_max[j])[j] == pytest.approx(ext.q_max[j], abs=1e-12)
        assert traj(ext.t_min[j])[j] == pytest.approx(ext.q_min[j], abs=1e-12)
        k = int(np.argmax(q[:, j]))
        lo_t, hi_t = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]
        best = minimize_scalar(lambda s: -traj(s)[j], bounds=(lo_t, hi_t), method="bounded",
                               options={"xatol": 1e-12})
        assert ext.q_max[j] >= -best.fun - 1e-13
        assert ext.q_max[j] == pytest.approx(-best.fun, abs=1e-11)


def test_the_panda_plan_reaches_far_outside_between_waypoints_and_the_check_says_where():
    traj = panda_plan()
    ext = traj.position_extrema()
    assert ext.q_max[5] == pytest.approx(5.191, abs=5e-4)  # limit 3.7525
    assert ext.q_min[0] == pytest.approx(-3.756, abs=5e-4)  # limit -2.8973
    # the sampled curve confirms it: this is not an artefact of the root finding
    s = traj.sample(0.001).q
    assert s[:, 5].max() > 5.19 and s[:, 5].max() <= ext.q_max[5]
    with pytest.raises(PositionLimitError) as info:
        traj.check_position_limits(PANDA.position_lower, PANDA.position_upper, joint_names=PANDA.joint_names)
    e = info.value
    assert isinstance(e, LimitError)
    assert (e.joint, e.limit_rad) == (5, pytest.approx(3.7525))
    assert e.value_rad == pytest.approx(ext.q_max[5]) and e.time_s == pytest.approx(ext.t_max[5])
    msg = str(e)
    for part in ("joint 6 (panda_joint6)", "5.19119 rad", f"t = {ext.t_max[5]:.6g} s", "3.7525", "above the upper",
                 "1 other joint outside", "plan_time_optimal", "add waypoints"):
        assert part in msg, (part, msg)
    assert "--" not in msg  # the library speaks of its API, not of command-line flags
    # the error travels through a process pool unchanged
    back = pickle.loads(pickle.dumps(e))
    assert (str(back), back.joint, back.time_s, back.fact) == (msg, e.joint, e.time_s, e.fact)


def test_the_hint_is_the_callers_and_the_fact_stays():
    with pytest.raises(PositionLimitError) as info:
        panda_plan().check_position_limits(PANDA.position_lower, PANDA.position_upper, hint="try --time-optimal")
    assert str(info.value) == info.value.fact + "; try --time-optimal"
    assert "(panda_joint6)" not in info.value.fact  # no names given


def test_the_time_optimal_plan_the_hint_points_to_stays_inside():
    Q = panda_waypoints()
    traj = plan_time_optimal(Q, 0.9 * PANDA.velocity_limit, 5.0, position_lower=PANDA.position_lower,
                             position_upper=PANDA.position_upper)
    traj.check_position_limits(PANDA.position_lower, PANDA.position_upper)
    q = traj.sample(0.001).q
    assert np.all(q >= PANDA.position_lower - POSITION_ATOL) and np.all(q <= PANDA.position_upper + POSITION_ATOL)


def test_a_curve_that_touches_a_limit_passes_and_one_that_passes_it_does_not():
    # cubic Hermite from 0 to 0 with end slopes +1 and -1 over [0, 1]: q = t - t², max 1/4 at t = 1/2
    traj = plan([0.0, 1.0], [[0.0], [0.0]], "cubic", v0=[1.0], vf=[-1.0])
    ext = traj.position_extrema()
    assert ext.q_max[0] == pytest.approx(0.25, abs=1e-15) and ext.t_max[0] == pytest.approx(0.5, abs=1e-12)
    traj.check_position_limits(0.0, 0.25)  # touches at 0.25 and at both ends at 0
    traj.check_position_limits([0.0], [0.25 - 0.5 * POSITION_ATOL])  # within the tolerance
    with pytest.raises(PositionLimitError, match=r"reaches 0\.25 rad at t = 0\.5 s"):
        traj.check_position_limits(0.0, 0.25 - 1e-7)
    # symmetric bspline5 through 0, 1, 0: its top is the middle waypoint exactly
    sym = plan([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], "bspline5")
    assert sym.position_extrema().q_max[0] == pytest.approx(1.0, abs=1e-12)
    sym.check_position_limits(-0.5, 1.0)
    with pytest.raises(PositionLimitError):
        sym.check_position_limits(-0.5, 1.0 - 1e-6)
    with pytest.raises(PositionLimitError, match="below the lower limit"):
        sym.check_position_limits(1e-6, np.inf)


def test_check_limits_checks_positions_too_and_unlimited_joints_are_free():
    traj = panda_plan()
    traj.check_limits(PANDA.velocity_limit)  # speeds are within the robot's
    with pytest.raises(PositionLimitError, match="joint 6"):
        traj.check_limits(PANDA.velocity_limit, position_lower=PANDA.position_lower,
                          position_upper=PANDA.position_upper)
    free = np.full(PANDA.dof, np.inf)
    traj.check_position_limits(-free, free)
    traj.check_position_limits(None, None)


def test_bad_limits_are_refused_by_name():
    traj = panda_plan()
    with pytest.raises(ValueError, match=r"position_lower\[2\] \(joint 3\): must be a number"):
        traj.check_position_limits([0, 0, np.nan, 0, 0, 0, 0], None)
    with pytest.raises(ValueError, match=r"position_upper: must have shape \(7,\)"):
        traj.check_position_limits(None, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"position_lower\[0\] \(joint 1\): must be <= position_upper"):
        traj.check_position_limits(np.ones(7), np.zeros(7))


def test_plan_and_plan_within_velocity_check_when_given_limits():
    Q = panda_waypoints()
    limits = dict(position_lower=PANDA.position_lower, position_upper=PANDA.position_upper,
                  joint_names=PANDA.joint_names)
    vmax = 0.9 * PANDA.velocity_limit
    plan(None, Q, "bspline5", max_velocity=vmax)  # unchanged without limits
    with pytest.raises(PositionLimitError, match=r"joint 6 \(panda_joint6\)"):
        plan(None, Q, "bspline5", max_velocity=vmax, **limits)
    with pytest.raises(PositionLimitError, match=r"joint 6 \(panda_joint6\)"):
        plan_within_velocity(Q, vmax, "bspline5", **limits)
    times = panda_plan().times
    with pytest.raises(PositionLimitError, match="joint 6"):
        plan(times, Q, "bspline5", position_lower=PANDA.position_lower, position_upper=PANDA.position_upper)
    # a plan that stays inside passes: a straight line between two inner points
    line = Q[[0, 1]]
    plan(None, line, "cubic", max_velocity=vmax, **limits)


def test_outputs_refuse_a_curve_outside_the_limits_and_write_nothing(tmp_path):
    traj = panda_plan()
    lim = dict(position_lower=PANDA.position_lower, position_upper=PANDA.position_upper)
    with pytest.raises(PositionLimitError, match=r"joint 6 \(panda_joint6\)"):
        traj.to_joint_trajectory(PANDA.joint_names, 0.01, **lim)
    with pytest.raises(PositionLimitError, match="joint 6"):
        traj.save(tmp_path / "p.json", **lim)
    with pytest.raises(PositionLimitError, match=r"joint 6 \(panda_joint6\).*; see the docs"):
        write_ros_bag(traj, tmp_path / "bag", PANDA.joint_names, 0.01, hint="see the docs", **lim)
    assert list(tmp_path.iterdir()) == []
    # without limits they write as before; inside the limits too
    traj.save(tmp_path / "p.json")
    assert Trajectory.load(tmp_path / "p.json").tf == traj.tf
    inside = plan(None, panda_waypoints()[[0, 1]], "cubic", max_velocity=PANDA.velocity_limit)
    write_ros_bag(inside, tmp_path / "bag", PANDA.joint_names, 0.01, **lim)
    assert (tmp_path / "bag" / "metadata.yaml").is_file()


@pytest.mark.parametrize("method", ["cubic", "quintic", "bspline5", "trapezoidal"])
def test_every_planner_checks_the_limits_it_is_given(method):
    # a trapezoidal profile rests at every waypoint and never overshoots: its top is the
    # highest waypoint, so a limit just below it must be refused and one at it accepted
    Q = [[0.0, 0.0], [0.8, -0.3], [0.2, 0.5]]
    traj = plan([0.0, 1.0, 2.0], Q, method)
    top = traj.position_extrema().q_max
    assert np.all(top >= [0.8, 0.5])
    plan([0.0, 1.0, 2.0], Q, method, position_lower=-1.0, position_upper=top)
    with pytest.raises(PositionLimitError, match=r"joint 1 .*above the upper limit"):
        plan([0.0, 1.0, 2.0], Q, method, position_lower=-1.0, position_upper=[top[0] - 1e-6, 10.0])
    if method == "trapezoidal":
        np.testing.assert_allclose(top, [0.8, 0.5], atol=1e-12)


# The tolerance is 1e-9 rad, as literal numbers: a test written against POSITION_ATOL itself
# would follow it if it were loosened.
@pytest.mark.parametrize("excess, refused", [
    (5e-9, True),     # refused today; a tolerance loosened to 1e-8 would let it pass
    (1.5e-9, True),   # just past the 1e-9 boundary
    (0.5e-9, False),  # within it: a curve that touches its limit, in floating point
])
def test_a_curve_past_its_limit_by_more_than_one_nanoradian_is_refused(excess, refused):
    assert POSITION_ATOL == 1e-9
    traj = plan([0.0, 1.0], [[0.0], [0.0]], "cubic", v0=[1.0], vf=[-1.0])  # q = t - t², max 0.25 at t = 0.5
    top = float(traj.position_extrema().q_max[0])
    assert abs(top - 0.25) < 1e-15
    for lo, hi, flipped in ((-1.0, top - excess, traj), (-top + excess, 1.0, None)):
        curve = traj if flipped is not None else plan([0.0, 1.0], [[0.0], [0.0]], "cubic", v0=[-1.0], vf=[1.0])
        if refused:
            with pytest.raises(PositionLimitError, match="joint 1"):
                curve.check_position_limits([lo], [hi])
        else:
            curve.check_position_limits([lo], [hi])


def _one_joint_urdf(tmp_path, upper: float):
    p = tmp_path / "one.urdf"
    p.write_text(
        '<?xml version="1.0"?>\n<robot name="one"><link name="base"/><link name="tool0"><inertial><mass value="1"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="tool0"/><axis xyz="0 0 1"/>'
        f'<limit lower="-3" upper="{upper!r}" effort="10" velocity="10"/></joint></robot>\n')
    return p


@pytest.mark.parametrize("excess, code", [(5e-9, 2), (1.5e-9, 2), (0.5e-9, 0)])
def test_armtrack_plan_refuses_a_plan_past_a_limit_by_5e_9_rad(tmp_path, capsys, excess, code):
    from armtrack.cli import main

    wp = tmp_path / "wp.csv"
    wp.write_text("0\n1\n1\n0\n")
    top = float(plan([0.0, 1.0, 2.0, 3.0], [[0.0], [1.0], [1.0], [0.0]], "bspline5").position_extrema().q_max[0])
    urdf = _one_joint_urdf(tmp_path, top - excess)
    rc = main(["plan", "--robot", str(urdf), "--waypoints", str(wp), "--method", "bspline5", "--times", "0,1,2,3",
               "--out", str(tmp_path / "p.csv")])
    err = capsys.readouterr().err
    assert rc == code, err
    if code:
        assert err.count("\n") == 1 and "joint 1" in err and "upper limit" in err
