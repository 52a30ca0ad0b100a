"""``armtrack plan --time-optimal``: the fastest bspline5 plan within velocity,
acceleration and jerk limits."""

from __future__ import annotations

import numpy as np

from armtrack.cli._shared import float_list
from armtrack.errors import InputError


def joint_limit_option(text, name: str, dof: int, default=None) -> np.ndarray | None:
    """A per-joint list or one value for every joint, > 0."""
    from armtrack._validate import joint_vector

    if text is None:
        return default
    v = float_list(text, name)
    v = joint_vector(v[0] if len(v) == 1 else v, name, dof)
    bad = np.flatnonzero(v <= 0)
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] (joint {bad[0] + 1}): must be > 0, got {float(v[bad[0]])!r}")
    return v


def acceleration_option(args, robot, flag: str) -> np.ndarray:
    """``--max-acceleration``, or else the robot's published acceleration limits; an error
    naming the robot and why when neither is there."""
    amax = joint_limit_option(args.max_acceleration, "--max-acceleration", robot.dof, robot.acceleration_limit)
    if amax is None or not np.all(np.isfinite(amax)):
        why = f" ({robot.limits_source})" if robot.limits_source else ""
        raise InputError(f"--max-acceleration: must be given with {flag}: robot {robot.name!r} carries no acceleration "
                         f"limits{why} (rad/s², per joint or one value)")
    return amax


def run_time_optimal(args, robot, Q) -> int:
    from armtrack.cli.plan import write_outputs
    from armtrack.planning import plan_time_optimal

    if args.times is not None:
        raise InputError(f"--times: must not be given with --time-optimal (it chooses the times), got {args.times!r}")
    if args.method != "bspline5":
        raise InputError(f"--method: must be bspline5 with --time-optimal, got {args.method!r}")
    if not (np.isfinite(args.jerk_weight) and args.jerk_weight >= 0):
        raise InputError(f"--jerk-weight: must be >= 0, got {args.jerk_weight!r}")
    if args.knots_per_segment < 1:
        raise InputError(f"--knots-per-segment: must be >= 1, got {args.knots_per_segment!r}")
    vmax = joint_limit_option(args.max_velocity, "--max-velocity", robot.dof, robot.velocity_limit)
    if not np.all(np.isfinite(vmax)) or np.any(vmax <= 0):
        raise InputError("--max-velocity: must be given: the robot has no finite velocity limits to default to")
    amax = acceleration_option(args, robot, "--time-optimal")
    jmax = joint_limit_option(args.max_jerk, "--max-jerk", robot.dof, robot.jerk_limit)
    traj, info = plan_time_optimal(
        Q, vmax, amax, jmax, jerk_weight=args.jerk_weight, knots_per_segment=args.knots_per_segment,
        position_lower=robot.position_lower, position_upper=robot.position_upper, return_info=True,
        continuous=args.continuous,
    )
    collision = write_outputs(args, traj, robot, "--max-velocity, --max-acceleration, --max-jerk")
    m = traj.measures()
    print(
        f"time-optimal bspline5: {len(traj.times)} waypoints, {traj.duration:.6g} s "
        f"(start {info.initial_duration_s:.6g} s, {info.iterations} SLSQP iterations), {robot.dof} joints -> {args.out}; "
        f"{collision}"
    )
    print("joint  max|v| / cap [rad/s]  max|a| / cap [rad/s²]  max|jerk| / cap [rad/s³]")
    for j in range(robot.dof):
        jcap = "-" if jmax is None else f"{jmax[j]:.6g}"
        print(f"{j + 1:>5}  {m.max_velocity[j]:10.6g} / {vmax[j]:<8.6g}  {m.max_acceleration[j]:10.6g} / {amax[j]:<8.6g}  {m.max_jerk[j]:10.6g} / {jcap}")
    print("waypoint times [s]: " + ", ".join(f"{t:.6g}" for t in traj.times))
    return 0
