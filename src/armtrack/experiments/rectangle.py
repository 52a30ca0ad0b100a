"""The rectangle benchmark (paper Sec. 3.1, Fig. 4, Fig. 5, Table 1; docs/method.md §2).

The tool centre traces the rectangle p1→p2→p3→p4→p1 (corners in cm, base frame) at
constant speed along each edge: it reaches p1 at ``t_start_s`` (2 s) from ``q0 = 0``,
then spends ``edge_s`` (2 s) on each edge. Joint waypoints come from position-only IK
seeded with the previous solution (least joint motion, so the branch never flips);
each method plans through them; the result compares each plan with the ideal.

Choices where the paper is silent (written down here and in the README):

* **The ideal joint trajectory** is the IK of the path itself, solved sequentially on one
  dense grid of path instants that contains every waypoint instant and every sample
  instant, so waypoints and ideal come from one continuous redundancy resolution (the
  UR5 has 3 redundant DoF for a position-only task, and a coarser chain of IK solves
  would drift in the null space). Its joint velocity is the least-norm one realising the
  path velocity, ``J_p⁺ ṗ``.
* Edges are divided into equal parts no longer than ``spacing_cm``.
* Errors are ``plan − ideal`` (signed mean, as Table 1), over ``n_samples`` instants
  evenly spaced over the rectangle part ``[t_start_s, t_start_s + 4 edge_s]``.
* **Frames.** The corners are given in the paper's base frame. They are used in the
  robot's base frame (:attr:`Robot.base_frame`, stated in the result), mapped through
  ``base_offset`` when one is given: the pose of the paper's base frame in the robot's
  (for the example-robot-data UR5, whose ``base_link`` is the DH base turned by π about
  z, ``base_offset = Rz(π)`` reproduces the built-in ``ur5`` rectangle).
* **Start and IK.** The start configuration is the robot's default IK seed (0, or the
  middle of a range that excludes 0); every IK solve is seeded with the previous
  solution and falls back on seeded random restarts, keeping the solution nearest the
  previous one (:func:`armtrack.robots.ik`).
* **The Cartesian straight-line row** (``cartesian_line``; not one of the paper's planners,
  so never in its claims or orderings): :func:`armtrack.planning.cartesian.plan_cartesian`
  along p1 → p2 → p3 → p4 → p1 with one tool orientation held, :data:`CARTESIAN_LINE_RPY`
  (the flange's z axis at −x of the paper's base frame, as in
  ``examples/ur5_tool_poses.csv``; the orientation the position-only IK gives at p1 meets
  a joint jump on the edge p3 → p4), IK samples every 5 mm, resting at each corner, each
  edge lasting ``edge_s`` as the others' do (longer only if the joint speed limits ask).
  Its time law differs from the constant-speed ideal, so it is compared by the **path
  error**, the distance of the tool from the rectangle, which every row also reports
  (``max_path_error_cm``), and by ∫jerk² over the rectangle part ``[t_start_s, t_start_s
  + 4 edge_s]`` (``jerk_squared_integral_rectangle``, the approach to p1 left out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armtrack._validate import as_array, unknown_name
from armtrack.errors import IKError, InputError
from armtrack.experiments import published
from armtrack.planning import METHODS, Trajectory, plan
from armtrack.robots.ik import default_seed

__all__ = ["CORNERS_CM", "PAPER", "RectangleResult", "MethodResult", "CartesianLineResult", "run", "rectangle_path",
           "MAX_POINTS", "CARTESIAN_LINE_RPY", "path_error_m", "jerk_squared_integral_between"]

#: Most waypoints, sample instants or IK grid points one run accepts (each is an IK
#: solve); a mistyped spacing would otherwise exhaust memory instead of giving an error.
MAX_POINTS = 100_000

#: Tool-centre corners p1…p4 [cm] in the base frame (paper Sec. 3.1).
CORNERS_CM = np.array([[40.0, -4.0, 40.1], [40.0, 25.0, 40.1], [10.0, 25.0, 40.1], [10.0, -4.0, 40.1]])

#: The paper's published figures (docs/method.md §8), read from the package's one data
#: file of published values (``experiments/published_values.toml``).
PAPER = published.rectangle()

#: Tool orientation of the Cartesian straight-line row, roll, pitch, yaw [rad] in the
#: paper's base frame (R = Rz(yaw)·Ry(pitch)·Rx(roll)): the flange's z axis at −x.
CARTESIAN_LINE_RPY = (0.0, -math.pi / 2, 0.0)


def path_error_m(points: np.ndarray, corners_m: np.ndarray) -> np.ndarray:
    """Distance [m] of each point ``(k, 3)`` from the closed polygon through ``corners_m``."""
    ends = np.vstack([corners_m, corners_m[:1]])
    best = np.full(len(points), np.inf)
    for a, b in zip(ends[:-1], ends[1:]):
        d = b - a
        s = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - a - s[:, None] * d, axis=1))
    return best


def jerk_squared_integral_between(traj: Trajectory, a: float, b: float) -> np.ndarray:
    """∫ jerk² dt per joint over ``[a, b]`` [rad²/s⁵], exact: 5-point Gauss–Legendre on
    every polynomial piece inside (jerk² of every planner here has degree <= 8)."""
    x = np.unique(np.concatenate([[a, b], traj.joint_ppoly(0).x]))
    x = x[(x >= a) & (x <= b)]
    nodes, weights = np.polynomial.legendre.leggauss(5)
    lo, hi = x[:-1], x[1:]
    half = 0.5 * (hi - lo)
    t = (0.5 * (lo + hi))[:, None] + half[:, None] * nodes[None, :]
    jerk = traj(t.ravel(), 3).reshape(t.shape + (traj.n_dof,))
    return np.einsum("k,ikj,i->j", weights, jerk**2, half)


def rectangle_path(corners_m: np.ndarray, t_start_s: float, edge_s: float):
    """Position and velocity of the closed path at times ``t`` (vectorised).

    Returns a function ``p(t) -> (positions (k, 3), velocities (k, 3))`` on
    ``[t_start_s, t_start_s + 4 edge_s]``.
    """
    ends = np.vstack([corners_m, corners_m[:1]])

    def path(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = (t - t_start_s) / edge_s
        edge = np.clip(np.floor(s).astype(int), 0, 3)
        frac = (s - edge)[:, None]
        a, b = ends[edge], ends[edge + 1]
        return a + frac * (b - a), (b - a) / edge_s

    return path


@dataclass(frozen=True)
class MethodResult:
    """One planner's figures on the rectangle (arrays over the sample instants / joints)."""

    trajectory: Trajectory = field(repr=False)
    cartesian_error_cm: np.ndarray  # (k,)
    max_cartesian_error_cm: float
    mean_position_error_rad: np.ndarray  # (n,), signed
    max_abs_position_error_rad: np.ndarray
    mean_velocity_error_rad_s: np.ndarray
    max_abs_velocity_error_rad_s: np.ndarray
    joint1_t: np.ndarray  # over [t_start, t_start + 1] s (Fig. 4)
    joint1_q: np.ndarray
    joint1_dq: np.ndarray
    joint1_ddq: np.ndarray
    joint1_displacement_change_rad: float  # max − min of q1 over that window
    joint1_velocity_band_rad_s: float  # max |dq1| over that window
    max_jerk: np.ndarray
    jerk_squared_integral: np.ndarray
    dense_cartesian_error_cm: np.ndarray = None  # (m,) over RectangleResult.dense_times (Fig. 5)
    max_path_error_cm: float = None  # distance of the tool from the rectangle, over dense_times
    jerk_squared_integral_rectangle: np.ndarray = None  # (n,) over the rectangle part only

    def as_dict(self) -> dict:
        out = {}
        for k, v in self.__dict__.items():
            if k == "trajectory":
                continue
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


