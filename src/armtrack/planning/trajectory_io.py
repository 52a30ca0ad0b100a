"""A :class:`~armtrack.planning.Trajectory`'s files and messages, beside the value type.

CSV samples (:func:`to_csv`), the exact curve as JSON (:func:`to_dict`, :func:`save`,
:func:`load`, :func:`from_dict`; format in ``docs/time_optimal.md`` §File formats) and the
fields of a ROS 2 ``JointTrajectory`` message (:func:`to_joint_trajectory`). The
trajectory's methods of the same names delegate here, so either spelling works.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.interpolate import BPoly, BSpline, PPoly

from armtrack._files import missing_file
from armtrack._validate import as_float_array
from armtrack.errors import InputError

__all__ = ["to_csv", "to_dict", "save", "load", "from_dict", "to_joint_trajectory", "duration_sec_nanosec",
           "TRAJECTORY_FORMAT", "TRAJECTORY_FORMAT_VERSION"]

#: ``format`` and ``version`` keys of :meth:`Trajectory.save` files.
TRAJECTORY_FORMAT = "armtrack.trajectory"
TRAJECTORY_FORMAT_VERSION = 1


def duration_sec_nanosec(seconds: float) -> tuple[int, int]:
    """A non-negative duration [s] as ROS ``(sec, nanosec)``, rounded to the nanosecond."""
    total = int(round(seconds * 1e9))
    if total < 0:
        raise InputError(f"seconds: must be >= 0, got {seconds!r}")
    sec, nsec = divmod(total, 1_000_000_000)
    return int(sec), int(nsec)


def _trajectory_class(cls):
    if cls is None:
        from armtrack.planning.trajectory import Trajectory

        return Trajectory
    return cls


def _hint(hint: str | None) -> dict:
    """The position check's hint: the one given, else its default (``POSITION_HINT``)."""
    return {} if hint is None else {"hint": hint}


def to_csv(traj, path, dt: float = 0.001) -> Path:
    """Write ``t, q1…qn, dq1…, ddq1…, dddq1…`` sampled every ``dt`` seconds."""
    s = traj.sample(dt)
    n = traj.n_dof
    header = ["t"] + [f"{p}{i}" for p in ("q", "dq", "ddq", "dddq") for i in range(1, n + 1)]
    data = np.column_stack([s.t, s.q, s.dq, s.ddq, s.dddq])
    path = Path(path)
    # %.17g round-trips every float64 exactly, so the file is deterministic and lossless.
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return path


def to_dict(traj) -> dict:
    """The trajectory as plain data (what :func:`save` writes; units in the keys)."""
    c = traj.curve
    if isinstance(c, BSpline):
        curve = {"type": "BSpline", "degree": int(c.k), "knots_s": c.t.tolist(), "coefficients": c.c.tolist()}
    else:
        # PPoly subclasses (CubicHermiteSpline) are stored as the PPoly they are.
        kind = "BPoly" if isinstance(c, BPoly) else "PPoly"
        curve = {"type": kind, "breakpoints_s": c.x.tolist(), "coefficients": c.c.tolist()}
    ends = {
        "v0_rad_s": traj(traj.t0, 1),
        "vf_rad_s": traj(traj.tf, 1),
        "a0_rad_s2": traj(traj.t0, 2),
        "af_rad_s2": traj(traj.tf, 2),
    }
    return {
        "format": TRAJECTORY_FORMAT,
        "version": TRAJECTORY_FORMAT_VERSION,
        "method": traj.method,
        "n_joints": traj.n_dof,
        "times_s": traj.times.tolist(),
        "waypoints_rad": traj.waypoints.tolist(),
        "boundary_conditions": {k: v.tolist() for k, v in ends.items()},
        "curve": curve,
    }


def save(traj, path, *, position_lower=None, position_upper=None, joint_names=None, hint: str | None = None) -> Path:
    """Write the exact curve as JSON (format in ``docs/time_optimal.md`` §File formats).

    Knots/breakpoints [s], coefficients (B-spline control points [rad], or
    piecewise-polynomial coefficients [rad/s^p] of ``(t - x_i)^p``), waypoint times [s]
    and positions [rad], and the end velocities [rad/s] and accelerations [rad/s²]
    (informative: the curve already holds them). Floats are written with ``repr``, so
    :func:`load` gives back the same numbers bit for bit.

    With ``position_lower``/``position_upper`` [rad] given, a curve that leaves them is
    refused (:meth:`Trajectory.check_position_limits`, which ``joint_names`` and ``hint`` go to)
    before anything is written.
    """
    if position_lower is not None or position_upper is not None:
        traj.check_position_limits(position_lower, position_upper, joint_names=joint_names, **_hint(hint))
    path = Path(path)
    if path.is_dir():
        raise InputError(f"path: {str(path)!r} is a folder; give the name of the JSON file to write")
    path.write_text(json.dumps(traj.to_dict(), indent=1) + "\n")
    return path


