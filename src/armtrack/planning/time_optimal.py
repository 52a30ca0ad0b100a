"""Minimum-time quintic B-spline plans under velocity, acceleration and jerk limits.

:func:`plan_time_optimal` chooses the waypoint times of the paper's C⁴ quintic B-spline
(``plan(..., "bspline5")``, docs/method.md §2) to minimise
``time_weight·T + jerk_weight·∫‖jerk‖² dt`` subject to per-joint bounds on |velocity|,
|acceleration|, |jerk| and the joint position limits between waypoints. The derivation
is in ``docs/time_optimal.md``; in short:

* The spline is written segment by segment as quintic Hermite polynomials in the local
  parameter ``s = (t - t_k)/h_k``; the interior waypoint velocities and accelerations are
  fixed by C³/C⁴ continuity, a linear system ``G(h) z = b(h)`` (the same unique curve as
  scipy's ``make_interp_spline(k=5)``, which builds the returned trajectory).
* Every limit is one constraint per (segment, joint, quantity): the largest |value| over
  the segment, taken at the segment start and at the real roots of the next derivative
  (the stationary points), found as eigenvalues of companion matrices, all segments and
  joints at once. Its gradient with respect to the intervals ``h`` is exact: the
  envelope theorem lets the stationary point stay fixed, and ``dz/dh = -G⁻¹ ∂(Gz-b)/∂h``.
* scipy's SLSQP minimises over ``h``; the result is then checked exactly with scipy's
  ``PPoly`` roots on the returned trajectory and, if a limit is exceeded by round-off,
  the times are stretched until it is not.

Written with numpy rather than by differentiating scipy's ``BSpline`` because scipy gives
no derivatives of a spline with respect to its knots; scipy still builds and checks the
returned curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PPoly
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from armtrack._validate import (
    as_limit_array, check_choice, check_int, check_limit, check_scalar, check_vector, joint_vector, waypoint_array,
)
from armtrack.errors import InputError, LimitError
from armtrack.planning._c4spline import (  # noqa: F401  (_values: the tests read it here)
    _deriv, _poly_coeffs, _position_sensitivity, _Spline, _unit_roots, _values, _values_q,
)
from armtrack.planning.planners import plan, unwrap_continuous
from armtrack.planning.trajectory import POSITION_ATOL, Trajectory, one_limit_spelling  # one tolerance for every position check

__all__ = ["plan_time_optimal", "TimeOptimalInfo", "LIMIT_RTOL", "POSITION_ATOL", "missing_limit_message"]

#: Relative tolerance of the velocity, acceleration and jerk limits of a returned plan:
#: ``max |d^ν q| <= limit·(1 + LIMIT_RTOL)``, measured exactly (PPoly roots).
LIMIT_RTOL = 1e-9
#: SLSQP iterations of the second stage (``knots_per_segment > 1``; its first iterations
#: give most of the gain, and each costs far more than a first-stage one).
REFINE_ITERATIONS = 25

# ------------------------------------------------------------------ the problem
# Gauss-Legendre on [0, 1], 3 nodes: exact for jerk² (degree 4 in s).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(3)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


@dataclass(frozen=True)
class TimeOptimalInfo:
    """What the optimiser did (``plan_time_optimal(..., return_info=True)``).

    Attributes
    ----------
    duration_s : float
        Duration of the returned plan [s].
    initial_duration_s : float
        Duration of the feasible uniform-scaled starting point [s].
    iterations : int
        SLSQP iterations.
    success : bool
        SLSQP's own convergence flag (the returned plan meets every limit either way).
    message : str
        SLSQP's message.
    stretch : float
        Factor by which the optimiser's times were stretched to meet the limits exactly
        (1 when none was needed).
    """

    duration_s: float
    initial_duration_s: float
    iterations: int
    success: bool
    message: str
    stretch: float


class _Problem:
    """Objective and constraints of ``min tw·Σh + jw·∫‖jerk‖²`` over ``h`` (with caches)."""

    def __init__(self, spline: _Spline, limits, lo, hi, masks, time_weight, jerk_weight, scale, virtual=None):
        self.sp, self.limits, self.lo, self.hi, self.masks = spline, limits, lo, hi, masks
        self.tw, self.jw, self.scale = time_weight, jerk_weight, scale
        span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        self.pos_scale = np.where(span > 0, span, 1.0)
        # Knots whose positions are free variables too (x = [h/scale, q_virtual.ravel()]).
        self.virtual = np.zeros(0, int) if virtual is None else np.asarray(virtual, int)
        self.Q_fixed = spline.Q.copy()
        self._key = None

    def _eval(self, x):
        key = x.tobytes()
        if key == self._key:
            return
        self._key = key
        sp, m, n, nv = self.sp, self.sp.m, self.sp.n, self.virtual.size
        h = x[:m] * self.scale
        if nv:
            Qf = self.Q_fixed.copy()
            Qf[self.virtual] = x[m:].reshape(nv, n)
            sp.Q = Qf
        P, dP = sp.segments(h, True)
        dPq = _position_sensitivity(sp, self.virtual) if nv else None
        eye = np.eye(n)

        c = _poly_coeffs(h, P)
        cons, jac, jacq = [], [], []
        for nu, lim in self.limits:
            s = _unit_roots(_deriv(c, nu + 1), True)
            f, _ = _values(h, P, None, s, nu)
            i = np.argmax(np.abs(f), axis=-1)
            sstar = np.take_along_axis(s, i[..., None], axis=-1)
            fs, dfs = _values(h, P, dP, sstar, nu)
            fs, dfs = fs[..., 0], dfs[..., 0, :]
            w = -(np.sign(fs) / lim)
            cons.append((1.0 - np.abs(fs) / lim).ravel())
            jac.append((w[..., None] * dfs).reshape(-1, m))
            if nv:
                dq = _values_q(h, sstar, nu, dPq)[..., 0, :]  # (m, n, nv)
                jacq.append(((w[..., None] * dq)[..., None] * eye[None, :, None, :]).reshape(m * n, nv * n))
        for sign, bound, mask in ((1.0, self.hi, self.masks[1]), (-1.0, self.lo, self.masks[0])):
            pj = np.flatnonzero(mask)
            if not pj.size:
                continue
            s = _unit_roots(_deriv(c[:, pj], 1), True)
            f, _ = _values(h, P[:, pj], None, s, 0)
            i = np.argmax(sign * f, axis=-1)
            sstar = np.take_along_axis(s, i[..., None], axis=-1)
            fs, dfs = _values(h, P[:, pj], dP[:, pj], sstar, 0)
            fs, dfs = fs[..., 0], dfs[..., 0, :]
            w = -(sign / self.pos_scale[pj])[None, :]
            cons.append((sign * (bound[pj] - fs) / self.pos_scale[pj]).ravel())
            jac.append((w[..., None] * dfs).reshape(-1, m))
            if nv:
                dq = _values_q(h, sstar, 0, dPq)[..., 0, :]  # (m, npj, nv)
                jacq.append(((w[..., None] * dq)[..., None] * eye[pj][None, :, None, :]).reshape(m * pj.size, nv * n))
        self.g = np.concatenate(cons)
        self.dg = np.concatenate(jac) * self.scale
        if nv:
            self.dg = np.hstack([self.dg, np.concatenate(jacq)])
        # Objective: time plus ∫ jerk² (exact by 3-node Gauss-Legendre per segment).
        obj = self.tw * h.sum()
        grad = np.full(m, self.tw)
        gq = np.zeros(nv * n)
        if self.jw > 0:
            s = np.broadcast_to(_GL_X, P.shape[:2] + (3,))
            f, df = _values(h, P, dP, s, 3)
            per_seg = np.einsum("mnk,k->m", f**2, _GL_W)
            obj += self.jw * float(h @ per_seg)
            grad = grad + self.jw * (per_seg + np.einsum("m,mnk,mnkl,k->l", h, 2 * f, df, _GL_W))
            if nv:
                dq = _values_q(h, s, 3, dPq)  # (m, n, 3, nv)
                gq = self.jw * np.einsum("m,mnk,mnkv,k->vn", h, 2 * f, dq, _GL_W).ravel()
        self.obj, self.grad = obj, np.concatenate([grad * self.scale, gq])

    def fun(self, x):
        self._eval(x)
        return self.obj

    def jac(self, x):
        self._eval(x)
        return self.grad

    def cons(self, x):
        self._eval(x)
        return self.g

    def cons_jac(self, x):
        self._eval(x)
        return self.dg


# ------------------------------------------------------------------ validation
def _bound(value, name: str, n: int, default: float) -> np.ndarray:
    """Position limits: one per joint or one for all, ±inf for none, NaN refused."""
    if value is None:
        return np.full(n, default)
    v = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else value
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = np.full(n, float(v))
    return as_limit_array(v, name, n)


def _check_boundary(value, name, cap, capname, unit):
    bad = np.flatnonzero(np.abs(value) > cap)
    if bad.size:
        j = int(bad[0])
        raise InputError(
            f"{name}[{j}] (joint {j + 1}): must be within ±{capname}[{j}] = {cap[j]:g} {unit} "
            f"(no plan can start or end faster than its cap), got {float(value[j])!r}"
        )


# ------------------------------------------------------------------ exact checks
@dataclass(frozen=True)
class _Peaks:
    """Exact per-joint extrema of a trajectory, each ``(n,)``."""

    q_min: np.ndarray
    q_max: np.ndarray
    abs_max: dict  # ν -> max |d^ν q / dt^ν| (ν = 1, 2, 3)

    def worst_ratio(self, limits) -> float:
        """max over ν, joints of (peak / limit)^(1/ν): the uniform stretch that fixes it."""
        return max(float(np.max(self.abs_max[nu] / lim)) ** (1.0 / nu) for nu, lim in limits)

    def outside(self, lo, hi) -> bool:
        return bool(np.any(self.q_min < lo - POSITION_ATOL) or np.any(self.q_max > hi + POSITION_ATOL))


def exact_peaks(traj: Trajectory) -> _Peaks:
    """Extrema of position, |velocity|, |acceleration|, |jerk| per joint, exactly.

    The curve is converted once to a vector-valued ``PPoly`` (Taylor coefficients at the
    left end of every piece); each derivative's extrema are its values at the piece ends
    and at the real roots of the next derivative (``PPoly.roots``).
    """
    curve = traj.curve
    x = np.unique(traj.times)
    if hasattr(curve, "t"):  # BSpline: Taylor coefficients from its derivatives
        x = np.unique(curve.t[curve.k : -curve.k])
        k = curve.k
        c = np.stack([curve(x[:-1], k - p) / math.factorial(k - p) for p in range(k + 1)])
        pp = PPoly(c, x)
    else:
        pp = PPoly.from_bernstein_basis(curve) if not isinstance(curve, PPoly) else curve
    n = traj.n_dof
    # Piece ends, both sides of each breakpoint (one ulp to the left selects the left piece).
    pts_all = np.concatenate([pp.x, np.nextafter(pp.x[1:], -np.inf)])
    peaks = {}
    q_min, q_max = np.empty(n), np.empty(n)
    for nu in range(4):
        d = pp.derivative(nu) if nu else pp
        roots = d.derivative().roots(extrapolate=False)
        base = np.abs(d(pts_all)) if nu else d(pts_all)
        if nu:
            peaks[nu] = np.max(base, axis=0)
        else:
            q_min[:], q_max[:] = np.min(base, axis=0), np.max(base, axis=0)
        for j in range(n):
            r = np.asarray(roots[j] if roots.dtype == object else roots, dtype=float)
            r = r[np.isfinite(r)]
            if not r.size:
                continue
            v = d(r)[:, j]
            if nu:
                peaks[nu][j] = max(peaks[nu][j], float(np.max(np.abs(v))))
            else:
                q_min[j], q_max[j] = min(q_min[j], float(np.min(v))), max(q_max[j], float(np.max(v)))
    return _Peaks(q_min, q_max, peaks)


# ------------------------------------------------------------------ the planner
def missing_limit_message(name: str, kind: str, robot=None) -> str:
    """Why a ``kind`` cap (``"velocity"``, ``"acceleration"``, ``"jerk"``) named ``name``
    has no value: not given and, if a robot is given, not carried by it (and why not)."""
    if robot is None:
        return f"{name}: must be given (per joint or one value), or pass robot= to use the robot's {kind} limits"
    why = f" ({robot.limits_source})" if robot.limits_source else ""
    return f"{name}: not given, and robot {robot.name!r} carries no {kind} limits{why}; give {name}"


@one_limit_spelling
def plan_time_optimal(waypoints, max_velocity=None, max_acceleration=None, max_jerk=None, method: str = "bspline5",
                      v0=None, vf=None, a0=None, af=None, time_weight: float = 1.0, jerk_weight: float = 0.0, *,
                      position_lower=None, position_upper=None, t0: float = 0.0, max_iterations: int = 200,
                      knots_per_segment: int = 1, return_info: bool = False, robot=None, continuous: str = "shortest"):
    """The fastest (or time–jerk balanced) C⁴ quintic B-spline through the waypoints.

    Chooses the waypoint times ``t_0 < … < t_m`` of ``plan(times, waypoints,
    "bspline5")`` that minimise ``time_weight·T + jerk_weight·Σ_j ∫ jerk_j² dt`` subject
    to ``|dq_j| <= max_velocity[j]``, ``|ddq_j| <= max_acceleration[j]``, ``|dddq_j| <=
    max_jerk[j]`` and ``position_lower[j] <= q_j <= position_upper[j]`` over the whole
    trajectory (Gasparetto & Zanotto 2007's time–jerk objective; derivation in
    ``docs/time_optimal.md``). The optimum is local (the problem is not convex); it
    starts from the rest-to-rest quintic allocation stretched to feasibility.

    Parameters
    ----------
    waypoints : array_like, shape (m+1, n)
        Joint positions [rad], at least two.
    max_velocity : float or array_like, shape (n,)
        |velocity| cap per joint [rad/s], > 0 and finite; default ``robot.velocity_limit``.
    max_acceleration : float or array_like, shape (n,)
        |acceleration| cap per joint [rad/s²], > 0 and finite; default
        ``robot.acceleration_limit``.
    max_jerk : float or array_like, shape (n,), optional
        |jerk| cap per joint [rad/s³], > 0 (``inf`` for none); ``None``: the robot's
        ``jerk_limit`` if a robot is given and has one, else no jerk limit.
    method : {"bspline5"}
        The planner whose times are optimised (only the C⁴ B-spline: the others have
        jerk discontinuities at the waypoints fixed by heuristics, docs/method.md §2).
    v0, vf : array_like, shape (n,), optional
        End velocities [rad/s], default zero; ``|v0|, |vf| <= max_velocity``.
    a0, af : array_like, shape (n,), optional
        End accelerations [rad/s²], default zero; ``|a0|, |af| <= max_acceleration``.
    time_weight : float
        Weight of the duration T [1/s], >= 0.
    jerk_weight : float
        Weight of ∫‖jerk‖² dt [s⁵/rad²], >= 0; ``time_weight + jerk_weight > 0``.
    position_lower, position_upper : float or array_like, shape (n,), optional
        Joint position limits [rad] (default none) that the waypoints must respect and
        the curve between them must not overshoot.
    t0 : float
        Time of the first waypoint [s].
    max_iterations : int
        SLSQP iteration cap.
    knots_per_segment : int
        1: knots only at the waypoints (the paper's B-spline). ``r > 1``: a second
        stage adds ``r - 1`` knots inside every segment whose positions are optimised
        too (more freedom of shape: shorter plans, longer planning).
    return_info : bool
        Also return a :class:`TimeOptimalInfo`.
    robot : armtrack.robots.Robot, optional
        Whose limits fill the caps not given: velocity, acceleration, jerk and positions.
        A cap neither given nor carried by the robot is an error naming it (the UR5 and
        PUMA 560 carry no acceleration limits: no source publishes them).
    continuous : {"shortest", "as_given"}
        How the waypoints of continuous joints (range ``(−inf, inf)``) are taken, as in
        :func:`armtrack.planning.plan`: unwrapped the short way (default) or as given.

    Returns
    -------
    Trajectory
        Meets every limit to :data:`LIMIT_RTOL` (relative; velocity, acceleration, jerk)
        and :data:`POSITION_ATOL` (rad; positions), measured exactly with scipy's
        ``PPoly`` roots, and passes through every waypoint (scipy's interpolation, to
        round-off). With ``return_info``: ``(Trajectory, TimeOptimalInfo)``.

    Raises
    ------
    InputError
        Bad shapes or values, a waypoint outside the position limits, an end velocity or
        acceleration above its cap, or no feasible timing found.
    """
    p = _setup(waypoints, max_velocity, max_acceleration, max_jerk, method, v0, vf, a0, af, time_weight, jerk_weight,
               position_lower, position_upper, t0, max_iterations, knots_per_segment, robot, continuous)
    h0, traj0 = _start(p)
    result, traj0, res = _optimise(p, h0, traj0)
    traj, info = _finish(p, result, traj0, res, float(h0.sum()))
    return (traj, info) if return_info else traj

@dataclass
class _Setup:
    """plan_time_optimal's inputs checked: the waypoints, the caps as ``limits``
    ``[(derivative order, cap per joint)]``, the end conditions ``bc``, the position
    bounds, the weights and options."""

    Q: np.ndarray
    vmax: np.ndarray
    limits: list
    bc: dict
    lo: np.ndarray
    hi: np.ndarray
    moves: np.ndarray
    jmax: np.ndarray | None
    time_weight: float
    jerk_weight: float
    t0: float
    max_iterations: int
    knots_per_segment: int

    def build(self, h):
        """The B-spline at intervals ``h``."""
        return plan(self.t0 + np.concatenate([[0.0], np.cumsum(h)]), self.Q, "bspline5", **self.bc)


def _setup(waypoints, max_velocity, max_acceleration, max_jerk, method, v0, vf, a0, af, time_weight, jerk_weight,
           position_lower, position_upper, t0, max_iterations, knots_per_segment, robot, continuous) -> _Setup:
    """Check plan_time_optimal's inputs (the robot's limits filling the caps not given)."""
    check_choice(method, "method", ("bspline5",))
    Q = waypoint_array(waypoints, "waypoints")
    m1, n = Q.shape
    if robot is not None:
        if robot.dof != n:
            raise InputError(f"waypoints: must have {robot.dof} columns (one per joint of robot {robot.name!r}), got {n}")
        max_velocity = robot.velocity_limit if max_velocity is None else max_velocity
        max_acceleration = robot.acceleration_limit if max_acceleration is None else max_acceleration
        max_jerk = robot.jerk_limit if max_jerk is None else max_jerk
        position_lower = robot.position_lower if position_lower is None else position_lower
        position_upper = robot.position_upper if position_upper is None else position_upper
    Q = unwrap_continuous(Q, position_lower, position_upper, continuous)
    for name, value, attr in (("max_velocity", max_velocity, "velocity"), ("max_acceleration", max_acceleration, "acceleration")):
        if value is None:
            raise InputError(missing_limit_message(name, attr, robot))
    vmax = np.array(check_vector(max_velocity, "max_velocity", n, gt=0))
    amax = np.array(check_vector(max_acceleration, "max_acceleration", n, gt=0))
    jmax = None if max_jerk is None else np.array(check_limit(max_jerk, "max_jerk", n))
    vecs = {}
    for name, val in (("v0", v0), ("vf", vf), ("a0", a0), ("af", af)):
        vecs[name] = np.zeros(n) if val is None else joint_vector(val, name, n)
    for name, cap, capname, unit in (
        ("v0", vmax, "max_velocity", "rad/s"),
        ("vf", vmax, "max_velocity", "rad/s"),
        ("a0", amax, "max_acceleration", "rad/s²"),
        ("af", amax, "max_acceleration", "rad/s²"),
    ):
        _check_boundary(vecs[name], name, cap, capname, unit)
    time_weight = check_scalar(time_weight, "time_weight", ge=0)
    jerk_weight = check_scalar(jerk_weight, "jerk_weight", ge=0)
    if time_weight == 0:
        raise InputError(
            f"time_weight: must be > 0 (with time_weight 0 the optimum is an endless plan), got {time_weight!r}"
        )
    max_iterations = check_int(max_iterations, "max_iterations", ge=1)
    knots_per_segment = check_int(knots_per_segment, "knots_per_segment", ge=1)
    t0 = check_scalar(t0, "t0")
    lo = _bound(position_lower, "position_lower", n, -np.inf)
    hi = _bound(position_upper, "position_upper", n, np.inf)
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        j = int(bad[0])
        raise InputError(f"position_lower[{j}] (joint {j + 1}): must be <= position_upper[{j}] = {float(hi[j])!r}, got {float(lo[j])!r}")
    out = np.argwhere((Q < lo) | (Q > hi))
    if out.size:
        i, j = (int(v) for v in out[0])
        raise LimitError(
            f"waypoints[{i}, {j}] (joint {j + 1}): must be within the position limits "
            f"[{lo[j]:.6g}, {hi[j]:.6g}] rad, got {float(Q[i, j])!r}"
        )
    moves = np.abs(np.diff(Q, axis=0))
    if np.all(moves == 0) and not any(np.any(v) for v in vecs.values()):
        raise InputError("waypoints: must hold some motion (all are equal and the ends are at rest), got no motion to time")
    limits = [(1, vmax), (2, amax)]
    if jmax is not None:
        # Per-joint inf jerk limits: a cap no curve reaches keeps the arrays uniform.
        limits.append((3, np.where(np.isfinite(jmax), jmax, 1e300)))
    bc = dict(v0=vecs["v0"], vf=vecs["vf"], a0=vecs["a0"], af=vecs["af"])
    return _Setup(Q, vmax, limits, bc, lo, hi, moves, jmax, time_weight, jerk_weight, t0, max_iterations,
                  knots_per_segment)


def _start(p: _Setup):
    """The starting intervals and their plan: each segment as a rest-to-rest quintic,
    stretched onto the limits."""
    build, moves, vmax, limits, jmax = p.build, p.moves, p.vmax, p.limits, p.jmax
    amax = limits[1][1]
    # Each segment as a rest-to-rest quintic (peak factors 15/8 for velocity, 10/√3 for
    # acceleration, 60 for jerk), then stretched onto the limits.
    peaks = [moves * 1.875 / vmax, np.sqrt(moves * 5.7735 / amax)]
    if jmax is not None:
        peaks.append(np.cbrt(moves * 60.0 / limits[2][1]))
    h0 = np.max(np.maximum.reduce(peaks), axis=1)
    h0 = np.maximum(h0, 0.05 * max(float(np.mean(h0)), 1e-3))
    h0, traj0, _ = _stretch_to_feasible(build, h0, limits, start_on_limit=True)
    return h0, traj0


def _optimise(p: _Setup, h0, traj0):
    """SLSQP over the intervals, position constraints first only near the limits, then
    everywhere (from restored ratios if the start overshoots): ``(result or None, the
    fallback start's plan, SLSQP's last result)``."""
    build, Q, vmax, limits, lo, hi, bc = p.build, p.Q, p.vmax, p.limits, p.lo, p.hi, p.bc
    time_weight, jerk_weight, max_iterations = p.time_weight, p.jerk_weight, p.max_iterations
    spline = _Spline(Q, bc["v0"], bc["vf"], bc["a0"], bc["af"])
    # Position constraints only where a waypoint lies within reach of a limit (a segment
    # at full speed for the longest starting interval); if the result still overshoots
    # elsewhere, the optimisation is repeated with every finite position limit.
    reach = vmax * float(np.max(h0))
    near = [np.isfinite(lo) & (Q.min(axis=0) - lo < reach), np.isfinite(hi) & (hi - Q.max(axis=0) < reach)]
    every = [np.isfinite(lo), np.isfinite(hi)]
    if all(np.array_equal(a, b) for a, b in zip(near, every)):
        near = every  # one attempt is enough
    result = None
    starts = [(near, h0)] + ([] if near is every else [(every, h0)])
    while starts:
        masks, start = starts.pop(0)
        prob = _Problem(spline, limits, lo, hi, masks, float(time_weight), float(jerk_weight), start)
        # The linear algebra is small (tens of unknowns): BLAS threads cost more than
        # they give, several times so on a loaded machine.
        with threadpool_limits(limits=1, user_api="blas"):
            res = minimize(
                prob.fun,
                np.ones_like(start),
                jac=prob.jac,
                method="SLSQP",
                bounds=[(1e-4, None)] * start.size,
                constraints=[{"type": "ineq", "fun": prob.cons, "jac": prob.cons_jac}],
                options={"maxiter": int(max_iterations), "ftol": 1e-8},
            )
        if np.all(np.isfinite(res.x)) and np.all(res.x > 0):
            h, traj, stretch = _stretch_to_feasible(build, res.x * start, limits)
            pk = exact_peaks(traj)
            if not pk.outside(lo, hi):
                result = (h, traj, pk, stretch, res)
                break
        if masks is every and start is h0:
            # SLSQP could not leave an overshooting start. The overshoot depends only on
            # the ratios of the intervals (a stretch keeps the shape), so first find
            # ratios that stay inside the limits, stretch them onto the derivative
            # limits, and optimise from there.
            restored = _restore_positions(spline, lo, hi, every, h0)
            if restored is not None:
                hr, tr_r, _ = _stretch_to_feasible(build, restored, limits, start_on_limit=True)
                pk_r = exact_peaks(tr_r)
                if not pk_r.outside(lo, hi):
                    traj0 = tr_r
                    starts.append((every, hr))
    return result, traj0, res


def _finish(p: _Setup, result, traj0, res, initial: float):
    """The plan (the optimiser's, else the fallback start's, refined with extra knots
    when asked) and its :class:`TimeOptimalInfo`."""
    Q, bc, limits, lo, hi, t0 = p.Q, p.bc, p.limits, p.lo, p.hi, p.t0
    time_weight, jerk_weight, max_iterations, knots_per_segment = (p.time_weight, p.jerk_weight, p.max_iterations,
                                                                   p.knots_per_segment)
    if result is None:
        # The optimiser's point overshoots a position limit: fall back on a start that
        # does not (the restored ratios), if there is one.
        pk0 = exact_peaks(traj0)
        if pk0.outside(lo, hi):
            j = int(np.argmax(np.maximum(lo - pk0.q_min, pk0.q_max - hi)))
            raise InputError(
                f"waypoints: must leave room to stay inside the position limits between them: no timing found "
                f"that keeps joint {j + 1} inside [{lo[j]:.6g}, {hi[j]:.6g}] rad (move the waypoints away from the "
                f"limit), got a curve reaching [{pk0.q_min[j]:.6g}, {pk0.q_max[j]:.6g}] rad"
            )
        result = (np.diff(traj0.times), traj0, pk0, 1.0, res)
    h, traj, pk, stretch, res = result
    iterations = int(getattr(res, "nit", 0))
    if knots_per_segment > 1:
        refined = _refine(traj, Q, bc, limits, lo, hi, float(time_weight), float(jerk_weight), knots_per_segment,
                          int(max_iterations), t0)
        if refined is not None:
            traj, res2, stretch = refined
            iterations += int(getattr(res2, "nit", 0))
    info = TimeOptimalInfo(
        duration_s=traj.duration,
        initial_duration_s=initial,
        iterations=iterations,
        success=bool(res.success),
        message=str(res.message),
        stretch=stretch,
    )
    return traj, info


def _objective(traj: Trajectory, tw: float, jw: float) -> float:
    return tw * traj.duration + jw * float(traj.measures().jerk_squared_integral.sum())


def _refine(traj, Q, bc, limits, lo, hi, tw, jw, r, max_iterations, t0):
    """Second stage: ``r - 1`` extra knots inside every segment, their positions free.

    Starts from ``traj`` itself (the same curve, knots inserted on it: by uniqueness of
    the C⁴ interpolant it is reproduced exactly), so the result is never worse. Returns
    ``(trajectory, SLSQP result, stretch)`` or ``None`` if nothing better was found.
    SLSQP stops after :data:`REFINE_ITERATIONS`; its last point, stretched onto the
    limits, is kept only if it beats ``traj``.
    """
    h_user = np.diff(traj.times)
    frac = np.arange(r) / r
    t_full = np.concatenate([traj.times[:-1, None] + frac[None, :] * h_user[:, None], traj.times[-1:, None]], axis=None)
    Q_full = traj(t_full)
    Q_full[::r] = Q  # the waypoints exactly
    virtual = np.flatnonzero(np.arange(Q_full.shape[0]) % r != 0)
    h_full = np.diff(t_full)
    spline = _Spline(Q_full.copy(), bc["v0"], bc["vf"], bc["a0"], bc["af"])
    masks = [np.isfinite(lo), np.isfinite(hi)]
    prob = _Problem(spline, limits, lo, hi, masks, tw, jw, h_full, virtual=virtual)
    n = Q.shape[1]
    qb = [(None if not np.isfinite(lo[j]) else lo[j], None if not np.isfinite(hi[j]) else hi[j]) for j in range(n)]
    bounds = [(1e-4, None)] * h_full.size + qb * virtual.size
    x0 = np.concatenate([np.ones(h_full.size), Q_full[virtual].ravel()])
    with threadpool_limits(limits=1, user_api="blas"):
        res = minimize(prob.fun, x0, jac=prob.jac, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": prob.cons, "jac": prob.cons_jac}],
                       options={"maxiter": min(max_iterations, REFINE_ITERATIONS), "ftol": 1e-6})
    x = res.x
    if not (np.all(np.isfinite(x)) and np.all(x[: h_full.size] > 0)):
        return None
    Qn = Q_full.copy()
    Qn[virtual] = x[h_full.size:].reshape(virtual.size, n)

    def build(h):
        t = t0 + np.concatenate([[0.0], np.cumsum(h)])
        full = plan(t, Qn, "bspline5", **bc)
        return Trajectory(method="bspline5", times=t[::r], waypoints=Q, curve=full.curve)

    try:
        _, cand, stretch = _stretch_to_feasible(build, x[: h_full.size] * h_full, limits)
    except InputError:
        return None
    if exact_peaks(cand).outside(lo, hi) or _objective(cand, tw, jw) >= _objective(traj, tw, jw):
        return None
    return cand, res, stretch


def _restore_positions(spline: _Spline, lo, hi, masks, h0):
    """Interval ratios whose curve stays inside the position limits, or ``None``.

    Minimises ½·Σ min(0, g - margin)² over the position constraints ``g`` (L-BFGS-B,
    exact gradients); the shape is independent of a uniform stretch, so only the ratios
    matter. The margin (1e-6 of the joint range) leaves SLSQP a strictly feasible start.
    """
    prob = _Problem(spline, [], lo, hi, masks, 1.0, 0.0, h0)
    margin = 1e-6

    def f(x):
        g = prob.cons(x) - margin
        short = np.minimum(g, 0.0)
        return 0.5 * float(short @ short), prob.cons_jac(x).T @ short

    with threadpool_limits(limits=1, user_api="blas"):
        res = minimize(f, np.ones_like(h0), jac=True, method="L-BFGS-B", bounds=[(1e-3, 1e3)] * h0.size,
                       options={"maxiter": 500, "ftol": 1e-15, "gtol": 1e-12})
    if np.all(np.isfinite(res.x)) and np.min(prob.cons(res.x)) >= 0:
        return res.x * h0
    return None


def _stretch_to_feasible(build, h, limits, *, start_on_limit: bool = False, max_rounds: int = 60):
    """Stretch ``h`` uniformly until every derivative limit holds exactly.

    With zero end conditions one stretch by the worst ratio is exact (velocity scales as
    1/c, acceleration 1/c², jerk 1/c³); non-zero end velocities or accelerations change
    the shape under a stretch, hence the loop. ``start_on_limit`` first scales (up or
    down) by the worst ratio. Returns ``(h, trajectory, total stretch factor)``.
    """
    total = 1.0
    traj = build(h)
    if start_on_limit:
        worst = exact_peaks(traj).worst_ratio(limits)
        if worst > 0:
            h, total = h * worst, worst
            traj = build(h)
    for _ in range(max_rounds):
        worst = exact_peaks(traj).worst_ratio(limits)
        if worst <= 1.0 + 1e-12:  # well inside LIMIT_RTOL
            return h, traj, total
        factor = max(worst, 1.0 + 1e-9) * (1.0 + 1e-12)
        h = h * factor
        total *= factor
        traj = build(h)
    raise InputError(
        "v0/vf/a0/af: must leave a feasible timing (are end velocities or accelerations at their caps?), "
        f"got limits still exceeded by a factor {worst:.6g} after {max_rounds} stretches of the times"
    )
