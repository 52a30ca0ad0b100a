"""Joint-space planners: cubic, quintic and the quintic non-uniform B-spline (docs/method.md §2).

All three build on scipy's piecewise-polynomial machinery instead of hand-written
algebra: ``CubicHermiteSpline`` (cubic), ``BPoly`` (quintic Hermite segments, Bernstein
control points from the end conditions) and ``make_interp_spline`` (the paper's B-spline,
Eq. 4–8).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.interpolate import BPoly, CubicHermiteSpline, make_interp_spline

from armtrack._validate import as_array, as_float_array, increasing_times, joint_vector, unknown_name, waypoint_array
from armtrack.errors import InputError
from armtrack.planning.trajectory import Trajectory, one_limit_spelling

__all__ = ["plan", "allocate_times", "heuristic_via_slopes", "METHODS", "PROFILES", "PLANNERS", "Planner"]

#: Longest plan :func:`allocate_times` gives [s] (about 30 years): a speed cap that needs
#: longer is a mistake (a unit, an exponent), refused by name before the times overflow.
LONGEST_PLAN_S = 1e9

from armtrack.planning.methods import DEFAULT_METHOD, METHODS, PROFILES  # noqa: E402  (re-exported)


# --------------------------------------------------------------------------- validation
def _as_vector(value, name: str, n: int) -> np.ndarray:
    return np.zeros(n) if value is None else joint_vector(value, name, n)


def _as_via(value, name: str, m1: int, n: int) -> np.ndarray | None:
    if value is None:
        return None
    v = as_float_array(value, name)
    if v.shape != (m1, n):
        raise InputError(f"{name}: must have shape ({m1}, {n}) (one row per waypoint), got shape {v.shape}")
    return as_array(v, name, (m1, n), joint_axis=1)


# --------------------------------------------------------------------------- heuristics
def heuristic_via_slopes(t: np.ndarray, y: np.ndarray, start, end) -> np.ndarray:
    """Via-point derivatives by the textbook heuristic (Craig, *Introduction to Robotics*, §7.3).

    At an interior point the derivative is the mean of the two adjacent segment slopes,
    or zero where the slope changes sign (or either is zero); the ends take ``start`` and
    ``end``.

    Parameters
    ----------
    t : ndarray, shape (m+1,)
    y : ndarray, shape (m+1, n)
    start, end : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (m+1, n)
    """
    slope = np.diff(y, axis=0) / np.diff(t)[:, None]
    d = np.empty_like(y)
    d[0], d[-1] = start, end
    left, right = slope[:-1], slope[1:]
    same_sign = np.sign(left) * np.sign(right) > 0
    d[1:-1] = np.where(same_sign, 0.5 * (left + right), 0.0)
    return d


@one_limit_spelling
def allocate_times(waypoints, max_velocity, *, min_segment_s: float = 0.1, t0: float = 0.0) -> np.ndarray:
    """Waypoint times from a maximum joint speed.

    Each segment lasts the largest joint displacement over that joint's maximum speed,
    and at least ``min_segment_s``.

    Parameters
    ----------
    waypoints : array_like, shape (m+1, n) [rad]
    max_velocity : float or array_like, shape (n,) [rad/s], > 0
    min_segment_s : float [s], > 0
    t0 : float [s]

    Returns
    -------
    ndarray, shape (m+1,)

    Raises
    ------
    InputError
        Naming ``max_velocity``, when a cap is so small that the plan would last longer
        than :data:`LONGEST_PLAN_S`.
    """
    Q = waypoint_array(waypoints)
    vmax = _as_vector(max_velocity, "max_velocity", Q.shape[1])
    bad = np.flatnonzero(vmax <= 0)
    if bad.size:
        j = int(bad[0])
        raise InputError(f"max_velocity[{j}] (joint {j + 1}): must be > 0, got {float(vmax[j])!r}")
    if not (np.isfinite(min_segment_s) and min_segment_s > 0):
        raise InputError(f"min_segment_s: must be > 0, got {min_segment_s!r}")
    if not np.isfinite(t0):
        raise InputError(f"t0: must be finite, got {t0!r}")
    with np.errstate(over="ignore"):
        per_joint = np.abs(np.diff(Q, axis=0)) / vmax
    seg = np.maximum(np.max(per_joint, axis=1), min_segment_s)
    times = t0 + np.concatenate([[0.0], np.cumsum(seg)])
    if not (np.isfinite(times[-1]) and times[-1] - t0 <= LONGEST_PLAN_S):
        # name the cap that asks for the longest move, not the times it overflows into
        i, j = np.unravel_index(int(np.argmax(np.where(np.isfinite(per_joint), per_joint, np.inf))), per_joint.shape)
        raise InputError(
            f"max_velocity[{j}] (joint {j + 1}): must be large enough to move through the waypoints in at most "
            f"{LONGEST_PLAN_S:g} s, got {float(vmax[j])!r} rad/s (its {abs(Q[i + 1, j] - Q[i, j]):.6g} rad move "
            f"from waypoint {i} to {i + 1} alone would take {float(per_joint[i, j]):.3g} s)"
        )
    return times


# --------------------------------------------------------------------------- the planner
def unwrap_continuous(Q: np.ndarray, position_lower, position_upper, continuous: str = "shortest") -> np.ndarray:
    """``Q`` with the continuous joints (range ``(−inf, inf)``) unwrapped, or as given
    (:func:`armtrack.robots.continuous.unwrap_waypoints`); unchanged without both limits."""
    from armtrack.robots.continuous import check_continuous_mode, continuous_mask, unwrap_waypoints

    mode = check_continuous_mode(continuous)
    if position_lower is None or position_upper is None:
        return Q
    n = Q.shape[1]
    lo, hi = (np.asarray(v, dtype=float) for v in (position_lower, position_upper))
    if lo.shape not in ((), (n,)) or hi.shape not in ((), (n,)):
        return Q  # the limit check names the mistake
    return unwrap_waypoints(Q, continuous_mask(np.broadcast_to(lo, (n,)), np.broadcast_to(hi, (n,))), mode)


@one_limit_spelling
def plan(times, waypoints, method: str = DEFAULT_METHOD, *, v0=None, vf=None, a0=None, af=None, via_velocities=None,
         via_accelerations=None, max_velocity=None, min_segment_s: float = 0.1, max_acceleration=None,
         position_lower=None, position_upper=None, joint_names=None, continuous: str = "shortest") -> Trajectory:
    """Plan a smooth joint trajectory through waypoints.

    Parameters
    ----------
    times : array_like, shape (m+1,) or None
        Strictly increasing waypoint times [s]. ``None``: allocate them with
        :func:`allocate_times` from ``max_velocity``.
    waypoints : array_like, shape (m+1, n)
        Joint positions [rad], at least two.
    method : {"cubic", "quintic", "bspline5", "trapezoidal"}
        ``cubic``: C¹ per-segment cubics; ``quintic``: C² per-segment quintics (paper
        Eq. 1–3); ``bspline5``: the paper's C⁴ quintic non-uniform B-spline (Eq. 4–8);
        ``trapezoidal``: a synchronised trapezoidal velocity profile resting at every
        waypoint (:mod:`armtrack.planning.trapezoidal`; no end or via conditions).
    v0, vf : array_like, shape (n,), optional
        End velocities [rad/s], default zero.
    a0, af : array_like, shape (n,), optional
        End accelerations [rad/s²], default zero (``quintic`` and ``bspline5``; passing
        them with ``cubic`` is an error).
    via_velocities, via_accelerations : array_like, shape (m+1, n), optional
        Explicit velocities / accelerations at every waypoint (``cubic``/``quintic``),
        replacing the heuristic; their first and last rows override ``v0, vf`` / ``a0, af``.
    max_velocity : float or array_like, shape (n,), optional
        Used only when ``times`` is None [rad/s]: the waypoint times are then chosen so
        that every joint's planned peak |dq| is within it
        (:func:`armtrack.planning.timing.plan_within_velocity`).
    min_segment_s : float
        Shortest segment of the time allocation [s].
    max_acceleration : float or array_like, shape (n,), optional
        ``trapezoidal`` only, when ``times`` is None [rad/s²]: with ``max_velocity``, the
        per-joint caps of the fastest profile.
    position_lower, position_upper : float or array_like, shape (n,), optional
        Joint position limits [rad] (a robot's ``position_lower``/``position_upper``):
        when given, the whole curve is checked against them exactly
        (:meth:`Trajectory.check_position_limits`; ``joint_names`` are named in its
        message). A smooth curve can overshoot between waypoints that are all inside.
        A joint whose range is ``(−inf, inf)`` is continuous (see ``continuous``).
    continuous : {"shortest", "as_given"}
        ``shortest`` (default, as MoveIt): each waypoint of a continuous joint is replaced
        by its equivalent angle (±2πk) nearest the previous waypoint before planning
        (:func:`armtrack.robots.continuous.unwrap_waypoints`; the first is kept), so
        3.0 → −3.0 rad travels 0.283 rad; ``Trajectory.waypoints`` holds the unwrapped
        angles. ``as_given`` keeps the literal angles. Without position limits no joint
        is continuous.

    Returns
    -------
    Trajectory

    Raises
    ------
    PositionLimitError
        When the curve leaves the given position limits (a :class:`LimitError` naming the
        joint, time, value and limit; ``plan_time_optimal`` keeps positions inside).
    """
    if not isinstance(method, str) or method not in PLANNERS:
        raise InputError(unknown_name("method", "planner", method, tuple(PLANNERS)))
    Q = unwrap_continuous(waypoint_array(waypoints), position_lower, position_upper, continuous)
    ends = dict(v0=v0, vf=vf, a0=a0, af=af, via_velocities=via_velocities, via_accelerations=via_accelerations)
    traj = PLANNERS[method].plan(method, times, Q, ends, max_velocity=max_velocity, min_segment_s=min_segment_s,
                                 max_acceleration=max_acceleration, position_lower=position_lower,
                                 position_upper=position_upper, joint_names=joint_names)
    return traj


# ---------------------------------------------------------------------- the planner table
def _plan_profile(method, times, Q, ends, *, max_velocity, min_segment_s, max_acceleration, position_lower,
                  position_upper, joint_names) -> Trajectory:
    """A velocity profile (``trapezoidal``): :func:`armtrack.planning.trapezoidal.plan_trapezoidal`."""
    from armtrack.planning.trapezoidal import plan_trapezoidal

    traj = plan_trapezoidal(times, Q, max_velocity=max_velocity, max_acceleration=max_acceleration,
                            min_segment_s=min_segment_s, ends=tuple(ends.items()))
    if position_lower is not None or position_upper is not None:
        traj.check_position_limits(position_lower, position_upper, joint_names=joint_names)
    return traj


def _plan_interpolating(method, times, Q, ends, *, max_velocity, min_segment_s, max_acceleration, position_lower,
                        position_upper, joint_names) -> Trajectory:
    """An interpolating planner of :data:`PLANNERS`: its curve through ``Q`` at ``times``
    (allocated from ``max_velocity`` when None), checked against the position limits."""
    if max_acceleration is not None:
        raise InputError(f"max_acceleration: used only by method 'trapezoidal', not {method!r}")
    m1, n = Q.shape
    if times is None:
        if max_velocity is None:
            raise InputError("times: not given, so max_velocity is required to allocate them")
        if ends["via_velocities"] is not None or ends["via_accelerations"] is not None:
            raise InputError("via_velocities/via_accelerations: need explicit times (they do not scale with them)")
        from armtrack.planning.timing import plan_within_velocity

        return plan_within_velocity(Q, max_velocity, method, v0=ends["v0"], vf=ends["vf"], a0=ends["a0"],
                                    af=ends["af"], min_segment_s=min_segment_s, position_lower=position_lower,
                                    position_upper=position_upper, joint_names=joint_names)
    if max_velocity is not None:  # it chooses times; given times it would be ignored in silence
        raise InputError("max_velocity: allocates the waypoint times, so it cannot be given with times "
                         "(check a plan at given times with Trajectory.check_limits)")
    t = increasing_times(times, "times", m1)
    given = {"via": ends["via_velocities"] is not None or ends["via_accelerations"] is not None,
             "via_accelerations": ends["via_accelerations"] is not None,
             "end_accelerations": ends["a0"] is not None or ends["af"] is not None}
    v0, vf = _as_vector(ends["v0"], "v0", n), _as_vector(ends["vf"], "vf", n)
    a0, af = _as_vector(ends["a0"], "a0", n), _as_vector(ends["af"], "af", n)
    V = _as_via(ends["via_velocities"], "via_velocities", m1, n)
    A = _as_via(ends["via_accelerations"], "via_accelerations", m1, n)
    planner = PLANNERS[method]
    for what, message in planner.refuses:
        if given[what]:
            raise InputError(message)
    try:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            traj = Trajectory(method=method, times=t, waypoints=Q, curve=planner.curve(t, Q, v0, vf, a0, af, V, A))
    except ValueError as exc:
        if "infs or NaNs" not in str(exc):
            raise InputError(f"times/waypoints: scipy cannot build the {method!r} curve: {exc}") from None
        traj = None
    if traj is None or not all(np.all(np.isfinite(d.c)) for d in traj._derivatives):
        h = float(np.min(np.diff(t)))
        raise InputError(
            f"times: the shortest segment ({h!r} s) is too short for these waypoints; "
            "the trajectory or its derivatives overflow"
        )
    if position_lower is not None or position_upper is not None:
        traj.check_position_limits(position_lower, position_upper, joint_names=joint_names)
    return traj


def _bspline5_curve(t, Q, v0, vf, a0, af, V, A):
    # Eq. 6 knots (ends repeated k+1 = 6 times, interior knots at the waypoint times)
    # are make_interp_spline's default for k = 5; Eq. 8 is the bc_type.
    return make_interp_spline(t, Q, k=5, bc_type=([(1, v0), (2, a0)], [(1, vf), (2, af)]))


def _cubic_curve(t, Q, v0, vf, a0, af, V, A):
    if V is None:
        V = heuristic_via_slopes(t, Q, v0, vf)
    return CubicHermiteSpline(t, Q, V, axis=0)


def _quintic_curve(t, Q, v0, vf, a0, af, V, A):
    if V is None:
        V = heuristic_via_slopes(t, Q, v0, vf)
    if A is None:
        A = heuristic_via_slopes(t, V, a0, af)
    return _quintic_hermite(t, Q, V, A)


@dataclass(frozen=True)
class Planner:
    """One row of :data:`PLANNERS`: how :func:`plan` plans with a method.

    ``plan(method, times, Q, ends, **limits)`` plans; ``curve(t, Q, v0, vf, a0, af, V, A)``
    builds an interpolating planner's curve; ``refuses``: ``(what, message)`` pairs, what
    the method cannot meet (``"via"``: via velocities or accelerations,
    ``"via_accelerations"``, ``"end_accelerations"``: ``a0``/``af``), checked in order."""

    plan: Callable
    curve: Callable | None = None
    refuses: tuple[tuple[str, str], ...] = ()


#: The planners :func:`plan` dispatches to, by name (:data:`METHODS` then :data:`PROFILES`).
PLANNERS: dict[str, Planner] = {
    "cubic": Planner(_plan_interpolating, _cubic_curve, (
        ("via_accelerations", "via_accelerations: not supported by method 'cubic' (C¹ only)"),
        # A cubic cannot also meet end accelerations; ignoring them silently would hand
        # back a trajectory that does not satisfy what was asked for.
        ("end_accelerations", "a0/af: not supported by method 'cubic' (it fixes only positions and velocities)"))),
    "quintic": Planner(_plan_interpolating, _quintic_curve),
    "bspline5": Planner(_plan_interpolating, _bspline5_curve, (
        ("via", "via_velocities/via_accelerations: not supported by method 'bspline5' (C⁴ fixes them)"),)),
    "trapezoidal": Planner(_plan_profile),
}
assert tuple(PLANNERS) == METHODS + PROFILES


def _quintic_hermite(t: np.ndarray, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> BPoly:
    """One quintic per interval meeting q, v, a at both ends, as a vector-valued ``BPoly``.

    Same curve as ``BPoly.from_derivatives(t, [[q, v, a], …])`` (paper Eq. 1–3), with the
    Bernstein control points written out so that all segments are built at once
    (``from_derivatives`` loops over segments in Python). For a segment of length h the
    control points of a degree-5 Bernstein polynomial with end values q, derivatives v and
    second derivatives a are ``q0, q0 + h v0/5, q0 + 2h v0/5 + h² a0/20`` and, mirrored,
    ``q1 − 2h v1/5 + h² a1/20, q1 − h v1/5, q1``.
    """
    h = np.diff(t)[:, None]
    q0, q1, v0, v1, a0, a1 = Q[:-1], Q[1:], V[:-1], V[1:], A[:-1], A[1:]
    c = np.stack(
        [
            q0,
            q0 + h * v0 / 5.0,
            q0 + 2.0 * h * v0 / 5.0 + h * h * a0 / 20.0,
            q1 - 2.0 * h * v1 / 5.0 + h * h * a1 / 20.0,
            q1 - h * v1 / 5.0,
            q1,
        ]
    )  # (6, m, n)
    return BPoly(c, t)
