"""The ``armtrack`` command line.

Exit status: 0 done (a run that exceeded its robot's limits prints a warning line and
still exits 0); 1 a simulation diverged (its partial run is kept); 2 a user mistake (bad
arguments, bad files, unreachable targets, …: one line ``armtrack: error: …`` on stderr,
never a traceback); 130 interrupted (Ctrl-C). A closed pipe (``armtrack robots | head
-1``) ends the command quietly.

Outputs are whole: ``--out`` is checked before any computation, an existing folder that
does not hold armtrack output is refused unless ``--force``, and a folder is built in a
temporary sibling and renamed into place (:mod:`armtrack._outdir`), so an interrupted
command leaves the previous output whole, or nothing.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from armtrack._files import read_number_table
from armtrack._memory import check_fits
from armtrack._validate import joint_vector
from armtrack.errors import ArmtrackError, InputError

EXIT_USAGE = 2


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each option's default, where it has one worth showing."""

    def _get_help_string(self, action):
        if action.required or action.default in (None, False) or action.default is argparse.SUPPRESS:
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)  # help shows defaults
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, status 2 (argparse prints usage + message)
        raise InputError(f"{self.prog}: {message}")


# ----------------------------------------------------------------------------- helpers
def _check_parent(path: Path, arg: str) -> None:
    if path.parent and not path.parent.exists():
        raise InputError(f"{arg}: folder {str(path.parent)!r} does not exist")


def _write_atomic(path: Path, writer, arg: str = "--out") -> None:
    """Write through a temporary file in the same folder, then rename."""
    path = Path(path)
    _check_parent(path, arg)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        writer(Path(tmp))
        umask = os.umask(0)  # mkstemp makes 0600 files; give the usual mode instead
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _load_robot(name_or_path: str, tool_frame: str | None = None, joints: str | None = None):
    """A built-in robot by name, or a URDF arm (``--tool-frame``, ``--joints`` apply to URDFs)."""
    from armtrack import robots

    if name_or_path.endswith(".urdf") or os.sep in name_or_path:
        names = None if joints is None else [j.strip() for j in joints.split(",") if j.strip()]
        return robots.from_urdf(name_or_path, tool_frame=tool_frame, joints=names)
    for opt, v in (("--tool-frame", tool_frame), ("--joints", joints)):
        if v is not None:
            raise InputError(f"{opt}: must be used with a URDF --robot, got {v!r} with built-in robot {name_or_path!r}")
    return robots.load(name_or_path)


def _robot_of(args):
    return _load_robot(args.robot, getattr(args, "tool_frame", None), getattr(args, "joints", None))


def _add_urdf_options(s) -> None:
    s.add_argument("--tool-frame", help="URDF robots: name of the tool frame (default: the flange/hand/TCP link rule)")
    s.add_argument("--joints", help="URDF robots: comma-separated chain joints, base to tip (others are locked)")


