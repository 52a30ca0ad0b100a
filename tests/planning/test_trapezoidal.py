"""plan(..., "trapezoidal"): synchronised trapezoidal velocity profiles resting at every waypoint.

Reference: the Robotics Toolbox for Python's scalar ``trapezoidal(q0, qf, t, V)``. Its numbers
below were produced with roboticstoolbox-python 1.5.0 (installed in a separate venv,
``/work/venv-rtb``, not a dependency of armtrack) by::

    from roboticstoolbox import trapezoidal
    tg = trapezoidal(q0, qf, t, V)      # V = (qf - q0) / (T - tb), t = linspace(0, T, 9)
    tg.q, tg.qd, tg.qdd

given our duration T and cruise speed V; they are copied here so that the test needs no
Toolbox.
"""

import numpy as np
import pytest

from armtrack.errors import InputError
from armtrack.planning import Trajectory, plan
from armtrack.planning.trapezoidal import minimum_time_segments

# (q0, qf, T, tb, q, qd, qdd) at t = linspace(0, T, 9); RTB 1.5.0, trapezoidal(q0, qf, t, V)
RTB_SCALAR = [
    (0.3, -1.1, 2.0, 0.6666666666666666,
     [0.3, 0.25078124999999996, 0.10312499999999997, -0.13750000000000007, -0.4, -0.6625, -0.9031250000000002, -1.0507812500000004, -1.0999999999999996],
     [-0.0, -0.39375000000000004, -0.7875000000000001, -1.05, -1.05, -1.05, -0.7875000000000001, -0.3937499999999998, 0.0],
     [-1.5750000000000002, -1.5750000000000002, -1.5750000000000002, 0.0, 0.0, 0.0, 1.5750000000000002, 1.5750000000000002, 1.5750000000000002]),
    (-0.5, 2.25, 1.5, 0.4,
     [-0.5, -0.39013671875, -0.060546875, 0.40625, 0.875, 1.34375, 1.810546875, 2.14013671875, 2.25],
     [0.0, 1.171875, 2.34375, 2.5, 2.5, 2.5, 2.34375, 1.171875, 0.0],
     [6.25, 6.25, 6.25, 0.0, 0.0, 0.0, -6.25, -6.25, -6.25]),
    (1.0, 1.7, 0.8, 0.4,
     [1.0, 1.021875, 1.0875, 1.196875, 1.35, 1.5031249999999998, 1.6125000000000003, 1.678125, 1.6999999999999997],
     [0.0, 0.43749999999999994, 0.8749999999999999, 1.3125, 1.7499999999999998, 1.3125, 0.8749999999999996, 0.4375, 0.0],
     [4.374999999999999, 4.374999999999999, 4.374999999999999, 4.374999999999999, 4.374999999999999, -4.374999999999999, -4.374999999999999, -4.374999999999999, -4.374999999999999]),
    (0.0, 3.0, 3.0, 0.25,
     [0.0, 0.2727272727272728, 0.6818181818181819, 1.0909090909090908, 1.5, 1.9090909090909092, 2.318181818181818, 2.727272727272727, 3.0],
     [0.0, 1.0909090909090908, 1.0909090909090908, 1.0909090909090908, 1.0909090909090908, 1.0909090909090908, 1.0909090909090908, 1.0909090909090908, 0.0],
     [4.363636363636367, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -4.363636363636367]),
]

