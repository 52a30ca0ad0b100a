"""``armtrack plan --cartesian-line``: the tool on straight lines between waypoint poses
(:func:`armtrack.planning.cartesian.plan_cartesian`), and the tool-waypoint reading that
``--cartesian`` shares."""

from __future__ import annotations

import numpy as np

from armtrack.cli._shared import float_list
from armtrack.errors import ArmtrackError, IKError, InputError


MAX_STEP, JUMP_THRESHOLD_RAD = 0.005, 0.1  # the defaults of --max-step and --jump-threshold
#: the options only --cartesian-line reads: (flag, argparse dest)
LINE_ONLY = (("--max-step", "max_step"), ("--jump-threshold", "jump_threshold"), ("--tool-speed", "tool_speed"),
             ("--tool-angular-speed", "tool_angular_speed"))


def add_arguments(s) -> None:
    s.add_argument("--cartesian-line", action="store_true", help="waypoints are tool positions x,y,z [m] or poses "
                   "(x,y,z,qx,qy,qz,qw or x,y,z,roll,pitch,yaw [rad] by header): the tool moves on straight lines between "
                   "them (orientation by SLERP; positions alone keep the start orientation), IK every --max-step")
    s.add_argument("--max-step", type=float, help="with --cartesian-line: largest step between IK samples "
                   f"[m of tool travel, rad of tool turn] (default: {MAX_STEP})")
    s.add_argument("--jump-threshold", type=float, help="with --cartesian-line: largest change of any joint "
                   "between two IK samples [rad]; a larger one (branch change, singularity) stops the path and nothing "
                   f"is written (default: {JUMP_THRESHOLD_RAD})")
    s.add_argument("--tool-speed", type=float, help="with --cartesian-line: largest tool speed [m/s] (default: none)")
    s.add_argument("--tool-angular-speed", type=float, help="with --cartesian-line: largest tool angular speed [rad/s] (default: none)")
    s.add_argument("--degrees", action="store_true", help="with --cartesian or --cartesian-line: roll, pitch and yaw "
                   "are in degrees (without it, radians; an angle beyond 2π, or a roll_deg column, is refused)")


def read_tool_file(args):
    """``--waypoints`` as tool positions or poses (:func:`armtrack.planning.poses.read_tool_waypoints`),
    its hints in the command line's words."""
    from armtrack.planning.poses import read_tool_waypoints

    try:
        return read_tool_waypoints(args.waypoints, "--waypoints", degrees=args.degrees)
    except InputError as exc:
        raise InputError(str(exc).replace("degrees=True", "--degrees")) from None


def check_line_options(args) -> None:
    """``--cartesian-line``'s own rules, which need no robot."""
    for given, flag, why in ((args.times, "--times", "it times the lines itself"),
                             (args.time_optimal, "--time-optimal", "it times the lines itself"),
                             (args.cartesian, "--cartesian", "--cartesian maps each waypoint through IK, "
                              "--cartesian-line follows the straight lines between them: choose one"),
                             (args.method, "--method", "its joints follow the lines, sampled, not a planner's curve")):
        if given:
            raise InputError(f"{flag}: must not be given with --cartesian-line ({why})")
    from armtrack._validate import check_scalar

    for flag, dest in LINE_ONLY:
        if getattr(args, dest) is not None:
            check_scalar(getattr(args, dest), flag, gt=0)
    args.max_step = MAX_STEP if args.max_step is None else args.max_step
    args.jump_threshold = JUMP_THRESHOLD_RAD if args.jump_threshold is None else args.jump_threshold


def seed_of(args, robot) -> np.ndarray:
    from armtrack._validate import joint_vector
    from armtrack.robots.ik import default_seed

    return default_seed(robot) if args.q0 is None else joint_vector(float_list(args.q0, "--q0"), "--q0", robot.dof)


def cartesian_waypoints(args, robot, tool=None) -> np.ndarray:
    """``--cartesian``: joint waypoints by IK at each tool position or pose, seeded by the
    previous solution (restarts keep the nearest: branch continuity), (m, n) [rad]."""
    tool = read_tool_file(args) if tool is None else tool
    q = seed_of(args, robot)
    Q = []
    for line, target in zip(tool.lines, tool.poses):
        try:
            q = robot.ik(target, q0=q)
        except ArmtrackError as exc:
            raise InputError(f"--waypoints: {args.waypoints!r} row {line}: {exc}") from None
        Q.append(q)
    return np.array(Q)


def run_cartesian_line(args, robot, tool=None) -> int:
    from armtrack.cli.plan import write_outputs
    from armtrack.cli.plan_time_optimal import joint_limit_option
    from armtrack.planning.cartesian import plan_cartesian

    vmax = joint_limit_option(args.max_velocity, "--max-velocity", robot.dof, robot.velocity_limit * args.speed_fraction)
    amax = joint_limit_option(args.max_acceleration, "--max-acceleration", robot.dof, robot.acceleration_limit)
    tool = read_tool_file(args) if tool is None else tool
    import re

    try:
        traj, fraction, info = plan_cartesian(
            robot, tool.poses, q0=seed_of(args, robot), max_step=args.max_step, jump_threshold=args.jump_threshold,
            max_velocity=vmax, max_acceleration=amax, tool_speed=args.tool_speed,
            tool_angular_speed=args.tool_angular_speed, return_info=True,
        )
    except IKError as exc:  # a waypoint beyond the reach, or the first one: the path's own failures stop it
        far = re.match(r"poses\[(\d+)\]: (.*)", str(exc))
        if far is not None:
            raise InputError(f"--waypoints: {args.waypoints!r} row {tool.lines[int(far[1])]}: {far[2]}; "
                             "nothing written") from None
        raise InputError(f"--waypoints: {args.waypoints!r} row {tool.lines[0]}: {exc}") from None
    if fraction < 1.0:
        stop = info.stop
        end = stop.segment + 1
        try:  # a line that stops short of a target it cannot reach: say so, not "a jump"
            robot.ik(tool.poses[end], q0=traj.waypoints[-1] if traj is not None else seed_of(args, robot))
        except ArmtrackError as exc:
            raise InputError(f"--waypoints: {args.waypoints!r} row {tool.lines[end]}: {exc}; the line from row "
                             f"{tool.lines[stop.segment]} stopped at {stop.message.split(':')[0]}; nothing written") from None
        rows = f"rows {tool.lines[stop.segment]} to {tool.lines[stop.segment + 1]}"
        raise InputError(f"--waypoints: {args.waypoints!r} {rows}: {stop.message}; nothing written "
                         "(change the waypoints or the tool orientation, or raise --jump-threshold)")
    robot.check_joint_positions(traj.waypoints, name="--waypoints")
    collision = write_outputs(args, traj, robot, "--max-velocity, --speed-fraction, --tool-speed")
    m = traj.measures()
    print(f"cartesian line: {len(tool.lines)} waypoints, {len(traj.times)} IK samples (max step {args.max_step:g}), "
          f"{traj.duration:.6g} s, {robot.dof} joints -> {args.out}; {collision}")
    print("segment durations [s]: " + ", ".join(f"{t:.6g}" for t in info.segment_durations_s))
    print("joint  max|v| / cap [rad/s]  max|a| [rad/s²]  ∫jerk² [rad²/s⁵]")
    for j in range(robot.dof):
        print(f"{j + 1:>5}  {m.max_velocity[j]:10.6g} / {vmax[j]:<8.6g}  {m.max_acceleration[j]:15.6g}  {m.jerk_squared_integral[j]:16.6g}")
    return 0