def _parse_base_offset(text: str | None):
    """``x,y,z[,yaw_deg]`` [m, deg] -> homogeneous (4, 4) pose of the paper's base frame."""
    if text is None:
        return None
    v = _float_list(text, "--base-offset")
    if v.size not in (3, 4) or not np.all(np.isfinite(v)):
        raise InputError(f"--base-offset: must be x,y,z[,yaw_deg] (3 or 4 finite numbers), got {text!r}")
    yaw = np.radians(v[3]) if v.size == 4 else 0.0
    T = np.eye(4)
    T[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = v[:3]
    return T


def _float_list(text: str, name: str) -> np.ndarray:
    try:
        return np.array([float(x) for x in text.split(",") if x.strip()])
    except ValueError:
        raise InputError(f"{name}: must be comma-separated numbers, got {text!r}") from None


# ----------------------------------------------------------------------------- commands
def cmd_robots(args) -> int:
    from armtrack import robots

    if args.robot is not None:  # one robot in detail: chain, limits, tool and base frames
        robot = _robot_of(args)
        print(f"{robot.name}: {robot.dof} joints, base frame {robot.base_frame}, tool frame {robot.tool_frame}")
        print(f"source: {robot.source}")
        print("joint                      lower      upper   velocity     effort")
        for k, jn in enumerate(robot.joint_names):
            print(f"{jn:<22} {robot.position_lower[k]:10.4g} {robot.position_upper[k]:10.4g} "
                  f"{robot.velocity_limit[k]:10.4g} {robot.effort_limit[k]:10.4g}")
        return 0
    rows = [(n, robots.load(n)) for n in robots.names()]
    w = max(len(n) for n, _ in rows)
    fw = max(len(r.base_frame) for _, r in rows)
    print(f"{'name':<{w}}  dof  {'base frame':<{fw}}  source")
    for name, r in rows:
        print(f"{name:<{w}}  {r.dof:>3}  {r.base_frame:<{fw}}  {r.source}")
    print("URDF arms: armtrack robots --robot path/to/arm.urdf [--tool-frame F] [--joints J1,J2,...]")
    return 0


def cmd_plan(args) -> int:
    from armtrack.planning import plan
    from armtrack.planning.trajectory import MAX_SAMPLES
    from armtrack.report.figures import plot_trajectory

    robot = _robot_of(args)
    from armtrack._outdir import check_file_target

    out, plot_path = Path(args.out), Path(args.plot) if args.plot else None
    check_file_target(out, "--out")
    if plot_path is not None:
        check_file_target(plot_path, "--plot")
        if plot_path.suffix.lower() != ".png":
            raise InputError(f"--plot: must name a .png file, got {args.plot!r}")
    if not (np.isfinite(args.speed_fraction) and args.speed_fraction > 0):
        raise InputError(f"--speed-fraction: must be > 0, got {args.speed_fraction!r}")
    if not (np.isfinite(args.dt) and args.dt > 0):
        raise InputError(f"--dt: must be > 0, got {args.dt!r}")
    if args.cartesian:
        data, lines = read_number_table(args.waypoints, "--waypoints", [("x",), ("y",), ("z",)],
                                        "a tool position x,y,z [m] with --cartesian", with_lines=True)
        from armtrack.robots.ik import default_seed

        q = default_seed(robot) if args.q0 is None else joint_vector(_float_list(args.q0, "--q0"), "--q0", robot.dof)
        Q = []
        for line, p in zip(lines, data):
            try:  # seeded by the previous solution; restarts keep the nearest (branch continuity)
                q = robot.ik(p, q0=q)
            except ArmtrackError as exc:
                raise InputError(f"--waypoints: {args.waypoints!r} row {line}: {exc}") from None
            Q.append(q)
        Q = np.array(Q)
    else:
        # a header may name the columns by the robot's joint names or q1..qn
        names = [(jn, f"q{j + 1}") for j, jn in enumerate(robot.joint_names)]
        Q = read_number_table(args.waypoints, "--waypoints", names,
                              f"one angle [rad] per joint of robot {robot.name}")
    robot.check_joint_positions(Q, name="--waypoints")
    if args.time_optimal:
        return _plan_time_optimal_cmd(args, robot, Q, out, plot_path)
    _check_ros_outputs(args)
    times = None if args.times is None else _float_list(args.times, "--times")
    if times is not None and args.max_velocity is not None:
        raise InputError("--max-velocity: allocates the waypoint times, so it cannot be given with --times")
    if args.max_velocity is None:
        vmax = robot.velocity_limit * args.speed_fraction
        if times is None and not np.any(np.isfinite(vmax)):
            raise InputError("--times: not given and the robot has no finite velocity limits; pass --max-velocity")
    else:
        v = _float_list(args.max_velocity, "--max-velocity")
        vmax = joint_vector(v[0] if len(v) == 1 else v, "--max-velocity", robot.dof)
    # without --times, planning.plan stretches the times until every joint's exact peak
    # speed is within vmax (planning.timing.plan_within_velocity)
    traj = plan(times, Q, args.method, max_velocity=vmax if times is None else None)
    try:  # before anything is written: a plan the robot cannot follow is a user error
        traj.check_limits(robot.velocity_limit)
        over_limits = None
    except ArmtrackError as exc:
        if not args.allow_limit_violation:
            raise InputError(f"{exc}; slow it down (--speed-fraction, --max-velocity, --times) "
                             "or pass --allow-limit-violation") from None
        over_limits = exc
    n_samples = traj.duration / args.dt + 1
    if n_samples > MAX_SAMPLES:  # refused before any array is allocated
        raise InputError(
            f"--dt: {args.dt!r} s over the {traj.duration:.6g} s plan gives {n_samples:.3g} samples; "
            f"must give at most {MAX_SAMPLES} (use a larger --dt or shorter --times)"
        )
    # t and four (samples, n) derivative arrays, stacked into one table: about three copies
    check_fits(3 * 8 * n_samples * (1 + 4 * robot.dof), f"sampling the {traj.duration:.6g} s plan every {args.dt!r} s "
               f"({n_samples:.3g} samples)", "--dt", "use a larger --dt or shorter --times")
    _write_atomic(out, lambda p: traj.to_csv(p, dt=args.dt))
    if plot_path is not None:
        _write_atomic(plot_path, lambda p: plot_trajectory(traj, p), arg="--plot")
    _write_ros_outputs(args, traj, robot)
    m = traj.measures()
    print(f"{args.method}: {len(traj.times)} waypoints, {traj.duration:.6g} s, {robot.dof} joints -> {args.out}")
    print("joint  max|v| [rad/s]  max|a| [rad/s²]  max|jerk| [rad/s³]  ∫jerk² [rad²/s⁵]")
    for j in range(robot.dof):
        print(f"{j + 1:>5}  {m.max_velocity[j]:14.6g}  {m.max_acceleration[j]:15.6g}  {m.max_jerk[j]:18.6g}  {m.jerk_squared_integral[j]:16.6g}")
    if over_limits is not None:
        print(f"armtrack: warning: {over_limits} (allowed by --allow-limit-violation)", file=sys.stderr)
    return 0


# --- plan: minimum-time timing and ROS 2 / JSON outputs (docs/time_optimal.md) ---------
def _joint_limit_option(text, name: str, dof: int, default=None) -> np.ndarray | None:
    """A per-joint list or one value for every joint, > 0."""
    if text is None:
        return default
    v = _float_list(text, name)
    v = joint_vector(v[0] if len(v) == 1 else v, name, dof)
    bad = np.flatnonzero(v <= 0)
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] (joint {bad[0] + 1}): must be > 0, got {float(v[bad[0]])!r}")
    return v


def _check_ros_outputs(args) -> None:
    """Refuse bad --ros-bag / --ros-yaml / --save / --topic before anything is computed."""
    from armtrack.planning.ros import _topic

    _topic(args.topic)
    if args.ros_bag is not None:
        bag = Path(args.ros_bag)
        if bag.exists():
            raise InputError(f"--ros-bag: must name a new folder (a bag is written into a new folder), got existing {args.ros_bag!r}")
        _check_parent(bag, "--ros-bag")
    for value, name in ((args.ros_yaml, "--ros-yaml"), (args.save, "--save")):
        if value is not None:
            _check_parent(Path(value), name)


def _write_ros_outputs(args, traj, robot) -> None:
    from armtrack.planning.ros import joint_trajectory_yaml, write_ros_bag

    if args.save is not None:
        _write_atomic(Path(args.save), traj.save, arg="--save")
    if args.ros_yaml is not None:
        text = joint_trajectory_yaml(traj.to_joint_trajectory(robot.joint_names, args.dt))
        _write_atomic(Path(args.ros_yaml), lambda p: p.write_text(text), arg="--ros-yaml")
    if args.ros_bag is not None:
        bag = Path(args.ros_bag)
        # Written in a temporary sibling folder, then renamed: no half-written bag.
        tmp = Path(tempfile.mkdtemp(dir=bag.parent if str(bag.parent) else ".", prefix=f".{bag.name}."))
        try:
            write_ros_bag(traj, tmp / bag.name, robot.joint_names, args.dt, topic=args.topic)
            os.replace(tmp / bag.name, bag)
        finally:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
        print(f"wrote ROS 2 bag {args.ros_bag} (MCAP, topic {args.topic}, {len(traj.sample(args.dt).t)} points)")