@dataclass(frozen=True)
class CartesianLineResult:
    """The Cartesian straight-line plan on the rectangle (not one of the paper's planners).

    ``fraction`` < 1 (a joint jump or an IK failure on the way, ``stop`` says where) leaves
    the figures ``None``; ``trajectory`` is then the part achieved (or ``None``).
    """

    trajectory: Trajectory = field(repr=False)
    fraction: float
    stop: str | None
    tool_rpy_rad: tuple
    duration_s: float = None
    segment_durations_s: np.ndarray = None  # (4,)
    max_path_error_cm: float = None  # over its own dense grid, between and at the samples
    max_sample_error_m: float = None  # at the IK samples: |FK(q_k) − target_k|
    max_orientation_error_rad: float = None  # from the held orientation, over the dense grid
    max_jerk: np.ndarray = None
    jerk_squared_integral: np.ndarray = None  # (n,) over the whole plan = the rectangle part
    n_samples: int = None

    def as_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items() if k != "trajectory"}


@dataclass(frozen=True)
class RectangleResult:
    robot: str
    spacing_cm: float
    t_start_s: float
    edge_s: float
    waypoint_times: np.ndarray
    joint_waypoints: np.ndarray
    sample_times: np.ndarray
    ideal_q: np.ndarray
    ideal_dq: np.ndarray
    methods: dict[str, MethodResult]
    base_frame: str = "base"
    corners_cm: np.ndarray = field(default_factory=lambda: CORNERS_CM.copy())  # in base_frame
    base_offset: np.ndarray = field(default_factory=lambda: np.eye(4))
    #: a dense grid over the rectangle part (with every corner and sample instant), for Fig. 5
    dense_times: np.ndarray = None
    #: instants the tool should be at the corners p1, p2, p3, p4, p1
    corner_times: np.ndarray = None
    #: the ideal joint 1 (IK of the path, its J⁺ṗ velocity) over the Fig. 4 window
    ideal_joint1_q: np.ndarray = None
    ideal_joint1_dq: np.ndarray = None
    #: the Cartesian straight-line row (None when not asked for)
    cartesian_line: CartesianLineResult = None

    @property
    def max_waypoint_step_rad(self) -> float:
        """Largest joint change between neighbouring rectangle waypoints (branch check)."""
        rect = self.waypoint_times >= self.t_start_s - 1e-12
        return float(np.max(np.abs(np.diff(self.joint_waypoints[rect], axis=0))))

    def as_dict(self) -> dict:
        return {
            "robot": self.robot,
            "spacing_cm": self.spacing_cm,
            "t_start_s": self.t_start_s,
            "edge_s": self.edge_s,
            "base_frame": self.base_frame,
            "base_offset": self.base_offset.tolist(),
            "corners_cm": self.corners_cm.tolist(),
            "corners_cm_paper_frame": CORNERS_CM.tolist(),
            "waypoint_times_s": self.waypoint_times.tolist(),
            "joint_waypoints_rad": self.joint_waypoints.tolist(),
            "max_waypoint_step_rad": self.max_waypoint_step_rad,
            "sample_times_s": self.sample_times.tolist(),
            "ideal_q_rad": self.ideal_q.tolist(),
            "ideal_dq_rad_s": self.ideal_dq.tolist(),
            "dense_times_s": None if self.dense_times is None else self.dense_times.tolist(),
            "corner_times_s": None if self.corner_times is None else self.corner_times.tolist(),
            "ideal_joint1_q_rad": None if self.ideal_joint1_q is None else self.ideal_joint1_q.tolist(),
            "ideal_joint1_dq_rad_s": None if self.ideal_joint1_dq is None else self.ideal_joint1_dq.tolist(),
            "methods": {m: r.as_dict() for m, r in self.methods.items()},
            "cartesian_line": None if self.cartesian_line is None else self.cartesian_line.as_dict(),
            "paper": PAPER,
        }


