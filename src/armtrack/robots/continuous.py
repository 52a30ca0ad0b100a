"""Continuous joints: one angle each, planned the short way (docs/method.md §1).

A continuous joint (URDF ``type="continuous"``) is a revolute joint without position
limits; armtrack keeps one angle for it (``position_lower = -inf``, ``position_upper =
inf``), so ``θ`` and ``θ + 2πk`` are the same pose. Planning inputs are *unwrapped*: each
waypoint of a continuous joint is replaced by its equivalent angle nearest the previous
waypoint (``numpy.unwrap``, period 2π), as MoveIt and ros2_control do, so that 3.0 →
−3.0 rad travels 0.283 rad, not 6. ``continuous="as_given"`` keeps the literal angles
(a joint that must turn several times, a cable that must unwind). IK moves a continuous
joint of its solution to the equivalent angle nearest its seed, the same rule.
"""

from __future__ import annotations

import numpy as np

from armtrack.errors import InputError, InputTypeError

__all__ = ["CONTINUOUS_MODES", "DEFAULT_CONTINUOUS", "check_continuous_mode", "continuous_mask",
           "nearest_equivalent", "unwrap_waypoints", "unwrap_note"]

#: ``shortest``: unwrap each continuous joint's waypoints to the nearest equivalent angle
#: of the previous one; ``as_given``: keep the literal angles.
CONTINUOUS_MODES = ("shortest", "as_given")
DEFAULT_CONTINUOUS = "shortest"

_TURN = 2.0 * np.pi


def check_continuous_mode(mode, name: str = "continuous") -> str:
    """``mode`` if it is one of :data:`CONTINUOUS_MODES` (``as-given`` is read as
    ``as_given``); an error naming ``name`` otherwise."""
    if not isinstance(mode, str):
        raise InputTypeError(f"{name}: must be one of {', '.join(CONTINUOUS_MODES)}, got {mode!r}")
    key = mode.strip().lower().replace("-", "_")
    if key not in CONTINUOUS_MODES:
        raise InputError(f"{name}: must be one of {', '.join(CONTINUOUS_MODES)}, got {mode!r}")
    return key


def continuous_mask(position_lower, position_upper) -> np.ndarray:
    """Which joints are continuous: no position limit on either side, ``(n,)`` bool."""
    lo = np.asarray(position_lower, dtype=float)
    hi = np.asarray(position_upper, dtype=float)
    return np.isneginf(lo) & np.isposinf(hi)


def nearest_equivalent(q, q_ref, mask) -> np.ndarray:
    """``q`` with each joint of ``mask`` moved by a multiple of 2π to the angle nearest
    ``q_ref`` (the other joints unchanged), a new ``(n,)`` array [rad]."""
    q = np.array(q, dtype=float)
    q_ref = np.asarray(q_ref, dtype=float)
    m = np.asarray(mask, dtype=bool)
    q[m] += _TURN * np.round((q_ref[m] - q[m]) / _TURN)
    return q


def unwrap_waypoints(Q, mask, mode: str = DEFAULT_CONTINUOUS) -> np.ndarray:
    """The waypoints ``Q`` ``(m, n)`` with the joints of ``mask`` unwrapped (``shortest``)
    or as given (``as_given``): a new array; the first waypoint is never changed."""
    mode = check_continuous_mode(mode)
    out = np.array(Q, dtype=float)
    m = np.asarray(mask, dtype=bool)
    if mode == "shortest" and m.any() and out.ndim == 2 and len(out) > 1:
        out[:, m] = np.unwrap(out[:, m], period=_TURN, axis=0)
    return out


def unwrap_note(before, after, joint_names) -> str | None:
    """One line saying which waypoints of which joints unwrapping moved, or None."""
    before, after = np.asarray(before, dtype=float), np.asarray(after, dtype=float)
    moved = np.abs(after - before) > 0.0
    if not moved.any():
        return None
    parts = []
    for j in np.flatnonzero(moved.any(axis=0)):
        rows = np.flatnonzero(moved[:, j])
        turns = ", ".join(f"{int(i)} ({before[i, j]:.6g} -> {after[i, j]:.6g})" for i in rows)
        parts.append(f"{joint_names[j]} waypoint{'s' if len(rows) > 1 else ''} {turns}")
    return ("continuous joints unwrapped the short way (continuous = \"as_given\" keeps the literal angles): "
            + "; ".join(parts) + " rad")