def _plan_time_optimal_cmd(args, robot, Q, out, plot_path) -> int:
    from armtrack.planning import plan_time_optimal
    from armtrack.report.figures import plot_trajectory

    if args.times is not None:
        raise InputError(f"--times: must not be given with --time-optimal (it chooses the times), got {args.times!r}")
    if args.method != "bspline5":
        raise InputError(f"--method: must be bspline5 with --time-optimal, got {args.method!r}")
    if args.max_acceleration is None:
        raise InputError("--max-acceleration: must be given with --time-optimal (rad/s², per joint or one value)")
    if not (np.isfinite(args.jerk_weight) and args.jerk_weight >= 0):
        raise InputError(f"--jerk-weight: must be >= 0, got {args.jerk_weight!r}")
    if args.knots_per_segment < 1:
        raise InputError(f"--knots-per-segment: must be >= 1, got {args.knots_per_segment!r}")
    vmax = _joint_limit_option(args.max_velocity, "--max-velocity", robot.dof, robot.velocity_limit)
    if not np.all(np.isfinite(vmax)) or np.any(vmax <= 0):
        raise InputError("--max-velocity: must be given: the robot has no finite velocity limits to default to")
    amax = _joint_limit_option(args.max_acceleration, "--max-acceleration", robot.dof)
    jmax = _joint_limit_option(args.max_jerk, "--max-jerk", robot.dof)
    _check_ros_outputs(args)
    traj, info = plan_time_optimal(
        Q, vmax, amax, jmax, jerk_weight=args.jerk_weight, knots_per_segment=args.knots_per_segment,
        position_lower=robot.position_lower, position_upper=robot.position_upper, return_info=True,
    )
    from armtrack.planning.trajectory import MAX_SAMPLES

    n_samples = traj.duration / args.dt + 1
    if n_samples > MAX_SAMPLES:  # refused before anything is written
        raise InputError(
            f"--dt: {args.dt!r} s over the {traj.duration:.6g} s plan gives {n_samples:.3g} samples; "
            f"must give at most {MAX_SAMPLES} (use a larger --dt)"
        )
    _write_atomic(out, lambda p: traj.to_csv(p, dt=args.dt))
    if plot_path is not None:
        _write_atomic(plot_path, lambda p: plot_trajectory(traj, p), arg="--plot")
    _write_ros_outputs(args, traj, robot)
    m = traj.measures()
    print(
        f"time-optimal bspline5: {len(traj.times)} waypoints, {traj.duration:.6g} s "
        f"(start {info.initial_duration_s:.6g} s, {info.iterations} SLSQP iterations), {robot.dof} joints -> {args.out}"
    )
    print("joint  max|v| / cap [rad/s]  max|a| / cap [rad/s²]  max|jerk| / cap [rad/s³]")
    for j in range(robot.dof):
        jcap = "-" if jmax is None else f"{jmax[j]:.6g}"
        print(f"{j + 1:>5}  {m.max_velocity[j]:10.6g} / {vmax[j]:<8.6g}  {m.max_acceleration[j]:10.6g} / {amax[j]:<8.6g}  {m.max_jerk[j]:10.6g} / {jcap}")
    print("waypoint times [s]: " + ", ".join(f"{t:.6g}" for t in traj.times))
    return 0


def _compile_early():
    """On a first run, compile the dynamics kernels in a helper process from now on, before
    the imports and the planning (armtrack.sim._precompile); a context manager."""
    from armtrack.sim import _precompile

    return _precompile.early()


def _compiles_early(cmd):
    """A command that simulates: its first run finds the dynamics compiling already."""
    @functools.wraps(cmd)
    def wrapped(args) -> int:
        with _compile_early():
            return cmd(args)
    return wrapped


@_compiles_early
def cmd_rectangle(args) -> int:
    from armtrack._outdir import OutputDir
    from armtrack.experiments import rectangle
    from armtrack.report.figures import plot_rectangle_cartesian_error, plot_rectangle_joint1

    robot = _robot_of(args)
    with OutputDir(args.out, "rectangle", force=args.force) as out:
        res = rectangle.run(robot, spacing_cm=args.spacing_cm, base_offset=_parse_base_offset(args.base_offset))
        text = json.dumps(res.as_dict(), indent=1, sort_keys=True)
        (out / "rectangle.json").write_text(text + "\n", encoding="utf-8")
        plot_rectangle_joint1(res, out / "fig4_joint1.png")
        plot_rectangle_cartesian_error(res, out / "fig5_cartesian_error.png")
        target = out.commit()
    print(rectangle_table(res))
    print(f"wrote {target / 'rectangle.json'}, {target / 'fig4_joint1.png'}, {target / 'fig5_cartesian_error.png'}")
    return 0


def rectangle_table(res) -> str:
    from armtrack.experiments.rectangle import PAPER

    lines = [
        f"Rectangle benchmark on {res.robot}: {len(res.waypoint_times)} waypoints, "
        f"{res.spacing_cm:g} cm spacing, largest joint step between waypoints {res.max_waypoint_step_rad:.3g} rad",
        "",
        "max Cartesian error [cm]          ours      paper",
    ]
    for m, r in res.methods.items():
        lines.append(f"  {m:<10}                 {r.max_cartesian_error_cm:9.4g}  {PAPER['max_cartesian_error_cm'].get(m, float('nan')):9.3g}")
    lines += ["", "joint-1 over [2, 3] s            change [rad] (paper)   max|dq1| [rad/s] (paper)"]
    for m, r in res.methods.items():
        pc = PAPER["joint1_displacement_change_rad"].get(m)
        pv = PAPER["joint1_velocity_band_rad_s"].get(m)
        lines.append(
            f"  {m:<10}                     {r.joint1_displacement_change_rad:8.4g} ({pc if pc is not None else '-'})"
            f"          {r.joint1_velocity_band_rad_s:8.4g} ({pv if pv is not None else '-'})"
        )
    n = len(next(iter(res.methods.values())).mean_position_error_rad)
    head = "".join(f"{'j' + str(j + 1):>10}" for j in range(n))
    lines += ["", f"Table 1: mean signed error per joint{'':4}{head}"]
    for key, label in (("mean_position_error_rad", "pos [rad]"), ("mean_velocity_error_rad_s", "vel [rad/s]")):
        for m, r in res.methods.items():
            ours = getattr(r, key)
            lines.append(f"  {m:<9}{label:<12} ours      " + "".join(f"{x:10.3g}" for x in ours))
            paper = PAPER[key].get(m)
            if paper is not None and len(paper) == n:
                lines.append(f"  {m:<9}{label:<12} paper     " + "".join(f"{x:10.3g}" for x in paper))
    lines += ["", "max |jerk| per joint [rad/s³]"]
    for m, r in res.methods.items():
        lines.append(f"  {m:<10} " + "".join(f"{x:10.3g}" for x in r.max_jerk))
    return "\n".join(lines)