def _edge_instants(t_start_s, edge_s, spacing_cm, corners_cm):
    """Waypoint instants: each edge split into equal parts no longer than spacing_cm."""
    ends = np.vstack([corners_cm, corners_cm[:1]])
    times = [t_start_s]
    for i in range(4):
        length = float(np.linalg.norm(ends[i + 1] - ends[i]))
        parts = max(1, math.ceil(length / spacing_cm - 1e-9))
        times.extend(t_start_s + edge_s * (i + np.arange(1, parts + 1) / parts))
    return np.array(times)


def run(
    robot,
    *,
    spacing_cm: float = 5.0,
    t_start_s: float = 2.0,
    edge_s: float = 2.0,
    n_samples: int = 200,
    methods=METHODS,
    ik_grid_cm: float = 0.1,
    base_offset=None,
    n_dense: int = 2001,
    cartesian_line: bool = True,
    ik_seed=None,
) -> RectangleResult:
    """Run the rectangle benchmark on ``robot`` (any robot with ≥ 3 joints).

    Parameters
    ----------
    robot : armtrack.robots.Robot
    spacing_cm : largest distance between neighbouring waypoints along an edge [cm]
    t_start_s : time the tool reaches p1 [s]; edge_s : time per edge [s]
    n_samples : evaluation instants over the rectangle part
    methods : planners to compare
    ik_grid_cm : step of the dense IK grid defining the ideal trajectory [cm]
    base_offset : array_like (4, 4), optional
        Homogeneous pose of the paper's base frame (in which the corners are given) in the
        robot's base frame [m]; default identity.
    n_dense : points of the dense grid on which Fig. 5's Cartesian error is drawn (the
        path is known in closed form, so no IK is needed there: |FK(q_plan(t)) − p(t)|)
    cartesian_line : also plan the Cartesian straight-line row (robots with >= 6 joints;
        :class:`CartesianLineResult`)
    ik_seed : array_like (n,), optional
        Seed of the first IK solve (at p1), which chooses the IK branch the whole path
        follows; default the start configuration. The start q(0) stays the default seed.
    """
    for name, v in (("spacing_cm", spacing_cm), ("t_start_s", t_start_s), ("edge_s", edge_s), ("ik_grid_cm", ik_grid_cm)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{name}: must be > 0, got {v!r}")
    if not (isinstance(n_samples, int) and n_samples >= 2):
        raise InputError(f"n_samples: must be an integer >= 2, got {n_samples!r}")
    if not (isinstance(n_dense, int) and 2 <= n_dense <= MAX_POINTS):
        raise InputError(f"n_dense: must be an integer in [2, {MAX_POINTS}], got {n_dense!r}")
    for m in methods:
        if m not in METHODS:
            raise InputError(unknown_name("methods", "planner", m, METHODS))
    if robot.dof < 3:
        raise InputError(f"robot: the rectangle needs at least 3 joints, {robot.name} has {robot.dof}")
    perimeter_cm = float(np.sum(np.linalg.norm(np.diff(np.vstack([CORNERS_CM, CORNERS_CM[:1]]), axis=0), axis=1)))
    for name, v, count in (
        ("spacing_cm", spacing_cm, perimeter_cm / spacing_cm),
        ("ik_grid_cm", ik_grid_cm, perimeter_cm / ik_grid_cm),
        ("n_samples", n_samples, n_samples),
    ):
        if count > MAX_POINTS:
            raise InputError(
                f"{name}: {v!r} gives {count:.3g} points on the {perimeter_cm:g} cm rectangle; "
                f"at most {MAX_POINTS} are allowed"
            )
    if base_offset is None:
        offset = np.eye(4)
    else:
        offset = as_array(base_offset, "base_offset", (4, 4))
        R = offset[:3, :3]
        if not np.allclose(offset[3], [0, 0, 0, 1]) or np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) <= 0:
            raise InputError(f"base_offset: must be a homogeneous rigid transform, got {offset.tolist()!r}")
    corners_cm = CORNERS_CM @ offset[:3, :3].T + 100.0 * offset[:3, 3]
    corners_m = corners_cm / 100.0
    path = rectangle_path(corners_m, t_start_s, edge_s)
    t_end = t_start_s + 4 * edge_s
    t_way = _edge_instants(t_start_s, edge_s, spacing_cm, corners_cm)
    t_samp = np.linspace(t_start_s, t_end, n_samples)
    grid = np.linspace(t_start_s, t_end, max(2, math.ceil(perimeter_cm / ik_grid_cm)) + 1)
    w = np.linspace(t_start_s, min(t_start_s + 1.0, t_end), 201)  # Fig. 4's window
    # the ideal is solved at Fig. 4's instants too, so that its curve is the IK, not an interpolation
    all_t = np.unique(np.concatenate([grid, t_way, t_samp, w]))
    positions, velocities = path(all_t)
    q_start = default_seed(robot)  # 0 seeds p1 (paper: "initial joint coordinate p0 = 0")
    q = q_start.copy() if ik_seed is None else as_array(ik_seed, "ik_seed", (robot.dof,))
    q_path = np.empty((len(all_t), robot.dof))
    for i, p in enumerate(positions):
        try:
            q = robot.ik(p, q0=q)
        except IKError as exc:
            raise IKError(
                f"robot: {robot.name!r} cannot follow the rectangle at t = {all_t[i]:.6g} s "
                f"(tool point ({', '.join(f'{100 * x:.4g}' for x in p)}) cm): {exc}"
            ) from None
        q_path[i] = q
    index = {float(tt): i for i, tt in enumerate(all_t)}
    q_way = np.vstack([q_start, q_path[[index[float(tt)] for tt in t_way]]])
    t_way_all = np.concatenate([[0.0], t_way])
    sample_idx = [index[float(tt)] for tt in t_samp]
    ideal_q = q_path[sample_idx]
    ideal_dq = np.array(
        [np.linalg.pinv(robot.jacobian(qq)[:3]) @ v for qq, v in zip(ideal_q, velocities[sample_idx])]
    )
    p_ideal = positions[sample_idx]
    w_idx = [index[float(tt)] for tt in w]
    ideal_w_q = q_path[w_idx]
    ideal_w_dq = np.array([np.linalg.pinv(robot.jacobian(qq)[:3]) @ v for qq, v in zip(ideal_w_q, velocities[w_idx])])
    corner_t = t_start_s + edge_s * np.arange(5)
    # the dense grid holds the corners and the samples, so the drawn curve passes through both
    dense_t = np.unique(np.concatenate([np.linspace(t_start_s, t_end, max(2, int(n_dense))), corner_t, t_samp]))
    p_dense, _ = path(dense_t)

    results = {}
    for m in methods:
        # the robot's position limits hold on the whole curve, not only at the IK waypoints
        traj = plan(t_way_all, q_way, m, position_lower=robot.position_lower, position_upper=robot.position_upper,
                    joint_names=robot.joint_names)
        q_plan, dq_plan = traj(t_samp), traj(t_samp, 1)
        cart = np.array([np.linalg.norm(robot.tool_position(qq) - p) for qq, p in zip(q_plan, p_ideal)]) * 100.0
        dense = np.array([np.linalg.norm(robot.tool_position(qq) - p) for qq, p in zip(traj(dense_t), p_dense)]) * 100.0
        epos, evel = q_plan - ideal_q, dq_plan - ideal_dq
        meas = traj.measures()
        q1 = traj(w)[:, 0]
        dq1 = traj(w, 1)[:, 0]
        results[m] = MethodResult(
            trajectory=traj,
            cartesian_error_cm=cart,
            max_cartesian_error_cm=float(cart.max()),
            mean_position_error_rad=epos.mean(axis=0),
            max_abs_position_error_rad=np.abs(epos).max(axis=0),
            mean_velocity_error_rad_s=evel.mean(axis=0),
            max_abs_velocity_error_rad_s=np.abs(evel).max(axis=0),
            joint1_t=w,
            joint1_q=q1,
            joint1_dq=dq1,
            joint1_ddq=traj(w, 2)[:, 0],
            joint1_displacement_change_rad=float(q1.max() - q1.min()),
            joint1_velocity_band_rad_s=float(np.abs(dq1).max()),
            max_jerk=meas.max_jerk,
            jerk_squared_integral=meas.jerk_squared_integral,
            dense_cartesian_error_cm=dense,
            max_path_error_cm=100.0 * float(path_error_m(np.array([robot.tool_position(qq) for qq in traj(dense_t)]), corners_m).max()),
            jerk_squared_integral_rectangle=jerk_squared_integral_between(traj, t_start_s, t_end),
        )
    line = None
    if cartesian_line and robot.dof >= 6:
        line = _cartesian_line(robot, corners_m, offset, t_start_s, edge_s, n_dense)
    return RectangleResult(
        robot=robot.name,
        spacing_cm=float(spacing_cm),
        t_start_s=float(t_start_s),
        edge_s=float(edge_s),
        waypoint_times=t_way_all,
        joint_waypoints=q_way,
        sample_times=t_samp,
        ideal_q=ideal_q,
        ideal_dq=ideal_dq,
        methods=results,
        base_frame=getattr(robot, "base_frame", "base"),
        corners_cm=corners_cm,
        base_offset=offset,
        dense_times=dense_t,
        corner_times=corner_t,
        ideal_joint1_q=ideal_w_q[:, 0],
        ideal_joint1_dq=ideal_w_dq[:, 0],
        cartesian_line=line,
    )