# Three joints, one segment, our fastest profile for vmax (1, 0.5, 2), amax (2, 3, 1):
# T = 1.95 s, tb = 0.75 s (by hand: ds/dt <= 1/1.2, d²s/dt² <= 1/0.9). RTB 1.5.0 per joint,
# trapezoidal(q0[j], qf[j], t, (qf[j] - q0[j]) / (T - tb)) at T_MULTI:
Q0_MULTI, QF_MULTI = np.array([0.2, 0.5, -1.0]), np.array([1.4, 0.1, -0.1])
T_MULTI = np.array([0.0, 0.1, 0.5, 0.7, 1.0, 1.3, 1.5, 1.9, 1.95])
RTB_MULTI = [
    [[0.2, 0.20666666666666667, 0.3666666666666667, 0.5266666666666666, 0.825, 1.118333333333333, 1.2649999999999997, 1.3983333333333334, 1.4], [0.0, 0.13333333333333333, 0.6666666666666666, 0.9333333333333332, 1.0, 0.8666666666666663, 0.5999999999999996, 0.06666666666666643, 0.0], [1.3333333333333333, 1.3333333333333333, 1.3333333333333333, 1.3333333333333333, 0.0, -1.3333333333333333, -1.3333333333333333, -1.3333333333333333, -1.3333333333333333]],
    [[0.5, 0.49777777777777776, 0.4444444444444444, 0.3911111111111111, 0.29166666666666663, 0.19388888888888894, 0.14500000000000002, 0.10055555555555551, 0.09999999999999998], [-0.0, -0.04444444444444446, -0.2222222222222223, -0.31111111111111117, -0.33333333333333337, -0.288888888888889, -0.20000000000000007, -0.022222222222222254, 0.0], [-0.4444444444444446, -0.4444444444444446, -0.4444444444444446, -0.4444444444444446, 0.0, 0.4444444444444446, 0.4444444444444446, 0.4444444444444446, 0.4444444444444446]],
    [[-1.0, -0.995, -0.875, -0.755, -0.53125, -0.3112499999999999, -0.2012499999999997, -0.10125000000000006, -0.09999999999999987], [0.0, 0.10000000000000003, 0.5000000000000001, 0.7000000000000001, 0.75, 0.6500000000000001, 0.44999999999999996, 0.050000000000000044, 0.0], [1.0000000000000002, 1.0000000000000002, 1.0000000000000002, 1.0000000000000002, 0.0, -1.0000000000000002, -1.0000000000000002, -1.0000000000000002, -1.0000000000000002]],
]


def _limits_for(dq, T, tb):
    """Caps whose fastest profile has duration T and blend tb for displacement dq."""
    if abs(T - 2 * tb) < 1e-12:  # triangle: the speed cap is out of reach
        return 10.0 * abs(dq) / tb, abs(dq) / tb**2
    v = abs(dq) / (T - tb)
    return v, v / tb


@pytest.mark.parametrize("case", RTB_SCALAR, ids=["given-times", "trapezoid", "triangle", "short-blend"])
def test_one_segment_equals_the_robotics_toolbox(case):
    q0, qf, T, tb, q_ref, qd_ref, qdd_ref = case
    if case is RTB_SCALAR[0]:  # times given: the blend is a third of the segment
        traj = plan([0.0, T], [[q0], [qf]], "trapezoidal")
    else:
        v, a = _limits_for(qf - q0, T, tb)
        traj = plan(None, [[q0], [qf]], "trapezoidal", max_velocity=v, max_acceleration=a)
    assert traj.duration == pytest.approx(T, rel=1e-12)
    t = np.linspace(0.0, traj.duration, 9)
    np.testing.assert_allclose(traj(t)[:, 0], q_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj(t, 1)[:, 0], qd_ref, rtol=0, atol=1e-12)
    # the acceleration steps at the blend ends; there RTB takes the left value, PPoly the right
    at_step = np.isclose(t, tb) | np.isclose(t, T - tb)
    np.testing.assert_allclose(traj(t, 2)[~at_step, 0], np.array(qdd_ref)[~at_step], rtol=0, atol=1e-12)


