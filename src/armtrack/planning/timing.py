"""Time allocation that keeps a speed cap: the planned peak |dq| of every joint ≤ the cap.

:func:`~armtrack.planning.allocate_times` gives each segment its largest joint
displacement over that joint's speed, which is the *mean* speed of the segment; a smooth
curve through the waypoints then peaks well above it (1.5× for one cubic or 1.875× for
one quintic rest-to-rest segment, about 1.9× on a UR5 path for the B-spline). Here the
plan is measured exactly (:meth:`Trajectory.measures`, extrema of the piecewise
polynomials) and its waypoint times stretched until the peak is within the cap.

Stretching all times by a factor ``r`` about ``t0`` maps the plan with zero end velocities
and accelerations onto ``q(t0 + (t − t0)/r)`` exactly (the planners are linear in the
waypoints and their heuristics scale as the segment slopes do), so its velocity peaks
drop by exactly ``1/r``: one rescale suffices. Non-zero end velocities or accelerations
stay fixed while the rest slows down, so the scale is not exact there and is repeated
until the cap holds.
"""

from __future__ import annotations

import numpy as np

from armtrack._validate import joint_vector, waypoint_array
from armtrack.errors import InputError
from armtrack.planning.trajectory import one_limit_spelling

__all__ = ["plan_within_velocity", "MAX_RESCALES"]

#: Rescalings :func:`plan_within_velocity` tries before it gives up (only plans with
#: non-zero end velocities or accelerations take more than one or two).
MAX_RESCALES = 60

# Stretch by the measured ratio times (1 + _MARGIN) so that round-off in re-planning
# cannot leave the peak one ulp above the cap (the result is still checked exactly).
_MARGIN = 1e-12
# Stop stretching beyond this (about 30 years): a cap not met by then never will be.
_LONGEST_S = 1e9


@one_limit_spelling
def plan_within_velocity(waypoints, max_velocity, method: str = "bspline5", *, v0=None, vf=None,
                         a0=None, af=None, min_segment_s: float = 0.1, t0: float = 0.0,
                         position_lower=None, position_upper=None, joint_names=None):
    """Plan through ``waypoints`` with times chosen so that every joint's peak speed ≤ its cap.

    Parameters
    ----------
    waypoints : array_like, shape (m+1, n)
        Joint positions [rad].
    max_velocity : float or array_like, shape (n,)
        Speed cap per joint [rad/s], > 0 (``inf``: no cap on that joint).
    method : {"cubic", "quintic", "bspline5"}
        Planner (see :func:`armtrack.planning.plan`).
    v0, vf, a0, af : array_like, shape (n,), optional
        End velocities [rad/s] and accelerations [rad/s²], default zero; ``|v0|`` and
        ``|vf|`` must be within the cap.
    min_segment_s : float
        Shortest segment of the first allocation [s], > 0.
    t0 : float
        Start time [s].
    position_lower, position_upper : float or array_like, shape (n,), optional
        Joint position limits [rad]: when given, the returned curve is checked against them
        exactly (:meth:`Trajectory.check_position_limits`, naming ``joint_names``).
        Stretching the times keeps the shape (zero end conditions), so it cannot bring an
        overshoot back inside.

    Returns
    -------
    Trajectory
        ``traj.measures().max_velocity <= max_velocity`` on every joint.

    Raises
    ------
    PositionLimitError
        When the curve leaves the given position limits.
    InputError
        For a bad cap, an end velocity above the cap, or (non-zero end conditions only)
        when :data:`MAX_RESCALES` rescalings do not bring the peak within the cap.
    """
    from armtrack.planning.planners import allocate_times, plan

    Q = waypoint_array(waypoints)
    n = Q.shape[1]
    cap = _speed_cap(max_velocity, n)
    ends = _end_conditions(v0, vf, a0, af, cap, n)
    kw = {k: ends[k] for k in ("v0", "vf")}
    if method != "cubic" or a0 is not None or af is not None:
        kw.update(a0=ends["a0"], af=ends["af"])  # plan() refuses a0/af for the cubic
    finite = np.isfinite(cap)
    # allocate_times takes finite speeds: an uncapped joint gets the largest float (no share)
    times = allocate_times(Q, np.where(finite, cap, np.finfo(float).max), min_segment_s=min_segment_s, t0=t0)
    ratio = np.inf
    for k in range(MAX_RESCALES + 1):
        traj = plan(times, Q, method, **kw)
        peak = traj.measures().max_velocity
        ratio = float(np.max(peak[finite] / cap[finite])) if finite.any() else 0.0
        if ratio <= 1.0:
            if position_lower is not None or position_upper is not None:
                traj.check_position_limits(position_lower, position_upper, joint_names=joint_names)
            return traj
        # Exact case: the first stretch by the ratio is the answer. Otherwise the fixed end
        # conditions make the ratio shrink slower than the stretch, so an overshoot that
        # survives is stretched ever harder (doubling its excess) rather than crept up on.
        factor = 1.0 + (ratio - 1.0) * 2.0**k
        times = t0 + (times - t0) * (factor * (1.0 + _MARGIN))
        if not np.all(np.isfinite(times)) or times[-1] - t0 > _LONGEST_S:
            break
    raise InputError(
        f"max_velocity: stretching the waypoint times ({k + 1} rescalings) left the peak speed "
        f"{ratio:.6g}× the cap; the end velocities and accelerations (v0, vf, a0, af) cannot be met within it"
    )


def _speed_cap(max_velocity, n: int) -> np.ndarray:
    """``max_velocity`` as one cap > 0 per joint (``inf``: none)."""
    cap = np.array(max_velocity, dtype=float) if np.ndim(max_velocity) else np.full(n, float(max_velocity))
    if cap.shape != (n,):
        raise InputError(f"max_velocity: must have shape ({n},) (one value per joint), got shape {cap.shape}")
    bad = np.flatnonzero(np.isnan(cap) | ~(cap > 0))
    if bad.size:
        j = int(bad[0])
        raise InputError(f"max_velocity[{j}] (joint {j + 1}): must be > 0, got {float(cap[j])!r}")
    return cap


def _end_conditions(v0, vf, a0, af, cap: np.ndarray, n: int) -> dict:
    """The end velocities and accelerations (default zero), the velocities within the cap."""
    ends = {}
    for key, value in (("v0", v0), ("vf", vf), ("a0", a0), ("af", af)):
        ends[key] = np.zeros(n) if value is None else joint_vector(value, key, n)
    for key in ("v0", "vf"):
        over = np.flatnonzero(np.abs(ends[key]) > cap)
        if over.size:
            j = int(over[0])
            raise InputError(f"{key}[{j}] (joint {j + 1}): must be within max_velocity = {cap[j]:g} rad/s, "
                             f"got {float(ends[key][j])!r}")
    return ends
