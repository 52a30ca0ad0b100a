"""Straight-line Cartesian moves: the tool on line segments between waypoint poses.

What MoveIt's ``computeCartesianPath``, the Robotics Toolbox's ``ctraj`` and MATLAB's
``transformtraj`` do, as a joint :class:`~armtrack.planning.Trajectory`:

* **Geometry.** Between two waypoint poses the tool position moves on the straight line
  and its orientation on the shortest rotation arc (SLERP, ``R_a·exp(s·log(R_aᵀR_b))``,
  Pinocchio's ``log3``/``exp3``), both linear in one path parameter ``s ∈ [0, 1]``. Each
  segment is sampled so that no step exceeds ``max_step`` in metres or radians.
* **IK.** Every sample is solved by full-pose IK seeded with the previous sample's
  solution and no random restarts (a restart may land on another branch). The start pose
  alone may use restarts (nothing precedes it). A sample whose IK fails, or whose
  solution moves any joint by more than ``jump_threshold`` (absolute, rad per joint per
  sample) from the previous one — a branch change or a singularity — stops the path
  there, as MoveIt does; the achieved part is returned with the fraction of samples
  reached, never a silent flip.
* **Derivatives.** The path twist ``ξ = (p_b − p_a, R_a·log(R_aᵀR_b))`` per unit ``s`` is
  constant on a segment, so ``dq/ds = J⁺ξ`` and ``d²q/ds² = −J⁺ J̇ dq/ds`` exactly (``J``
  the tool Jacobian in base-aligned axes, ``J̇ dq/ds`` Pinocchio's classical frame
  acceleration at zero joint acceleration).
* **Timing.** Each segment is rest to rest with the minimum-jerk path profile
  ``s(u) = 10u³ − 15u⁴ + 6u⁵``, ``u = τ/T``, so the tool stops at every corner and the
  joint motion is C² throughout. The segment duration ``T`` is the shortest that keeps
  every joint within its velocity and acceleration limits (checked exactly on the built
  polynomials, and stretched if needed), the tool speed within ``tool_speed`` and its
  angular speed within ``tool_angular_speed``, and at least ``min_segment_s``.
* **Trajectory.** Between the IK samples the joints follow the quintic Hermite
  polynomials through ``q``, ``q̇ = q'ṡ`` and ``q̈ = q''ṡ² + q's̈`` at the samples, so the
  tool is on the line at every sample to the IK tolerance and off it between samples by
  the interpolation error only (the dense samples are not refitted by an optimiser).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from armtrack._validate import as_float_array, check_limit, check_scalar
from armtrack.errors import IKError, InputError
from armtrack.planning.planners import _quintic_hermite
from armtrack.planning.trajectory import Trajectory, one_limit_spelling

__all__ = [
    "plan_cartesian",
    "CartesianInfo",
    "CartesianStop",
    "segment_pose",
    "DEFAULT_MAX_STEP",
    "DEFAULT_JUMP_THRESHOLD",
    "METHOD",
]

#: Largest step between two IK samples, in metres of tool travel and radians of turn.
DEFAULT_MAX_STEP = 0.005
#: Largest change of any joint between two IK samples [rad] before the path stops.
DEFAULT_JUMP_THRESHOLD = 0.1
#: ``Trajectory.method`` of the plans built here.
METHOD = "cartesian_line"

# Peak of the minimum-jerk profile's ds/du (at u = 1/2).
_SIGMA_PEAK = 1.875
# Stretch over the measured ratio, so that round-off cannot leave a peak one ulp high.
_MARGIN = 1e-9


@dataclass(frozen=True)
class CartesianStop:
    """Where and why a Cartesian path stopped before its end.

    Attributes
    ----------
    sample : int
        Index of the first sample not reached (0 is the start pose).
    segment : int
        Its segment, 0-based (segment ``i`` goes from waypoint ``i`` to ``i + 1``).
    joint : int or None
        The joint (0-based) that would have jumped; ``None`` when the IK failed.
    jump_rad : float or None
        That joint's change from the previous sample [rad].
    message : str
        The whole story in one sentence (sample, joint, jump, tool position).
    """

    sample: int
    segment: int
    joint: int | None
    jump_rad: float | None
    message: str


@dataclass(frozen=True)
class CartesianInfo:
    """What :func:`plan_cartesian` did (``return_info=True``).

    Attributes
    ----------
    fraction : float
        Samples reached over samples planned (1.0: the whole path).
    sample_times : ndarray, shape (k,)
        Instants of the IK samples reached [s] (the trajectory's ``times``).
    sample_poses : ndarray, shape (k, 4, 4)
        The tool poses on the segments at those samples (the targets of the IK) [m].
    segment_durations_s : ndarray, shape (m_reached,)
        Duration of each (reached part of a) segment [s].
    stop : CartesianStop or None
        Why the path stopped early, or ``None``.
    """

    fraction: float
    sample_times: np.ndarray
    sample_poses: np.ndarray
    segment_durations_s: np.ndarray
    stop: CartesianStop | None


# ------------------------------------------------------------------------ geometry
def _rotation(R: np.ndarray, name: str) -> np.ndarray:
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    det = float(np.linalg.det(R))
    if err > 1e-6 or det <= 0.0:
        raise InputError(f"{name}: must be a proper rotation (|RᵀR − I|max = {err:.3g}, det = {det:.6g})")
    U, _, Vt = np.linalg.svd(R)  # nearest rotation, so log3 is exact to round-off
    return U @ Vt


def _as_poses(poses) -> tuple[np.ndarray, np.ndarray | None]:
    """``(positions (m, 3), rotations (m, 3, 3) or None)`` from ``(m, 3)`` or ``(m, 4, 4)``."""
    a = as_float_array(poses, "poses", "an array of tool positions (m, 3) or poses (m, 4, 4)")
    if a.ndim not in (2, 3) or len(a) < 2:
        if a.ndim in (2, 3):
            raise InputError(f"poses: must hold at least two waypoints, got {len(a)}")
    elif not np.all(np.isfinite(a)):
        i = int(np.argwhere(~np.isfinite(a))[0][0])
        raise InputError(f"poses[{i}]: must be finite, got {a[i].tolist()!r}")
    if a.ndim == 2 and a.shape[1] == 3:
        P, R = a, None
    elif a.ndim == 3 and a.shape[1:] == (4, 4):
        bad = np.flatnonzero(np.abs(a[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1) > 1e-9)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"poses[{i}]: last row of a 4x4 pose must be [0, 0, 0, 1], got {a[i, 3].tolist()}")
        P = a[:, :3, 3]
        R = np.array([_rotation(a[i, :3, :3], f"poses[{i}]") for i in range(len(a))])
    else:
        raise InputError(f"poses: must have shape (m, 3) (tool positions) or (m, 4, 4) (tool poses), got shape {a.shape}")
    return np.array(P), R


def segment_pose(pa: np.ndarray, Ra: np.ndarray, pb: np.ndarray, Rb: np.ndarray, s) -> np.ndarray:
    """Poses on the straight segment from ``(pa, Ra)`` to ``(pb, Rb)`` at path parameters ``s``.

    Parameters
    ----------
    pa, pb : ndarray, shape (3,)
        End positions [m].
    Ra, Rb : ndarray, shape (3, 3)
        End orientations (rotation matrices).
    s : float or array_like, shape (k,)
        Path parameter in [0, 1].

    Returns
    -------
    ndarray, shape (k, 4, 4)
        ``p = pa + s (pb − pa)``, ``R = Ra exp(s log(Raᵀ Rb))`` (shortest arc).
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    w = pin.log3(Ra.T @ Rb)
    out = np.zeros((len(s), 4, 4))
    out[:, 3, 3] = 1.0
    out[:, :3, 3] = pa + s[:, None] * (pb - pa)
    for k, sk in enumerate(s):
        out[k, :3, :3] = Ra @ pin.exp3(sk * w)
    return out


# ------------------------------------------------------------------- path profile
def _profile_u(s: np.ndarray) -> np.ndarray:
    """Normalised time ``u`` at which the minimum-jerk profile reaches ``s`` (bisection;
    the profile is strictly increasing on [0, 1])."""
    lo, hi = np.zeros_like(s), np.ones_like(s)
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        below = mid**3 * (10.0 - 15.0 * mid + 6.0 * mid * mid) < s
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    u = 0.5 * (lo + hi)
    u[s <= 0.0], u[s >= 1.0] = 0.0, 1.0
    return u


def _profile_rates(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``ds/du`` and ``d²s/du²`` of ``s = 10u³ − 15u⁴ + 6u⁵``."""
    return 30.0 * u * u * (1.0 - u) ** 2, 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)


@dataclass
class _Segment:
    s: np.ndarray  # (k,) path parameter of the samples, 0 … 1
    q: np.ndarray  # (k, n)
    dq_ds: np.ndarray  # (k, n)
    ddq_ds: np.ndarray  # (k, n)
    poses: np.ndarray  # (k, 4, 4)
    length_m: float
    angle_rad: float

    def truncated(self, k: int) -> "_Segment":
        """The first ``k`` samples as a segment of its own (ending at rest at sample k−1)."""
        end = float(self.s[k - 1])
        return _Segment(self.s[:k] / end, self.q[:k], self.dq_ds[:k] * end, self.ddq_ds[:k] * end * end,
                        self.poses[:k], self.length_m * end, self.angle_rad * end)

    def hermite(self, t0: float, T: float):
        u = _profile_u(self.s)
        sigma, alpha = _profile_rates(u)
        t = t0 + T * u
        V = self.dq_ds * (sigma / T)[:, None]
        A = (self.ddq_ds * (sigma**2)[:, None] + self.dq_ds * alpha[:, None]) / (T * T)
        return t, V, A


def _segment_duration(seg: _Segment, vmax, amax, tool_speed, tool_angular_speed, t_min: float) -> float:
    """Shortest rest-to-rest duration [s] within the limits, checked on the built curve."""
    u = _profile_u(seg.s)
    sigma, alpha = _profile_rates(u)
    T = t_min
    with np.errstate(divide="ignore", invalid="ignore"):
        T = max(T, float(np.max(np.abs(seg.dq_ds) * sigma[:, None] / vmax)))
        acc = np.abs(seg.ddq_ds * (sigma**2)[:, None] + seg.dq_ds * alpha[:, None])
        T = max(T, math.sqrt(float(np.max(acc / amax))))
    if tool_speed is not None:
        T = max(T, _SIGMA_PEAK * seg.length_m / tool_speed)
    if tool_angular_speed is not None:
        T = max(T, _SIGMA_PEAK * seg.angle_rad / tool_angular_speed)
    if not T > 0.0:
        raise InputError(
            "max_velocity: no finite joint velocity or acceleration limit, tool_speed, tool_angular_speed "
            "or min_segment_s bounds the segment duration; give one of them"
        )
    # The samples bound the peaks only where they fall; the polynomials between them are
    # measured exactly and the segment stretched (time scaling is exact: v/r, a/r²).
    for _ in range(3):
        t, V, A = seg.hermite(0.0, T)
        m = Trajectory(method=METHOD, times=t, waypoints=seg.q, curve=_quintic_hermite(t, seg.q, V, A)).measures()
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = max(float(np.max(m.max_velocity / vmax)), math.sqrt(float(np.max(m.max_acceleration / amax))))
        if ratio <= 1.0:
            break
        T *= ratio * (1.0 + _MARGIN)
    return T


# ------------------------------------------------------------------------- planner
def check_reach(robot, positions, name: str = "poses") -> None:
    """Refuse the first tool position beyond the arm's reach (:func:`armtrack.robots.ik.reach`)
    with an :class:`IKError` naming its index, its distance from the first joint and the
    reach [m]."""
    from armtrack.robots.ik import reach

    centre, radius = reach(robot)
    P = np.asarray(positions, dtype=float).reshape(-1, 3)
    dist = np.linalg.norm(P - centre, axis=1)
    far = np.flatnonzero(dist > radius)
    if far.size:
        i = int(far[0])
        where = ", ".join(f"{v:.6g}" for v in P[i])
        raise IKError(f"{name}[{i}]: unreachable: the tool position ({where}) m is {dist[i]:.4g} m from the first "
                         f"joint of robot {robot.name!r}, beyond its reach of {radius:.4g} m (its links stretched out)")


@one_limit_spelling
def plan_cartesian(
    robot,
    poses,
    *,
    q0=None,
    max_step: float = DEFAULT_MAX_STEP,
    jump_threshold: float = DEFAULT_JUMP_THRESHOLD,
    max_velocity=None,
    max_acceleration=None,
    tool_speed: float | None = None,
    tool_angular_speed: float | None = None,
    min_segment_s=0.0,
    ik_tol: float = 1e-9,
    t0: float = 0.0,
    return_info: bool = False,
):
    """Plan the tool along straight lines between waypoint poses, as a joint trajectory.

    Parameters
    ----------
    robot : armtrack.robots.Robot
        A robot with at least 6 joints (full-pose IK).
    poses : array_like, shape (m+1, 4, 4) or (m+1, 3)
        Waypoint tool poses (homogeneous matrices [m]) in the robot's base frame; or tool
        positions [m], which then all keep the start orientation: that of the tool at the
        first position reached by position-only IK from ``q0`` (least joint motion).
    q0 : array_like, shape (n,), optional
        Seed of the IK at the first waypoint [rad] (default: the robot's default seed).
    max_step : float
        Largest step between IK samples [m of tool travel and rad of tool rotation], > 0.
    jump_threshold : float
        Largest change of any joint between two samples [rad], > 0; a larger one stops
        the path (branch change or singularity).
    max_velocity, max_acceleration : float or array_like, shape (n,), optional
        Joint limits [rad/s], [rad/s²] (``inf``: none). Defaults: the robot's
        ``velocity_limit`` and ``acceleration_limit`` (none where it has none). The old
        keywords ``velocity_limit=`` and ``acceleration_limit=`` are refused with a pointer.
    tool_speed : float, optional
        Largest tool speed [m/s], > 0.
    tool_angular_speed : float, optional
        Largest tool angular speed [rad/s], > 0.
    min_segment_s : float or array_like, shape (m,)
        Shortest duration of each segment [s], >= 0.
    ik_tol : float
        IK tolerance [m and rad] at every sample.
    t0 : float
        Start time [s].
    return_info : bool
        Also return a :class:`CartesianInfo`.

    Returns
    -------
    trajectory : Trajectory or None
        Method ``"cartesian_line"``; its ``times``/``waypoints`` are the IK samples. The
        part of the path achieved; ``None`` if not even the first step was.
    fraction : float
        Samples reached over samples planned; 1.0 when the whole path was achieved.
    info : CartesianInfo
        Only with ``return_info``; ``info.stop`` names the sample, joint and jump.

    Raises
    ------
    IKError
        If the first waypoint is unreachable, or any lies beyond the arm's reach (naming
        it, ``poses[i]``, and the reach: :func:`check_reach`).
    PositionLimitError
        If the joint curve between the IK samples leaves the robot's position limits.
    InputError
        For malformed inputs.
    """
    a = _Inputs.checked(robot, poses, max_step, jump_threshold, max_velocity, max_acceleration, tool_speed,
                        tool_angular_speed, min_segment_s, ik_tol, t0)
    q, T_first = _first_pose(robot, a, q0)
    segments, stop, fraction = _walk(robot, a, q)
    traj, t_all, poses_all, durations = _timed(robot, a, segments, T_first)
    if not return_info:
        return traj, fraction
    return traj, fraction, CartesianInfo(fraction, t_all, poses_all, np.array(durations), stop)


# ------------------------------------------------------------------- plan_cartesian's steps
@dataclass
class _Inputs:
    """plan_cartesian's arguments, checked: the waypoints as positions ``P`` (m+1, 3) and
    rotations ``R`` (m+1, 3, 3) (``None`` until the first pose fixes them), the limits."""

    P: np.ndarray
    R: np.ndarray | None
    max_step: float
    jump_threshold: float
    vmax: np.ndarray
    amax: np.ndarray
    tool_speed: float | None
    tool_angular_speed: float | None
    t_min: np.ndarray
    ik_tol: float
    t0: float

    @property
    def m(self) -> int:
        return len(self.P) - 1

    @classmethod
    def checked(cls, robot, poses, max_step, jump_threshold, max_velocity, max_acceleration, tool_speed,
                tool_angular_speed, min_segment_s, ik_tol, t0) -> "_Inputs":
        n = robot.dof
        if n < 6:
            raise InputError(f"robot: a Cartesian line needs full-pose IK, so at least 6 joints; {robot.name!r} has {n}")
        P, R = _as_poses(poses)
        m = len(P) - 1
        check_reach(robot, P)
        max_step = check_scalar(max_step, "max_step", gt=0.0)
        jump_threshold = check_scalar(jump_threshold, "jump_threshold", gt=0.0)
        vmax = check_limit(robot.velocity_limit if max_velocity is None else max_velocity, "max_velocity", n)
        acc_default = getattr(robot, "acceleration_limit", None)
        amax = check_limit(acc_default if max_acceleration is None else max_acceleration, "max_acceleration", n)
        if tool_speed is not None:
            tool_speed = check_scalar(tool_speed, "tool_speed", gt=0.0)
        if tool_angular_speed is not None:
            tool_angular_speed = check_scalar(tool_angular_speed, "tool_angular_speed", gt=0.0)
        t_min = _segment_floors(min_segment_s, m)
        ik_tol = check_scalar(ik_tol, "ik_tol", gt=0.0)
        t0 = check_scalar(t0, "t0")
        return cls(P, R, max_step, jump_threshold, vmax, amax, tool_speed, tool_angular_speed, t_min, ik_tol, t0)


def _segment_floors(min_segment_s, m: int) -> np.ndarray:
    """``min_segment_s`` as one finite floor >= 0 per segment, shape (m,)."""
    t_min = np.broadcast_to(as_float_array(min_segment_s, "min_segment_s"), (m,)) if np.ndim(min_segment_s) == 0 \
        else as_float_array(min_segment_s, "min_segment_s")
    if t_min.shape != (m,):
        raise InputError(f"min_segment_s: must be a number or have shape ({m},) (one per segment), got shape {t_min.shape}")
    bad = np.flatnonzero(~np.isfinite(t_min) | (t_min < 0))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"min_segment_s[{i}]: must be finite and >= 0, got {float(t_min[i])!r}")
    return t_min


def _first_pose(robot, a: _Inputs, q0):
    """The joints at the first waypoint (full-pose IK, with restarts) and its pose; for
    positions alone, fixes ``a.R`` to the orientation the arm has at the first one."""
    from armtrack.robots.ik import default_seed

    seed = default_seed(robot) if q0 is None else q0
    if a.R is None:  # positions only: hold the orientation the arm has at the first one
        q_first = robot.ik(a.P[0], q0=seed, tol=a.ik_tol)
        a.R = np.repeat(robot.fk(q_first)[None, :3, :3], a.m + 1, axis=0)
        seed = q_first
    T_first = np.eye(4)
    T_first[:3, :3], T_first[:3, 3] = a.R[0], a.P[0]
    return robot.ik(T_first, q0=seed, tol=a.ik_tol), T_first


def _derivatives(robot):
    """``f(q, twist) -> (dq/ds, d²q/ds²)`` of the joints along a segment of constant tool twist."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(_tool_frame_name())
    n = robot.dof

    def derivatives(qk, twist):
        J = robot.jacobian(qk)
        Jp = np.linalg.pinv(J)
        dq = Jp @ twist
        pin.forwardKinematics(model, data, qk, dq, np.zeros(n))
        pin.updateFramePlacements(model, data)
        jdot_dq = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
        return dq, -Jp @ jdot_dq

    return derivatives


def _step_counts(a: _Inputs) -> list[int]:
    """IK steps of each segment: enough that none is longer than ``max_step`` (m and rad)."""
    P, R = a.P, a.R
    steps = []
    for i in range(a.m):
        L = float(np.linalg.norm(P[i + 1] - P[i]))
        theta = float(np.linalg.norm(pin.log3(R[i].T @ R[i + 1])))
        steps.append(max(1, math.ceil(max(L, theta) / a.max_step - 1e-9)))
    return steps


def _walk(robot, a: _Inputs, q):
    """Follow the segments by IK from ``q``, each sample seeded by the last, until the end
    or the first failure or jump: ``(segments reached, CartesianStop or None, fraction)``."""
    steps = _step_counts(a)
    total = sum(steps)
    derivatives = _derivatives(robot)
    segments: list[_Segment] = []
    stop = None
    done = 0  # samples reached after the start pose
    for i in range(a.m):
        seg, stop, done = _walk_segment(robot, a, i, q, steps[i], done, total, derivatives)
        if stop is not None:
            if len(seg.q) >= 2:
                segments.append(seg.truncated(len(seg.q)))
            break
        segments.append(seg)
        q = seg.q[-1]
    fraction = done / total
    if stop is not None:
        stop = CartesianStop(stop.sample, stop.segment, stop.joint, stop.jump_rad,
                             stop.message + f"; path achieved to fraction {fraction:.4g}")
    return segments, stop, fraction


def _walk_segment(robot, a: _Inputs, i: int, q, steps: int, done: int, total: int, derivatives):
    """Segment ``i`` by IK from ``q``: ``(its samples reached as a _Segment, CartesianStop or
    None, samples reached so far)``."""
    P, R = a.P, a.R
    s = np.arange(steps + 1) / steps
    targets = segment_pose(P[i], R[i], P[i + 1], R[i + 1], s)
    twist = np.concatenate([P[i + 1] - P[i], R[i] @ pin.log3(R[i].T @ R[i + 1])])
    qs = [q]
    stop = None
    for k in range(1, len(s)):
        sample = done + 1
        where = (f"sample {sample} of {total} (segment {i + 1}, s = {s[k]:.4g}, tool at "
                 f"({', '.join(f'{x:.6g}' for x in targets[k, :3, 3])}) m)")
        try:
            qk = robot.ik(targets[k], q0=qs[-1], tol=a.ik_tol, restarts=0)
        except IKError as exc:
            stop = CartesianStop(sample, i, None, None, f"{where}: IK from the previous sample failed: {exc}")
            break
        jump = np.abs(qk - qs[-1])
        j = int(np.argmax(jump))
        if jump[j] > a.jump_threshold:
            stop = CartesianStop(
                sample, i, j, float(jump[j]),
                f"{where}: joint {j + 1} would jump {jump[j]:.4g} rad from the previous sample "
                f"(jump_threshold {a.jump_threshold:g} rad): a branch change or a singularity",
            )
            break
        qs.append(qk)
        done += 1
    Q = np.array(qs)
    derivs = [derivatives(qk, twist) for qk in Q]
    seg = _Segment(s, Q, np.array([d[0] for d in derivs]), np.array([d[1] for d in derivs]), targets,
                   float(np.linalg.norm(P[i + 1] - P[i])), float(np.linalg.norm(twist[3:])))
    return seg, stop, done


def _timed(robot, a: _Inputs, segments: list[_Segment], T_first):
    """Time the segments reached one after the other (each as short as its limits allow)
    and join them into one trajectory checked against the position limits:
    ``(trajectory or None, sample times, sample poses, segment durations)``."""
    if not segments:
        return None, np.array([a.t0]), np.array([T_first]), []
    ts, Qs, Vs, As, Ps, durations = [], [], [], [], [], []
    t_start = a.t0
    for k, seg in enumerate(segments):
        T = _segment_duration(seg, a.vmax, a.amax, a.tool_speed, a.tool_angular_speed, float(a.t_min[k]))
        t, V, A = seg.hermite(t_start, T)
        first = 0 if k == 0 else 1  # a corner is the end of one segment and the start of the next
        ts.append(t[first:])
        Qs.append(seg.q[first:])
        Vs.append(V[first:])
        As.append(A[first:])
        Ps.append(seg.poses[first:])
        durations.append(T)
        t_start += T
    t_all, Q_all = np.concatenate(ts), np.concatenate(Qs)
    t_all[-1] = t_start
    traj = Trajectory(method=METHOD, times=t_all, waypoints=Q_all,
                      curve=_quintic_hermite(t_all, Q_all, np.concatenate(Vs), np.concatenate(As)))
    # the IK samples are inside the limits; the curve between them must be too
    traj.check_position_limits(robot.position_lower, robot.position_upper, joint_names=robot.joint_names,
                               hint="a smaller max_step puts the IK samples closer together, or move the "
                                    "waypoints away from the limit")
    return traj, t_all, np.concatenate(Ps), durations


def _tool_frame_name() -> str:
    from armtrack.robots.model import TOOL_FRAME_NAME

    return TOOL_FRAME_NAME