def load(path, cls=None):
    """Read a file written by :func:`save`; the curve is rebuilt from its knots and
    coefficients (not re-planned), so it evaluates identically.

    Raises
    ------
    InputError
        Naming the file and the key, when the file is not such a trajectory.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"path: {missing_file(path)}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not a JSON trajectory file ({exc})") from None
    return from_dict(data, str(path), cls)


def from_dict(data, source: str = "trajectory", cls=None):
    """The inverse of :func:`to_dict` (validated; errors name ``source`` and the key)."""

    def need(obj, key, where):
        if not isinstance(obj, dict) or key not in obj:
            raise InputError(f"{source}: missing key {where}{key!r}")
        return obj[key]

    def arr(value, key, ndim):
        a = as_float_array(value, f"{source}: {key}")
        if a.ndim != ndim or not np.all(np.isfinite(a)):
            raise InputError(f"{source}: {key} must be a finite {ndim}-D array of numbers, got shape {a.shape}")
        return a

    if need(data, "format", "") != TRAJECTORY_FORMAT:
        raise InputError(f"{source}: format must be {TRAJECTORY_FORMAT!r}, got {data['format']!r}")
    if need(data, "version", "") != TRAJECTORY_FORMAT_VERSION:
        raise InputError(f"{source}: version {data['version']!r} is not supported (this armtrack reads {TRAJECTORY_FORMAT_VERSION})")
    method = need(data, "method", "")
    times = arr(need(data, "times_s", ""), "times_s", 1)
    Q = arr(need(data, "waypoints_rad", ""), "waypoints_rad", 2)
    if Q.shape[0] != times.size or times.size < 2 or np.any(np.diff(times) <= 0):
        raise InputError(f"{source}: times_s must be strictly increasing with one time per waypoint row")
    curve = need(data, "curve", "")
    kind = need(curve, "type", "curve.")
    try:
        if kind == "BSpline":
            k = need(curve, "degree", "curve.")
            if isinstance(k, bool) or not isinstance(k, int) or k < 0:
                raise InputError(f"{source}: curve.degree must be an integer >= 0, got {k!r}")
            knots = arr(need(curve, "knots_s", "curve."), "curve.knots_s", 1)
            coef = arr(need(curve, "coefficients", "curve."), "curve.coefficients", 2)
            obj = BSpline(knots, coef, k)
        elif kind in ("PPoly", "BPoly"):
            x = arr(need(curve, "breakpoints_s", "curve."), "curve.breakpoints_s", 1)
            coef = arr(need(curve, "coefficients", "curve."), "curve.coefficients", 3)
            obj = (PPoly if kind == "PPoly" else BPoly)(coef, x)
        else:
            raise InputError(f"{source}: curve.type must be 'BSpline', 'PPoly' or 'BPoly', got {kind!r}")
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{source}: curve: {exc}") from None
    return _trajectory_class(cls)(method=str(method), times=times, waypoints=Q, curve=obj)


def to_joint_trajectory(traj, joint_names, dt: float, *, position_lower=None, position_upper=None,
                        hint: str | None = None) -> dict:
    """The fields of a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, sampled every ``dt``.

    Parameters
    ----------
    joint_names : sequence of str, length n
        One distinct, non-empty name per joint.
    dt : float
        Sampling step [s] (the last point is at ``tf`` exactly).
    position_lower, position_upper : array_like, shape (n,), optional
        Position limits [rad]: a curve that leaves them anywhere (not only at the
        samples) is refused, :meth:`Trajectory.check_position_limits` (with ``hint``).

    Returns
    -------
    dict
        ``{"header": {"stamp": {"sec", "nanosec"}, "frame_id"}, "joint_names": [...],
        "points": [{"positions", "velocities", "accelerations", "effort",
        "time_from_start": {"sec", "nanosec"}}, ...]}``; positions [rad],
        velocities [rad/s], accelerations [rad/s²], ``time_from_start`` counted from
        ``t0``. The header stamp is zero (ROS: start on receipt).
    """
    if isinstance(joint_names, str) or not all(isinstance(s, str) and s for s in joint_names):
        raise InputError(f"joint_names: must be {traj.n_dof} non-empty strings, got {joint_names!r}")
    names = list(joint_names)
    if len(names) != traj.n_dof:
        raise InputError(f"joint_names: must hold {traj.n_dof} names (one per joint), got {len(names)}")
    if len(set(names)) != len(names):
        dup = next(s for s in names if names.count(s) > 1)
        raise InputError(f"joint_names: must be distinct, got {dup!r} more than once")
    if position_lower is not None or position_upper is not None:
        traj.check_position_limits(position_lower, position_upper, joint_names=names, **_hint(hint))
    s = traj.sample(dt)
    points = []
    for i, t in enumerate(s.t):
        sec, nsec = duration_sec_nanosec(float(t) - traj.t0)
        points.append(
            {
                "positions": s.q[i].tolist(),
                "velocities": s.dq[i].tolist(),
                "accelerations": s.ddq[i].tolist(),
                "effort": [],
                "time_from_start": {"sec": sec, "nanosec": nsec},
            }
        )
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "joint_names": names, "points": points}
