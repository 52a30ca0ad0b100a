"""Planners against independent references: closed forms, scipy built another way, calculus."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import quad
from scipy.interpolate import make_interp_spline

from armtrack.errors import InputError, InputTypeError, LimitError
from armtrack.planning import METHODS, allocate_times, plan

T = np.arange(12) * 2.0
Q = np.array(
    [
        [0, 0.6, 0.2, -0.4, 0.3, 0.8, 0.0, -0.6, 0.2, 0.5, -0.2, 0],
        [0, -0.4, 0.5, 0.8, -0.2, -0.6, 0.3, 0.7, -0.3, 0.0, 0.4, 0],
    ]
).T
RNG = np.random.default_rng(7)
T_IRR = np.cumsum(np.r_[0.0, RNG.uniform(0.3, 2.0, 8)])
Q_IRR = RNG.normal(size=(9, 3))
V0, VF = np.array([0.3, -0.2, 0.1]), np.array([-0.1, 0.4, 0.0])
A0, AF = np.array([1.0, -0.5, 0.2]), np.array([0.3, 0.0, -0.7])


def one_sided(traj, joint, nu, k):
    """Left and right limits of the nu-th derivative at breakpoint index k (interior)."""
    pp = traj.joint_ppoly(joint, nu)
    x, c = pp.x, pp.c
    h = x[k] - x[k - 1]
    left = np.polyval(c[:, k - 1], h)  # piece k-1 evaluated at its right end
    right = c[-1, k]  # piece k at its own origin
    return left, right


# ----------------------------------------------------------------------------- bspline5
def test_bspline5_interpolates_and_meets_boundary_conditions():
    tr = plan(T_IRR, Q_IRR, "bspline5", v0=V0, vf=VF, a0=A0, af=AF)
    np.testing.assert_allclose(tr(T_IRR), Q_IRR, atol=1e-12, rtol=0)
    np.testing.assert_allclose(tr(T_IRR[0], 1), V0, atol=1e-11)
    np.testing.assert_allclose(tr(T_IRR[-1], 1), VF, atol=1e-11)
    np.testing.assert_allclose(tr(T_IRR[0], 2), A0, atol=1e-10)
    np.testing.assert_allclose(tr(T_IRR[-1], 2), AF, atol=1e-10)


def test_bspline5_is_c4_at_every_interior_knot_and_not_c5():
    tr = plan(T_IRR, Q_IRR, "bspline5", v0=V0, vf=VF, a0=A0, af=AF)
    jumps5 = []
    for j in range(3):
        for k in range(1, len(T_IRR) - 1):
            for nu in range(1, 5):
                left, right = one_sided(tr, j, nu, k)
                assert abs(left - right) <= 1e-7 * max(1.0, abs(right)), (j, k, nu, left, right)
            jumps5.append(abs(np.subtract(*one_sided(tr, j, 5, k))))
    # The 5th derivative (piecewise constant) does jump: the check above can tell.
    assert max(jumps5) > 1e-3


def test_bspline5_matches_scipy_built_from_eq6_knots_in_normalised_time():
    # Build the paper's form independently: u = (t - t0)/T in [0, 1], explicit Eq. 6 knots,
    # boundary derivatives scaled by the chain rule (dq/du = T dq/dt).
    Tall = T_IRR[-1] - T_IRR[0]
    u = (T_IRR - T_IRR[0]) / Tall
    knots = np.r_[[0.0] * 6, u[1:-1], [1.0] * 6]
    ref = make_interp_spline(
        u, Q_IRR, k=5, t=knots,
        bc_type=([(1, V0 * Tall), (2, A0 * Tall**2)], [(1, VF * Tall), (2, AF * Tall**2)]),
    )
    tr = plan(T_IRR, Q_IRR, "bspline5", v0=V0, vf=VF, a0=A0, af=AF)
    ts = np.linspace(T_IRR[0], T_IRR[-1], 777)
    us = (ts - T_IRR[0]) / Tall
    for nu in range(4):
        np.testing.assert_allclose(tr(ts, nu), ref(us, nu) / Tall**nu, atol=1e-9 * 10**nu, rtol=1e-9)


# ----------------------------------------------------------------------------- quintic
def quintic_closed_form(q0, q1, v0, v1, a0, a1, Tseg):
    """Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines*, Eq. 2.5."""
    h = q1 - q0
    c = [
        q0,
        v0,
        a0 / 2,
        (20 * h - (8 * v1 + 12 * v0) * Tseg - (3 * a0 - a1) * Tseg**2) / (2 * Tseg**3),
        (-30 * h + (14 * v1 + 16 * v0) * Tseg + (3 * a0 - 2 * a1) * Tseg**2) / (2 * Tseg**4),
        (12 * h - 6 * (v1 + v0) * Tseg + (a1 - a0) * Tseg**2) / (2 * Tseg**5),
    ]
    return np.polynomial.Polynomial(c)


def test_two_point_quintic_equals_closed_form_with_nonzero_boundary_conditions():
    t0, t1 = 0.5, 2.1
    q0, q1 = np.array([0.2, -1.0]), np.array([1.1, 0.4])
    v0, v1 = np.array([0.5, -0.3]), np.array([-0.2, 0.8])
    a0, a1 = np.array([1.5, 0.0]), np.array([-2.0, 0.7])
    tr = plan([t0, t1], np.stack([q0, q1]), "quintic", v0=v0, vf=v1, a0=a0, af=a1)
    ts = np.linspace(t0, t1, 101)
    for j in range(2):
        p = quintic_closed_form(q0[j], q1[j], v0[j], v1[j], a0[j], a1[j], t1 - t0)
        for nu in range(4):
            np.testing.assert_allclose(tr(ts, nu)[:, j], p.deriv(nu)(ts - t0), atol=1e-10, rtol=1e-10)


def test_two_point_bspline5_is_the_same_quintic():
    q = np.array([[0.0], [1.0]])
    a = plan([0, 2], q, "bspline5", v0=[0.3], a0=[0.1], vf=[-0.2], af=[0.4])
    b = plan([0, 2], q, "quintic", v0=[0.3], a0=[0.1], vf=[-0.2], af=[0.4])
    ts = np.linspace(0, 2, 50)
    for nu in range(4):
        np.testing.assert_allclose(a(ts, nu), b(ts, nu), atol=1e-10)


# ----------------------------------------------------------------------------- via points
@pytest.mark.parametrize("method", ["cubic", "quintic"])
def test_explicit_via_velocities_are_hit(method):
    V = RNG.normal(size=Q_IRR.shape)
    tr = plan(T_IRR, Q_IRR, method, via_velocities=V)
    np.testing.assert_allclose(tr(T_IRR, 1), V, atol=1e-10)
    np.testing.assert_allclose(tr(T_IRR), Q_IRR, atol=1e-12)


def test_explicit_via_accelerations_are_hit_by_quintic():
    V = RNG.normal(size=Q_IRR.shape)
    A = RNG.normal(size=Q_IRR.shape)
    tr = plan(T_IRR, Q_IRR, "quintic", via_velocities=V, via_accelerations=A)
    np.testing.assert_allclose(tr(T_IRR, 2), A, atol=1e-9)


def test_heuristic_via_velocities_follow_craig():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    q = np.array([[0.0], [1.0], [3.0], [2.0]])
    tr = plan(t, q, "cubic")
    # slopes 1, 1, -1: mean at t=1, zero at the sign change at t=3.
    np.testing.assert_allclose(tr(t, 1)[:, 0], [0.0, 1.0, 0.0, 0.0], atol=1e-12)


def test_quintic_is_c2_and_cubic_is_c1():
    for method, order in (("cubic", 1), ("quintic", 2)):
        tr = plan(T_IRR, Q_IRR, method)
        for k in range(1, len(T_IRR) - 1):
            for nu in range(1, order + 1):
                left, right = one_sided(tr, 0, nu, k)
                assert abs(left - right) < 1e-9


# ----------------------------------------------------------------------------- properties
@st.composite
def problems(draw):
    m1 = draw(st.integers(2, 9))
    n = draw(st.integers(1, 4))
    steps = draw(arrays(float, m1 - 1, elements=st.floats(0.05, 5.0)))
    t0 = draw(st.floats(-10, 10))
    t = t0 + np.r_[0.0, np.cumsum(steps)]
    q = draw(arrays(float, (m1, n), elements=st.floats(-3, 3)))
    return t, q


@settings(max_examples=60, deadline=None)
@given(problems(), st.sampled_from(METHODS))
def test_every_method_interpolates_random_problems(problem, method):
    t, q = problem
    tr = plan(t, q, method)
    scale = 1 + np.abs(q).max()
    np.testing.assert_allclose(tr(t), q, atol=1e-9 * scale)
    np.testing.assert_allclose(tr(t[0], 1), 0, atol=1e-7 * scale / min(np.diff(t)))
    out = tr(np.linspace(t[0], t[-1], 33), 3)
    assert out.shape == (33, q.shape[1]) and np.all(np.isfinite(out))


@settings(max_examples=40, deadline=None)
@given(problems())
def test_bspline5_meets_end_conditions_on_random_problems(problem):
    t, q = problem
    tr = plan(t, q, "bspline5")
    h = min(np.diff(t))
    scale = (1 + np.abs(q).max()) / h**2
    for nu in (1, 2):
        np.testing.assert_allclose(tr([t[0], t[-1]], nu), 0, atol=1e-6 * scale)


# ----------------------------------------------------------------------------- evaluation
def test_shapes_and_sampling():
    tr = plan(T, Q, "bspline5")
    assert tr(3.0).shape == (2,)
    assert tr(np.array([1.0, 2.0, 3.0]), nu=2).shape == (3, 2)
    s = tr.sample(0.01)
    assert s.t[0] == 0 and s.t[-1] == pytest.approx(22.0) and s.q.shape == (len(s.t), 2)
    np.testing.assert_allclose(s.dq, tr(s.t, 1))
    assert tr.duration == 22.0 and tr.n_dof == 2
    with pytest.raises(ValueError):
        tr.times[0] = 1.0  # immutable


def test_derivatives_agree_with_finite_differences():
    tr = plan(T_IRR, Q_IRR, "bspline5")
    ts = np.linspace(T_IRR[0] + 0.01, T_IRR[-1] - 0.01, 40)
    h = 1e-5
    for nu in range(3):
        fd = (tr(ts + h, nu) - tr(ts - h, nu)) / (2 * h)
        np.testing.assert_allclose(tr(ts, nu + 1), fd, atol=1e-5 * 10**nu, rtol=1e-5)


def piecewise_dense_max(traj, joint, nu, per_piece=4001):
    """max |.| over a dense grid of every closed piece, each piece evaluated on its own."""
    pp = traj.joint_ppoly(joint, nu)
    best = 0.0
    for i in range(len(pp.x) - 1):
        s = np.linspace(0, pp.x[i + 1] - pp.x[i], per_piece)
        best = max(best, np.abs(np.polyval(pp.c[:, i], s)).max())
    return best


def test_measures_are_exact():
    tr = plan(T_IRR, Q_IRR, "quintic")
    m = tr.measures()
    for j in range(3):
        for nu, got in ((1, m.max_velocity), (2, m.max_acceleration), (3, m.max_jerk)):
            ref = piecewise_dense_max(tr, j, nu)
            assert got[j] >= ref - 1e-12
            assert got[j] == pytest.approx(ref, rel=1e-6)
        ref = sum(
            quad(lambda x: tr(x, 3)[j] ** 2, a, b, epsabs=1e-12)[0] for a, b in zip(T_IRR[:-1], T_IRR[1:])
        )
        assert m.jerk_squared_integral[j] == pytest.approx(ref, rel=1e-9)


def test_check_limits_names_joint_and_first_time():
    tr = plan(T, Q, "bspline5")
    tr.check_limits([10, 10], [100, 100])  # within limits: no error
    with pytest.raises(LimitError, match=r"joint 2 exceeds its velocity limit 0\.6 rad/s first at t = ") as ei:
        tr.check_limits([np.inf, 0.6])
    tv = float(str(ei.value).split("t = ")[1].split(" s")[0])
    dense = np.linspace(0, 22, 220001)
    first = dense[np.argmax(np.abs(tr(dense, 1)[:, 1]) > 0.6)]
    assert tv == pytest.approx(first, abs=2e-4)
    with pytest.raises(LimitError, match="acceleration"):
        tr.check_limits([np.inf, np.inf], [0.1, np.inf])


def test_time_allocation_from_max_velocity():
    q = np.array([[0.0, 0.0], [1.0, -0.5], [1.0, -0.5 + 1e-6], [0.0, 2.0]])
    t = allocate_times(q, [0.5, 1.0], min_segment_s=0.2)
    np.testing.assert_allclose(t, [0.0, 2.0, 2.2, 4.7 - 1e-6])
    # plan() without times stretches these (mean-speed) times uniformly until the exact
    # peak speed is within max_velocity (planning/timing.py, tested in test_timing.py)
    tr = plan(None, q, "quintic", max_velocity=[0.5, 1.0], min_segment_s=0.2)
    np.testing.assert_allclose(tr.times / tr.times[-1], t / t[-1], rtol=1e-12)
    assert np.all(tr.measures().max_velocity <= [0.5, 1.0]) and tr.times[-1] > t[-1]


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(times=[0, 1, 1, 2]), r"times\[2\]: must be strictly increasing"),
        (dict(times=[0, 1, np.nan, 2]), r"times\[2\]: must be finite"),
        (dict(times=[0, 1, 2]), r"times: must have shape \(4,\)"),
        (dict(waypoints=[[0, 0], [1, np.inf], [2, 2], [3, 3]]), r"waypoints\[1, 1\] \(joint 2\): must be finite"),
        (dict(waypoints=np.zeros((4, 2, 1))), r"waypoints: must have shape"),
        (dict(waypoints=[[0, 0]], times=[0]), "at least two waypoints"),
        (dict(v0=[0, 0, 0]), r"v0: must have shape \(2,\)"),
        (dict(af=[0]), r"af: must have shape \(2,\)"),
        (dict(method="linear"), r"method: unknown planner 'linear'; valid: cubic, quintic, bspline5"),
        (dict(times=None), "max_velocity is required"),
        (dict(method="cubic", via_velocities=np.zeros((3, 2))), r"via_velocities: must have shape \(4, 2\)"),
    ],
)
def test_bad_input_names_argument(kwargs, match):
    args = dict(times=[0, 1, 2, 3], waypoints=np.zeros((4, 2)), method="bspline5")
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        plan(args.pop("times"), args.pop("waypoints"), args.pop("method"), **args)


def test_bad_evaluation():
    tr = plan([0, 1, 2], np.zeros((3, 2)), "cubic")
    with pytest.raises(InputError, match=r"nu: must be 0, 1, 2 or 3, got 4"):
        tr(0.5, 4)
    with pytest.raises(InputTypeError, match="nu"):
        tr(0.5, 1.5)
    with pytest.raises(InputError, match=r"t: 2\.5 is outside the trajectory's time range \[0\.0, 2\.0\]"):
        tr(2.5)
    with pytest.raises(InputError, match=r"t\[1\]: -1\.0 is outside"):
        tr([0.0, -1.0])
    np.testing.assert_allclose(tr(2.5, clamp=True), tr(2.0))


# ----------------------------------------------------------------------------- review additions
def test_quintic_equals_scipy_from_derivatives_on_many_segments():
    # Independent reference: scipy's own Hermite construction, segment by segment.
    from scipy.interpolate import BPoly

    V = RNG.normal(size=Q_IRR.shape)
    A = RNG.normal(size=Q_IRR.shape)
    tr = plan(T_IRR, Q_IRR, "quintic", via_velocities=V, via_accelerations=A)
    ref = BPoly.from_derivatives(T_IRR, np.stack([Q_IRR, V, A], axis=1))
    ts = np.linspace(T_IRR[0], T_IRR[-1], 1001)
    for nu in range(4):
        np.testing.assert_allclose(tr(ts, nu), ref.derivative(nu)(ts) if nu else ref(ts), atol=1e-9 * 10**nu, rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(v0="fast"), InputTypeError, r"v0: must be numbers, got str 'fast'"),
        (dict(af=[0, "x"]), InputTypeError, r"^af: must be numbers"),
        (dict(method="cubic", via_velocities="abc"), InputTypeError, r"^via_velocities: must be numbers"),
        (dict(method="cubic", a0=[1.0, 0.0]), InputError, r"a0/af: not supported by method 'cubic'"),
        (dict(times=[0, 1, np.inf, 3]), InputError, r"times\[2\]: must be finite, got inf"),
        (dict(times=[0, 1e-300, 2e-300, 3e-300], waypoints=np.arange(8.0).reshape(4, 2)), InputError,
         r"^times: the shortest segment \(1e-300 s\) is too short"),
    ],
)
def test_more_bad_input_names_argument(kwargs, exc, match):
    args = dict(times=[0, 1, 2, 3], waypoints=np.zeros((4, 2)), method="bspline5")
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        plan(args.pop("times"), args.pop("waypoints"), args.pop("method"), **args)


@pytest.mark.parametrize("method", METHODS)
def test_tiny_segments_never_give_a_non_finite_trajectory(method):
    with pytest.raises(InputError, match=r"^times: the shortest segment"):
        plan([0.0, 1e-300], [[0.0], [1.0]], method)


def test_strictly_increasing_message_shows_plain_numbers():
    with pytest.raises(InputError) as ei:
        plan([0.0, 2.0, 1.0], np.zeros((3, 1)), "cubic")
    assert str(ei.value) == "times[2]: must be strictly increasing, got 1.0 after times[1] = 2.0"


def test_bad_evaluation_times_and_sampling_steps():
    tr = plan([0, 1, 2], np.zeros((3, 2)), "cubic")
    with pytest.raises(InputTypeError, match=r"^t: must be a time"):
        tr("soon")
    with pytest.raises(InputTypeError, match=r"^t: must be a time"):
        tr([0.0, "x"])
    with pytest.raises(InputError, match=r"^dt: 1e-12 s over the 2 s trajectory gives 2e\+12 samples"):
        tr.sample(1e-12)
    with pytest.raises(InputError, match=r"^dt: must be a finite number > 0, got True"):
        tr.sample(True)
    assert len(tr.sample(np.int64(1)).t) == 3


@pytest.mark.parametrize("limits, match", [
    ([np.nan, 1.0], r"max_velocity\[0\] \(joint 1\): must be >= 0 \(inf for none\), got nan"),
    ([1.0, -0.5], r"max_velocity\[1\] \(joint 2\): must be >= 0"),
    ("fast", r"max_velocity: must be numbers"),
])
def test_check_limits_rejects_bad_limits(limits, match):
    tr = plan(T, Q, "bspline5")
    with pytest.raises((InputError, InputTypeError), match=match):
        tr.check_limits(limits)
    # A NaN limit used to be skipped as "no limit", hiding a real violation.
    with pytest.raises(LimitError, match="joint 2"):
        tr.check_limits([np.inf, 0.6])


def test_acceleration_jumps_are_exact_from_the_pieces():
    """A C⁴ quintic B-spline has no acceleration jump at any breakpoint, a C² quintic none
    but a jerk jump, the cubic a real one; finite differences would see a jump that scales
    with their step in all three."""
    from scipy.interpolate import CubicSpline, make_interp_spline

    from armtrack.planning.trajectory import Trajectory

    x = np.linspace(0.0, 2.0, 9)
    y = np.column_stack([np.sin(3 * x), np.cos(2 * x)])
    c4 = Trajectory("bspline5", x, y, make_interp_spline(x, y, k=5))
    assert np.all(c4.max_derivative_jump(2) < 1e-9)
    assert np.all(c4.max_derivative_jump(4) < 1e-7)
    # a PPoly with a known jump: q = t² on [0, 1], then q = 1 + 2(t−1) + 1.5 (t−1)² on [1, 2]
    from scipy.interpolate import PPoly

    pp = PPoly(np.array([[1.0, 1.5], [0.0, 2.0], [0.0, 1.0]])[:, :, None], np.array([0.0, 1.0, 2.0]))
    tr = Trajectory("quintic", np.array([0.0, 1.0, 2.0]), pp(np.array([0.0, 1.0, 2.0])), pp)
    assert tr.max_derivative_jump(0)[0] == pytest.approx(0.0, abs=1e-15)
    assert tr.max_derivative_jump(1)[0] == pytest.approx(0.0, abs=1e-15)
    assert tr.max_derivative_jump(2)[0] == pytest.approx(1.0, abs=1e-14)  # 2 → 3 rad/s²
    # a natural cubic spline is C²: no acceleration jump, a jerk jump
    cs = Trajectory("cubic", x, y, CubicSpline(x, y, bc_type="natural"))
    assert np.all(cs.max_derivative_jump(2) < 1e-9) and np.all(cs.max_derivative_jump(3) > 1e-3)
    with pytest.raises(InputError, match="nu"):
        tr.max_derivative_jump(-1)


@pytest.mark.parametrize("method,c2", [("cubic", False), ("quintic", True), ("bspline5", True)])
def test_planners_acceleration_jump_at_their_breakpoints(method, c2):
    q = np.array([[0.0, 0.0], [0.5, 0.3], [0.2, 0.9], [1.0, 0.1], [0.3, 0.3]])
    jump = plan(None, q, method, max_velocity=np.array([1.0, 1.0])).max_derivative_jump(2)
    assert np.all(jump < 1e-9) if c2 else np.all(jump > 1.0)


def test_old_limit_keywords_get_a_one_line_pointer_to_the_new_ones():
    from armtrack.planning import plan_cartesian, plan_time_optimal, plan_within_velocity
    from armtrack.planning.trapezoidal import plan_trapezoidal

    tr = plan(T, Q, "bspline5")
    calls = [
        (lambda: tr.check_limits(velocity_limit=[1.0, 1.0]), "Trajectory.check_limits", "velocity_limit", "max_velocity"),
        (lambda: tr.check_limits([1.0, 1.0], acceleration_limit=[1.0, 1.0]), "Trajectory.check_limits",
         "acceleration_limit", "max_acceleration"),
        (lambda: plan_cartesian(None, None, velocity_limit=1.0), "plan_cartesian", "velocity_limit", "max_velocity"),
        (lambda: plan_cartesian(None, None, acceleration_limit=1.0), "plan_cartesian", "acceleration_limit",
         "max_acceleration"),
        (lambda: plan(None, Q, velocity_limit=1.0), "plan", "velocity_limit", "max_velocity"),
        (lambda: plan_time_optimal(Q, jerk_limit=1.0), "plan_time_optimal", "jerk_limit", "max_jerk"),
        (lambda: plan_trapezoidal(None, Q, acceleration_limit=1.0), "plan_trapezoidal", "acceleration_limit",
         "max_acceleration"),
        (lambda: plan_within_velocity(Q, velocity_limit=1.0), "plan_within_velocity", "velocity_limit", "max_velocity"),
    ]
    for call, fn, old, new in calls:
        with pytest.raises(TypeError) as info:
            call()
        assert str(info.value) == f"{fn}(): the keyword {old!r} is now {new!r}"