class _Progress:
    """A one-line progress bar on stderr, shown only once a run has taken ~1 s."""

    def __init__(self, label: str, *, delay_s: float = 1.0):
        import time

        self._time = time.perf_counter
        self.label, self.t0, self.delay, self.shown = label, self._time(), delay_s, False
        self.finished = False

    def __call__(self, fraction: float) -> None:
        if self.finished or (not self.shown and self._time() - self.t0 < self.delay):
            return
        self.shown = True
        width = 30
        done = int(round(width * min(max(fraction, 0.0), 1.0)))
        sys.stderr.write(f"\r{self.label:<12} [{'#' * done}{'.' * (width - done)}] {100 * fraction:5.1f}%")
        if fraction >= 1.0:
            sys.stderr.write("\n")
            self.shown, self.finished = False, True  # line ended; later calls are ignored
        sys.stderr.flush()

    def end(self) -> None:
        """End a bar a stopped run left unfinished, so the next message gets its own line."""
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self.shown = False


def _fmt_vec(v, fmt="{:.3g}") -> str:
    if v is None:
        return "-"
    return "/".join("nan" if x is None else fmt.format(x) for x in v)


# ---- simulate / compare: status, memory, outputs, the paper's values (helper "outputs")
def _closest(name: str, valid, what: str, arg: str) -> None:
    """InputError for an unknown ``name``, with a "did you mean" when one is close."""
    import difflib

    hint = difflib.get_close_matches(name, list(valid), n=1)
    tip = f" (did you mean {hint[0]!r}?)" if hint else ""
    raise InputError(f"{arg}: unknown {what} {name!r}{tip}; valid: {', '.join(valid)}")


def _run_memory_bytes(sc, n_runs: int) -> int:
    """Estimated peak memory of ``n_runs`` runs of scenario ``sc`` held at once [bytes]:
    their logs plus the metrics' temporaries over one run (the CSV is written in blocks
    and the figures draw a bounded number of points)."""
    from armtrack.sim.result import SimResult

    o, n = sc.options, sc.robot.dof
    rows = o.n_steps // o.log_every + 1  # the metrics and figures work on the logged rows
    return (n_runs * SimResult.nbytes_for(o.n_steps, n, o.log_every)
            + SimResult.WORK_BYTES_PER_SAMPLE_JOINT * rows * n + SimResult.WORK_BYTES_FIXED)


def _check_disk(sc, n_csv: int, out_arg: str) -> None:
    """Refuse CSVs that would not fit on the disk of ``--out``; warn about big ones."""
    import shutil

    from armtrack._outdir import _existing_ancestor, format_bytes

    if n_csv == 0:
        return
    K, n = sc.options.n_steps // sc.options.log_every + 1, sc.robot.dof
    size = n_csv * K * (1 + 8 * n) * 22  # ~22 characters per value at 17 significant digits
    free = shutil.disk_usage(_existing_ancestor(Path(out_arg))).free
    if size > free:
        raise InputError(f"--out: the time series would take about {format_bytes(size)}, "
                         f"more than the {format_bytes(free)} free there")
    if size > 1e9:
        print(f"armtrack: warning: the time series will take about {format_bytes(size)} on disk", file=sys.stderr)


def _status_lines(name: str, result, out_dir) -> tuple[list[str], int]:
    """stderr lines and exit status for one run's status."""
    if result.status == "diverged":
        return [f"armtrack: error: {name}: {result.message} (partial run kept in {out_dir})"], 1
    if result.status == "limits_exceeded":
        return [f"armtrack: warning: {name}: {result.message}"], 0
    return [], 0


def cmd_simulate(args) -> int:
    from armtrack import _background

    # matplotlib is imported, and the figure drawn, by a helper on the other core
    with _background.Helper("armtrack.report.figures") as figures, _compile_early():
        return _simulate(args, figures)


