"""plan_time_optimal against independent references: scipy's spline, finite differences,
dense sampling, a sampled-constraint optimiser built on plan(), and its own limits."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_interp_spline
from scipy.optimize import minimize

from armtrack.errors import InputError, LimitError
from armtrack.planning import plan, plan_time_optimal
from armtrack.planning.time_optimal import LIMIT_RTOL, POSITION_ATOL, _Problem, _Spline, _values, exact_peaks

RNG = np.random.default_rng(3)
Q6 = RNG.uniform(-1.5, 1.5, size=(7, 3))


def limits_met(traj, vmax, amax, jmax, lo=None, hi=None):
    m = traj.measures()  # per-joint PPoly roots: a second exact path beside exact_peaks
    assert np.all(m.max_velocity <= vmax * (1 + LIMIT_RTOL))
    assert np.all(m.max_acceleration <= amax * (1 + LIMIT_RTOL))
    if jmax is not None:
        assert np.all(m.max_jerk <= jmax * (1 + LIMIT_RTOL))
    if lo is not None:
        pk = exact_peaks(traj)
        assert np.all(pk.q_min >= lo - POSITION_ATOL) and np.all(pk.q_max <= hi + POSITION_ATOL)


def worst_ratio(traj, vmax, amax, jmax):
    m = traj.measures()
    r = [np.max(m.max_velocity / vmax), np.max(m.max_acceleration / amax)]
    if jmax is not None:
        r.append(np.max(m.max_jerk / jmax))
    return max(r)


# ----------------------------------------------------------------------------- the model
def test_c4_system_is_scipys_quintic_spline_and_its_gradient_matches_finite_differences():
    m1, n = 8, 3
    Q = RNG.normal(size=(m1, n))
    v0, vf, a0, af = (RNG.normal(size=n) for _ in range(4))
    h = RNG.uniform(0.4, 2.0, m1 - 1)
    t = np.r_[0.0, np.cumsum(h)]
    ref = make_interp_spline(t, Q, k=5, bc_type=([(1, v0), (2, a0)], [(1, vf), (2, af)]))
    sp = _Spline(Q, v0, vf, a0, af)
    P, dP = sp.segments(h, True)
    s = np.broadcast_to([0.0, 0.37, 0.81], (m1 - 1, n, 3))
    for nu in range(4):
        f, df = _values(h, P, dP, s, nu)
        want = ref(t[:-1, None] + s[:, 0, :] * h[:, None], nu)  # (m, 3, n)
        np.testing.assert_allclose(f, np.moveaxis(want, 2, 1), rtol=1e-10, atol=1e-10)
        for l in (0, 3, m1 - 2):
            eps = 1e-6 * h[l]
            hp, hm = h.copy(), h.copy()
            hp[l] += eps
            hm[l] -= eps
            fp = _values(hp, sp.segments(hp, False)[0], None, s, nu)[0]
            fm = _values(hm, sp.segments(hm, False)[0], None, s, nu)[0]
            fd = (fp - fm) / (2 * eps)
            np.testing.assert_allclose(df[..., l], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_constraint_and_objective_gradients_match_finite_differences_with_free_knot_positions():
    rng = np.random.default_rng(5)
    n = 3
    Qf = rng.normal(size=(9, n))
    virtual = np.arange(1, 8, 2)
    lims = [(1, np.full(n, 2.0)), (2, np.full(n, 3.0)), (3, np.full(n, 30.0))]
    lo, hi = np.full(n, -3.0), np.full(n, 3.0)
    h0 = rng.uniform(0.5, 1.5, 8)
    pr = _Problem(_Spline(Qf.copy(), *(np.zeros(n),) * 4), lims, lo, hi, [np.isfinite(lo), np.isfinite(hi)],
                  1.0, 0.01, h0, virtual=virtual)
    x = np.concatenate([np.ones(h0.size), Qf[virtual].ravel()])
    J, grad = pr.cons_jac(x).copy(), pr.jac(x).copy()
    assert J.shape == (8 * n * 5, x.size)
    eps = 1e-6
    for k in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[k] += eps
        xm[k] -= eps
        np.testing.assert_allclose(J[:, k], (pr.cons(xp) - pr.cons(xm)) / (2 * eps), atol=1e-6)
        np.testing.assert_allclose(grad[k], (pr.fun(xp) - pr.fun(xm)) / (2 * eps), rtol=1e-6, atol=1e-6)


def test_exact_peaks_bound_dense_samples_and_are_attained():
    tr = plan(np.cumsum(np.r_[0, RNG.uniform(0.5, 1.5, 6)]), Q6, "bspline5", v0=[0.2, 0, -0.1])
    pk = exact_peaks(tr)
    t = np.linspace(tr.t0, tr.tf, 200_001)
    for nu in (1, 2, 3):
        dense = np.abs(tr(t, nu)).max(axis=0)
        assert np.all(pk.abs_max[nu] >= dense * (1 - 1e-12))
        np.testing.assert_allclose(pk.abs_max[nu], dense, rtol=1e-6)
    q = tr(t)
    np.testing.assert_allclose(pk.q_max, q.max(axis=0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(pk.q_min, q.min(axis=0), rtol=0, atol=1e-9)


# ----------------------------------------------------------------------------- properties
@st.composite
def problems(draw):
    m1 = draw(st.integers(2, 6))
    n = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-2.0, 2.0, size=(m1, n))
    vmax = rng.uniform(0.5, 3.0, n)
    amax = rng.uniform(1.0, 10.0, n)
    jmax = rng.uniform(5.0, 100.0, n) if draw(st.booleans()) else None
    return Q, vmax, amax, jmax


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_every_limit_is_met_and_every_waypoint_passed(prob):
    Q, vmax, amax, jmax = prob
    lo, hi = Q.min(axis=0) - 0.3, Q.max(axis=0) + 0.3
    try:
        tr = plan_time_optimal(Q, vmax, amax, jmax, position_lower=lo, position_upper=hi)
    except InputError as exc:
        # Zig-zag waypoints can make every C⁴ quintic through them ring past the limits.
        # Then no interval ratios (the shape does not change under a stretch) may keep
        # the curve inside: sampled, each of many random ratio vectors must leave.
        assert "must leave room to stay inside the position limits" in str(exc)
        rng = np.random.default_rng(0)
        for _ in range(300):
            t = np.r_[0.0, np.cumsum(np.exp(rng.uniform(-2.5, 2.5, len(Q) - 1)))]
            q = plan(t, Q, "bspline5")(np.linspace(0, t[-1], 4001))
            assert np.any(q < lo) or np.any(q > hi)
        return
    limits_met(tr, vmax, amax, jmax, lo, hi)
    np.testing.assert_allclose(tr(tr.times), Q, rtol=0, atol=1e-9)
    for nu in (1, 2):
        np.testing.assert_allclose(tr([tr.t0, tr.tf], nu), 0.0, atol=1e-9)
    # The optimum is on a limit: 1 % faster breaks one.
    faster = plan(tr.t0 + 0.99 * (tr.times - tr.t0), Q, "bspline5")
    assert worst_ratio(faster, vmax, amax, jmax) > 1.0


def test_optimum_not_beaten_by_an_independent_sampled_constraint_optimiser():
    """SLSQP over the intervals with the limits sampled on plan() (finite-difference
    gradients), started elsewhere: it may undercut slightly between samples, not more."""
    Q = RNG.uniform(-1.0, 1.0, size=(5, 2))
    vmax, amax, jmax = np.array([1.0, 1.5]), np.array([3.0, 2.0]), np.array([20.0, 30.0])
    ours = plan_time_optimal(Q, vmax, amax, jmax)
    s = np.linspace(0, 1, 25)

    def cons(h):
        t = np.r_[0.0, np.cumsum(h)]
        tr = plan(t, Q, "bspline5")
        tt = (t[:-1, None] + s * h[:, None]).ravel()
        out = [1 - np.abs(tr(tt, nu)) / lim for nu, lim in ((1, vmax), (2, amax), (3, jmax))]
        return np.concatenate([o.ravel() for o in out])

    h0 = np.full(4, 2.0 * ours.duration / 4)
    res = minimize(np.sum, h0, jac=lambda h: np.ones_like(h), method="SLSQP", bounds=[(1e-3, None)] * 4,
                   constraints=[{"type": "ineq", "fun": cons}], options={"maxiter": 300, "ftol": 1e-12})
    assert res.success
    assert ours.duration <= res.x.sum() * (1 + 2e-3)


def test_jerk_weight_trades_time_for_jerk_monotonically():
    Q = np.array([[0.0, 0.0], [0.6, -0.3], [0.2, 0.5], [0.9, 0.1], [0.0, 0.0]])
    rows = []
    for w in (0.0, 1e-4, 1e-3, 1e-2, 1e-1):
        tr = plan_time_optimal(Q, 2.0, 4.0, 40.0, jerk_weight=w)
        rows.append((tr.duration, float(tr.measures().jerk_squared_integral.sum())))
    T, J = np.array(rows).T
    assert np.all(np.diff(T) >= -1e-9 * T[0]) and T[-1] > 1.05 * T[0]
    assert np.all(np.diff(J) <= 1e-9 * J[0]) and J[-1] < 0.5 * J[0]


def test_boundary_velocities_and_accelerations_are_met():
    v0, vf, a0, af = np.array([0.5, -0.2]), np.array([0.0, 0.3]), np.array([1.0, 0.0]), np.array([-0.5, 0.2])
    Q = np.array([[0.0, 0.0], [0.8, 0.4], [1.2, -0.3], [0.5, 0.2]])
    tr = plan_time_optimal(Q, 1.5, 3.0, 30.0, v0=v0, vf=vf, a0=a0, af=af)
    np.testing.assert_allclose(tr([tr.t0, tr.tf], 1), [v0, vf], atol=1e-9)
    np.testing.assert_allclose(tr([tr.t0, tr.tf], 2), [a0, af], atol=1e-9)
    limits_met(tr, 1.5, 3.0, 30.0)


def test_no_overshoot_beyond_a_position_limit_between_waypoints():
    Q = np.array([[0.0], [0.5], [0.99], [0.7], [0.99], [0.0]])
    free = plan_time_optimal(Q, 2.0, 5.0, 50.0)
    assert exact_peaks(free).q_max[0] > 0.992  # the test can fail: unconstrained, it overshoots
    tr = plan_time_optimal(Q, 2.0, 5.0, 50.0, position_lower=-1.0, position_upper=0.992)
    assert exact_peaks(tr).q_max[0] <= 0.992 + POSITION_ATOL
    assert tr.duration > free.duration
    limits_met(tr, 2.0, 5.0, 50.0)


def test_per_joint_infinite_jerk_limit_and_no_jerk_limit():
    a = plan_time_optimal(Q6, 1.0, 2.0, [np.inf, np.inf, np.inf])
    b = plan_time_optimal(Q6, 1.0, 2.0)
    assert a.duration == pytest.approx(b.duration, rel=1e-6)
    limits_met(b, 1.0, 2.0, None)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(v0=[0.0, 2.0, 0.0]), r"v0\[1\] \(joint 2\): must be within ±max_velocity\[1\] = 1 rad/s .*got 2.0"),
        (dict(af=[0.0, 0.0, -9.0]), r"af\[2\] \(joint 3\): must be within ±max_acceleration\[2\] = 2 rad/s² .*got -9.0"),
        (dict(max_velocity=[1.0, -1.0, 1.0]), r"max_velocity\[1\] \(joint 2\): must be > 0, got -1.0"),
        (dict(max_acceleration=np.inf), r"max_acceleration: must be finite, got inf"),
        (dict(max_jerk=[1.0, 0.0, 1.0]), r"max_jerk\[1\] \(joint 2\): must be > 0, got 0.0"),
        (dict(max_velocity=[1.0, 1.0]), r"max_velocity: must be a scalar or have shape \(3,\)"),
        (dict(method="cubic"), r"method: must be one of \['bspline5'\], got 'cubic'"),
        (dict(time_weight=0.0, jerk_weight=1.0), r"time_weight: must be > 0"),
        (dict(jerk_weight=-1.0), r"jerk_weight: must be >= 0, got -1.0"),
        (dict(position_upper=[1.0, 1.0, 1.0]), r"waypoints\[\d+, \d\] \(joint \d\): must be within the position limits"),
        (dict(position_lower=[0.0, 0.0, 0.0], position_upper=[-1.0, 5, 5]), r"position_lower\[0\] \(joint 1\): must be <= position_upper\[0\] = -1.0, got 0.0"),
        (dict(position_upper=[np.nan, 5, 5]), r"position_upper\[0\] \(joint 1\): must be a number \(inf for none\), got nan"),
    ],
)
def test_bad_and_infeasible_inputs_are_named(kwargs, match):
    args = dict(waypoints=Q6, max_velocity=1.0, max_acceleration=2.0)
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        plan_time_optimal(**args)


def test_waypoint_outside_limits_is_a_limit_error_naming_it():
    Q = Q6.copy()
    Q[4, 2] = 3.5
    with pytest.raises(LimitError, match=r"waypoints\[4, 2\] \(joint 3\): must be within the position limits \[-3, 3\] rad, got 3.5"):
        plan_time_optimal(Q, 1.0, 2.0, position_lower=-3.0, position_upper=3.0)


def test_bad_waypoints():
    with pytest.raises(InputError, match="waypoints: must hold at least two waypoints"):
        plan_time_optimal([[0.0, 1.0]], 1.0, 1.0)
    with pytest.raises(InputError, match=r"waypoints\[1, 0\] \(joint 1\): must be finite, got nan"):
        plan_time_optimal([[0.0], [np.nan]], 1.0, 1.0)
    with pytest.raises(InputError, match="waypoints: must hold some motion"):
        plan_time_optimal([[0.5, 0.5], [0.5, 0.5]], 1.0, 1.0)


def test_extra_knots_keep_every_limit_and_waypoint_and_never_lengthen():
    Q = RNG.uniform(-2.0, 2.0, size=(6, 3))
    one = plan_time_optimal(Q, 3.0, 5.0, 50.0)
    two = plan_time_optimal(Q, 3.0, 5.0, 50.0, knots_per_segment=2)
    limits_met(two, 3.0, 5.0, 50.0)
    assert np.array_equal(two.times[[0]], one.times[[0]]) and two.waypoints.shape == Q.shape
    np.testing.assert_allclose(two(two.times), Q, rtol=0, atol=1e-9)
    assert len(np.unique(two.curve.t)) == 2 * 5 + 1  # one knot inside every segment
    assert two.duration < one.duration


@pytest.mark.parametrize("knots_per_segment", [1, 2])
def test_stopped_early_with_the_jerk_limit_active_every_limit_is_still_met(knots_per_segment):
    """SLSQP stopped after 1-3 iterations leaves a point that breaks the limits (the jerk
    limit among them); the plan returned from it must still meet every limit, or be refused."""
    rng = np.random.default_rng(16)
    stretched = jerk_bound = 0
    for max_iterations in (1, 2, 3):
        for _ in range(4):
            Q = rng.uniform(-2.0, 2.0, size=(6, 3))
            vmax, amax, jmax = rng.uniform(1.0, 3.0, 3), rng.uniform(3.0, 10.0, 3), rng.uniform(1.0, 3.0, 3)
            lo, hi = Q.min(axis=0) - 0.5, Q.max(axis=0) + 0.5
            try:
                tr, info = plan_time_optimal(Q, vmax, amax, jmax, position_lower=lo, position_upper=hi,
                                             max_iterations=max_iterations, knots_per_segment=knots_per_segment,
                                             return_info=True)
            except InputError:
                continue  # refusing is allowed; returning a plan that breaks a limit is not
            assert not info.success  # stopped by the iteration cap
            limits_met(tr, vmax, amax, jmax, lo, hi)
            np.testing.assert_allclose(tr(tr.times), Q, rtol=0, atol=1e-9)
            stretched += info.stretch > 1.0  # the point SLSQP stopped at broke a limit
            jerk_bound += bool(np.max(tr.measures().max_jerk / jmax) > 1.0 - 1e-6)  # and jerk is what binds
    assert stretched >= 3 and jerk_bound >= 3
