"""``armtrack plan``: a joint trajectory through waypoints from a CSV file, its CSV,
figure, exact JSON and ROS 2 outputs."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from armtrack.cli._output import StagedFiles, check_file_target, check_memory
from armtrack.cli._shared import add_urdf_options, closest, float_list, option_names, robot_of
from armtrack.errors import ArmtrackError, InputError


def add_parser(sub) -> None:
    s = sub.add_parser("plan", help="plan a joint trajectory through waypoints from a CSV file")
    s.add_argument("--robot", required=True, help="built-in robot name ({robots}) or URDF path")
    add_urdf_options(s)
    s.add_argument("--waypoints", required=True, help="CSV: one waypoint per row (joint angles [rad], or x,y,z [m] with --cartesian)")
    s.add_argument("--method", help="planner, one of: {planners} (default: bspline5)")
    s.add_argument("--times", help="comma-separated waypoint times [s]; default: from --max-velocity")
    s.add_argument("--max-velocity", help="comma-separated max joint speeds [rad/s] (one for all joints, or one per joint): "
                   "waypoint times are chosen so that the planned peak |dq| of every joint is within them")
    s.add_argument("--speed-fraction", type=float, help="without --max-velocity and --times: cap every joint's "
                   "planned peak |dq| at this fraction of the robot's velocity limit (default: 0.5)")
    s.add_argument("--allow-limit-violation", action="store_true", help="write the samples (--out, --plot) of a plan "
                   "that exceeds the robot's velocity limits or leaves its position limits between waypoints, with a "
                   "warning, instead of refusing it; what a robot executes (--save, --ros-yaml, --ros-bag) is still refused")
    s.add_argument("--cartesian", action="store_true", help="waypoints are tool positions x,y,z [m] or poses "
                   "(x,y,z,qx,qy,qz,qw or x,y,z,roll,pitch,yaw [rad] by header), mapped through IK")
    s.add_argument("--continuous", default="shortest", choices=("shortest", "as-given"),
                   help="continuous joints (no position limits): shortest unwraps each waypoint to the equivalent angle "
                   "(±2πk) nearest the previous one, as MoveIt does; as-given keeps the literal angles")
    s.add_argument("--q0", help="comma-separated IK seed for the first Cartesian waypoint (default 0, or mid-range where 0 is outside the limits)")
    s.add_argument("--dt", type=float, default=0.001, help="sampling step of the output CSV [s]")
    s.add_argument("--out", required=True, help="output CSV (t, q, dq, ddq, dddq)")
    s.add_argument("--plot", help="optional PNG of position, velocity, acceleration and jerk")
    s.add_argument("--time-optimal", action="store_true", help="choose the waypoint times: fastest bspline5 plan within --max-velocity (default: the robot's velocity limits), --max-acceleration and --max-jerk")
    s.add_argument("--max-acceleration", help="with --time-optimal, --method trapezoidal or --cartesian-line: max |acceleration| "
                   "[rad/s²], per joint (comma-separated) or one value (default: the robot's acceleration limits, where published)")
    s.add_argument("--max-jerk", help="with --time-optimal: max |jerk| [rad/s³], per joint or one value (default: the robot's "
                   "jerk limits, where published; else none)")
    s.add_argument("--jerk-weight", type=float, default=0.0, help="with --time-optimal: weight of ∫jerk² against the duration [s⁵/rad²]; 0 is the fastest plan")
    s.add_argument("--knots-per-segment", type=int, default=1, help="with --time-optimal: 1 puts knots at the waypoints only; 2 or more adds free knots inside each segment (shorter plans, slower planning)")
    from armtrack.cli.plan_cartesian import add_arguments
    from armtrack.cli.plan_collision import add_arguments as add_collision_arguments

    add_arguments(s)
    add_collision_arguments(s)
    s.add_argument("--ros-bag", help="also write a ROS 2 bag folder (MCAP) with one trajectory_msgs/msg/JointTrajectory, points every --dt")
    s.add_argument("--topic", default="/joint_trajectory", help="topic of the --ros-bag message")
    s.add_argument("--ros-yaml", help="also write the JointTrajectory message as YAML for `ros2 topic pub`")
    s.add_argument("--save", help="also write the exact trajectory (knots, coefficients) as JSON (Trajectory.load reads it)")
    s.set_defaults(func=run)


def check_outputs(args) -> None:
    """Every output path, and the numbers of the options, before anything is computed."""
    from armtrack.planning.ros import check_topic

    check_file_target(Path(args.out), "--out")
    if args.plot is not None:
        check_file_target(Path(args.plot), "--plot")
        if Path(args.plot).suffix.lower() != ".png":
            raise InputError(f"--plot: must name a .png file, got {args.plot!r}")
    for value, name in ((args.ros_yaml, "--ros-yaml"), (args.save, "--save")):
        if value is not None:
            check_file_target(Path(value), name)
    with option_names(topic="--topic"):
        check_topic(args.topic)
    if args.ros_bag is not None:
        bag = Path(args.ros_bag)
        if bag.exists():
            raise InputError(f"--ros-bag: must name a new folder (a bag is written into a new folder), got existing {args.ros_bag!r}")
        check_file_target(bag, "--ros-bag")
    from armtrack._validate import check_scalar

    if args.speed_fraction is not None:
        check_scalar(args.speed_fraction, "--speed-fraction", gt=0)
    check_scalar(args.dt, "--dt", gt=0)
    _check_distinct_files(args)


def _check_distinct_files(args) -> None:
    """No file is two of the command's files (the waypoints overwritten by the samples, or
    the JSON written over the CSV)."""
    seen: dict = {}
    for value, flag in ((args.waypoints, "--waypoints"), (args.out, "--out"), (args.plot, "--plot"),
                        (args.save, "--save"), (args.ros_yaml, "--ros-yaml"), (args.ros_bag, "--ros-bag")):
        if value is None:
            continue
        key = Path(value).resolve()
        if key in seen:
            raise InputError(f"{flag}: {value!r} is also {seen[key]}; give each its own file")
        seen[key] = flag


def read_waypoints(args, robot, tool=None) -> np.ndarray:
    """The joint waypoints of ``--waypoints`` (through IK with ``--cartesian``, at the tool
    waypoints ``tool`` read already), (m, n) [rad]."""
    from armtrack._files import read_number_table

    if args.cartesian:
        from armtrack.cli.plan_cartesian import cartesian_waypoints

        Q = cartesian_waypoints(args, robot, tool)
    else:
        # a header may name the columns by the robot's joint names or q1..qn
        names = [(jn, f"q{j + 1}") for j, jn in enumerate(robot.joint_names)]
        Q = read_number_table(args.waypoints, "--waypoints", names,
                              f"one angle [rad] per joint of robot {robot.name}")
    robot.check_joint_positions(Q, name="--waypoints")
    from armtrack.robots.continuous import unwrap_note, unwrap_waypoints

    unwrapped = unwrap_waypoints(Q, robot.continuous, args.continuous)
    note = unwrap_note(Q, unwrapped, robot.joint_names)
    if note is not None:
        print(note)
    return unwrapped


def check_options(args) -> None:
    """The options whose rules need no robot, before any planner or robot is imported."""
    from armtrack.planning.methods import METHODS, PROFILES

    from armtrack import _robot_names

    check_outputs(args)
    _robot_names.check_name(args.robot, "--robot")
    if args.method is not None and args.method not in METHODS + PROFILES:
        closest(args.method, METHODS + PROFILES, "planner", "--method")
    if args.degrees and not (args.cartesian or args.cartesian_line):
        raise InputError("--degrees: reads roll, pitch and yaw of --cartesian or --cartesian-line poses, "
                         "not joint angles (a continuous joint may turn many times)")
    for text, flag in ((args.times, "--times"), (args.max_velocity, "--max-velocity"),
                       (args.max_acceleration, "--max-acceleration"), (args.max_jerk, "--max-jerk"), (args.q0, "--q0")):
        if text is not None:
            float_list(text, flag)
    if args.speed_fraction is not None:
        for given, flag in ((args.times, "--times"), (args.max_velocity, "--max-velocity"),
                            (args.time_optimal, "--time-optimal")):
            if given:
                raise InputError(f"--speed-fraction: caps the speeds only where {flag} does not set them; "
                                 f"give one of --speed-fraction and {flag}")
    if args.cartesian_line:
        from armtrack.cli.plan_cartesian import check_line_options

        check_line_options(args)
    else:
        from armtrack.cli.plan_cartesian import LINE_ONLY

        for flag, dest in LINE_ONLY:
            if getattr(args, dest) is not None:
                raise InputError(f"{flag}: used only with --cartesian-line, got {getattr(args, dest)!r}")
    args.method = args.method or "bspline5"
    args.speed_fraction = 0.5 if args.speed_fraction is None else args.speed_fraction


def run(args) -> int:
    check_options(args)
    tool = None
    if args.cartesian or args.cartesian_line:  # the file's mistakes before the robot's model is built
        from armtrack.cli.plan_cartesian import read_tool_file

        tool = read_tool_file(args)
    else:
        from armtrack._files import check_number_table

        check_number_table(args.waypoints, "--waypoints")
    robot = robot_of(args)
    if args.cartesian_line:
        from armtrack.cli.plan_cartesian import run_cartesian_line

        return run_cartesian_line(args, robot, tool)
    Q = read_waypoints(args, robot, tool)
    if args.time_optimal:
        from armtrack.cli.plan_time_optimal import run_time_optimal

        return run_time_optimal(args, robot, Q)
    from armtrack._validate import joint_vector
    from armtrack.planning import plan

    times = None if args.times is None else float_list(args.times, "--times")
    if times is not None and args.max_velocity is not None:
        raise InputError("--max-velocity: allocates the waypoint times, so it cannot be given with --times")
    if args.max_velocity is None:
        vmax = robot.velocity_limit * args.speed_fraction
        if times is None and not np.any(np.isfinite(vmax)):
            raise InputError("--times: not given and the robot has no finite velocity limits; pass --max-velocity")
    else:
        v = float_list(args.max_velocity, "--max-velocity")
        vmax = joint_vector(v[0] if len(v) == 1 else v, "--max-velocity", robot.dof)
    amax = None
    if args.method == "trapezoidal" and times is None:
        from armtrack.cli.plan_time_optimal import acceleration_option

        amax = acceleration_option(args, robot, "--method trapezoidal")
    elif args.max_acceleration is not None:
        raise InputError(f"--max-acceleration: used only with --time-optimal, --cartesian-line or --method trapezoidal "
                         f"without --times, got {args.max_acceleration!r}")
    # without --times, planning.plan stretches the times until every joint's exact peak
    # speed is within vmax (planning.timing.plan_within_velocity)
    try:
        with option_names(times="--times"):
            traj = plan(times, Q, args.method, max_velocity=vmax if times is None else None,
                        max_acceleration=amax)
    except InputError as exc:
        if not str(exc).startswith("max_velocity"):
            raise
        # name the option the cap came from, not the planner's argument
        if args.max_velocity is not None:
            raise InputError("--max-velocity" + str(exc)[len("max_velocity"):]) from None
        raise InputError(f"--speed-fraction: {args.speed_fraction!r} of the robot's velocity limits is too small "
                         f"to plan: {exc}") from None
    collision = write_outputs(args, traj, robot, "--speed-fraction, --max-velocity, --times")
    m = traj.measures()
    print(f"{args.method}: {len(traj.times)} waypoints, {traj.duration:.6g} s, {robot.dof} joints -> {args.out}; {collision}")
    print("joint  max|v| [rad/s]  max|a| [rad/s²]  max|jerk| [rad/s³]  ∫jerk² [rad²/s⁵]")
    for j in range(robot.dof):
        print(f"{j + 1:>5}  {m.max_velocity[j]:14.6g}  {m.max_acceleration[j]:15.6g}  {m.max_jerk[j]:18.6g}  {m.jerk_squared_integral[j]:16.6g}")
    return 0


EXECUTED = (("save", "--save"), ("ros_yaml", "--ros-yaml"), ("ros_bag", "--ros-bag"))  # what a robot runs


def check_plan_limits(args, traj, robot, slower: str) -> list:
    """Every limit of the robot the plan leaves: refused (one line, naming what slows it:
    ``slower``), or, with ``--allow-limit-violation``, returned to be warned of, if no file
    a robot executes is asked for."""
    over = []
    try:  # before anything is written: a plan the robot cannot follow is a user error
        traj.check_limits(robot.velocity_limit)
    except ArmtrackError as exc:
        if not args.allow_limit_violation:
            raise InputError(f"{exc}; slow it down ({slower}) or pass --allow-limit-violation") from None
        over.append(str(exc))
    try:  # between the waypoints too (a smooth curve can overshoot them), exactly
        traj.check_position_limits(robot.position_lower, robot.position_upper, joint_names=robot.joint_names,
                                   hint=position_hint(robot))
    except ArmtrackError as exc:
        if not args.allow_limit_violation:
            raise
        over.append(str(exc.fact))
    for dest, flag in EXECUTED:
        if over and getattr(args, dest) is not None:
            raise InputError(f"{flag}: not written from a plan outside the robot's limits ({over[0]}); "
                             "--allow-limit-violation writes only --out and --plot")
    return over


def position_hint(robot) -> str:
    """What helps a plan that leaves the position limits, in the command line's words;
    ``--time-optimal`` needs ``--max-acceleration`` where the robot publishes none."""
    amax = robot.acceleration_limit
    with_a = "" if amax is not None and bool(np.all(np.isfinite(amax))) else " with --max-acceleration"
    return (f"--time-optimal{with_a} keeps positions inside; or add waypoints where the curve overshoots; "
            "or pass --allow-limit-violation to write it anyway")


def write_outputs(args, traj, robot, slower: str) -> str:
    """The CSV, figure, JSON and ROS outputs of a plan checked against the robot's limits
    (:func:`check_plan_limits`, ``slower`` naming what slows it), renamed into place together
    once all are written; returns what the self-collision check found, for the summary
    line. Limits left with ``--allow-limit-violation`` are warned of after the files.

    The JSON and ROS outputs are given the robot's position limits, so they refuse a curve
    that leaves them, whatever path led here."""
    from armtrack.planning.trajectory import MAX_SAMPLES

    over = check_plan_limits(args, traj, robot, slower)
    limits = dict(position_lower=robot.position_lower, position_upper=robot.position_upper, hint=position_hint(robot))

    n_samples = traj.duration / args.dt + 1
    if n_samples > MAX_SAMPLES:  # refused before any array is allocated
        raise InputError(
            f"--dt: {args.dt!r} s over the {traj.duration:.6g} s plan gives {n_samples:.3g} samples; "
            f"must give at most {MAX_SAMPLES} (use a larger --dt or shorter --times)"
        )
    # t and four (samples, n) derivative arrays, stacked into one table: about three copies
    check_memory(3 * 8 * n_samples * (1 + 4 * robot.dof), f"sampling the {traj.duration:.6g} s plan every {args.dt!r} s "
                 f"({n_samples:.3g} samples)", arg="--dt", hint="use a larger --dt or shorter --times")
    from armtrack.cli.plan_collision import check_collisions

    collision_line = check_collisions(args, traj, robot)  # a plan through the robot itself is refused here
    from armtrack.planning.ros import joint_trajectory_yaml, write_ros_bag

    with StagedFiles() as files:  # all written, then all renamed: a late failure loses no earlier file
        files.add(args.out, lambda p: traj.to_csv(p, dt=args.dt), "--out")
        if args.plot is not None:
            from armtrack.report import figures

            files.add(args.plot, lambda p: figures.plot_trajectory(traj, p), "--plot")
        if args.save is not None:
            files.add(args.save, lambda p: traj.save(p, joint_names=robot.joint_names, **limits), "--save")
        if args.ros_yaml is not None:
            text = joint_trajectory_yaml(traj.to_joint_trajectory(robot.joint_names, args.dt, **limits))
            files.add(args.ros_yaml, lambda p: p.write_text(text), "--ros-yaml")
        if args.ros_bag is not None:
            files.add(args.ros_bag, lambda p: write_ros_bag(traj, p, robot.joint_names, args.dt, topic=args.topic,
                                                            **limits), "--ros-bag", folder=True)
        files.commit()
    if args.ros_bag is not None:
        print(f"wrote ROS 2 bag {args.ros_bag} (MCAP, topic {args.topic}, {len(traj.sample(args.dt).t)} points)")
    for fact in over:
        print(f"armtrack: warning: {fact} (allowed by --allow-limit-violation)", file=sys.stderr)
    return collision_line