def test_joints_are_synchronised_and_each_equals_the_robotics_toolbox():
    traj = plan(None, [Q0_MULTI, QF_MULTI], "trapezoidal", max_velocity=[1.0, 0.5, 2.0], max_acceleration=[2.0, 3.0, 1.0])
    assert traj.duration == pytest.approx(1.95, rel=1e-12)
    for j, (q_ref, qd_ref, qdd_ref) in enumerate(RTB_MULTI):
        np.testing.assert_allclose(traj(T_MULTI)[:, j], q_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(traj(T_MULTI, 1)[:, j], qd_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(traj(T_MULTI, 2)[:, j], qdd_ref, rtol=0, atol=1e-12)


RNG = np.random.default_rng(3)
Q = np.cumsum(RNG.uniform(-1.0, 1.0, size=(6, 4)), axis=0)
VMAX = np.array([1.0, 0.6, 1.5, 2.0])
AMAX = np.array([2.0, 4.0, 1.0, 3.0])


def test_through_waypoints_at_rest_every_joint_arriving_together():
    traj = plan(None, Q, "trapezoidal", max_velocity=VMAX, max_acceleration=AMAX)
    np.testing.assert_allclose(traj(traj.times), Q, atol=1e-12)
    np.testing.assert_allclose(traj(traj.times, 1), 0.0, atol=1e-12)
    for i in range(len(Q) - 1):  # one normalised progress s(t) for every joint
        t = np.linspace(traj.times[i], traj.times[i + 1], 57)
        s = (traj(t) - Q[i]) / (Q[i + 1] - Q[i])
        np.testing.assert_allclose(s, s[:, :1].repeat(4, axis=1), atol=1e-12)
        assert np.all(np.diff(s[:, 0]) > 0)


def test_each_segment_is_the_fastest_within_the_caps():
    traj = plan(None, Q, "trapezoidal", max_velocity=VMAX, max_acceleration=AMAX)
    m = traj.measures()
    assert np.all(m.max_velocity <= VMAX * (1 + 1e-12)) and np.all(m.max_acceleration <= AMAX * (1 + 1e-12))
    traj.check_limits(VMAX, AMAX)
    for i in range(len(Q) - 1):  # on each segment some joint is at its acceleration cap
        seg = plan(None, Q[i:i + 2], "trapezoidal", max_velocity=VMAX, max_acceleration=AMAX)
        assert seg.duration == pytest.approx(np.diff(traj.times)[i], rel=1e-12)
        sm = seg.measures()
        assert np.max(sm.max_acceleration / AMAX) == pytest.approx(1.0, rel=1e-12)
        # and either some joint cruises at its speed cap or there is no cruise (triangle)
        d = np.abs(Q[i + 1] - Q[i])
        triangle = np.min(VMAX / d) ** 2 >= np.min(AMAX / d)
        assert triangle or np.max(sm.max_velocity / VMAX) == pytest.approx(1.0, rel=1e-12)


def test_a_segment_without_motion_and_short_segments_last_min_segment_s():
    Qr = np.array([[0.0, 0.0], [0.0, 0.0], [1e-6, 0.0]])
    T, tb = minimum_time_segments(Qr, 1.0, 1.0, 0.25)
    np.testing.assert_allclose(T, [0.25, 0.25])
    traj = plan(None, Qr, "trapezoidal", max_velocity=1.0, max_acceleration=1.0, min_segment_s=0.25)
    np.testing.assert_allclose(traj.times, [0.0, 0.25, 0.5])
    np.testing.assert_allclose(traj(traj.times), Qr, atol=1e-15)


def test_given_times_blend_a_third_and_the_file_round_trips(tmp_path):
    times = [0.0, 1.0, 2.5, 3.0]
    traj = plan(times, Q[:4], "trapezoidal")
    np.testing.assert_allclose(traj(traj.times), Q[:4], atol=1e-12)
    v = traj(0.5, 1)  # cruise at 1.5 times the mean speed
    np.testing.assert_allclose(v, 1.5 * (Q[1] - Q[0]) / 1.0, rtol=1e-12)
    back = Trajectory.load(traj.save(tmp_path / "t.json"))
    t = np.linspace(0, 3, 101)
    np.testing.assert_array_equal(back(t), traj(t))
    assert back.method == "trapezoidal"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(times=None, max_velocity=1.0), r"^max_acceleration: required by method 'trapezoidal'"),
        (dict(times=None, max_acceleration=1.0), r"^max_velocity: required by method 'trapezoidal'"),
        (dict(times=[0, 1, 2], max_velocity=1.0), r"^max_velocity/max_acceleration: used only when times is None"),
        (dict(times=[0, 1, 2], v0=[0.1, 0.0]), r"^v0: not supported by method 'trapezoidal' \(it rests"),
        (dict(times=None, max_velocity=1.0, max_acceleration=[1.0, -1.0]), r"^max_acceleration\[1\] \(joint 2\): must be > 0"),
        (dict(times=[0.0, 1e-300, 1.0]), r"^times: the shortest segment"),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    times = kwargs.pop("times")
    with pytest.raises(InputError, match=match):
        plan(times, [[0.0, 0.0], [1.0, 0.5], [0.0, 1.0]], "trapezoidal", **kwargs)


def test_max_acceleration_is_refused_by_the_interpolators():
    with pytest.raises(InputError, match=r"^max_acceleration: used only by method 'trapezoidal', not 'cubic'"):
        plan(None, [[0.0], [1.0]], "cubic", max_velocity=1.0, max_acceleration=1.0)