def _cartesian_line(robot, corners_m, offset, t_start_s, edge_s, n_dense) -> CartesianLineResult:
    """The straight-line plan p1 → … → p1 holding :data:`CARTESIAN_LINE_RPY`, from t_start_s."""
    from armtrack.planning.cartesian import plan_cartesian
    from armtrack.planning.poses import pose_matrices, rpy_matrix

    R = offset[:3, :3] @ rpy_matrix(*CARTESIAN_LINE_RPY)
    ends = np.vstack([corners_m, corners_m[:1]])
    poses = pose_matrices(ends, np.repeat(R[None], len(ends), axis=0))
    try:
        traj, fraction, info = plan_cartesian(robot, poses, min_segment_s=edge_s, t0=t_start_s, return_info=True)
    except IKError as exc:
        return CartesianLineResult(None, 0.0, f"the first corner is unreachable with this orientation: {exc}",
                                   CARTESIAN_LINE_RPY)
    if fraction < 1.0:
        return CartesianLineResult(traj, fraction, info.stop.message, CARTESIAN_LINE_RPY)
    t = np.unique(np.concatenate([np.linspace(traj.t0, traj.tf, max(2, n_dense)), traj.times]))
    T = np.array([robot.fk(q) for q in traj(t)])
    rot = max(float(np.linalg.norm(_log3(R.T @ Tk[:3, :3]))) for Tk in T)
    at = max(float(np.linalg.norm(robot.fk(q)[:3, 3] - P[:3, 3])) for q, P in zip(traj.waypoints, info.sample_poses))
    m = traj.measures()
    return CartesianLineResult(
        trajectory=traj, fraction=1.0, stop=None, tool_rpy_rad=CARTESIAN_LINE_RPY, duration_s=traj.duration,
        segment_durations_s=info.segment_durations_s,
        max_path_error_cm=100.0 * float(path_error_m(T[:, :3, 3], corners_m).max()),
        max_sample_error_m=at, max_orientation_error_rad=rot, max_jerk=m.max_jerk,
        jerk_squared_integral=m.jerk_squared_integral, n_samples=len(traj.times),
    )


def _log3(R):
    import pinocchio as pin

    return pin.log3(R)