def _simulate(args, figures) -> int:
    from armtrack import _background, control
    from armtrack._outdir import OutputDir, check_memory
    from armtrack.experiments.compare import run_metrics
    from armtrack.report.series import tracking_series
    from armtrack.scenario import load_scenario

    sc = load_scenario(args.scenario)
    if args.controller is not None:
        if args.controller not in control.names():
            _closest(args.controller, control.names(), "controller", "--controller")
        sc = sc.with_controller(args.controller)
    check_memory(_run_memory_bytes(sc, 1), f"simulate: {sc.options.duration_s:g} s at {sc.options.control_dt_s:g} s steps")
    label = sc.name or Path(args.scenario).stem
    _check_disk(sc, 1, args.out)
    with OutputDir(args.out, "simulate", force=args.force) as out:
        progress = _Progress(sc.controller.name)
        try:
            result = sc.run(progress=progress, raise_on_failure=False)
        finally:
            progress.end()
        figures.submit("armtrack.report.figures", "draw_tracking", tracking_series(result, scenario=label),
                       out / "tracking.png")
        # the CSV in two halves, the first by a forked process, the second here after the rest
        csv, half = out / "timeseries.csv", out / "timeseries.csv.part"
        mid = len(result) // 2
        first = _background.forked(result.to_csv, csv, stop=mid)
        try:
            metrics = run_metrics(result, sc)
            (out / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
            (out / "metrics.json").write_text(json.dumps(metrics, indent=1, sort_keys=True) + "\n", encoding="utf-8")
            result.to_csv(half, start=mid, header=False)
            first.wait()
            with csv.open("ab") as dst, half.open("rb") as src:
                shutil.copyfileobj(src, dst, 1 << 20)
        finally:
            first.kill()
            half.unlink(missing_ok=True)
        figures.finish()
        target = out.commit()
    w = metrics["windows_s"]
    print(f"{label}: {sc.controller.name} on {sc.robot.name}, {result.t[-1]:g} s of {sc.options.duration_s:g} s logged"
          + ("" if result.completed else " (stopped early)"))
    print(f"  status                 {result.status.value}")
    print(f"  |e(0)| [rad]           {_fmt_vec(metrics['initial_abs_error_rad'])}")
    print(f"  max |e| [rad] t >= {w['settled'][0]:g} s {_fmt_vec(metrics['max_abs_error_rad'])}")
    print(f"  band [rad] {str(w['band']):<12}{_fmt_vec(metrics['band_rad'])}")
    for t, v in metrics["jump_error_rad"].items():
        print(f"  jump error at {t:>5} s  {_fmt_vec(v)}")
    print(f"  steady-state [rad]     {_fmt_vec(metrics['steady_state_error_rad'])}  over {w['steady_state']}")
    print(f"  wrote {target / 'scenario.toml'}, timeseries.csv, metrics.json, tracking.png")
    lines, code = _status_lines(sc.controller.name, result, target)
    for line in lines:
        print(line, file=sys.stderr)
    return code


def _default_controllers() -> list[str]:
    """Every registered controller, the paper's four first (docs/method.md §5)."""
    from armtrack import control
    from armtrack._catalog import PAPER_CONTROLLERS

    first = [c for c in PAPER_CONTROLLERS if c in control.names()]
    return first + [c for c in control.names() if c not in first]


def _parse_controllers(text: str) -> list[str]:
    from armtrack import control

    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise InputError("--controllers: give at least one controller name")
    for c in names:
        if c not in control.names():
            _closest(c, control.names(), "controller", "--controllers")
    if len(set(names)) != len(names):
        raise InputError(f"--controllers: a controller is named twice in {text!r}")
    return names


@_compiles_early
def cmd_compare(args) -> int:
    from armtrack._outdir import OutputDir, check_memory
    from armtrack.experiments.compare import compare, comparison_rows, published_beside
    from armtrack.report.figures import plot_comparison
    from armtrack.scenario import load_scenario

    sc = load_scenario(args.scenario)
    names = _parse_controllers(",".join(_default_controllers()) if args.controllers is None else args.controllers)
    check_memory(_run_memory_bytes(sc, len(names)),
                 f"compare: {len(names)} runs of {sc.options.duration_s:g} s at {sc.options.control_dt_s:g} s steps")
    label = sc.name or Path(args.scenario).stem
    _check_disk(sc, len(names) if args.timeseries else 0, args.out)
    with OutputDir(args.out, "compare", force=args.force) as out:
        bars = []

        def progress_factory(name):
            for bar in bars:  # a diverged run's bar
                bar.end()
            bars.append(_Progress(name))
            return bars[-1]

        try:
            runs = compare(sc, names, progress_factory=progress_factory)
        finally:
            for bar in bars:
                bar.end()
        header, rows = comparison_rows(runs, sc.robot.dof)
        paper = published_beside(sc, runs)

        import csv

        with (out / "comparison.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows([["" if x is None else (repr(x) if isinstance(x, float) else x) for x in r] for r in rows])
        payload = {"scenario": sc.resolved_dict(), "runs": [r.metrics for r in runs], "published": paper}
        (out / "comparison.json").write_text(json.dumps(payload, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        plot_comparison({r.name: r.result for r in runs}, out / "comparison.png", scenario=label)
        if args.timeseries:
            for r in runs:
                (out / r.name).mkdir()
                r.result.to_csv(out / r.name / "timeseries.csv")
        target = out.commit()

    ev_times = [e.time_s for e in sc.events]
    titles = ["controller", "status"] + [f"jump@{t:g}s" for t in ev_times] + ["steady-state", "band"]
    table = []
    for r in runs:
        m = r.metrics
        table.append([r.name, m["status"]] + [_fmt_vec(m["jump_error_rad"][format(t, "g")]) for t in ev_times]
                     + [_fmt_vec(m["steady_state_error_rad"]), _fmt_vec(m["band_rad"])])
    widths = [max(len(row[i]) for row in [titles] + table) for i in range(len(titles))]
    print(f"{label}: per-joint max |e| [rad] (joint 1/joint 2/...)")
    for row in [titles] + table:
        print("  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))).rstrip())
    if paper is not None:
        print(f"paper ({paper['source']}); {paper['note']}:")
        for name, metrics in paper["controllers"].items():
            cells = []
            for key, pair in metrics.items():
                cells.append(f"{key} paper {_fmt_any(pair['paper'])} ours {_fmt_any(pair['ours'])}")
            print(f"  {name:<6} " + "; ".join(cells))
    extra = ", <controller>/timeseries.csv" if args.timeseries else ""
    print(f"wrote {target / 'comparison.csv'}, comparison.json, comparison.png{extra}")
    code = 0
    for r in runs:
        lines, c = _status_lines(r.name, r.result, target)
        for line in lines:
            print(line, file=sys.stderr)
        code = max(code, c)
    return code


def _fmt_any(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, list):
        return _fmt_vec(v, "{:.2g}")
    return f"{v:.2g}"


@_compiles_early
def cmd_bench(args) -> int:
    from armtrack.experiments.bench import format_bench, run_bench

    rows = run_bench(quick=args.quick, repeat=args.repeat)
    print(format_bench(rows))
    return 0


# ----------------------------------------------------------------------------- sweep
class _SweepBar:
    """One progress line for a sweep: runs done / failed / remaining and an ETA (from the
    rate of the runs finished in this session)."""

    def __init__(self, *, stream=None):
        import time

        self._time = time.perf_counter
        self.t0 = self._time()
        self.start_done = None
        self.stream = stream or sys.stderr
        self.last = 0.0
        self.shown = False

    def __call__(self, done: int, failed: int, total: int) -> None:
        now = self._time()
        if self.start_done is None:
            self.start_done = done
        if done < total and now - self.last < 0.2:
            return
        self.last = now
        new = done - self.start_done
        rate = new / (now - self.t0) if new and now > self.t0 else 0.0
        eta = (total - done) / rate if rate else None
        eta_s = "--:--" if eta is None else (f"{int(eta // 3600)}:{int(eta % 3600 // 60):02d}:{int(eta % 60):02d}")
        width = 30
        k = int(width * done / total) if total else width
        self.stream.write(f"\rsweep [{'#' * k}{'.' * (width - k)}] {done}/{total} done, {failed} failed, "
                          f"{total - done} remaining, ETA {eta_s}   ")
        self.shown = True
        if done >= total:
            self.stream.write("\n")
            self.shown = False
        self.stream.flush()

    def end(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


def cmd_sweep(args) -> int:
    from armtrack.studies import Sweep, dask_executor, run

    sweep = Sweep.from_toml(args.sweep)
    chosen = [name for name, v in (("--workers", args.workers), ("--dask-local", args.dask_local),
                                   ("--scheduler", args.scheduler)) if v is not None]
    if len(chosen) > 1:
        raise InputError(f"{' and '.join(chosen)}: give one of --workers, --dask-local, --scheduler")
    for name, v in (("--workers", args.workers), ("--dask-local", args.dask_local)):
        if v is not None and v < 1:
            raise InputError(f"{name}: must be >= 1, got {v}")
    client = None
    if args.scheduler is not None or args.dask_local is not None:
        client = dask_executor(scheduler=args.scheduler, local_workers=args.dask_local)
    bar = _SweepBar()
    try:
        summary = run(sweep, args.out, client, workers=args.workers, progress=bar)
    finally:
        bar.end()
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    print(f"{summary['done']} of {summary['total']} runs in {args.out}/runs.sqlite "
          f"({summary['skipped']} from before; this session: {summary['ok']} ok, {summary['limits_exceeded']} "
          f"limits_exceeded, {summary['diverged']} diverged, {summary['failed']} failed; {summary['wall_s']:.1f} s)")
    return 0


def cmd_sweep_report(args) -> int:
    from armtrack.studies import load_results
    from armtrack.studies.summary import controller_stats, failure_table, win_rates, write_report

    res = load_results(args.dir)
    if not len(res):
        raise InputError(f"{args.dir}: the run store holds no finished run yet")
    out = Path(args.out) if args.out else Path(args.dir) / "report"
    written = write_report(res, out, figures=not args.no_figures)
    prim = res.primary
    stats = {(r["controller"], r["metric"]): r for r in controller_stats(res)}
    fails = {r["controller"]: r for r in failure_table(res)}
    print(f"{len(res)} runs, primary metric {prim} (lower is better)")
    print(f"  {'controller':<11}{'runs':>6}{'fail %':>8}{'median':>11}{'p95':>11}{'worst':>11}")
    g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    for c in res.controllers:
        st, f = stats.get((c, prim), {}), fails[c]
        print(f"  {c:<11}{f['runs']:>6}{100 * (f['failure_rate'] or 0):>8.1f}{g(st.get('median')):>11}"
              f"{g(st.get('p95')):>11}{g(st.get('worst')):>11}")
    wr = [r for r in win_rates(res) if r["controller"] == res.controllers[0]]
    if wr:
        print(f"  paired win rate of {res.controllers[0]} on {prim}: "
              + ", ".join(f"vs {r['versus']} {g(r['win_rate'])} ({r['pairs']} pairs)" for r in wr))
    print(f"wrote {len(written)} files to {out}")
    return 0

# ----------------------------------------------------------------------------- parser
# ----------------------------------------------------------------------------- reproduce
#: Marker file naming the command that wrote an output folder (same name as the other
#: commands' outputs use): a folder without it is the user's, and is never replaced.
_REPORT_MARKER = ".armtrack-output"
#: What a reproduce report consists of (moved into a --force'd foreign folder one by one).
_REPORT_ENTRIES = ("index.html", "results.json", "timings.json", "figures", "scenarios", "studies", _REPORT_MARKER)


def _is_reproduce_report(path: Path) -> bool:
    m = path / _REPORT_MARKER
    return m.is_file() and m.read_text(encoding="utf-8", errors="replace").strip().startswith("reproduce")


def _check_reproduce_out(out: Path, force: bool) -> bool:
    """Before any work: may ``out`` receive the report? Returns True for a foreign folder
    that --force lets us write into entry by entry (its other files stay)."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not _is_reproduce_report(out):
        if not force:
            raise InputError(
                f"--out: folder {str(out)!r} exists and is not an armtrack report (no {_REPORT_MARKER} file "
                f"from 'armtrack reproduce'); choose another folder, or pass --force to write the report into it")
        return True
    if out.is_dir() and out.resolve() in (Path.cwd().resolve(), *Path.cwd().resolve().parents):
        return True  # never rename away the folder the user is in
    parent = out.absolute().parent
    if not parent.is_dir():
        raise InputError(f"--out: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--out: folder {str(parent)!r} is not writable")
    return False


def _commit_report(stage: Path, out: Path, merge: bool) -> None:
    """Put the staged report in place: a rename (or, for --force into a foreign folder,
    one rename per report entry)."""
    import shutil

    if merge:
        for entry in sorted(stage.iterdir()):
            target = out / entry.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            elif target.exists() or target.is_symlink():
                target.unlink()
            os.replace(entry, target)
        stage.rmdir()
        return
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.absolute().parent))
        os.replace(out, old / "report")
        os.replace(stage, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(stage, out)


def cmd_reproduce(args) -> int:
    import json
    import shutil
    import time

    from armtrack.experiments import reproduce as R

    t0 = time.perf_counter()
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be an integer >= 1, got {args.workers}")
    out = Path(args.out)
    merge = _check_reproduce_out(out, args.force)
    settings = R.Settings(quick=args.quick)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name or 'report'}.partial-", dir=out.absolute().parent))
    umask = os.umask(0)  # mkdtemp makes a 0700 folder; the report gets the usual mode
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)
    moved = False
    bar = _Progress("reproduce", delay_s=0.0)
    try:
        if (out / "studies").is_dir() and not merge:
            os.replace(out / "studies", stage / "studies")  # resume: the stores travel with the report
            moved = True
        elif (out / "studies").is_dir():
            shutil.copytree(out / "studies", stage / "studies")
        import armtrack.report.paper  # noqa: F401 - loaded before the pool forks, so workers have it
        from armtrack.report.reproduction import write_report

        pool = R.make_executor(args.workers)
        try:
            rep = R.run(stage / "studies", settings, executor=pool, workers=args.workers,
                        progress=lambda done, total: bar(done / max(total, 1)))
            bar.end()
            t_report = time.perf_counter()
            index = write_report(stage, rep, executor=pool)
            report_s = time.perf_counter() - t_report
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        timings = {
            "total_wall_s": time.perf_counter() - t0,
            "report_wall_s": report_s,
            "parts_wall_s": rep.wall_s,
            "load_average_1_5_15": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "cpu_count": os.cpu_count(),
            "workers": args.workers,
            "quick": args.quick,
        }
        (stage / "timings.json").write_text(json.dumps(timings, indent=1) + "\n", encoding="utf-8")
        (stage / _REPORT_MARKER).write_text("reproduce\n", encoding="utf-8")
        _commit_report(stage, out, merge)
    except BaseException:
        bar.end()
        if moved and (stage / "studies").is_dir() and out.is_dir() and not (out / "studies").exists():
            os.replace(stage / "studies", out / "studies")  # keep the finished runs for a resume
        shutil.rmtree(stage, ignore_errors=True)
        raise
    from armtrack.report.html import headline_markdown

    d = rep.data
    n_ok = sum(c["verdict"] == "confirmed" for c in d["claims"])
    print(headline_markdown(d))
    print(f"{n_ok} of {len(d['claims'])} claims confirmed; {len(d['failures'])} failed runs")
    print(f"wrote {out / index.name} (results.json, figures/, scenarios/, studies/) in {time.perf_counter() - t0:.1f} s")
    if args.open:
        import webbrowser

        webbrowser.open((out / "index.html").absolute().as_uri())
    return 0


def build_parser() -> argparse.ArgumentParser:
    # Names come from the light tables of armtrack._catalog: building the parser imports
    # neither Pinocchio, scipy, numba nor matplotlib (start-up time); commands import those.
    from armtrack import __version__
    from armtrack._catalog import CONTROLLERS, PAPER_CONTROLLERS, PLANNERS, ROBOTS

    robot_help = f"built-in robot name ({', '.join(ROBOTS)}) or URDF path"
    force_help = "write into an existing --out folder that does not hold armtrack output"
    p = _Parser(prog="armtrack", description="Plan, simulate and track manipulator trajectories.")
    p.add_argument("--version", action="version", version=f"armtrack {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("robots", help="list the built-in robots, or describe one robot (--robot)")
    s.add_argument("--robot", help=robot_help + " to describe")
    _add_urdf_options(s)
    s.set_defaults(func=cmd_robots)

    s = sub.add_parser("plan", help="plan a joint trajectory through waypoints from a CSV file")
    s.add_argument("--robot", required=True, help=robot_help)
    _add_urdf_options(s)
    s.add_argument("--waypoints", required=True, help="CSV: one waypoint per row (joint angles [rad], or x,y,z [m] with --cartesian)")
    s.add_argument("--method", default="bspline5", help=f"planner, one of: {', '.join(PLANNERS)}")
    s.add_argument("--times", help="comma-separated waypoint times [s]; default: from --max-velocity")
    s.add_argument("--max-velocity", help="comma-separated max joint speeds [rad/s] (one for all joints, or one per joint): "
                   "waypoint times are chosen so that the planned peak |dq| of every joint is within them")
    s.add_argument("--speed-fraction", type=float, default=0.5, help="without --max-velocity and --times: cap every joint's "
                   "planned peak |dq| at this fraction of the robot's velocity limit")
    s.add_argument("--allow-limit-violation", action="store_true", help="write a plan whose speed exceeds the robot's "
                   "velocity limits (with a warning) instead of refusing it")
    s.add_argument("--cartesian", action="store_true", help="waypoints are tool positions [m], mapped through IK")
    s.add_argument("--q0", help="comma-separated IK seed for the first Cartesian waypoint (default 0, or mid-range where 0 is outside the limits)")
    s.add_argument("--dt", type=float, default=0.001, help="sampling step of the output CSV [s]")
    s.add_argument("--out", required=True, help="output CSV (t, q, dq, ddq, dddq)")
    s.add_argument("--plot", help="optional PNG of position, velocity, acceleration and jerk")
    # minimum-time timing and ROS 2 / JSON outputs (docs/time_optimal.md)
    s.add_argument("--time-optimal", action="store_true", help="choose the waypoint times: fastest bspline5 plan within --max-velocity (default: the robot's velocity limits), --max-acceleration and --max-jerk")
    s.add_argument("--max-acceleration", help="with --time-optimal: max |acceleration| [rad/s²], per joint (comma-separated) or one value")
    s.add_argument("--max-jerk", help="with --time-optimal: max |jerk| [rad/s³], per joint or one value (default: none)")
    s.add_argument("--jerk-weight", type=float, default=0.0, help="with --time-optimal: weight of ∫jerk² against the duration [s⁵/rad²]; 0 is the fastest plan")
    s.add_argument("--knots-per-segment", type=int, default=1, help="with --time-optimal: 1 puts knots at the waypoints only; 2 or more adds free knots inside each segment (shorter plans, slower planning)")
    s.add_argument("--ros-bag", help="also write a ROS 2 bag folder (MCAP) with one trajectory_msgs/msg/JointTrajectory, points every --dt")
    s.add_argument("--topic", default="/joint_trajectory", help="topic of the --ros-bag message")
    s.add_argument("--ros-yaml", help="also write the JointTrajectory message as YAML for `ros2 topic pub`")
    s.add_argument("--save", help="also write the exact trajectory (knots, coefficients) as JSON (Trajectory.load reads it)")
    s.set_defaults(func=cmd_plan)

    s = sub.add_parser("rectangle", help="the paper's rectangle benchmark (Fig. 4, Fig. 5, Table 1)")
    s.add_argument("--robot", default="ur5", help=robot_help)
    _add_urdf_options(s)
    s.add_argument("--base-offset", help="x,y,z[,yaw_deg]: pose of the paper's base frame (the corners' frame) in the robot's base frame [m, deg]")
    s.add_argument("--spacing-cm", type=float, default=5.0, help="waypoint spacing along the edges [cm]")
    s.add_argument("--out", required=True, help="output folder: rectangle.json, fig4_joint1.png, fig5_cartesian_error.png")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=cmd_rectangle)

    s = sub.add_parser("simulate", help="run one scenario file (TOML)")
    s.add_argument("scenario", help="scenario TOML file (see examples/)")
    s.add_argument("--controller", metavar="NAME",
                   help=f"run this controller instead of the scenario's; one of: {', '.join(CONTROLLERS)}")
    s.add_argument("--out", required=True, help="output folder: scenario.toml, timeseries.csv, metrics.json, tracking.png")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("compare", help="run one scenario once per controller, shared gains")
    s.add_argument("scenario", help="scenario TOML file")
    # default None: every registered controller, read from the registry when compare runs
    paper_first = [*PAPER_CONTROLLERS, *(c for c in CONTROLLERS if c not in PAPER_CONTROLLERS)]
    s.add_argument("--controllers", help=f"comma-separated controller names, from: {', '.join(CONTROLLERS)} "
                   f"(default: {','.join(paper_first)}: every controller, the paper's four first)")
    s.add_argument("--out", required=True, help="output folder: comparison.csv, comparison.json, comparison.png")
    s.add_argument("--timeseries", action="store_true", help="also write DIR/<controller>/timeseries.csv for every run")
    s.add_argument("--force", action="store_true", help=force_help)
    s.set_defaults(func=cmd_compare)

    s = sub.add_parser("reproduce", help="the paper's whole evaluation: an HTML report with computed verdicts")
    s.add_argument("--out", default="armtrack-report", help="report folder (default armtrack-report)")
    s.add_argument("--quick", action="store_true", help="the same pipeline, shortened (a coarser rectangle, shorter runs)")
    s.add_argument("--workers", type=int, help="worker processes (default: cores, at most 4)")
    s.add_argument("--open", action="store_true", help="open the report in a browser when done")
    s.add_argument("--force", action="store_true", help="write into an existing folder that is not an armtrack report")
    s.set_defaults(func=cmd_reproduce)

    s = sub.add_parser("bench", help="speed of the closed loop against the plain-Python baseline")
    s.add_argument("--quick", action="store_true", help="one timed run each and a 1 s baseline")
    s.add_argument("--repeat", type=int, default=3, help="timed runs per scenario (best is reported)")
    s.set_defaults(func=cmd_bench)

    s = sub.add_parser("sweep", help="run a sweep file (grid / Monte Carlo) into DIR/runs.sqlite; resumable")
    s.add_argument("sweep", help="sweep TOML file (see examples/sweep_gains.toml)")
    s.add_argument("--out", required=True, help="output folder (runs.sqlite; re-running resumes)")
    s.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    s.add_argument("--dask-local", type=int, metavar="N", help="start a Dask LocalCluster of N workers")
    s.add_argument("--scheduler", metavar="URL", help="Dask scheduler of an existing cluster, tcp://HOST:PORT")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser("sweep-report", help="summary tables, figures and worst-case scenarios of a sweep")
    s.add_argument("dir", help="a sweep's output folder")
    s.add_argument("--out", help="report folder (default DIR/report)")
    s.add_argument("--no-figures", action="store_true", help="tables and scenarios only")
    s.set_defaults(func=cmd_sweep_report)

    return p


def _tolerant_streams() -> None:
    """Under an ASCII locale, print "rad/s?" instead of failing on "rad/s²" (files are
    always written as UTF-8; only the terminal's encoding is the locale's)."""
    for stream in (sys.stdout, sys.stderr):
        encoding = getattr(stream, "encoding", None) or "utf-8"  # io.StringIO has None: text, no bytes
        if encoding.lower().replace("-", "") != "utf8" and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")


def main(argv=None) -> int:
    """Run one command (``argv``, default ``sys.argv[1:]``); returns the exit status.

    ``argv`` None means this process is the ``armtrack`` program (its console script and
    ``python -m armtrack.cli`` call ``sys.exit(main())``) and ends next: the objects still
    alive are then exempted from the garbage collector (:func:`gc.freeze`), whose passes
    over the ~200 000 objects of numba, scipy and matplotlib during interpreter shutdown
    took ~0.45 s of a warm ``simulate`` (start-up time). The commands close their files
    themselves, and atexit handlers still run. Callers that pass ``argv`` are unaffected.
    """
    try:
        return _main(argv)
    finally:
        if argv is None:
            import gc

            gc.freeze()


def _main(argv) -> int:
    _tolerant_streams()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
        return code
    except BrokenPipeError:
        # The reader went away (``armtrack robots | head -1``): stop quietly. Point stdout
        # at /dev/null so that the interpreter's last flush does not complain either.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a command killed by it
    except ArmtrackError as exc:
        print(f"armtrack: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, ValueError, TypeError) as exc:
        # Files the user named, numbers the user typed: still a user mistake, one line.
        # ARMTRACK_DEBUG=1 shows the traceback instead.
        if os.environ.get("ARMTRACK_DEBUG"):
            raise
        print(f"armtrack: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("armtrack: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
