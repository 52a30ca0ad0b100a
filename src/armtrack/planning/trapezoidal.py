"""Trapezoidal velocity profiles through waypoints, rest at each (``plan(..., "trapezoidal")``).

What MATLAB's ``trapveltraj`` and the Robotics Toolbox's ``trapezoidal``/``mstraj`` give:
on each segment every joint accelerates at a constant rate, cruises at a constant speed
and decelerates to rest at the next waypoint (parabolic blends of duration ``t_b`` around
a linear part). The joints are synchronised: all of them follow one normalised profile
``s(t)`` from 0 to 1, ``q_j = q_j,a + (q_j,b − q_j,a) s(t)``, so they start and arrive
together and share the blend instants.

* With waypoint ``times``, each segment of duration ``T`` has ``t_b = T/3``: the cruise
  speed is 1.5 times the mean, the Robotics Toolbox's default ``V``.
* Without them, each segment is the fastest synchronised profile within the per-joint
  ``max_velocity`` and ``max_acceleration``: ``ṡ ≤ min_j v_j/|Δq_j|``, ``s̈ ≤ min_j
  a_j/|Δq_j|``, a triangle when the speed cap is out of reach; stretched in time to last
  at least ``min_segment_s``.

In the blend of length ``t_b`` and cruise speed ``V_j = Δq_j/(T − t_b)`` this is the
Toolbox's ``trapezoidal(q0, qf, t, V)``, whose blend time is ``t_b = (q0 − qf + V T)/V``.
The curve is a piecewise quadratic (``scipy.interpolate.PPoly``): C¹, its acceleration
steps at the blend ends, its jerk is zero inside the pieces (impulses at the steps are not
part of ``Trajectory.measures()``).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

from armtrack._validate import check_limit
from armtrack.errors import InputError
from armtrack.planning.trajectory import one_limit_spelling

__all__ = ["trapezoidal_curve", "minimum_time_segments", "BLEND_FRACTION"]

#: Blend time over segment duration when the times are given (cruise 1.5× the mean speed).
BLEND_FRACTION = 1.0 / 3.0


def minimum_time_segments(Q: np.ndarray, max_velocity, max_acceleration, min_segment_s: float):
    """Duration and blend time of the fastest synchronised profile on each segment.

    Parameters
    ----------
    Q : ndarray, shape (m+1, n)
        Waypoints [rad].
    max_velocity, max_acceleration : float or array_like, shape (n,)
        Per-joint caps [rad/s], [rad/s²], > 0 (``inf``: none).
    min_segment_s : float
        Shortest segment [s], > 0 (a segment where no joint moves lasts this long).

    Returns
    -------
    durations, blends : ndarray, shape (m,)
        ``T`` and ``t_b`` [s] per segment.
    """
    n = Q.shape[1]
    vmax = check_limit(max_velocity, "max_velocity", n)
    amax = check_limit(max_acceleration, "max_acceleration", n)
    if not (np.isfinite(min_segment_s) and min_segment_s > 0):
        raise InputError(f"min_segment_s: must be > 0, got {min_segment_s!r}")
    d = np.abs(np.diff(Q, axis=0))  # (m, n)
    with np.errstate(divide="ignore"):
        s_vel = np.min(np.where(d > 0, vmax / d, np.inf), axis=1)  # cap on ds/dt [1/s]
        s_acc = np.min(np.where(d > 0, amax / d, np.inf), axis=1)  # cap on d²s/dt² [1/s²]
    moving = np.any(d > 0, axis=1)
    stuck = np.flatnonzero(moving & ~np.isfinite(s_acc))
    if stuck.size:
        i = int(stuck[0])
        raise InputError(
            f"max_acceleration: every joint that moves on segment {i + 1} (waypoints {i} to {i + 1}) is "
            "unbounded; give a finite acceleration limit"
        )
    T = np.zeros(len(d))
    tb = np.zeros(len(d))
    tri = s_vel**2 >= s_acc  # the speed cap is not reached: triangle
    with np.errstate(divide="ignore", invalid="ignore"):
        tb = np.where(tri, 1.0 / np.sqrt(s_acc), s_vel / s_acc)
        T = np.where(tri, 2.0 * tb, 1.0 / s_vel + s_vel / s_acc)
    T, tb = np.where(moving, T, 0.0), np.where(moving, tb, 0.0)
    # a profile lasting r times longer keeps within the caps (speed / r, acceleration / r²)
    r = np.where(T < min_segment_s, min_segment_s / np.where(T > 0, T, 1.0), 1.0)
    T = np.where(moving, T * r, min_segment_s)
    tb = np.where(moving, tb * r, min_segment_s * BLEND_FRACTION)
    return T, tb


def trapezoidal_curve(times: np.ndarray, Q: np.ndarray, blends: np.ndarray) -> PPoly:
    """The piecewise-quadratic synchronised trapezoidal curve through ``Q``, rest at each waypoint.

    Parameters
    ----------
    times : ndarray, shape (m+1,)
        Waypoint times [s], strictly increasing.
    Q : ndarray, shape (m+1, n)
        Waypoints [rad].
    blends : ndarray, shape (m,)
        Blend time of each segment [s], ``0 < t_b <= T/2``.

    Returns
    -------
    scipy.interpolate.PPoly
        Vector valued over the joints, coefficients shape ``(3, pieces, n)``.
    """
    T = np.diff(times)
    if np.any(blends <= 0) or np.any(blends > 0.5 * T * (1 + 1e-12)):
        raise InputError("blends: each must be in (0, T/2] of its segment")
    blends = np.minimum(blends, 0.5 * T)
    x, c = [], []
    for i in range(len(T)):
        q0, qf, tb = Q[i], Q[i + 1], blends[i]
        V = (qf - q0) / (T[i] - tb)  # cruise velocity, shared blend time: all joints together
        a = V / tb
        zero = np.zeros_like(q0)
        x.append(times[i])
        c.append([0.5 * a, zero, q0])
        if T[i] - 2.0 * tb > 1e-12 * max(1.0, T[i]):  # a cruise phase
            x.append(times[i] + tb)
            c.append([zero, V, q0 + 0.5 * V * tb])
        x.append(times[i + 1] - tb)
        c.append([-0.5 * a, V, qf - 0.5 * V * tb])
    x.append(times[-1])
    return PPoly(np.transpose(np.array(c), (1, 0, 2)), np.array(x))


@one_limit_spelling
def plan_trapezoidal(times, Q: np.ndarray, *, max_velocity=None, max_acceleration=None, min_segment_s: float = 0.1,
                     ends=()):
    """A synchronised trapezoidal :class:`~armtrack.planning.Trajectory` through ``Q`` (validated).

    Parameters
    ----------
    times : array_like, shape (m+1,) or None
        Waypoint times [s] (blend a third of each segment), or ``None``: the fastest
        profile within ``max_velocity`` and ``max_acceleration``.
    Q : ndarray, shape (m+1, n)
        Waypoints [rad], validated by the caller.
    max_velocity, max_acceleration : float or array_like, shape (n,), optional
        Per-joint caps [rad/s], [rad/s²] (only without ``times``; both required then).
    min_segment_s : float
        Shortest segment without ``times`` [s].
    ends : sequence of (name, value)
        End or via conditions the caller was given; any that is not ``None`` is refused
        (the profile rests at every waypoint).
    """
    from armtrack._validate import increasing_times
    from armtrack.planning.trajectory import Trajectory

    for name, value in ends:
        if value is not None:
            raise InputError(f"{name}: not supported by method 'trapezoidal' (it rests at every waypoint)")
    if times is None:
        if max_velocity is None or max_acceleration is None:
            missing = "max_velocity" if max_velocity is None else "max_acceleration"
            raise InputError(f"{missing}: required by method 'trapezoidal' when times is None (it sets the profile)")
        T, tb = minimum_time_segments(Q, max_velocity, max_acceleration, min_segment_s)
        t = np.concatenate([[0.0], np.cumsum(T)])
    else:
        if max_velocity is not None or max_acceleration is not None:
            raise InputError("max_velocity/max_acceleration: used only when times is None (they choose the times)")
        t = increasing_times(times, "times", Q.shape[0])
        tb = np.diff(t) * BLEND_FRACTION
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        curve = trapezoidal_curve(t, Q, tb)
    if not np.all(np.isfinite(curve.c)):
        raise InputError(
            f"times: the shortest segment ({float(np.min(np.diff(t)))!r} s) is too short for these waypoints; "
            "the trajectory or its derivatives overflow"
        )
    return Trajectory(method="trapezoidal", times=t, waypoints=Q, curve=curve)
